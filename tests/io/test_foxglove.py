"""Foxglove output: the scene MCAP and the live server, with a real WebSocket client."""

import json
import socket
import subprocess
import sys
import time

import pytest
from typer.testing import CliRunner

from cocarry.cli import app
from cocarry.scenarios.loader import builtin_text

pytest.importorskip("foxglove")


def short_scenario(tmp_path, seconds: float):
    path = tmp_path / "short.yaml"
    path.write_text(builtin_text("paper2").replace("time_limit_s: 60", f"time_limit_s: {seconds}"))
    return path


def test_the_scene_mcap_holds_the_scene_and_plot_channels(tmp_path):
    from mcap.reader import make_reader

    out = tmp_path / "scene.mcap"
    result = CliRunner().invoke(
        app,
        [
            "simulate",
            str(short_scenario(tmp_path, 2)),
            "--foxglove",
            str(out),
            "--out",
            str(tmp_path / "run"),
        ],
    )
    assert result.exit_code == 0, result.output
    ticks = len((tmp_path / "run" / "trace.csv").read_text().splitlines()) - 1
    counts, schemas = {}, {}
    with out.open("rb") as f:
        for schema, channel, _ in make_reader(f).iter_messages():
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            schemas[channel.topic] = schema.name
    assert schemas["/scene"] == "foxglove.SceneUpdate"
    assert counts["/scene"] == counts["/pia/plot"] == ticks


def test_a_formation_switch_is_announced_in_the_foxglove_log(tmp_path):
    from mcap.reader import make_reader

    room = tmp_path / "narrow.yaml"
    room.write_text(
        "name: narrow\narena: {width: 12.0, height: 6.0}\nobstacles:\n"
        "  - {type: rectangle, center: [6.0, 1.2], size: [4.0, 2.4]}\n"
        "  - {type: rectangle, center: [6.0, 4.75], size: [4.0, 2.5]}\n"
        "start: {robot: [1.5, 2.5, 0.0]}\ngoal: [10.5, 3.0]\ntime_limit_s: 3\n"
    )
    out = tmp_path / "scene.mcap"
    result = CliRunner().invoke(
        app, ["simulate", str(room), "--foxglove", str(out), "--out", str(tmp_path / "run")]
    )
    assert result.exit_code == 0, result.output
    with out.open("rb") as f:
        logged = [
            (schema.name, message.data)
            for schema, channel, message in make_reader(f).iter_messages()
            if channel.topic == "/pia/events"
        ]
    assert logged and {name for name, _ in logged} == {"foxglove.Log"}  # the Log panel's
    assert any(b"formation switch: in line ahead" in data for _, data in logged)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def test_the_live_server_advertises_its_channels_to_a_websocket_client(tmp_path):
    from websockets.sync.client import connect

    port = _free_port()
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "cocarry",
            "simulate",
            str(short_scenario(tmp_path, 3)),
            "--live",
            "--port",
            str(port),
            "--out",
            str(tmp_path / "live"),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    try:
        deadline = time.monotonic() + 20
        advertised: set[str] = set()
        while time.monotonic() < deadline and "/scene" not in advertised:
            try:
                with connect(
                    f"ws://127.0.0.1:{port}", subprotocols=["foxglove.sdk.v1"], open_timeout=2
                ) as ws:
                    assert ws.subprotocol == "foxglove.sdk.v1"
                    for _ in range(20):
                        message = ws.recv(timeout=5)
                        if isinstance(message, str):
                            data = json.loads(message)
                            if data.get("op") == "advertise":
                                advertised |= {c["topic"] for c in data["channels"]}
                        if {"/scene", "/pia/plot"} <= advertised:
                            break
            except OSError:
                time.sleep(0.2)
        assert {"/scene", "/pia/plot"} <= advertised
        _out, err = proc.communicate(timeout=30)
        assert proc.returncode == 0, err.decode()
        assert f"ws://127.0.0.1:{port}" in err.decode()
    finally:
        proc.kill()
