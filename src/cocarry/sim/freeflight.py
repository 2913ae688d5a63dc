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

With the extra ``fast`` the same source runs compiled by numba, together with the
world's state it leaves (:func:`cocarry.sim.world.free_tick`: about 3 µs for a tick's
five substeps and the state, against 36 µs for the substeps as plain Python), through
:func:`cocarry.jit.compile_family`: IEEE arithmetic, ``%`` with Python's sign rule, the C
library's ``cos``/``sin``/``atan2`` (which CPython's ``math`` calls too) and CPython's own
``hypot``, so the same bits either way.

Pymunk's transform of a body with its centre of gravity at the origin is
``x_world = cos a · x + tx`` (and so on) with ``(tx, ty)`` the position, and the velocity
of a world point ``p`` is ``v + ω · perp(p - position)``; those are the formulas below.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pymunk

# Layout of the kernel's arrays. state: robot x, y, angle; bar x, y, angle, vx, vy, ω;
# person x, y; v, ω, arm yaw command; then what the last substep applied: grip force x, y,
# arm torque, person's force x, y. inputs: v_cmd, ω_cmd, target grasp yaw, hand x, y,
# hand vx, vy, walk vx, vy, fault force x, y.


def read(
    robot: pymunk.Body, bar: pymunk.Body, human: pymunk.Body, drive: tuple[float, float, float]
) -> list[float]:
    """The kernel's state (the layout above) from pymunk's bodies and ``drive``, the
    world's ``(v, ω, arm yaw command)``; what the last substep applied starts at zero."""
    (rx, ry), (bx, by), (vx, vy), (hx, hy) = (
        robot.position,
        bar.position,
        bar.velocity,
        human.position,
    )
    v, omega, arm_cmd = drive
    return [
        rx, ry, robot.angle, bx, by, bar.angle, vx, vy, bar.angular_velocity, hx, hy,
        v, omega, arm_cmd, 0.0, 0.0, 0.0, 0.0, 0.0,
    ]  # fmt: skip


def write(st: Sequence[float], robot: pymunk.Body, bar: pymunk.Body, human: pymunk.Body) -> None:
    """Hand the kernel's state back to pymunk (forces and torques are zero between
    substeps)."""
    robot.position = (float(st[0]), float(st[1]))
    robot.angle = float(st[2])
    bar.position = (float(st[3]), float(st[4]))
    bar.angle = float(st[5])
    bar.velocity = (float(st[6]), float(st[7]))
    bar.angular_velocity = float(st[8])
    human.position = (float(st[9]), float(st[10]))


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

    def array(self) -> np.ndarray:
        """The constants in the kernel's order (after ``substeps``)."""
        return np.array(
            [
                self.h, self.lag, self.step_yaw, self.grasp_x, self.grasp_y, self.half,
                self.k_grip, self.c_grip, self.k_arm, self.c_arm, self.m_inv, self.i_inv,
                self.reach, self.k_hand, self.c_hand, self.max_force,
            ]
        )  # fmt: skip


def flight(st, kc, u, n, grip, has_force):  # pragma: no cover - also compiled
    """``n`` substeps on ``st`` in place (layout ``_STATE``; ``kc`` the constants, ``u``
    the inputs, layout ``_INPUT``)."""
    h, lag, step_yaw, grasp_x, grasp_y, half = kc[0], kc[1], kc[2], kc[3], kc[4], kc[5]
    k_grip, c_grip, k_arm, c_arm, m_inv, i_inv = kc[6], kc[7], kc[8], kc[9], kc[10], kc[11]
    reach_max, k_h, c_h, f_max = kc[12], kc[13], kc[14], kc[15]
    rx, ry, ra, px, py, pa, pvx, pvy, pw = (
        st[0],
        st[1],
        st[2],
        st[3],
        st[4],
        st[5],
        st[6],
        st[7],
        st[8],
    )
    bx, by, v, omega, arm_cmd = st[9], st[10], st[11], st[12], st[13]
    v_cmd, omega_cmd, target_yaw, hand_x, hand_y = u[0], u[1], u[2], u[3], u[4]
    hvx, hvy, wx, wy = u[5], u[6], u[7], u[8]
    fgx = fgy = torque = fhx = fhy = 0.0
    pc, ps = math.cos(pa), math.sin(pa)
    two_pi = 2 * math.pi
    for _ in range(n):
        v += (v_cmd - v) * lag
        omega += (omega_cmd - omega) * lag
        c, s = math.cos(ra), math.sin(ra)
        rvx, rvy = v * c, v * s  # the robot's velocity this substep
        turn = (target_yaw - arm_cmd + math.pi) % two_pi - math.pi
        arm_cmd += max(-step_yaw, min(step_yaw, turn))
        # the wrist: gripper point on the robot, the bar's near end, their velocities
        gx = rx + c * grasp_x - s * grasp_y
        gy = ry + s * grasp_x + c * grasp_y
        gvx, gvy = rvx + -(gy - ry) * omega, rvy + (gx - rx) * omega
        nx = pc * -half + -ps * 0.0 + px
        ny = ps * -half + pc * 0.0 + py
        nvx, nvy = pvx + -(ny - py) * pw, pvy + (nx - px) * pw
        fgx = k_grip * (gx - nx) + c_grip * (gvx - nvx)
        fgy = k_grip * (gy - ny) + c_grip * (gvy - nvy)
        fx, fy = 0.0 + fgx, 0.0 + fgy
        tau = 0.0 + ((nx - px) * fgy - (ny - py) * fgx)
        # the arm's impedance about the commanded grasp yaw
        yaw_rel = (pa - ra + math.pi) % two_pi - math.pi
        torque = k_arm * ((arm_cmd - yaw_rel + math.pi) % two_pi - math.pi) + c_arm * (omega - pw)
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
        elif has_force:
            fhx, fhy = u[9], u[10]
        fx, fy = fx + fhx, fy + fhy
        tau = tau + ((ex - px) * fhy - (ey - py) * fhx)
        # pymunk's step: positions with the old velocities, then the bar's velocities
        rx, ry = rx + (rvx + 0.0) * h, ry + (rvy + 0.0) * h
        ra = ra + (omega + 0.0) * h
        px, py = px + (pvx + 0.0) * h, py + (pvy + 0.0) * h
        pa = pa + (pw + 0.0) * h
        pc, ps = math.cos(pa), math.sin(pa)
        bx, by = bx + (wx + 0.0) * h, by + (wy + 0.0) * h
        pvx = pvx * 1.0 + (0.0 + fx * m_inv) * h
        pvy = pvy * 1.0 + (0.0 + fy * m_inv) * h
        pw = pw * 1.0 + tau * i_inv * h
    st[0], st[1], st[2], st[3], st[4], st[5], st[6], st[7], st[8] = (
        rx,
        ry,
        ra,
        px,
        py,
        pa,
        pvx,
        pvy,
        pw,
    )
    st[9], st[10], st[11], st[12], st[13] = bx, by, v, omega, arm_cmd
    st[14], st[15], st[16], st[17], st[18] = fgx, fgy, torque, fhx, fhy
