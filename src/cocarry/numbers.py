"""The parameter groups' numbers as the compiled tick takes them: named tuples of plain
floats (and bools), made by each group's ``as_tuple`` in :mod:`cocarry.params`."""

from __future__ import annotations

from typing import NamedTuple


class ForceNumbers(NamedTuple):
    """:class:`ForceParams` as the tick takes them."""

    d_max: float
    f_rep_max: float
    by_magnitude: bool  # obstacle_weighting == "magnitude"
    f_att_max: float
    d_goal: float
    w_rep: float
    w_att: float
    f_max: float


class ControllerNumbers(NamedTuple):
    """:class:`ControllerParams` as the tick takes them."""

    k_p: float
    k_d: float
    derivative_tau: float
    linear_gain: float
    angular_gain: float
    pivot_compensation: bool


class LimitNumbers(NamedTuple):
    """:class:`LimitParams` as the tick takes them."""

    v_min: float
    v_max: float
    omega_max: float
    accel_max: float
    alpha_max: float
    period: float  # the base's own control period (s); inf: the cycle's measured one
