"""Play scripts and the played person: no window needed."""

import math

import pytest

from cocarry.play import PlayedPerson, PlayInput, ScriptError, parse_script
from cocarry.scenarios import load_scenario
from cocarry.sim.world import HumanAction
from cocarry.types import IntentionKind


def test_script_events_come_in_time_order_with_taps_split_into_down_and_up():
    events = parse_script(
        """
events:
  - {t: 3.0, key: "3"}
  - {t: 1.0, pull: [0.25, -0.1]}
  - {t: 2.0, key: W, hold: 1.5}
  - {t: 4.0, release: true}
  - {t: 5.0, mouse: [1.5, 2.0]}
"""
    )
    kinds = [(e.t, e.kind, e.key or e.point) for e in events]
    assert kinds == [
        (1.0, "pull", (0.25, -0.1)),
        (2.0, "key_down", "w"),
        (3.0, "key_down", "3"),
        (3.0 + 0.2, "key_up", "3"),
        (3.5, "key_up", "w"),
        (4.0, "release", None),
        (5.0, "mouse", (1.5, 2.0)),
    ]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("events: [{t: 1, key: q}]", "unknown key 'q'"),
        ("events: [{t: 1, kee: '3'}]", "unknown key 'kee'"),
        ("events: [{key: '3'}]", "t must be a finite number"),
        ("events: [{t: .nan, key: '3'}]", "t must be a finite number"),
        ("events: [{t: -1, key: '3'}]", "t must be >= 0"),
        ("events: [{t: 1, key: '3', pull: [0, 0]}]", "exactly one of"),
        ("events: [{t: 1, pull: [0, .inf]}]", "two finite numbers"),
        ("events: [{t: 1, pull: [0, 0], hold: 1}]", "hold goes with key only"),
        ("events: [{t: 1, key: '3', hold: 0}]", "hold must be a positive"),
        ("events: [{t: 1, release: false}]", "release must be true"),
        ("events: {t: 1}", "events must be a list"),
        ("steps: []", "one key, events"),
        ("events: [\n  {t: 1, key: '3'},\n  [1, 2]]", "events[1] (line 3)"),
        ("events: [t: 1", "not valid YAML"),
    ],
)
def test_bad_scripts_say_what_is_wrong_and_where(text, message):
    with pytest.raises(ScriptError) as err:
        parse_script(text, "s.yaml")
    assert message in str(err.value)
    assert str(err.value).startswith("s.yaml")


@pytest.fixture(scope="module")
def paper4():
    return load_scenario("paper4")


def _person(loaded, inputs, enabled=True):
    p = loaded.cycle_params
    return PlayedPerson(
        inputs,
        loaded.grid,
        p.geometry.human_radius_m,
        0.01,
        enabled,
        p.intention.buttons,
    )


def _state(loaded):
    from cocarry.sim.world import ArmParams, World

    sim = loaded.sim_params
    world = World(
        loaded.obstacles,
        loaded.grid,
        loaded.cycle_params.geometry,
        sim,
        loaded.start,
        loaded.formation,
        ArmParams(),
    )
    return world.state()


def test_a_pull_holds_the_hand_that_far_from_the_bar_end_and_moves_with_it(paper4):
    s = _state(paper4)
    inputs = PlayInput(pull=(0.2, -0.1))
    action = _person(paper4, inputs).act(s)
    assert isinstance(action, HumanAction)
    hand = (s.human.x + action.hand_offset[0], s.human.y + action.hand_offset[1])
    assert hand == pytest.approx((s.handle[0] + 0.2, s.handle[1] - 0.1), abs=1e-12)
    assert action.hand_velocity == s.handle_velocity


def test_a_dragged_mouse_holds_the_hand_still_at_the_map_point(paper4):
    s = _state(paper4)
    action = _person(paper4, PlayInput(mouse=(1.0, 2.0))).act(s)
    hand = (s.human.x + action.hand_offset[0], s.human.y + action.hand_offset[1])
    assert hand == pytest.approx((1.0, 2.0), abs=1e-12)
    assert action.hand_velocity == (0.0, 0.0)


def test_walking_keys_accelerate_the_body_within_the_walking_limits(paper4):
    s = _state(paper4)
    person = _person(paper4, PlayInput(walk=(1.0, 0.0)))
    first = person.act(s).walk_velocity
    assert first == pytest.approx((2.0 * 0.01, 0.0))  # 2 m/s² for one 10 ms tick
    for _ in range(200):
        v = person.act(s).walk_velocity
    assert math.hypot(*v) == pytest.approx(1.0)  # the walking speed


def test_buttons_pass_through_when_enabled_and_are_logged(paper4):
    s = _state(paper4)
    inputs = PlayInput()
    person = _person(paper4, inputs)
    inputs.buttons[2] = True
    assert person.act(s).buttons == (False, False, True, False, False)
    assert person.act(s).buttons == (False, False, True, False, False)
    assert [(t, str(e)) for t, e in person.log] == [(s.t, "pressed button 3 (route_not_allowed)")]
    assert paper4.cycle_params.intention.buttons[2] is IntentionKind.ROUTE_NOT_ALLOWED


def test_buttons_do_nothing_where_the_scenario_has_none(paper4):
    s = _state(paper4)
    inputs = PlayInput()
    person = _person(paper4, inputs, enabled=False)
    inputs.buttons[0] = True
    assert person.act(s).buttons == (False,) * 5
    assert "buttons are off here" in person.log[0][1].text
