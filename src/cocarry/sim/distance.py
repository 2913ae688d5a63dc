"""Exact clearance of the robot, the person and the bar: plain loops over the walls' and
obstacles' edges, compiled with the extra ``fast`` (inside free flight's tick).

The distances are GEOS's, to the last bit, as ``shapely.distance`` gives them for a point
or a segment against the arena's boundary ring and the obstacles' union: the distance from
a point to an edge is taken from the foot of the perpendicular's parameter along the edge
(an end point's distance when the foot falls outside, else the perpendicular's length from
the cross product), two segments that cross are at distance zero, and anything inside an
obstacle is at distance zero. The same arithmetic in the same order gives the same
doubles; ``tests/sim/test_distance.py`` holds it to GEOS on thousands of poses.

Whether a point lies inside an obstacle, or the bar crosses one's edge, GEOS decides with
exact predicates; the loops decide with rounded arithmetic, which agrees wherever a body
is more than a rounding error from an obstacle's edge. Closer than :data:`AMBIGUOUS_M`
(which a simulated body never is: the robot's centre, the person's or the bar's axis
would be inside an obstacle by its radius) :func:`exact_clearance` returns NaN, and the
world asks GEOS.
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

import numpy as np
import shapely

from cocarry.planning.obstacles import ObstacleMap

AMBIGUOUS_M = 1e-9  # nearer an obstacle's edge than this, GEOS's exact predicates decide


def edges(walls: shapely.LinearRing, obstacles: shapely.Geometry | None) -> np.ndarray:
    """The edges to measure against, one row ``(ax, ay, bx, by)`` each, in the order of
    their rings' coordinates: the arena's boundary ring first, then every ring (outer and
    holes) of every polygon in ``obstacles``. Row 0 holds the number of wall edges in its
    first column and is no edge."""
    rings = [np.asarray(walls.coords)]
    if obstacles is not None:
        for polygon in shapely.get_parts(obstacles):
            rings.append(np.asarray(polygon.exterior.coords))
            rings.extend(np.asarray(hole.coords) for hole in polygon.interiors)
    rows = [np.hstack([ring[:-1], ring[1:]]) for ring in rings]
    head = np.zeros((1, 4))
    head[0, 0] = len(rows[0])
    return np.ascontiguousarray(np.vstack([head, *rows]), dtype=np.float64)


@functools.lru_cache(maxsize=16)
def map_edges(obstacles: ObstacleMap) -> np.ndarray:
    """:func:`edges` of a map's arena and obstacles, kept for the maps last asked about
    (the episodes of a process share theirs) and read-only."""
    rows = edges(obstacles.arena.exterior, obstacles.union if obstacles.polygons else None)
    rows.flags.writeable = False
    return rows


def point_edge(px, py, ax, ay, bx, by):
    """Distance from ``(px, py)`` to the segment from ``(ax, ay)`` to ``(bx, by)``."""
    if ax == bx and ay == by:
        return math.sqrt((px - ax) * (px - ax) + (py - ay) * (py - ay))
    ex, ey = bx - ax, by - ay
    length2 = ex * ex + ey * ey
    along = ((px - ax) * ex + (py - ay) * ey) / length2
    if along <= 0.0:
        return math.sqrt((px - ax) * (px - ax) + (py - ay) * (py - ay))
    if along >= 1.0:
        return math.sqrt((px - bx) * (px - bx) + (py - by) * (py - by))
    cross = ((ay - py) * ex - (ax - px) * ey) / length2
    return abs(cross) * math.sqrt(length2)


def edge_edge(ax, ay, bx, by, cx, cy, dx, dy):
    """Distance between the segments ``(a, b)`` (a wall's or obstacle's edge) and ``(c,
    d)``: zero where they cross, else the nearest of the four end points to the other."""
    if ax == bx and ay == by:
        return point_edge(ax, ay, cx, cy, dx, dy)
    if cx == dx and cy == dy:
        return point_edge(dx, dy, ax, ay, bx, by)
    apart = (
        max(ax, bx) < min(cx, dx)
        or min(ax, bx) > max(cx, dx)
        or max(ay, by) < min(cy, dy)
        or min(ay, by) > max(cy, dy)
    )
    if not apart:
        denominator = (bx - ax) * (dy - cy) - (by - ay) * (dx - cx)
        if denominator == 0.0:
            apart = True
        else:
            on_ab = ((ay - cy) * (dx - cx) - (ax - cx) * (dy - cy)) / denominator
            on_cd = ((ay - cy) * (bx - ax) - (ax - cx) * (by - ay)) / denominator
            apart = on_ab < 0.0 or on_ab > 1.0 or on_cd < 0.0 or on_cd > 1.0
    if not apart:
        return 0.0
    return min(
        point_edge(ax, ay, cx, cy, dx, dy),
        point_edge(bx, by, cx, cy, dx, dy),
        point_edge(cx, cy, ax, ay, bx, by),
        point_edge(dx, dy, ax, ay, bx, by),
    )


def inside(rows, px, py):
    """Whether ``(px, py)`` lies in an obstacle: an odd number of the obstacles' edges
    (rows after the walls') cross the ray from it towards +x."""
    odd = False
    for k in range(int(rows[0, 0]) + 1, rows.shape[0]):
        ax, ay, bx, by = rows[k, 0], rows[k, 1], rows[k, 2], rows[k, 3]
        if (ay > py) != (by > py) and px < ax + (py - ay) * (bx - ax) / (by - ay):
            odd = not odd
    return odd


class Radii(NamedTuple):
    """The bodies' radii (m)."""

    robot: float
    human: float
    bar: float


def exact_clearance(rows, robot_at, person_at, near, far, radii: Radii):
    """Smallest distance (m) from the robot, the person and the bar from ``near`` to
    ``far`` (points, map frame) to any wall or obstacle (``rows``, from :func:`edges`),
    less each one's radius; NaN where a body is within :data:`AMBIGUOUS_M` of an
    obstacle's edge."""
    rx, ry = robot_at
    bx, by = person_at
    nx, ny = near
    hx, hy = far
    walls = int(rows[0, 0])
    robot = person = bar = math.inf
    for k in range(1, rows.shape[0]):
        if k == walls + 1:  # the walls' edges done: is any body at an obstacle's edge?
            wall_robot, wall_person, wall_bar = robot, person, bar
            robot = person = bar = math.inf
        ax, ay, ex, ey = rows[k, 0], rows[k, 1], rows[k, 2], rows[k, 3]
        robot = min(robot, point_edge(rx, ry, ax, ay, ex, ey))
        person = min(person, point_edge(bx, by, ax, ay, ex, ey))
        bar = min(bar, edge_edge(ax, ay, ex, ey, nx, ny, hx, hy))
    if rows.shape[0] > walls + 1:
        if min(robot, person, bar) < AMBIGUOUS_M:
            return math.nan
        if inside(rows, rx, ry):  # inside an obstacle: touching it
            robot = 0.0
        if inside(rows, bx, by):
            person = 0.0
        if inside(rows, nx, ny) or inside(rows, hx, hy):
            bar = 0.0
        robot, person, bar = (
            min(robot, wall_robot), min(person, wall_person), min(bar, wall_bar)
        )  # fmt: skip
    return min(robot - radii.robot, person - radii.human, bar - radii.bar)
