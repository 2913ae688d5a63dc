"""The PD task controller and its scaling, with numbers derived by hand."""

import pytest

from cocarry.control.pd import PDState, effort_to_twist, pd_step
from cocarry.params import ControllerParams

P = ControllerParams()


def test_first_tick_is_proportional_only():
    # e = 0 - F = (-10, 5); u = k_p·e = -2·(-10, 5) = (20, -10)
    ux, uy, state = pd_step(PDState(), 10.0, -5.0, 0.01, P)
    assert (ux, uy) == pytest.approx((20.0, -10.0))
    assert state.started


def test_derivative_term_follows_a_rising_force():
    # F: 10 -> 11 in 0.01 s: de/dt = -100 N/s, low-passed by 0.01/(0.1+0.01) -> -9.0909;
    # u = -2·(-11) + (-0.35)·(-9.0909) = 22 + 3.18182 = 25.18182
    _, _, state = pd_step(PDState(), 10.0, 0.0, 0.01, P)
    ux, _, _ = pd_step(state, 11.0, 0.0, 0.01, P)
    assert ux == pytest.approx(25.181818, abs=1e-5)


def test_zero_desired_force_settles_to_zero_effort():
    state = PDState()
    for _ in range(3):
        _, _, state = pd_step(state, 10.0, 0.0, 0.01, P)
    u = 1.0
    for _ in range(300):
        u, _, state = pd_step(state, 0.0, 0.0, 0.01, P)
    assert abs(u) < 1e-6


def test_effort_scales_to_velocity():
    # v = 1.0·30/60 = 0.5 m/s, omega = 2.0·15/60 = 0.5 rad/s
    assert effort_to_twist(30.0, 15.0, 60.0, P) == pytest.approx((0.5, 0.5))
