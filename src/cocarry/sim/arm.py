"""The wrist, the arm and the person's hand: the spring-dampers that join the bodies to
the bar, written once for the pymunk step and for free flight (:mod:`cocarry.sim.freeflight`).

Plain numbers in, plain numbers out, in one order of operations, so that pymunk's step
and the compiled free flight apply the same forces to the last bit. Map frame, SI.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

XY = tuple[float, float]


@dataclass(frozen=True)
class ArmParams:
    """A person's arm: stiffness (N/m), damping (N·s/m), and the force it can give (N)."""

    stiffness_N_per_m: float = 400.0
    damping_N_s_per_m: float = 40.0
    max_force_N: float = 60.0
    reach_m: float = 0.8


class ArmNumbers(NamedTuple):
    """The spring-dampers' constants."""

    k_grip: float  # the wrist's stiffness (N/m) and damping (N·s/m)
    c_grip: float
    k_arm: float  # the arm's rotational stiffness (N·m/rad) and damping (N·m·s/rad)
    c_arm: float
    reach: float  # how far the person's hand reaches from their body (m)
    k_hand: float  # the person's arm: stiffness (N/m), damping (N·s/m), strength (N)
    c_hand: float
    max_force: float


def wrap(angle: float) -> float:
    """``angle`` into [-π, π)."""
    return (angle + math.pi) % (2 * math.pi) - math.pi


def wrist_force(k: ArmNumbers, grasp: XY, grasp_v: XY, near: XY, near_v: XY) -> XY:
    """The wrist's force on the bar's near end: a stiff spring-damper from the gripper
    (at ``grasp``, moving at ``grasp_v``) to the bar's end (``near``, ``near_v``)."""
    return (
        k.k_grip * (grasp[0] - near[0]) + k.c_grip * (grasp_v[0] - near_v[0]),
        k.k_grip * (grasp[1] - near[1]) + k.c_grip * (grasp_v[1] - near_v[1]),
    )


def arm_torque(
    k: ArmNumbers, arm_cmd: float, bar_angle: float, robot_angle: float, omega: float, bar_w: float
) -> float:
    """The arm's impedance about the commanded grasp yaw ``arm_cmd`` (rad, to the base):
    the torque on the bar for its angle and angular velocity against the robot's."""
    yaw_rel = wrap(bar_angle - robot_angle)
    return k.k_arm * wrap(arm_cmd - yaw_rel) + k.c_arm * (omega - bar_w)


def hand_force(k: ArmNumbers, hand: XY, body: XY, far: XY, far_v: XY, hand_v: XY) -> XY:
    """The person's arm on the bar's far end (``far``, moving at ``far_v``): a
    spring-damper to their hand, held within the arm's reach of their body, the force
    saturated at their strength."""
    ax, ay = hand[0] - body[0], hand[1] - body[1]
    reach = math.hypot(ax, ay)
    if reach > k.reach:
        ax, ay = ax * k.reach / reach, ay * k.reach / reach
    fx = k.k_hand * (body[0] + ax - far[0]) + k.c_hand * (hand_v[0] - far_v[0])
    fy = k.k_hand * (body[1] + ay - far[1]) + k.c_hand * (hand_v[1] - far_v[1])
    norm = math.hypot(fx, fy)
    if norm > k.max_force:
        fx, fy = fx * k.max_force / norm, fy * k.max_force / norm
    return fx, fy
