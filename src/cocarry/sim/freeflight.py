"""Free flight: the world's substeps without pymunk, when nothing can touch anything.

Away from walls and obstacles pymunk does three things per substep for our bodies: it
moves each body by its velocity (positions first, with the velocity of the previous
substep), turns each by its angular velocity, and then updates the one dynamic body, the
bar, from the forces and torque applied to it (``v += f / m · h`` with the inverse mass,
``ω += τ / I · h``, no gravity, no damping). The spring-dampers of the wrist, the arm and
the person's hand are ours, computed from the bodies' transforms. This module does the
same arithmetic in the same order on plain floats, which is what the Python wrapper
around each pymunk call costs the most of: same inputs, same bits (tested against pymunk
in ``tests/sim/test_freeflight.py``). Contacts are pymunk's alone; the world hands back
to pymunk before anything can touch (:meth:`cocarry.sim.world.World.step`).

Pymunk's transform of a body with its centre of gravity at the origin is
``x_world = cos a · x + tx`` (and so on) with ``(tx, ty)`` the position, and the velocity
of a world point ``p`` is ``v + ω · perp(p - position)``; those are the formulas below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import pymunk


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


@dataclass(slots=True)
class Bodies:
    """The bodies' state in free flight (map frame, SI): what pymunk would hold."""

    robot_x: float
    robot_y: float
    robot_a: float
    bar_x: float
    bar_y: float
    bar_a: float
    bar_vx: float
    bar_vy: float
    bar_w: float
    human_x: float
    human_y: float

    @classmethod
    def read(cls, robot: pymunk.Body, bar: pymunk.Body, human: pymunk.Body) -> Bodies:
        (rx, ry), (bx, by), (vx, vy), (hx, hy) = (
            robot.position,
            bar.position,
            bar.velocity,
            human.position,
        )
        return cls(rx, ry, robot.angle, bx, by, bar.angle, vx, vy, bar.angular_velocity, hx, hy)

    def write(self, robot: pymunk.Body, bar: pymunk.Body, human: pymunk.Body) -> None:
        """Hand the state back to pymunk (forces and torques are zero between substeps)."""
        robot.position = (self.robot_x, self.robot_y)
        robot.angle = self.robot_a
        bar.position = (self.bar_x, self.bar_y)
        bar.angle = self.bar_a
        bar.velocity = (self.bar_vx, self.bar_vy)
        bar.angular_velocity = self.bar_w
        human.position = (self.human_x, self.human_y)


@dataclass(frozen=True, slots=True)
class Constants:
    """What stays the same over an episode's substeps (see :class:`SimParams`)."""

    h: float  # substep (s)
    substeps: int
    lag: float  # the wheel controller's first-order lag per substep
    step_yaw: float  # the arm's largest turn per substep (rad)
    grasp_x: float
    grasp_y: float
    half: float  # half the bar's length (m)
    k_grip: float
    c_grip: float
    k_arm: float
    c_arm: float
    m_inv: float  # pymunk's 1 / mass and 1 / moment of the bar
    i_inv: float
    reach: float
    k_hand: float
    c_hand: float
    max_force: float


def substeps(
    b: Bodies,
    k: Constants,
    drive: tuple[float, float, float, float, float, float],
    hand: tuple[float, float, float, float],
    walk: tuple[float, float],
    grip: bool,
    force: tuple[float, float] | None,
) -> tuple[float, float, float, tuple[float, float], float, tuple[float, float]]:
    """Advance ``b`` in place by ``k.substeps`` substeps.

    ``drive`` is ``(v, ω, v_cmd, ω_cmd, arm_yaw_cmd, target_yaw)``, ``hand`` is
    ``(hand_x, hand_y, hand_vx, hand_vy)`` (map frame), ``walk`` the person's body
    velocity. Returns ``(v, ω, arm_yaw_cmd, grip_force, arm_torque, human_force)`` of the
    last substep, as :meth:`cocarry.sim.world.World._step_pymunk` leaves them.
    """
    v, omega, v_cmd, omega_cmd, arm_cmd, target_yaw = drive
    hand_x, hand_y, hvx, hvy = hand
    wx, wy = walk
    h, lag, step_yaw, half = k.h, k.lag, k.step_yaw, k.half
    k_grip, c_grip, k_arm, c_arm = k.k_grip, k.c_grip, k.k_arm, k.c_arm
    k_h, c_h, reach_max, f_max = k.k_hand, k.c_hand, k.reach, k.max_force
    rx, ry, ra = b.robot_x, b.robot_y, b.robot_a
    px, py, pa, pvx, pvy, pw = b.bar_x, b.bar_y, b.bar_a, b.bar_vx, b.bar_vy, b.bar_w
    bx, by = b.human_x, b.human_y
    pc, ps = math.cos(pa), math.sin(pa)
    fgx = fgy = torque = fhx = fhy = 0.0
    for _ in range(k.substeps):
        v += (v_cmd - v) * lag
        omega += (omega_cmd - omega) * lag
        c, s = math.cos(ra), math.sin(ra)
        rvx, rvy = v * c, v * s  # the robot's velocity this substep
        arm_cmd += max(-step_yaw, min(step_yaw, _wrap(target_yaw - arm_cmd)))
        # the wrist: gripper point on the robot, the bar's near end, their velocities
        gx = rx + c * k.grasp_x - s * k.grasp_y
        gy = ry + s * k.grasp_x + c * k.grasp_y
        gvx, gvy = rvx + -(gy - ry) * omega, rvy + (gx - rx) * omega
        nx = pc * -half + -ps * 0.0 + px
        ny = ps * -half + pc * 0.0 + py
        nvx, nvy = pvx + -(ny - py) * pw, pvy + (nx - px) * pw
        fgx = k_grip * (gx - nx) + c_grip * (gvx - nvx)
        fgy = k_grip * (gy - ny) + c_grip * (gvy - nvy)
        fx, fy = 0.0 + fgx, 0.0 + fgy
        tau = 0.0 + ((nx - px) * fgy - (ny - py) * fgx)
        # the arm's impedance about the commanded grasp yaw
        yaw_rel = _wrap(pa - ra)
        torque = k_arm * _wrap(arm_cmd - yaw_rel) + c_arm * (omega - pw)
        tau = tau + torque
        # the person's arm on the far end
        ex = pc * half + -ps * 0.0 + px
        ey = ps * half + pc * 0.0 + py
        evx, evy = pvx + -(ey - py) * pw, pvy + (ex - px) * pw
        ax, ay = hand_x - bx, hand_y - by
        reach = math.hypot(ax, ay)
        if reach > reach_max:
            ax, ay = ax * reach_max / reach, ay * reach_max / reach
        fhx = k_h * (bx + ax - ex) + c_h * (hvx - evx)
        fhy = k_h * (by + ay - ey) + c_h * (hvy - evy)
        hand_x += hvx * h
        hand_y += hvy * h
        norm = math.hypot(fhx, fhy)
        if norm > f_max:
            fhx, fhy = fhx * f_max / norm, fhy * f_max / norm
        if not grip:
            fhx = fhy = 0.0
        elif force is not None:
            fhx, fhy = force
        fx, fy = fx + fhx, fy + fhy
        tau = tau + ((ex - px) * fhy - (ey - py) * fhx)
        # pymunk's step: positions with the old velocities, then the bar's velocities
        rx, ry = rx + (rvx + 0.0) * h, ry + (rvy + 0.0) * h
        ra = ra + (omega + 0.0) * h
        px, py = px + (pvx + 0.0) * h, py + (pvy + 0.0) * h
        pa = pa + (pw + 0.0) * h
        pc, ps = math.cos(pa), math.sin(pa)
        bx, by = bx + (wx + 0.0) * h, by + (wy + 0.0) * h
        pvx = pvx * 1.0 + (0.0 + fx * k.m_inv) * h
        pvy = pvy * 1.0 + (0.0 + fy * k.m_inv) * h
        pw = pw * 1.0 + tau * k.i_inv * h
    b.robot_x, b.robot_y, b.robot_a = rx, ry, ra
    b.bar_x, b.bar_y, b.bar_a, b.bar_vx, b.bar_vy, b.bar_w = px, py, pa, pvx, pvy, pw
    b.human_x, b.human_y = bx, by
    return v, omega, arm_cmd, (fgx, fgy), torque, (fhx, fhy)
