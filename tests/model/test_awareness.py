"""Eqs 13-15, with numbers derived by hand."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from cocarry.errors import InvalidInputError
from cocarry.model import desired_force, implicit_intention
from cocarry.model.awareness import human_contribution_xy


def test_desired_force_potentiates_a_helping_human():
    # f_h at 45° to the goal: i_im = cos 45° = 0.70711;
    # F_Des = (20 + 1.70711·10, 1.70711·10) / 2 = (18.53553, 8.53553)
    i_im = implicit_intention([10.0, 10.0], [1.0, 0.0])
    assert i_im == pytest.approx(math.sqrt(0.5))
    f = desired_force([20.0, 0.0], [10.0, 10.0], i_im, 1.0, 1.0)
    assert f == pytest.approx([18.535534, 8.535534], abs=1e-6)


def test_human_contribution_is_eq13():
    assert human_contribution_xy(10.0, -4.0, 0.5) == pytest.approx((15.0, -6.0))


def test_an_exactly_cancelling_human_gives_zero_desired_force():
    assert desired_force([20.0, 5.0], [-20.0, -5.0], 0.0, 1.0, 1.0) == pytest.approx([0.0, 0.0])


def test_weights_shift_the_balance():
    # w_E = 3, w_h = 1, i_im = 0: (3·12 + 4) / 4 = 10
    assert desired_force([12.0, 0.0], [4.0, 0.0], 0.0, 3.0, 1.0) == pytest.approx([10.0, 0.0])


def test_bad_input_is_refused():
    with pytest.raises(InvalidInputError, match="f_h"):
        desired_force([1.0, 0.0], [math.inf, 0.0], 0.0, 1.0, 1.0)
    with pytest.raises(InvalidInputError, match="w_e"):
        desired_force([1.0, 0.0], [1.0, 0.0], 0.0, -1.0, 1.0)


unit = st.floats(0.0, 1.0)
angle = st.floats(-math.pi, math.pi)


@given(unit, angle, unit, angle, st.floats(0.05, 5.0), st.floats(0.05, 5.0))
def test_desired_force_stays_within_the_bound_of_eq15(a, phi_a, b, phi_b, w_e, w_h):
    f_max = 60.0
    f_env = [a * f_max * math.cos(phi_a), a * f_max * math.sin(phi_a)]
    f_h = [b * f_max * math.cos(phi_b), b * f_max * math.sin(phi_b)]
    i_im = implicit_intention(f_h, [1.0, 0.0])
    f = desired_force(f_env, f_h, i_im, w_e, w_h)
    assert np.all(np.isfinite(f))
    assert np.hypot(*f) <= (w_e + 2 * w_h) / (w_e + w_h) * f_max + 1e-9
