"""The bridge against a real ROS 1 master on 127.0.0.1, with the loop-back rig.

Needs Debian's ROS 1 packages (see docs/live.md); skipped without them unless
``COCARRY_REQUIRE_ROS=1`` (as in CI), where their absence fails.

Tolerances against a direct ``cocarry simulate`` run of the same person and seed (the
loop runs on two unsynchronised 100 Hz clocks, so commands arrive a tick or two later):
same success, button presses and replans; time within 0.5 s; effort and peak force
within 10 %; each role's share within 0.05.
"""

import csv
import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cocarry.experiments.episode import run_episode
from cocarry.humans import get_profile
from cocarry.scenarios import load_scenario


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


def _loop(tmp_path, env, scenario, *rig_args, bridge_args=()):
    """Bridge and rig through the master; the rig's episode and the bridge's live.json."""
    config = _config(tmp_path, env, scenario)
    cocarry = [sys.executable, "-m", "cocarry"]
    bridge = subprocess.Popen(
        [
            *cocarry,
            "live",
            "--config",
            str(config),
            "--out",
            str(tmp_path / "bridge"),
            *bridge_args,
        ],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        rig = subprocess.run(
            [
                *cocarry,
                "live-rig",
                "--config",
                str(config),
                "--out",
                str(tmp_path / "rig"),
                *rig_args,
            ],
            env=env,
            capture_output=True,
            text=True,
            timeout=180,
        )
    finally:
        bridge.send_signal(signal.SIGINT)
        out, err = bridge.communicate(timeout=30)
    assert rig.returncode == 0, rig.stderr
    assert bridge.returncode == 0, err
    episode = json.loads((tmp_path / "rig" / "episode.json").read_text())
    live = json.loads((tmp_path / "bridge" / "live.json").read_text())
    return episode, live, out


def _direct(scenario):
    return run_episode(load_scenario(scenario), get_profile("volunteer1"), 0).metrics


def _close(live, direct):
    assert live["success"] == direct["success"]
    assert live["button_presses"] == direct["button_presses"]
    assert live["replans"] == direct["replans"]
    assert live["collisions"] == direct["collisions"] == 0
    assert abs(live["time_s"] - direct["time_s"]) <= 0.5
    for key in ("human_effort_Ns", "peak_human_force_N"):
        assert live[key] == pytest.approx(direct[key], rel=0.10), key
    for role, share in direct["roles"].items():
        assert abs(live["roles"][role] - share) <= 0.05, role


def test_paper1_through_the_master_matches_simulate(master, tmp_path):
    episode, live, out = _loop(tmp_path, master, "paper1")
    _close(episode, _direct("paper1"))
    stats = live["stats"]
    assert stats["ticks"] > 1000 and stats["jitter_median_ms"] >= 0.0  # measured, not judged
    assert live["messages"]["wrench"] > 1000 and live["messages"]["robot_pose"] > 1000
    assert "jitter median" in out


def test_paper4_button_over_joy_replans_as_in_simulate(master, tmp_path):
    episode, _, _ = _loop(tmp_path, master, "paper4")
    _close(episode, _direct("paper4"))
    texts = [e["text"] for e in episode["events"] if e["source"] == "robot"]
    assert any(t.startswith("accepted route_not_allowed") for t in texts)
    assert 0.0 <= episode["press_to_replan_s"] <= 0.2  # a few ticks of transport at most


def test_killing_the_wrench_publisher_brakes_within_the_acceleration_limit(master, tmp_path):
    scenario = tmp_path / "short.yaml"
    text = load_scenario("paper1").text.replace("time_limit_s: 60", "time_limit_s: 6")
    scenario.write_text(text)
    _loop(tmp_path, master, "short.yaml", "--kill-wrench-at", "3.0")
    with (tmp_path / "rig" / "cmd_vel.csv").open() as f:
        rows = list(csv.DictReader(f))
    received = [(float(r["t"]), float(r["v"])) for r in rows]
    wall = [float(r["wall_s"]) for r in rows]
    a_max = load_scenario("paper1").cycle_params.limits.accel_max_mps2
    before = [v for t, v in received if 2.5 <= t < 3.0]
    assert min(before) > 0.3  # leading at speed when the wrench driver dies
    after = [(t, v) for t, v in received if t >= 3.0]
    stopped = next(i for i, (_, v) in enumerate(after) if v == 0.0)
    first = stopped
    while first > 0 and after[first - 1][1] >= after[first][1]:
        first -= 1  # back to where the final, steady slowing-down began
    # within the watchdog's 0.1 s and a tick or two of transport the stop has begun,
    # and from there the command only falls, to rest, never faster than the limit
    assert after[first][0] <= 3.0 + 0.1 + 0.05
    assert all(v == 0.0 for _, v in after[stopped:])
    slowing = after[first : stopped + 1]
    # as received (wall clock of arrival; messages can bunch up in transport): over any
    # five messages the speed falls no faster than the limit allows, give or take two ticks
    offset = len(received) - len(after)
    arrived = wall[offset + first : offset + stopped + 1]
    for i in range(len(slowing) - 5):
        dv = slowing[i][1] - slowing[i + 5][1]
        assert dv <= a_max * (arrived[i + 5] - arrived[i] + 0.02) + 1e-9
    # as the bridge sent it: each tick's change within a_max · dt of its own clock
    with (tmp_path / "bridge" / "live_trace.csv").open() as f:
        sent = [(float(r["t"]), float(r["v"]), r["fault"]) for r in csv.DictReader(f)]
    stale = [i for i, (_, _, fault) in enumerate(sent) if fault == "wrench is stale"]
    assert stale
    for i in stale[1:]:
        (t0, v0, _), (t1, v1, _) = sent[i - 1], sent[i]
        assert v0 - v1 <= a_max * (t1 - t0) + 1e-9
    # and it takes as long as the limit says: v0 / a_max
    v0 = slowing[0][1]
    duration = slowing[-1][0] - slowing[0][0]
    assert duration >= v0 / a_max - 0.05


def test_dry_run_sends_nothing_on_cmd_vel(master, tmp_path):
    scenario = tmp_path / "short.yaml"
    scenario.write_text(load_scenario("paper1").text.replace("time_limit_s: 60", "time_limit_s: 2"))
    episode, live, _ = _loop(tmp_path, master, "short.yaml", bridge_args=("--dry-run",))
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


def _listening(pid: int) -> set[str]:
    """The local addresses on which process ``pid`` listens (TCP, from /proc)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            link = os.readlink(fd)
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    found = set()
    for table, width in (("tcp", 8), ("tcp6", 32)):
        for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            if fields[3] == "0A" and fields[9] in inodes:  # 0A: LISTEN
                raw = fields[1].split(":")[0]
                if width == 8:
                    found.add(socket.inet_ntoa(bytes.fromhex(raw)[::-1]))
                else:
                    words = bytes.fromhex(raw)
                    packed = b"".join(words[i : i + 4][::-1] for i in range(0, 16, 4))
                    found.add(socket.inet_ntop(socket.AF_INET6, packed))
    return found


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
            addresses = _listening(bridge.pid)
            if bridge.poll() is not None:
                break
        time.sleep(1.0)
        addresses = _listening(bridge.pid)
    finally:
        bridge.send_signal(signal.SIGINT)
        _, err = bridge.communicate(timeout=30)
    assert addresses, err
    assert addresses == {"127.0.0.1"}, addresses
