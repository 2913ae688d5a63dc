"""The protocol runner: parallel, on Dask, resumable, and the default run's result."""

import json
import socket

import pytest
from typer.testing import CliRunner

from cocarry import files
from cocarry.cli import app
from cocarry.experiments.batches import protocol
from cocarry.experiments.batches.protocol import run_specs
from cocarry.experiments.batches.specs import EpisodeSpec, ProtocolError
from cocarry.files import OutputRefused

SPECS = [
    EpisodeSpec("paper2", "volunteer1", 0),
    EpisodeSpec("paper4", "volunteer3", 1),
    EpisodeSpec("paper1", "volunteer2", 0),
]


def records(metrics):
    return json.dumps(metrics, sort_keys=True)


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    return run_specs(SPECS, tmp_path_factory.mktemp("serial"), jobs=1, pictures="none")


def test_two_jobs_give_the_same_records_as_one(serial, tmp_path):
    assert records(run_specs(SPECS, tmp_path, jobs=2, pictures="none")) == records(serial)
    assert [m["scenario"] for m in serial] == ["paper2", "paper4", "paper1"]


def test_a_dask_cluster_gives_the_same_records(serial, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(
        n_workers=1,
        threads_per_worker=1,
        processes=True,
        host="127.0.0.1",
        dashboard_address="127.0.0.1:0",
    ) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        assert cluster.dashboard_link.startswith("http://127.0.0.1:")
        got = run_specs(SPECS, tmp_path, dask=cluster.scheduler_address, pictures="none")
    assert records(got) == records(serial)


def test_an_unreachable_dask_scheduler_is_a_clear_error(tmp_path):
    pytest.importorskip("distributed")
    with socket.socket() as s:  # a free port nobody listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with pytest.raises(ProtocolError, match="cannot reach the Dask scheduler"):
        run_specs(SPECS[:1], tmp_path, dask=f"tcp://127.0.0.1:{port}")


def test_resume_redoes_only_what_is_missing(serial, tmp_path, monkeypatch):
    run_specs(SPECS, tmp_path, pictures="none")
    (tmp_path / SPECS[1].folder / "run.json").unlink()  # as if interrupted while writing
    files.begin_run()  # the resume is a later command: it continues the earlier run
    with pytest.raises(OutputRefused, match="an earlier run's result"):
        run_specs(SPECS, tmp_path, pictures="none")  # without --resume: refused, nothing lost
    assert (tmp_path / SPECS[1].folder / "episode.json").exists()
    ran = []
    real = protocol.run_spec

    def counting(spec, out, pictures="all", record=None, run=None, traces="npz"):
        ran.append(spec)
        return real(spec, out, pictures, record, run, traces)

    monkeypatch.setattr(protocol, "run_spec", counting)
    again = run_specs(SPECS, tmp_path, resume=True, pictures="none")
    assert ran == [SPECS[1]]
    assert records(again) == records(serial)


def test_an_interrupted_run_keeps_what_finished(tmp_path):
    def stop_after_first(done, total, episode):
        if episode is not None:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_specs(SPECS, tmp_path, progress=stop_after_first, pictures="none")
    assert json.loads((tmp_path / SPECS[0].folder / "episode.json").read_text())["success"]
    assert not (tmp_path / SPECS[1].folder).exists()


def test_the_default_run_shows_the_papers_effect(tmp_path):
    out = tmp_path / "results"
    result = CliRunner().invoke(app, ["run", "--out", str(out), "--jobs", "2"])
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    episodes = summary["episodes"]
    assert len(episodes) == 5 * 3 * 3
    assert all(e["success"] for e in episodes)

    def share(scenario, roles):
        eps = [e for e in episodes if e["scenario"] == scenario]
        return sum(sum(e["roles"][r] for r in roles) for e in eps) / len(eps)

    def force(scenario):
        eps = [e for e in episodes if e["scenario"] == scenario]
        return sum(e["mean_human_force_N"] for e in eps) / len(eps)

    assert share("paper3", ["adversarial", "neutral"]) > share("paper4", ["adversarial", "neutral"])
    assert share("paper4", ["collaborative", "master"]) > share(
        "paper3", ["collaborative", "master"]
    )
    assert force("paper3") > 1.5 * force("paper4")
    assert all(check["holds"] for check in summary["paper_checks"])
    for name in (
        "roles_map3_vs_map4.png",
        "force_map3_vs_map4.png",
        "trajectories.png",
        "role_timelines.png",
        "metrics.csv",
        "report.md",
    ):
        assert (out / name).stat().st_size > 0
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 4 and "agrees" in html
    assert len((out / "metrics.csv").read_text().splitlines()) == 46
    # each episode's trace is its archive, by default (--traces csv or both for the text)
    folders = [p.parent for p in out.rglob("run.json")]
    assert len(folders) == 45
    assert all((f / "trace.npz").is_file() and not (f / "trace.csv").exists() for f in folders)


def test_sweep_writes_a_table_and_a_plot(tmp_path):
    result = CliRunner().invoke(
        app,
        ["sweep", "paper2", "--set", "awareness.w_h=0.5,2", "--out", str(tmp_path), "--jobs", "1"],
    )
    assert result.exit_code == 0, result.output
    lines = (tmp_path / "sweep.csv").read_text().splitlines()
    assert lines[0].startswith("awareness.w_h,seed,success,end_reason,failure") and len(lines) == 3
    assert (tmp_path / "sweep.png").stat().st_size > 0
    assert "2/2 runs succeeded" in result.output and "failed:" not in result.output


def test_a_sweep_names_its_failed_runs_on_the_terminal_and_in_its_table(tmp_path):
    # at 2 cm/s the pair cannot get anywhere: the watch ends it "stuck" after 20 s
    result = CliRunner().invoke(
        app,
        ["sweep", "paper2", "--set", "limits.v_max_mps=0.02,0.9", "--out", str(tmp_path),
         "--jobs", "1"],
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "1/2 runs succeeded" in result.output
    folder = tmp_path / "runs" / "limits.v_max_mps=0.02" / "seed0"
    assert "  failed: limits.v_max_mps=0.02 · seed 0: stuck for 20 s" in result.output
    assert f"({folder})" in result.output and (folder / "episode.json").is_file()
    import csv

    with open(tmp_path / "sweep.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [(r["success"], r["end_reason"]) for r in rows] == [
        ("False", "stuck"), ("True", "goal reached")
    ]  # fmt: skip
    assert rows[0]["failure"].startswith("stuck for 20 s") and rows[1]["failure"] == ""


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["sweep", "paper9", "--set", "awareness.w_h=1"], "no such scenario file"),
        (["sweep", "paper2", "--set", "awareness.w_hh=1"], "did you mean 'w_h'?"),
        (["sweep", "paper2", "--set", "awareness.w_h=-1"], "must be a finite number > 0"),
        (["sweep", "paper2", "--set", "w_h"], "expected PATH=V1,V2"),
        (["run", "--seeds", "0"], "--seeds must be at least 1"),
        (["run", "--traces", "xml"], "--traces must be one of csv, npz, both, got 'xml'"),
        (["sweep", "paper2", "--set", "awareness.w_h=1", "--traces", "txt"], "--traces must be"),
    ],
)
def test_bad_arguments_exit_2_with_a_clear_message(args, message, tmp_path):
    result = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "x")])
    assert result.exit_code == 2, result.output
    assert message in result.stderr and len(result.stderr.strip().splitlines()) == 1


def test_set_reads_numbers_as_the_scenario_files_do():
    from cocarry.experiments.batches.sweep import parse_set

    assert parse_set("force.f_max_N=6e1,1.5E+1,7") == ("force.f_max_N", [60.0, 15.0, 7])
    _, (tiny,) = parse_set("planner.resolution_m=1e-300")
    assert isinstance(tiny, float) and tiny == 1e-300


def test_run_records_one_bag_per_episode(tmp_path):
    pytest.importorskip("rosbags")
    from cocarry.io.replay import replay

    # two worker processes: the bags must come from the workers too
    metrics = run_specs(
        SPECS[:2], tmp_path / "out", jobs=2, pictures="none", record=tmp_path / "bags"
    )
    bags = sorted(p.name for p in (tmp_path / "bags").glob("*.mcap"))
    assert bags == ["paper2_volunteer1_seed0.mcap", "paper4_volunteer3_seed1.mcap"]
    replayed, _ = replay(tmp_path / "bags" / bags[1])
    assert replayed.metrics["roles"] == pytest.approx(metrics[1]["roles"])


def test_episode_folders_never_leave_the_output_folder(tmp_path):
    spec = EpisodeSpec("../../../outside.yaml", "../person", 0)
    assert spec.folder == "episodes/outside/person/seed0"
    assert (tmp_path / spec.folder).resolve().is_relative_to(tmp_path.resolve())


def test_a_killed_and_resumed_run_gives_the_uninterrupted_summary(tmp_path):
    from cocarry.experiments.batches.protocol import run_protocol

    whole = run_protocol(tmp_path / "whole", seeds=1, jobs=2)
    calls = []

    def stop_midway(done, total, episode):
        calls.append(done)
        if episode is not None and done == 7:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        run_protocol(tmp_path / "cut", seeds=1, jobs=1, progress=stop_midway)
    assert len(list((tmp_path / "cut").glob("episodes/*/*/seed0/run.json"))) == 7
    files.begin_run()  # resumed by a later command, its workers in the new run
    resumed = run_protocol(tmp_path / "cut", seeds=1, jobs=2, resume=True)
    assert json.dumps(resumed["episodes"], sort_keys=True) == json.dumps(
        whole["episodes"], sort_keys=True
    )
    assert (tmp_path / "cut" / "summary.json").read_text() == (
        tmp_path / "whole" / "summary.json"
    ).read_text()


def test_a_run_on_workers_leaves_no_process_behind(tmp_path):
    import os
    import subprocess
    import sys

    code = (
        "from pathlib import Path\n"
        "from cocarry.experiments.batches.specs import EpisodeSpec\n"
        "from cocarry.experiments.batches.protocol import run_specs\n"
        "specs = [EpisodeSpec('paper2', 'volunteer1', k) for k in range(3)]\n"
        f"run_specs(specs, Path({str(tmp_path / 'out')!r}), jobs=3, pictures='none')\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], start_new_session=True)
    assert proc.wait(timeout=300) == 0
    with pytest.raises(ProcessLookupError):  # its process group is empty: no worker is left
        os.killpg(proc.pid, 0)
    assert len(list((tmp_path / "out").glob("episodes/paper2/volunteer1/seed*/run.json"))) == 3


def test_a_workers_bad_input_is_said_in_the_command(tmp_path):
    from cocarry.experiments.batches.pool import WorkerFailed

    specs = [EpisodeSpec("paper2", "volunteer9", 0), EpisodeSpec("paper2", "volunteer1", 0)]
    with pytest.raises(WorkerFailed, match="volunteer9"):
        run_specs(specs, tmp_path, jobs=2, pictures="none")
