"""The live bridge: the same PIA cycle at a fixed rate against a robot (``cocarry live``).

:class:`LiveRunner` is free of any middleware: a :class:`Transport` feeds its
:class:`InputBuffer` and publishes what it decides. ``cocarry.live.ros2`` is the ROS 2
transport (rclpy and Fast DDS from the ``ros2`` extra's wheels), ``cocarry.live.ros1`` the
ROS 1 one (rospy from Debian's packages); ``cocarry.live.messages`` fills the messages of
both; ``cocarry.live.rig`` is the loop-back rig that plays the simulator's world over the
same topics, through either.
"""

from cocarry.live.config import LiveConfig, load_live_config
from cocarry.live.runner import InputBuffer, LiveRunner, LoopStats, Transport

__all__ = ["InputBuffer", "LiveConfig", "LiveRunner", "LoopStats", "Transport", "load_live_config"]
