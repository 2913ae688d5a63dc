"""The role rule of Section V and the dwell filter."""

import math

import pytest

from cocarry.model.roles import RoleState, classify_roles, update_roles
from cocarry.params import RoleParams
from cocarry.types import IntentionKind, Mode, Role, Roles

P = RoleParams()
NONE: frozenset[IntentionKind] = frozenset()


def roles(mode=Mode.PIA, explicit=NONE, force=20.0, deg=0.0):
    return classify_roles(mode, explicit, force, math.cos(math.radians(deg)), P)[0]


def test_situation_b_force_helping_the_task_is_collaborative():
    # towards the goal, deflected 30° to avoid an obstacle
    assert roles(deg=30) == Roles(Role.COLLABORATIVE, Role.COLLABORATIVE)


def test_situation_c_accepted_narrow_passage_makes_both_collaborative():
    # even while the person pulls sideways to get behind the robot
    r = roles(explicit=frozenset({IntentionKind.NARROW_PASSAGE}), deg=100)
    assert r == Roles(Role.COLLABORATIVE, Role.COLLABORATIVE)


def test_situation_d_force_against_the_task_is_adversarial():
    assert roles(deg=150) == Roles(Role.ADVERSARIAL, Role.MASTER)


def test_take_control_makes_the_human_master():
    r = roles(explicit=frozenset({IntentionKind.TAKE_CONTROL}), deg=170)
    assert r == Roles(Role.MASTER, Role.SLAVE)


@pytest.mark.parametrize(("force", "deg"), [(2.0, 0.0), (2.0, 180.0), (20.0, 90.0)])
def test_weak_or_sideways_force_is_neutral(force, deg):
    assert roles(force=force, deg=deg) == Roles(Role.NEUTRAL, Role.MASTER)


def test_thresholds_sit_at_60_and_120_degrees():
    assert roles(deg=59).human is Role.COLLABORATIVE
    assert roles(deg=61).human is Role.NEUTRAL
    assert roles(deg=119).human is Role.NEUTRAL
    assert roles(deg=121).human is Role.ADVERSARIAL


def test_teacher_and_slave_modes():
    assert roles(mode=Mode.TEACHER, deg=90) == Roles(Role.SLAVE, Role.MASTER)
    assert roles(mode=Mode.TEACHER, deg=170) == Roles(Role.ADVERSARIAL, Role.MASTER)
    assert roles(mode=Mode.SLAVE, deg=170) == Roles(Role.MASTER, Role.SLAVE)


def test_dwell_time_stops_chattering():
    collab = Roles(Role.COLLABORATIVE, Role.COLLABORATIVE)
    neutral = Roles(Role.NEUTRAL, Role.MASTER)
    s = RoleState(current=neutral, candidate=neutral)
    # alternate every 0.1 s: never lasts 0.4 s, never reported
    for k in range(20):
        s = update_roles(s, collab if k % 2 else neutral, False, 0.1 * k, 0.4)
        assert s.current == neutral
    # held: reported once 0.4 s have passed
    t0 = 2.0
    s = update_roles(s, collab, False, t0, 0.4)
    s = update_roles(s, collab, False, t0 + 0.3, 0.4)
    assert s.current == neutral
    s = update_roles(s, collab, False, t0 + 0.4, 0.4)
    assert s.current == collab
    assert s.switches == 1


def test_roles_from_commands_switch_at_once():
    neutral = Roles(Role.NEUTRAL, Role.MASTER)
    master = Roles(Role.MASTER, Role.SLAVE)
    s = update_roles(RoleState(neutral, neutral), master, True, 5.0, 0.4)
    assert s.current == master


def test_the_end_of_a_command_switches_at_once():
    neutral = Roles(Role.NEUTRAL, Role.MASTER)
    master = Roles(Role.MASTER, Role.SLAVE)
    s = update_roles(RoleState(neutral, neutral), master, True, 5.0, 0.4)
    s = update_roles(s, master, True, 5.5, 0.4)
    s = update_roles(s, neutral, False, 6.0, 0.4)
    assert s.current == neutral and s.switches == 2
