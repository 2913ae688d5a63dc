"""Input guards: the robot stops when its inputs are missing, stale or not finite."""

from __future__ import annotations

import math

from cocarry.types import Perception


def input_fault(
    perception: Perception,
    timeout_s: float,
    near: tuple[float, float, float, float] = (-math.inf, -math.inf, math.inf, math.inf),
) -> str:
    """Why this perception cannot be trusted, or ``""`` when it can.

    Non-finite values count as missing. A stamp older than ``timeout_s`` (or from the
    future by more than that) is stale; a missing stamp means "measured now". A robot,
    person or handle beyond ``near`` (the map's bounds and a margin) is
    :func:`off_map`.
    """
    p = perception
    t, w, r, h, twist, handle = p.t, p.wrench, p.robot, p.human, p.robot_twist, p.handle
    hx, hy = (0.0, 0.0) if handle is None else handle
    wrench_at, pose_at = p.wrench_stamp, p.pose_stamp
    # the usual tick at once: x * 0.0 is 0.0 for a finite x and NaN for any other, and
    # the time and the stamps are then finite too when they are within the timeout
    if (
        t * 0.0 + w.fx * 0.0 + w.fy * 0.0 + w.tz * 0.0 + r.x * 0.0 + r.y * 0.0
        + r.theta * 0.0 + h.x * 0.0 + h.y * 0.0 + h.theta * 0.0 + p.sensor_yaw * 0.0
        + twist.v * 0.0 + twist.omega * 0.0 + hx * 0.0 + hy * 0.0
    ) == 0.0 and (wrench_at is None or abs(t - wrench_at) <= timeout_s) and (
        pose_at is None or abs(t - pose_at) <= timeout_s
    ) and (
        near[0] <= r.x <= near[2] and near[1] <= r.y <= near[3] and near[0] <= h.x <= near[2]
        and near[1] <= h.y <= near[3]
        and (handle is None or (near[0] <= hx <= near[2] and near[1] <= hy <= near[3]))
    ):  # fmt: skip
        return ""
    return _why(perception, timeout_s) or off_map(perception, near)


def _why(perception: Perception, timeout_s: float) -> str:
    """:func:`input_fault` check by check, naming the first that fails."""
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


def off_map(perception: Perception, near: tuple[float, float, float, float]) -> str:
    """``"pose is outside the map"`` when the robot, the person or the handle is beyond
    ``near`` (the map's bounds and a margin): a bad reading, not a place to go."""
    x0, y0, x1, y1 = near
    r, h, handle = perception.robot, perception.human, perception.handle
    if (
        x0 <= r.x <= x1
        and y0 <= r.y <= y1
        and x0 <= h.x <= x1
        and y0 <= h.y <= y1
        and (handle is None or (x0 <= handle[0] <= x1 and y0 <= handle[1] <= y1))
    ):
        return ""
    return "pose is outside the map"
