"""The roles and the goal test on plain numbers, as the cycle's compiled tick runs them."""

import itertools
import math

import pytest

from cocarry.cycle import at_goal
from cocarry.cycle.tick import GoalTest
from cocarry.model.roles import (
    PAIRS,
    RoleState,
    role_numbers,
    role_state,
    update_numbers,
    update_roles,
)


def test_the_dwell_rule_on_numbers_is_the_rule_on_pairs():
    # every state (current, candidate, from a command or not, waiting a short or long
    # time) under every suggestion, at once or not
    checked = 0
    for current, candidate, suggested in itertools.product(range(5), repeat=3):
        for from_command, immediate, since in itertools.product(
            (False, True), (False, True), (0.0, 0.3, 0.75)
        ):
            state = RoleState(PAIRS[current], PAIRS[candidate], since, 4, from_command)
            want = update_roles(state, PAIRS[suggested], immediate, 1.0, 0.4)
            got = update_numbers(role_numbers(state), suggested, immediate, 1.0, 0.4)
            assert role_state(got) == want
            assert role_numbers(want) == got
            checked += 1
    assert checked == 125 * 12


def test_a_state_and_its_numbers_go_both_ways():
    state = RoleState(PAIRS[2], PAIRS[4], 3.5, 7, True)
    assert role_numbers(state) == (2, 4, 3.5, 7, True)
    assert role_state(role_numbers(state)) == state
    assert role_numbers(RoleState()) == (3, 3, 0.0, 0, False)  # robot leads, at the start


PARAMS = (0.25, 0.5, 5.0, 1.0)  # tolerance, settle radius, settle force, settle time


def test_within_the_tolerance_the_goal_is_reached_at_once():
    # 0.2 m from the goal (under 0.25), whatever the force, and the rest is left alone
    assert at_goal(3.0, (1.2, 0.0), (40.0, 0.0), GoalTest((1.0, 0.0), *PARAMS), math.nan)[0]
    reached, since = at_goal(3.0, (1.0, 0.2), (40.0, 0.0), GoalTest((1.0, 0.0), *PARAMS), 2.5)
    assert reached and since == 2.5


def test_resting_short_of_the_goal_counts_after_the_settle_time():
    # 0.4 m short (inside the 0.5 m settle radius), |F_des| = 3 N (under 5 N): resting
    # from t = 2.0, arrived at t = 3.0, one settle time later
    c, f, goal = (0.6, 0.0), (3.0, 0.0), (1.0, 0.0)
    reached, since = at_goal(2.0, c, f, GoalTest(goal, *PARAMS), math.nan)
    assert (reached, since) == (False, 2.0)
    assert at_goal(2.99, c, f, GoalTest(goal, *PARAMS), since) == (False, 2.0)
    assert at_goal(3.0, c, f, GoalTest(goal, *PARAMS), since) == (True, 2.0)


@pytest.mark.parametrize(
    "c, f",
    [((0.4, 0.0), (3.0, 0.0)), ((0.6, 0.0), (4.0, 3.0))],  # 0.6 m away; |F_des| = 5 N
)
def test_moving_or_too_far_starts_the_rest_again(c, f):
    reached, since = at_goal(2.5, c, f, GoalTest((1.0, 0.0), *PARAMS), 2.0)
    assert not reached and math.isnan(since)
