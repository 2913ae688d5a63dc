"""The PD task controller of Section VI: set-point 0, the desired force as perturbation."""

from __future__ import annotations

from dataclasses import dataclass

from cocarry.params import ControllerParams


@dataclass(frozen=True, slots=True)
class PDState:
    """The controller's memory: last error and its low-passed derivative (N, N/s)."""

    error_x: float = 0.0
    error_y: float = 0.0
    d_error_x: float = 0.0
    d_error_y: float = 0.0
    started: bool = False


def pd_step(
    state: PDState, fx: float, fy: float, dt: float, params: ControllerParams
) -> tuple[float, float, PDState]:
    """One controller tick: the control effort ``(u_x, u_y)`` (N) and the new state.

    The error is ``0 - F_Des`` and ``u = k_p·e + k_d·de/dt``; with the paper's negative
    gains a forward desired force gives a forward effort. The derivative starts at 0 and
    is low-passed with time constant ``derivative_tau_s``.
    """
    ex, ey = -fx, -fy
    if state.started and dt > 0.0:
        alpha = dt / (params.derivative_tau_s + dt)
        dx = state.d_error_x + alpha * ((ex - state.error_x) / dt - state.d_error_x)
        dy = state.d_error_y + alpha * ((ey - state.error_y) / dt - state.d_error_y)
    else:
        dx = dy = 0.0
    ux = params.k_p * ex + params.k_d * dx
    uy = params.k_p * ey + params.k_d * dy
    return ux, uy, PDState(ex, ey, dx, dy, True)


def effort_to_twist(
    ux: float,
    uy: float,
    f_max: float,
    params: ControllerParams,
    pivot: tuple[float, float] = (0.0, 0.0),
) -> tuple[float, float]:
    """Control effort (N, frame C) to base velocity: the forward part drives, the lateral
    part turns (Section VI).

    The effort acts at frame C's origin, ``pivot`` (m, robot frame), not at the base's
    centre. A base turning at ``omega`` moves a point ``pivot_y`` to its left backwards at
    ``omega·pivot_y``; with ``pivot_compensation`` the base adds that to ``v``, so the
    pair turns about the bar instead of dragging it round the robot. With pivot (0, 0)
    this is the paper's plain mapping.
    """
    omega = params.angular_gain_radps * uy / f_max
    v = params.linear_gain_mps * ux / f_max
    if params.pivot_compensation:
        v += omega * pivot[1]
    return v, omega
