"""The bridge against a real ROS 1 master on 127.0.0.1, with the loop-back rig.

Needs Debian's ROS 1 packages (see docs/live.md); skipped without them unless
``COCARRY_REQUIRE_ROS=1`` (as in CI), where their absence fails. Tolerances against
``cocarry simulate``: ``loopback``'s doc.
"""

import csv
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.live import loopback


def _have_ros() -> bool:
    """rospy and the messages import (asked in a process of its own: this one may hold
    ROS 2's messages of the same names), and rosmaster is there."""
    probe = "from cocarry.live.ros1 import ros1; ros1()"
    found = subprocess.run([sys.executable, "-c", probe], capture_output=True, timeout=60)
    return found.returncode == 0 and shutil.which("rosmaster") is not None


if not _have_ros():
    if os.environ.get("COCARRY_REQUIRE_ROS") == "1":
        raise RuntimeError("COCARRY_REQUIRE_ROS=1 but ROS 1 (rospy, rosmaster) is missing")
    pytest.skip(
        "ROS 1 is not installed (apt-get install python3-rospy ...)", allow_module_level=True
    )


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def master(tmp_path_factory):
    port = _free_port()
    home = tmp_path_factory.mktemp("roshome")
    env = {
        **os.environ,
        "ROS_MASTER_URI": f"http://127.0.0.1:{port}",
        "ROS_IP": "127.0.0.1",
        "ROS_HOME": str(home),
    }
    proc = subprocess.Popen(
        ["rosmaster", "--core", "-p", str(port)],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 15
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            break
        except OSError:
            if time.monotonic() > deadline:
                proc.kill()
                raise RuntimeError("rosmaster did not start") from None
            time.sleep(0.1)
    yield env
    proc.send_signal(signal.SIGINT)
    try:
        proc.wait(10)
    except subprocess.TimeoutExpired:
        proc.kill()


def _config(tmp_path, env, scenario):
    path = tmp_path / "live.yaml"
    path.write_text(f"scenario: {scenario}\nrate_hz: 100\nmaster_uri: {env['ROS_MASTER_URI']}\n")
    return path


def test_paper1_through_the_master_matches_simulate(master, tmp_path):
    config = _config(tmp_path, master, "paper1")
    episode, live, measured, out = loopback.loop(tmp_path, config, master)
    loopback.assert_close(episode, loopback.direct("paper1"))
    stats = live["stats"]
    assert stats["ticks"] > 1000 and stats["jitter_median_ms"] >= 0.0  # measured, not judged
    assert live["messages"]["wrench"] > 1000 and live["messages"]["robot_pose"] > 1000
    assert live["ros"] == 1 and measured["input_to_command"]["measured"] > 500
    assert "jitter median" in out and "ROS 1 (master" in out


def test_paper4_button_over_joy_replans_as_in_simulate(master, tmp_path):
    episode, _, _, _ = loopback.loop(tmp_path, _config(tmp_path, master, "paper4"), master)
    loopback.assert_close(episode, loopback.direct("paper4"))
    texts = [e["text"] for e in episode["events"] if e["source"] == "robot"]
    assert any(t.startswith("accepted route_not_allowed") for t in texts)
    assert 0.0 <= episode["press_to_replan_s"] <= 0.2  # a few ticks of transport at most


def test_killing_the_wrench_publisher_brakes_within_the_acceleration_limit(master, tmp_path):
    config = _config(tmp_path, master, loopback.short_scenario(tmp_path, 6))
    loopback.loop(tmp_path, config, master, rig_args=("--kill-wrench-at", "3.0"))
    loopback.assert_brakes_within_the_limits(tmp_path, 3.0)


def test_dry_run_sends_nothing_on_cmd_vel(master, tmp_path):
    config = _config(tmp_path, master, loopback.short_scenario(tmp_path, 2))
    episode, live, _, _ = loopback.loop(tmp_path, config, master, bridge_args=("--dry-run",))
    with (tmp_path / "rig" / "cmd_vel.csv").open() as f:
        assert list(csv.DictReader(f)) == []
    assert episode["path_length_m"] < 0.01  # the robot never moved
    assert live["stats"]["ticks"] > 100


def test_no_master_is_a_clear_error(tmp_path):
    port = _free_port()
    config = tmp_path / "live.yaml"
    config.write_text(f"scenario: paper1\nmaster_uri: http://127.0.0.1:{port}\n")
    env = {**os.environ, "ROS_IP": "127.0.0.1", "COCARRY_MASTER_TIMEOUT_S": "1"}
    r = subprocess.run(
        [sys.executable, "-m", "cocarry", "live", "--config", str(config)],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2
    assert "no ROS master" in r.stderr and "Traceback" not in r.stderr
    assert not Path(tmp_path / "bridge").exists()


@pytest.mark.parametrize("hostname", [socket.gethostname(), "0.0.0.0"])
def test_the_bridge_listens_on_loopback_whatever_ros_hostname_says(master, tmp_path, hostname):
    config = _config(tmp_path, master, "paper1")
    env = {**master, "ROS_HOSTNAME": hostname, "ROS_IP": "0.0.0.0"}
    bridge = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "cocarry",
            "live",
            "--config",
            str(config),
            "--dry-run",
            "--duration",
            "20",
        ],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 60
        addresses: set[str] = set()
        while len(addresses) < 1 and time.monotonic() < deadline:  # XML-RPC and TCPROS
            time.sleep(0.5)
            addresses = loopback.listening(bridge.pid)["tcp"]
            if bridge.poll() is not None:
                break
        time.sleep(1.0)
        addresses = loopback.listening(bridge.pid)["tcp"]
    finally:
        bridge.send_signal(signal.SIGINT)
        _, err = bridge.communicate(timeout=30)
    assert addresses, err
    assert addresses == {"127.0.0.1"}, addresses
