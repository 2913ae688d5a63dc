"""Free flight: the world's substeps without pymunk, when nothing can touch anything.

Away from walls and obstacles pymunk does three things per substep for our bodies: it
moves each body by its velocity (positions first, with the velocity of the previous
substep), turns each by its angular velocity, and then updates the one dynamic body, the
bar, from the forces and torque applied to it (``v += f / m · h`` with the inverse mass,
``ω += τ / I · h``, no gravity, no damping). The spring-dampers of the wrist, the arm and
the person's hand are ours (:mod:`cocarry.sim.arm`, the same functions the pymunk step
calls), computed from the bodies' transforms. This module does the same arithmetic in the
same order on plain floats, which is what the Python wrapper around each pymunk call
costs the most of: same inputs, same bits (tested against pymunk in
``tests/sim/test_freeflight.py``). Contacts are pymunk's alone; the world hands back to
pymunk before anything can touch (:meth:`cocarry.sim.world.World.step`).

With the extra ``fast`` the same source runs compiled by numba, together with the
world's state it leaves (:func:`cocarry.sim.world.free_tick`), through
:func:`cocarry.jit.compile_family`: IEEE arithmetic, ``%`` with Python's sign rule, the C
library's ``cos``/``sin``/``atan2`` (which CPython's ``math`` calls too) and CPython's own
``hypot``, so the same bits either way.

Pymunk's transform of a body with its centre of gravity at the origin is
``x_world = cos a · x + tx`` (and so on) with ``(tx, ty)`` the position, and the velocity
of a world point ``p`` is ``v + ω · perp(p - position)``; those are the formulas below.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import pymunk

from cocarry.sim.arm import ArmNumbers, arm_torque, hand_force, wrist_force

XY = tuple[float, float]


class FlightState(NamedTuple):
    """The bodies between substeps, and what the last substep applied (map frame, SI)."""

    robot_x: float
    robot_y: float
    robot_angle: float
    bar_x: float  # the bar's centre
    bar_y: float
    bar_angle: float
    bar_vx: float
    bar_vy: float
    bar_omega: float
    person_x: float
    person_y: float
    v: float  # the base's twist, after its wheel controller's lag
    omega: float
    arm_cmd: float  # the arm's commanded grasp yaw (rad, to the base)
    grip_fx: float  # the wrist's force on the bar
    grip_fy: float
    arm_torque: float
    person_fx: float  # the person's arm's force on the bar
    person_fy: float


class FlightConstants(NamedTuple):
    """What stays the same over an episode's substeps (see :class:`SimParams`)."""

    h: float  # substep (s)
    lag: float  # the wheel controller's first-order lag per substep
    step_yaw: float  # the arm's largest turn per substep (rad)
    grasp_x: float  # the gripper, robot frame (m)
    grasp_y: float
    half: float  # half the bar's length (m)
    m_inv: float  # pymunk's 1 / mass and 1 / moment of the bar
    i_inv: float
    arm: ArmNumbers


class FlightInputs(NamedTuple):
    """One tick's commands: the base's twist and the arm's target yaw, the person's hand
    (and its velocity) and walk, and a force applied as is (a fault)."""

    v_cmd: float
    omega_cmd: float
    target_yaw: float
    hand: XY
    hand_velocity: XY
    walk: XY
    force: XY


def read(
    robot: pymunk.Body, bar: pymunk.Body, human: pymunk.Body, drive: tuple[float, float, float]
) -> FlightState:
    """Free flight's state from pymunk's bodies and ``drive``, the world's ``(v, ω, arm
    yaw command)``; what the last substep applied starts at zero."""
    (rx, ry), (bx, by), (vx, vy), (hx, hy) = (
        robot.position,
        bar.position,
        bar.velocity,
        human.position,
    )
    v, omega, arm_cmd = drive
    return FlightState(
        rx, ry, robot.angle, bx, by, bar.angle, vx, vy, bar.angular_velocity, hx, hy,
        v, omega, arm_cmd, 0.0, 0.0, 0.0, 0.0, 0.0,
    )  # fmt: skip


def write(st: FlightState, robot: pymunk.Body, bar: pymunk.Body, human: pymunk.Body) -> None:
    """Hand free flight's state back to pymunk (forces and torques are zero between
    substeps)."""
    robot.position = (float(st.robot_x), float(st.robot_y))
    robot.angle = float(st.robot_angle)
    bar.position = (float(st.bar_x), float(st.bar_y))
    bar.angle = float(st.bar_angle)
    bar.velocity = (float(st.bar_vx), float(st.bar_vy))
    bar.angular_velocity = float(st.bar_omega)
    human.position = (float(st.person_x), float(st.person_y))


def flight(
    st: FlightState, k: FlightConstants, u: FlightInputs, n: int, grip: bool, has_force: bool
) -> FlightState:  # pragma: no cover - also compiled
    """``n`` substeps from ``st``; ``grip``: the person holds the bar; ``has_force``: the
    inputs' force is applied as is instead of their arm's."""
    h, lag, step_yaw, half, arm = k.h, k.lag, k.step_yaw, k.half, k.arm
    rx, ry, ra = st.robot_x, st.robot_y, st.robot_angle
    px, py, pa, pvx, pvy, pw = st.bar_x, st.bar_y, st.bar_angle, st.bar_vx, st.bar_vy, st.bar_omega
    bx, by, v, omega, arm_cmd = st.person_x, st.person_y, st.v, st.omega, st.arm_cmd
    hand_x, hand_y = u.hand
    hand_v, walk = u.hand_velocity, u.walk
    fgx = fgy = torque = fhx = fhy = 0.0
    pc, ps = math.cos(pa), math.sin(pa)
    two_pi = 2 * math.pi
    for _ in range(n):
        v += (u.v_cmd - v) * lag
        omega += (u.omega_cmd - omega) * lag
        c, s = math.cos(ra), math.sin(ra)
        rvx, rvy = v * c, v * s  # the robot's velocity this substep
        turn = (u.target_yaw - arm_cmd + math.pi) % two_pi - math.pi
        arm_cmd += max(-step_yaw, min(step_yaw, turn))
        # the wrist: gripper point on the robot, the bar's near end, their velocities
        gx = rx + c * k.grasp_x - s * k.grasp_y
        gy = ry + s * k.grasp_x + c * k.grasp_y
        gvx, gvy = rvx + -(gy - ry) * omega, rvy + (gx - rx) * omega
        nx = pc * -half + -ps * 0.0 + px
        ny = ps * -half + pc * 0.0 + py
        nvx, nvy = pvx + -(ny - py) * pw, pvy + (nx - px) * pw
        fgx, fgy = wrist_force(arm, (gx, gy), (gvx, gvy), (nx, ny), (nvx, nvy))
        fx, fy = 0.0 + fgx, 0.0 + fgy
        tau = 0.0 + ((nx - px) * fgy - (ny - py) * fgx)
        torque = arm_torque(arm, arm_cmd, pa, ra, omega, pw)
        tau = tau + torque
        # the person's arm on the far end
        ex = pc * half + -ps * 0.0 + px
        ey = ps * half + pc * 0.0 + py
        evx, evy = pvx + -(ey - py) * pw, pvy + (ex - px) * pw
        fhx, fhy = hand_force(arm, (hand_x, hand_y), (bx, by), (ex, ey), (evx, evy), hand_v)
        hand_x += hand_v[0] * h
        hand_y += hand_v[1] * h
        if not grip:
            fhx = fhy = 0.0
        elif has_force:
            fhx, fhy = u.force
        fx, fy = fx + fhx, fy + fhy
        tau = tau + ((ex - px) * fhy - (ey - py) * fhx)
        # pymunk's step: positions with the old velocities, then the bar's velocities
        rx, ry = rx + (rvx + 0.0) * h, ry + (rvy + 0.0) * h
        ra = ra + (omega + 0.0) * h
        px, py = px + (pvx + 0.0) * h, py + (pvy + 0.0) * h
        pa = pa + (pw + 0.0) * h
        pc, ps = math.cos(pa), math.sin(pa)
        bx, by = bx + (walk[0] + 0.0) * h, by + (walk[1] + 0.0) * h
        pvx = pvx * 1.0 + (0.0 + fx * k.m_inv) * h
        pvy = pvy * 1.0 + (0.0 + fy * k.m_inv) * h
        pw = pw * 1.0 + tau * k.i_inv * h
    return FlightState(
        rx, ry, ra, px, py, pa, pvx, pvy, pw, bx, by, v, omega, arm_cmd,
        fgx, fgy, torque, fhx, fhy,
    )  # fmt: skip
