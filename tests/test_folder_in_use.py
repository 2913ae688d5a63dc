"""A folder in use by a running command is marked, a second command into it is told so,
a lock whose process has ended is taken over, and what a killed run left half-written is
tidied (``cocarry.files.hold``, ``cocarry.files.tidy``)."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest
from typer.testing import CliRunner

from cocarry import files
from cocarry.cli import app

HOLDER = """
import sys, time
from cocarry import files
with files.hold(sys.argv[1], "cocarry run"):
    print("held", flush=True)
    time.sleep(120)
"""


@pytest.fixture
def held(tmp_path):
    """A folder held by another process (killed at the end)."""
    folder = tmp_path / "out"
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLDER, str(folder)], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "held"
    yield folder, proc
    proc.kill()
    proc.wait()


def test_a_second_command_into_a_folder_in_use_is_told_who_holds_it(held):
    folder, proc = held
    result = CliRunner().invoke(app, ["run", "--seeds", "1", "--out", str(folder)])
    assert result.exit_code == 2
    line = result.stderr.strip()
    assert f"{folder}: in use by process {proc.pid} (cocarry run) since " in line
    assert "wait for it to finish, or choose another --out" in line
    assert sorted(p.name for p in folder.iterdir()) == [files.LOCK]  # nothing written
    with pytest.raises(files.FolderInUse), files.hold(folder, "cocarry stress"):
        pass


def test_a_lock_whose_process_was_killed_is_taken_over_and_the_leftovers_tidied(held):
    folder, proc = held
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    assert (folder / files.LOCK).exists()  # a killed process leaves its lock
    files.write_atomic(folder / "kept.json", b"{}")  # the folder holds cocarry's ledger
    fd, left = files.temporary(folder, "trace.csv", ".csv")  # a killed writer's
    os.close(fd)
    users = [folder / ".trace.csv.abcdefgh", folder / ".notes"]  # not marked: a user's
    for path in users:
        path.write_text("mine")
    out = folder / "episode"
    result = CliRunner().invoke(app, ["simulate", "paper1", "--out", str(folder)])
    assert result.exit_code == 0, result.output
    assert not os.path.exists(left)
    assert all(p.read_text() == "mine" for p in users)
    assert not (folder / files.LOCK).exists()  # released at the end
    assert not out.exists()
    assert (folder / "episode.json").exists()


def test_a_lock_file_cocarry_did_not_write_is_refused_and_kept(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    (folder / files.LOCK).write_text("not mine")
    refused = pytest.raises(files.OutputRefused, match="a file cocarry did not write")
    with refused, files.hold(folder, "cocarry run"):
        pass
    assert (folder / files.LOCK).read_text() == "not mine"


def test_a_lock_of_a_reused_pid_is_stale(tmp_path):
    folder = tmp_path / "out"
    folder.mkdir()
    me = {
        "written_by": "cocarry",
        "pid": os.getpid(),  # alive, but started at another time: another process
        "started": -1,
        "host": __import__("socket").gethostname(),
        "since": time.time() - 3600,
        "command": "cocarry run",
    }
    if files._started(os.getpid()) is None:
        pytest.skip("no /proc: a reused pid cannot be told from its process")
    (folder / files.LOCK).write_text(json.dumps({**me, "pid": 1 if os.getpid() != 1 else 2}))
    # pid 1 runs, started long ago, not when this lock says (-1): the lock is stale
    with files.hold(folder, "cocarry stress"):
        held = json.loads((folder / files.LOCK).read_text())
        assert held["pid"] == os.getpid() and held["command"] == "cocarry stress"
    assert not (folder / files.LOCK).exists()


def test_holding_again_in_one_process_is_a_no_op_and_a_new_folder_left_empty_goes(tmp_path):
    folder = tmp_path / "new"
    with files.hold(folder, "a"):
        with files.hold(folder, "b"):
            assert json.loads((folder / files.LOCK).read_text())["command"] == "a"
        assert (folder / files.LOCK).exists()
    assert not folder.exists()  # made for a command that wrote nothing
