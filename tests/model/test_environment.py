"""Eqs 2-7, with numbers derived by hand."""

import math

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from cocarry.errors import InvalidInputError
from cocarry.model import attractive_force, environment_force, force_maxima, repulsive_forces
from cocarry.model.environment import (
    attraction_xy,
    environment_force_xy,
    obstacle_weights,
    repulsion_sum_xy,
)
from cocarry.params import ForceParams

finite = st.floats(-20.0, 20.0, allow_nan=False)


def test_one_obstacle_at_half_d_max_pushes_away_with_exp_minus_half():
    # 60·e^(-0.5/1) = 36.3918 N, pointing from the obstacle (at +x) towards the agent
    f = repulsive_forces([[0.5, 0.0]], f_rep_max=60.0, d_max=1.0)
    assert f.shape == (1, 2)
    assert f[0] == pytest.approx([-36.391840, 0.0], abs=1e-5)


def test_obstacle_at_or_beyond_d_max_gives_no_force():
    f = repulsive_forces([[1.0, 0.0], [0.0, 3.0]], f_rep_max=60.0, d_max=1.0)
    assert np.all(f == 0.0)


def test_two_obstacles_weighted_by_magnitude():
    # |f1| = 60e^-0.2 = 49.1238, |f2| = 60e^-0.6 = 32.9287; w1 = 0.598688, w2 = 0.401312
    # weighted: w1|f1| = 29.40984 along -x, w2|f2| = 13.21469 along +y (obstacle below)
    f = repulsive_forces([[0.2, 0.0], [0.0, -0.6]], f_rep_max=60.0, d_max=1.0)
    assert f[0] == pytest.approx([-29.40984, 0.0], abs=1e-4)
    assert f[1] == pytest.approx([0.0, 13.21469], abs=1e-4)
    assert np.hypot(*f.sum(axis=0)) <= 60.0


def test_equal_weighting_halves_each_of_two_obstacles():
    f = repulsive_forces([[0.5, 0.0], [-0.5, 0.0]], 60.0, 1.0, weighting="equal")
    assert f[0] == pytest.approx([-18.19592, 0.0], abs=1e-4)
    assert f[1] == pytest.approx([18.19592, 0.0], abs=1e-4)


def test_weights_sum_to_one_over_obstacles_in_range():
    w = obstacle_weights([3.0, 1.0, 0.0])
    assert w == pytest.approx([0.75, 0.25, 0.0])
    assert obstacle_weights([0.0, 0.0]) == pytest.approx([0.0, 0.0])


def test_goal_outside_d_goal_pulls_with_full_force():
    # |r| = 5 > 1: 60 N along (0.6, 0.8)
    assert attractive_force([3.0, 4.0], 60.0, 1.0) == pytest.approx([36.0, 48.0])


def test_goal_inside_d_goal_pulls_linearly():
    # |r| = 0.5 < 1: 60·0.5 = 30 N along (0.6, 0.8)
    assert attractive_force([0.3, 0.4], 60.0, 1.0) == pytest.approx([18.0, 24.0])
    assert attractive_force([0.0, 0.0], 60.0, 1.0) == pytest.approx([0.0, 0.0])


def test_environment_force_is_weighted_sum_over_weight_sum():
    # (0.99·(-30) + 1.01·36, 1.01·48) / 2 = (3.33, 24.24)
    f = environment_force([[-20.0, 0.0], [-10.0, 0.0]], [36.0, 48.0], 0.99, 1.01)
    assert f == pytest.approx([3.33, 24.24])


def test_environment_force_with_no_obstacles_is_the_weighted_goal():
    f = environment_force(np.zeros((0, 2)), [60.0, 0.0], 0.99, 1.01)
    assert f == pytest.approx([30.3, 0.0])


def test_an_empty_obstacle_list_gives_no_repulsion():
    assert repulsive_forces([], 60.0, 1.0).shape == (0, 2)
    assert environment_force([], [10.0, 0.0], 0.99, 1.01) == pytest.approx([5.05, 0.0])


def test_eq6_shares_one_maximum():
    f_rep, f_att = force_maxima(60.0, 0.99, 1.01)
    assert f_rep == pytest.approx(60.60606, abs=1e-5)
    assert f_att == pytest.approx(59.40594, abs=1e-5)
    assert 0.99 * f_rep == pytest.approx(1.01 * f_att)


@pytest.mark.parametrize("bad", [[[math.nan, 0.0]], [[0.0, math.inf]], [[1.0, 2.0, 3.0]]])
def test_bad_obstacle_vectors_are_refused(bad):
    with pytest.raises(InvalidInputError, match="r_obs"):
        repulsive_forces(bad, 60.0, 1.0)


def test_bad_goal_and_parameters_are_refused():
    with pytest.raises(InvalidInputError, match="r_goal"):
        attractive_force([math.nan, 1.0], 60.0, 1.0)
    with pytest.raises(InvalidInputError, match="d_goal"):
        attractive_force([1.0, 1.0], 60.0, 0.0)
    with pytest.raises(InvalidInputError, match="f_goal"):
        environment_force(np.zeros((0, 2)), [1.0], 0.99, 1.01)


@given(st.lists(st.tuples(finite, finite), max_size=12), st.tuples(finite, finite))
@example([(5e-324, 5e-324)], (0.0, -1.0))  # subnormal parts: r/|r| was (1, 1) (CI found it)
@example([(-5e-324, 1e-320), (0.3, 0.0)], (2.0, 0.0))
def test_normalised_environment_force_never_exceeds_f_max(borders, goal):
    p = ForceParams()
    r = np.array(borders, dtype=float).reshape(-1, 2)
    f_obs = repulsive_forces(r, p.f_rep_max_N, p.d_max_m)
    f_goal = attractive_force(goal, p.f_att_max_N, p.d_goal_m)
    f = environment_force(f_obs, f_goal, p.w_rep, p.w_att)
    assert np.all(np.isfinite(f))
    assert np.hypot(*f) <= p.f_max_N + 1e-9
    assert np.hypot(*f_obs.sum(axis=0)) <= p.f_rep_max_N + 1e-9


@given(
    st.lists(st.tuples(finite, finite), max_size=8),
    st.tuples(finite, finite),
    st.sampled_from(["magnitude", "equal"]),
)
def test_float_path_matches_array_path(borders, goal, weighting):
    r = np.array(borders, dtype=float).reshape(-1, 2)
    f_obs = repulsive_forces(r, 60.0, 1.0, weighting)
    rep = repulsion_sum_xy(borders, 60.0, 1.0, weighting)
    assert rep == pytest.approx(tuple(f_obs.sum(axis=0)), abs=1e-9)
    att = attraction_xy(goal[0], goal[1], 60.0, 1.0)
    assert att == pytest.approx(tuple(attractive_force(goal, 60.0, 1.0)), abs=1e-9)
    assert environment_force_xy(rep, att, 0.99, 1.01) == pytest.approx(
        tuple(environment_force(f_obs, att, 0.99, 1.01)), abs=1e-9
    )


@pytest.mark.parametrize("r", [(5e-324, 5e-324), (-1e-310, 3e-310), (0.0, -5e-324)])
def test_a_border_at_a_subnormal_distance_pushes_at_most_f_rep_max_straight_away(r):
    f = repulsive_forces([r], 60.0, 1.0)[0]  # exp(-0) = 1: the full 60 N
    assert np.hypot(*f) == pytest.approx(60.0, rel=1e-12)
    sx, sy = np.array(r) * 2.0**600  # r's direction, in normal doubles
    assert f[0] * sx + f[1] * sy < 0 and abs(f[0] * sy - f[1] * sx) < 1e-9 * np.hypot(sx, sy)
    assert repulsion_sum_xy([r], 60.0, 1.0, "magnitude") == pytest.approx(tuple(f), rel=1e-12)
