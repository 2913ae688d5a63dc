"""Velocity and acceleration limits and the input watchdog."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from cocarry.control.limits import limit_twist, within_limits
from cocarry.control.watchdog import input_fault
from cocarry.params import LimitParams
from cocarry.types import Perception, Pose2D, Wrench2D

L = LimitParams()
anything = st.floats(allow_nan=True, allow_infinity=True)


def test_velocity_is_clamped_and_ramped_keeping_the_turn_ratio():
    # targets clamp to (1.0, -1.0); from rest, 0.01 s allows 0.008 m/s and 0.015 rad/s:
    # the linear limit binds at 0.8 % of the change, and the turn moves by the same share
    v, w = limit_twist(5.0, -5.0, 0.0, 0.0, 0.01, L)
    assert v == pytest.approx(0.008)
    assert w == pytest.approx(-0.008)
    # a pure turn is limited by the angular acceleration alone
    assert limit_twist(0.0, 3.0, 0.0, 0.0, 0.01, L) == pytest.approx((0.0, 0.015))


def test_reverse_limit():
    v = 0.0
    for _ in range(500):
        v, _ = limit_twist(-3.0, 0.0, v, 0.0, 0.01, L)
    assert v == L.v_min_mps


@given(st.lists(st.tuples(anything, anything, st.floats(0.0, 0.5)), min_size=1, max_size=40))
def test_any_target_sequence_stays_within_limits(targets):
    v = w = 0.0
    for k, (vt, wt, dt) in enumerate(targets):
        nv, nw = limit_twist(vt, wt, v, w, dt, L, coordinated=k % 2 == 0)
        assert math.isfinite(nv) and math.isfinite(nw)
        assert within_limits(nv, nw, v, w, dt, L)
        v, w = nv, nw


def _p(**kw):
    base = dict(t=1.0, robot=Pose2D(0, 0, 0), human=Pose2D(0, 1, 0), wrench=Wrench2D(1, 2, 0))
    base.update(kw)
    return Perception(**base)


def test_watchdog_passes_fresh_finite_input():
    assert input_fault(_p(wrench_stamp=0.95, pose_stamp=1.0), 0.1) == ""


def test_watchdog_flags_nan_and_stale_input():
    assert "wrench" in input_fault(_p(wrench=Wrench2D(math.nan, 0, 0)), 0.1)
    assert "pose" in input_fault(_p(robot=Pose2D(0, math.inf, 0)), 0.1)
    assert input_fault(_p(wrench_stamp=0.85), 0.1) == "wrench is stale"
    assert input_fault(_p(pose_stamp=0.5), 0.1) == "pose is stale"
    assert "time" in input_fault(_p(t=math.nan), 0.1)


finite_or_huge = st.sampled_from([0.0, 1.0, -2.5, 1e308, -1e308])
not_finite = st.tuples(st.integers(0, 14), st.sampled_from([math.inf, -math.inf, math.nan]))


@given(
    st.lists(finite_or_huge, min_size=15, max_size=15),
    st.lists(not_finite, max_size=2),
    st.booleans(),
    st.sampled_from([None, 0.0, 0.05, -0.05, 0.15, math.nan, math.inf]),  # stamps' ages
    st.sampled_from([None, 0.0, 0.1, -0.2, 0.5, math.nan, -math.inf]),
)
def test_the_watchdogs_shortcut_says_what_the_check_by_check_says(
    v, bad, handle, wrench_at, pose_at
):
    # the sum of x * 0.0 over the readings is 0.0 exactly when all are finite, however
    # large (1e308 + 1e308 would overflow; 0.0 + 0.0 does not)
    from cocarry.control.watchdog import _why
    from cocarry.types import Twist2D

    for i, value in bad:
        v[i] = value
    p = Perception(
        t=v[0], robot=Pose2D(v[1], v[2], v[3]), human=Pose2D(v[4], v[5], v[6]),
        wrench=Wrench2D(v[7], v[8], v[9]), robot_twist=Twist2D(v[10], v[11]),
        sensor_yaw=v[12], handle=(v[13], v[14]) if handle else None,
        wrench_stamp=None if wrench_at is None else v[0] - wrench_at,
        pose_stamp=None if pose_at is None else v[0] - pose_at,
    )  # fmt: skip
    assert input_fault(p, 0.1) == _why(p, 0.1)


def test_each_reading_not_finite_alone_is_caught_by_the_shortcut():
    from cocarry.control.watchdog import _why
    from cocarry.types import Twist2D

    for i in range(15):
        for value in (math.inf, -math.inf, math.nan):
            v = [1.0] * 15
            v[i] = value
            p = Perception(
                t=v[0], robot=Pose2D(v[1], v[2], v[3]), human=Pose2D(v[4], v[5], v[6]),
                wrench=Wrench2D(v[7], v[8], v[9]), robot_twist=Twist2D(v[10], v[11]),
                sensor_yaw=v[12], handle=(v[13], v[14]), wrench_stamp=1.0, pose_stamp=None,
            )  # fmt: skip
            assert input_fault(p, 0.1) == _why(p, 0.1) != ""


def test_an_uncoordinated_stop_brakes_each_axis_at_its_limit():
    # from (0.5 m/s, 0.8 rad/s), 0.01 s: -0.008 m/s and -0.015 rad/s, independently
    v, w = limit_twist(0.0, 0.0, 0.5, 0.8, 0.01, L, coordinated=False)
    assert (v, w) == pytest.approx((0.492, 0.785))


def test_a_late_tick_changes_the_command_no_more_than_one_base_period_allows():
    limits = LimitParams(accel_max_mps2=0.8, alpha_max_radps2=1.5, base_period_s=0.01)
    # 50 ms since the last tick, but the base applies each command for 10 ms:
    # 0.8 m/s² × 0.01 s = 0.008 m/s and 1.5 rad/s² × 0.01 s = 0.015 rad/s at most
    v, w = limit_twist(1.0, 1.0, 0.0, 0.0, 0.05, limits, coordinated=False)
    assert v == pytest.approx(0.008) and w == pytest.approx(0.015)
    # a tick on time (or early) is limited by its own period
    v, _ = limit_twist(1.0, 0.0, 0.0, 0.0, 0.005, limits)
    assert v == pytest.approx(0.004)
    # within rounding of the base's period: taken as measured, to the bit
    dt = 0.01 * (1 + 1e-12)
    assert limit_twist(1.0, 0.0, 0.0, 0.0, dt, limits)[0] == 0.8 * dt
    # without a base period, the measured one (as before)
    assert limit_twist(1.0, 0.0, 0.0, 0.0, 0.05, LimitParams())[0] == pytest.approx(0.04)
    assert not within_limits(0.04, 0.0, 0.0, 0.0, 0.05, limits)
    assert within_limits(0.008, 0.0, 0.0, 0.0, 0.05, limits)


def test_in_line_a_turn_sharper_than_the_base_turns_slows_a_fast_drive():
    from cocarry.control.action import keep_to_curve

    # 0.9 m/s asked on a curve of 0.3 m (3 rad/s) at most 1 rad/s: clamping the turn
    # alone would swing on 0.9 m; bounded by a widest curve of 0.6 m, the drive is
    # 0.6 m/s (the asked curve, 0.3 m/s, is tighter than the bound)
    assert keep_to_curve(0.9, 3.0, 1.0, 0.6) == pytest.approx(0.6)
    # asked for 0.9 m/s on a curve of 0.75 m (1.2 rad/s): that curve, 0.75 m/s
    assert keep_to_curve(0.9, -1.2, 1.0, 0.6) == pytest.approx(0.75)
    # backwards the same, by its size
    assert keep_to_curve(-0.9, 3.0, 1.0, 0.6) == pytest.approx(-0.6)
    # a turn the base can make, or a slow drive, is left alone
    assert keep_to_curve(0.9, 0.8, 1.0, 0.6) == 0.9
    assert keep_to_curve(0.4, 3.0, 1.0, 0.6) == 0.4
