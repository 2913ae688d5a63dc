"""The PD task controller of Section VI: set-point 0, the desired force as perturbation."""

from __future__ import annotations

from cocarry.params import ControllerParams
from cocarry.types import record


@record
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
    ux, uy, ex, ey, dx, dy = pd_step_xy(
        (state.error_x, state.error_y, state.d_error_x, state.d_error_y, state.started),
        fx,
        fy,
        dt,
        (params.k_p, params.k_d, params.derivative_tau_s),
    )
    return ux, uy, PDState(ex, ey, dx, dy, True)


def pd_step_xy(
    state: tuple[float, float, float, float, bool],
    fx: float,
    fy: float,
    dt: float,
    gains: tuple[float, float, float],
) -> tuple[float, float, float, float, float, float]:
    """:func:`pd_step` on plain numbers: ``state`` is ``(e_x, e_y, de_x, de_y, started)``,
    ``gains`` ``(k_p, k_d, derivative_tau_s)``; returns ``(u_x, u_y)`` and the new state's
    four numbers."""
    ex0, ey0, dx0, dy0, started = state
    k_p, k_d, tau = gains
    ex, ey = -fx, -fy
    if started and dt > 0.0:
        alpha = dt / (tau + dt)
        dx = dx0 + alpha * ((ex - ex0) / dt - dx0)
        dy = dy0 + alpha * ((ey - ey0) / dt - dy0)
    else:
        dx = dy = 0.0
    return k_p * ex + k_d * dx, k_p * ey + k_d * dy, ex, ey, dx, dy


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
    return effort_twist_xy(
        ux, uy, f_max, params.linear_gain_mps, params.angular_gain_radps,
        params.pivot_compensation, pivot[1],
    )  # fmt: skip


def effort_twist_xy(
    ux: float,
    uy: float,
    f_max: float,
    linear_gain: float,
    angular_gain: float,
    compensate: bool,
    pivot_y: float,
) -> tuple[float, float]:
    """:func:`effort_to_twist` on plain numbers."""
    omega = angular_gain * uy / f_max
    v = linear_gain * ux / f_max
    if compensate:
        v += omega * pivot_y
    return v, omega
