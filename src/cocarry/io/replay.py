"""Replaying a ROS 2 bag through the PIA cycle, offline.

The bag's messages are held (latest value, with its stamp) on a fixed clock at the control
rate; at each tick the cycle gets the perception they make up, so a gap in a topic shows up
as stale input and the watchdog's safe stop, exactly as on the robot. A bag recorded by
cocarry carries its scenario (``/pia/scenario``) and is rebuilt exactly; any other bag needs
``/map`` and ``/goal_pose`` (or a scenario file) and topic names mapped by a YAML file.
"""

from __future__ import annotations

import bisect
import itertools
import json
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from cocarry.cycle import PIACycle
from cocarry.errors import InvalidInputError
from cocarry.events import EventKind, any_of, event, logged
from cocarry.experiments.episode.loop import monitor_of
from cocarry.experiments.episode.metrics import episode_metrics
from cocarry.experiments.episode.result import EpisodeResult
from cocarry.io.topics import MESSAGE_TYPES, Topics, same_type
from cocarry.model.intention import rotate_xy
from cocarry.types import Perception, Pose2D, Twist2D, Wrench2D

MAX_TIME_S = 3600.0  # a replay's length: a scenario's time limit (docs/safety.md)


class BagError(InvalidInputError):
    """A bag cannot be read at all, or lacks what a replay needs."""


def _stamp(header: Any) -> float:
    return header.stamp.sec + header.stamp.nanosec * 1e-9


def _yaw(q: Any) -> float:
    return 2.0 * math.atan2(q.z, q.w)


@dataclass
class BagData:
    """Each topic's messages as (bag time s, message), in time order, and what went wrong."""

    messages: dict[str, list[tuple[float, Any]]] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    def topic(self, name: str) -> list[tuple[float, Any]]:
        return self.messages.get(name, [])


def _iter_mcap(path: Path) -> Iterator[tuple[str, int, Any, str]]:
    from mcap.records import Channel, Message, Schema
    from mcap_ros2.decoder import DecoderFactory

    from cocarry.io.mcapfile import DamagedMcap, mcap_records

    # read record by record, front to back, so a truncated file still gives what it holds
    factory = DecoderFactory()
    schemas: dict[int, Any] = {}
    channels: dict[int, Any] = {}
    decoders: dict[int, Any] = {}
    with path.open("rb") as f:
        for record in mcap_records(f):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                if record.schema_id not in schemas:
                    raise DamagedMcap(f"channel {record.id} of an undeclared schema")
                channels[record.id] = record
            elif isinstance(record, Message):
                channel = channels.get(record.channel_id)
                if channel is None:
                    raise DamagedMcap(f"a message on channel {record.channel_id}, never declared")
                if record.channel_id not in decoders:
                    decoders[record.channel_id] = factory.decoder_for(
                        channel.message_encoding, schemas[channel.schema_id]
                    )
                schema = schemas[channel.schema_id]
                message = decoders[record.channel_id](record.data)
                yield channel.topic, record.log_time, message, schema.name


def _iter_rosbag2(path: Path) -> Iterator[tuple[str, int, Any, str]]:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    with Reader(path) as reader:
        for connection, timestamp, raw in reader.messages():
            message = store.deserialize_cdr(raw, connection.msgtype)
            yield connection.topic, timestamp, message, connection.msgtype


def _why(err: Exception) -> str:
    """What a reader's error says, in a line: the damage found, or the error and its text
    (its kind alone when it has none)."""
    from cocarry.io.mcapfile import DamagedMcap

    if isinstance(err, DamagedMcap):
        return str(err)
    text = str(err).strip().splitlines()[0] if str(err).strip() else ""
    return f"{type(err).__name__}: {text}" if text else f"{type(err).__name__} (no detail given)"


def read_bag(path: Path, topics: Topics) -> BagData:
    """Read every message of the topics cocarry uses; a damaged bag keeps what came first."""
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such bag")
    names = (
        "wrench", "odom", "robot_pose", "human_pose", "handle_pose", "tf", "cmd_vel", "buttons",
        "plan", "map", "goal", "state", "scenario",
    )  # fmt: skip
    wanted = {getattr(topics, name): name for name in names}
    data = BagData()
    source = _iter_mcap(path) if path.is_file() else _iter_rosbag2(path)
    count = 0
    checked: set[str] = set()
    try:
        for topic, time_ns, msg, msgtype in source:
            count += 1
            if topic not in wanted:
                continue
            if topic not in checked:  # a message of another type would break the replay
                expected = MESSAGE_TYPES[wanted[topic]]
                if not same_type(msgtype, expected):
                    raise BagError(
                        f"{path}: {topic}: messages of type {msgtype}, but cocarry reads "
                        f"{wanted[topic]} as {expected}; map the right topic with --topics"
                    )
                checked.add(topic)
            data.messages.setdefault(topic, []).append((time_ns * 1e-9, msg))
    except BagError:
        raise
    except Exception as err:
        detail = _why(err)
        if count == 0:
            raise BagError(f"{path}: not a readable ROS 2 bag: {detail}") from None
        data.warnings.append(
            f"the bag is truncated or corrupt after {count} messages ({detail}); "
            "replaying what was read"
        )
    for topic, items in data.messages.items():
        times = [t for t, _ in items]
        inversions = sum(1 for a, b in itertools.pairwise(times) if b < a)
        if inversions:
            data.warnings.append(f"{topic}: {inversions} messages out of order, sorted by time")
            items.sort(key=lambda item: item[0])
    return data


class _Held:
    """The latest message of a topic at a given time."""

    def __init__(self, items: list[tuple[float, Any]]) -> None:
        self.times = [t for t, _ in items]
        self.items = items

    def at(self, t: float) -> Any | None:
        i = bisect.bisect_right(self.times, t + 1e-9)
        return self.items[i - 1][1] if i else None


def _loaded_from(path: Path, bag: BagData, topics: Topics, scenario: Path | None):
    from cocarry.scenarios.loader import MAX_BYTES, load_scenario, parse_scenario

    if scenario is not None:
        return load_scenario(scenario)
    stored = bag.topic(topics.scenario)
    if stored:
        # a recording is untrusted input: its scenario is checked like any file, and may
        # not make cocarry read local files (a map: of /etc/shadow or /dev/zero)
        where = f"{path}: {topics.scenario}"
        try:
            data = json.loads(getattr(stored[0][1], "data", None))
        except (TypeError, ValueError):
            raise BagError(f"{where}: not the JSON of a scenario") from None
        if not (isinstance(data, dict) and isinstance(data.get("text"), str)):
            raise BagError(f"{where}: not the JSON of a scenario ({{origin, text}})")
        if len(data["text"]) > MAX_BYTES:
            raise BagError(f"{where}: the scenario is longer than {MAX_BYTES:,} characters")
        return parse_scenario(data["text"], f"{where} (scenario)", trusted=False)
    raise BagError(
        "the bag carries no scenario (/pia/scenario); give one with --scenario "
        "for the map, the goal and the parameters"
    )


def _gaps(times: list[float], threshold: float) -> list[tuple[float, float]]:
    return [(a, b) for a, b in itertools.pairwise(times) if b - a > threshold]


def replay(
    path: Path,
    topics: Topics | None = None,
    scenario: Path | None = None,
    rate_hz: float = 100.0,
    infer: bool = False,
) -> tuple[EpisodeResult, Any]:
    """Feed a bag through a fresh ``PIACycle``; return the result and the scenario used.

    ``infer`` turns on the inference of unpressed intentions in that cycle.
    """
    from cocarry.scenarios.loader import with_inference

    topics = topics or Topics()
    bag = read_bag(path, topics)
    loaded = _loaded_from(path, bag, topics, scenario)
    if infer:
        loaded = with_inference(loaded)
    params = loaded.cycle_params
    g = params.geometry
    for name in ("wrench", "human_pose"):
        if not bag.topic(getattr(topics, name)):
            bag.warnings.append(f"{getattr(topics, name)}: no messages; the robot will hold still")
    poses = bag.topic(topics.robot_pose) or bag.topic(topics.odom)
    if not poses:
        raise BagError(
            f"{path}: no robot pose ({topics.robot_pose} or {topics.odom}); nothing to replay"
        )
    for name in ("wrench", "robot_pose", "human_pose"):
        times = [t for t, _ in bag.topic(getattr(topics, name))]
        for a, b in _gaps(times, 5.0 / rate_hz):
            bag.warnings.append(
                f"{getattr(topics, name)}: no messages for {b - a:.2f} s from t = {a:.2f} s"
            )

    held = {
        name: _Held(bag.topic(getattr(topics, name)))
        for name in (
            "wrench",
            "odom",
            "robot_pose",
            "human_pose",
            "handle_pose",
            "tf",
            "buttons",
            "cmd_vel",
        )
    }
    params = params.on_base_clock(1.0 / rate_hz)
    cycle = PIACycle(loaded.obstacles, tuple(loaded.scenario.goal), params, grid=loaded.grid)
    result = EpisodeResult(scenario=str(path), human="replay", seed=0)
    t0, t_end = poses[0][0], poses[-1][0]
    if not t_end - t0 <= MAX_TIME_S:  # a stamp far from the rest would replay for years
        pose_topic = topics.robot_pose if bag.topic(topics.robot_pose) else topics.odom
        raise BagError(
            f"{path}: {pose_topic}: the poses span {t_end - t0:.6g} s (bag times {t0:.6g} to "
            f"{t_end:.6g} s), beyond the limit of {MAX_TIME_S:g} s of a replay"
        )
    n = math.floor((t_end - t0) * rate_hz + 1e-6) + 1
    last_handle = None
    sensor_yaw = g.bar_yaw(loaded.formation)
    not_finite = [0, 0.0]  # ticks whose recorded pose is not finite, and the first one's time
    # header stamps that run backwards make the cycle see stale input and stop: say so
    newest: dict[str, float] = {}
    backwards: dict[str, tuple[int, float]] = {}  # topic -> (how often, first bag time)

    def stamped(topic: str, stamp: float) -> float:
        if stamp < newest.get(topic, -math.inf) - 1e-9:
            count, first = backwards.get(topic, (0, t))
            backwards[topic] = (count + 1, first)
        else:
            newest[topic] = stamp
        return stamp

    for k in range(n):
        t = round(t0 + k / rate_hz, 9)
        pose_msg = held["robot_pose"].at(t)
        odom = held["odom"].at(t)
        if pose_msg is not None:
            pose_stamp, pose = stamped(topics.robot_pose, _stamp(pose_msg.header)), pose_msg.pose
        elif odom is not None:
            pose_stamp, pose = stamped(topics.odom, _stamp(odom.header)), odom.pose.pose
        else:
            continue
        robot = Pose2D(pose.position.x, pose.position.y, _yaw(pose.orientation))
        if not robot.is_finite():
            not_finite[:] = [not_finite[0] + 1, not_finite[1] if not_finite[0] else t]
        twist = (
            Twist2D(odom.twist.twist.linear.x, odom.twist.twist.angular.z) if odom else Twist2D()
        )
        human_msg = held["human_pose"].at(t)
        human = (
            Pose2D(
                human_msg.pose.position.x,
                human_msg.pose.position.y,
                _yaw(human_msg.pose.orientation),
            )
            if human_msg
            else robot
        )
        if human_msg is not None:
            pose_stamp = min(pose_stamp, _stamp(human_msg.header))
        handle_msg = held["handle_pose"].at(t)
        handle = (handle_msg.pose.position.x, handle_msg.pose.position.y) if handle_msg else None
        tf = held["tf"].at(t)
        if tf is not None:
            for tr in tf.transforms:
                if (
                    tr.header.frame_id == topics.base_frame
                    and tr.child_frame_id == topics.sensor_frame
                ):
                    sensor_yaw = _yaw(tr.transform.rotation)
        wrench_msg = held["wrench"].at(t)
        if wrench_msg is not None:
            f = wrench_msg.wrench
            wrench, wrench_stamp = (
                Wrench2D(f.force.x, f.force.y, f.torque.z),
                stamped(topics.wrench, _stamp(wrench_msg.header)),
            )
        else:
            wrench, wrench_stamp = Wrench2D(), -math.inf
        joy = held["buttons"].at(t)
        buttons = tuple(bool(b) for b in joy.buttons) if joy is not None else (False,) * 5
        p = Perception(
            t=t,
            robot=robot,
            human=human,
            wrench=wrench,
            robot_twist=twist,
            sensor_yaw=sensor_yaw,
            buttons=buttons,
            wrench_stamp=wrench_stamp,
            pose_stamp=pose_stamp,
            handle=handle,
        )
        command, info = cycle.step(p)
        recorded = held["cmd_vel"].at(t)
        result.trace.append(_row(p, command, info, recorded, last_handle, rate_hz, g, loaded))
        last_handle = handle
        for e in info.events:
            result.events.append(logged(t, "robot", e))
        if info.route is not None and (
            not result.routes or any_of(info.events, EventKind.REPLANNED, EventKind.ROUTE_SWITCHED)
        ):
            result.routes.append({"t": t, "reason": "replay", "points": info.route.points.tolist()})
    if not result.trace:
        raise BagError(f"{path}: no tick could be assembled from the bag")
    if not_finite[0]:
        bag.warnings.append(
            f"the robot's pose is not finite on {not_finite[0]} ticks (first at t = "
            f"{not_finite[1]:.2f} s); the cycle stopped on them"
        )
    for topic, (count, first) in backwards.items():
        bag.warnings.append(
            f"{topic}: header stamps run backwards {count} times (first at t = {first:.2f} s); "
            "the cycle read those ticks as stale input and stopped"
        )
    result.events += [
        logged(0.0, "replay", event(EventKind.REPLAY_WARNING, w)) for w in bag.warnings
    ]
    last = result.trace[-1]
    result.end_reason = "goal reached" if last["goal_reached"] else "end of bag"
    result.metrics = episode_metrics(result, loaded, 1.0 / rate_hz)
    result.metrics["replay_warnings"] = bag.warnings
    return result, loaded


def _row(p: Perception, command, info, recorded, last_handle, rate_hz: float, g, loaded) -> dict:
    th = p.robot.theta
    gx, gy = rotate_xy(g.grasp_x_m, g.grasp_y_m, th)
    grasp = (p.robot.x + gx, p.robot.y + gy)
    handle = p.handle if p.handle is not None else (p.human.x, p.human.y)
    hv = (
        ((handle[0] - last_handle[0]) * rate_hz, (handle[1] - last_handle[1]) * rate_hz)
        if last_handle is not None
        else (0.0, 0.0)
    )
    fx, fy = rotate_xy(info.f_h[0], info.f_h[1], th)  # the cycle's estimate, in the map frame
    if math.isfinite(p.robot.x) and math.isfinite(p.robot.y):
        row, col = loaded.grid.cell_of(p.robot.x, p.robot.y)
        clearance = float(loaded.grid.clearance_m[row, col])
    else:  # a pose the bag has as NaN: the cycle stopped on it; no clearance to read
        clearance = math.nan
    row_ = {
        "t": p.t,
        "robot_x": p.robot.x,
        "robot_y": p.robot.y,
        "robot_theta": th,
        "v": p.robot_twist.v,
        "omega": p.robot_twist.omega,
        "v_cmd": command.v,
        "omega_cmd": command.omega,
        "stopping": command.stopping,
        "monitor": monitor_of(command.reason),
        "recorded_v_cmd": recorded.linear.x if recorded is not None else math.nan,
        "recorded_omega_cmd": recorded.angular.z if recorded is not None else math.nan,
        "human_x": p.human.x,
        "human_y": p.human.y,
        "grasp_x": grasp[0],
        "grasp_y": grasp[1],
        "handle_x": handle[0],
        "handle_y": handle[1],
        "handle_vx": hv[0],
        "handle_vy": hv[1],
        "bar_angle": math.atan2(handle[1] - grasp[1], handle[0] - grasp[0]),
        "arm_yaw": p.sensor_yaw,
        "human_fx": fx,
        "human_fy": fy,
        "human_force_N": math.hypot(fx, fy),
        "wrench_fx": p.wrench.fx,
        "wrench_fy": p.wrench.fy,
        "wrench_tz": p.wrench.tz,
        "buttons": "".join("1" if b else "0" for b in p.buttons),
        "contacts": 0,
        "clearance_m": clearance - g.robot_radius_m,
    }
    row_.update(info.row())
    return row_
