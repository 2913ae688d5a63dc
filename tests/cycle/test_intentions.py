"""Explicit intentions and the robot's own formation switches, over whole episodes."""

import pytest

from cocarry.errors import UnreachableGoalError
from cocarry.experiments.episode import run_episode
from cocarry.humans import get_profile
from cocarry.planning import ObstacleMap, box
from cocarry.scenarios.loader import parse_scenario

# paper5 with the wide opening walled up: the 1.1 m gap is the only way, in line
CLOSED_ABOVE = """\
name: closed-above
arena: {width: 7.8, height: 5.7}
obstacles:
  - {type: rectangle, center: [3.9, 0.725], size: [0.2, 1.45]}
  - {type: rectangle, center: [3.9, 4.125], size: [0.2, 3.15]}
start: {robot: [1.3, 1.25, 0.0], formation: side_by_side}
goal: [6.6, 2.0]
passages:
  - region: {type: rectangle, center: [3.9, 2.0], size: [0.2, 1.1]}
buttons_enabled: true
time_limit_s: 90
"""


@pytest.mark.parametrize("human", ["volunteer1", "follower"])
def test_a_pressed_passage_replaces_the_robots_own_switch_and_nothing_of_it_survives(human):
    # the robot plans its own switch into line ahead; the person presses "narrow passage"
    # before the pair gets there. Once through, the robot used to head back to its old
    # switch point, behind the pair, and stop: "no route ... to goal (2.23, 1.98)"
    loaded = parse_scenario(CLOSED_ABOVE, "closed-above")
    result = run_episode(loaded, get_profile(human), 0)
    texts = [e["text"] for e in result.events if e["source"] == "robot"]
    assert texts[0].startswith("formation switch: in line ahead")
    assert any(t.startswith("accepted narrow_passage") for t in texts)
    assert "completed narrow_passage" in texts
    assert result.end_reason == "goal reached", result.metrics["failure"]
    assert not any("no route" in t for t in texts)


def test_no_route_by_way_of_an_internal_point_names_the_task_goal():
    from cocarry import PIACycle

    # a walled room round (3, 3), 3.6 m inside: room to stand, reached from nowhere
    ring = [box(3.0, 4.9, 4.0, 0.2), box(3.0, 1.1, 4.0, 0.2), box(1.1, 3.0, 0.2, 4.0),
            box(4.9, 3.0, 0.2, 4.0)]  # fmt: skip
    cycle = PIACycle(ObstacleMap((0, 0, 12, 8), ring), (10.0, 6.0))
    with pytest.raises(UnreachableGoalError) as err:
        cycle.navigator.follow((), 0.0, (8.0, 5.0), [], goal=(3.0, 3.0))
    text = str(err.value)
    assert "from (8.00, 5.00) to goal (10.00, 6.00)" in text
    assert "by way of (3.00, 3.00)" in text


# an office at the end of a 1.2 m corridor: only the pair in line stands at the goal
OFFICE = """\
name: office
arena: {width: 10.0, height: 6.0}
obstacles:
  - {type: rectangle, center: [8.0, 2.25], size: [4.0, 0.3]}
  - {type: rectangle, center: [8.0, 3.75], size: [4.0, 0.3]}
start: {robot: [1.5, 3.0, 0.0]}
goal: [GOAL, 3.0]
time_limit_s: 90
"""


@pytest.mark.parametrize("goal_x", [8.0, 9.0])
def test_a_goal_only_the_in_line_pair_reaches_is_accepted_and_reached_in_line(goal_x):
    from cocarry.types import Formation

    loaded = parse_scenario(OFFICE.replace("GOAL", str(goal_x)), "office")
    assert loaded.arrival is Formation.IN_LINE
    result = run_episode(loaded, get_profile("volunteer1"), 0)
    assert result.metrics["success"], result.metrics["failure"]
    assert result.trace[-1]["formation"] == "in_line"
    assert result.metrics["collisions"] == 0
