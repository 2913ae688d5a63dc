"""What the ROS 1 and ROS 2 loop-back tests share: running bridge and rig as two processes,
and the checks of their episode against ``cocarry simulate`` and of the brake.

Tolerances against a direct ``cocarry simulate`` run of the same person and seed (the
loop runs on two unsynchronised 100 Hz clocks, so commands arrive a tick or two later):
same success, button presses and replans; time within 0.5 s; effort and peak force
within 10 %; each role's share within 0.05.

``paper3`` is a negotiation at a tie, and is held to wider bounds: the route switches once
the person has pushed the pair across the watershed between the two ways round, and a tick
of transport moves that moment from about 11.8 s to 14.4 s in about one run in six
(measured: 2 of 11 loop-backs); then the time is within 3 s, the effort within 30 % and
each role's share within 0.08 of ``simulate``'s.
"""

import csv
import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from cocarry.experiments.episode.loop import run_episode
from cocarry.humans import get_profile
from cocarry.scenarios import load_scenario

COCARRY = [sys.executable, "-m", "cocarry"]


def short_scenario(folder: Path, seconds: int) -> str:
    """``paper1`` cut to ``seconds`` (a file in ``folder``; its name for the configuration)."""
    path = folder / "short.yaml"
    path.write_text(
        load_scenario("paper1").text.replace("time_limit_s: 60", f"time_limit_s: {seconds}")
    )
    return path.name


def start(verb: str, config: Path, out: Path, env: dict, *args: str) -> subprocess.Popen:
    """``cocarry live`` (the bridge) or ``cocarry live-rig`` in a process of its own."""
    return subprocess.Popen(
        [*COCARRY, verb, "--config", str(config), "--out", str(out), *args],
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def stop(process: subprocess.Popen, timeout_s: float = 30) -> tuple[str, str]:
    """Ctrl-C the process (if it still runs) and collect what it printed."""
    if process.poll() is None:
        process.send_signal(signal.SIGINT)
    try:
        return process.communicate(timeout=timeout_s)
    except subprocess.TimeoutExpired:
        process.kill()
        return process.communicate()


def loop(folder: Path, config: Path, env: dict, rig_args=(), bridge_args=(), rig_first_s=None):
    """Bridge and rig as two processes (the rig first, ``rig_first_s`` earlier, if given):
    the rig's episode, the bridge's ``live.json``, the rig's ``rig.json`` and the bridge's
    terminal output."""
    rig = None
    if rig_first_s is not None:
        rig = start("live-rig", config, folder / "rig", env, *rig_args)
        time.sleep(rig_first_s)
    bridge = start("live", config, folder / "bridge", env, *bridge_args)
    try:
        rig = rig or start("live-rig", config, folder / "rig", env, *rig_args)
        _, rig_err = rig.communicate(timeout=240)
    finally:
        if rig is not None and rig.poll() is None:
            rig.kill()
        out, err = stop(bridge)
    assert rig.returncode == 0, rig_err
    assert bridge.returncode == 0, err
    episode = json.loads((folder / "rig" / "episode.json").read_text())
    live = json.loads((folder / "bridge" / "live.json").read_text())
    measured = json.loads((folder / "rig" / "rig.json").read_text())
    return episode, live, measured, out + err


def direct(scenario: str) -> dict:
    return run_episode(load_scenario(scenario), get_profile("volunteer1"), 0).metrics


CLOSE = {"time_s": 0.5, "effort": 0.10, "role": 0.05}
AT_A_TIE = {"time_s": 3.0, "effort": 0.30, "role": 0.08}  # paper3 (the module doc)


def assert_close(live: dict, simulated: dict, bounds: dict = CLOSE) -> None:
    """The loop-back episode against ``simulate``'s (the module doc's tolerances)."""
    assert live["success"] == simulated["success"]
    assert live["button_presses"] == simulated["button_presses"]
    assert live["replans"] == simulated["replans"]
    assert live["collisions"] == simulated["collisions"] == 0
    assert abs(live["time_s"] - simulated["time_s"]) <= bounds["time_s"]
    for key in ("human_effort_Ns", "peak_human_force_N"):
        assert live[key] == pytest.approx(simulated[key], rel=bounds["effort"]), key
    for role, share in simulated["roles"].items():
        assert abs(live["roles"][role] - share) <= bounds["role"], role


def assert_brakes_within_the_limits(folder: Path, kill_at: float) -> None:
    """After the wrench publisher died at ``kill_at``, the commands the rig received and
    the bridge sent slow to rest within the acceleration limit, starting within the
    watchdog's 0.1 s and a tick or two of transport."""
    with (folder / "rig" / "cmd_vel.csv").open() as f:
        rows = list(csv.DictReader(f))
    received = [(float(r["t"]), float(r["v"])) for r in rows]
    wall = [float(r["wall_s"]) for r in rows]
    a_max = load_scenario("paper1").cycle_params.limits.accel_max_mps2
    before = [v for t, v in received if kill_at - 0.5 <= t < kill_at]
    assert min(before) > 0.3  # leading at speed when the wrench driver dies
    after = [(t, v) for t, v in received if t >= kill_at]
    stopped = next(i for i, (_, v) in enumerate(after) if v == 0.0)
    first = stopped
    while first > 0 and after[first - 1][1] >= after[first][1]:
        first -= 1  # back to where the final, steady slowing-down began
    # within the watchdog's 0.1 s and a tick or two of transport the stop has begun,
    # and from there the command only falls, to rest, never faster than the limit
    assert after[first][0] <= kill_at + 0.1 + 0.05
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
    with (folder / "bridge" / "live_trace.csv").open() as f:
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
    # the bridge's first stale tick: within the watchdog's 0.1 s and one tick of the last
    # wrench (on the clock that stamped it), give or take 5 ms of scheduling
    last = json.loads((folder / "rig" / "rig.json").read_text())["last_wrench_stamp"]
    first_stale = sent[stale[0]][0]
    assert 0.1 < first_stale - last <= 0.1 + 0.01 + 0.005, first_stale - last


def listening(pid: int) -> dict[str, set[str]]:
    """The local addresses of process ``pid``'s sockets, by table (``tcp`` listening only,
    ``udp`` every bound one), from /proc."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            link = os.readlink(fd)
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    found: dict[str, set[str]] = {"tcp": set(), "udp": set()}
    for table in ("tcp", "tcp6", "udp", "udp6"):
        for line in Path(f"/proc/net/{table}").read_text().splitlines()[1:]:
            fields = line.split()
            if fields[9] not in inodes or (table.startswith("tcp") and fields[3] != "0A"):
                continue  # not this process's, or a TCP socket that does not listen
            raw = bytes.fromhex(fields[1].split(":")[0])
            if len(raw) == 4:
                address = socket.inet_ntoa(raw[::-1])
            else:
                packed = b"".join(raw[i : i + 4][::-1] for i in range(0, 16, 4))
                address = socket.inet_ntop(socket.AF_INET6, packed)
            found[table.rstrip("6")].add(address)
    return found
