"""The stress suite's buildings with signs: the generator, and the paper's effect on them."""

import numpy as np
import pytest
import shapely

from cocarry.experiments.batches.buildings import (
    BUILDING_KINDS,
    SIGNED_KINDS,
    _way_round,
    generate_buildings,
)
from cocarry.experiments.batches.stress import signed_effect, signed_lines
from cocarry.experiments.episode.metrics import forbidden_ticks
from cocarry.humans.knowledge import Sign
from cocarry.scenarios import load_scenario
from cocarry.types import Formation


def test_each_kind_is_seeded_on_its_own_and_its_way_round_is_the_kinds(tmp_path):
    two = generate_buildings(2, 4, tmp_path / "two")
    three = generate_buildings(3, 4, tmp_path / "three")
    names = sorted(p.name for p in two)
    assert len(two) == 2 * (2 * len(SIGNED_KINDS) + 1)  # signed ones twice: with buttons too
    # a kind's first layouts do not depend on how many are drawn, nor on the other kinds
    for p in two:
        assert p.read_text() == (tmp_path / "three" / p.name).read_text()
    assert len(three) > len(two)
    assert {n.split("-", 1)[1].removesuffix(".yaml") for n in names} == {
        *BUILDING_KINDS,
        *(f"{k}+buttons" for k in SIGNED_KINDS),
    }
    expected = {"signed_narrow": Formation.IN_LINE, "signed_wide": Formation.SIDE_BY_SIDE,
                "racks": Formation.SIDE_BY_SIDE}  # fmt: skip
    for p in two:
        loaded = load_scenario(p)
        kind = p.stem.split("-", 1)[1]
        assert loaded.scenario.buttons_enabled is kind.endswith("+buttons")
        kind = kind.removesuffix("+buttons")
        if kind == "office":
            assert loaded.arrival is Formation.IN_LINE and not loaded.signs
        else:
            assert len(loaded.signs) == 1 and _way_round(loaded) is expected[kind]
    assert generate_buildings(2, 5, tmp_path / "other")[0].read_text() != two[0].read_text()


def test_the_ticks_in_a_closed_region_are_counted_by_hand():
    square = shapely.box(0.0, 0.0, 1.0, 1.0)
    signs = [Sign((5.0, 5.0), 3.0, square), Sign((5.0, 5.0), 3.0, shapely.box(2, 2, 3, 3))]
    x = np.array([0.5, 1.5, 0.99, 2.5, -0.1])
    y = np.array([0.5, 0.5, 0.01, 2.5, 0.5])
    assert forbidden_ticks(signs, x, y) == 3
    assert forbidden_ticks([], x, y) == 0


def _row(kind, effort, to_replan, adversarial, collaborative, ok=True, inside=0.0):
    roles = {"master": 0.0, "slave": 0.0, "neutral": 0.0}
    return {
        "kind": kind, "cause": "" if ok else "stuck", "sign_seen_s": 1.0,
        "sign_to_replan_s": to_replan, "effort_sign_to_replan_Ns": effort,
        "time_in_forbidden_after_sign_s": inside,
        "roles_sign_to_replan": {**roles, "adversarial": adversarial,
                                 "collaborative": 1 - adversarial},
        "roles_after_replan": {**roles, "adversarial": 1 - collaborative,
                               "collaborative": collaborative},
    }  # fmt: skip


def test_the_signed_effect_and_its_claims_from_hand_made_rows():
    rows = [
        _row("racks", 800.0, 20.0, 0.9, 0.8),
        _row("racks", 600.0, 10.0, 0.7, 0.6, ok=False, inside=0.5),
        _row("racks+buttons", 20.0, 1.0, 0.0, 0.9),
        {"kind": "boxes", "cause": "", "sign_seen_s": None},  # no sign: not a signed kind
    ]
    effect = signed_effect(rows)
    assert list(effect) == ["racks"]
    plain = effect["racks"]["without buttons"]
    assert plain["episodes"] == 2 and plain["succeeded"] == 1
    assert plain["effort_sign_to_replan_Ns"] == pytest.approx(700.0)
    assert plain["sign_to_replan_s"] == pytest.approx(15.0)
    assert plain["adversarial_to_replan"] == pytest.approx(0.8)
    assert plain["collaborative_after_replan"] == pytest.approx(0.7)
    assert plain["time_in_forbidden_after_sign_s"] == pytest.approx(0.5)
    assert effect["racks"]["claims"] == {
        "buttons cut the effort": True,
        "adversarial until the replan, collaborative after": True,
    }
    # the buttons costing more, and a person who never turned adversarial: neither holds
    worse = signed_effect(
        [_row("racks", 10.0, 5.0, 0.2, 0.8), _row("racks+buttons", 50.0, 1, 0, 1)]
    )
    assert set(worse["racks"]["claims"].values()) == {False}
    # with the inference on, the robot adopts the refusal before the person must fight:
    # only the collaboration after the replan is the claim
    inferred = signed_effect([_row("racks", 100.0, 4.0, 0.1, 0.9)], inferred=True)
    assert inferred["racks"]["claims"] == {"collaborative after the replan (inferred)": True}
    lines = signed_lines(effect)
    assert any("racks" in line and "1/2 arrived" in line and "700 N·s" in line for line in lines)
    assert any("[agrees] buttons cut the effort" in line for line in lines)
    assert any("[does not hold]" in line for line in signed_lines(worse))


def test_a_refusal_in_a_passage_names_the_task_goal_not_the_sub_goal(tmp_path):
    """Seed 1's building 15, side way with buttons, volunteer3: inside the side way the
    person presses "route not allowed" again; no way is left, and the rejection says so
    of the scenario's goal, naming the passage's sub-goal as what it is."""
    from cocarry.experiments.batches.buildings import generate_buildings
    from cocarry.experiments.episode.loop import run_episode
    from cocarry.humans import get_profile
    from cocarry.scenarios import load_scenario

    paths = generate_buildings(16, 1, tmp_path)
    path = next(p for p in paths if p.name == "building015-signed_narrow+buttons.yaml")
    loaded = load_scenario(str(path))
    result = run_episode(loaded, get_profile("volunteer3"), 0)
    rejected = [e["text"] for e in result.events if e["kind"] == "rejected"]
    gx, gy = loaded.scenario.goal
    assert rejected, "the refusal in the side way is rejected"
    for text in rejected:
        if "no collision-free route" in text:
            assert f"to goal ({gx:.2f}, {gy:.2f})" in text
            assert "by way of the narrow passage asked for, its sub-goal" in text
