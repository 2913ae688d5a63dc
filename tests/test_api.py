"""cocarry from Python, and the list of parameters: what the command line does."""

import json

import pytest
from typer.testing import CliRunner

import cocarry
from cocarry.cli import app
from cocarry.errors import CocarryError


def test_simulate_from_python_gives_the_command_lines_episode(tmp_path):
    args = ["simulate", "paper3", "--seed", "1", "--set", "awareness.w_h=2"]
    result = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "cli")])
    assert result.exit_code == 0, result.output
    episode = cocarry.simulate("paper3", seed=1, set={"awareness.w_h": 2})
    written = json.loads((tmp_path / "cli" / "episode.json").read_text())
    assert json.loads(json.dumps(episode.metrics)) == {
        k: v for k, v in written.items() if k not in ("events", "contacts")
    }
    default = cocarry.simulate("paper3", seed=1)
    assert default.metrics["human_effort_Ns"] != episode.metrics["human_effort_Ns"]
    paths = cocarry.write(episode, tmp_path / "py")
    assert (tmp_path / "py" / "trace.csv").read_bytes() == (
        tmp_path / "cli" / "trace.csv"
    ).read_bytes()
    assert {p.name for p in paths} >= {"episode.json", "trace.csv", "trajectory.png"}
    with pytest.raises(CocarryError, match="w_hh"):
        cocarry.simulate("paper3", set={"awareness.w_hh": 2})


def test_params_lists_every_parameter_with_its_default():
    from cocarry.params import CycleParams

    result = CliRunner().invoke(app, ["params"])
    assert result.exit_code == 0
    assert "  awareness.w_h = 1.0" in result.stdout
    assert f"  force.f_max_N = {CycleParams().force.f_max_N}" in result.stdout
    assert "  sim.control_hz = " in result.stdout
    assert "  params.recovery_after_s = 4.0  (scenario file)" in result.stdout
    only = CliRunner().invoke(app, ["params", "planner."])
    assert all("planner" in line for line in only.stdout.splitlines())
    assert CliRunner().invoke(app, ["params", "nonsense"]).exit_code == 2
