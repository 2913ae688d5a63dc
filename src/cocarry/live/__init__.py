"""The live bridge: the same PIA cycle at a fixed rate against a robot (``cocarry live``).

:class:`LiveRunner` is free of any middleware: a :class:`Transport` feeds its
:class:`InputBuffer` and publishes what it decides. ``cocarry.live.ros1`` is the ROS 1
transport (rospy from Debian's packages), ``cocarry.live.rig`` the loop-back rig that
plays the simulator's world over the same topics, ``cocarry.live.ros2`` a small rclpy
transport (untested here).
"""

from cocarry.live.config import LiveConfig, load_live_config
from cocarry.live.runner import InputBuffer, LiveRunner, LoopStats, Transport

__all__ = ["InputBuffer", "LiveConfig", "LiveRunner", "LoopStats", "Transport", "load_live_config"]
