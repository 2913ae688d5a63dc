"""The ROS 1 transport (rospy): the live runner's inputs and outputs as ROS topics.

ROS 1 comes from Debian's packages (``apt-get install python3-rospy python3-rosmaster
python3-geometry-msgs python3-sensor-msgs python3-nav-msgs python3-std-msgs
python3-visualization-msgs``); they install into the system's ``dist-packages``, which
:func:`ros1` adds to the end of ``sys.path`` of a virtual environment when rospy is not
importable otherwise (so the environment's own packages still win). The node's servers
listen on the configuration's ``host``, 127.0.0.1 unless it says otherwise: rospy reads
``ROS_HOSTNAME`` before ``ROS_IP``, so both are set for the node, whatever the environment
held.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from cocarry.errors import CocarryError
from cocarry.live.config import LiveTopics, master_uri_problem
from cocarry.live.runner import InputBuffer
from cocarry.types import Command, Formation

DIST_PACKAGES = "/usr/lib/python3/dist-packages"
INSTALL = (
    "apt-get install python3-rospy python3-rosmaster python3-geometry-msgs "
    "python3-sensor-msgs python3-nav-msgs python3-std-msgs python3-visualization-msgs"
)


class RosUnavailableError(CocarryError):
    """rospy or the message packages cannot be imported, or the master cannot be reached."""


def ros1(host: str = "127.0.0.1") -> dict[str, Any]:
    """rospy and the message classes the bridge uses (``RosUnavailableError`` if absent);
    the node's servers will listen on ``host``."""
    # rospy takes its bind address from ROS_HOSTNAME, then ROS_IP: a loopback name binds
    # loopback, anything else every interface. Neither may come from the environment.
    os.environ["ROS_HOSTNAME"] = host
    os.environ["ROS_IP"] = host
    try:
        import rospy
    except ImportError:
        if DIST_PACKAGES not in sys.path and Path(DIST_PACKAGES, "rospy").is_dir():
            sys.path.append(DIST_PACKAGES)
    try:
        import rospy
        from geometry_msgs.msg import PoseStamped, Twist, WrenchStamped
        from nav_msgs.msg import OccupancyGrid, Odometry
        from sensor_msgs.msg import Joy
        from std_msgs.msg import Float64, String
        from visualization_msgs.msg import Marker, MarkerArray
    except ImportError as err:
        raise RosUnavailableError(f"ROS 1 is not installed ({err}): {INSTALL}") from None
    return {
        "rospy": rospy,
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


def yaw_of(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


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

        def wrench(msg):
            w = msg.wrench
            buffer.set_wrench(msg.header.stamp.to_sec(), w.force.x, w.force.y, w.torque.z)

        def robot(msg):
            p = msg.pose
            buffer.set_robot_pose(
                msg.header.stamp.to_sec(), p.position.x, p.position.y, yaw_of(p.orientation)
            )

        def odom(msg):
            tw = msg.twist.twist
            buffer.set_twist(tw.linear.x, tw.angular.z)

        def human(msg):
            p = msg.pose.position
            buffer.set_human_pose(msg.header.stamp.to_sec(), p.x, p.y)

        def handle(msg):
            p = msg.pose.position
            buffer.set_handle(p.x, p.y)

        self._subs = [
            rospy.Subscriber(t.wrench, m["WrenchStamped"], wrench, queue_size=10),
            rospy.Subscriber(t.robot_pose, m["PoseStamped"], robot, queue_size=10),
            rospy.Subscriber(t.odom, m["Odometry"], odom, queue_size=10),
            rospy.Subscriber(t.human_pose, m["PoseStamped"], human, queue_size=10),
            rospy.Subscriber(t.handle_pose, m["PoseStamped"], handle, queue_size=10),
            rospy.Subscriber(t.arm_yaw, m["Float64"], lambda msg: buffer.set_arm_yaw(msg.data)),
            rospy.Subscriber(
                t.joy, m["Joy"], lambda msg: buffer.set_buttons(tuple(b != 0 for b in msg.buttons))
            ),
        ]

    def now(self) -> float:
        return self.rospy.Time.now().to_sec()

    def ok(self) -> bool:
        return not self.rospy.is_shutdown()

    def publish_command(self, command: Command) -> None:
        msg = self.m["Twist"]()
        msg.linear.x = command.v
        msg.angular.z = command.omega
        self._cmd.publish(msg)
        if command.formation is not self._last_formation:
            self._formation.publish(self.m["String"](data=command.formation.value))
            self._last_formation = command.formation

    def publish_state(self, command: Command, info) -> None:
        self._tick += 1
        state = {
            "row": info.row(),
            "t": info.t,
            "role_human": info.roles.human.value,
            "role_robot": info.roles.robot.value,
            "i_im": info.i_im,
            "intentions": [i.kind.value for i in info.intentions],
            "inferred": [i.kind.value for i in info.intentions if i.inferred],
            "fault": info.fault,
            "reason": command.reason,
            "events": [e.text for e in info.events],
            "v": command.v,
            "omega": command.omega,
        }
        self._state.publish(self.m["String"](data=json.dumps(state)))
        if self._tick % 10 == 0:  # the arrows at 10 Hz are plenty for a viewer
            self._markers.publish(self._arrows(info))

    def _arrows(self, info) -> Any:
        """F_E, f_h and F_Des as arrows in the base frame (1 m = 60 N), at waist height."""
        from geometry_msgs.msg import Point

        Marker = self.m["Marker"]
        out = self.m["MarkerArray"]()
        stamp = self.rospy.Time.now()
        for k, (f, rgb) in enumerate(
            (
                (info.f_env, (0.12, 0.47, 0.71)),
                (info.f_h, (0.89, 0.1, 0.11)),
                (info.f_des, (0.2, 0.63, 0.17)),
            )
        ):
            marker = Marker()
            marker.header.frame_id = self.frames.base
            marker.header.stamp = stamp
            marker.ns = "cocarry_forces"
            marker.id = k
            marker.type = Marker.ARROW
            marker.action = Marker.ADD
            marker.scale.x, marker.scale.y, marker.scale.z = 0.03, 0.06, 0.08
            marker.color.r, marker.color.g, marker.color.b, marker.color.a = (*rgb, 1.0)
            marker.points = [Point(x=0.0, y=0.0, z=0.9), Point(x=f[0] / 60.0, y=f[1] / 60.0, z=0.9)]
            out.markers.append(marker)
        return out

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
