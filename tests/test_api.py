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


_SIMULATE = """import runpy, sys
sys.argv = ["cocarry", "simulate", "paper1", "--out", *sys.argv[1:]]
try:
    runpy.run_module("cocarry", run_name="__main__")
except SystemExit:
    pass
print("scipy's graph search imported:", "scipy.sparse.csgraph" in sys.modules)
print("numba imported:", "numba" in sys.modules)
"""


def test_simulate_runs_plain_unless_asked_compiled_with_the_same_trace(tmp_path):
    """One of the paper's episodes: `cocarry simulate` never imports numba (loading it and
    the kernels costs what they save there) nor scipy's graph search; `--compiled` does
    import numba, and writes the same
    trace.csv to the byte. In-process, the command leaves the compiled paths as they
    were."""
    import subprocess
    import sys

    from cocarry import jit
    from cocarry.planning import kernels

    def simulate(*args: str) -> list[str]:
        done = subprocess.run(
            [sys.executable, "-c", _SIMULATE, *args], capture_output=True, text=True, check=True
        )
        return done.stdout.strip().splitlines()[-2:]

    # nor scipy's graph search (0.4 s to import): its few plans run in plain Python
    plain = ["scipy's graph search imported: False", "numba imported: False"]
    assert simulate(str(tmp_path / "plain")) == plain
    if kernels.HAVE_NUMBA:
        assert simulate(str(tmp_path / "compiled"), "--compiled")[-1] == "numba imported: True"
        plain, compiled = (tmp_path / k / "trace.csv" for k in ("plain", "compiled"))
        assert plain.read_bytes() == compiled.read_bytes()
    before = jit.ENABLED
    result = CliRunner().invoke(app, ["simulate", "paper1", "--out", str(tmp_path / "in")])
    assert result.exit_code == 0, result.output
    assert jit.ENABLED is before


def test_params_lists_every_parameter_with_its_default():
    from cocarry.params import CycleParams

    result = CliRunner().invoke(app, ["params"])
    assert result.exit_code == 0
    assert "  awareness.w_h = 1.0" in result.stdout
    assert f"  force.f_max_N = {CycleParams().force.f_max_N}" in result.stdout
    assert "  sim.control_hz = " in result.stdout
    assert "  params.recovery_after_s = 4.0\n" in result.stdout
    assert '  params.mode = "pia"  (a scenario file\'s robot_mode)' in result.stdout


@pytest.mark.parametrize(
    "path, value, read",
    [
        ("params.stale_timeout_s", 0.2, lambda p: p.stale_timeout_s),
        ("params.give_way_after_s", 0, lambda p: p.give_way_after_s),
        ("params.mode", "slave", lambda p: p.mode.value),
    ],
)
def test_every_listed_parameter_can_be_set_by_its_listed_path(path, value, read):
    from cocarry.scenarios import load_scenario
    from cocarry.scenarios.loader import with_overrides

    loaded = with_overrides(load_scenario("paper3"), [(path, value)])
    assert read(loaded.cycle_params) == value


def test_a_cycle_number_set_wrong_names_its_path(tmp_path):
    runner = CliRunner()
    out = str(tmp_path / "o")
    bad = runner.invoke(
        app, ["simulate", "paper1", "--set", "params.stale_timeout_z=1", "--out", out]
    )
    assert bad.exit_code == 2 and "did you mean 'stale_timeout_s'?" in bad.stderr
    bad = runner.invoke(app, ["simulate", "paper1", "--set", "params.mode=boss", "--out", out])
    assert (
        bad.exit_code == 2
        and "params.mode must be one of ['pia', 'teacher', 'slave']" in bad.stderr
    )
    only = CliRunner().invoke(app, ["params", "planner."])
    assert all("planner" in line for line in only.stdout.splitlines())
    assert CliRunner().invoke(app, ["params", "nonsense"]).exit_code == 2


def test_the_version_is_said_once_and_installed_as_said():
    import importlib.metadata
    import subprocess
    import sys
    import tomllib
    from pathlib import Path

    import cocarry

    project = tomllib.loads((Path(__file__).parents[1] / "pyproject.toml").read_text())
    assert "version" not in project["project"] and "version" in project["project"]["dynamic"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "cocarry.__version__"}
    assert importlib.metadata.version("cocarry") == cocarry.__version__  # this install's
    code = "import sys, cocarry; print(cocarry.__version__, 'importlib.metadata' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == [cocarry.__version__, "False"]  # no metadata look-up (60 ms)


def test_a_refusal_of_a_set_value_names_no_line_of_a_text_the_user_never_saw(tmp_path):
    out = str(tmp_path / "o")
    bad = CliRunner().invoke(
        app, ["simulate", "paper1", "--set", "geometry.bar_length_m=0.1", "--out", out]
    )
    assert bad.exit_code == 2
    assert "paper1 with --set: params.geometry.bar_length_m: a bar of 0.1 m" in bad.stderr
    assert "(line" not in bad.stderr
