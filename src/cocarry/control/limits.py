"""Velocity and acceleration limits: every command the cycle sends passes through here."""

from __future__ import annotations

import math

from cocarry.params import LimitParams


def _clamp(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


def limit_twist(
    v_target: float,
    omega_target: float,
    v_prev: float,
    omega_prev: float,
    dt: float,
    limits: LimitParams,
) -> tuple[float, float]:
    """The command closest to the target that respects velocity and acceleration limits.

    The previous command is assumed to be within the velocity limits (it came from here),
    so moving from it by at most ``accel·dt`` towards the clamped target stays inside both.
    A non-finite target is read as a stop.
    """
    if not (math.isfinite(v_target) and math.isfinite(omega_target)):
        v_target = omega_target = 0.0
    dt = max(dt, 0.0)
    v_prev = _clamp(v_prev, limits.v_min_mps, limits.v_max_mps)
    omega_prev = _clamp(omega_prev, -limits.omega_max_radps, limits.omega_max_radps)
    v_goal = _clamp(v_target, limits.v_min_mps, limits.v_max_mps)
    w_goal = _clamp(omega_target, -limits.omega_max_radps, limits.omega_max_radps)
    dv = limits.accel_max_mps2 * dt
    dw = limits.alpha_max_radps2 * dt
    return (
        _clamp(v_goal, v_prev - dv, v_prev + dv),
        _clamp(w_goal, omega_prev - dw, omega_prev + dw),
    )


def within_limits(
    v: float,
    omega: float,
    v_prev: float,
    omega_prev: float,
    dt: float,
    limits: LimitParams,
    tol: float = 1e-9,
) -> bool:
    """True when ``(v, omega)`` respects every limit relative to the previous command."""
    return (
        limits.v_min_mps - tol <= v <= limits.v_max_mps + tol
        and abs(omega) <= limits.omega_max_radps + tol
        and abs(v - v_prev) <= limits.accel_max_mps2 * dt + tol
        and abs(omega - omega_prev) <= limits.alpha_max_radps2 * dt + tol
    )
