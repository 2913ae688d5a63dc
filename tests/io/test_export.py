"""cocarry export: episodes to one tidy table, read back with independent readers."""

import csv
import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from cocarry.experiments.episode.loop import run_episode
from cocarry.experiments.reports.outputs import write_episode
from cocarry.humans import get_profile
from cocarry.io.export import COLUMNS, ExportError, export_runs
from cocarry.scenarios import load_scenario

NAMES = [c[0] for c in COLUMNS]


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    for scenario, seed in (("paper1", 0), ("paper4", 1)):
        loaded = load_scenario(scenario)
        result = run_episode(loaded, get_profile("volunteer2"), seed)
        write_episode(result, loaded, root / "episodes" / scenario, figure=False)
    return root


def _trace(root, scenario):
    with (root / "episodes" / scenario / "trace.csv").open() as f:
        return list(csv.DictReader(f))


def _check(columns, root):
    """The columns (name -> sequence) against the traces they came from."""
    assert list(columns) == NAMES
    episodes = list(columns["episode"])
    for scenario, seed in (("paper1", 0), ("paper4", 1)):
        rows = _trace(root, scenario)
        idx = [i for i, e in enumerate(episodes) if e == f"episodes/{scenario}"]
        assert len(idx) == len(rows)
        first, last = idx[0], idx[-1]
        assert float(columns["t"][first]) == float(rows[0]["t"])
        assert float(columns["robot_x"][last]) == pytest.approx(float(rows[-1]["robot_x"]))
        assert int(columns["seed"][first]) == seed
        assert columns["source"][first] == "simulated"
        # the target 1 s ahead is the force 100 ticks later, empty past the end
        assert float(columns["human_fx_ahead"][first]) == pytest.approx(
            float(rows[100]["human_fx"])
        )
        tail = columns["human_fx_ahead"][last]
        assert tail in ("", None) or math.isnan(float(tail))
        assert columns["role_human"][first] == rows[0]["role_human"]
        # the episode's verdict on every one of its rows
        meta = json.loads((root / "episodes" / scenario / "episode.json").read_text())
        assert {int(columns["success"][i]) for i in idx} == {int(meta["success"])}
        assert {columns["end_reason"][i] for i in idx} == {meta["end_reason"]}
        assert {columns["failure"][i] or "" for i in idx} == {meta["failure"] or ""}


def test_csv_round_trip_with_documented_columns(runs, tmp_path):
    out = tmp_path / "d.csv"
    path, episodes, n = export_runs(runs, "csv", out)
    assert (path, episodes) == (out, 2)
    with out.open() as f:
        reader = csv.reader(f)
        head = next(reader)
        data = list(reader)
    assert len(data) == n
    _check({name: [r[i] for r in data] for i, name in enumerate(head)}, runs)
    doc = json.loads((tmp_path / "d.csv.columns.json").read_text())
    units = {c["name"]: c["unit"] for c in doc["columns"]}
    assert units["human_fx"] == "N" and units["t"] == "s" and units["robot_theta"] == "rad"
    assert doc["horizon_s"] == 1.0


def test_a_failed_episode_carries_its_reason_on_every_row(runs, tmp_path):
    import shutil

    root = tmp_path / "r"
    shutil.copytree(runs / "episodes" / "paper1", root / "episodes" / "paper1")
    meta_path = root / "episodes" / "paper1" / "episode.json"
    meta = json.loads(meta_path.read_text())
    meta.update(success=False, end_reason="stuck", failure="stuck at (4.10, 2.00): tried back off")
    meta_path.write_text(json.dumps(meta))
    out = tmp_path / "d.csv"
    export_runs(root, "csv", out)
    with out.open() as f:
        rows = list(csv.DictReader(f))
    assert {(r["success"], r["end_reason"], r["failure"]) for r in rows} == {
        ("0", "stuck", "stuck at (4.10, 2.00): tried back off")
    }
    del meta["success"]  # an episode that does not say
    meta_path.write_text(json.dumps(meta))
    export_runs(root, "csv", tmp_path / "e.csv")
    with (tmp_path / "e.csv").open() as f:
        assert {r["success"] for r in csv.DictReader(f)} == {"-1"}


def test_npz_round_trip_without_pickle(runs, tmp_path):
    out = tmp_path / "d.npz"
    export_runs(runs, "npz", out)
    with np.load(out, allow_pickle=False) as z:
        columns = {name: z[name] for name in NAMES}
    assert columns["t"].dtype == np.float64 and columns["seed"].dtype == np.int64
    _check(columns, runs)


def test_parquet_round_trip_with_units_in_the_schema(runs, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    out = tmp_path / "d.parquet"
    export_runs(runs, "parquet", out)
    table = pq.read_table(out)
    assert table.column_names == NAMES
    field = table.schema.field("wrench_tz")
    assert field.metadata[b"unit"].decode() == "N·m"
    columns = {name: table.column(name).to_pylist() for name in NAMES}
    columns["human_fx_ahead"] = [math.nan if v is None else v for v in columns["human_fx_ahead"]]
    _check(columns, runs)


def test_a_horizon_shifts_the_target(runs, tmp_path):
    export_runs(runs, "npz", tmp_path / "h.npz", horizon_s=0.5)
    with np.load(tmp_path / "h.npz") as z:
        rows = _trace(runs, "paper1")
        first = int(np.flatnonzero(z["episode"] == "episodes/paper1")[0])
        assert z["human_fx_ahead"][first] == pytest.approx(float(rows[50]["human_fx"]))


@pytest.mark.parametrize("horizon", ["1e308", "inf", "0", "-1", "90000"])
def test_a_horizon_out_of_range_is_refused_in_one_line(runs, tmp_path, horizon):
    from typer.testing import CliRunner

    from cocarry.cli import app

    out = tmp_path / "x.csv"
    args = ["export", str(runs), "--format", "csv", "--out", str(out), "--horizon", horizon]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2, result.output
    assert "--horizon must be more than 0 and at most 86400 seconds" in result.stderr
    assert not out.exists()


def test_a_broken_episode_is_skipped_with_its_name_and_none_is_an_error(runs, tmp_path):
    broken = tmp_path / "runs"
    (broken / "bad").mkdir(parents=True)
    (broken / "bad" / "episode.json").write_text("{not json")
    (broken / "bad" / "trace.csv").write_text("t,robot_x\n")
    warnings = []
    with pytest.raises(ExportError, match="none of the 1 episodes"):
        export_runs(broken, "csv", warn=warnings.append)
    assert "bad/episode.json" in warnings[0]
    assert not (broken / "dataset.csv").exists()
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ExportError, match="no episodes"):
        export_runs(empty, "csv")
    with pytest.raises(ExportError, match="--format"):
        export_runs(runs, "xlsx")


def test_cli_export_and_bad_input(runs, tmp_path):
    env = {**os.environ}
    r = subprocess.run(
        [
            sys.executable,
            "-m",
            "cocarry",
            "export",
            str(runs),
            "--format",
            "csv",
            "--out",
            str(tmp_path / "o.csv"),
        ],
        capture_output=True,
        text=True,
        env=env,
    )
    assert r.returncode == 0, r.stderr
    assert "2 episodes" in r.stdout and (tmp_path / "o.csv").exists()
    r = subprocess.run(
        [sys.executable, "-m", "cocarry", "export", str(tmp_path / "nowhere"), "--format", "csv"],
        capture_output=True,
        text=True,
        env=env,
    )
    assert r.returncode == 2 and "not a folder" in r.stderr and "Traceback" not in r.stderr


@pytest.mark.parametrize(
    "change, needle",
    [
        ({"seed": "abc"}, "seed is 'abc', not an integer"),
        ({"seed": 1e400}, "seed is inf, not an integer"),
        ({"seed": True}, "seed is True, not an integer"),
        ({"seed": None}, "seed is missing"),
        ({"scenario": 3}, "scenario is 3, not a name"),
    ],
)
def test_an_episode_without_an_integer_seed_or_a_name_is_skipped_by_name(
    runs, tmp_path, change, needle
):
    import shutil

    root = tmp_path / "runs"
    shutil.copytree(runs / "episodes", root)
    bad = root / "paper4" / "episode.json"
    metrics = json.loads(bad.read_text())
    for key, value in change.items():
        if value is None:
            metrics.pop(key)
        else:
            metrics[key] = value
    bad.write_text(json.dumps(metrics).replace("Infinity", "1e400"))
    warnings, said = [], []
    out, episodes, rows = export_runs(root, "csv", warn=warnings.append, say=said.append)
    assert episodes == 1 and rows == len(_trace(runs, "paper1"))
    assert len(warnings) == 1 and needle in warnings[0] and "paper4/episode.json" in warnings[0]
    assert "exported 1 of 2 episodes; 1 skipped" in said[-1]
    with out.open() as f:
        assert {r["episode"] for r in csv.DictReader(f)} == {"paper1"}


def test_a_table_that_is_not_an_episodes_trace_is_skipped_by_name(runs, tmp_path):
    import shutil

    root = tmp_path / "runs"
    shutil.copytree(runs / "episodes", root)
    (root / "paper4" / "trace.csv").write_text("t,robot_x,colour\n0.0,1.0,red\n")
    warnings = []
    _, episodes, _ = export_runs(root, "csv", warn=warnings.append)
    assert episodes == 1
    assert "not an episode's trace: no robot_y, robot_theta, human_fx, human_fy" in warnings[0]


def test_cli_export_counts_what_it_skipped(runs, tmp_path):
    import shutil

    root = tmp_path / "runs"
    shutil.copytree(runs / "episodes", root)
    (root / "junk").mkdir()
    (root / "junk" / "episode.json").write_text('{"scenario": "x", "human": "y", "seed": "abc"}')
    (root / "junk" / "trace.csv").write_text("t\n0\n")
    r = subprocess.run(
        [sys.executable, "-m", "cocarry", "export", str(root), "--format", "csv"],
        capture_output=True,
        text=True,
    )
    assert r.returncode == 0, r.stderr
    assert "warning: skipped:" in r.stderr and "junk/episode.json: seed is 'abc'" in r.stderr
    assert "exported 2 of 3 episodes; 1 skipped" in r.stderr
    assert "2 episodes" in r.stdout


def test_an_archived_trace_exports_as_its_text_does(tmp_path):
    """A run's trace.npz (the batch runs' default) and the same episode's trace.csv give
    the same table, value for value."""
    loaded = load_scenario("paper4")
    result = run_episode(loaded, get_profile("volunteer3"), 2)
    for traces in ("csv", "npz"):
        write_episode(result, loaded, tmp_path / traces / "e", figure=False, traces=traces)
    assert not (tmp_path / "npz" / "e" / "trace.csv").exists()
    tables = {}
    for traces in ("csv", "npz"):
        path, episodes, rows = export_runs(tmp_path / traces, "npz")
        assert (episodes, rows) == (1, len(result.trace))
        with np.load(path, allow_pickle=False) as archive:
            tables[traces] = {n: archive[n] for n in archive.files}
    assert list(tables["csv"]) == list(tables["npz"]) == NAMES
    for name in NAMES:
        np.testing.assert_array_equal(tables["npz"][name], tables["csv"][name], err_msg=name)
    cut = tmp_path / "cut"
    write_episode(result, loaded, cut / "e", figure=False, traces="npz")
    data = (cut / "e" / "trace.npz").read_bytes()
    (cut / "e" / "trace.npz").write_bytes(data[: len(data) // 3])
    warnings = []
    with pytest.raises(ExportError, match="none of the 1 episodes could be read"):
        export_runs(cut, "csv", warn=warnings.append)
    assert len(warnings) == 1 and "trace.npz: not a readable trace.npz" in warnings[0]
