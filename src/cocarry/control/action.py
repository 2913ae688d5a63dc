"""From desired force to a velocity command: the PD controller, scaling and limits in order."""

from __future__ import annotations

import math
from typing import NamedTuple

from cocarry.control.limits import limit_twist, limit_twist_xy
from cocarry.control.monitor import GridClearance, monitor_scale, turn_away
from cocarry.control.pd import PDState, effort_to_twist, effort_twist_xy, pd_step, pd_step_xy
from cocarry.model.pair import XY, Body, PairAt, points_at
from cocarry.params import ControllerNumbers, ControllerParams, LimitNumbers, LimitParams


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


class Zones(NamedTuple):
    """The collision monitor's zones (m): held within ``stop``, slowed within ``slow``."""

    stop: float
    slow: float


class DriveRule(NamedTuple):
    """What :func:`drive` takes that stays: the controller's gains, the limits, the zones,
    and the widest curve (m) the base may swing on when a turn is sharper than it can
    turn (:func:`keep_to_curve`; infinite: no bound, as side by side)."""

    controller: ControllerNumbers
    limits: LimitNumbers
    zones: Zones
    widest_curve: float = math.inf


# The widest curve the robot leading in line swings on when asked for a sharper turn
# than it can make (:func:`keep_to_curve`): at the base's 1 rad/s, a drive of at most 0.6
# m/s. On the stress suite (seeds 0 and 1, 2 × 1029 episodes) it took the signed side
# ways from 234 to 237 arrivals of 240, and all episodes from 2034 to 2036; bounded by
# the in-line inflation (0.45 m) instead, more in-line starts in corners were slowed, and
# seed 0 lost 3 episodes; unbounded, 6.
IN_LINE_WIDEST_CURVE_M = 0.6


def keep_to_curve(v: float, omega: float, omega_max: float, widest: float) -> float:
    """The drive for a turn of ``omega`` that the base turns at most at ``omega_max``: no
    faster than swings the base on a curve of radius ``widest`` (m), or on the curve it
    was asked for (``v/ω``) where that is wider. Slower turns, and drives that swing no
    wider than ``widest`` at the base's turn, are left as they are.

    In line the robot leads and the person follows in its track: asked for a tight turn
    into a side way at full speed, clamping the turn alone (1 rad/s at 0.9 m/s, a loop of
    0.9 m) swept the pair past the mouth into the corner beyond it
    (:data:`IN_LINE_WIDEST_CURVE_M`)."""
    if abs(omega) <= omega_max or abs(v) <= widest * omega_max:
        return v
    slowest = max(abs(v) * omega_max / abs(omega), widest * omega_max)
    return math.copysign(slowest, v)


# How fast the stopped base turns away from the obstacle ahead of its drive at least
# (:func:`~cocarry.control.monitor.turn_away`), when the controller's own turn does not
# take it away: the controller's turn alone, held by the person's push on a corner, left
# the base against it for 9 s (stress seed 1, building000-signed_wide, volunteer3).
SLIDE_TURN_RADPS = 0.4


class DriveState(NamedTuple):
    """What :func:`drive` takes of the last tick: the PD's state ``(e_x, e_y, de_x, de_y,
    started)``, the last command ``(v, ω)``, and the time since it (s)."""

    pd: tuple[float, float, float, float, bool]
    previous: XY
    dt: float


class Drive(NamedTuple):
    """One tick's command and how it came about."""

    v: float
    omega: float
    pd: tuple[float, float, float, float]  # the PD's new error and its rate, x and y
    effort: XY  # the PD's output (N)
    scale: float  # the collision monitor's factor: 1 when it did nothing
    slid: bool  # it stopped the command, and only its turn (or its drive) was kept


def drive(
    f_des: XY,
    state: DriveState,
    rule: DriveRule,
    pivot: XY,
    f_max: float,
    obstacles,
    grid: GridClearance,
    at: PairAt,
    body: Body,
) -> Drive:
    """:func:`command_from_force` and the collision monitor on plain numbers, as the
    cycle runs them each tick. ``pivot`` is the point the controller steers (robot frame),
    ``f_max`` the person's maximum force; the monitor looks at the body points of the pair
    ``at`` where it is."""
    c = rule.controller
    dt, previous, limits = state.dt, state.previous, rule.limits
    gains = (c.k_p, c.k_d, c.derivative_tau)
    ux, uy, ex, ey, dx, dy = pd_step_xy(state.pd, f_des[0], f_des[1], dt, gains)
    v, omega = effort_twist_xy(
        ux, uy, f_max, c.linear_gain, c.angular_gain, c.pivot_compensation, pivot[1]
    )
    if rule.widest_curve < math.inf:
        v = keep_to_curve(v, omega, limits.omega_max, rule.widest_curve)
    v, omega = limit_twist_xy(v, omega, previous[0], previous[1], dt, limits, True)
    points = points_at(at, body)
    pose, cc = at.pose, at.c
    scale = monitor_scale(
        obstacles, grid, pose, (v, omega), points, cc, body, rule.zones, limits.accel_max
    )
    slid = False
    if scale == 0.0:  # slide along: a turn alone, or the drive alone, where that is clear
        z, a = rule.zones, limits.accel_max
        turn = omega  # the base stopped by an obstacle ahead: first a turn away from it
        away = turn_away(obstacles, pose, v, points[0], cc, z.slow)
        if away != 0.0 and away * omega < SLIDE_TURN_RADPS:
            turn = away * max(abs(omega), SLIDE_TURN_RADPS)
        for k, part in enumerate(((0.0, turn), (0.0, omega), (v, 0.0))):
            if (part[0] == 0.0 and part[1] == 0.0) or (k == 1 and turn == omega):
                continue  # nothing to keep, or the turn just tried
            # as the limits let it come from the last command: what the base would do; a
            # turn alone once the base has stopped (braking, it would still close in)
            kept = limit_twist_xy(part[0], part[1], previous[0], previous[1], dt, limits, True)
            if part[0] == 0.0 and kept[0] != 0.0:
                continue
            if monitor_scale(obstacles, grid, pose, kept, points, cc, body, z, a) == 1.0:
                v, omega = kept
                slid = True
                break
    if scale < 1.0 and not slid:
        v, omega = limit_twist_xy(
            scale * v, scale * omega, previous[0], previous[1], dt, limits, scale > 0.0
        )
    return Drive(v, omega, (ex, ey, dx, dy), (ux, uy), scale, slid)
