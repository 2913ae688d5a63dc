"""The collision monitor (Nav2's idea): slow down, and stop, before the pair touches.

When the robot, the bar or the person is near an obstacle and the command would bring it
closer, the speed is capped so that braking at the deceleration limit, after the base's
response time ``τ``, still ends ``stop_zone_m`` short of contact
(``v ≤ sqrt(2·a·(d - stop - v·τ))``), and the robot is held within ``stop_zone_m``; a
base touching one may only move away. It looks as far ahead as the fastest body point (the base, or
the bar's far end swinging round) needs to stop, and at least ``slow_zone_m``. Moving away
is always allowed. Plain numbers, compiled as they stand with the extra ``fast`` (as
:mod:`cocarry.model.pair`).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from cocarry.model.intention import rotate_xy
from cocarry.model.pair import Body, body_points
from cocarry.planning.obstacles import border_vectors, corner_near

Points = list[tuple[float, float, float]]
_RESPONSE_S = 0.1  # s: how long the base takes to answer a command (its wheel controller)
_TOUCHING_M = 1e-3  # m: the base this near an obstacle touches it


class GridClearance(NamedTuple):
    """The clearance grid for the quick check: clearance (m) per cell, the grid's corner
    and its cell (m)."""

    clearance: np.ndarray
    x0: float
    y0: float
    cell: float


def with_bar(points: Points, x: float, y: float, th: float, c: tuple[float, float], body: Body):
    """The body points plus the bar's two ends (the bar is thin: 2 cm)."""
    gx, gy = rotate_xy(body.grasp_x, body.grasp_y, th)
    grasp = (x + gx, y + gy)
    far = (2 * c[0] - grasp[0], 2 * c[1] - grasp[1])
    out = list(points)
    out.append((grasp[0], grasp[1], 0.02))
    out.append((far[0], far[1], 0.02))
    return out


def bar_cover(grasp, far) -> Points:
    """Four points along the bar from ``grasp`` to ``far``, at its odd eighths, each as
    wide as the bar plus an eighth of its length: together they cover all of it, so when
    the clearance grid shows them clear the bar is clear between its ends too."""
    gx, gy, rad = grasp
    fx, fy = far[0], far[1]
    reach = rad + math.hypot(fx - gx, fy - gy) / 8
    return [(gx + k / 8 * (fx - gx), gy + k / 8 * (fy - gy), reach) for k in (1, 3, 5, 7)]


def bar_nearest(obstacles, grasp, far, c: tuple[float, float], within: float) -> float:
    """Where along the bar (0 at ``grasp``, 1 at ``far``) an obstacle's corner within
    ``within`` comes nearest it between its ends, or -1 when none does. A box's corner
    poking at the bar between its ends is what a turn or a swing hits (its ends and
    midpoint alone read a clearance that is not there)."""
    t, _ = corner_near(obstacles, (grasp[0], grasp[1]), (far[0], far[1]), within, c)
    return t if 0.0 < t < 1.0 else -1.0


def along(grasp, far, t: float) -> tuple[float, float, float]:
    """The bar's point at ``t`` of its way from ``grasp`` to ``far``, as wide as the bar."""
    return (grasp[0] + t * (far[0] - grasp[0]), grasp[1] + t * (far[1] - grasp[1]), grasp[2])


def moved_with(
    points: Points,
    c: tuple[float, float],
    pose: tuple[float, float, float],
    to: tuple[float, float, float],
) -> tuple[Points, tuple[float, float]]:
    """The body ``points`` and frame C's origin ``c`` carried along as the robot moves
    from ``pose`` to ``to``: the pair as it stands, moved as one (the bar held as it is,
    the person where they are beside it). Judging a command by where the bodies actually
    are, not where the formation would put them, lets a tangled pair move out: a person
    standing nearer an obstacle than the formation's slot read as "closing in" however
    the robot moved."""
    x, y, th = pose
    dth = to[2] - th
    cd, sd = math.cos(dth), math.sin(dth)
    out = []
    for px, py, rad in points:
        dx, dy = px - x, py - y
        out.append((to[0] + cd * dx - sd * dy, to[1] + sd * dx + cd * dy, rad))
    dx, dy = c[0] - x, c[1] - y
    return out, (to[0] + cd * dx - sd * dy, to[1] + sd * dx + cd * dy)


def clear_on_grid(points: Points, within: float, grid: GridClearance) -> bool:
    """True when the clearance grid alone shows every body point more than ``within``
    from any obstacle or wall. The grid's clearance (from a cell's centre to the nearest
    occupied centre, less half a cell) is at most about two cells more than the exact
    distance from any point of the cell, so it is trusted only with that margin: when
    this says clear, the exact look-up would too."""
    clearance, x0, y0, res = grid
    margin = 2.0 * res
    rows, cols = clearance.shape
    for px, py, rad in points:
        col = math.floor((px - x0) / res)
        row = math.floor((py - y0) / res)
        if not (0 <= row < rows and 0 <= col < cols):
            return False  # off the grid: let the exact look-up judge
        if float(clearance[row, col]) - rad - margin < within:
            return False
    return True


def clearance(obstacles, points: Points, c: tuple[float, float], within: float) -> float:
    """The smallest clearance of the body ``points`` (m), or ``within`` if none is lower."""
    vectors = border_vectors(obstacles, points, within, c)
    near = math.inf
    for vx, vy in vectors:
        d = math.hypot(vx, vy)
        if d < near:
            near = d
    return near if len(vectors) > 0 else within


def turn_away(obstacles, pose: tuple[float, float, float], v: float, base, c, within) -> float:
    """Which way the robot turns to take its drive ``v`` away from the obstacle its
    ``base`` point is nearest: +1 (left), -1 (right), or 0 when nothing is within
    ``within`` of the base or the nearest is not ahead of the drive. A driver stopped at a
    wall's corner turns away from it and slides past; a disc's turn alone never closes in.
    """
    if v == 0.0:
        return 0.0
    vectors = border_vectors(obstacles, [base], within, c)
    if len(vectors) == 0:
        return 0.0
    near, dx, dy = math.inf, 0.0, 0.0
    for vx, vy in vectors:
        d = math.hypot(vx, vy)
        if d < near:
            near, dx, dy = d, vx, vy
    ahead = 1.0 if v > 0.0 else -1.0  # the drive's direction
    ux, uy = ahead * math.cos(pose[2]), ahead * math.sin(pose[2])
    if ux * dx + uy * dy <= 0.0:
        return 0.0  # the drive leaves it
    return 1.0 if ux * dy - uy * dx < 0.0 else -1.0  # on the right: turn left


def _allowed(near: float, stop_zone: float, speed: float, a: float) -> float:
    """The factor for a body ``near`` an obstacle closing in at ``speed``: braking at ``a``
    after the base's response time still ends ``stop_zone`` short of it."""
    room = near - stop_zone - speed * _RESPONSE_S
    return min(1.0, math.sqrt(2 * a * max(0.0, room)) / speed)


def monitor_scale(
    obstacles,
    grid: GridClearance,
    pose: tuple[float, float, float],
    twist: tuple[float, float],
    points: Points,
    c: tuple[float, float],
    body: Body,
    zones,
    accel_max: float,
) -> float:
    """The factor (0 to 1) for the command ``twist = (v, ω)`` at ``pose``: 1 when nothing
    needs doing. ``points`` and ``c`` are the pair's body points and frame C's origin
    now, ``zones`` the :class:`~cocarry.control.action.Zones`, ``accel_max`` the braking
    limit."""
    stop_zone, slow_zone = zones.stop, zones.slow
    if slow_zone <= 0.0:
        return 1.0
    x, y, th = pose
    v, omega = twist
    a = accel_max
    # the fastest body point: the base, or the bar's far end swinging round (braking from
    # it takes speed² / 2a, which is how far ahead the monitor must look)
    speed = max(abs(v), abs(omega) * body.bar_length, 1e-9)
    reach = stop_zone + max(slow_zone, speed * speed / (2 * a) + speed * _RESPONSE_S + 0.05)
    here = with_bar(points, x, y, th, c, body)
    if clear_on_grid(here, reach, grid) and clear_on_grid(bar_cover(here[3], here[4]), reach, grid):
        return 1.0
    # the bar between its ends: its point nearest an obstacle, judged as a body too
    t = bar_nearest(obstacles, here[3], here[4], c, reach + 0.02)
    if t > 0.0:
        here.append(along(here[3], here[4], t))
    near = clearance(obstacles, here, c, reach)
    if near >= reach:
        return 1.0
    tau = 0.1  # how far ahead the command is judged (s), to tell approaching from leaving
    heading = th + omega * tau / 2
    x1, y1 = x + v * tau * math.cos(heading), y + v * tau * math.sin(heading)
    th1 = th + omega * tau
    c1, moved = body_points(x1, y1, th1, body)
    later = with_bar(moved, x1, y1, th1, c1, body)
    carried, _ = moved_with([here[2]], c, (x, y, th), (x1, y1, th1))
    later[2] = carried[0]  # the person: where they stand, carried along (not the slot)
    if t > 0.0:
        later.append(along(later[3], later[4], t))
    if near <= _TOUCHING_M:  # something touches: the robot's own body, first in the list?
        base = clearance(obstacles, [here[0]], c, reach)
        if base <= _TOUCHING_M and clearance(obstacles, [later[0]], c1, reach) <= base:
            return 0.0  # touching (its clearance reads 0 however deep it goes): only away
    if clearance(obstacles, later, c1, reach) < near:  # closer than the closest is now
        return _allowed(near, stop_zone, speed, a)
    # the closest keeps its distance: body by body, as one leaving its obstacle (the person
    # stepping from a wall) must not let another (the robot) close in
    scale = 1.0
    for i in range(len(here)):
        if clear_on_grid([here[i]], reach, grid):
            continue
        near = clearance(obstacles, [here[i]], c, reach)
        if near >= reach or clearance(obstacles, [later[i]], c1, reach) >= near:
            continue  # far enough, or keeping its distance, or leaving
        scale = min(scale, _allowed(near, stop_zone, speed, a))
    return scale
