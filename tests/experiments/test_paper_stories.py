"""The paper's experiments in simulation: every volunteer succeeds, and the traces tell
the stories of Section VII."""

import functools

import numpy as np
import pytest

from cocarry.experiments.episode.loop import run_episode
from cocarry.experiments.episode.result import EpisodeResult
from cocarry.humans import get_profile
from cocarry.scenarios import BUILTIN, load_scenario

VOLUNTEERS = ("volunteer1", "volunteer2", "volunteer3")


@functools.cache
def episode(scenario: str, human: str, seed: int = 0) -> EpisodeResult:
    return run_episode(load_scenario(scenario), get_profile(human), seed)


def events(result: EpisodeResult, source: str, prefix: str) -> list[dict]:
    return [e for e in result.events if e["source"] == source and e["text"].startswith(prefix)]


@pytest.mark.parametrize("human", VOLUNTEERS)
@pytest.mark.parametrize("scenario", BUILTIN)
def test_every_volunteer_reaches_the_goal_without_collision_in_time(scenario, human):
    m = episode(scenario, human).metrics
    assert m["success"], m
    assert m["collisions"] == 0
    assert m["time_s"] < load_scenario(scenario).scenario.time_limit_s
    for value in (m["path_length_m"], m["human_effort_Ns"], m["peak_human_force_N"]):
        assert np.isfinite(value)


@pytest.mark.parametrize("human", VOLUNTEERS)
def test_paper3_the_person_drags_the_pair_off_the_forbidden_route(human):
    r = episode("paper3", human)
    (saw,) = events(r, "person", "saw sign")
    t, force = r.column("t"), r.column("human_force_N")
    before = force[t < saw["t"]]
    after = force[(t > saw["t"]) & (t < saw["t"] + 8.0)]
    assert after.max() > 30.0 and after.max() > 3 * max(before.max(), 5.0)  # the force rises
    assert r.metrics["button_presses"] == 0  # no buttons in map 3
    switches = events(r, "robot", "route switched")
    assert switches and switches[0]["t"] > saw["t"]  # only once dragged does the robot replan
    roles = r.metrics["roles"]
    assert roles["adversarial"] + roles["neutral"] > 0.2  # the paper's Fig. 4, map 3
    # the pair went round the block above, not through the forbidden region below it
    cx, cy = r.column("c_x"), r.column("c_y")
    passing = cy[(cx > 3.2) & (cx < 4.6)]
    assert passing.size and passing.min() > 3.3


@pytest.mark.parametrize("human", VOLUNTEERS)
def test_paper4_the_person_presses_route_not_allowed_and_the_robot_replans(human):
    r = episode("paper4", human)
    (saw,) = events(r, "person", "saw sign")
    (accepted,) = events(r, "robot", "accepted route_not_allowed")
    assert saw["t"] < accepted["t"] < saw["t"] + 3.0
    assert r.metrics["replans"] >= 1
    # little force compared with doing it by strength alone (the paper's Fig. 5)
    assert (
        r.metrics["peak_human_force_N"]
        < 0.6 * episode("paper3", human).metrics["peak_human_force_N"]
    )
    assert r.metrics["human_effort_Ns"] < episode("paper3", human).metrics["human_effort_Ns"]
    roles = r.metrics["roles"]
    assert roles["collaborative"] > roles["adversarial"]  # Fig. 4, map 4
    cx, cy = r.column("c_x"), r.column("c_y")
    assert cy[(cx > 3.2) & (cx < 4.6)].min() > 3.3


@pytest.mark.parametrize("human", VOLUNTEERS)
def test_paper5_the_pair_passes_the_narrow_gap_in_line(human):
    r = episode("paper5", human)
    assert events(r, "person", "pressed button 2")
    assert events(r, "robot", "accepted narrow_passage")
    assert events(r, "robot", "completed narrow_passage")
    cx, cy = r.column("c_x"), r.column("c_y")
    rx, ry = r.column("robot_x"), r.column("robot_y")
    hx, hy = r.column("human_x"), r.column("human_y")
    arm = np.abs(r.column("arm_yaw"))
    # robot and person both crossed the wall through the 1.1 m gap (y in 1.45 .. 2.55)
    for x, y in ((rx, ry), (hx, hy), (cx, cy)):
        crossing = np.abs(x - 3.9) < 0.1
        assert crossing.any() and np.all((y[crossing] > 1.45) & (y[crossing] < 2.55))
    # while the bar was in the gap it was held in line, the person behind the robot
    in_gap = np.abs(cx - 3.9) < 0.3
    assert np.all(arm[in_gap] > 2.6)
    heading = r.column("robot_theta")[in_gap]
    behind = (hx[in_gap] - rx[in_gap]) * np.cos(heading) + (hy[in_gap] - ry[in_gap]) * np.sin(
        heading
    )
    assert np.all(behind < -0.8)
    assert r.metrics["roles"]["collaborative"] > 0.5
