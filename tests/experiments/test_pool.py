"""The worker pool's pipes: answers that arrive together are all read, and a job larger
than a pipe holds is handed over without waiting for the worker to read it."""

import subprocess
import sys

import pytest

from cocarry.experiments.batches.pool import WorkerCrashed, _answer, _Inbox, _Outbox


def test_answers_that_come_in_one_read_are_all_taken():
    code = 'import sys; sys.stdout.write(\'{"metrics": 1}\\n{"metrics": 2}\\n{"metr\')'
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, bufsize=0)
    proc.wait()  # both lines and a part of a third are in the pipe now
    inbox = _Inbox(proc)
    assert [_answer(line) for line in inbox.read()] == [1, 2]
    with pytest.raises(WorkerCrashed, match="ended early"):  # the third never ends
        inbox.read()
    proc.stdout.close()


def test_a_large_job_is_handed_over_while_the_worker_is_busy(tmp_path):
    go = tmp_path / "go"
    code = (  # busy until told to read, then says how much it read; untold in 20 s, it ends
        "import os, sys, time\n"
        "end = time.time() + 20\n"
        f"while not os.path.exists({str(go)!r}):\n"
        "    time.sleep(0.01)\n"
        "    if time.time() > end: sys.exit(3)\n"
        "print(len(sys.stdin.buffer.readline()), flush=True)\n"
    )
    proc = subprocess.Popen(
        [sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE
    )
    outbox = _Outbox(proc)
    line = b"x" * (1 << 20) + b"\n"  # 1 MiB: sixteen pipes' worth
    outbox.put(line)  # returns at once; written directly, this would wait for the reader
    go.touch()  # only now does the worker read
    outbox.flush()
    assert int(proc.stdout.readline()) == len(line)
    outbox.close()
    proc.stdin.close()
    proc.wait()
    proc.stdout.close()
