"""Measure the live bridge on this machine, ROS 2 and ROS 1 side by side (docs/live.md).

    .venv/bin/python docs/measure_live.py [--rounds 3] [--out DIR]

Each round runs the loop-back of ``paper1`` (bridge and rig as two processes, volunteer1,
seed 0) over ROS 2 and then over ROS 1 (a ``rosmaster`` of its own on 127.0.0.1), so the
two are paired and interleaved on the same host; then each of ``paper1`` … ``paper5`` once
over ROS 2 against a direct ``cocarry simulate``. It prints Markdown tables: the bridge's
tick period and the rig's input-to-command latency (median and p99 over all ticks of the
rounds), and how close each room's episode is to the simulated one.
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from cocarry.experiments.episode.loop import run_episode
from cocarry.humans import get_profile
from cocarry.scenarios import load_scenario

COCARRY = [sys.executable, "-m", "cocarry"]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _master(home: Path) -> tuple[subprocess.Popen, dict]:
    port = _free_port()
    env = {**os.environ, "ROS_MASTER_URI": f"http://127.0.0.1:{port}", "ROS_HOME": str(home)}
    proc = subprocess.Popen(
        ["rosmaster", "--core", "-p", str(port)],
        env={**env, "ROS_IP": "127.0.0.1"},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    deadline = time.monotonic() + 15
    while True:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.5).close()
            return proc, env
        except OSError:
            if time.monotonic() > deadline:
                raise SystemExit("rosmaster did not start") from None
            time.sleep(0.1)


def _loop(folder: Path, config: dict, env: dict) -> tuple[dict, dict, dict]:
    """One loop-back episode: the rig's episode.json and rig.json, the bridge's live.json."""
    folder.mkdir(parents=True)
    path = folder / "live.yaml"
    path.write_text(json.dumps(config))
    bridge = subprocess.Popen(
        [*COCARRY, "live", "--config", str(path), "--out", str(folder / "bridge")],
        env=env,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        subprocess.run(
            [*COCARRY, "live-rig", "--config", str(path), "--out", str(folder / "rig")],
            env=env,
            check=True,
            capture_output=True,
            timeout=300,
        )
    finally:
        bridge.send_signal(signal.SIGINT)
        bridge.wait(30)
    read = lambda *p: json.loads(folder.joinpath(*p).read_text())  # noqa: E731
    return read("rig", "episode.json"), read("rig", "rig.json"), read("bridge", "live.json")


def _periods(folder: Path) -> list[float]:
    """The bridge's tick periods (ms), from its trace's times."""
    lines = (folder / "bridge" / "live_trace.csv").read_text().splitlines()[1:]
    t = np.array([float(line.split(",")[0]) for line in lines])
    return list(np.diff(t) * 1e3)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--out", type=Path, default=None)
    args = parser.parse_args()
    out = args.out or Path(tempfile.mkdtemp(prefix="cocarry-measure-live-"))
    if out.exists() and any(out.iterdir()):
        raise SystemExit(f"{out} is not empty: give a new folder")
    master, ros1_env = _master(out / "roshome")
    domain = 150
    timing: dict[str, dict[str, list[float]]] = {
        "ROS 2": {"period": [], "latency": []},
        "ROS 1": {"period": [], "latency": []},
    }
    try:
        for k in range(args.rounds):
            for name, config, env in (
                ("ROS 2", {"scenario": "paper1", "ros": 2, "ros2": {"domain_id": domain}}, None),
                (
                    "ROS 1",
                    {"scenario": "paper1", "ros": 1, "master_uri": ros1_env["ROS_MASTER_URI"]},
                    ros1_env,
                ),
            ):
                folder = out / f"timing-{k}-{name.replace(' ', '')}"
                _loop(folder, config, env or dict(os.environ))
                timing[name]["period"] += _periods(folder)
                rig = (folder / "rig" / "rig.json").read_text()
                timing[name]["latency"].append(json.loads(rig)["input_to_command"])
                print(f"round {k + 1}/{args.rounds}: {name} done", file=sys.stderr)
    finally:
        master.send_signal(signal.SIGINT)
        try:
            master.wait(10)
        except subprocess.TimeoutExpired:
            master.kill()
    print(
        f"| 100 Hz, paper1 × {args.rounds} | tick period median | p99 "
        "| input → command median | p99 |"
    )
    print("|---|---|---|---|---|")
    for name, got in timing.items():
        period = np.asarray(got["period"])
        lat = got["latency"]
        print(
            f"| {name} | {np.median(period):.2f} ms | {np.percentile(period, 99):.2f} ms | "
            f"{np.median([x['median_ms'] for x in lat]):.1f} ms | "
            f"{np.median([x['p99_ms'] for x in lat]):.1f} ms |"
        )
    print()
    print(
        "| room (ROS 2) | arrived | time live / sim | effort live / sim | largest role share gap |"
    )
    print("|---|---|---|---|---|")
    for room in ("paper1", "paper2", "paper3", "paper4", "paper5"):
        config = {"scenario": room, "ros": 2, "ros2": {"domain_id": domain}}
        episode, _, _ = _loop(out / f"room-{room}", config, dict(os.environ))
        sim = run_episode(load_scenario(room), get_profile("volunteer1"), 0).metrics
        gap = max(abs(episode["roles"][r] - s) for r, s in sim["roles"].items())
        print(
            f"| {room} | {episode['success']} / {sim['success']} | "
            f"{episode['time_s']:.2f} / {sim['time_s']:.2f} s | "
            f"{episode['human_effort_Ns']:.1f} / {sim['human_effort_Ns']:.1f} N·s | "
            f"{100 * gap:.1f} points |"
        )
    print(f"\n(folders in {out})", file=sys.stderr)


if __name__ == "__main__":
    main()
