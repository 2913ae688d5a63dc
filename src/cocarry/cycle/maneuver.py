"""Working the bar out of a tangle: back along the bar, turn where there is room, then go.

A pair wedged among boxes cannot simply drive to a place with more room: the turn on the
way sweeps the bar or the person into what holds them (the stress suite's cluttered
corners). People get a table out of a corner by moves of the whole table: straight back
or ahead along it, and turns where it fits. :func:`way_out` searches those moves for the
pair as it stands (the robot's pose, the bodies where they are sensed), on a lattice of
:data:`STEP_M` and :data:`TURN_RAD`, until the pair is on its route and facing along it,
or has room to turn freely. The moves are those the cycle's controller makes of a
waypoint: straight, with the waypoint on the robot's heading line, or a turn about the
steering pivot (the point ``pivot_y`` to the robot's left that pivot compensation turns
about), with the waypoint square to the heading. :class:`Maneuver` plays them back, one
waypoint a tick, from the pose the pair is actually at.

Each move is one the collision monitor lets start (its own judgement,
:func:`~cocarry.control.monitor.monitor_scale`, on the move's twist), and leaves the
bodies and the whole bar clear; the search is bounded (:data:`MAX_STATES`,
:data:`REACH_M`) and finds nothing when nothing within reach gets the pair out.
"""

from __future__ import annotations

import heapq
import math
from typing import NamedTuple

from cocarry.control.action import Zones
from cocarry.control.monitor import (
    GridClearance,
    clear_on_grid,
    clearance,
    monitor_scale,
    with_bar,
)
from cocarry.cycle.build import PairBuild
from cocarry.model.pair import Body, body_points
from cocarry.planning.grid import OccupancyGrid
from cocarry.planning.route import Route
from cocarry.types import Formation

XY = tuple[float, float]
Pose = tuple[float, float, float]

STEP_M = 0.1  # a straight move
_CLEAR_M = 0.01  # what every part keeps from obstacles after each move
TURN_RAD = math.radians(15.0)  # a turn
REACH_M = 2.0  # how far from where it stands the bar's midpoint may go
MAX_STATES = 2000  # poses looked at, at most (a few tenths of a second)
_ON_ROUTE_M = 0.25  # the bar's midpoint this near the route ...
_ALONG_RAD = math.radians(25.0)  # ... and the robot facing along it: out
_TURN_COST = 1.5  # a turn costs as much as this many straight steps (it sweeps the person)
_BACK_COST = 1.2  # a step back costs this many forward ones (the person walks backwards)


class Move(NamedTuple):
    """One move of the whole pair: ``straight`` metres along the heading (negative: back),
    or a ``turn`` in radians about the steering pivot (positive: to the left)."""

    straight: float = 0.0
    turn: float = 0.0


def _frame(pose: Pose, point: XY) -> XY:
    x, y, th = pose
    ct, st = math.cos(th), math.sin(th)
    return x + ct * point[0] - st * point[1], y + st * point[0] + ct * point[1]


def _after(pose: Pose, move: Move, pivot_y: float) -> Pose:
    x, y, th = pose
    if move.straight:
        return x + move.straight * math.cos(th), y + move.straight * math.sin(th), th
    px, py = _frame(pose, (0.0, pivot_y))
    ca, sa = math.cos(move.turn), math.sin(move.turn)
    dx, dy = x - px, y - py
    return px + ca * dx - sa * dy, py + sa * dx + ca * dy, th + move.turn


class _Monitor:
    """The collision monitor's say on a move: whether it lets the move start from a pose
    (:func:`~cocarry.control.monitor.monitor_scale` above 0, for the move's twist), and
    whether the pair stands clear of everything there."""

    V, OMEGA = 0.2, 0.3  # the twist a move is judged at (m/s, rad/s)

    def __init__(self, obstacles, grid: OccupancyGrid, body: Body, rule: MonitorRule) -> None:
        self.obstacles, self.body, self.rule = obstacles, body, rule
        self.grid = GridClearance(grid.clearance_m, grid.x0, grid.y0, grid.resolution_m)
        self._occupancy = grid

    def lets(self, pose: Pose, move: Move, at: tuple[XY, list] | None = None) -> bool:
        """Whether the monitor lets ``move`` start at ``pose``; ``at``: frame C's origin
        and the body points there as sensed (else as the formation puts them)."""
        c, points = body_points(*pose, self.body) if at is None else at
        if move.straight:
            twist = (math.copysign(self.V, move.straight), 0.0)
        else:
            omega = math.copysign(self.OMEGA, move.turn)
            twist = (omega * self.rule.pivot_y, omega)
        scale = monitor_scale(
            self.obstacles, self.grid, pose, twist, points, c, self.body, self.rule.zones,
            self.rule.accel,
        )  # fmt: skip
        return scale > 0.0

    def clear(self, pose: Pose) -> bool:
        """Whether the pair stands clear of obstacles at ``pose``: its bodies, and the bar
        all along (a box's corner between the bar's ends is what a turn hits)."""
        c, points = body_points(*pose, self.body)
        here = with_bar(points, pose[0], pose[1], pose[2], c, self.body)
        (gx, gy, _), (fx, fy, _) = here[-2], here[-1]
        bar = [(gx + k / 8 * (fx - gx), gy + k / 8 * (fy - gy), 0.03) for k in range(1, 8)]
        everything = here + bar
        if clear_on_grid(everything, _CLEAR_M, self.grid):
            return True
        return clearance(self.obstacles, everything, c, 0.2) > _CLEAR_M

    def free_turn(self, pose: Pose, turn_room: float) -> bool:
        """Room for the whole pair to turn about its midpoint."""
        c, _ = body_points(pose[0], pose[1], pose[2], self.body)
        row, col = self._occupancy.cell_of(*c)
        return float(self._occupancy.clearance_m[row, col]) >= turn_room


class MonitorRule(NamedTuple):
    """What the monitor's judgement of a move takes: its zones, the braking limit, and the
    steering pivot's lateral offset (what a turn's twist drives at)."""

    zones: Zones
    accel: float
    pivot_y: float


def _on_route(pose: Pose, mid: XY, route: Route, from_s: float = -math.inf) -> bool:
    """Whether the bar's midpoint is on ``route``, at least as far along as ``from_s``,
    and the robot faces along it."""
    s = route.progress(*mid)
    x, y = route.point_at(s)
    if math.dist((x, y), mid) > _ON_ROUTE_M or s >= route.length_m - 0.05 or s < from_s:
        return False
    ax, ay = route.point_at(s + 0.5)
    along = math.atan2(ay - y, ax - x)
    return abs(math.remainder(along - pose[2], math.tau)) <= _ALONG_RAD


MOVES = (
    (Move(straight=STEP_M), 1.0),
    (Move(straight=-STEP_M), _BACK_COST),
    (Move(turn=TURN_RAD), _TURN_COST),
    (Move(turn=-TURN_RAD), _TURN_COST),
)


def way_out(
    obstacles,
    grid: OccupancyGrid,
    body: Body,
    rule: MonitorRule,
    start: tuple[Pose, XY, list],
    route: Route | None,
    turn_room: float,
    through_m: float = 0.0,
) -> list[Move]:
    """The cheapest moves from the pair as it stands (``start``: the robot's pose, frame
    C's origin and the body points as sensed) that bring it onto ``route`` facing along
    it, or to ``turn_room`` of clearance about its midpoint, each move one the collision
    monitor lets start (see the module); joined into runs (three steps back: one move of
    0.3 m back). Empty when none is found within the search's reach. ``body`` is the
    pair's build in its formation. ``through_m``: in a passage, out is only on the route
    that much further along it (room to turn is not what a passage offers)."""
    monitor = _Monitor(obstacles, grid, body, rule)
    pose, c0, points0 = start

    def mid_of(p: Pose) -> XY:
        return body_points(p[0], p[1], p[2], body)[0]

    from_s = -math.inf if route is None or not through_m else route.progress(*c0) + through_m

    def out(p: Pose) -> bool:
        on = route is not None and _on_route(p, mid_of(p), route, from_s)
        return on or (not through_m and monitor.free_turn(p, turn_room))

    def key(p: Pose) -> tuple[int, int, int]:
        mid = mid_of(p)
        return (round(mid[0] / STEP_M), round(mid[1] / STEP_M), round(p[2] / TURN_RAD))

    frontier: list[tuple[float, int, Pose]] = [(0.0, 0, pose)]
    came: dict[tuple[int, int, int], tuple[tuple[int, int, int] | None, Move | None]] = {
        key(pose): (None, None)
    }
    count = 0
    while frontier and count < MAX_STATES:
        cost, _, p = heapq.heappop(frontier)
        count += 1
        if count > 1 and out(p):
            return _runs(_path(came, key(p)))
        at = (c0, points0) if count == 1 else None  # where it stands: as sensed
        for move, step_cost in MOVES:
            q = _after(p, move, rule.pivot_y)
            k = key(q)
            if k in came or math.dist(mid_of(q), c0) > REACH_M:
                continue
            if not (monitor.lets(p, move, at) and monitor.clear(q)):
                continue
            came[k] = (key(p), move)
            heapq.heappush(frontier, (cost + step_cost, len(came), q))
    return []


def _path(came: dict, last: tuple[int, int, int]) -> list[Move]:
    moves = []
    while True:
        before, move = came[last]
        if move is None:
            return moves[::-1]
        moves.append(move)
        last = before


def _runs(moves: list[Move]) -> list[Move]:
    runs: list[Move] = []
    for m in moves:
        if runs and (runs[-1].straight * m.straight > 0 or runs[-1].turn * m.turn > 0):
            last = runs[-1]
            runs[-1] = Move(last.straight + m.straight, last.turn + m.turn)
        else:
            runs.append(m)
    return runs


class Maneuver:
    """The moves of :func:`way_out` played back: the waypoint for the steering point each
    tick, from the pose the pair is at; done when the last move is made."""

    LEAD_M = 0.6  # how far from the steering point its waypoint is put

    def __init__(self, moves: list[Move], pose: Pose, steering: XY) -> None:
        self.moves = list(moves)
        self.steering = steering
        self.from_pose = pose  # where the move on began

    @property
    def done(self) -> bool:
        return not self.moves

    def waypoint(self, pose: Pose) -> XY | None:
        """Where the steering point is pulled this tick; None once every move is made."""
        while self.moves and self._made(self.moves[0], pose):
            self.moves.pop(0)
            self.from_pose = pose
        if not self.moves:
            return None
        move = self.moves[0]
        sx, sy = _frame(pose, self.steering)
        th = pose[2]
        if move.straight:
            lead = math.copysign(self.LEAD_M, move.straight)
            return sx + lead * math.cos(th), sy + lead * math.sin(th)
        side = math.copysign(self.LEAD_M, move.turn)  # square to the heading: a turn
        return sx - side * math.sin(th), sy + side * math.cos(th)

    def _made(self, move: Move, pose: Pose) -> bool:
        x0, y0, th0 = self.from_pose
        if move.straight:
            along = (pose[0] - x0) * math.cos(th0) + (pose[1] - y0) * math.sin(th0)
            return along * math.copysign(1.0, move.straight) >= abs(move.straight) - 0.03
        turned = math.remainder(pose[2] - th0, math.tau)
        return turned * math.copysign(1.0, move.turn) >= abs(move.turn) - math.radians(3.0)


def said_of(move: Move) -> str:
    """A move as the event says it: "0.3 m back", "45° left"."""
    if move.straight:
        return f"{abs(move.straight):.1f} m {'ahead' if move.straight > 0 else 'back'}"
    return f"{math.degrees(abs(move.turn)):.0f}° {'left' if move.turn > 0 else 'right'}"


def held_as(build: PairBuild, pose: tuple[float, float, float], c: XY) -> Formation:
    """The formation the bar is held in, from where its midpoint ``c`` is about the robot
    at ``pose``: the one whose midpoint is nearer."""
    dx, dy = c[0] - pose[0], c[1] - pose[1]
    ct, st = math.cos(pose[2]), math.sin(pose[2])
    here = (ct * dx + st * dy, -st * dx + ct * dy)
    return min(Formation, key=lambda f: math.dist(here, build.c_offset(f)))
