"""Velocity and acceleration limits: every command the cycle sends passes through here."""

from __future__ import annotations

import math

from cocarry.params import LimitNumbers, LimitParams


def _clamp(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


def limit_twist(
    v_target: float,
    omega_target: float,
    v_prev: float,
    omega_prev: float,
    dt: float,
    limits: LimitParams,
    coordinated: bool = True,
) -> tuple[float, float]:
    """The command closest to the target that respects velocity and acceleration limits.

    Velocities are clamped first; then, if the change from the previous command would
    exceed an acceleration limit, both components move by the same fraction of their
    change, so the base keeps the ratio of turning to driving that it was asked for (the
    path the bar's midpoint takes depends on that ratio); ``coordinated=False`` lets each
    move as fast as it may, for the quickest stop. The previous command is within
    the velocity limits (it came from here), so the result is inside both. A non-finite
    target is read as a stop.
    """
    return limit_twist_xy(
        v_target, omega_target, v_prev, omega_prev, dt, limits.as_tuple, coordinated
    )


def limit_twist_xy(
    v_target: float,
    omega_target: float,
    v_prev: float,
    omega_prev: float,
    dt: float,
    limits: LimitNumbers,
    coordinated: bool,
) -> tuple[float, float]:
    """:func:`limit_twist` on plain numbers: ``limits`` is :attr:`LimitParams.as_tuple`
    (or the same fields of a one-row record, in compiled code)."""
    v_min, v_max, omega_max = limits.v_min, limits.v_max, limits.omega_max
    accel_max, alpha_max = limits.accel_max, limits.alpha_max
    if not (math.isfinite(v_target) and math.isfinite(omega_target)):
        v_target = omega_target = 0.0
    dt = on_base_clock(dt, limits.period)
    v_prev = _clamp(v_prev, v_min, v_max)
    omega_prev = _clamp(omega_prev, -omega_max, omega_max)
    dv = _clamp(v_target, v_min, v_max) - v_prev
    dw = _clamp(omega_target, -omega_max, omega_max) - omega_prev
    if not coordinated:  # each axis as fast as it may: the quickest stop
        dv_max, dw_max = accel_max * dt, alpha_max * dt
        return v_prev + _clamp(dv, -dv_max, dv_max), omega_prev + _clamp(dw, -dw_max, dw_max)
    fraction = 1.0
    if abs(dv) > accel_max * dt:
        fraction = min(fraction, accel_max * dt / abs(dv))
    if abs(dw) > alpha_max * dt:
        fraction = min(fraction, alpha_max * dt / abs(dw))
    return v_prev + fraction * dv, omega_prev + fraction * dw


def on_base_clock(dt: float, period: float) -> float:
    """The time over which a command may change: the tick's measured ``dt`` (at least
    0), but no more than the base's own control ``period`` (a measured period within
    rounding of it, 1e-9 of it, is taken as measured)."""
    dt = max(dt, 0.0)
    return period if dt > period * (1.0 + 1e-9) else dt


def within_limits(
    v: float,
    omega: float,
    v_prev: float,
    omega_prev: float,
    dt: float,
    limits: LimitParams,
    tol: float = 1e-9,
) -> bool:
    """True when ``(v, omega)`` respects every limit relative to the previous command,
    ``dt`` before (on the base's clock, as :func:`limit_twist` limits it)."""
    dt = on_base_clock(dt, limits.as_tuple.period)
    return (
        limits.v_min_mps - tol <= v <= limits.v_max_mps + tol
        and abs(omega) <= limits.omega_max_radps + tol
        and abs(v - v_prev) <= limits.accel_max_mps2 * dt + tol
        and abs(omega - omega_prev) <= limits.alpha_max_radps2 * dt + tol
    )
