"""Metrics on small synthetic traces, checked by hand."""

import numpy as np
import pytest

from cocarry.experiments.episode.metrics import (
    along_bar,
    effort,
    press_latencies,
    rms_jerk,
    role_fractions,
    role_segments,
    work,
)

DT = 0.01


def test_a_constant_10_N_for_2_s_is_20_Ns_of_effort():
    assert effort(np.full(200, 10.0), DT) == pytest.approx(20.0)


def test_work_splits_into_helping_and_braking():
    # 10 N along +x on a point moving at 0.5 m/s for 2 s: 5 W × 2 s = 10 J of positive work;
    # then 1 s against the motion: -5 J
    fx = np.full(300, 10.0)
    vx = np.concatenate([np.full(200, 0.5), np.full(100, -0.5)])
    zero = np.zeros(300)
    positive, negative = work(fx, zero, vx, zero, DT)
    assert positive == pytest.approx(10.0)
    assert negative == pytest.approx(-5.0)


def test_rms_jerk_of_a_parabolic_velocity():
    # v = t² has constant second derivative 2 (m/s³)
    t = np.arange(0, 2, DT)
    assert rms_jerk(t**2, DT) == pytest.approx(2.0, rel=1e-6)
    assert rms_jerk(np.full(100, 0.7), DT) == 0.0


def test_force_along_the_bar():
    # a 10 N force at 30° to a bar pointing along +x has 8.66 N along it
    f = along_bar(
        np.array([10 * np.cos(np.pi / 6)]), np.array([10 * np.sin(np.pi / 6)]), np.array([0.0])
    )
    assert f[0] == pytest.approx(8.660254)
    assert along_bar(np.array([0.0]), np.array([5.0]), np.array([np.pi / 2]))[0] == pytest.approx(
        5.0
    )


def test_role_fractions_switches_and_dwell():
    roles = ["collaborative"] * 6 + ["adversarial"] * 2 + ["collaborative"] * 2
    fractions = role_fractions(roles)
    assert fractions["collaborative"] == pytest.approx(0.8)
    assert fractions["adversarial"] == pytest.approx(0.2)
    assert sum(fractions.values()) == pytest.approx(1.0)
    # 2 switches, 3 stretches over 10 ticks of 0.5 s: 5 s / 3
    assert role_segments(roles, 0.5) == (2, pytest.approx(5.0 / 3))


def test_latency_from_a_press_to_the_replan():
    buttons = ["00000", "00100", "00100", "00000", "00000"]
    events = ["", "", "", "replanned", ""]
    t = np.array([0.0, 0.1, 0.2, 0.3, 0.4])
    assert press_latencies(buttons, events, t) == [pytest.approx(0.2)]
    assert press_latencies(["00000"] * 3, [""] * 3, t[:3]) == []


def test_the_metrics_say_how_long_the_collision_monitor_held_the_robot():
    from cocarry.experiments.episode.loop import monitor_of, run_episode
    from cocarry.humans.profiles import get_profile
    from cocarry.scenarios.loader import load_scenario

    assert monitor_of("collision monitor: stop") == "stop" and monitor_of("goal reached") == ""
    loaded = load_scenario("paper2")
    result = run_episode(loaded, get_profile("volunteer3"), 4)  # pressed against a corner
    monitor = result.trace.column("monitor")
    dt = loaded.sim_params.dt
    m = result.metrics
    assert m["time_monitor_stopped_s"] == pytest.approx(dt * monitor.count("stop"))
    assert m["time_monitor_slowed_s"] == pytest.approx(dt * sum(1 for x in monitor if x))
    assert 0 < m["time_monitor_stopped_s"] < m["time_monitor_slowed_s"]
    assert set(monitor) <= {"", "slow", "slide", "stop"}


def test_an_arrival_with_a_contact_is_told_as_such():
    from cocarry.experiments.episode.metrics import count, outcome, touched

    one = [{"t": 27.64, "body": "bar", "x": 11.2, "y": 4.0}]
    assert touched(one) == "arrived, but the bar touched an obstacle at (11.20, 4.00) at 27.6 s"
    three = one + [{"t": 30.0, "body": "robot", "x": 1.0, "y": 1.0}] * 2
    assert touched(three).endswith("at 27.6 s (the first of 3 contacts)")
    m = {"success": False, "end_reason": "goal reached", "failure": touched(one)}
    assert outcome(m) == touched(one)  # never "no success (goal reached)"
    assert outcome({"success": True, "end_reason": "goal reached"}) == "success (goal reached)"
    assert outcome({"success": False, "end_reason": "stuck", "failure": ""}) == "no success (stuck)"
    assert (count(1, "collision"), count(2, "collision")) == ("1 collision", "2 collisions")
