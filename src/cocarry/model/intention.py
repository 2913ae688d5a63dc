"""The human's implicit intention, eqs 8-11 of the paper.

Frames: the wrist sensor reports the force the bar exerts on the robot in the sensor
frame, whose yaw relative to the robot base is the arm's grasp yaw. The object frame C has
its origin at the bar's midpoint and the robot base's axes (x forward, y left), so that its
x and y components map directly onto the base's linear and angular velocity.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from cocarry.errors import InvalidInputError


def rotate_xy(x: float, y: float, angle: float) -> tuple[float, float]:
    """Rotate a vector by ``angle`` (rad, CCW)."""
    c, s = math.cos(angle), math.sin(angle)
    return c * x - s * y, s * x + c * y


def point_acceleration_xy(
    v: float, omega: float, dv_dt: float, domega_dt: float, px: float, py: float
) -> tuple[float, float]:
    """Acceleration (m/s², base frame) of a point fixed at ``(px, py)`` on a unicycle base.

    The base origin accelerates by ``(dv/dt, v·omega)``; the point adds the tangential
    ``alpha × p`` and centripetal ``-omega²·p`` terms.
    """
    w2 = omega * omega
    return (
        dv_dt - domega_dt * py - w2 * px,
        v * omega + domega_dt * px - w2 * py,
    )


def human_force_at_sensor_xy(
    sensor_fx: float, sensor_fy: float, bar_mass_kg: float, accel_x: float, accel_y: float
) -> tuple[float, float]:
    """Eqs 8-9: the human's force at the sensor, with the bar's inertia discounted.

    The sensor feels ``f_sen = f_human - m·a`` (eq 8: Newton on the bar, the robot's share
    being what accelerates the bar with it), so ``f_h,sen = f_sen + m·a``; ``(accel_x,
    accel_y)`` is the bar's acceleration in the sensor frame, known from the robot's own
    motion.
    """
    return sensor_fx + bar_mass_kg * accel_x, sensor_fy + bar_mass_kg * accel_y


def sensor_to_object_xy(fx: float, fy: float, sensor_yaw: float) -> tuple[float, float]:
    """Eq 10's ``R_sen,C``: a sensor-frame vector in the object frame C."""
    return rotate_xy(fx, fy, sensor_yaw)


def saturate_xy(x: float, y: float, limit: float) -> tuple[float, float]:
    """Scale ``(x, y)`` down to magnitude ``limit`` if it is longer."""
    norm = math.hypot(x, y)
    if norm <= limit or norm == 0.0:
        return x, y
    k = limit / norm
    return x * k, y * k


def implicit_intention_xy(hx: float, hy: float, gx: float, gy: float) -> float:
    """Eq 11 on floats: ``i_im = k·cos(phi)``, with ``k = 0`` when the force opposes the goal."""
    nh = math.hypot(hx, hy)
    ng = math.hypot(gx, gy)
    if nh == 0.0 or ng == 0.0:
        return 0.0
    cos_phi = (hx / nh) * (gx / ng) + (hy / nh) * (gy / ng)  # no underflow of nh·ng
    return min(cos_phi, 1.0) if cos_phi > 0.0 else 0.0


def cos_angle_xy(hx: float, hy: float, gx: float, gy: float) -> float:
    """Cosine of the angle between two vectors; 0 when either is zero."""
    nh = math.hypot(hx, hy)
    ng = math.hypot(gx, gy)
    if nh == 0.0 or ng == 0.0:
        return 0.0
    return max(-1.0, min(1.0, (hx / nh) * (gx / ng) + (hy / nh) * (gy / ng)))


def implicit_intention(f_h: ArrayLike, f_goal: ArrayLike) -> float:
    """Implicit intention coefficient ``i_im``, eq 11, in [0, 1].

    ``i_im = k·cos(phi)`` where ``phi`` is the angle between the human's force ``f_h`` and
    the goal force ``f_goal`` (eq 4) in the same frame. ``k = 1`` when the force favours the
    task (``cos(phi) > 0``) and ``k = 0`` when it goes against it. Returns 0 when either
    vector is zero.
    """
    h = np.asarray(f_h, dtype=float)
    g = np.asarray(f_goal, dtype=float)
    for name, vec in (("f_h", h), ("f_goal", g)):
        if vec.shape != (2,):
            raise InvalidInputError(f"{name} must have shape (2,), got {vec.shape}")
        if not np.all(np.isfinite(vec)):
            raise InvalidInputError(f"{name} holds a NaN or infinite value")
    return implicit_intention_xy(float(h[0]), float(h[1]), float(g[0]), float(g[1]))
