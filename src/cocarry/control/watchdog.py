"""Input guards: the robot stops when its inputs are missing, stale or not finite."""

from __future__ import annotations

import math

from cocarry.types import Perception


def input_fault(perception: Perception, timeout_s: float) -> str:
    """Why this perception cannot be trusted, or ``""`` when it can.

    Non-finite values count as missing. A stamp older than ``timeout_s`` (or from the
    future by more than that) is stale; a missing stamp means "measured now".
    """
    t = perception.t
    if not math.isfinite(t):
        return "time stamp is not finite"
    if not perception.wrench.is_finite():
        return "wrist wrench is not finite"
    if not (perception.robot.is_finite() and perception.human.is_finite()):
        return "pose is not finite"
    if not (
        math.isfinite(perception.sensor_yaw)
        and math.isfinite(perception.robot_twist.v)
        and math.isfinite(perception.robot_twist.omega)
    ):
        return "odometry or grasp angle is not finite"
    handle = perception.handle
    if handle is not None and not (math.isfinite(handle[0]) and math.isfinite(handle[1])):
        return "handle position is not finite"
    stamp = perception.wrench_stamp
    if stamp is not None and not (math.isfinite(stamp) and abs(t - stamp) <= timeout_s):
        return "wrench is stale"
    stamp = perception.pose_stamp
    if stamp is not None and not (math.isfinite(stamp) and abs(t - stamp) <= timeout_s):
        return "pose is stale"
    return ""
