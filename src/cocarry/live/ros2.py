"""The ROS 2 transport (rclpy): the live runner's and the rig's topics over DDS.

ROS 2 comes from the package registry as wheels: ``pip install 'cocarry[ros2]'`` brings
rclpy, Fast DDS's middleware (``ros-rmw-fastrtps-cpp``; without it rclpy cannot start) and
the message packages. :func:`ros2` names what is missing in one line.

On this machine only, unless asked (``ros2.network``):

- ``localhost`` (the default): the node reads ``fastdds_loopback.xml`` beside this module,
  a Fast DDS profile that opens UDP on 127.0.0.1 only and shared memory, so nothing
  listens on another interface; other nodes on this machine are found as usual. Variables
  that would widen it (``ROS_STATIC_PEERS``, ``ROS_LOCALHOST_ONLY``,
  ``FASTDDS_BUILTIN_TRANSPORTS``, another profile) are set aside, each said in a note, and
  another middleware than Fast DDS is refused (its own settings would decide).
- ``lan``: DDS as the environment configures it, on every interface.

The DDS domain is the configuration's ``ros2.domain_id`` (default 0), never inherited
from ``$ROS_DOMAIN_ID`` by accident: a different one there is said in a note.

Quality of service per topic (:data:`TOPIC_QOS`): the wrench, the poses, the odometry and
the arm's yaw as sensor data (best effort, the last 5), the buttons, the commands and the
state reliable, the map and the formation reliable and transient-local (a map served
before the bridge started is still received). With ``use_sim_time`` the node's clock is
``/clock``; the bridge waits for it before its first tick.
"""

from __future__ import annotations

import importlib
import importlib.util
import os
import threading
import time
from pathlib import Path
from typing import Any

from cocarry.live import messages
from cocarry.live.config import LiveConfig, Ros2Settings, RosUnavailableError
from cocarry.live.messages import RIG_INPUTS, twist_of
from cocarry.live.runner import InputBuffer, LoopHealth
from cocarry.types import Command, Formation

INSTALL = "pip install 'cocarry[ros2]'"
LOOPBACK_PROFILE = Path(__file__).with_name("fastdds_loopback.xml")
FAST_DDS = "rmw_fastrtps_cpp"
CLOCK_TIMEOUT_S = 30.0

# each topic of the configuration's ``topics``: its quality of service
TOPIC_QOS = {
    "wrench": "sensor",
    "robot_pose": "sensor",
    "human_pose": "sensor",
    "handle_pose": "sensor",
    "odom": "sensor",
    "arm_yaw": "sensor",
    "joy": "reliable",
    "goal": "reliable",
    "map": "latched",
    "cmd_vel": "reliable",
    "formation": "latched",
    "state": "reliable",
    "markers": "reliable",
    "diagnostics": "reliable",
}
_MESSAGES = {
    "geometry_msgs": ("Point", "PoseStamped", "Twist", "TwistStamped", "WrenchStamped"),
    "nav_msgs": ("OccupancyGrid", "Odometry"),
    "sensor_msgs": ("Joy",),
    "std_msgs": ("Float64", "String"),
    "visualization_msgs": ("Marker", "MarkerArray"),
    "diagnostic_msgs": ("DiagnosticArray", "DiagnosticStatus", "KeyValue"),
    "rosgraph_msgs": ("Clock",),
    "builtin_interfaces": ("Time",),
}
_WIDENING = ("ROS_STATIC_PEERS", "ROS_LOCALHOST_ONLY", "FASTDDS_BUILTIN_TRANSPORTS")


def ros2() -> dict[str, Any]:
    """rclpy and the message classes the bridge and the rig use, by name
    (``RosUnavailableError`` naming what to install when a part is missing)."""
    try:
        import rclpy
        import rclpy.qos
    except (ImportError, OSError) as err:
        text = str(err)
        if "rmw" in text:
            raise RosUnavailableError(
                f"ROS 2's middleware is missing ({text}): pip install ros-rmw-fastrtps-cpp "
                f"(or {INSTALL})"
            ) from None
        raise RosUnavailableError(f"ROS 2 is not installed ({text}): {INSTALL}") from None
    found: dict[str, Any] = {"rclpy": rclpy}
    for package, names in _MESSAGES.items():
        try:
            module = importlib.import_module(f"{package}.msg")
        except ImportError as err:
            wheel = "ros-" + package.replace("_", "-")
            raise RosUnavailableError(
                f"ROS 2's {package} is missing ({err}): pip install {wheel} (or {INSTALL})"
            ) from None
        where = getattr(module, "__file__", "") or ""
        if where.startswith("/usr/lib/python3/dist-packages"):
            raise RosUnavailableError(
                f"{package} in this process is ROS 1's ({where}): ROS 2 runs in a process "
                "of its own"
            )
        found.update({name: getattr(module, name) for name in names})
    return found


def prepare_environment(settings: Ros2Settings, env: dict[str, str] | None = None) -> list[str]:
    """Set DDS's variables in ``env`` (default ``os.environ``) for ``settings.network``
    before rclpy starts (module doc); the notes to tell the user."""
    env = os.environ if env is None else env
    notes = []
    inherited = env.get("ROS_DOMAIN_ID")
    if inherited not in (None, "", str(settings.domain_id)):
        notes.append(
            f"ROS_DOMAIN_ID={inherited} in the environment is not used: the configuration's "
            f"ros2.domain_id is {settings.domain_id}"
        )
    rmw = env.get("RMW_IMPLEMENTATION") or FAST_DDS
    if rmw != FAST_DDS and importlib.util.find_spec(rmw) is None:
        # rcl would end the process at its import (exit code 102): say it first
        raise RosUnavailableError(
            f"RMW_IMPLEMENTATION={rmw}: that middleware is not installed (the ros2 extra "
            f"brings {FAST_DDS}); unset it, or pip install ros-{rmw.replace('_', '-')}"
        )
    if settings.network == "lan":
        env.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "SUBNET")
        return notes
    if rmw != FAST_DDS:
        raise RosUnavailableError(
            f"RMW_IMPLEMENTATION={rmw}: ros2.network: localhost keeps the node on this machine "
            f"through Fast DDS ({FAST_DDS}); unset it, or say ros2.network: lan"
        )
    env["RMW_IMPLEMENTATION"] = FAST_DDS
    own = env.get("FASTDDS_DEFAULT_PROFILES_FILE")
    if own and Path(own) != LOOPBACK_PROFILE:
        notes.append(f"FASTDDS_DEFAULT_PROFILES_FILE={own} set aside (ros2.network: localhost)")
    env["FASTDDS_DEFAULT_PROFILES_FILE"] = str(LOOPBACK_PROFILE)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"  # the profile decides
    for name in _WIDENING:
        if env.pop(name, None) not in (None, ""):
            notes.append(f"{name} set aside (ros2.network: localhost)")
    return notes


def seconds(stamp: Any) -> float:
    """A ``builtin_interfaces/Time`` in seconds (the bridge and the rig alike)."""
    return stamp.sec + stamp.nanosec * 1e-9


class Ros2Node:
    """One rclpy context and node, its callbacks run by an executor in a thread of its own.
    ``notes`` are what :func:`prepare_environment` said."""

    def __init__(self, name: str, settings: Ros2Settings, use_sim_time: bool) -> None:
        self.notes = prepare_environment(settings)  # before rcl loads: it reads some at once
        self.m = ros2()
        rclpy = self.m["rclpy"]
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter import Parameter
        from rclpy.signals import SignalHandlerOptions

        self.context = rclpy.Context()
        try:  # Ctrl-C stays ours: the bridge brakes before it leaves
            rclpy.init(
                context=self.context,
                domain_id=settings.domain_id,
                signal_handler_options=SignalHandlerOptions.NO,
            )
        except Exception as err:  # rclpy's RCLError: a middleware that cannot start
            raise RosUnavailableError(
                f"ROS 2 could not start ({err}); is the middleware installed? "
                "pip install ros-rmw-fastrtps-cpp"
            ) from None
        self.node = rclpy.create_node(
            name,
            context=self.context,
            parameter_overrides=[Parameter("use_sim_time", value=use_sim_time)],
        )
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread: threading.Thread | None = None

    def qos(self, topic: str) -> Any:
        """The quality of service of one of the configuration's topics (:data:`TOPIC_QOS`)."""
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        kind = TOPIC_QOS[topic]
        if kind == "sensor":
            return QoSProfile(depth=5, reliability=ReliabilityPolicy.BEST_EFFORT)
        if kind == "latched":
            return QoSProfile(
                depth=1,
                reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL,
            )
        return QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)

    def spin(self) -> None:
        """Run the callbacks from now on, in the background."""
        if self._thread is None:
            self._thread = threading.Thread(target=self._spin, name="rclpy", daemon=True)
            self._thread.start()

    def _spin(self) -> None:
        try:
            self.executor.spin()
        except Exception:  # the context shut down under the executor: nothing to run
            if self.context.ok():
                raise

    def now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def ok(self) -> bool:
        return self.context.ok()

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()
        self.context.try_shutdown()
        if self._thread is not None:
            self._thread.join(timeout=2.0)


class Ros2Transport:
    """The bridge's side: subscribes to the inputs and publishes the outputs of
    :class:`~cocarry.live.runner.LiveRunner` (module doc)."""

    def __init__(self, config: LiveConfig, node_name: str = "cocarry_bridge") -> None:
        self.config = config
        self.topics, self.frames = config.topics, config.frames
        settings = config.ros2
        self.ros = Ros2Node(node_name, settings, use_sim_time=settings.use_sim_time)
        self.notes = self.ros.notes
        m, node, t = self.ros.m, self.ros.node, self.topics
        self.m = m
        cmd_type = m["TwistStamped"] if settings.cmd_vel_stamped else m["Twist"]
        self._cmd = node.create_publisher(cmd_type, t.cmd_vel, self.ros.qos("cmd_vel"))
        self._formation = node.create_publisher(m["String"], t.formation, self.ros.qos("formation"))
        self._state = node.create_publisher(m["String"], t.state, self.ros.qos("state"))
        self._markers = node.create_publisher(m["MarkerArray"], t.markers, self.ros.qos("markers"))
        self._diagnostics = node.create_publisher(
            m["DiagnosticArray"], t.diagnostics, self.ros.qos("diagnostics")
        )
        self._last_formation: Formation | None = None
        self._tick = 0

    def start(self, buffer: InputBuffer) -> None:
        m, node, t, qos = self.m, self.ros.node, self.topics, self.ros.qos

        callbacks = messages.input_callbacks(buffer, seconds)
        for name, (kind, callback) in callbacks.items():
            node.create_subscription(m[kind], getattr(t, name), callback, qos(name))
        self.ros.spin()
        if self.config.ros2.use_sim_time:
            self._wait_for_clock()

    def _wait_for_clock(self) -> None:
        deadline = time.monotonic() + CLOCK_TIMEOUT_S
        while self.ros.now() == 0.0:
            if time.monotonic() > deadline or not self.ros.ok():
                raise RosUnavailableError(
                    f"use_sim_time: no /clock within {CLOCK_TIMEOUT_S:.0f} s "
                    "(start the simulator, the rig or `ros2 bag play --clock`)"
                )
            time.sleep(0.01)

    def now(self) -> float:
        return self.ros.now()

    def ok(self) -> bool:
        return self.ros.ok()

    def _stamp(self) -> Any:
        return self.ros.node.get_clock().now().to_msg()

    def publish_command(self, command: Command) -> None:
        stamped = self.config.ros2.cmd_vel_stamped
        stamp = self._stamp() if stamped else None
        self._cmd.publish(messages.velocity(self.m, command, stamped, stamp, self.frames.base))
        if command.formation is not self._last_formation:
            self._formation.publish(self.m["String"](data=command.formation.value))
            self._last_formation = command.formation

    def publish_state(self, command: Command, info, wrench_stamp: float) -> None:
        self._tick += 1
        text = messages.state_text(command, info, wrench_stamp)
        self._state.publish(self.m["String"](data=text))
        if self._tick % 10 == 0:  # the arrows at 10 Hz are plenty for a viewer
            arrows = messages.force_arrows(self.m, self._stamp(), self.frames.base, info)
            self._markers.publish(arrows)

    def publish_health(self, health: LoopHealth) -> None:
        self._diagnostics.publish(diagnostics(self.m, self._stamp(), health))

    def wait_map(self, timeout_s: float = 10.0) -> Any:
        """The first OccupancyGrid on the map topic (for ``use_map_topic``); a map served
        before the bridge started arrives too (transient-local)."""
        got: list[Any] = []
        node = self.ros.node
        sub = node.create_subscription(
            self.m["OccupancyGrid"], self.topics.map, got.append, self.ros.qos("map")
        )
        deadline = time.monotonic() + timeout_s
        try:
            while not got:
                if time.monotonic() > deadline:
                    raise RosUnavailableError(
                        f"no map on {self.topics.map} within {timeout_s:.0f} s"
                    )
                self.ros.executor.spin_once(timeout_sec=0.05)
        finally:
            node.destroy_subscription(sub)
        return got[0]

    def close(self) -> None:
        self.ros.close()


def _level(m: dict, health: LoopHealth) -> tuple[Any, str]:
    """The diagnostic level and message: an error while the robot is stopped for a fault,
    a warning when the loop falls behind, else OK."""
    status = m["DiagnosticStatus"]
    if health.fault:
        return status.ERROR, f"robot stopped: {health.fault}"
    if health.late_ticks or health.achieved_hz < 0.9 * health.rate_hz:
        return status.WARN, (
            f"loop behind: {health.achieved_hz:.0f} of {health.rate_hz:g} Hz, "
            f"{health.late_ticks} late ticks in the last second"
        )
    return status.OK, f"running at {health.achieved_hz:.0f} Hz"


def diagnostics(m: dict, stamp: Any, health: LoopHealth) -> Any:
    """The loop's health as one ``diagnostic_msgs/DiagnosticStatus`` (named
    ``cocarry: control loop``) in a ``DiagnosticArray``."""
    level, text = _level(m, health)
    values = {
        "rate (Hz)": f"{health.achieved_hz:.0f}",
        "configured rate (Hz)": f"{health.rate_hz:g}",
        "late ticks (last second)": str(health.late_ticks),
        "jitter p99 (ms)": f"{health.jitter_p99_ms:.2f}",
        "step p99 (ms)": f"{health.step_p99_ms:.2f}",
        "ticks": str(health.ticks),
        "ticks in a safe stop": str(health.safe_stop_ticks),
        "fault": health.fault or "none",
    }
    for name, age in health.input_age_s.items():
        values[f"age of {name} (s)"] = "never received" if age is None else f"{age:.3f}"
    out = m["DiagnosticArray"]()
    out.header.stamp = stamp
    status = m["DiagnosticStatus"](
        level=level, name="cocarry: control loop", message=text, hardware_id="cocarry_bridge"
    )
    status.values = [m["KeyValue"](key=k, value=v) for k, v in values.items()]
    out.status = [status]
    return out


class Ros2RigLink:
    """The loop-back rig's side of ROS 2: the robot's sensors (and ``/clock`` under
    ``use_sim_time``) out, the bridge's commands in."""

    def __init__(self, config: LiveConfig) -> None:
        self.config = config
        self.ros = Ros2Node("cocarry_rig", config.ros2, use_sim_time=False)  # the clock source
        self.notes = self.ros.notes
        m, node, t = self.ros.m, self.ros.node, config.topics
        self.m = m
        self._pubs = {
            name: node.create_publisher(m[kind], getattr(t, name), self.ros.qos(name))
            for name, kind in RIG_INPUTS.items()
        }
        self._map = node.create_publisher(m["OccupancyGrid"], t.map, self.ros.qos("map"))
        self._clock = None
        if config.ros2.use_sim_time:
            self._clock = node.create_publisher(m["Clock"], "/clock", self.ros.qos("state"))

    def start(self, rig: Any) -> None:
        m, node, t, qos = self.m, self.ros.node, self.config.topics, self.ros.qos
        cmd_type = m["TwistStamped"] if self.config.ros2.cmd_vel_stamped else m["Twist"]
        node.create_subscription(
            cmd_type, t.cmd_vel, lambda msg: rig.on_command(*twist_of(msg)), qos("cmd_vel")
        )
        node.create_subscription(
            m["String"], t.formation, lambda msg: rig.on_formation(msg.data), qos("formation")
        )
        node.create_subscription(
            m["String"], t.state, lambda msg: rig.on_state(msg.data), qos("state")
        )
        self.ros.spin()

    def publish_map(self, grid: Any) -> None:
        stamp = self.ros.node.get_clock().now().to_msg()
        frame = self.config.frames.map
        self._map.publish(messages.occupancy_grid(self.m, stamp, frame, grid))

    def publish_inputs(self, inputs: dict[str, Any], clock_s: float) -> float:
        if self._clock is not None:
            whole = int(clock_s)
            stamp = self.m["Time"](sec=whole, nanosec=int((clock_s - whole) * 1e9))
            self._clock.publish(self.m["Clock"](clock=stamp))
        else:
            stamp = self.ros.node.get_clock().now().to_msg()
        for name, make in inputs.items():
            if name in self._pubs:
                self._pubs[name].publish(make(self.m, stamp))
        return seconds(stamp)

    def stop_wrench(self) -> None:
        if "wrench" in self._pubs:
            self.ros.node.destroy_publisher(self._pubs.pop("wrench"))  # the driver dies

    def close(self) -> None:
        self.ros.close()
