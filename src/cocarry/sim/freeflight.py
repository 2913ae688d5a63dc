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
world's state it leaves (:func:`free_tick`), through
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

from cocarry import jit
from cocarry.jit import as_tuple
from cocarry.params import PairGeometry
from cocarry.sim import distance
from cocarry.sim.arm import ArmNumbers, ArmParams, arm_torque, hand_force, wrist_force
from cocarry.sim.params import SimParams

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


def flight_constants(
    params: SimParams, g: PairGeometry, arm: ArmParams, bar_mass: float, bar_moment: float
) -> FlightConstants:
    """The free flight's constants (and the pymunk step's spring-dampers'), as floats;
    ``bar_mass`` and ``bar_moment`` are pymunk's."""
    h = params.dt / params.substeps
    inertia_end = params.bar_mass_kg * g.bar_length_m**2 / 3  # about the gripper
    k_grip, k_arm = params.grip_stiffness_N_per_m, params.arm_stiffness_Nm_per_rad
    numbers = ArmNumbers(
        k_grip=float(k_grip),
        c_grip=float(2 * params.grip_damping_ratio * math.sqrt(k_grip * params.bar_mass_kg)),
        k_arm=float(k_arm),
        c_arm=float(2 * params.arm_damping_ratio * math.sqrt(k_arm * inertia_end)),
        reach=float(arm.reach_m),
        k_hand=float(arm.stiffness_N_per_m),
        c_hand=float(arm.damping_N_s_per_m),
        max_force=float(arm.max_force_N),
    )
    return FlightConstants(
        *(float(v) for v in (h, min(1.0, h / params.wheel_lag_s), params.arm_turn_rate_radps * h,
          g.grasp_x_m, g.grasp_y_m, g.bar_length_m / 2, 1.0 / bar_mass, 1.0 / bar_moment)),
        numbers,
    )  # fmt: skip


class ClearanceFrame(NamedTuple):
    """The clearance grid's corner and cell, and the bodies' radii (m)."""

    x0: float
    y0: float
    cell: float
    robot_radius: float
    human_radius: float
    bar_radius: float


class FlightView(NamedTuple):
    """What the world's state takes of a free tick beyond free flight's own state."""

    heading: float  # the person's (rad)
    near: XY  # the bar's near end, in the gripper
    far: XY  # its far end, in the person's hand
    far_velocity: XY
    wrench: tuple[float, float, float]  # on the robot, sensor frame (fx, fy, τ)
    arm_yaw: float  # the bar's yaw to the base (rad)
    clearance: float  # the grid's, of robot, person and bar (m)
    t: float  # the clock, moved on by each substep


def body_clearance(clearance, frame: ClearanceFrame, robot: XY, person: XY, near: XY, far: XY):
    """The grid's clearance (m) of the robot, the person and five points along the bar
    from its ``near`` end to its ``far`` end, less each one's radius: the smallest. A
    point's cell is clipped to the grid, as :meth:`OccupancyGrid.cell_of` does. Plain
    numbers, compiled with the extra ``fast``."""
    x0, y0, res = frame.x0, frame.y0, frame.cell
    rows, cols = clearance.shape
    best = math.inf
    for k in range(7):
        if k == 0:
            x, y, r = robot[0], robot[1], frame.robot_radius
        elif k == 1:
            x, y, r = person[0], person[1], frame.human_radius
        elif k == 2:
            x, y, r = near[0], near[1], frame.bar_radius
        else:
            f = (k - 2) / 4
            x, y = near[0] + f * (far[0] - near[0]), near[1] + f * (far[1] - near[1])
            r = frame.bar_radius
        col = min(max(math.floor((x - x0) / res), 0), cols - 1)
        row = min(max(math.floor((y - y0) / res), 0), rows - 1)
        d = float(clearance[row, col]) - r
        if d < best:
            best = d
    return best


def free_tick(
    st: FlightState,
    k: FlightConstants,
    u: FlightInputs,
    n: int,
    grip: bool,
    has_force: bool,
    clearance,
    frame: ClearanceFrame,
    t: float,
):
    """``n`` substeps of free flight from ``st`` (:func:`~cocarry.sim.freeflight.flight`),
    then what the world's state takes of it (:class:`FlightView`), with the clock ``t``
    moved on by each substep in turn: the arithmetic of :meth:`World._make_state`, in its
    order, on free flight's bodies. Returns ``(state, view)`` as plain tuples (see
    :func:`cocarry.jit.as_tuple`). Plain numbers, compiled with the extra ``fast``.
    """
    st = flight(st, k, u, n, grip, has_force)
    half = k.half
    th, px, py, bar_angle = st.robot_angle, st.bar_x, st.bar_y, st.bar_angle
    pvx, pvy, pw = st.bar_vx, st.bar_vy, st.bar_omega
    c, s = math.cos(bar_angle), math.sin(bar_angle)
    hx, hy = c * half + -s * 0.0 + px, s * half + c * 0.0 + py
    nx, ny = c * -half + -s * 0.0 + px, s * -half + c * 0.0 + py
    evx, evy = pvx + -(hy - py) * pw, pvy + (hx - px) * pw
    wx, wy = u.walk  # the person walks at their walking velocity
    heading = math.atan2(wy, wx) if math.hypot(wx, wy) > 0.05 else th
    # the bar pushes the robot with minus the force the wrist applies to it
    fx, fy = -st.grip_fx, -st.grip_fy
    wrench = (c * fx + s * fy, -s * fx + c * fy, -st.arm_torque)
    arm_yaw = (bar_angle - th + math.pi) % (2 * math.pi) - math.pi
    robot, person = (st.robot_x, st.robot_y), (st.person_x, st.person_y)
    near = body_clearance(clearance, frame, robot, person, (nx, ny), (hx, hy))
    for _ in range(n):
        t += k.h
    view = FlightView(heading, (nx, ny), (hx, hy), (evx, evy), wrench, arm_yaw, near, t)
    return as_tuple((st, view))


def free_tick_row(
    st: FlightState,
    constants,
    u: FlightInputs,
    n: int,
    grip: bool,
    has_force: bool,
    clearance,
    frame: ClearanceFrame,
    t: float,
):
    """:func:`free_tick` with its constants as a one-row record
    (:func:`cocarry.jit.one_row`), as compiled code takes them (cheaper to cross)."""
    return free_tick(st, constants[0], u, n, grip, has_force, clearance, frame, t)


_twins: list = []


def compiled_twins():
    """The compiled :func:`free_tick`, :func:`body_clearance` and
    :func:`~cocarry.sim.distance.exact_clearance`, or None (no numba, or compiled code
    off)."""
    if not jit.ENABLED:
        return None
    if not _twins:
        _twins.append(jit.compile_family([free_tick_row, body_clearance, distance.exact_clearance]))
    return _twins[0]
