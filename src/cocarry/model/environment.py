"""Environment perception as virtual forces, eqs 2-7 of the paper.

Vectors point in whatever frame the caller uses (the cycle uses the object frame C); the
functions only need them to share one. The array functions are the documented model; the
``*_xy`` functions are the same equations on plain floats, which the cycle calls every
tick because for 2-vectors they are about ten times faster than numpy.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from cocarry.errors import InvalidInputError

Vector = NDArray[np.float64]


def _as_vectors(value: ArrayLike, name: str) -> Vector:
    array = np.asarray(value, dtype=float)
    if array.size == 0:
        return np.zeros((0, 2))
    if array.ndim == 1 and array.shape == (2,):
        array = array.reshape(1, 2)
    if array.ndim != 2 or array.shape[1] != 2:
        raise InvalidInputError(f"{name} must have shape (n, 2), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidInputError(f"{name} holds a NaN or infinite value")
    return array


def _as_vector(value: ArrayLike, name: str) -> Vector:
    array = np.asarray(value, dtype=float)
    if array.shape != (2,):
        raise InvalidInputError(f"{name} must have shape (2,), got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidInputError(f"{name} holds a NaN or infinite value")
    return array


def _positive(value: float, name: str) -> None:
    if not (math.isfinite(value) and value > 0):
        raise InvalidInputError(f"{name} must be a finite number > 0, got {value!r}")


# A border vector shorter than the smallest normal double has subnormal parts: its hypot
# keeps a digit or two, and r/|r| was no unit vector ((5e-324, 5e-324) gave (-1, -1), a
# push of f_rep_max·√2). Scaled by a power of two (exact) its direction is whole again.
TINY_M = 2.2250738585072014e-308
UNTINY = 2.0**600


def obstacle_weights(magnitudes: ArrayLike, weighting: str = "magnitude") -> Vector:
    """The ``w_obs`` of eq 5: non-negative, summing to 1 over the obstacles that push.

    ``"magnitude"`` (the default) weighs each obstacle by its own force,
    ``w_i = |f_i| / sum |f_j|``. The weighted sum is then ``sum |f|² / sum |f|``, which never
    exceeds the strongest single force (so never ``f_rep_max``), is dominated by the
    nearest obstacles, and is not diluted when a far, weak obstacle comes into range;
    ``"equal"`` (``1/n`` over the obstacles in range) halves a wall's push as soon as any
    second obstacle appears, which lets the pair drift into the nearer one.
    Obstacles out of range (zero force) get weight 0.
    """
    m = np.asarray(magnitudes, dtype=float)
    total = float(m.sum())
    if total <= 0.0:
        return np.zeros_like(m)
    if weighting == "magnitude":
        return m / total
    if weighting == "equal":
        active = m > 0
        return active / float(active.sum())
    raise InvalidInputError(f"weighting must be 'magnitude' or 'equal', got {weighting!r}")


def repulsive_forces(
    r_obs: ArrayLike, f_rep_max: float, d_max: float, weighting: str = "magnitude"
) -> Vector:
    """Weighted repulsive force of each obstacle, eq 3 with the ``w_obs`` of eq 5, shape (n, 2).

    ``r_obs[i]`` is the vector from the agent to the nearest border of obstacle ``i`` (m).
    Inside ``d_max`` the force has magnitude ``f_rep_max·exp(-|r|/d_max)`` and points away
    from the obstacle (along ``-r``); at or beyond ``d_max`` it is zero. A zero vector has
    no direction and gives no force. The rows already carry the weights, so their sum is
    the bracket of eq 5 and its magnitude never exceeds ``f_rep_max``.
    """
    r = _as_vectors(r_obs, "r_obs")
    _positive(f_rep_max, "f_rep_max")
    _positive(d_max, "d_max")
    dist = np.hypot(r[:, 0], r[:, 1])
    inside = (dist < d_max) & (dist > 0.0)
    magnitude = np.where(inside, f_rep_max * np.exp(-dist / d_max), 0.0)
    unit = np.zeros_like(r)
    tiny = inside & (dist < TINY_M)  # its length lost its digits: the direction, scaled up
    scaled = r[tiny] * UNTINY
    unit[tiny] = -scaled / np.hypot(scaled[:, 0], scaled[:, 1])[:, None]
    normal = inside & ~tiny
    unit[normal] = -r[normal] / dist[normal, None]
    weights = obstacle_weights(magnitude, weighting)
    return unit * (weights * magnitude)[:, None]


def attractive_force(r_goal: ArrayLike, f_att_max: float, d_goal: float) -> Vector:
    """Attractive force of the goal, eq 4, shape (2,).

    ``r_goal`` goes from the agent to the goal (m). Beyond ``d_goal`` the force is
    ``f_att_max`` towards the goal; inside it falls linearly, ``f_att_max·|r|/d_goal``.
    """
    r = _as_vector(r_goal, "r_goal")
    _positive(f_att_max, "f_att_max")
    _positive(d_goal, "d_goal")
    fx, fy = attraction_xy(float(r[0]), float(r[1]), f_att_max, d_goal)
    return np.array([fx, fy])


def environment_force(f_obs: ArrayLike, f_goal: ArrayLike, w_rep: float, w_att: float) -> Vector:
    """Normalised environment force ``F_E^norm``, eqs 5 and 7, shape (2,).

    ``f_obs`` are the weighted obstacle forces of :func:`repulsive_forces` (n, 2), possibly
    empty; ``f_goal`` the goal force of :func:`attractive_force`. Returns
    ``(w_rep·sum f_obs + w_att·f_goal) / (w_rep + w_att)``.
    """
    obs = _as_vectors(f_obs, "f_obs")
    goal = _as_vector(f_goal, "f_goal")
    _positive(w_rep, "w_rep")
    _positive(w_att, "w_att")
    return (w_rep * obs.sum(axis=0) + w_att * goal) / (w_rep + w_att)


def force_maxima(f_max: float, w_rep_norm: float, w_att_norm: float) -> tuple[float, float]:
    """Eq 6: the raw maxima ``(f_rep_max, f_att_max)`` that share one maximum ``f_max``."""
    _positive(f_max, "f_max")
    _positive(w_rep_norm, "w_rep_norm")
    _positive(w_att_norm, "w_att_norm")
    return f_max / w_rep_norm, f_max / w_att_norm


# --- the same equations on plain floats, for the cycle's hot path -------------------------


def attraction_xy(rx: float, ry: float, f_att_max: float, d_goal: float) -> tuple[float, float]:
    """Eq 4 on floats: the goal force for the agent-to-goal vector ``(rx, ry)``."""
    dist = math.hypot(rx, ry)
    if dist == 0.0:
        return 0.0, 0.0
    scale = f_att_max / dist if dist > d_goal else f_att_max / d_goal
    return rx * scale, ry * scale


def repulsion_sum_xy(
    borders: Sequence[tuple[float, float]], f_rep_max: float, d_max: float, weighting: str
) -> tuple[float, float]:
    """Eqs 3 and 5 on floats: ``sum w_obs·f_obs`` for agent-to-border vectors ``borders``."""
    terms: list[tuple[float, float, float]] = []
    total = 0.0
    for rx, ry in borders:
        dist = math.hypot(rx, ry)
        if 0.0 < dist < d_max:
            magnitude = f_rep_max * math.exp(-dist / d_max)
            if dist < TINY_M:  # its length lost its digits: the direction, scaled up
                sx, sy = rx * UNTINY, ry * UNTINY
                length = math.hypot(sx, sy)
                terms.append((-sx / length, -sy / length, magnitude))
            else:
                terms.append((-rx / dist, -ry / dist, magnitude))
            total += magnitude
    if not terms:
        return 0.0, 0.0
    fx = fy = 0.0
    if weighting == "magnitude":
        for ux, uy, m in terms:
            w = m / total
            fx += ux * w * m
            fy += uy * w * m
    else:
        w = 1.0 / len(terms)
        for ux, uy, m in terms:
            fx += ux * w * m
            fy += uy * w * m
    return fx, fy


def environment_force_xy(
    repulsion: tuple[float, float], attraction: tuple[float, float], w_rep: float, w_att: float
) -> tuple[float, float]:
    """Eqs 5 and 7 on floats."""
    s = w_rep + w_att
    return (
        (w_rep * repulsion[0] + w_att * attraction[0]) / s,
        (w_rep * repulsion[1] + w_att * attraction[1]) / s,
    )
