"""The bridge and the rig as two ROS 2 nodes (real rclpy and Fast DDS from the ``ros2``
extra's wheels), and what a lab relies on: QoS, /clock, the brake, /diagnostics, staying on
this machine, and the one-line errors of a half-installed ROS 2.

Skipped without rclpy unless ``COCARRY_REQUIRE_ROS2=1`` (as in CI), where its absence
fails. ROS 2 is only ever loaded in child processes: this one may hold ROS 1's messages of
the same names. Each test has a DDS domain of its own. Tolerances: ``loopback``'s doc.
"""

import ipaddress
import json
import os
import subprocess
import sys
import textwrap
import time

import pytest

from cocarry.live.config import Ros2Settings
from cocarry.live.ros1 import RosUnavailableError
from cocarry.live.ros2 import LOOPBACK_PROFILE, prepare_environment
from tests.live import loopback


def _have_ros2() -> bool:
    probe = "from cocarry.live.ros2 import ros2; ros2()"
    return subprocess.run([sys.executable, "-c", probe], capture_output=True).returncode == 0


HAVE_ROS2 = _have_ros2()
if not HAVE_ROS2 and os.environ.get("COCARRY_REQUIRE_ROS2") == "1":
    raise RuntimeError("COCARRY_REQUIRE_ROS2=1 but rclpy is missing: pip install 'cocarry[ros2]'")
needs_ros2 = pytest.mark.skipif(not HAVE_ROS2, reason="ROS 2 is not installed (cocarry[ros2])")

_domains = iter(range(101, 200))


def _config(folder, scenario="paper1", **ros2):
    settings = {"domain_id": next(_domains), **ros2}
    path = folder / "live.yaml"
    path.write_text(json.dumps({"scenario": scenario, "rate_hz": 100, "ros": 2, "ros2": settings}))
    return path


# --- without a middleware: the environment DDS is given ------------------------------------


def test_localhost_sets_aside_what_would_widen_it_and_names_each():
    env = {
        "ROS_DOMAIN_ID": "7",
        "ROS_STATIC_PEERS": "10.0.0.5",
        "ROS_LOCALHOST_ONLY": "0",
        "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",
        "FASTDDS_DEFAULT_PROFILES_FILE": "/lab/everywhere.xml",
    }
    notes = prepare_environment(Ros2Settings(domain_id=3), env)
    assert env["FASTDDS_DEFAULT_PROFILES_FILE"] == str(LOOPBACK_PROFILE)
    assert env["RMW_IMPLEMENTATION"] == "rmw_fastrtps_cpp"
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    for name in ("ROS_STATIC_PEERS", "ROS_LOCALHOST_ONLY", "FASTDDS_BUILTIN_TRANSPORTS"):
        assert name not in env
        assert any(note.startswith(name) for note in notes)
    assert any("/lab/everywhere.xml set aside" in note for note in notes)
    assert any("ROS_DOMAIN_ID=7" in note and "is 3" in note for note in notes)
    assert "127.0.0.1" in LOOPBACK_PROFILE.read_text()


def test_lan_leaves_dds_as_the_lab_configured_it():
    env = {"ROS_DOMAIN_ID": "3", "FASTDDS_DEFAULT_PROFILES_FILE": "/lab/robot.xml"}
    notes = prepare_environment(Ros2Settings(domain_id=3, network="lan"), env)
    assert notes == []
    assert env["FASTDDS_DEFAULT_PROFILES_FILE"] == "/lab/robot.xml"
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET"


def test_another_middleware_is_refused_on_localhost():
    with pytest.raises(RosUnavailableError, match="RMW_IMPLEMENTATION=rmw_cyclonedds_cpp"):
        prepare_environment(Ros2Settings(), {"RMW_IMPLEMENTATION": "rmw_cyclonedds_cpp"})


def test_a_half_installed_ros2_gets_one_line_that_says_what_to_install(tmp_path):
    code = textwrap.dedent(
        """
        import sys
        sys.modules[sys.argv[1]] = None  # as if the wheel were not installed
        from cocarry.live.ros2 import ros2
        try:
            ros2()
        except Exception as err:
            print(type(err).__name__, err)
        """
    )
    said = {}
    for module in ("rclpy", "diagnostic_msgs.msg"):
        r = subprocess.run([sys.executable, "-c", code, module], capture_output=True, text=True)
        said[module] = r.stdout.strip()
    assert said["rclpy"].startswith("RosUnavailableError ROS 2 is not installed")
    assert said["rclpy"].endswith("pip install 'cocarry[ros2]'")
    assert "ROS 2's diagnostic_msgs is missing" in said["diagnostic_msgs.msg"]
    assert "pip install ros-diagnostic-msgs" in said["diagnostic_msgs.msg"]


# --- with rclpy and Fast DDS ---------------------------------------------------------------


@needs_ros2
@pytest.mark.parametrize("scenario", ["paper1", "paper2", "paper3", "paper4", "paper5"])
def test_the_paper_rooms_over_ros2_match_simulate(tmp_path, scenario):
    config = _config(tmp_path, scenario)
    episode, live, measured, out = loopback.loop(tmp_path, config, dict(os.environ))
    bounds = loopback.AT_A_TIE if scenario == "paper3" else loopback.CLOSE
    loopback.assert_close(episode, loopback.direct(scenario), bounds)
    assert live["ros"] == 2 and measured["ros"] == 2
    stats = live["stats"]
    assert stats["ticks"] > 1000 and stats["period_p99_ms"] > 0.0  # measured, not judged
    assert live["messages"]["wrench"] > 1000 and live["messages"]["joy"] > 1000
    assert measured["input_to_command"]["measured"] > 500
    assert "ROS 2 (domain" in out and "this machine only" in out
    if scenario == "paper4":  # the button over a reliable Joy
        texts = [e["text"] for e in episode["events"] if e["source"] == "robot"]
        assert any(t.startswith("accepted route_not_allowed") for t in texts)
        assert 0.0 <= episode["press_to_replan_s"] <= 0.2


@needs_ros2
def test_use_sim_time_and_a_stamped_cmd_vel_give_the_same_episode(tmp_path):
    config = _config(tmp_path, use_sim_time=True, cmd_vel_stamped=True)
    episode, _, _, out = loopback.loop(tmp_path, config, dict(os.environ))
    loopback.assert_close(episode, loopback.direct("paper1"))
    assert ", /clock" in out
    with (tmp_path / "bridge" / "live_trace.csv").open() as f:
        times = [float(line.split(",")[0]) for line in list(f)[1:]]
    # the bridge's clock was the rig's /clock (seconds since it began), not the wall's
    assert 0.0 < times[0] < 60.0 and times[-1] - times[0] == pytest.approx(
        episode["time_s"], abs=1.0
    )


@needs_ros2
def test_killing_the_wrench_publisher_brakes_within_the_acceleration_limit(tmp_path):
    config = _config(tmp_path, loopback.short_scenario(tmp_path, 6))
    loopback.loop(tmp_path, config, dict(os.environ), rig_args=("--kill-wrench-at", "3.0"))
    loopback.assert_brakes_within_the_limits(tmp_path, 3.0)


@needs_ros2
def test_a_map_published_before_the_bridge_starts_is_used(tmp_path):
    config = _config(tmp_path, loopback.short_scenario(tmp_path, 4))
    text = json.loads(config.read_text())
    config.write_text(json.dumps({**text, "use_map_topic": True}))
    episode, live, _, _ = loopback.loop(tmp_path, config, dict(os.environ), rig_first_s=4.0)
    assert live["scenario"].endswith("with /map")  # the obstacles came from /map
    assert episode["path_length_m"] > 0.5


_LISTEN = textwrap.dedent(
    """
    import json, sys, time
    from cocarry.live.config import Ros2Settings
    from cocarry.live.ros2 import Ros2Node
    ros = Ros2Node("listener", Ros2Settings(domain_id=int(sys.argv[1])), use_sim_time=False)
    got = []
    def keep(msg):
        for s in msg.status:
            got.append({"level": s.level[0] if isinstance(s.level, bytes) else int(s.level),
                        "name": s.name, "message": s.message,
                        "values": {kv.key: kv.value for kv in s.values}})
    ros.node.create_subscription(ros.m["DiagnosticArray"], "/diagnostics", keep, 10)
    ros.spin()
    time.sleep(float(sys.argv[2]))
    print(json.dumps(got))
    ros.close()
    """
)


@needs_ros2
def test_diagnostics_say_why_the_robot_stopped_and_how_old_each_input_is(tmp_path):
    config = _config(tmp_path)
    domain = json.loads(config.read_text())["ros2"]["domain_id"]
    listener = subprocess.Popen(
        [sys.executable, "-c", _LISTEN, str(domain), "8"], stdout=subprocess.PIPE, text=True
    )
    time.sleep(1.0)
    bridge = loopback.start(
        "live", config, tmp_path / "bridge", dict(os.environ), "--dry-run", "--duration", "6"
    )
    out, _ = listener.communicate(timeout=60)
    loopback.stop(bridge)
    statuses = json.loads(out)
    assert len(statuses) >= 3  # once a second
    last = statuses[-1]
    assert last["name"] == "cocarry: control loop"
    assert last["level"] == 2  # ERROR: the robot is held stopped
    assert last["message"].startswith("robot stopped: ")
    assert last["values"]["age of wrench (s)"] == "never received"
    assert float(last["values"]["rate (Hz)"]) > 0 and int(last["values"]["ticks"]) > 100
    assert int(last["values"]["ticks in a safe stop"]) == int(last["values"]["ticks"])


def _addresses(config, env):
    bridge = loopback.start("live", config, config.parent / "bridge", env, "--dry-run")
    try:
        time.sleep(6.0)  # discovery and the first ticks: every socket is open by then
        assert bridge.poll() is None, loopback.stop(bridge)
        found = loopback.listening(bridge.pid)
    finally:
        _, err = loopback.stop(bridge)
    return found, err


def _beyond_this_machine(found):
    addresses = {ipaddress.ip_address(a) for table in found.values() for a in table}
    return {str(a) for a in addresses if not (a.is_loopback or a.is_multicast)}


@needs_ros2
def test_the_bridge_listens_on_this_machine_only_whatever_the_environment_says(tmp_path):
    env = {
        **os.environ,
        "ROS_STATIC_PEERS": "192.0.2.77",
        "ROS_LOCALHOST_ONLY": "0",
        "FASTDDS_BUILTIN_TRANSPORTS": "UDPv4",
        "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET",
    }
    found, err = _addresses(_config(tmp_path), env)
    assert found["udp"], err  # DDS is up
    assert _beyond_this_machine(found) == set(), found
    assert "ROS_STATIC_PEERS set aside" in err


@needs_ros2
def test_the_bridge_opens_to_the_network_only_when_asked(tmp_path):
    found, err = _addresses(_config(tmp_path, network="lan"), dict(os.environ))
    assert _beyond_this_machine(found) - {"127.0.0.1"}, (found, err)  # e.g. 0.0.0.0


def test_a_middleware_not_installed_is_one_line_not_an_exit_from_inside_rcl(tmp_path):
    env = {**os.environ, "RMW_IMPLEMENTATION": "rmw_nowhere_cpp"}
    r = subprocess.run(
        [*loopback.COCARRY, "live", "--config", str(_config(tmp_path, network="lan"))],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 2, r.stderr  # rcl itself would exit with 102
    assert "RMW_IMPLEMENTATION=rmw_nowhere_cpp: that middleware is not installed" in r.stderr
    assert "Traceback" not in r.stderr
