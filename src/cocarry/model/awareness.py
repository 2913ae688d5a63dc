"""Situation awareness, eqs 13-15 of the paper: the human's contribution and the desired force."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

from cocarry.errors import InvalidInputError
from cocarry.model.environment import Vector


def human_contribution_xy(hx: float, hy: float, i_im: float) -> tuple[float, float]:
    """Eq 13: ``F_H = f_h + i_im·f_h``, the human's force potentiated by the implicit intention."""
    k = 1.0 + i_im
    return hx * k, hy * k


def desired_force_xy(
    ex: float, ey: float, hx: float, hy: float, i_im: float, w_e: float, w_h: float
) -> tuple[float, float]:
    """Eqs 14-15 on floats: ``(w_E·F_E^norm + w_h·(1 + i_im)·f_h) / (w_E + w_h)``."""
    k = w_h * (1.0 + i_im)
    s = w_e + w_h
    return (w_e * ex + k * hx) / s, (w_e * ey + k * hy) / s


def desired_force(f_env: ArrayLike, f_h: ArrayLike, i_im: float, w_e: float, w_h: float) -> Vector:
    """Normalised desired force ``F_Des,e^norm``, eqs 14 and 15, shape (2,).

    ``f_env`` is the (possibly intention-modified) normalised environment force
    ``F_E,e^norm``, ``f_h`` the human's force in frame C, ``i_im`` the implicit intention
    of eq 11. Returns ``(w_e·f_env + w_h·(1 + i_im)·f_h) / (w_e + w_h)``. With
    ``|f_env|, |f_h| <= f_max`` and ``0 <= i_im <= 1`` its magnitude is at most
    ``(w_e + 2·w_h) / (w_e + w_h) · f_max``.
    """
    env = np.asarray(f_env, dtype=float)
    hum = np.asarray(f_h, dtype=float)
    for name, vec in (("f_env", env), ("f_h", hum)):
        if vec.shape != (2,):
            raise InvalidInputError(f"{name} must have shape (2,), got {vec.shape}")
        if not np.all(np.isfinite(vec)):
            raise InvalidInputError(f"{name} holds a NaN or infinite value")
    for name, value in (("i_im", i_im), ("w_e", w_e), ("w_h", w_h)):
        if not math.isfinite(value):
            raise InvalidInputError(f"{name} must be finite, got {value!r}")
    if w_e < 0 or w_h < 0 or w_e + w_h <= 0:
        raise InvalidInputError(f"w_e and w_h must be >= 0 with a positive sum, got {w_e}, {w_h}")
    fx, fy = desired_force_xy(
        float(env[0]), float(env[1]), float(hum[0]), float(hum[1]), i_im, w_e, w_h
    )
    return np.array([fx, fy])
