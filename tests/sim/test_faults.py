"""Injected faults: the robot's reaction in the trace, and invariants under random faults."""

import math

import numpy as np
import pytest

from cocarry.experiments.episode.loop import run_episode
from cocarry.humans import get_profile
from cocarry.params import LimitParams
from cocarry.scenarios import BUILTIN, parse_scenario
from cocarry.scenarios.loader import builtin_text
from cocarry.sim.faults import KINDS

LIMITS = LimitParams()


def run_with(faults: str, scenario: str = "paper4", seed: int = 0, human: str = "volunteer1"):
    text = builtin_text(scenario) + "faults:\n" + faults
    return run_episode(parse_scenario(text, f"{scenario}+faults"), get_profile(human), seed)


def column(result, name):
    return np.array([row[name] for row in result.trace])


BASE_PERIOD_S = 0.01  # the simulated base's own clock: one command per 100 Hz tick


def limit_violations(result) -> int:
    """Ticks whose command breaks a limit on the base's own clock: each command is applied
    for one tick of the simulation, whatever the cycle's (jittered) clock measured."""
    return commands_off_limits(column(result, "v_cmd"), column(result, "omega_cmd"))


def commands_off_limits(v: np.ndarray, w: np.ndarray) -> int:
    bad = ~(np.isfinite(v) & np.isfinite(w))
    bad |= (v < LIMITS.v_min_mps - 1e-9) | (v > LIMITS.v_max_mps + 1e-9)
    bad |= np.abs(w) > LIMITS.omega_max_radps + 1e-9
    # from rest before the first tick
    dv, dw = np.abs(np.diff(v, prepend=0.0)), np.abs(np.diff(w, prepend=0.0))
    bad |= dv > LIMITS.accel_max_mps2 * BASE_PERIOD_S + 1e-9
    bad |= dw > LIMITS.alpha_max_radps2 * BASE_PERIOD_S + 1e-9
    return int(np.count_nonzero(bad))


def assert_within_limits(result) -> int:
    assert limit_violations(result) == 0
    return len(result.trace)


def assert_stops_and_resumes(result, reason: str, begins: float, ends: float) -> None:
    t, v = column(result, "t"), column(result, "v_cmd")
    faults = column(result, "fault")
    flagged = t[np.char.find(faults.astype(str), reason) >= 0]
    assert flagged.size, f"no tick says {reason!r}"
    assert begins - 0.011 <= flagged.min() <= begins + 0.12  # at once, or once stale
    assert flagged.max() <= ends + 0.02
    start = flagged.min()
    v0 = abs(v[t < start][-1])
    during = (t >= start) & (t <= flagged.max())
    # no faster than the deceleration limit allows, and at rest once it has had the time
    bound = np.maximum(v0 - LIMITS.accel_max_mps2 * (t[during] - start + 0.01), 0.0)
    assert np.all(np.abs(v[during]) <= bound + 1e-9)
    rest_by = start + v0 / LIMITS.accel_max_mps2 + 0.02
    assert np.all(np.abs(v[during & (t > rest_by)]) < 1e-9)
    assert not any(faults[t > ends + 0.05]) or result.metrics["end_reason"] == "goal reached"
    assert result.metrics["success"] and result.metrics["collisions"] == 0  # resumed, reached
    assert result.metrics["safety_stops"] >= 1 and result.metrics["time_stopped_s"] > 0
    assert_within_limits(result)


def test_wrist_dropout_stops_once_stale_and_resumes():
    r = run_with("  - {kind: wrench_dropout, start_s: 3.0, duration_s: 1.0}\n")
    assert_stops_and_resumes(r, "wrench is stale", 3.1, 4.0)


def test_nan_readings_stop_at_once():
    r = run_with("  - {kind: wrench_nan, start_s: 3.0, duration_s: 0.5}\n")
    assert_stops_and_resumes(r, "wrench is not finite", 3.0, 3.5)
    r = run_with("  - {kind: wrench_nan, start_s: 3.0, duration_s: 0.5, value: inf}\n")
    assert_stops_and_resumes(r, "wrench is not finite", 3.0, 3.5)


def test_a_spike_beyond_range_trips_the_force_limit():
    r = run_with("  - {kind: spike, start_s: 3.0, duration_s: 0.3, force_N: 500}\n")
    assert_stops_and_resumes(r, "above the safety limit", 3.0, 3.3)
    # the sensor saturates at its range: the cycle never sees 500 N
    assert np.max(np.abs(column(r, "wrench_fx"))) <= 200.0 + 1e-9


def test_motion_capture_dropout_stops_once_stale():
    r = run_with("  - {kind: pose_dropout, start_s: 3.0, duration_s: 1.0}\n")
    assert_stops_and_resumes(r, "pose is stale", 3.1, 4.0)


def test_a_person_pulling_past_the_safety_limit_stops_the_robot():
    r = run_with("  - {kind: over_force, start_s: 3.0, duration_s: 0.5, force_N: 300}\n")
    assert_stops_and_resumes(r, "above the safety limit", 3.0, 3.55)


def test_a_person_letting_go_takes_the_human_force_away():
    r = run_with("  - {kind: let_go, start_s: 2.0, duration_s: 2.0}\n")
    t, force = column(r, "t"), column(r, "human_force_N")
    assert np.all(force[(t > 2.0) & (t < 4.0)] == 0.0)
    assert r.metrics["success"] and r.metrics["collisions"] == 0
    assert_within_limits(r)


def test_a_stuck_button_is_one_press_and_a_bouncing_one_is_debounced():
    stuck = run_with("  - {kind: button_stuck, button: 4, start_s: 1.0, duration_s: 5.0}\n")
    assert stuck.metrics["button_presses"] == 1 + 1  # the stuck button once, the person's own
    bouncing = run_with(
        "  - {kind: button_bounce, button: 4, start_s: 1.0, duration_s: 2.0, period_s: 0.05}\n"
    )
    # toggling every 0.05 s for 2 s is 20 rising edges; 0.3 s debouncing lets 7 through
    assert 5 <= bouncing.metrics["button_presses"] - 1 <= 8
    for r in (stuck, bouncing):
        assert r.metrics["success"] and r.metrics["collisions"] == 0
        assert_within_limits(r)


@pytest.mark.parametrize(
    "fault",
    [
        "  - {kind: bias_drift, start_s: 1.0, rate_N_per_s: [2.0, -1.0], duration_s: 3.0}\n",
        "  - {kind: jitter, std_s: 0.004}\n",
        "  - {kind: latency, delay_s: 0.05}\n",
    ],
)
def test_drift_jitter_and_latency_keep_the_robot_safe(fault):
    r = run_with(fault)
    assert r.metrics["success"] and r.metrics["collisions"] == 0
    assert_within_limits(r)


ALONE = {  # every fault kind, as the soak runs it alone
    "wrench_dropout": "{kind: wrench_dropout, rate_per_s: 0.3, duration_s: 0.25}",
    "wrench_nan": "{kind: wrench_nan, start_s: 3.0, duration_s: 0.4}",
    "bias_drift": "{kind: bias_drift, rate_N_per_s: [0.5, 0.3]}",
    "spike": "{kind: spike, start_s: 4.0, duration_s: 0.05, force_N: 400}",
    "jitter": "{kind: jitter, std_s: 0.003}",
    "latency": "{kind: latency, delay_s: 0.02}",
    "pose_dropout": "{kind: pose_dropout, start_s: 3.0, duration_s: 0.5}",
    "button_stuck": "{kind: button_stuck, button: 4, start_s: 2.0, duration_s: 3.0}",
    "button_bounce": "{kind: button_bounce, button: 4, start_s: 1, duration_s: 2, period_s: 0.05}",
    "let_go": "{kind: let_go, start_s: 2.0, duration_s: 1.0}",
    "over_force": "{kind: over_force, start_s: 3.0, duration_s: 0.3, force_N: 300}",
}
COMBINED = {  # several at once, the jittered clock in each
    "sensor": ("jitter", "wrench_dropout", "bias_drift", "latency", "spike"),
    "person": ("jitter", "let_go", "over_force", "button_bounce"),
    "inputs": ("jitter", "wrench_nan", "pose_dropout", "button_stuck", "latency"),
}


def test_soak_holds_the_limits_on_the_base_clock_under_every_fault_alone_and_combined():
    assert set(ALONE) == set(KINDS)
    runs = [(name, (name,)) for name in ALONE] + list(COMBINED.items())
    ticks = 0
    violations: dict[str, int] = {}
    for name, kinds in runs:
        faults = "".join(f"  - {ALONE[kind]}\n" for kind in kinds)
        seeds = (0, 1) if len(kinds) > 1 else (0,)
        for i, scenario in enumerate(BUILTIN):
            for seed in seeds:
                human = ("volunteer1", "volunteer3")[(i + seed) % 2]
                r = run_with(faults, scenario, seed, human=human)
                assert r.trace, (name, scenario, seed)
                assert math.isfinite(r.metrics["min_clearance_m"])
                ticks += len(r.trace)
                violations[name] = violations.get(name, 0) + limit_violations(r)
    print(f"\nsoak: {ticks} ticks: {violations}")
    assert ticks >= 100_000
    assert sum(violations.values()) == 0, violations


def test_the_soak_check_catches_a_command_that_jumps_on_the_base_clock():
    r = run_with("  - {kind: jitter, std_s: 0.003}\n")
    v, w = column(r, "v_cmd"), column(r, "omega_cmd")
    assert commands_off_limits(v, w) == 0
    k = len(v) // 2
    v[k] += LIMITS.accel_max_mps2 * BASE_PERIOD_S * 1.5  # one tick's jump, half over
    assert commands_off_limits(v, w) >= 1
