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

from cocarry.model.environment import attraction_xy, environment_force_xy, repulsion_sum_xy
from cocarry.model.intention import (
    cos_angle_xy,
    human_force_at_sensor_xy,
    point_acceleration_xy,
    rotate_xy,
    saturate_xy,
    sensor_to_object_xy,
)
from cocarry.planning.obstacles import border_vectors

# The pair's geometry for these functions: frame C's origin (ox, oy) and the grasp
# (gx, gy) in the robot frame, the radii of robot and person, and the bar's length (m).
Body = tuple[float, float, float, float, float, float, float]


def body_points(
    x: float, y: float, th: float, body: Body
) -> tuple[tuple[float, float], list[tuple[float, float, float]]]:
    """Frame C's origin and the pair's body points ``(x, y, radius)`` for a robot pose:
    the base, the bar's midpoint and the person standing at the bar's far end."""
    ox, oy, gx, gy, robot_r, human_r, _ = body
    cx, cy = rotate_xy(ox, oy, th)
    hx, hy = rotate_xy(2 * ox - gx, 2 * oy - gy, th)
    return (x + cx, y + cy), [
        (x, y, robot_r),
        (x + cx, y + cy, 0.05),
        (x + hx, y + hy, human_r),
    ]


def env_forces(
    obstacles,
    points: list[tuple[float, float, float]],
    c: tuple[float, float],
    th: float,
    target: tuple[float, float],
    discs,
    control: tuple[float, float],
    attract: bool,
    force: tuple,
) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
    """``(repulsion, goal force, F_E^norm)`` in frame C (eqs 2-7).

    Repulsion comes from the nearest border of each obstacle, and each disc of
    ``discs`` (rows ``x, y, radius``: the virtual obstacles of eq 12), to any of the
    pair's ``points`` (the base first). The goal pulls ``control`` (robot frame) towards
    ``target``; it enters ``F_E`` only when ``attract``. ``force`` is
    :attr:`cocarry.params.ForceParams.as_tuple`.
    """
    d_max, f_rep_max, by_magnitude, f_att_max, d_goal, w_rep, w_att, _ = force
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
    rep = repulsion_sum_xy(rotated, f_rep_max, d_max, "magnitude" if by_magnitude else "equal")
    ox, oy = rotate_xy(control[0], control[1], th)
    px, py = points[0][0] + ox, points[0][1] + oy
    gx, gy = rotate_xy(target[0] - px, target[1] - py, -th)
    goal = attraction_xy(gx, gy, f_att_max, d_goal)
    att = goal if attract else (0.0, 0.0)
    return rep, goal, environment_force_xy(rep, att, w_rep, w_att)


def human_force(
    twist: tuple[float, float],
    accel: tuple[float, float],
    c_offset: tuple[float, float],
    sensor_yaw: float,
    wrench: tuple[float, float],
    bar_mass_kg: float,
) -> tuple[float, float]:
    """Eqs 8-10: the human's force in frame C from the wrist's ``wrench`` (sensor frame),
    with the inertia of the bar discounted; ``twist`` is the base's ``(v, ω)``, ``accel``
    its ``(dv/dt, dω/dt)``, ``c_offset`` frame C's origin in the robot frame."""
    ax, ay = point_acceleration_xy(twist[0], twist[1], accel[0], accel[1], c_offset[0], c_offset[1])
    ax, ay = rotate_xy(ax, ay, -sensor_yaw)  # into the sensor frame
    hx, hy = human_force_at_sensor_xy(wrench[0], wrench[1], bar_mass_kg, ax, ay)
    return sensor_to_object_xy(hx, hy, sensor_yaw)


def sense(
    obstacles,
    pose: tuple[float, float, float],
    c: tuple[float, float],
    human: tuple[float, float],
    body: Body,
    target: tuple[float, float],
    discs,
    control: tuple[float, float],
    attract: bool,
    force: tuple,
    twist: tuple[float, float],
    accel: tuple[float, float],
    c_offset: tuple[float, float],
    sensor_yaw: float,
    wrench: tuple[float, float],
    bar_mass_kg: float,
) -> tuple[float, ...]:
    """What the cycle perceives in one tick, flat: ``(f_rep, f_goal, f_env, raw f_h,
    |raw f_h|, f_h saturated at f_max, |f_h|, cos φ)`` with each vector as two numbers,
    in frame C. The body points are the base at ``pose``, frame C's origin ``c`` and the
    person at ``human``."""
    x, y, th = pose
    points = [(x, y, body[4]), (c[0], c[1], 0.05), (human[0], human[1], body[5])]
    rep, goal, f_env = env_forces(obstacles, points, c, th, target, discs, control, attract, force)
    rx, ry = human_force(twist, accel, c_offset, sensor_yaw, wrench, bar_mass_kg)
    hx, hy = saturate_xy(rx, ry, force[7])
    return (
        rep[0], rep[1], goal[0], goal[1], f_env[0], f_env[1], rx, ry, math.hypot(rx, ry),
        hx, hy, math.hypot(hx, hy), cos_angle_xy(hx, hy, goal[0], goal[1]),
    )  # fmt: skip
