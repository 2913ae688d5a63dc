"""From desired force to a velocity command: the PD controller, scaling and limits in order."""

from __future__ import annotations

from cocarry.control.limits import limit_twist
from cocarry.control.pd import PDState, effort_to_twist, pd_step
from cocarry.params import ControllerParams, LimitParams


def command_from_force(
    fx: float,
    fy: float,
    state: PDState,
    v_prev: float,
    omega_prev: float,
    dt: float,
    f_max: float,
    controller: ControllerParams,
    limits: LimitParams,
    pivot: tuple[float, float] = (0.0, 0.0),
) -> tuple[float, float, PDState, float, float]:
    """``(v, omega, new PD state, u_x, u_y)`` for the desired force ``(fx, fy)`` in frame C.

    ``pivot`` is frame C's origin in the robot frame (m); see :func:`effort_to_twist`.
    """
    ux, uy, state = pd_step(state, fx, fy, dt, controller)
    v, omega = effort_to_twist(ux, uy, f_max, controller, pivot)
    v, omega = limit_twist(v, omega, v_prev, omega_prev, dt, limits)
    return v, omega, state, ux, uy
