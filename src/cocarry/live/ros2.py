"""A ROS 2 transport (rclpy) for the same runner, topics and message types.

**Untested here**: rclpy cannot be installed on the machines this project is built on,
so this module is kept small and mirrors :class:`cocarry.live.ros1.Ros1Transport`
line for line; treat it as a starting point and test it on your robot. Use it with::

    import rclpy
    from cocarry.live import LiveRunner, load_live_config
    from cocarry.live.ros2 import Ros2Transport

    rclpy.init()
    config = load_live_config(path)
    runner = LiveRunner(loaded, Ros2Transport(config.topics, config.frames), config.rate_hz)
    runner.run()
"""

from __future__ import annotations

import json
import math
import threading
from typing import Any

from cocarry.live.config import LiveTopics
from cocarry.live.runner import InputBuffer
from cocarry.types import Command, Formation


def _yaw(q: Any) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def _sec(stamp: Any) -> float:
    return stamp.sec + stamp.nanosec * 1e-9


class Ros2Transport:
    """Subscribes to the inputs and publishes the outputs of the runner over ROS 2."""

    def __init__(self, topics: LiveTopics, frames: Any, node_name: str = "cocarry_bridge") -> None:
        import rclpy
        from geometry_msgs.msg import PoseStamped, Twist, WrenchStamped
        from nav_msgs.msg import Odometry
        from rclpy.executors import SingleThreadedExecutor
        from sensor_msgs.msg import Joy
        from std_msgs.msg import Float64, String

        self.rclpy = rclpy
        self.msgs = {"Twist": Twist, "String": String}
        self._types = (WrenchStamped, PoseStamped, Odometry, Float64, Joy)
        self.topics = topics
        self.frames = frames
        self.node = rclpy.create_node(node_name)
        self._cmd = self.node.create_publisher(Twist, topics.cmd_vel, 10)
        self._formation = self.node.create_publisher(String, topics.formation, 10)
        self._state = self.node.create_publisher(String, topics.state, 10)
        self._last_formation: Formation | None = None
        self._executor = SingleThreadedExecutor()
        self._executor.add_node(self.node)
        self._spin: threading.Thread | None = None

    def start(self, buffer: InputBuffer) -> None:
        WrenchStamped, PoseStamped, Odometry, Float64, Joy = self._types
        n, t = self.node, self.topics

        def wrench(m):
            buffer.set_wrench(
                _sec(m.header.stamp), m.wrench.force.x, m.wrench.force.y, m.wrench.torque.z
            )

        def robot(m):
            p = m.pose
            buffer.set_robot_pose(
                _sec(m.header.stamp), p.position.x, p.position.y, _yaw(p.orientation)
            )

        n.create_subscription(WrenchStamped, t.wrench, wrench, 10)
        n.create_subscription(PoseStamped, t.robot_pose, robot, 10)
        n.create_subscription(
            Odometry,
            t.odom,
            lambda m: buffer.set_twist(m.twist.twist.linear.x, m.twist.twist.angular.z),
            10,
        )
        n.create_subscription(
            PoseStamped,
            t.human_pose,
            lambda m: buffer.set_human_pose(
                _sec(m.header.stamp), m.pose.position.x, m.pose.position.y
            ),
            10,
        )
        n.create_subscription(
            PoseStamped,
            t.handle_pose,
            lambda m: buffer.set_handle(m.pose.position.x, m.pose.position.y),
            10,
        )
        n.create_subscription(Float64, t.arm_yaw, lambda m: buffer.set_arm_yaw(m.data), 10)
        n.create_subscription(
            Joy, t.joy, lambda m: buffer.set_buttons(tuple(b != 0 for b in m.buttons)), 10
        )
        self._spin = threading.Thread(target=self._executor.spin, daemon=True)
        self._spin.start()

    def now(self) -> float:
        return self.node.get_clock().now().nanoseconds * 1e-9

    def ok(self) -> bool:
        return self.rclpy.ok()

    def publish_command(self, command: Command) -> None:
        msg = self.msgs["Twist"]()
        msg.linear.x, msg.angular.z = float(command.v), float(command.omega)
        self._cmd.publish(msg)
        if command.formation is not self._last_formation:
            self._formation.publish(self.msgs["String"](data=command.formation.value))
            self._last_formation = command.formation

    def publish_state(self, command: Command, info) -> None:
        data = {"row": info.row(), "events": [e.text for e in info.events], "fault": info.fault}
        self._state.publish(self.msgs["String"](data=json.dumps(data)))

    def close(self) -> None:
        self._executor.shutdown()
        self.node.destroy_node()
