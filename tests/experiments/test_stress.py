"""The stress suite: seeded layouts beyond the paper's rooms, and what it writes."""

import json
import math

import numpy as np
import pytest

from cocarry.experiments.batches.stress import KINDS, cause, draw_buildings, generate, run_stress
from cocarry.experiments.episode.loop import run_episode
from cocarry.humans import get_profile
from cocarry.scenarios import load_scenario, parse_scenario

NARROW_ROOM = """name: narrow-room
arena: {width: 12.0, height: 6.0}
obstacles:
  - {type: rectangle, center: [6.0, 1.2], size: [4.0, 2.4]}
  - {type: rectangle, center: [6.0, 4.75], size: [4.0, 2.5]}
start: {robot: [1.5, 2.5, 0.0]}
goal: [10.5, 3.0]
time_limit_s: 120
"""


def door_room(width: float = 12.756):
    """The grid of layout080-door of ``cocarry stress --seed 0``: two rooms, and between them
    a 1.0 m door (y = 1.742 to 2.745) in a 0.2 m wall at x = 6.22; ``width`` long."""
    from cocarry.planning import ObstacleMap, box, rasterise

    jambs = [box(6.221, 0.871, 0.2, 1.742), box(6.221, 3.896, 0.2, 2.302)]
    return rasterise(ObstacleMap((0.0, 0.0, width, 5.047), jambs), 0.05)


def test_the_generator_is_seeded_and_every_layout_loads(tmp_path):
    first = generate(12, 5, tmp_path / "a")
    again = generate(12, 5, tmp_path / "b")
    other = generate(12, 6, tmp_path / "c")
    assert [p.read_text() for p in first] == [p.read_text() for p in again]
    assert [p.read_text() for p in first] != [p.read_text() for p in other]
    assert {p.stem.split("-")[1] for p in first} == set(KINDS)  # every kind, in turn
    for p in first:
        load_scenario(p)  # valid by construction: the loader accepted each


def test_the_building_maps_are_map_server_maps_the_loader_accepts(tmp_path):
    paths = draw_buildings(tmp_path)
    assert len(paths) == 3
    for p in paths:
        loaded = load_scenario(p)
        assert loaded.grid.occupied.any() and not loaded.grid.occupied.all()
    signed = load_scenario(tmp_path / "building-signed.yaml")
    assert len(signed.signs) == 1


def test_a_failure_cause_drops_what_differs_between_episodes():
    assert cause({"success": True}) == ""
    assert (
        cause({"success": False, "failure": "time limit: force 283 N above the safety limit"})
        == "time limit: force # N above the safety limit"
    )
    assert cause(
        {"success": False, "failure": "no route for 10 s: from (1.00, 2.00) to (3, 4)"}
    ) == ("no route for # s:")
    assert cause({"success": False, "failure": "stuck for 20 s (driving) at (4.46, 2.69)"}) == (
        "stuck for # s (driving)"
    )


def test_a_room_where_only_the_in_line_pair_fits_is_crossed_in_line():
    loaded = parse_scenario(NARROW_ROOM, "narrow-room")
    r = run_episode(loaded, get_profile("volunteer1"), 0)
    assert r.metrics["success"], r.metrics["failure"]
    robot = [e for e in r.events if e["source"] == "robot"]
    ahead = [e for e in robot if e["kind"] == "formation_switch_ahead"]
    switches = [e for e in robot if e["kind"] == "formation_switch"]
    assert ahead[0]["t"] == 0.0  # no side-by-side route from the start: announced at once
    assert 0.0 < switches[0]["t"] < 3.0  # and made at the turning place
    formation = np.array([row["formation"] for row in r.trace])
    x = np.array([row["robot_x"] for row in r.trace])
    assert set(formation[(x > 4.5) & (x < 7.5)]) == {"in_line"}  # across the corridor
    # once it switched, it braked and waited while the bar came round behind it
    first = next(i for i, row in enumerate(r.trace) if row["formation"] == "in_line")
    off_line = [abs(math.remainder(row["arm_yaw"] - math.pi, math.tau)) > 0.35 for row in r.trace]
    turning = r.trace[first : off_line.index(False, first)]  # until the bar is in line
    assert turning[-1]["t"] - turning[0]["t"] > 1.0
    stop_s = abs(turning[0]["v_cmd"]) / 0.8 + 0.05  # braking at the limit, 0.8 m/s²
    braked = [row for row in turning if row["t"] >= turning[0]["t"] + stop_s]
    assert len(braked) > 50  # it waited, standing, for more than half a second
    assert max(abs(row["v_cmd"]) + abs(row["omega_cmd"]) for row in braked) == 0.0


def test_the_never_policy_keeps_the_pair_side_by_side_and_gives_up_without_a_route(tmp_path):
    text = NARROW_ROOM + "params: {planner: {formation_policy: never}}\n"
    r = run_episode(parse_scenario(text, "narrow-never"), get_profile("volunteer1"), 0)
    assert not r.metrics["success"] and r.metrics["end_reason"] == "no route"
    assert r.metrics["failure"].startswith("no route for 10 s: no collision-free route")
    assert r.metrics["time_s"] == pytest.approx(10.0, abs=0.05)  # not the 120 s time limit
    assert r.metrics["formation_switches"] == 0


def test_a_pair_that_stands_still_away_from_the_goal_is_given_up_as_stuck():
    from cocarry.scenarios.loader import builtin_text

    # robot as slave, and the person never pulls: nothing moves
    text = builtin_text("paper2") + "faults:\n  - {kind: let_go, start_s: 0.0}\n"
    r = run_episode(parse_scenario(text, "paper2-let-go"), get_profile("volunteer1"), 0)
    assert r.metrics["end_reason"] == "stuck", r.metrics["failure"]
    assert r.metrics["failure"].startswith("stuck for 20 s (driving) at (")
    assert 20.0 <= r.metrics["time_s"] < 60.0  # 20 s after it last moved: not the time limit
    assert r.metrics["time_stuck_s"] == pytest.approx(17.0, abs=0.05)  # counted from 3 s on


def test_the_progress_watch_moves_its_circle_with_the_pair():
    from cocarry.experiments.episode.progress import ProgressWatch
    from cocarry.params import CycleParams

    watch = ProgressWatch(CycleParams(stuck_give_up_s=2.0, stuck_radius_m=0.3), (10.0, 0.0))
    dt = 0.5
    # creeping 0.1 m every half second: leaves each 0.3 m circle within 2 s, never stuck
    assert not any(watch.check(k * dt, dt, (0.1 * k, 0.0), "") for k in range(40))
    # then standing: stuck 2 s after the last move out of the circle
    ends = [watch.check(20.0 + k * dt, dt, (5.0, 0.0), "") for k in range(6)]
    assert ends[:4] == ["", "", "", ""] and ends[4] == "stuck for 2 s (driving) at (5.00, 0.00)"
    # standing at the goal is arriving, not being stuck
    near = ProgressWatch(CycleParams(stuck_give_up_s=2.0), (0.0, 0.0))
    assert not any(near.check(k * dt, dt, (0.2, 0.0), "") for k in range(20))


def test_stress_writes_the_summary_the_causes_and_the_gallery(tmp_path):
    summary = run_stress(tmp_path, layouts=2, seed=0, buildings=False)
    assert summary["episodes"] == 6 and summary["layouts"] == 2
    on_disk = json.loads((tmp_path / "stress.json").read_text())
    assert on_disk["succeeded"] == summary["succeeded"]
    causes = (tmp_path / "causes.csv").read_text().splitlines()
    assert causes[0] == "cause,episodes" and len(causes) == 1 + len(summary["causes"])
    gallery = (tmp_path / "failures.html").read_text()
    assert gallery.count("<figure>") == summary["episodes"] - summary["succeeded"]
    import csv

    with open(tmp_path / "metrics.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 6
    episodes = [json.loads(p.read_text()) for p in (tmp_path / "episodes").glob("*/*/episode.json")]
    by_run = {(e["scenario"], e["human"]): e for e in episodes}
    stalled = {(s["layout"], s["human"]) for s in summary["stalled_over_10_s"]}
    assert stalled == {
        (r["scenario"].rsplit("/", 1)[-1].removesuffix(".yaml"), r["human"])
        for r in rows
        if float(r["time_stuck_s"]) > 10.0
    }
    for row in rows:  # the stress columns, as each episode has them
        e = by_run[row["scenario"], row["human"]]
        assert row["failure"] == e["failure"] and int(row["recoveries"]) == e["recoveries"]
        assert float(row["time_stuck_s"]) == e["time_stuck_s"]
        assert int(row["formation_switches"]) == e["formation_switches"]


def _recovery(params, grid, goal):
    """A cycle's recovery, with its navigator and intentions, on ``grid``."""
    from cocarry.cycle.intentions import ExplicitIntentions
    from cocarry.cycle.navigator import Navigator
    from cocarry.cycle.recovery import Recovery

    navigator = Navigator(grid, goal, params)
    return Recovery(params, grid, navigator, ExplicitIntentions(params, navigator))


def test_the_recovery_behaviours_come_in_turn_and_end_in_giving_up_saying_what_was_tried():
    """A stall (the bar's midpoint within 0.3 m for recovery_after_s, away from the goal)
    starts one behaviour each: back off (to the roomiest place within 1 m, then replan),
    the other formation, back off further; after them the robot stops for good."""
    from cocarry.params import CycleParams
    from cocarry.planning import ObstacleMap, rasterise

    grid = rasterise(ObstacleMap((0.0, 0.0, 6.0, 4.0), []), 0.05)
    rec = _recovery(CycleParams(recovery_after_s=2.0), grid, (3.5, 2.0))
    stuck = (0.6, 2.0)  # 0.6 m from the left wall: the room is to the right
    said = [(t, rec.watch(t, stuck)) for t in np.arange(0.0, 2.1, 0.5)]
    assert [w for _, w in said if w] == ["back off"] and said[4] == (2.0, "back off")
    events = []
    assert rec.back_off(2.0, stuck, (1.2, 2.0), False, events)  # the robot on the room side
    # the roomiest cell within 1 m: 1.6 m from the left wall, mid-way between the others
    (x, y), count = rec.waypoint, rec.count
    assert x == pytest.approx(1.575) and y == pytest.approx(2.0, abs=0.025) and count == 1
    assert str(events[0]) == f"recovery: back off to ({x:.2f}, {y:.2f}), then replan"
    budged = (0.7, 2.0)  # moved 0.1 m: within the stall's circle, but the back-off works
    assert rec.watch(4.0, budged) == "" and rec.watch(5.0, budged) == "replan"  # 3 s: over
    assert rec.waypoint is None
    # it did not get the pair out of the stall's circle: the next behaviour 1 s after the
    # back-off ended, the last 2 s after the switch (the person walks to the new slot)
    later = [(t, rec.watch(t, budged)) for t in np.arange(5.5, 13.6, 0.5)]
    assert [(t, w) for t, w in later if w] == [
        (6.0, "other formation"),
        (8.0, "back off further"),
        (8.5, "give up"),
    ]  # (that back-off was not started here: nothing to wait for)
    assert rec.gave_up and rec.give_up_reason() == (
        "stuck at (0.60, 2.00): tried back off, other formation, back off further"
    )
    # a slave goes where it is led; recovery_after_s = 0 turns them off
    from cocarry.types import Mode

    for params in (CycleParams(mode=Mode.SLAVE), CycleParams(recovery_after_s=0.0)):
        rec = _recovery(params, grid, (3.5, 2.0))
        assert not any(rec.watch(t, stuck) for t in np.arange(0.0, 30.0, 0.5))


def test_a_stall_ends_in_giving_up_after_recovery_give_up_s_whatever_is_left_to_try():
    """Stalled from t = 0 in an open room: back off at 4 s, over at 5 s (in 1 s it moved
    the bar's midpoint less than 5 cm), the other formation at 6 s, back off further at
    8 s, and at 9 s (recovery_give_up_s) the robot gives up in the middle of it, saying
    what it tried: a stall the robot cannot get out of is not sat out."""
    from cocarry.params import CycleParams
    from cocarry.planning import ObstacleMap, rasterise

    grid = rasterise(ObstacleMap((0.0, 0.0, 6.0, 4.0), []), 0.05)
    rec = _recovery(CycleParams(), grid, (3.5, 2.0))
    stuck, said = (0.6, 2.0), []
    for t in np.arange(0.0, 12.0, 0.25):
        w = rec.watch(t, stuck)
        if w.startswith("back off"):
            assert rec.back_off(t, stuck, (1.2, 2.0), w == "back off further", [])
        said += [(t, w)] if w else []
    assert said == [
        (4.0, "back off"), (5.0, "replan"), (6.0, "other formation"),
        (8.0, "back off further"), (9.0, "give up"),
    ]  # fmt: skip
    assert rec.give_up_reason() == (
        "stuck at (0.60, 2.00): tried back off, other formation, back off further"
    )


def test_a_back_off_that_gets_the_pair_out_of_the_circle_starts_the_stall_afresh():
    """Stalled from t = 0; the back-off at 4 s moves the midpoint 0.5 m by 5 s, where it
    stops again. The stall's circle moves with it at 5 s, as the episode's own watch
    counts, so the give-up bound (9 s) runs from there: the back-off runs its 3 s, the
    other formation comes 1 s later (8 s), back off further 2 s after that, over at 11 s
    (it does not move the pair), and the give-up at 12 s, after the last behaviour, not
    at 9 s."""
    from cocarry.params import CycleParams
    from cocarry.planning import ObstacleMap, rasterise

    grid = rasterise(ObstacleMap((0.0, 0.0, 6.0, 4.0), []), 0.05)
    rec = _recovery(CycleParams(), grid, (3.5, 2.0))
    said = []
    for t in np.arange(0.0, 14.0, 0.25):
        c = (0.6, 2.0) if t < 5.0 else (1.1, 2.0)
        w = rec.watch(t, c)
        if w.startswith("back off"):
            assert rec.back_off(t, c, (c[0] + 0.6, 2.0), w == "back off further", [])
        said += [(t, w)] if w else []
    assert rec.anchor == (1.1, 2.0) and rec.since == 5.0
    assert said == [
        (4.0, "back off"), (7.0, "replan"), (8.0, "other formation"),
        (10.0, "back off further"), (11.0, "replan"), (12.0, "give up"),
    ]  # fmt: skip


def test_a_person_pushing_against_the_robot_gets_the_old_patience():
    """While the roles read the person adversarial (they may be saying where not to go,
    paper3), each behaviour comes 1.5 times later, each a stall of its own, and no
    give-up bound applies: 6 s, over at 7 s (it did not move the pair), 6 s after that the
    other formation, 6 s after that back off further."""
    from cocarry.params import CycleParams
    from cocarry.planning import ObstacleMap, rasterise

    grid = rasterise(ObstacleMap((0.0, 0.0, 6.0, 4.0), []), 0.05)
    rec = _recovery(CycleParams(), grid, (3.5, 2.0))
    stuck, said = (0.6, 2.0), []
    for t in np.arange(0.0, 20.0, 0.25):
        w = rec.watch(t, stuck, against=lambda: True)
        if w.startswith("back off"):
            assert rec.back_off(t, stuck, (1.2, 2.0), w == "back off further", [])
        said += [(t, w)] if w else []
    assert said == [
        (6.0, "back off"),
        (7.0, "replan"),
        (13.0, "other formation"),
        (19.0, "back off further"),
    ]
    assert not rec.gave_up


def test_only_a_person_pushing_against_the_robot_in_the_open_is_negotiating():
    """Adversarial roles with every body 0.3 m or more from obstacles: a disagreement
    (paper3's start, 0.6 m of room); the same roles with the robot 0.1 m from a wall, or
    collaborative roles in the open: not (a deadlock, or no disagreement)."""
    from cocarry.model.roles import RolePair
    from cocarry.params import CycleParams
    from cocarry.planning import ObstacleMap, rasterise

    grid = rasterise(ObstacleMap((0.0, 0.0, 8.0, 6.0), []), 0.05)
    rec = _recovery(CycleParams(), grid, (6.0, 3.0))
    open_c, open_base = (3.0, 3.0), (3.7, 3.0)  # base 2.3 m, far end 2.0 m from a wall
    assert rec.negotiating(open_c, open_base, RolePair.OPPOSED)
    assert not rec.negotiating(open_c, open_base, RolePair.TOGETHER)
    walled_c, walled_base = (3.0, 1.08), (3.0, 0.38)  # the base's edge 0.1 m from a wall
    assert not rec.negotiating(walled_c, walled_base, RolePair.OPPOSED)


def test_a_back_off_goes_to_the_side_away_from_what_the_robot_is_pressed_against():
    """layout132 of the stress suite: the robot pressed against the south-west face of a
    box turned 45 degrees (face normal (-0.71, -0.70)), the bar's midpoint to its west.
    The roomiest place within 1 m of the midpoint lies north, past the box's end, where
    the way is what the robot is stuck on; the back-off takes the roomiest place on the
    side the face looks to."""
    from cocarry.params import CycleParams
    from cocarry.planning import ObstacleMap, box, rasterise

    boxes = [
        box(2.654, 4.046, 0.306, 1.380, yaw=-2.367),  # the one pressed against
        box(2.360, 2.794, 0.469, 0.829, yaw=-2.526),
        box(3.916, 3.904, 1.153, 0.488, yaw=2.893),
        box(4.728, 1.418, 0.311, 0.873, yaw=-1.477),
    ]
    grid = rasterise(ObstacleMap((0.0, 0.0, 8.953, 9.729), boxes), 0.05)
    rec = _recovery(CycleParams(), grid, (7.75, 8.03))
    base, c = (1.99, 4.08), (1.23, 4.38)  # the base 0.015 m from the face
    normal = (math.cos(-2.367), math.sin(-2.367))  # (-0.71, -0.70): the short side's axis
    assert rec.back_off(0.0, c, base, False, [])
    x, y = rec.waypoint
    assert (x - c[0]) * normal[0] + (y - c[1]) * normal[1] >= 0.0 and math.dist((x, y), c) <= 1.0
    assert grid.clearance_m[grid.cell_of(x, y)] > grid.clearance_m[grid.cell_of(*c)]
    # the roomiest place within 1 m regardless of side: past the box, against the normal
    row0, col0 = grid.cell_of(*c)
    room, (bx, by) = max(
        (float(grid.clearance_m[r, k]), grid.centre_of(r, k))
        for r in range(row0 - 20, row0 + 21)
        for k in range(col0 - 20, col0 + 21)
        if (r - row0) ** 2 + (k - col0) ** 2 <= 400
    )
    assert (bx - c[0]) * normal[0] + (by - c[1]) * normal[1] < 0.0 and by > c[1] + 0.5
    assert room > float(grid.clearance_m[grid.cell_of(x, y)])


def test_a_pair_going_again_after_a_recovery_starts_afresh_at_the_next_stall():
    from cocarry.params import CycleParams
    from cocarry.planning import ObstacleMap, rasterise

    grid = rasterise(ObstacleMap((0.0, 0.0, 30.0, 4.0), []), 0.05)
    rec = _recovery(CycleParams(recovery_after_s=2.0), grid, (25.0, 2.0))
    assert rec.watch(0.0, (1.0, 2.0)) == "" and rec.watch(2.0, (1.0, 2.0)) == "back off"
    assert rec.back_off(2.0, (1.0, 2.0), (1.6, 2.0), False, [])
    # then it moves on, 0.1 m every 0.2 s, for more than 10 s: going again
    moved = [rec.watch(2.0 + 0.2 * k, (1.0 + 0.1 * k, 2.0)) for k in range(1, 60)]
    assert [w for w in moved if w] == ["replan"]  # the back-off's end
    assert rec.watch(20.0, (6.9, 2.0)) == "back off"  # stalled again: the first behaviour


GOAL_IN_THE_CORRIDOR = """name: goal-in-the-corridor
arena: {width: 12.0, height: 6.0}
obstacles:
  - {type: rectangle, center: [6.7, 1.2], size: [5.4, 2.4]}
  - {type: rectangle, center: [6.7, 4.75], size: [5.4, 2.5]}
start: {robot: [1.5, 2.5, 0.0]}
goal: [10.7, 3.0]
time_limit_s: 120
"""


def test_a_pair_whose_goal_lies_in_the_narrow_stretch_arrives_in_line():
    """Past the corridor, a room 2.6 m across: room for the pair side by side (1.10 m of
    clearance), none for the bar to swing back (1.59 m). The in-line intention's sub-goal
    is the goal itself, it is never completed, and the goal test runs in line
    (before, the pair turned side by side at the goal and swung the bar into the walls)."""
    loaded = parse_scenario(GOAL_IN_THE_CORRIDOR, "goal-in-the-corridor")
    r = run_episode(loaded, get_profile("volunteer1"), 0)
    assert r.metrics["success"], r.metrics["failure"]
    assert r.metrics["collisions"] == 0
    robot = [e["text"] for e in r.events if e["source"] == "robot"]
    assert "formation switch: in line, narrow_passage: sub-goal (10.70, 3.00)" in robot
    assert "completed narrow_passage" not in robot
    assert r.trace[-1]["formation"] == "in_line"


CORNER_TRAP = """name: corner-trap
description: the pair starts facing into a box's inner corner, the goal behind it
arena: {width: 10.0, height: 8.0}
obstacles:
  - {type: rectangle, center: [6.9, 4.0], size: [0.6, 5.0]}
  - {type: rectangle, center: [5.2, 6.2], size: [4.0, 0.6]}
start: {robot: [5.9, 4.0, 0.2]}
goal: [1.5, 2.0]
time_limit_s: 90
"""


def test_a_pair_in_a_corner_trap_backs_off_and_arrives():
    """Facing into an inner corner, the forces hold the pair there: without its recovery
    behaviours it stands until given up as stuck; with them it backs off and arrives."""
    r = run_episode(parse_scenario(CORNER_TRAP, "corner-trap"), get_profile("volunteer1"), 0)
    assert r.metrics["success"], r.metrics["failure"]
    assert r.metrics["recoveries"] >= 1 and r.metrics["collisions"] == 0
    backs = [e for e in r.events if e["kind"] == "recovery" and "back off" in str(e["text"])]
    assert backs
    off = CORNER_TRAP + "params: {recovery_after_s: 0}\n"
    r = run_episode(parse_scenario(off, "corner-trap-off"), get_profile("volunteer1"), 0)
    assert r.metrics["end_reason"] == "stuck" and r.metrics["recoveries"] == 0


def test_paper5_volunteer3_seed6_gets_through_the_gap_without_a_jam():
    """The bar used to jam at the gap's wall, the wrist reading 283 N: now the person, in
    line and getting no further, pushes firmer (not into the wall), and the pair passes."""
    r = run_episode(load_scenario("paper5"), get_profile("volunteer3"), 6)
    assert r.metrics["success"], r.metrics["failure"]
    assert r.metrics["safety_stops"] == 0
    assert r.metrics["peak_human_force_N"] < 140.0


def test_an_in_line_pair_picks_its_waypoint_from_the_robot_at_the_front():
    """In line, the bar's midpoint trails the robot by half the bar: a waypoint 1.5 m
    ahead of it would be 0.7 m ahead of the robot (at a door, beside it). In the open, the
    waypoint is 1.5 m (waypoint_max_ahead_m) ahead of the robot, and half the grasp's
    0.15 m to its left (the robot's body and the person's straddle the route); side by
    side, of the midpoint, as before."""
    import math as m

    from cocarry.cycle.navigator import Navigator
    from cocarry.model.explicit import ActiveIntention
    from cocarry.params import CycleParams
    from cocarry.planning import ObstacleMap, rasterise
    from cocarry.types import IntentionKind

    params = CycleParams()
    grid = rasterise(ObstacleMap((0.0, 0.0, 12.0, 4.0), []), 0.05)
    # heading +x in line: the robot 0.35 m ahead of the midpoint and 0.15 m to its right
    c, robot = (2.0, 2.0), (2.35, 1.85)
    in_line = (ActiveIntention(IntentionKind.NARROW_PASSAGE, 0.0, m.inf, subgoal=(9.0, 2.0)),)
    for intentions, ahead_of, aside in ((in_line, robot, 0.075), ((), c, 0.0)):
        nav = Navigator(grid, (9.0, 2.0), params)
        nav.follow(intentions, 0.0, c, [], None, robot)
        wx, wy = nav.waypoint
        assert wy == pytest.approx(2.0 + aside, abs=0.03)
        assert wx - ahead_of[0] == pytest.approx(params.planner.waypoint_max_ahead_m, abs=0.06)


SHORT_CUT = """name: short-cut
description: a 1.3 m gap only the in-line pair takes, or a long way round side by side
arena: {width: 12.0, height: 10.3}
obstacles:
  - {type: rectangle, center: [6.0, 1.25], size: [0.4, 2.5]}
  - {type: rectangle, center: [6.0, 5.8], size: [0.4, 4.0]}
start: {robot: [1.5, 2.4, 0.0]}
goal: [10.5, 3.0]
time_limit_s: 120
robot_mode: teacher
"""


@pytest.mark.parametrize(("policy", "switches"), [("when_needed", 0), ("when_shorter", 1)])
def test_the_policy_when_shorter_takes_the_short_cut_in_line(policy, switches):
    """Side by side the way round the wall is 16.8 m; in line, through the gap, about
    9 m: counted 1/0.8 times, with its switch and its clearance cost, the search over both
    formations finds it cheaper, so when_shorter switches; when_needed (a side-by-side
    route exists) does not. With the wall 1.3 m lower (the way round 14.2 m) it does not
    either (``test_the_search_over_both_formations_places_the_switches``). The robot as
    teacher: the way is its choice alone (the simulated person, not asked, would rather go
    round side by side). Switches a recovery makes are not the policy's: round the top of
    the wall the pair creeps at 5 cm/s, which the stall watch takes for a stall."""
    text = SHORT_CUT + f"params: {{planner: {{formation_policy: {policy}}}}}\n"
    r = run_episode(parse_scenario(text, f"short-cut-{policy}"), get_profile("volunteer1"), 0)
    assert r.metrics["success"], r.metrics["failure"]
    texts = [e["text"] for e in r.events]
    by_recovery = texts.count("recovery: other formation: in line")  # a formation_switch
    planned = r.metrics["formation_switches"] - by_recovery
    assert planned == switches and r.metrics["collisions"] == 0
    top = max(row["c_y"] for row in r.trace if not row["fault"])
    assert (top > 6.0) is (switches == 0)  # round the top, or through the gap


def test_near_its_route_the_pair_looks_ahead_from_the_route():
    """Within ON_ROUTE_M of the route the waypoint is the one seen from the route's nearest
    point; farther off, the one seen from the pair. In line at a 1 m door the free band is
    a few centimetres wide; seen from just beside it, the farthest visible point was the
    door's mouth, whose weak pull lost to the jambs' (the stalls at doors in the stress
    suite)."""
    import dataclasses

    from cocarry.cycle.navigator import ON_ROUTE_M, Navigator
    from cocarry.model.explicit import apply_intentions
    from cocarry.params import CycleParams
    from cocarry.planning.route import pick_waypoint
    from cocarry.types import Formation

    params = CycleParams()
    grid = door_room()  # layout080-door of `cocarry stress --seed 0`
    goal = (11.556, 1.747)
    nav = Navigator(grid, goal, params)
    env = dataclasses.replace(apply_intentions((), goal), formation=Formation.IN_LINE)
    field_ = nav.field_for(env)
    route = field_.route(1.3, 1.8)
    sight = nav.sight_of(field_)
    ahead = params.planner.waypoint_max_ahead_m

    def seen_from(x, y):
        wx, wy, _ = pick_waypoint(route, x, y, sight, grid, ahead, goal_blocked=field_.blocked)
        return wx, wy

    px, py = route.point_at(route.progress(5.6, 2.2))  # 0.5 m before the door's jambs
    beside = (px, py + 0.1)
    assert seen_from(*beside)[0] < 6.15  # from the pair: short of the door
    wx, wy = nav.waypoint_of(route, field_, *beside, sight)
    assert (wx, wy) == seen_from(px, py) and wx > 6.5  # from the route: through it
    far = (px, py + 0.3)  # farther off: seen from the pair, as before
    assert ON_ROUTE_M < 0.3
    assert nav.waypoint_of(route, field_, *far, sight) == seen_from(*far)


def test_the_robot_leading_in_line_sees_past_a_door_from_beside_its_line():
    """Leading the pair in line, the robot looks ahead past what is near its own body,
    not past the pair's inflation. At layout080-door (seed 0) the robot stood 0.2 m below
    the route, 0.6 m before the 1.0 m door: seen with the inflation's mask the farthest
    point was the door's mouth (its pull lost to the jambs', and the pair stalled); with
    the robot's own room, a point beyond the door."""
    import dataclasses

    from cocarry.cycle.navigator import LEAD_MARGIN_M, Navigator
    from cocarry.model.explicit import apply_intentions
    from cocarry.params import CycleParams
    from cocarry.types import Formation

    params = CycleParams()
    grid = door_room()
    goal = (11.556, 1.747)
    nav = Navigator(grid, goal, params)
    env = dataclasses.replace(apply_intentions((), goal), formation=Formation.IN_LINE)
    field_ = nav.field_for(env, own=True)
    route = field_.route(1.3, 1.8)
    robot = (5.5, 2.03)  # where it stood (the route runs at y = 2.23 through the door)
    assert route.distance_to(*robot) == pytest.approx(0.2, abs=0.03)
    lead = nav.lead_sight_mask(field_)
    reach = params.geometry.robot_radius_m + LEAD_MARGIN_M
    assert np.array_equal(lead, grid.clearance_m < reach)
    short = nav.waypoint_of(route, field_, *robot, nav.sight_mask(field_))
    through = nav.waypoint_of(route, field_, *robot, lead)
    assert short[0] < 6.12 < 6.32 < through[0]  # the jambs span x 6.12-6.32


def test_the_robots_own_in_line_routes_keep_further_off():
    """A box leaves a 1.0 m gap above it and a 1.6 m gap below. With the paper's clearance
    cost (weight 2 over 0.5 m) the in-line route takes the gap above, 8.6 m; the robot's
    own in-line routes (weight 4 over 1.0 m: the in-line pair is 2 m long and swings at
    each turn) the gap below, 11.8 m. A passage the person asks for keeps the paper's."""
    import dataclasses

    from cocarry.cycle.navigator import Navigator
    from cocarry.model.explicit import apply_intentions
    from cocarry.params import CycleParams, PlannerParams
    from cocarry.planning import ObstacleMap, box, rasterise
    from cocarry.types import Formation

    assert PlannerParams().keep_off() == (2.0, 0.5)
    assert PlannerParams().keep_off(own_in_line=True) == (4.0, 1.0)
    grid = rasterise(ObstacleMap((0.0, 0.0, 10.0, 6.0), [box(5.0, 3.3, 0.6, 3.4)]), 0.05)
    goal = (8.8, 4.5)
    nav = Navigator(grid, goal, CycleParams())
    env = dataclasses.replace(apply_intentions((), goal), formation=Formation.IN_LINE)
    papers, own = nav.field_for(env).route(1.0, 4.5), nav.field_for(env, own=True).route(1.0, 4.5)
    assert papers.length_m == pytest.approx(8.6, abs=0.1) and papers.points[:, 1].max() > 5.4
    assert own.length_m == pytest.approx(11.8, abs=0.1) and own.points[:, 1].min() < 1.0
    side = apply_intentions((), goal)  # side by side: one cost, own or not
    assert nav.field_for(side, own=True) is nav.field_for(side)


def test_the_search_over_both_formations_places_the_switches():
    """One search over (cell, formation). At layout080-door (seed 0), a 1.0 m door only the
    in-line pair fits: side by side to the last cell before the door with room to turn the
    bar (clearance at least turn_room_m, 1.59 m), in line through it, side by side again at
    the first such cell past it. In the short-cut room, counted 1/0.8 times, the in-line
    way through the gap is taken when the way round is 16.8 m, not when it is 14.2 m."""
    from cocarry.errors import UnreachableGoalError
    from cocarry.params import CycleParams
    from cocarry.planning import GridPlanner, ObstacleMap, box, rasterise
    from cocarry.planning.formations import plan_over_formations
    from cocarry.types import Formation

    params = CycleParams()
    geometry, side, in_line = params.geometry, Formation.SIDE_BY_SIDE, Formation.IN_LINE
    grid = door_room()
    planner = GridPlanner(grid, params.planner)
    legs = plan_over_formations(planner, geometry, (1.25, 1.8), side, (11.556, 1.747))
    assert [leg.formation for leg in legs] == [side, in_line, side]
    into, back = legs[1].points[0], legs[2].points[0]
    assert into[0] < 6.12 < 6.32 < back[0]  # either side of the door's jambs
    room = [float(grid.clearance_m[grid.cell_of(*p)]) for p in (into, back)]
    assert min(room) >= geometry.turn_room_m == pytest.approx(1.5916, abs=1e-4)
    # the last cell with that room before the door, the first past it: none between
    inside = legs[1].points[1:-1]
    assert all(grid.clearance_m[grid.cell_of(*p)] < geometry.turn_room_m for p in inside)
    # a side-by-side start that cannot turn (in the door) turns where it stands
    legs = plan_over_formations(planner, geometry, (6.22, 2.24), side, (11.556, 1.747))
    assert legs[0].formation is in_line and legs[0].points[0] == pytest.approx((6.225, 2.225))
    with pytest.raises(UnreachableGoalError):  # the door shut: no way in either formation
        closed = [box(6.221, 2.5, 0.2, 5.047)]
        shut = GridPlanner(rasterise(ObstacleMap((0.0, 0.0, 12.756, 5.047), closed), 0.05))
        plan_over_formations(shut, geometry, (1.25, 1.8), side, (11.556, 1.747))
    for height, top, taken in ((9.0, 2.7, [side]), (10.3, 4.0, [side, in_line])):
        text = SHORT_CUT.replace("height: 10.3", f"height: {height}")
        text = text.replace(
            "[6.0, 5.8], size: [0.4, 4.0]", f"[6.0, {3.8 + top / 2}], size: [0.4, {top}]"
        )
        room = parse_scenario(text, "short-cut")
        planner = GridPlanner(room.grid, room.cycle_params.planner)
        legs = plan_over_formations(planner, geometry, (1.75, 3.15), side, (10.5, 3.0), (), 1.25)
        assert [leg.formation for leg in legs] == taken


def test_on_a_large_map_the_search_over_both_formations_keeps_to_a_window():
    """A 60 m hall with the 1.0 m door of layout080 near its start: the search looks
    WINDOW_M (15 m) round the pair, towards where the in-line route to the goal leaves the
    window, and places the same switches at the door as on the small map."""
    from cocarry.params import CycleParams
    from cocarry.planning import GridPlanner
    from cocarry.planning.formations import WINDOW_M, plan_over_formations
    from cocarry.types import Formation

    params = CycleParams()
    side, in_line = Formation.SIDE_BY_SIDE, Formation.IN_LINE
    grid = door_room(width=60.0)
    planner = GridPlanner(grid, params.planner)
    goal = (55.0, 1.747)
    route = planner.plan(goal, 0.45).route(1.25, 1.8).points
    legs = plan_over_formations(planner, params.geometry, (1.25, 1.8), side, goal, (), 100.0, route)
    assert [leg.formation for leg in legs] == [side, in_line, side]
    assert legs[1].points[0][0] < 6.12 < 6.32 < legs[2].points[0][0] < 9.0
    end = legs[-1].points[-1]
    assert 1.25 + WINDOW_M - 1.0 < end[0] <= 1.25 + WINDOW_M  # where the route leaves it


@pytest.mark.parametrize("buttons", [False, True])
def test_in_the_signed_building_the_bar_never_enters_the_closed_corridor(tmp_path, buttons):
    """The building whose wide corridor a sign closes, with a way round only the in-line
    pair fits: the person who has read the sign pulls towards that way (and, with buttons,
    presses "route not allowed" and "narrow passage"). No tick has the bar's midpoint
    inside the forbidden region, with buttons or without, and the pair arrives."""
    import shapely

    path = next(p for p in draw_buildings(tmp_path) if p.stem == "building-signed")
    if buttons:
        path.write_text(path.read_text() + "buttons_enabled: true\n")
    loaded = load_scenario(path)
    region = loaded.signs[0].forbidden
    r = run_episode(loaded, get_profile("volunteer1"), 0)
    assert r.metrics["sign_seen_s"] is not None and r.metrics["buttons_enabled"] is buttons
    assert (r.metrics["button_presses"] > 0) is buttons
    inside = [row["t"] for row in r.trace if region.contains(shapely.Point(row["c_x"], row["c_y"]))]
    assert inside == []
    assert r.metrics["time_in_forbidden_after_sign_s"] == 0.0
    assert r.metrics["success"], r.metrics["failure"]


def test_a_pair_held_in_a_passage_is_worked_out_once_after_7_s():
    """In line through a narrow passage the pair creeps as the person works the bar
    through, and no behaviour starts; held there 7 s (the bar jammed at the side way's
    mouth, `signed_narrow` with buttons), the robot works the bar out, once a stall."""
    from cocarry.params import CycleParams
    from cocarry.planning import ObstacleMap, rasterise

    grid = rasterise(ObstacleMap((0.0, 0.0, 6.0, 4.0), []), 0.05)
    rec = _recovery(CycleParams(recovery_after_s=1.0), grid, (5.5, 2.0))
    held = (1.0, 2.0)
    said = [(t, rec.watch(t, held, in_passage=lambda: True)) for t in np.arange(0.0, 25.0, 0.5)]
    assert [(t, w) for t, w in said if w] == [(7.0, "work the bar out")]
    moved = (2.0, 2.0)  # out of the stall's circle: the next stall may be worked out again
    assert rec.watch(25.0, moved, in_passage=lambda: True) == ""
    again = [w for t in np.arange(25.5, 40.0, 0.5) if (w := rec.watch(t, moved, lambda: True))]
    assert again == ["work the bar out"]


def test_the_stress_terminal_names_every_failed_episode(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from cocarry.cli import app
    from cocarry.experiments.batches import stress

    failures = [
        {"layout": "layout132-boxes", "human": h, "cause": "stuck: tried back off",
         "end_reason": "stuck", "failure": f"stuck at (4.{k}0, 2.00): tried back off",
         "folder": f"episodes/layout132-boxes/{h}"}
        for k, h in enumerate(("volunteer1", "volunteer3"))
    ]  # fmt: skip
    summary = {
        "episodes": 6, "succeeded": 4, "success_rate": 4 / 6, "collision_free_rate": 1.0,
        "layouts": 2, "causes": {"stuck: tried back off": 2}, "failures": failures, "signed": {},
    }  # fmt: skip
    monkeypatch.setattr(stress, "run_stress", lambda out, **kw: summary)
    out = tmp_path / "s"
    result = CliRunner().invoke(app, ["stress", "--layouts", "2", "--out", str(out)])
    assert result.exit_code == 0, result.output
    for k, h in enumerate(("volunteer1", "volunteer3")):
        line = (
            f"  failed: layout132-boxes · {h}: stuck at (4.{k}0, 2.00): tried back off "
            f"({out / 'episodes' / 'layout132-boxes' / h})"
        )
        assert line in result.output
