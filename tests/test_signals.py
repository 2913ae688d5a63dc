"""Ctrl-C stops a command even where it was started with SIGINT ignored (a background job
of a script, as CI runs the tests): the live bridge's stop, and a run's, rely on it."""

import signal
import subprocess
import sys
import time


def test_sigint_stops_a_command_started_with_sigint_ignored(tmp_path):
    proc = subprocess.Popen(
        [sys.executable, "-m", "cocarry", "run", "--out", str(tmp_path / "r"), "--jobs", "1"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    time.sleep(4)  # started and into its episodes
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "interrupted" in err
