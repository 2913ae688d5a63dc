"""ROS 2 bags: recorded with standard types, read back independently, replayed."""

from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from cocarry.cli import app
from cocarry.experiments.episode.loop import run_episode
from cocarry.humans import get_profile
from cocarry.io.record import BagRecorder, stamp_ns
from cocarry.io.replay import BagError, replay
from cocarry.io.topics import MESSAGE_TYPES, Topics, load_topics
from cocarry.scenarios import load_scenario

pytest.importorskip("rosbags")
pytest.importorskip("mcap_ros2")

PER_TICK = {
    "/wrist_ft": "geometry_msgs/msg/WrenchStamped",
    "/odom": "nav_msgs/msg/Odometry",
    "/robot_pose": "geometry_msgs/msg/PoseStamped",
    "/human_pose": "geometry_msgs/msg/PoseStamped",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/cmd_vel": "geometry_msgs/msg/Twist",
    "/handle_buttons": "sensor_msgs/msg/Joy",
    "/pia/forces": "visualization_msgs/msg/MarkerArray",
    "/pia/state": "std_msgs/msg/String",
}
ONCE = {
    "/map": "nav_msgs/msg/OccupancyGrid",
    "/goal_pose": "geometry_msgs/msg/PoseStamped",
    "/pia/scenario": "std_msgs/msg/String",
}


def record(path: Path, scenario="paper4", topics=None, recorder=BagRecorder):
    with recorder(path, topics) as rec:
        result = run_episode(load_scenario(scenario), get_profile("volunteer1"), 0, recorder=rec)
    return result


def replayed_from(tmp_path: Path, name: str, recorder):
    """A bag of ``recorder``'s making, and ``cocarry replay`` of it into ``tmp_path / r``."""
    path = tmp_path / name
    record(path, recorder=recorder)
    return path, CliRunner().invoke(app, ["replay", str(path), "--out", str(tmp_path / "r")])


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    path = tmp_path_factory.mktemp("bags") / "paper4.mcap"
    return path, record(path)


def test_an_independent_reader_finds_the_topics_types_frames_and_counts(recorded):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path, result = recorded
    counts, types, frames, stamps = Counter(), {}, {}, {}
    with path.open("rb") as f:
        for schema, channel, message, msg in make_reader(
            f, decoder_factories=[DecoderFactory()]
        ).iter_decoded_messages():
            counts[channel.topic] += 1
            types[channel.topic] = schema.name
            if hasattr(msg, "header"):
                frames[channel.topic] = msg.header.frame_id
            stamps.setdefault(channel.topic, []).append(message.log_time)
    ticks = len(result.trace)
    for topic, msgtype in PER_TICK.items():
        assert types[topic] == msgtype and counts[topic] == ticks, topic
        assert np.all(np.diff(stamps[topic]) > 0), topic
    for topic, msgtype in ONCE.items():
        assert types[topic] == msgtype and counts[topic] == 1
    assert counts["/plan"] >= 2  # the first plan and the replan after the button
    assert frames["/wrist_ft"] == "wrist_ft_link" and frames["/robot_pose"] == "map"
    assert frames["/odom"] == "map" and frames["/goal_pose"] == "map"
    assert stamps["/cmd_vel"][1] - stamps["/cmd_vel"][0] == 10_000_000  # 100 Hz, simulation time


def test_rosbags_reads_a_sqlite3_bag_folder(tmp_path):
    from rosbags.rosbag2 import Reader

    result = record(tmp_path / "bag", scenario="paper2")
    with Reader(tmp_path / "bag") as reader:
        counts = Counter(c.topic for c, _, _ in reader.messages())
    assert list((tmp_path / "bag").glob("*.db3"))  # sqlite3 storage
    assert counts["/wrist_ft"] == counts["/cmd_vel"] == len(result.trace)


def test_replaying_our_recording_reproduces_roles_and_commands(recorded):
    path, result = recorded
    again, _ = replay(path)
    assert len(again.trace) == len(result.trace)
    a = np.array([[r["v_cmd"], r["omega_cmd"]] for r in result.trace])
    b = np.array([[r["v_cmd"], r["omega_cmd"]] for r in again.trace])
    assert np.allclose(a, b, atol=1e-9)
    assert [r["role_human"] for r in again.trace] == [r["role_human"] for r in result.trace]
    assert np.allclose([r["recorded_v_cmd"] for r in again.trace], a[:, 0], atol=1e-12)
    assert again.metrics["replay_warnings"] == []


def test_a_bag_with_other_topic_names_replays_through_a_mapping_file(recorded, tmp_path):
    _, result = recorded
    names = {
        "wrench": "/tiago/wrist_ft/wrench",
        "robot_pose": "/optitrack/tiago",
        "human_pose": "/optitrack/person",
        "odom": "/mobile_base/odom",
        "cmd_vel": "/nav_vel",
        "handle_pose": "/optitrack/handle",
        "buttons": "/handle/joy",
        "sensor_frame": "ft_link",
    }
    renamed = tmp_path / "renamed.mcap"
    record(renamed, topics=Topics(**names))
    mapping = tmp_path / "topics.yaml"
    mapping.write_text("".join(f"{k}: {v}\n" for k, v in names.items()))
    again, _ = replay(renamed, load_topics(mapping))
    assert [r["role_human"] for r in again.trace] == [r["role_human"] for r in result.trace]
    assert np.allclose([r["v_cmd"] for r in again.trace], [r["v_cmd"] for r in result.trace])
    # without the mapping there is no robot pose to replay
    with pytest.raises(BagError, match="no robot pose"):
        replay(renamed)


class _DropsWrench(BagRecorder):
    def _write(self, name, t, msg):
        if name == "wrench" and 3.0 <= t < 4.0:
            return
        super()._write(name, t, msg)


def test_a_second_without_the_wrench_shows_the_safe_stop(tmp_path):
    path = tmp_path / "gap.mcap"
    record(path, recorder=_DropsWrench)
    again, _ = replay(path)
    faults = {round(r["t"], 2): r["fault"] for r in again.trace}
    assert faults[3.05] == ""  # within the 100 ms timeout of the last reading
    assert all(faults[round(t, 2)] == "wrench is stale" for t in np.arange(3.11, 3.99, 0.01))
    assert faults[4.0] == ""  # fresh again
    stopped = [r for r in again.trace if 3.2 < r["t"] < 3.99]
    assert all(r["stopping"] for r in stopped)
    speeds = [abs(r["v_cmd"]) for r in again.trace if 3.1 <= r["t"] < 4.0]
    assert speeds[-1] < 0.05 and np.all(np.diff(speeds) <= 1e-12)  # decelerating to rest
    # the last reading before the gap is at 2.99 s, the next at 4.00 s
    assert "/wrist_ft: no messages for 1.01 s from t = 2.99 s" in again.metrics["replay_warnings"]
    assert again.metrics["safety_stops"] > 0


def test_a_truncated_bag_replays_what_it_holds_and_says_so(recorded, tmp_path):
    path, result = recorded
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(path.read_bytes()[: path.stat().st_size * 2 // 3])
    again, _ = replay(cut)
    assert 0 < len(again.trace) < len(result.trace)
    assert any("truncated or corrupt" in w for w in again.metrics["replay_warnings"])
    garbage = tmp_path / "garbage.mcap"
    garbage.write_bytes(b"\x89MCAP0\r\n" + bytes(100))
    with pytest.raises(BagError, match="not a readable ROS 2 bag"):
        replay(garbage)


def test_cli_record_and_replay(tmp_path):
    runner = CliRunner()
    bag = tmp_path / "p2.mcap"
    result = runner.invoke(
        app, ["simulate", "paper2", "--record", str(bag), "--out", str(tmp_path / "sim")]
    )
    assert result.exit_code == 0, result.output
    result = runner.invoke(app, ["replay", str(bag), "--out", str(tmp_path / "replay")])
    assert result.exit_code == 0, result.output
    for name in ("episode.json", "trace.csv", "trajectory.png"):
        assert (tmp_path / "replay" / name).exists()
    bad = runner.invoke(app, ["replay", str(tmp_path / "missing.mcap")])
    assert bad.exit_code == 2 and "no such bag" in bad.stderr
    mapping = tmp_path / "bad.yaml"
    mapping.write_text("wrenchh: /x\n")
    bad = runner.invoke(app, ["replay", str(bag), "--topics", str(mapping)])
    assert bad.exit_code == 2 and "did you mean 'wrench'?" in bad.stderr


class _Interrupted(BagRecorder):
    def tick(self, p, *args):
        if p.t >= 2.0:
            raise KeyboardInterrupt
        super().tick(p, *args)


def test_an_interrupted_recording_is_kept_and_replays(tmp_path):
    with pytest.raises(KeyboardInterrupt):
        record(tmp_path / "cut.mcap", recorder=_Interrupted)
    assert not (tmp_path / "cut.mcap").exists()
    partial = tmp_path / "cut.partial.mcap"
    again, _ = replay(partial)
    assert 150 <= len(again.trace) <= 201  # the two seconds before the interruption


class _ScenarioFrom(BagRecorder):
    """Records a bag whose embedded scenario is something else (as a hostile bag's would be)."""

    payload = ""

    def _write(self, name, t, msg):
        if name == "scenario":
            msg = self.msg.string(self.payload)
        super()._write(name, t, msg)


@pytest.mark.parametrize(
    ("payload", "needle"),
    [
        ('{"origin": "x", "text": "MAP"}', "may not read local files"),
        ("not json at all", "not the JSON of a scenario"),
        ('["a", "list"]', "not the JSON of a scenario"),
        ('{"origin": "x", "text": 7}', "not the JSON of a scenario"),
        ('{"origin": "x", "text": "robot_mode: [unclosed"}', "not valid YAML"),
    ],
)
def test_a_bags_embedded_scenario_is_untrusted_input(tmp_path, payload, needle, monkeypatch):
    text = load_scenario("paper4").text + "map: /dev/zero\n"
    recorder = type(
        "Hostile",
        (_ScenarioFrom,),
        {"payload": payload.replace('"MAP"', __import__("json").dumps(text))},
    )
    bag = tmp_path / "hostile.mcap"
    scenario = load_scenario("paper1")
    short = scenario.text.replace("time_limit_s: 60", "time_limit_s: 1")
    from cocarry.scenarios.loader import parse_scenario

    with recorder(bag) as rec:
        run_episode(parse_scenario(short, "short"), get_profile("volunteer1"), 0, recorder=rec)
    monkeypatch.chdir(tmp_path)
    result = CliRunner().invoke(app, ["replay", str(bag), "--out", str(tmp_path / "r")])
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0] and "hostile.mcap" in lines[0], result.stderr
    assert not (tmp_path / "r").exists()


class _StampsBackwards(BagRecorder):
    """Writes the wrench with header stamps a second in the past between 3.0 and 3.2 s."""

    def _write(self, name, t, msg):
        if name == "wrench" and 3.0 <= t < 3.2:
            msg.header.stamp.sec, msg.header.stamp.nanosec = int(t - 1.0), 0
        super()._write(name, t, msg)


def test_header_stamps_running_backwards_are_reported(tmp_path):
    path = tmp_path / "back.mcap"
    record(path, recorder=_StampsBackwards)
    again, _ = replay(path)
    warnings = again.metrics["replay_warnings"]
    said = [w for w in warnings if "/wrist_ft: header stamps run backwards" in w]
    assert said and "first at t = 3.0" in said[0], warnings
    assert any(r["fault"] == "wrench is stale" for r in again.trace)  # what they caused


class _NaNPose(BagRecorder):
    """Writes the robot's pose as NaN between 1.0 and 1.2 s (a tracker losing the robot)."""

    def _write(self, name, t, msg):
        if name == "robot_pose" and 1.0 <= t < 1.2:
            msg.pose.position.x = float("nan")
        super()._write(name, t, msg)


def test_a_nan_pose_in_a_bag_stops_the_cycle_and_is_reported_not_an_internal_error(tmp_path):
    _, result = replayed_from(tmp_path, "nan.mcap", _NaNPose)
    assert result.exit_code == 0, result.output
    assert "the robot's pose is not finite on 20 ticks (first at t = 1.00 s)" in result.stderr
    import json
    import math

    episode = json.loads((tmp_path / "r" / "episode.json").read_text())
    assert episode["safety_stops"] >= 1 and math.isfinite(episode["path_length_m"])


class _WrongTypeOnTheWrench(BagRecorder):
    """Records the real wrench under another name and text (std_msgs/String) on /wrist_ft."""

    def __init__(self, path, topics=None):
        super().__init__(path, Topics(wrench="/wrist_raw"))

    def __enter__(self):
        super().__enter__()
        self._text = self._writer.add_connection(
            "/wrist_ft", "std_msgs/msg/String", typestore=self._store
        )
        return self

    def _write(self, name, t, msg):
        super()._write(name, t, msg)
        if name == "wrench":
            data = self._store.serialize_cdr(self.msg.string("12 N"), "std_msgs/msg/String")
            self._writer.write(self._text, stamp_ns(t), data)


def test_a_topic_with_messages_of_another_type_is_refused_by_name(tmp_path):
    path, result = replayed_from(tmp_path, "wrong.mcap", _WrongTypeOnTheWrench)
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in result.output, result.stderr
    assert "wrong.mcap: /wrist_ft: messages of type std_msgs/msg/String" in lines[0]
    assert "geometry_msgs/msg/WrenchStamped" in lines[0]
    assert not (tmp_path / "r").exists()
    # mapped to the topic that holds the wrench, the same bag replays
    mapping = tmp_path / "topics.yaml"
    mapping.write_text("wrench: /wrist_raw\n")
    again = CliRunner().invoke(
        app, ["replay", str(path), "--topics", str(mapping), "--out", str(tmp_path / "r")]
    )
    assert again.exit_code == 0, again.output


class _PoseFromTheFarFuture(BagRecorder):
    """Logs one robot pose at 10^18 ns (31 years), as a broken clock would."""

    def _write(self, name, t, msg):
        if name == "robot_pose" and 2.0 <= t < 2.01:
            data = self._store.serialize_cdr(msg, MESSAGE_TYPES[name])
            self._writer.write(self._conns[name], 10**18, data)
            return
        super()._write(name, t, msg)


def test_a_pose_stamped_far_away_is_refused_before_the_replay_starts(tmp_path):
    _, result = replayed_from(tmp_path, "future.mcap", _PoseFromTheFarFuture)
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "future.mcap: /robot_pose: the poses span" in lines[0]
    assert "beyond the limit of 3600 s" in lines[0]
    assert not (tmp_path / "r").exists()


def test_a_bag_cut_inside_its_first_chunk_replays_the_messages_before_the_cut(recorded, tmp_path):
    path, result = recorded
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: min(len(data) // 4, 500_000)])  # inside the first ~1 MiB chunk
    again, _ = replay(cut)
    assert 0 < len(again.trace) < len(result.trace)
    (warning,) = [w for w in again.metrics["replay_warnings"] if "truncated" in w]
    assert f"the file ends at byte {cut.stat().st_size:,}, inside a record of" in warning
    assert "(a recording cut short)" in warning


def test_a_huge_record_is_refused_before_it_is_read(recorded, tmp_path):
    import io
    import struct

    from cocarry.io.mcapfile import DamagedMcap, mcap_records

    path, _ = recorded
    data = path.read_bytes()
    (first,) = struct.unpack("<Q", data[9:17])  # the header record after the magic
    sparse = tmp_path / "sparse.mcap"
    with sparse.open("wb") as f:
        f.write(data[: 8 + 9 + first] + bytes([5]) + struct.pack("<Q", 2**30))
        f.truncate(8 + 9 + first + 9 + 2**30)  # a gigabyte of zeros, announced and sparse
    with pytest.raises(BagError) as err:
        replay(sparse)
    assert "a record of 1,073,741,824 bytes at byte 43: more than a recording holds" in str(
        err.value
    )

    class Counted(io.FileIO):
        read_bytes = 0

        def read(self, size=-1):
            chunk = super().read(size)
            Counted.read_bytes += len(chunk)
            return chunk

    with Counted(sparse) as f, pytest.raises(DamagedMcap):
        list(mcap_records(f))
    assert Counted.read_bytes < 1_000_000  # the announced gigabyte is never read


def test_a_message_on_an_undeclared_channel_is_named(recorded, tmp_path):
    import struct

    path, _ = recorded
    data = path.read_bytes()
    (first,) = struct.unpack("<Q", data[9:17])
    message = struct.pack("<HIQQ", 77, 0, 0, 0) + b"\x00" * 8  # channel 77, sequence, times
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(data[: 8 + 9 + first] + bytes([5]) + struct.pack("<Q", len(message)) + message)
    with pytest.raises(BagError, match="a message on channel 77, never declared"):
        replay(bad)
