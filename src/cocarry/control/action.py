"""From desired force to a velocity command: the PD controller, scaling and limits in order."""

from __future__ import annotations

from cocarry.control.limits import limit_twist, limit_twist_xy
from cocarry.control.monitor import GridClearance, monitor_scale
from cocarry.control.pd import PDState, effort_to_twist, effort_twist_xy, pd_step, pd_step_xy
from cocarry.model.pair import Body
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


def drive(
    f_des: tuple[float, float],
    pd: tuple[float, float, float, float, bool],
    previous: tuple[float, float],
    dt: float,
    f_max: float,
    controller: tuple,
    limits: tuple[float, float, float, float, float],
    pivot: tuple[float, float],
    obstacles,
    grid: GridClearance,
    pose: tuple[float, float, float],
    c: tuple[float, float],
    human: tuple[float, float],
    body: Body,
    zones: tuple[float, float],
) -> tuple[float, float, float, float, float, float, float, float, float]:
    """:func:`command_from_force` and the collision monitor on plain numbers, as the
    cycle runs them each tick: ``(v, ω, the PD state's four numbers, u_x, u_y, the
    monitor's factor)``. ``pd`` is the state as :func:`~cocarry.control.pd.pd_step_xy`
    takes it, ``previous`` the last command, ``controller`` the controller's
    ``(k_p, k_d, derivative_tau_s, linear_gain, angular_gain, pivot_compensation)``; the
    rest is as :func:`~cocarry.control.monitor.monitor_scale` takes it, with the body
    points of the base at ``pose``, frame C's origin ``c`` and the person at ``human``."""
    k_p, k_d, tau, linear_gain, angular_gain, compensate = controller
    ux, uy, ex, ey, dx, dy = pd_step_xy(pd, f_des[0], f_des[1], dt, (k_p, k_d, tau))
    v, omega = effort_twist_xy(ux, uy, f_max, linear_gain, angular_gain, compensate, pivot[1])
    v, omega = limit_twist_xy(v, omega, previous[0], previous[1], dt, limits, True)
    points = [(pose[0], pose[1], body[4]), (c[0], c[1], 0.05), (human[0], human[1], body[5])]
    scale = monitor_scale(obstacles, grid, pose, (v, omega), points, c, body, zones, limits[3])
    if scale < 1.0:
        v, omega = limit_twist_xy(
            scale * v, scale * omega, previous[0], previous[1], dt, limits, scale > 0.0
        )
    return v, omega, ex, ey, dx, dy, ux, uy, scale
