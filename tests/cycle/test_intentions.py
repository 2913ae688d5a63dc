"""Explicit intentions and the robot's own formation switches, over whole episodes."""

import pytest

from cocarry.errors import UnreachableGoalError
from cocarry.experiments.episode.loop import run_episode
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


# two halls joined by a 3 m corridor (x 8-14, y 4-7), and a wide way round below (y 0-2)
HALLS = ObstacleMap(
    (0, 0, 22, 10), [box(11.0, 3.0, 6.0, 2.0), box(11.0, 8.5, 6.0, 3.0)]
)  # fmt: skip


def _halls_cycle():
    from cocarry import PIACycle

    cycle = PIACycle(HALLS, goal=(20.0, 5.5))
    cycle.navigator.follow((), 0.0, (3.0, 5.5), [])
    return cycle


def test_a_press_before_a_refused_corridor_closes_it_at_its_narrowest_not_in_the_hall():
    from cocarry.events import EventKind
    from cocarry.types import IntentionKind

    cycle = _halls_cycle()
    events = []
    assert cycle.intentions.press(IntentionKind.ROUTE_NOT_ALLOWED, 1.0, 3.0, 5.5, events)
    (refusal,) = cycle.intentions.active
    x, y, r = refusal.disc
    # 2 m ahead (the paper's place) is in the hall at x = 5: a route round that disc went
    # on into the corridor; the disc goes to its mouth, as wide as the corridor there
    assert 7.9 <= x <= 9.5 and 4.0 < y < 7.0 and r == pytest.approx(1.5, abs=0.06)
    (accepted,) = [e for e in events if e.kind is EventKind.ACCEPTED]
    assert "across the narrowest place ahead" in accepted.text
    # the way left is the 2 m one below, in line
    assert "(the way left is one for the pair in line)" in accepted.text
    from dataclasses import replace

    from cocarry.model.explicit import apply_intentions
    from cocarry.types import Formation

    env = apply_intentions(cycle.intentions.active, cycle.navigator.goal)
    in_line = replace(env, formation=Formation.IN_LINE)
    route = cycle.navigator.field_for(in_line, own=True).route(3.0, 5.5)
    assert route.points[:, 1].min() < 2.0


def test_a_press_whose_disc_closes_the_way_keeps_the_papers_place():
    from cocarry import PIACycle
    from cocarry.types import IntentionKind

    # paper4's room: a box with a way on either side; the disc 2 m ahead closes the lower
    two_routes = ObstacleMap((0, 0, 7.8, 5.7), [box(3.9, 2.85, 1.6, 1.0)])
    cycle = PIACycle(two_routes, goal=(6.6, 2.85))
    cycle.navigator.follow((), 0.0, (0.9, 2.1), [])
    route = cycle.navigator.route
    events = []
    assert cycle.intentions.press(IntentionKind.ROUTE_NOT_ALLOWED, 1.0, 0.9, 2.1, events)
    (refusal,) = cycle.intentions.active
    expected = route.point_at(route.progress(0.9, 2.1) + 2.0)
    assert refusal.disc == pytest.approx((*expected, 0.3))


def test_a_narrow_passage_running_out_where_the_bar_cannot_turn_lasts_on():
    from cocarry.model.explicit import ActiveIntention
    from cocarry.types import IntentionKind

    cycle = _halls_cycle()
    mine = cycle.intentions
    passage = ActiveIntention(IntentionKind.NARROW_PASSAGE, 0.0, 5.0, subgoal=(15.0, 5.5))
    mine.active = (passage,)
    events = []
    mine._expire(5.0, 11.0, 5.5, events)  # in the corridor: 1.5 m of room, 1.59 m to turn
    (kept,) = mine.active
    assert kept.t_end == pytest.approx(6.0) and events == []
    mine._expire(6.0, 3.0, 5.5, events)  # in the hall: room to turn, it runs out
    assert mine.active == () and [e.text for e in events] == ["expired narrow_passage"]


def test_refusing_the_way_a_narrow_passage_goes_ends_the_passage():
    from cocarry.model.explicit import ActiveIntention
    from cocarry.types import IntentionKind

    cycle = _halls_cycle()
    mine = cycle.intentions
    through = ActiveIntention(IntentionKind.NARROW_PASSAGE, 0.0, 25.0, subgoal=(8.5, 5.5))
    mine.active = (through,)
    cycle.navigator.follow(mine.active, 0.0, (3.0, 5.5), [])
    events = []
    assert mine.press(IntentionKind.ROUTE_NOT_ALLOWED, 1.0, 3.0, 5.5, events)
    assert [i.kind for i in mine.active] == [IntentionKind.ROUTE_NOT_ALLOWED]
    assert "(ending the narrow passage through it)" in events[-1].text


def test_in_line_the_waypoint_moves_so_that_robot_and_person_straddle_the_route():
    import math

    from cocarry import PIACycle

    nav = PIACycle(HALLS, goal=(20.0, 5.5)).navigator
    # the robot heading +y at (9.15, 3.35): the midpoint 0.35 m behind and 0.15 m to its
    # left, (9.0, 3.0); the waypoint moves 0.075 m to the robot's left (-x)
    theta = math.pi / 2
    c = (9.0, 3.0)
    lead = (c[0] + 0.35 * math.cos(theta) + 0.15 * math.sin(theta),
            c[1] + 0.35 * math.sin(theta) - 0.15 * math.cos(theta))  # fmt: skip
    assert lead == pytest.approx((9.15, 3.35))
    assert nav.between_the_bodies((9.0, 5.0), c, lead) == pytest.approx((8.925, 5.0))
    # heading +x from (3.35, 1.85): to its left is +y
    assert nav.between_the_bodies((6.0, 2.0), (3.0, 2.0), (3.35, 1.85)) == pytest.approx(
        (6.0, 2.075)
    )


@pytest.mark.parametrize("human", ["volunteer1", "volunteer3"])
def test_through_the_persons_passage_the_robot_at_the_front_picks_the_waypoint(human):
    # in line at the person's asking, the waypoint is picked from the robot, as on its own
    # switch: from the bar's midpoint, half a bar behind it, the waypoint came to 0.9 m
    # ahead of the robot on average, at times behind it, and the pair dithered in
    # pressed passages of the stress suite's buildings (stalls of 13-17 s)
    import math

    from cocarry.experiments.episode.loop import Episode
    from cocarry.types import Formation, IntentionKind

    episode = Episode(parse_scenario(CLOSED_ABOVE, "closed-above"), get_profile(human), 0)
    ahead = []
    while not episode.step():
        info, robot = episode.info, episode.state.robot
        pressed = any(a.kind is IntentionKind.NARROW_PASSAGE for a in info.intentions)
        if pressed and info.formation is Formation.IN_LINE:
            wx, wy = info.waypoint
            dx, dy = wx - robot.x, wy - robot.y
            ahead.append(dx * math.cos(robot.theta) + dy * math.sin(robot.theta))
    assert episode.reason == "goal reached"
    assert len(ahead) > 300  # through the gap in line
    assert min(ahead) > 0.1 and sum(ahead) / len(ahead) > 1.1
