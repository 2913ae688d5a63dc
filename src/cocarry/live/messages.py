"""The bridge's and the rig's messages, filled the same way for ROS 1 and ROS 2.

The two ROS have the same message types with the same fields; only the classes and the
time stamps differ. Each function takes ``m``, a mapping from a type's name
(``"PoseStamped"``, …) to the class of the ROS in use, and ``stamp``, that ROS's time
stamp object. ROS 2's fields take only their own Python types, so every number is cast.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from typing import Any

from cocarry.info import CycleInfo
from cocarry.types import Command, Twist2D, Wrench2D

# what the rig publishes, by the configuration's topic name: the message type
RIG_INPUTS = {
    "wrench": "WrenchStamped",
    "robot_pose": "PoseStamped",
    "human_pose": "PoseStamped",
    "handle_pose": "PoseStamped",
    "odom": "Odometry",
    "arm_yaw": "Float64",
    "joy": "Joy",
}
ARROW_N_PER_M = 60.0  # the force arrows' scale: 1 m drawn for 60 N
ARROW_HEIGHT_M = 0.9  # at waist height above the base


def quaternion(yaw: float) -> tuple[float, float, float, float]:
    """``(x, y, z, w)`` of a turn by ``yaw`` about the vertical."""
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


def yaw_of(q: Any) -> float:
    """The yaw of a quaternion message (the turn about the vertical)."""
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _header(msg: Any, stamp: Any, frame: str) -> Any:
    msg.header.stamp = stamp
    msg.header.frame_id = frame
    return msg


def wrench(m: dict, stamp: Any, frame: str, w: Wrench2D) -> Any:
    msg = _header(m["WrenchStamped"](), stamp, frame)
    force, torque = msg.wrench.force, msg.wrench.torque
    force.x, force.y, torque.z = float(w.fx), float(w.fy), float(w.tz)
    return msg


def pose(m: dict, stamp: Any, frame: str, x: float, y: float, yaw: float = 0.0) -> Any:
    msg = _header(m["PoseStamped"](), stamp, frame)
    msg.pose.position.x, msg.pose.position.y = float(x), float(y)
    o = msg.pose.orientation
    o.x, o.y, o.z, o.w = quaternion(float(yaw))
    return msg


def odometry(m: dict, stamp: Any, frame: str, child: str, twist: Twist2D) -> Any:
    msg = _header(m["Odometry"](), stamp, frame)
    msg.child_frame_id = child
    msg.twist.twist.linear.x = float(twist.v)
    msg.twist.twist.angular.z = float(twist.omega)
    return msg


def joy(m: dict, stamp: Any, frame: str, buttons: tuple[bool, ...]) -> Any:
    msg = _header(m["Joy"](), stamp, frame)
    msg.buttons = [1 if b else 0 for b in buttons]
    return msg


def occupancy_grid(m: dict, stamp: Any, frame: str, grid: Any) -> Any:
    """The map as map_server serves it: 100 occupied, 0 free, row 0 at the origin."""
    msg = _header(m["OccupancyGrid"](), stamp, frame)
    rows, cols = grid.shape
    msg.info.resolution = float(grid.resolution_m)
    msg.info.width, msg.info.height = int(cols), int(rows)
    msg.info.origin.position.x = float(grid.x0)
    msg.info.origin.position.y = float(grid.y0)
    msg.info.origin.orientation.w = 1.0
    msg.data = [100 if v else 0 for v in grid.occupied.ravel().tolist()]
    return msg


def velocity(m: dict, command: Command, stamped: bool, stamp: Any, frame: str) -> Any:
    """``cmd_vel``: a ``Twist``, or a ``TwistStamped`` in the base's frame."""
    msg = m["Twist"]()
    msg.linear.x, msg.angular.z = float(command.v), float(command.omega)
    if not stamped:
        return msg
    out = _header(m["TwistStamped"](), stamp, frame)
    out.twist = msg
    return out


def twist_of(msg: Any) -> tuple[float, float]:
    """``(v, ω)`` of a ``Twist`` or a ``TwistStamped``."""
    twist = getattr(msg, "twist", msg)
    return float(twist.linear.x), float(twist.angular.z)


def input_callbacks(buffer: Any, seconds: Callable[[Any], float]) -> dict[str, tuple[str, Any]]:
    """Per input of the configuration's ``topics``: its message type's name and the callback
    that puts a message into the runner's ``buffer``; ``seconds`` reads a header's stamp."""

    def wrench(msg):
        w = msg.wrench
        buffer.set_wrench(seconds(msg.header.stamp), w.force.x, w.force.y, w.torque.z)

    def robot(msg):
        p = msg.pose
        buffer.set_robot_pose(
            seconds(msg.header.stamp), p.position.x, p.position.y, yaw_of(p.orientation)
        )

    def human(msg):
        p = msg.pose.position
        buffer.set_human_pose(seconds(msg.header.stamp), p.x, p.y)

    def goal(msg):
        buffer.set_goal(msg.pose.position.x, msg.pose.position.y, msg.header.frame_id)

    return {
        "wrench": ("WrenchStamped", wrench),
        "robot_pose": ("PoseStamped", robot),
        "human_pose": ("PoseStamped", human),
        "handle_pose": (
            "PoseStamped",
            lambda msg: buffer.set_handle(msg.pose.position.x, msg.pose.position.y),
        ),
        "odom": ("Odometry", lambda msg: buffer.set_twist(*twist_of(msg.twist))),
        "arm_yaw": ("Float64", lambda msg: buffer.set_arm_yaw(msg.data)),
        "joy": ("Joy", lambda msg: buffer.set_buttons(tuple(b != 0 for b in msg.buttons))),
        "goal": ("PoseStamped", goal),
    }


def state_text(command: Command, info: CycleInfo, wrench_stamp: float) -> str:
    """The state message's JSON: the cycle's per-tick record, the roles and intentions, the
    fault and the events, and the stamp of the wrench the tick used (for latency; null when
    none came)."""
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
        "wrench_stamp": wrench_stamp if math.isfinite(wrench_stamp) else None,
    }
    return json.dumps(state)


def force_arrows(m: dict, stamp: Any, frame: str, info: CycleInfo) -> Any:
    """F_E, f_h and F_Des as arrows in the base frame (``ARROW_N_PER_M``), at waist height."""
    out = m["MarkerArray"]()
    Marker, Point = m["Marker"], m["Point"]
    colours = ((0.12, 0.47, 0.71), (0.89, 0.1, 0.11), (0.2, 0.63, 0.17))
    for k, (f, rgb) in enumerate(zip((info.f_env, info.f_h, info.f_des), colours, strict=True)):
        marker = _header(Marker(), stamp, frame)
        marker.ns = "cocarry_forces"
        marker.id = k
        marker.type = Marker.ARROW
        marker.action = Marker.ADD
        marker.scale.x, marker.scale.y, marker.scale.z = 0.03, 0.06, 0.08
        marker.color.r, marker.color.g, marker.color.b, marker.color.a = (*rgb, 1.0)
        tip = (float(f[0]) / ARROW_N_PER_M, float(f[1]) / ARROW_N_PER_M)
        marker.points = [
            Point(x=0.0, y=0.0, z=ARROW_HEIGHT_M),
            Point(x=tip[0], y=tip[1], z=ARROW_HEIGHT_M),
        ]
        out.markers.append(marker)
    return out
