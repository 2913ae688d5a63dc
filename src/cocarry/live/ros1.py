"""The ROS 1 transport (rospy): the live runner's inputs and outputs as ROS topics.

ROS 1 comes from Debian's packages (``apt-get install python3-rospy python3-rosmaster
python3-geometry-msgs python3-sensor-msgs python3-nav-msgs python3-std-msgs
python3-visualization-msgs``); they install into the system's ``dist-packages``, which
:func:`ros1` adds to the end of ``sys.path`` of a virtual environment when rospy is not
importable otherwise (so the environment's own packages still win). The node's servers
listen on the configuration's ``host``, 127.0.0.1 unless it says otherwise: rospy reads
``ROS_HOSTNAME`` before ``ROS_IP``, so both are set for the node, whatever the environment
held.

ROS 2's wheels (the ``ros2`` extra) install message packages of the same names
(``std_msgs``, ``geometry_msgs``, ``rosgraph_msgs``, …) into the environment; a process that
uses ROS 1 takes those from Debian's folder instead (:class:`_DebianMessages`). One process
holds one ROS: the bridge and the rig are separate processes.
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from cocarry.live import messages
from cocarry.live.config import LiveTopics, RosUnavailableError, master_uri_problem
from cocarry.live.messages import RIG_INPUTS, twist_of
from cocarry.live.runner import InputBuffer
from cocarry.types import Command, Formation

DIST_PACKAGES = "/usr/lib/python3/dist-packages"
INSTALL = (
    "apt-get install python3-rospy python3-rosmaster python3-geometry-msgs "
    "python3-sensor-msgs python3-nav-msgs python3-std-msgs python3-visualization-msgs"
)


class _DebianMessages(importlib.abc.MetaPathFinder):
    """Finds a message package (``*_msgs``, ``*_srvs``) in Debian's folder first, where
    ROS 1 keeps its own, before a ROS 2 package of the same name in the environment."""

    def find_spec(self, fullname, path, target=None):
        if "." in fullname or not fullname.endswith(("_msgs", "_srvs")):
            return None
        if not Path(DIST_PACKAGES, fullname).is_dir():
            return None
        return importlib.machinery.PathFinder.find_spec(fullname, [DIST_PACKAGES])


def _debian_messages_first() -> None:
    """Put :class:`_DebianMessages` first on the import path (once); refuse if a ROS 2
    message package is already loaded in this process."""
    if not any(isinstance(f, _DebianMessages) for f in sys.meta_path):
        sys.meta_path.insert(0, _DebianMessages())
    for name, module in list(sys.modules.items()):
        where = getattr(module, "__file__", None) or DIST_PACKAGES
        shared = name.endswith(("_msgs", "_srvs")) and Path(DIST_PACKAGES, name).is_dir()
        if shared and "." not in name and not where.startswith(DIST_PACKAGES):
            raise RosUnavailableError(
                f"ROS 2's {name} is already loaded in this process ({where}): "
                "ROS 1 runs in a process of its own"
            )


def ros1(host: str = "127.0.0.1") -> dict[str, Any]:
    """rospy and the message classes the bridge uses (``RosUnavailableError`` if absent);
    the node's servers will listen on ``host``."""
    # rospy takes its bind address from ROS_HOSTNAME, then ROS_IP: a loopback name binds
    # loopback, anything else every interface. Neither may come from the environment.
    os.environ["ROS_HOSTNAME"] = host
    os.environ["ROS_IP"] = host
    if Path(DIST_PACKAGES).is_dir():
        _debian_messages_first()
    try:
        import rospy
    except ImportError:
        if DIST_PACKAGES not in sys.path and Path(DIST_PACKAGES, "rospy").is_dir():
            sys.path.append(DIST_PACKAGES)
    try:
        import rospy
        from geometry_msgs.msg import Point, PoseStamped, Twist, WrenchStamped
        from nav_msgs.msg import OccupancyGrid, Odometry
        from sensor_msgs.msg import Joy
        from std_msgs.msg import Float64, String
        from visualization_msgs.msg import Marker, MarkerArray
    except ImportError as err:
        raise RosUnavailableError(f"ROS 1 is not installed ({err}): {INSTALL}") from None
    return {
        "rospy": rospy,
        "Point": Point,
        "PoseStamped": PoseStamped,
        "Twist": Twist,
        "WrenchStamped": WrenchStamped,
        "OccupancyGrid": OccupancyGrid,
        "Odometry": Odometry,
        "Joy": Joy,
        "Float64": Float64,
        "String": String,
        "Marker": Marker,
        "MarkerArray": MarkerArray,
    }


def init_node(
    name: str, master_uri: str | None, timeout_s: float | None = None, host: str = "127.0.0.1"
) -> dict[str, Any]:
    """Start a rospy node talking to ``master_uri`` (default ``$ROS_MASTER_URI``), waiting
    ``timeout_s`` (default ``$COCARRY_MASTER_TIMEOUT_S`` or 10 s) for the master; its
    servers listen on ``host``."""
    if timeout_s is None:
        timeout_s = float(os.environ.get("COCARRY_MASTER_TIMEOUT_S", "10"))
    if master_uri:
        os.environ["ROS_MASTER_URI"] = master_uri
    os.environ.setdefault("ROS_MASTER_URI", "http://127.0.0.1:11311")
    problem = master_uri_problem(os.environ["ROS_MASTER_URI"])
    if problem:  # (from $ROS_MASTER_URI: the configuration's own is checked at load)
        raise RosUnavailableError(f"ROS_MASTER_URI: {problem}")
    os.environ.setdefault("ROS_HOME", str(Path(tempfile.gettempdir()) / "cocarry-ros"))
    m = ros1(host)
    rospy = m["rospy"]
    import rosgraph

    deadline = time.monotonic() + timeout_s
    while not rosgraph.is_master_online():
        if time.monotonic() > deadline:
            raise RosUnavailableError(
                f"no ROS master at {os.environ['ROS_MASTER_URI']} (start one: rosmaster --core)"
            )
        time.sleep(0.1)
    rospy.init_node(name, anonymous=True, disable_signals=True)
    return m


class Ros1Transport:
    """Subscribes to the inputs and publishes the outputs of :class:`LiveRunner`."""

    def __init__(
        self,
        topics: LiveTopics,
        frames: Any,
        master_uri: str | None = None,
        host: str = "127.0.0.1",
    ) -> None:
        self.topics = topics
        self.frames = frames
        self.m = init_node("cocarry_bridge", master_uri, host=host)
        rospy = self.m["rospy"]
        self.rospy = rospy
        self._subs: list[Any] = []
        self._cmd = rospy.Publisher(topics.cmd_vel, self.m["Twist"], queue_size=10)
        self._formation = rospy.Publisher(
            topics.formation, self.m["String"], queue_size=10, latch=True
        )
        self._state = rospy.Publisher(topics.state, self.m["String"], queue_size=10)
        self._markers = rospy.Publisher(topics.markers, self.m["MarkerArray"], queue_size=10)
        self._last_formation: Formation | None = None
        self._tick = 0

    def start(self, buffer: InputBuffer) -> None:
        m, rospy, t = self.m, self.rospy, self.topics

        callbacks = messages.input_callbacks(buffer, lambda stamp: stamp.to_sec())
        self._subs = [
            _subscriber(rospy, getattr(t, name), m[kind], callback, 10)
            for name, (kind, callback) in callbacks.items()
        ]

    def now(self) -> float:
        return self.rospy.Time.now().to_sec()

    def ok(self) -> bool:
        return not self.rospy.is_shutdown()

    def publish_command(self, command: Command) -> None:
        self._cmd.publish(messages.velocity(self.m, command, False, None, self.frames.base))
        if command.formation is not self._last_formation:
            self._formation.publish(self.m["String"](data=command.formation.value))
            self._last_formation = command.formation

    def publish_state(self, command: Command, info, wrench_stamp: float) -> None:
        self._tick += 1
        text = messages.state_text(command, info, wrench_stamp)
        self._state.publish(self.m["String"](data=text))
        if self._tick % 10 == 0:  # the arrows at 10 Hz are plenty for a viewer
            stamp = self.rospy.Time.now()
            self._markers.publish(messages.force_arrows(self.m, stamp, self.frames.base, info))

    def publish_health(self, health) -> None:
        """ROS 1: the loop's health goes to ``live.json`` only (no ``/diagnostics``)."""

    def wait_map(self, timeout_s: float = 10.0) -> Any:
        """The first OccupancyGrid on the map topic (for ``use_map_topic``)."""
        try:
            return self.rospy.wait_for_message(
                self.topics.map, self.m["OccupancyGrid"], timeout=timeout_s
            )
        except self.rospy.ROSException:
            raise RosUnavailableError(
                f"no map on {self.topics.map} within {timeout_s:.0f} s"
            ) from None

    def close(self) -> None:
        for sub in self._subs:
            sub.unregister()
        self._subs = []


def _subscriber(rospy: Any, topic: str, kind: Any, callback: Any, queue: int = 50) -> Any:
    """A subscriber that asks for TCP_NODELAY: without it TCPROS lets Nagle's algorithm hold
    a small message back for up to 40 ms (measured: the loop's p99 latency 39 ms)."""
    return rospy.Subscriber(topic, kind, callback, queue_size=queue, tcp_nodelay=True)


class Ros1RigLink:
    """The loop-back rig's side of ROS 1: the robot's sensors out, the bridge's commands in."""

    def __init__(self, config: Any) -> None:
        self.config = config
        self.m = init_node("cocarry_rig", config.master_uri, host=config.host)
        rospy, m, t = self.m["rospy"], self.m, config.topics
        self.rospy = rospy
        self._pubs = {
            name: rospy.Publisher(getattr(t, name), m[kind], queue_size=10)
            for name, kind in RIG_INPUTS.items()
        }
        self._map = rospy.Publisher(t.map, m["OccupancyGrid"], queue_size=1, latch=True)
        self._subs: list[Any] = []

    def start(self, rig: Any) -> None:
        """Deliver the bridge's commands, grasp and state to ``rig``."""
        rospy, m, t = self.rospy, self.m, self.config.topics
        self._subs = [
            _subscriber(rospy, t.cmd_vel, m["Twist"], lambda msg: rig.on_command(*twist_of(msg))),
            _subscriber(rospy, t.formation, m["String"], lambda msg: rig.on_formation(msg.data)),
            _subscriber(rospy, t.state, m["String"], lambda msg: rig.on_state(msg.data)),
        ]

    def publish_map(self, grid: Any) -> None:
        stamp = self.rospy.Time.now()
        self._map.publish(messages.occupancy_grid(self.m, stamp, self.config.frames.map, grid))

    def publish_inputs(self, inputs: dict[str, Any], sim_t: float) -> float:
        """Publish each of ``inputs`` (name → message maker of a stamp); the stamp's seconds."""
        stamp = self.rospy.Time.now()
        for name, make in inputs.items():
            if name in self._pubs:
                self._pubs[name].publish(make(self.m, stamp))
        return stamp.to_sec()

    def stop_wrench(self) -> None:
        if "wrench" in self._pubs:
            self._pubs.pop("wrench").unregister()  # the wrench driver dies

    def close(self) -> None:
        for sub in self._subs:
            sub.unregister()
        self.rospy.signal_shutdown("rig done")
