"""Working the bar out of a tangle (``cocarry.cycle.maneuver``), and the collision
monitor judging a command by where the person actually stands."""

import math

import numpy as np
import pytest

from cocarry.control.action import Zones
from cocarry.control.monitor import GridClearance, monitor_scale, moved_with
from cocarry.cycle.build import PairBuild
from cocarry.cycle.maneuver import Maneuver, MonitorRule, Move, _after, _runs, way_out
from cocarry.model.pair import PairAt, points_at
from cocarry.params import CycleParams
from cocarry.planning import ObstacleMap, box
from cocarry.planning.grid import rasterise
from cocarry.planning.route import Route
from cocarry.types import Formation


def test_points_carried_along_move_as_one_with_the_robot():
    # a quarter turn left about the base at (1, 0), then 1 m on: (2, 0) goes to (1, 1) + ...
    points = [(2.0, 0.0, 0.25), (1.0, 0.5, 0.05)]
    moved, c = moved_with(points, (1.5, 0.0), (1.0, 0.0, 0.0), (1.0, 1.0, math.pi / 2))
    assert moved[0] == pytest.approx((1.0, 2.0, 0.25))  # 1 m ahead of the base: now up
    assert moved[1] == pytest.approx((0.5, 1.0, 0.05))  # 0.5 m to its left: now to -x
    assert c == pytest.approx((1.0, 1.5))


def test_a_person_standing_short_of_the_slot_by_a_box_may_turn_away_from_it():
    """The person stands 1.5 cm from a box (within the stop zone), 0.35 m short of where
    the formation's slot would put them (inside the box). A small turn that carries them
    away from it is allowed; judged by the slot, the person 'closed in' (the slot is in
    the box) however the robot moved, and the robot froze (the stress suite's tangled
    starts). A turn that carries them into it is still held."""
    build = PairBuild(CycleParams())
    body = build.body(Formation.SIDE_BY_SIDE)
    pose = (5.0, 5.0, 0.0)
    c, slot = build.points(*pose, Formation.SIDE_BY_SIDE)
    person = (slot[2][0] - 0.35, slot[2][1])  # to the robot's left, 0.35 m short of the slot
    face = person[0] + 0.25 + 0.015
    obstacles = ObstacleMap((0, 0, 10, 10), [box(face + 0.5, 6.35, 1.0, 2.0)])
    grid = GridClearance(np.zeros((100, 100)), 0.0, 0.0, 0.1)  # no shortcut: look exactly
    here = points_at(PairAt(pose, c, person), body)
    zones = Zones(0.02, 0.08)
    away = (0.1 * 0.75, 0.1)  # left, about the pivot 0.75 m to the left: the person swings back
    assert monitor_scale(obstacles, grid, pose, away, here, c, body, zones, 0.8) > 0.0
    into = (-0.1 * 0.75, -0.1)  # right: the person swings ahead, into the box
    assert monitor_scale(obstacles, grid, pose, into, here, c, body, zones, 0.8) == 0.0


def test_moves_are_joined_into_runs_and_made_about_the_steering_pivot():
    step, turn = Move(straight=-0.1), Move(turn=math.radians(15))
    assert _runs([step, step, turn, turn, step]) == [
        Move(straight=-0.2),
        Move(turn=math.radians(30)),
        Move(straight=-0.1),
    ]
    # a quarter turn left about a pivot 0.75 m to the robot's left: the base swings back
    x, y, th = _after((0.0, 0.0, 0.0), Move(turn=math.pi / 2), 0.75)
    assert (x, y, th) == pytest.approx((0.75, 0.75, math.pi / 2))


def test_the_way_out_of_a_corner_is_found_and_every_move_keeps_the_pair_clear():
    """Side by side, facing a wall 0.45 m ahead of the base with a box at the robot's
    right and the route behind: the way out is moves back and turns, each clear."""
    p = CycleParams()
    build = PairBuild(p)
    body = build.body(Formation.SIDE_BY_SIDE)
    obstacles = ObstacleMap(
        (0, 0, 10, 8), [box(6.0, 4.5, 0.6, 6.0), box(5.0, 3.2, 1.6, 0.4)]
    )  # a wall ahead (x 5.7..6.3), a box along the right (y 3.0..3.4)
    grid = rasterise(obstacles, p.planner.resolution_m)
    pose = (5.0, 3.9, 0.0)
    c, points = build.points(*pose, Formation.SIDE_BY_SIDE)
    route = Route.from_points(np.array([[5.25, 4.65], [3.0, 4.65], [1.0, 4.65]]))  # behind
    steering = build.control_offset(Formation.SIDE_BY_SIDE)
    rule = MonitorRule(Zones(p.stop_zone_m, p.slow_zone_m), p.limits.accel_max_mps2, steering[1])
    moves = way_out(obstacles, grid, body, rule, (pose, c, points), route, p.geometry.turn_room_m)
    assert moves and any(m.turn for m in moves)
    at = pose
    for move in moves:  # replayed in steps: every pose on the way clear
        n = max(1, round(abs(move.straight) / 0.1 + abs(move.turn) / math.radians(15)))
        for _ in range(n):
            at = _after(at, Move(move.straight / n, move.turn / n), steering[1])
            mid, bodies = build.points(*at, Formation.SIDE_BY_SIDE)
            for x, y, r in bodies:
                assert grid.clearance_along(np.array([[x, y]]))[0] > r - grid.resolution_m
    facing = abs(math.remainder(at[2] - math.pi, math.tau))
    assert facing < math.radians(30) or grid.clearance_along(np.array([mid]))[0] >= 1.5


def test_a_maneuver_plays_its_moves_back_as_waypoints_from_the_pose_it_is_at():
    m = Maneuver([Move(straight=-0.3), Move(turn=math.pi / 2)], (0.0, 0.0, 0.0), (0.25, 0.75))
    assert m.waypoint((0.0, 0.0, 0.0)) == pytest.approx((0.25 - 0.6, 0.75))  # straight back
    assert m.waypoint((-0.28, 0.0, 0.0)) == pytest.approx((0.25 - 0.28, 0.75 + 0.6))  # turn left
    assert m.waypoint((-0.28, 0.0, math.pi / 2 - 0.01)) is None and m.done


TANGLED = """name: tangled
description: >-
  the stress suite's layout036-boxes at seed 3: near the goal the pair is pressed
  against a box, and a back-off's turn sweeps the bar into it
arena: {width: 7.751, height: 6.704}
start: {robot: [1.000, 2.440, 0.000]}
goal: [6.551, 2.426]
time_limit_s: 150
obstacles:
  - {type: rectangle, center: [5.236, 3.839], size: [0.308, 0.619], yaw: 0.694}
  - {type: rectangle, center: [3.180, 1.434], size: [0.422, 0.726], yaw: 0.754}
  - {type: rectangle, center: [3.766, 2.114], size: [0.484, 0.664], yaw: 2.386}
  - {type: rectangle, center: [2.298, 1.339], size: [0.404, 0.967], yaw: -2.978}
"""


def test_a_tangled_pair_works_the_bar_out_and_arrives():
    """Without working the bar out, the back-offs turn the bar into the box, and the robot
    gives up at 38 s ("stuck at (6.10, 3.87)", one collision); with it, 0.1 m straight
    back or ahead gets the pair clear, and it arrives. (Ahead since the stopped base
    turns away from the box it faces: arrived at 19.3 s, not 31.9 s.)"""

    from cocarry.experiments.episode.loop import run_episode
    from cocarry.humans import get_profile
    from cocarry.scenarios import parse_scenario

    loaded = parse_scenario(TANGLED, "tangled")
    r = run_episode(loaded, get_profile("volunteer1"), 0)
    assert r.metrics["success"], r.metrics["failure"]
    assert r.metrics["collisions"] == 0
    worked = [e["text"] for e in r.events if "work the bar out" in str(e["text"])]
    assert len(worked) == 1 and worked[0].startswith("recovery: work the bar out: 0.1 m ")
