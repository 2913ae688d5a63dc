"""Episodes: the output contract, determinism, and the CLI writing the files."""

import csv
import json

import pytest
from typer.testing import CliRunner

from cocarry.cli import app
from cocarry.experiments.episode.loop import run_episode
from cocarry.experiments.reports.outputs import episode_json
from cocarry.humans import get_profile
from cocarry.scenarios import load_scenario

CONTRACT = {
    "scenario",
    "human",
    "seed",
    "success",
    "time_s",
    "path_length_m",
    "collisions",
    "min_clearance_m",
    "human_effort_Ns",
    "mean_human_force_N",
    "peak_human_force_N",
    "roles",
    "button_presses",
    "replans",
}
ROLES = {"master", "slave", "collaborative", "neutral", "adversarial"}


@pytest.fixture(scope="module")
def paper4():
    return load_scenario("paper4")


@pytest.fixture(scope="module")
def episode(paper4):
    return run_episode(paper4, get_profile("volunteer1"), seed=3)


def test_episode_json_has_the_contract_fields(episode):
    m = episode.metrics
    assert set(m) >= CONTRACT
    assert set(m["roles"]) == ROLES
    assert sum(m["roles"].values()) == pytest.approx(1.0)
    assert isinstance(m["success"], bool) and isinstance(m["collisions"], int)
    assert m["scenario"] == "paper4" and m["human"] == "volunteer1" and m["seed"] == 3
    # effort is the integral of the person's force over the episode
    assert m["human_effort_Ns"] == pytest.approx(
        m["mean_human_force_N"] * len(episode.trace) * 0.01
    )
    assert m["peak_human_force_N"] >= m["mean_human_force_N"] > 0


def test_same_seed_same_episode_json_and_other_seeds_differ(paper4, episode):
    again = run_episode(paper4, get_profile("volunteer1"), seed=3)
    assert episode_json(again) == episode_json(episode)
    other = run_episode(paper4, get_profile("volunteer1"), seed=4)
    assert episode_json(other) != episode_json(episode)


def test_simulate_writes_the_three_files_and_what_reproduces_them(tmp_path):
    out = tmp_path / "run"
    result = CliRunner().invoke(
        app, ["simulate", "paper2", "--human", "volunteer2", "--seed", "1", "--out", str(out)]
    )
    assert result.exit_code == 0, result.output
    data = json.loads((out / "episode.json").read_text())
    assert set(data) >= CONTRACT and data["seed"] == 1 and data["human"] == "volunteer2"
    with (out / "trace.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == round(data["time_s"] / 0.01) + 1
    assert {"t", "robot_x", "f_h_x", "i_im", "role_human", "f_des_x"} <= set(rows[0])
    assert (out / "trajectory.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    run = json.loads((out / "run.json").read_text())
    assert (
        run["seed"] == 1 and run["cocarry_version"] and run["resolved_scenario"]["name"] == "paper2"
    )
    assert (out / "scenario.yaml").read_text().startswith("name: paper2")


def test_gif_animates_the_episode(tmp_path):
    from PIL import Image

    from cocarry.scenarios.loader import builtin_text

    short = tmp_path / "short.yaml"
    short.write_text(builtin_text("paper2").replace("time_limit_s: 60", "time_limit_s: 1.5"))
    out = tmp_path / "gif"
    result = CliRunner().invoke(app, ["simulate", str(short), "--out", str(out), "--gif"])
    assert result.exit_code == 0, result.output
    with Image.open(out / "episode.gif") as gif:
        assert gif.n_frames >= 10  # 1.5 s at 8 frames per simulated second
    assert json.loads((out / "episode.json").read_text())["end_reason"] == "time limit"


@pytest.mark.parametrize(("human", "role"), [("adversary", "adversarial"), ("follower", "neutral")])
def test_archetypes_show_their_character(paper4, human, role):
    m = run_episode(paper4, get_profile(human), seed=0).metrics
    assert max(m["roles"], key=m["roles"].get) == role


def test_an_interrupted_simulate_says_what_was_kept(tmp_path):
    import os
    import signal
    import subprocess
    import sys
    import time

    pytest.importorskip("rosbags")
    scenario = tmp_path / "wait.yaml"  # the robot as slave of a person who never pushes
    scenario.write_text(
        "name: wait\narena: {width: 8, height: 6}\nstart: {robot: [2, 2, 0]}\n"
        "goal: [6, 2]\nrobot_mode: slave\ntime_limit_s: 3000\n"
    )
    out, bag = tmp_path / "out", tmp_path / "run.mcap"
    proc = subprocess.Popen(
        [sys.executable, "-m", "cocarry", "simulate", str(scenario), "--human", "follower",
         "--out", str(out), "--record", str(bag)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=dict(os.environ),
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while not list(tmp_path.glob(".run.mcap.*")) and time.monotonic() < deadline:
        time.sleep(0.05)  # the bag is being built: the episode runs
    time.sleep(0.5)
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 130, stderr
    assert f"nothing was written to {out}" in stderr
    assert f"the bag so far is kept as {tmp_path / 'run.partial.mcap'}" in stderr
    assert (tmp_path / "run.partial.mcap").exists() and not out.exists()
