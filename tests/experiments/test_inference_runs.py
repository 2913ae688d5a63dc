"""Inference of unpressed intentions in whole episodes, in the cycle, the CLI and the report."""

import csv
import json
import math
import os
import subprocess
import sys

import pytest

from cocarry.errors import CocarryError
from cocarry.experiments.batches.inference import HELDOUT, evaluate, inference_specs
from cocarry.experiments.episode.loop import run_episode
from cocarry.experiments.reports.report import _markdown
from cocarry.humans import get_profile
from cocarry.model.inference import BeliefTracker, prior
from cocarry.params import HYPOTHESES
from cocarry.scenarios import load_scenario
from cocarry.scenarios.loader import parse_scenario, with_inference
from cocarry.types import Perception, Pose2D, Twist2D, Wrench2D


@pytest.fixture(scope="module")
def map3():
    loaded = load_scenario("paper3")
    off = run_episode(loaded, get_profile("volunteer1"), 0)
    on = run_episode(with_inference(loaded), get_profile("volunteer1"), 0)
    return off, on


def test_inference_adopts_route_not_allowed_in_map3_and_saves_effort(map3):
    off, on = map3
    inferred = [e for e in on.events if e["text"].startswith("inferred route_not_allowed")]
    assert len(inferred) == 1
    assert on.metrics["intentions_inferred"] == 1 and on.metrics["inference"] is True
    assert on.metrics["success"]
    # the same virtual obstacle a press makes, marked inferred in the trace
    rows = [r for r in on.trace if r["t"] > inferred[0]["t"] + 0.05]
    assert rows[0]["inferred"] == "route_not_allowed"
    assert rows[0]["intentions"] == "route_not_allowed"
    assert on.metrics["effort_sign_to_replan_Ns"] < 0.5 * off.metrics["effort_sign_to_replan_Ns"]
    assert on.metrics["sign_to_replan_s"] < off.metrics["sign_to_replan_s"]
    # the belief is in the trace, a distribution at every tick
    for r in on.trace[::50]:
        beliefs = [r[f"belief_{h}"] for h in HYPOTHESES]
        assert sum(beliefs) == pytest.approx(1.0)


@pytest.mark.parametrize(
    ("scenario", "person", "seed"),
    [("heldout/fine-route", "adversary", 0), ("paper5", "volunteer2", 2)],
)
def test_no_narrow_passage_is_inferred_from_the_bar_turning_or_one_already_in_force(
    scenario, person, seed
):
    # the narrow-passage hypothesis goes where its route goes: its rollout turns the bar in
    # line first, and frame C swinging behind the robot read as "the person pulls back"
    # (fine-route: inferred at 1.8 s); nor is one inferred while one is in force (paper5:
    # pressed at 1.0 s, "inferred" again at 9.0 s)
    loaded = with_inference(load_scenario(scenario))
    run = run_episode(loaded, get_profile(person), seed)
    inferred = [e["text"] for e in run.events if e["text"].startswith("inferred narrow_passage")]
    assert inferred == []


def test_inference_is_off_by_default_and_leaves_the_trace_columns_empty(map3):
    off, _ = map3
    assert off.metrics["inference"] is False and off.metrics["intentions_inferred"] == 0
    assert all(r["belief_none"] == "" and r["inferred"] == "" for r in off.trace)
    assert load_scenario("paper3").cycle_params.inference.enabled is False


def test_a_button_press_overrides_a_confident_inference():
    loaded = with_inference(load_scenario("paper4"))
    from cocarry.cycle import PIACycle

    cycle = PIACycle(loaded.obstacles, tuple(loaded.scenario.goal), loaded.cycle_params)
    start = loaded.start

    def tick(k, buttons=(False,) * 5):
        return cycle.step(
            Perception(
                t=k * 0.01,
                robot=start,
                human=Pose2D(start.x, start.y + 1.2, 0.0),
                wrench=Wrench2D(0.0, 0.0, 0.0),
                robot_twist=Twist2D(0.0, 0.0),
                sensor_yaw=math.pi / 2,
                buttons=buttons,
            )
        )

    for k in range(5):
        tick(k)
    tracker = cycle.inference.tracker
    assert isinstance(tracker, BeliefTracker)
    tracker.belief = (0.01, 0.01, 0.97, 0.01)  # sure of a narrow passage
    _, info = tick(5, (False, False, True, False, False))  # but they press route not allowed
    assert any(e.text.startswith("accepted route_not_allowed") for e in info.events)
    assert not any(e.text.startswith("inferred") for e in info.events)
    assert info.belief == prior(loaded.cycle_params.inference)
    assert [i.inferred for i in info.intentions] == [False]


def test_scenarios_can_switch_inference_on_and_typos_are_caught():
    text = load_scenario("paper3").text
    on = parse_scenario(text + "params:\n  inference: {enabled: true, threshold: 0.95}\n", "x.yaml")
    assert on.cycle_params.inference.enabled and on.cycle_params.inference.threshold == 0.95
    with pytest.raises(CocarryError, match="did you mean 'threshold'"):
        parse_scenario(text + "params:\n  inference: {thresold: 0.9}\n", "x.yaml")


def test_the_protocol_arm_covers_every_map_and_the_held_out_ones():
    specs = inference_specs(2)
    assert all(s.infer for s in specs)
    names = {s.label.split("/")[2] for s in specs}
    assert names == {"paper1", "paper2", "paper3", "paper4", "paper5", *HELDOUT}
    assert {s.human for s in specs if "heldout" in s.label} >= {"leader", "adversary"}
    assert len({s.folder for s in specs}) == len(specs)


def _episode(scenario, human, seed, effort, to_replan, inferred=0, success=True):
    return {
        "scenario": scenario,
        "human": human,
        "seed": seed,
        "effort_sign_to_replan_Ns": effort,
        "sign_to_replan_s": to_replan,
        "peak_human_force_N": 30.0,
        "human_effort_Ns": 100.0,
        "success": success,
        "intentions_inferred": inferred,
    }


def test_evaluate_compares_the_conditions_and_counts_false_triggers():
    paper, inferred = [], []
    for h in ("volunteer1", "volunteer2", "volunteer3"):
        paper += [_episode("paper3", h, 0, 400.0, 11.0), _episode("paper4", h, 0, 20.0, 1.0)]
        inferred += [_episode("paper3", h, 0, 40.0, 2.0, inferred=1)]
        inferred += [_episode("paper5", h, 0, None, None)]
    inferred.append(_episode("/x/fine-route.yaml", "adversary", 0, None, None, inferred=2))
    section = evaluate(paper, inferred)
    assert section["means"]["map3_paper"]["effort_sign_to_replan_Ns"] == 400.0
    assert section["means"]["map3_inferred"]["sign_to_replan_s"] == 2.0
    checks = {c["claim"][:30]: c["holds"] for c in section["checks"]}
    assert list(checks.values()) == [True, True, True, False]  # the adversary misfired
    assert section["false_triggers"]["fine-route"] == {"episodes": 1, "inferred": 2}
    summary = {
        "protocol": {"scenarios": ["paper3"], "volunteers": ["volunteer1"], "seeds": 1},
        "cocarry_version": "x",
        "episodes": [],
        "paper_checks": [],
        "by_scenario": {},
        "inference": section,
    }
    text = _markdown(summary, [])
    assert "inferring the intention the person does not press" in text
    assert "400 → 40 N·s (10%)" in text and "**does not hold**" in text


def _cli(*args):
    return subprocess.run(
        [sys.executable, "-m", "cocarry", *args],
        capture_output=True,
        text=True,
        env={**os.environ, "SDL_VIDEODRIVER": "dummy"},
    )


def test_simulate_and_replay_take_infer(tmp_path):
    r = _cli("simulate", "paper3", "--infer", "--out", str(tmp_path / "s"), "--record",
             str(tmp_path / "b.mcap"))  # fmt: skip
    assert r.returncode == 0, r.stderr
    episode = json.loads((tmp_path / "s" / "episode.json").read_text())
    assert episode["intentions_inferred"] == 1
    with (tmp_path / "s" / "trace.csv").open() as f:
        assert "belief_route_not_allowed" in next(csv.reader(f))
    r = _cli("replay", str(tmp_path / "b.mcap"), "--infer", "--out", str(tmp_path / "r"))
    assert r.returncode == 0, r.stderr
    replayed = json.loads((tmp_path / "r" / "episode.json").read_text())
    assert replayed["inference"] is True and replayed["intentions_inferred"] >= 1
