"""The robot gives way to a person who keeps steering against its route."""

import pytest
import shapely

from cocarry import PIACycle
from cocarry.events import EventKind
from cocarry.experiments.batches.stress import draw_buildings
from cocarry.experiments.episode.loop import run_episode
from cocarry.humans import get_profile
from cocarry.model.roles import RolePair
from cocarry.planning import ObstacleMap, box
from cocarry.scenarios import load_scenario
from cocarry.types import IntentionKind

# a wall across with two gaps of 2.6 m: y 2.0-4.6, on the way, and y 5.4-8, above it
GAP = ObstacleMap((0, 0, 12, 8), [box(6.0, 1.0, 0.2, 2.0), box(6.0, 5.0, 0.2, 0.8)])


def _cycle_with_a_route() -> PIACycle:
    cycle = PIACycle(GAP, goal=(10.0, 2.5))
    cycle.navigator.follow((), 0.0, (2.0, 2.5), [])
    return cycle


def _count(cycle, roles, ticks, t0=0.0):
    events = []
    for k in range(ticks):
        cycle.recovery.negotiation.update(0.01, (2.0, 2.5), roles, t0 + k * 0.01, events)
    return events


def test_twenty_seconds_of_opposition_make_the_robot_give_way_at_the_routes_narrowest():
    cycle = _cycle_with_a_route()
    assert _count(cycle, RolePair.OPPOSED, 1999) == []  # 19.99 s
    events = _count(cycle, RolePair.OPPOSED, 1, t0=19.99)  # the 2000th tick: 20 s
    assert [e.kind for e in events] == [EventKind.GAVE_WAY]
    (refusal,) = cycle.intentions.active
    assert refusal.kind is IntentionKind.ROUTE_NOT_ALLOWED
    x, y, r = refusal.disc
    # the route's narrowest place within 6 m: the lower gap at x = 6 (1.3 m to each jamb
    # from its middle, less where the route passes off it)
    assert x == pytest.approx(6.0, abs=0.15) and 2.0 < y < 4.6
    assert 1.1 <= r <= 1.31
    assert refusal.t_end == pytest.approx(19.99 + 60.0)  # as long as a pressed one
    assert cycle.recovery.negotiation.opposed_s == 0.0 and cycle.recovery.negotiation.given == 1


def test_a_route_to_where_the_bar_turns_into_line_is_searched_on_in_line():
    # a wall across at x = 6 with one gap of 1.1 m (y 2.0-3.1), which only the pair in
    # line passes; side by side the route ends 2 m on, at (4, 2.55), where the bar turns
    narrow = ObstacleMap((0, 0, 12, 8), [box(6.0, 1.0, 0.2, 2.0), box(6.0, 5.55, 0.2, 4.9)])
    cycle = PIACycle(narrow, goal=(10.0, 2.55))
    cycle.navigator.follow((), 0.0, (2.0, 2.55), [], (4.0, 2.55))
    assert cycle.navigator.route.length_m == pytest.approx(2.0, abs=0.1)
    # from 1 m on to the route's end the place is open (its disc reaches the pair): none
    assert cycle.navigator.narrowest_ahead(2.0, 2.55) is None
    x, y, r = cycle.navigator.narrowest_ahead(2.0, 2.55, then_in_line=True)
    assert x == pytest.approx(6.0, abs=0.15) and 2.0 < y < 3.1  # the gap, 4 m on
    assert r == pytest.approx(0.55, abs=0.06)  # half its width (above the 0.3 m least)


def test_a_tick_not_opposed_takes_back_half_its_time_and_a_replan_starts_afresh():
    cycle = _cycle_with_a_route()
    _count(cycle, RolePair.OPPOSED, 1000)  # 10 s
    _count(cycle, RolePair.TOGETHER, 400)  # takes back 2 s
    assert cycle.recovery.negotiation.opposed_s == pytest.approx(8.0)
    assert _count(cycle, RolePair.OPPOSED, 1199) == []  # 19.99 s
    assert len(_count(cycle, RolePair.OPPOSED, 1)) == 1
    cycle.recovery.negotiation.reset()
    _count(cycle, RolePair.OPPOSED, 1500)
    cycle.navigator.route_switches += 1  # the person got their way: the count starts again
    _count(cycle, RolePair.OPPOSED, 1)
    assert cycle.recovery.negotiation.opposed_s == pytest.approx(0.01)


def test_while_the_robot_backs_off_nothing_is_taken_back():
    """A back-off between bouts of opposition: the person going along with it takes
    nothing back from the count, their opposition to it still counts; after it, ticks
    not opposed take back half their time again."""
    cycle = _cycle_with_a_route()
    recovery, negotiation = cycle.recovery, cycle.recovery.negotiation

    def ticks(roles, n, t0):
        for k in range(n):
            recovery.negotiate(0.01, (2.0, 2.5), roles, t0 + k * 0.01, [], heading=0.0)

    ticks(RolePair.OPPOSED, 800, 0.0)  # 8 s
    recovery.waypoint = (1.2, 2.5)  # a back-off is on
    ticks(RolePair.TOGETHER, 300, 8.0)
    assert negotiation.opposed_s == pytest.approx(8.0)
    ticks(RolePair.OPPOSED, 100, 11.0)
    assert negotiation.opposed_s == pytest.approx(9.0)
    recovery.waypoint = None  # over: the route again
    ticks(RolePair.TOGETHER, 200, 12.0)  # takes back 1 s
    assert negotiation.opposed_s == pytest.approx(8.0)
    ticks(RolePair.OPPOSED, 200, 14.0)
    assert negotiation.long_opposed() and negotiation.opposed_s == pytest.approx(10.0)


def test_half_the_count_is_a_long_opposition_a_stall_gives_way_to():
    cycle = _cycle_with_a_route()
    negotiation = cycle.recovery.negotiation
    _count(cycle, RolePair.OPPOSED, 999)
    assert not negotiation.long_opposed()  # 9.99 s of the 20
    _count(cycle, RolePair.OPPOSED, 1)
    assert negotiation.long_opposed()  # 10 s: half


def _round(cycle, turn_rate, seconds, radius=0.5, roles=RolePair.TOGETHER, to_and_fro=False):
    """The robot turning at ``turn_rate`` (rad/s; ``to_and_fro``: a quarter turn one way,
    then back, over and over) with the midpoint on a circle of ``radius`` about
    (2.5, 2.5), its tangent the robot's heading."""
    import math

    events = []
    for k in range(round(seconds * 100)):
        a = turn_rate * k * 0.01
        if to_and_fro:
            a = math.pi / 2 - abs(a % math.pi - math.pi / 2)
        c = (2.5 + radius * math.cos(a), 2.5 + radius * math.sin(a))
        heading = math.atan2(math.sin(a + math.pi / 2), math.cos(a + math.pi / 2))
        cycle.recovery.negotiation.update(0.01, c, roles, k * 0.01, events, heading)
    return events


def test_a_pair_going_round_in_circles_makes_the_robot_give_way():
    # the robot a whole turn round (0.7 rad/s: 9 s), the midpoint on a circle of 0.5 m,
    # the roles never adversarial
    cycle = _cycle_with_a_route()
    assert _round(cycle, 0.7, 8.9) == []
    cycle = _cycle_with_a_route()
    events = _round(cycle, 0.7, 9.1)
    assert [e.kind for e in events] == [EventKind.GAVE_WAY]
    (refusal,) = cycle.intentions.active
    assert refusal.kind is IntentionKind.ROUTE_NOT_ALLOWED
    # turning to and fro for a minute (working a bar out), or held still: no
    assert _round(_cycle_with_a_route(), 0.7, 60.0, to_and_fro=True) == []
    assert _round(_cycle_with_a_route(), 0.0, 60.0) == []
    # round a circle of 1.2 m the midpoint leaves the 1 m one: going somewhere
    assert _round(_cycle_with_a_route(), 0.7, 60.0, radius=1.2) == []
    # without the heading (NaN: not known) no watch
    events = []
    for k in range(3000):
        cycle.recovery.negotiation.update(0.01, (2.5, 2.5), RolePair.TOGETHER, k * 0.01, events)
    assert events == []


def test_round_in_circles_in_the_robots_own_line_is_undone_and_counts_half_a_refusal():
    import math

    from cocarry.model.explicit import ActiveIntention

    cycle = _cycle_with_a_route()
    own = ActiveIntention(IntentionKind.NARROW_PASSAGE, 0.0, math.inf, subgoal=(9.0, 2.5))
    cycle.intentions.active = (own,)  # in line by the robot's own switch (until its sub-goal)
    events = _round(cycle, 0.7, 8.99)  # the whole turn is done on the last tick
    assert [e.kind for e in events] == [EventKind.RECOVERY]
    assert "round in circles: side by side" in events[0].text
    assert cycle.intentions.active == ()  # its switch undone, no way given yet
    negotiation = cycle.recovery.negotiation
    # the turns were no agreement: the count stands at half, a stall gives way at once
    assert negotiation.opposed_s == 10.0 and negotiation.long_opposed()
    # and 10 s more of opposition give way (20 s in all)
    assert _count(cycle, RolePair.OPPOSED, 999, t0=9.0) == []
    assert [e.kind for e in _count(cycle, RolePair.OPPOSED, 1, t0=19.0)] == [EventKind.GAVE_WAY]


def test_out_of_behaviours_with_the_person_against_the_robot_gives_way_instead_of_up():
    """A stall 20 s long, every behaviour tried: with the person read adversarial the
    robot gives way across the route's narrowest place (the lower gap) and goes on, its
    behaviours afresh; read collaborative, it gives up, saying what it tried."""
    from cocarry.types import Pose2D

    for roles, gives_way in ((RolePair.OPPOSED, True), (RolePair.TOGETHER, False)):
        cycle = _cycle_with_a_route()
        recovery = cycle.recovery
        c, pose = (2.0, 2.5), (2.0, 1.78, 0.0)  # in the open, side by side
        recovery.anchor, recovery.since, recovery.tried = c, 0.0, 3
        events = []
        said = recovery.steer(20.0, (c, pose, roles, Pose2D(2.0, 3.22, 0.0)), False, events)
        assert recovery.gave_up is not gives_way
        if gives_way:
            assert [e.kind for e in events] == [EventKind.GAVE_WAY]
            assert said == cycle.navigator.waypoint and recovery.tried == 0
            (refusal,) = cycle.intentions.active
            assert refusal.disc[0] == pytest.approx(6.0, abs=0.15)
        else:
            assert events == []
            assert (
                said == "stuck at (2.00, 2.50): tried back off, other formation, back off further"
            )


def test_with_nothing_left_to_try_a_long_opposition_gives_way_without_waiting():
    """Every behaviour tried, a stall due (4.1 s old: patient with the person, the give-up
    would wait until 6 s), and the person against the route for half the count (10 s): the
    robot gives way now. With less of the count it waits, patient with them."""
    from cocarry.types import Pose2D

    c, pose, person = (2.0, 2.5), (2.0, 1.78, 0.0), Pose2D(2.0, 3.22, 0.0)
    for opposed_s, gives_way in ((10.0, True), (9.9, False)):
        cycle = _cycle_with_a_route()
        recovery = cycle.recovery
        recovery.anchor, recovery.since, recovery.tried, recovery.patient = c, 15.9, 3, True
        recovery.negotiation.opposed_s = opposed_s
        events = []
        said = recovery.steer(20.0, (c, pose, RolePair.OPPOSED, person), False, events)
        assert [e.kind for e in events] == ([EventKind.GAVE_WAY] if gives_way else [])
        assert said == cycle.navigator.waypoint and not recovery.gave_up
        assert recovery.tried == (0 if gives_way else 3)


def test_out_of_behaviours_against_the_only_way_left_the_robot_says_it_is_refused(tmp_path):
    """The same stall where the lower gap is the only way: the robot cannot give way, and
    gives up saying why by name; an episode that ends so reads ``refused``."""
    from cocarry.experiments.episode.progress import ProgressWatch
    from cocarry.params import CycleParams
    from cocarry.types import Pose2D

    walled = ObstacleMap((0, 0, 12, 8), [box(6.0, 1.0, 0.2, 2.0), box(6.0, 6.3, 0.2, 3.4)])
    cycle = PIACycle(walled, goal=(10.0, 2.5))
    cycle.navigator.follow((), 0.0, (2.0, 2.5), [])
    recovery = cycle.recovery
    c, pose = (2.0, 2.5), (2.0, 1.78, 0.0)
    recovery.anchor, recovery.since, recovery.tried = c, 0.0, 3
    events = []
    said = recovery.steer(20.0, (c, pose, RolePair.OPPOSED, Pose2D(2.0, 3.22, 0.0)), False, events)
    tried = "tried back off, other formation, back off further"
    assert said == f"refused at (2.00, 2.50): the person steers against the only way left; {tried}"
    assert events == [] and recovery.gave_up and cycle.intentions.active == ()
    # the episode's watch passes it on as it is, and the episode ends as "refused"
    watch = ProgressWatch(CycleParams(), (10.0, 2.5))
    assert watch.check(20.0, 0.01, c, said) == said
    from cocarry.experiments.episode.loop import Episode

    episode = Episode(load_scenario("paper1"), get_profile("volunteer1"), 0)
    episode.watch.check = lambda *_: said
    assert episode.step() and episode.reason == "refused"
    result = episode.finish()
    assert result.end_reason == "refused" and result.end_detail == said


def test_no_way_given_where_none_would_be_left_or_the_robot_is_no_partner():
    walled = ObstacleMap((0, 0, 12, 8), [box(6.0, 1.0, 0.2, 2.0), box(6.0, 6.3, 0.2, 3.4)])
    cycle = PIACycle(walled, goal=(10.0, 2.5))  # the lower gap is the only way
    cycle.navigator.follow((), 0.0, (2.0, 2.5), [])
    assert _count(cycle, RolePair.OPPOSED, 2000) == []
    assert cycle.intentions.active == ()
    from cocarry import CycleParams, Mode

    teacher = PIACycle(GAP, goal=(10.0, 2.5), params=CycleParams(mode=Mode.TEACHER))
    teacher.navigator.follow((), 0.0, (2.0, 2.5), [])
    assert _count(teacher, RolePair.OPPOSED, 3000) == []


@pytest.fixture(scope="module")
def signed(tmp_path_factory):
    folder = tmp_path_factory.mktemp("buildings")
    (path,) = [p for p in draw_buildings(folder) if p.stem == "building-signed"]
    return path


@pytest.mark.parametrize("buttons", [False, True])
def test_in_the_signed_building_the_person_gets_the_pair_round_in_line(signed, buttons):
    # the sign closes the wide corridor; the only way round is a 1.1 m side way, in line
    text = signed.read_text()
    if buttons:
        text += "buttons_enabled: true\n"
    path = signed.with_name(f"signed-{buttons}.yaml")
    path.write_text(text)
    loaded = load_scenario(path)
    result = run_episode(loaded, get_profile("volunteer1"), 0)
    m = result.metrics
    assert m["success"], m["failure"]
    robot = [e for e in result.events if e["source"] == "robot"]
    if buttons:
        accepted = [e["text"] for e in robot if e["kind"] == EventKind.ACCEPTED]
        assert any("the way left is one for the pair in line" in text for text in accepted)
    else:
        assert [e["kind"] for e in robot].count(EventKind.GAVE_WAY) == 1
    assert any(row["formation"] == "in_line" for row in result.trace)  # the side way
    # the person knows the corridor is closed: after the sign the bar never enters it
    forbidden = loaded.signs[0].forbidden
    seen = next(e["t"] for e in result.events if e["kind"] == EventKind.SAW_SIGN)
    inside = [
        row["t"]
        for row in result.trace
        if row["t"] >= seen and forbidden.contains(shapely.Point(row["c_x"], row["c_y"]))
    ]
    assert inside == []
