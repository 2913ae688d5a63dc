"""Outputs never replace what this run did not write (a user's file, a device, an earlier
run's results), and an episode folder is all old or all new (``cocarry.files``)."""

import errno
import json
import os
from pathlib import Path

import pytest
from typer.testing import CliRunner

from cocarry import files
from cocarry.cli import app
from cocarry.files import OutputRefused, claim_file, claim_folder, write_atomic, write_group


def snapshot(folder: Path) -> dict[str, bytes]:
    return {str(p.relative_to(folder)): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_a_new_path_and_this_runs_own_file_may_be_written(tmp_path):
    path = tmp_path / "deep" / "out.csv"
    claim_file(path)
    write_atomic(path, b"one")
    write_atomic(path, b"two")  # written earlier in this run
    assert path.read_bytes() == b"two"


def test_an_earlier_runs_result_is_never_replaced(tmp_path):
    write_group(tmp_path, {"a.json": b"old", "run.json": b"old"}, last="run.json")
    files.begin_run()
    before = snapshot(tmp_path)
    with pytest.raises(OutputRefused, match=r"a\.json: an earlier run's result"):
        write_group(tmp_path, {"a.json": b"new", "run.json": b"new"}, last="run.json")
    with pytest.raises(OutputRefused, match="earlier run"):
        write_atomic(tmp_path / "run.json", b"new")
    assert snapshot(tmp_path) == before


def test_resume_adopts_the_earlier_runs_unchanged_files_only(tmp_path):
    write_group(tmp_path / "ep", {"a.json": b"old", "run.json": b"old"}, last="run.json")
    write_atomic(tmp_path / "summary.json", b"old")
    files.begin_run()
    (tmp_path / "ep" / "a.json").write_bytes(b"edited by hand")
    assert files.adopt(tmp_path) == 2  # run.json and summary.json, not the edited a.json
    write_atomic(tmp_path / "summary.json", b"new")
    write_atomic(tmp_path / "ep" / "run.json", b"new")
    with pytest.raises(OutputRefused, match="did not write"):
        write_atomic(tmp_path / "ep" / "a.json", b"new")
    assert (tmp_path / "ep" / "a.json").read_bytes() == b"edited by hand"


def test_a_default_folder_that_is_taken_gets_the_next_free_name(tmp_path):
    base = tmp_path / "cocarry-results"
    assert files.fresh(base) == base and files.latest(base) == base
    base.mkdir()
    assert files.fresh(base) == base  # empty: free
    (base / "summary.json").write_bytes(b"an earlier run")
    (tmp_path / "cocarry-results-2").mkdir()
    (tmp_path / "cocarry-results-2" / "x").write_bytes(b"")
    assert files.fresh(base) == tmp_path / "cocarry-results-3"
    assert files.latest(base) == tmp_path / "cocarry-results-2"


@pytest.mark.parametrize("kind", ["file", "folder", "fifo", "symlink", "edited"])
def test_what_cocarry_did_not_write_is_refused(tmp_path, kind):
    path = tmp_path / "out.csv"
    if kind == "file":
        path.write_bytes(b"a user's data")
    elif kind == "folder":
        path.mkdir()
        (path / "inside.txt").write_bytes(b"a user's data")
    elif kind == "fifo":
        os.mkfifo(path)
    elif kind == "symlink":
        (tmp_path / "target").write_bytes(b"a user's data")
        path.symlink_to(tmp_path / "target")
    else:
        write_atomic(path, b"cocarry's")
        path.write_bytes(b"edited by hand since")
    before = snapshot(tmp_path)
    with pytest.raises(OutputRefused, match=r"out\.csv"):
        write_atomic(path, b"new")
    assert snapshot(tmp_path) == before
    assert os.path.lexists(path)


def test_a_device_node_is_refused():
    with pytest.raises(OutputRefused, match="/dev/null: a device"):
        claim_file(Path("/dev/null"))
    with pytest.raises(OutputRefused, match="not a folder"):
        claim_folder(Path("/dev/null"))


def test_a_file_where_a_folder_is_needed_is_refused(tmp_path):
    (tmp_path / "plain").write_bytes(b"x")
    with pytest.raises(OutputRefused, match="is not a folder"):
        claim_file(tmp_path / "plain" / "out.csv")
    with pytest.raises(OutputRefused, match="a file, not a folder"):
        claim_folder(tmp_path / "plain")


def test_other_files_in_an_output_folder_are_left_alone(tmp_path):
    (tmp_path / "notes.txt").write_bytes(b"mine")
    write_group(tmp_path, {"a.json": b"1", "done.json": b"2"}, last="done.json")
    assert (tmp_path / "notes.txt").read_bytes() == b"mine"
    with pytest.raises(OutputRefused, match=r"notes\.txt"):
        write_group(tmp_path, {"notes.txt": b"1", "done.json": b"2"}, last="done.json")
    assert (tmp_path / "notes.txt").read_bytes() == b"mine"


def test_a_group_is_all_old_when_a_write_fails(tmp_path):
    write_group(tmp_path, {"a.json": b"old a", "b.png": b"old b", "run.json": b"old"}, "run.json")
    before = snapshot(tmp_path)

    def full_disk(path: Path) -> None:
        path.write_bytes(b"half")
        raise OSError(errno.ENOSPC, "No space left on device")

    with pytest.raises(OSError, match="No space"):
        write_group(
            tmp_path, {"a.json": b"new a", "b.png": full_disk, "run.json": b"new"}, "run.json"
        )
    assert snapshot(tmp_path) == before
    assert not [
        p
        for p in tmp_path.iterdir()
        if p.name.startswith(".") and "ledger" not in p.name and p.name != files.LEDGER
    ]


def test_a_group_is_all_new_and_stale_members_go(tmp_path):
    write_group(tmp_path, {"a.json": b"old", "b.gif": b"old", "run.json": b"old"}, "run.json")
    write_group(tmp_path, {"a.json": b"new", "run.json": b"new"}, "run.json", stale=["b.gif"])
    assert snapshot(tmp_path) == {
        "a.json": b"new",
        "run.json": b"new",
        files.LEDGER: (tmp_path / files.LEDGER).read_bytes(),
    }


def test_an_episode_folder_of_a_version_before_the_ledger_is_never_replaced(tmp_path):
    (tmp_path / "run.json").write_text(json.dumps({"cocarry_version": "0.0.9"}))
    (tmp_path / "trace.csv").write_text("t\n0\n")
    with pytest.raises(OutputRefused, match=r"trace\.csv"):
        claim_folder(tmp_path, ["trace.csv", "run.json"])


def test_parallel_writers_keep_every_entry_of_a_shared_ledger(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    with ThreadPoolExecutor(8) as pool:
        list(pool.map(lambda i: write_atomic(tmp_path / f"{i}.bin", b"x" * i), range(40)))
    for i in range(40):
        assert files.is_own(tmp_path / f"{i}.bin")


# --- the commands ---------------------------------------------------------------------------


def refused(result, needle: str) -> None:
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], result.stderr


@pytest.fixture
def user_folder(tmp_path):
    folder = tmp_path / "existing"
    (folder / "sub").mkdir(parents=True)
    (folder / "a.txt").write_bytes(b"precious")
    (folder / "sub" / "b.txt").write_bytes(b"also precious")
    return folder


@pytest.mark.parametrize("verb", ["simulate", "play"])
def test_record_into_an_existing_folder_deletes_nothing(verb, user_folder, tmp_path, monkeypatch):
    before = snapshot(user_folder)
    args = [verb, "paper4", "--out", str(tmp_path / "ep"), "--record", str(user_folder)]
    if verb == "play":
        pytest.importorskip("pygame")
        monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
        (tmp_path / "s.yaml").write_text("events:\n  - {t: 0.5, key: escape}\n")
        args += ["--script", str(tmp_path / "s.yaml")]
    result = CliRunner().invoke(app, args)
    refused(result, str(user_folder))
    assert snapshot(user_folder) == before
    assert not (tmp_path / "ep").exists()


@pytest.mark.parametrize(
    "option", [["--record", "/dev/null"], ["--foxglove", "/dev/null"], ["--out", "/dev/null"]]
)
def test_simulate_never_replaces_a_device_node(option, tmp_path):
    args = ["simulate", "paper4", *option]
    if option[0] != "--out":
        args += ["--out", str(tmp_path / "ep")]
    refused(CliRunner().invoke(app, args), "/dev/null")
    assert Path("/dev/null").is_char_device()


def test_a_folder_named_like_a_bag_file_is_refused(user_folder, tmp_path):
    folder = user_folder.rename(tmp_path / "x.mcap")
    before = snapshot(folder)
    result = CliRunner().invoke(
        app, ["simulate", "paper4", "--out", str(tmp_path / "ep"), "--record", str(folder)]
    )
    refused(result, "x.mcap: a folder")
    assert snapshot(folder) == before


def test_simulate_into_a_users_folder_replaces_none_of_its_files(tmp_path):
    folder = tmp_path / "ep"
    folder.mkdir()
    (folder / "trace.csv").write_bytes(b"someone's trace")
    refused(CliRunner().invoke(app, ["simulate", "paper4", "--out", str(folder)]), "trace.csv")
    assert (folder / "trace.csv").read_bytes() == b"someone's trace"
    assert sorted(p.name for p in folder.iterdir()) == ["trace.csv"]


def test_export_out_never_replaces_what_is_there(tmp_path):
    runs = tmp_path / "runs"
    assert CliRunner().invoke(app, ["simulate", "paper1", "--out", str(runs / "a")]).exit_code == 0
    refused(
        CliRunner().invoke(app, ["export", str(runs), "--format", "csv", "--out", "/dev/null"]),
        "/dev/null",
    )
    assert Path("/dev/null").is_char_device()
    mine = tmp_path / "table.csv"
    mine.write_bytes(b"a user's table")
    refused(
        CliRunner().invoke(app, ["export", str(runs), "--format", "csv", "--out", str(mine)]),
        "table.csv",
    )
    assert mine.read_bytes() == b"a user's table"
    # nor an earlier export, nor an earlier episode: each command is a run of its own
    ok = tmp_path / "ok.csv"
    result = CliRunner().invoke(app, ["export", str(runs), "--format", "csv", "--out", str(ok)])
    assert result.exit_code == 0, result.output
    exported = ok.read_bytes()
    again = CliRunner().invoke(app, ["export", str(runs), "--format", "csv", "--out", str(ok)])
    refused(again, "an earlier run's result")
    assert "--resume" not in again.stderr  # (export has no --resume to offer)
    assert ok.read_bytes() == exported
    episode = (runs / "a" / "episode.json").read_bytes()
    twice = CliRunner().invoke(app, ["simulate", "paper1", "--seed", "1", "--out", str(runs / "a")])
    refused(twice, "an earlier run's result")
    assert "(write it elsewhere)" in twice.stderr and "--resume" not in twice.stderr
    assert (runs / "a" / "episode.json").read_bytes() == episode


def test_the_default_folders_never_write_over_an_earlier_run(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    for _ in range(2):
        result = CliRunner().invoke(app, ["simulate", "paper1"])
        assert result.exit_code == 0, result.output
    first = Path("cocarry-episodes") / "paper1-volunteer1-s0"
    second = Path("cocarry-episodes") / "paper1-volunteer1-s0-2"
    assert result.output.strip().endswith(str(second))
    assert (first / "run.json").exists() and (second / "run.json").exists()
    # an explicit --out that holds an earlier run's report is refused before any work
    write_atomic(tmp_path / "old" / "summary.json", b"an earlier run")
    refused(
        CliRunner().invoke(app, ["run", "--out", "old"]),
        "an earlier run's result; cocarry never replaces one (choose another --out, or --resume",
    )
    assert sorted(p.name for p in (tmp_path / "old").iterdir()) == [files.LEDGER, "summary.json"]


def test_a_screenshot_never_replaces_a_users_picture(tmp_path, monkeypatch):
    pytest.importorskip("pygame")
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    (tmp_path / "s.yaml").write_text("events:\n  - {t: 0.5, key: escape}\n")
    shot = tmp_path / "holiday.png"
    shot.write_bytes(b"a user's picture")
    args = ["play", "paper4", "--script", str(tmp_path / "s.yaml"), "--out", str(tmp_path / "ep")]
    refused(CliRunner().invoke(app, [*args, "--screenshot", str(shot)]), "holiday.png")
    assert shot.read_bytes() == b"a user's picture"
    mine = tmp_path / "frame.png"
    result = CliRunner().invoke(app, [*args, "--screenshot", str(mine)])
    assert result.exit_code == 0, result.output
    assert mine.read_bytes()[:4] == b"\x89PNG"


def test_piped_progress_is_a_line_now_and_then_with_the_time_left(capsys):
    from cocarry.cli.common import LineProgress

    now = [0.0]
    bar = LineProgress(every_s=10.0)
    bar.clock = lambda: now[0]
    task = bar.add_task("cocarry run", total=None, last="")
    bar.update(task, completed=0, total=40)
    now[0] = 12.0
    bar.update(task, completed=10, total=40, last="paper1 · volunteer1 · seed 0: ok")
    now[0] = 15.0
    bar.update(task, completed=11)  # within 10 s of the last line: quiet
    now[0] = 48.0
    bar.update(task, completed=40)
    lines = capsys.readouterr().err.strip().splitlines()
    assert lines == [
        "cocarry run: 10/40, 12 s, about 36 s left; paper1 · volunteer1 · seed 0: ok",
        "cocarry run: 40/40, 48 s; paper1 · volunteer1 · seed 0: ok",
    ]


def test_a_full_disk_is_one_line_naming_the_file_not_an_internal_error(
    tmp_path, monkeypatch, capsys
):
    import errno
    import sys

    import cocarry.experiments.batches.stress as stress
    from cocarry.cli import main

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device", str(tmp_path / "x.json"))

    monkeypatch.setattr(stress, "run_stress", full)
    monkeypatch.setattr(
        sys, "argv", ["cocarry", "stress", "--layouts", "1", "--out", str(tmp_path / "s")]
    )
    with pytest.raises(SystemExit) as ended:
        main()
    err = capsys.readouterr().err
    assert ended.value.code == 1
    assert "the disk is full (No space left on device writing " in err and "x.json" in err
    assert "internal error" not in err
