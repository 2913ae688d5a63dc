"""Eqs 8-11, with numbers derived by hand."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cocarry.errors import InvalidInputError
from cocarry.model import implicit_intention
from cocarry.model.intention import (
    human_force_at_sensor_xy,
    point_acceleration_xy,
    saturate_xy,
    sensor_to_object_xy,
)


def _at(deg: float, magnitude: float = 10.0) -> list[float]:
    a = math.radians(deg)
    return [magnitude * math.cos(a), magnitude * math.sin(a)]


@pytest.mark.parametrize(
    ("deg", "expected"), [(0, 1.0), (60, 0.5), (120, 0.0), (180, 0.0), (-60, 0.5), (90, 0.0)]
)
def test_implicit_intention_is_cosine_when_favouring_and_zero_against(deg, expected):
    # goal force along +x; k = 1 for cos > 0, k = 0 otherwise
    assert implicit_intention(_at(deg), [30.0, 0.0]) == pytest.approx(expected, abs=1e-12)


def test_implicit_intention_does_not_depend_on_magnitudes():
    assert implicit_intention(_at(60, 2.0), [0.1, 0.0]) == pytest.approx(0.5)


def test_implicit_intention_of_a_zero_vector_is_zero():
    assert implicit_intention([0.0, 0.0], [30.0, 0.0]) == 0.0
    assert implicit_intention([5.0, 0.0], [0.0, 0.0]) == 0.0


def test_implicit_intention_refuses_nan():
    with pytest.raises(InvalidInputError, match="f_h"):
        implicit_intention([math.nan, 0.0], [1.0, 0.0])


@given(st.floats(-1e6, 1e6), st.floats(-1e6, 1e6), st.floats(-1e6, 1e6), st.floats(-1e6, 1e6))
def test_implicit_intention_is_within_zero_and_one(a, b, c, d):
    assert 0.0 <= implicit_intention([a, b], [c, d]) <= 1.0


def test_inertia_of_the_bar_is_added_back():
    # the sensor feels f_human - m·a: 10 N read while accelerating 2.5 kg at 1 m/s² -> 12.5 N
    assert human_force_at_sensor_xy(10.0, 0.0, 2.5, 1.0, 0.0) == pytest.approx((12.5, 0.0))
    # braking at 0.8 m/s², the bar's inertia pushes the gripper forward by 2.5·0.8 = 2 N
    # although nobody pushes: discounted, that is no human force
    assert human_force_at_sensor_xy(2.0, 0.0, 2.5, -0.8, 0.0) == pytest.approx((0.0, 0.0))


def test_point_acceleration_on_a_turning_base():
    # v=1, w=0.5, dv=0.2, dw=0.1 at p=(0.25, 0.75):
    # ax = 0.2 - 0.1·0.75 - 0.25·0.25 = 0.0625; ay = 1·0.5 + 0.1·0.25 - 0.25·0.75 = 0.3375
    ax, ay = point_acceleration_xy(1.0, 0.5, 0.2, 0.1, 0.25, 0.75)
    assert (ax, ay) == pytest.approx((0.0625, 0.3375))


def test_sensor_frame_rotates_into_object_frame():
    # a sensor turned 90° left: its +x is the base's +y
    assert sensor_to_object_xy(10.0, 0.0, math.pi / 2) == pytest.approx((0.0, 10.0))
    assert sensor_to_object_xy(0.0, 10.0, math.pi) == pytest.approx((0.0, -10.0))


def test_saturation_keeps_direction():
    assert saturate_xy(30.0, 40.0, 10.0) == pytest.approx((6.0, 8.0))
    assert saturate_xy(3.0, 4.0, 10.0) == (3.0, 4.0)
