"""The collision monitor's slide in :func:`cocarry.control.action.drive`: a base stopped at
an obstacle's corner turns away from it."""

import math

import numpy as np
import pytest

from cocarry import CycleParams
from cocarry.control.action import SLIDE_TURN_RADPS, DriveRule, DriveState, Zones, drive
from cocarry.control.monitor import GridClearance, turn_away
from cocarry.cycle.build import PairBuild
from cocarry.model.pair import PairAt
from cocarry.planning import ObstacleMap, box
from cocarry.types import Formation

PARAMS = CycleParams()
BUILD = PairBuild(PARAMS)
BODY = BUILD.body(Formation.SIDE_BY_SIDE)  # the person on the robot's left
NO_SHORTCUT = GridClearance(np.zeros((100, 100)), 0.0, 0.0, 0.1)  # the monitor looks exactly


def corner_at(bearing: float, gap: float = 0.015) -> ObstacleMap:
    """A 1 m box whose corner is ``gap`` from the surface of the base at (5, 5), in the
    direction ``bearing`` (rad); the box lies beyond the corner, away from the base."""
    r = BODY.robot_radius + gap
    x, y = 5.0 + r * math.cos(bearing), 5.0 + r * math.sin(bearing)
    sx, sy = math.copysign(0.5, math.cos(bearing)), math.copysign(0.5, math.sin(bearing))
    return ObstacleMap((0, 0, 10, 10), [box(x + sx, y + sy, 1.0, 1.0)])


def base_at(theta: float, formation: Formation = Formation.SIDE_BY_SIDE):
    return BUILD.points(5.0, 5.0, theta, formation)


@pytest.mark.parametrize(
    ("bearing", "theta", "v", "expected"),
    [
        (-math.pi / 3, 0.0, 0.3, 1.0),  # ahead on the right: turn left
        (math.pi / 3, 0.0, 0.3, -1.0),  # ahead on the left: turn right
        (-math.pi / 3, math.pi, 0.3, 0.0),  # behind the drive: nothing to turn from
        (-math.pi / 3, math.pi, -0.3, 1.0),  # backing towards it, on the right: left
        (-math.pi / 3, 0.0, 0.0, 0.0),  # no drive: nothing to turn from
    ],
)
def test_the_turn_away_from_the_obstacle_ahead_of_the_drive(bearing, theta, v, expected):
    """By hand: heading 0, the corner at -60°: the drive (1, 0) meets it ahead
    (cos 60° = 0.5 > 0), and on its right (cross (1, 0) × (0.5, -0.87) = -0.87 < 0), so
    the base turns left. Backing at heading π, the drive is (1, 0) again: left again."""
    c, points = base_at(theta)
    obstacles = corner_at(bearing)
    assert turn_away(obstacles, (5.0, 5.0, theta), v, points[0], c, 0.08) == expected


def test_nothing_within_reach_gives_no_turn():
    c, points = base_at(0.0)
    far = corner_at(-math.pi / 3, gap=0.5)
    assert turn_away(far, (5.0, 5.0, 0.0), 0.3, points[0], c, 0.08) == 0.0


def _drive(obstacles, previous, f_des=(40.0, 0.0), formation=Formation.SIDE_BY_SIDE):
    c, points = base_at(0.0, formation)
    body = BUILD.body(formation)
    rule = DriveRule(PARAMS.controller.as_tuple, PARAMS.limits.as_tuple, Zones(0.02, 0.08))
    state = DriveState((0.0, 0.0, 0.0, 0.0, False), previous, 0.01)
    at = PairAt((5.0, 5.0, 0.0), c, (points[2][0], points[2][1]))
    return drive(f_des, state, rule, (0.0, 0.0), 60.0, obstacles, NO_SHORTCUT, at, body)


def test_a_base_stopped_at_a_corner_ahead_turns_away_from_it():
    """A push straight ahead (the controller turns none), the base standing still 1.5 cm
    from a corner ahead on its right (within the 2 cm stop zone): the monitor stops the
    drive, and the base turns left, as fast as the turn's ramp lets it from standing
    (1.5 rad/s² × 0.01 s). Before, it kept the controller's turn, none, and stood there
    (stress seed 1, building000-signed_wide, volunteer3: 9 s against a block's corner)."""
    command = _drive(corner_at(-math.pi / 3), (0.0, 0.0))
    assert command.scale == 0.0 and command.slid
    assert command.v == 0.0
    assert command.omega == pytest.approx(PARAMS.limits.alpha_max_radps2 * 0.01)
    # the ramp goes on to the slide's turn, and no further
    turning = _drive(corner_at(-math.pi / 3), (0.0, 0.39))
    assert turning.v == 0.0 and turning.omega == pytest.approx(SLIDE_TURN_RADPS)


def test_a_corner_on_the_left_turns_the_base_right():
    """In line (side by side the bar would cross the box, on the robot's left)."""
    command = _drive(corner_at(math.pi / 3), (0.0, -0.39), formation=Formation.IN_LINE)
    assert command.slid and command.v == 0.0
    assert command.omega == pytest.approx(-SLIDE_TURN_RADPS)


def test_a_turn_away_faster_than_the_slide_is_the_controllers_own():
    """The controller already turning left at 0.8 rad/s (a push to the left): kept."""
    command = _drive(corner_at(-math.pi / 3), (0.0, 0.8), f_des=(40.0, 40.0))
    assert command.slid and command.v == 0.0
    assert command.omega > SLIDE_TURN_RADPS


def test_the_monitor_sees_a_corner_poking_at_the_bar_between_its_ends():
    """Side by side the bar runs from the grasp (5.25, 5.15) to its far end (5.25, 6.35).
    A diamond's corner 5 cm from its axis at y = 5.9, 3 cm from its surface: a right
    turn at 0.5 rad/s swings the bar into it. By hand: the far end moves at 0.6 m/s, so
    braking needs 0.02 + 0.06 m and more; 0.03 m is none, and the turn is held. (Judged
    by the bar's ends and midpoint alone, the nearest, 0.09 m from the midpoint's disc,
    let the turn on at 0.23 of its speed.) Turning left swings the bar away."""
    from cocarry.control.monitor import monitor_scale

    half = 0.4 / math.sqrt(2)  # a 0.4 m square turned 45°: its corner to its centre
    corner = (5.25 + 0.05, 5.9)
    obstacles = ObstacleMap((0, 0, 10, 10), [box(corner[0] + half, 5.9, 0.4, 0.4, math.pi / 4)])
    c, points = base_at(0.0)
    assert (points[2][0], points[2][1]) == pytest.approx((5.25, 6.35))  # the far end's person
    zones = Zones(0.02, 0.08)
    turn = (0.0, -0.5)
    assert monitor_scale(obstacles, NO_SHORTCUT, (5.0, 5.0, 0.0), turn, points, c, BODY,
                         zones, 0.8) == 0.0  # fmt: skip
    away = (0.0, 0.5)
    assert monitor_scale(obstacles, NO_SHORTCUT, (5.0, 5.0, 0.0), away, points, c, BODY,
                         zones, 0.8) == 1.0  # fmt: skip
