"""The pair's body and the forces it feels in one tick: eqs 2-10 applied to the robot,
the bar and the person, on plain numbers.

These are the cycle's per-tick arithmetic, written so that numba can compile them as they
stand (see :mod:`cocarry.jit`): plain numbers and tuples in, tuples out, and the obstacle
look-up behind one name, :func:`cocarry.planning.obstacles.border_vectors`, which the
compiled twin swaps for its version over arrays. Frames: the map, and the object frame C
(origin at the bar's midpoint, axes of the robot base).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from cocarry.model.environment import attraction_xy, environment_force_xy, repulsion_sum_xy
from cocarry.model.intention import (
    cos_angle_xy,
    human_force_at_sensor_xy,
    point_acceleration_xy,
    rotate_xy,
    saturate_xy,
    sensor_to_object_xy,
)
from cocarry.params import ForceNumbers
from cocarry.planning.obstacles import border_vectors

XY = tuple[float, float]


class Body(NamedTuple):
    """The pair's build as these functions take it: robot frame, metres, kilograms."""

    c_x: float  # frame C's origin, the bar's midpoint, for the formation
    c_y: float
    grasp_x: float  # the gripper
    grasp_y: float
    robot_radius: float
    human_radius: float
    bar_length: float
    bar_mass: float


class PairAt(NamedTuple):
    """Where the pair is this tick (map frame): the base's pose ``(x, y, θ)``, frame C's
    origin and the person."""

    pose: tuple[float, float, float]
    c: XY
    human: XY


class Steering(NamedTuple):
    """What the goal pulls: the point (robot frame) it pulls and the controller steers, and
    whether its pull enters ``F_E`` (eq 12 can take it away, slave mode does)."""

    point: XY
    attract: bool


class WristReading(NamedTuple):
    """What eqs 8-10 read: the base's twist ``(v, ω)`` and its rate, the sensor frame's
    yaw to the base (rad) and the wrench's force in the sensor frame (N)."""

    twist: XY
    accel: XY
    sensor_yaw: float
    wrench: XY


class Sensed(NamedTuple):
    """What the cycle perceives in one tick, in frame C (N)."""

    f_rep: XY  # weighted repulsion, the bracket of eq 5
    f_goal: XY  # attraction, eq 4
    f_env: XY  # F_E^norm, eq 7
    f_h_raw: XY  # the human's force, eq 10, before saturation
    f_h_raw_norm: float
    f_h: XY  # saturated at f_max
    f_h_norm: float
    cos_phi: float  # of f_h to f_goal, eq 11's angle


def points_at(at: PairAt, body: Body) -> list[tuple[float, float, float]]:
    """The pair's body points ``(x, y, radius)``: the base, frame C's origin, the person."""
    pose, c, human = at
    return [
        (pose[0], pose[1], body.robot_radius),
        (c[0], c[1], 0.05),
        (human[0], human[1], body.human_radius),
    ]


def body_points(
    x: float, y: float, th: float, body: Body
) -> tuple[tuple[float, float], list[tuple[float, float, float]]]:
    """Frame C's origin and the pair's body points ``(x, y, radius)`` for a robot pose:
    the base, the bar's midpoint and the person standing at the bar's far end."""
    ox, oy = body.c_x, body.c_y
    cx, cy = rotate_xy(ox, oy, th)
    hx, hy = rotate_xy(2 * ox - body.grasp_x, 2 * oy - body.grasp_y, th)
    return (x + cx, y + cy), [
        (x, y, body.robot_radius),
        (x + cx, y + cy, 0.05),
        (x + hx, y + hy, body.human_radius),
    ]


def env_forces(
    obstacles,
    points: list[tuple[float, float, float]],
    c: tuple[float, float],
    th: float,
    target: tuple[float, float],
    discs,
    steering: Steering,
    force: ForceNumbers,
) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
    """``(repulsion, goal force, F_E^norm)`` in frame C (eqs 2-7).

    Repulsion comes from the nearest border of each obstacle, and each disc of
    ``discs`` (rows ``x, y, radius``: the virtual obstacles of eq 12), to any of the
    pair's ``points`` (the base first). The goal pulls the steering point towards
    ``target``; it enters ``F_E`` only when the steering says it attracts.
    """
    d_max, f_rep_max, f_att_max = force.d_max, force.f_rep_max, force.f_att_max
    borders = border_vectors(obstacles, points, d_max, c)
    for i in range(len(discs)):
        dx, dy, radius = discs[i][0], discs[i][1], discs[i][2]
        best = math.inf
        vec = (0.0, 0.0)
        for px, py, rad in points:
            rx, ry = dx - px, dy - py
            dist = math.hypot(rx, ry)
            gap = dist - radius - rad
            if gap < best and dist > 0:
                best, vec = gap, (rx / dist, ry / dist)
        if best < d_max:
            length = max(best, 1e-6)
            borders.append((vec[0] * length, vec[1] * length))
    rotated = [rotate_xy(bx, by, -th) for bx, by in borders]
    weighting = "magnitude" if force.by_magnitude else "equal"
    rep = repulsion_sum_xy(rotated, f_rep_max, d_max, weighting)
    ox, oy = rotate_xy(steering.point[0], steering.point[1], th)
    px, py = points[0][0] + ox, points[0][1] + oy
    gx, gy = rotate_xy(target[0] - px, target[1] - py, -th)
    goal = attraction_xy(gx, gy, f_att_max, force.d_goal)
    att = goal if steering.attract else (0.0, 0.0)
    return rep, goal, environment_force_xy(rep, att, force.w_rep, force.w_att)


def human_force(wrist: WristReading, body: Body) -> XY:
    """Eqs 8-10: the human's force in frame C from the wrist's wrench (sensor frame), with
    the inertia of the bar discounted (the base's acceleration moved to frame C's origin)."""
    twist, accel, sensor_yaw = wrist.twist, wrist.accel, wrist.sensor_yaw
    ax, ay = point_acceleration_xy(twist[0], twist[1], accel[0], accel[1], body.c_x, body.c_y)
    ax, ay = rotate_xy(ax, ay, -sensor_yaw)  # into the sensor frame
    hx, hy = human_force_at_sensor_xy(wrist.wrench[0], wrist.wrench[1], body.bar_mass, ax, ay)
    return sensor_to_object_xy(hx, hy, sensor_yaw)


def sense(
    obstacles,
    discs,
    at: PairAt,
    target: XY,
    wrist: WristReading,
    body: Body,
    steering: Steering,
    force: ForceNumbers,
) -> Sensed:
    """What the cycle perceives in one tick (eqs 2-10), in frame C: the environment's
    forces pulling towards ``target`` and the person's force read at the wrist."""
    points = points_at(at, body)
    rep, goal, f_env = env_forces(
        obstacles, points, at.c, at.pose[2], target, discs, steering, force
    )
    rx, ry = human_force(wrist, body)
    hx, hy = saturate_xy(rx, ry, force.f_max)
    return Sensed(
        rep, goal, f_env, (rx, ry), math.hypot(rx, ry), (hx, hy), math.hypot(hx, hy),
        cos_angle_xy(hx, hy, goal[0], goal[1]),
    )  # fmt: skip
