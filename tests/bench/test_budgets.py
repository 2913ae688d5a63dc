"""The budget table of ``cocarry bench`` (judging numbers, never timing anything)."""

import pytest

from cocarry.bench import BUDGETS, budgets


def _result(median_1000=20.0, median_10=16.0, rtf=(250.0, 210.0)):
    return {
        "import_s": 0.3,
        "cycle": [
            {"obstacles": 10, "median_us": median_10, "p99_us": 90.0},
            {"obstacles": 1000, "median_us": median_1000, "p99_us": 160.0},
        ],
        "planner": [{"grid": "arena", "cells": 1, "setup_s": 0.0, "query_ms": 4.0, "peak_mib": 1}],
        "simulation": [{"realtime_factor": r} for r in rtf],
    }


def test_each_budget_is_judged_on_its_own_figure():
    b = budgets(_result())
    assert set(b) == {key for key, _, _ in BUDGETS}
    assert b["cycle_median_us"] == {"limit": 25.0, "value": 20.0, "met": True}
    assert b["cycle_p99_us"]["met"] is False  # 160 > 150
    assert b["cycle_median_ratio_1000_to_10"]["value"] == 1.25
    assert b["planner_arena_ms"]["met"] is True
    assert b["simulation_min_realtime_factor"] == {"limit": 200.0, "value": 210.0, "met": True}
    assert b["import_s"]["met"] is True


def test_the_whole_process_figures_are_judged_too():
    result = _result()
    result["user"] = {"simulate_s": 2.2, "simulate_peak_mib": 120.0, "scenarios_s": 0.3}
    b = budgets(result)
    assert b["simulate_s"] == {"limit": 1.5, "value": 2.2, "met": False}
    assert b["simulate_peak_mib"]["met"] is True and b["scenarios_s"]["met"] is True


def test_unmeasured_budgets_are_none_and_minimum_budgets_fail_below():
    b = budgets(_result(median_1000=30.0, median_10=10.0, rtf=(250.0, 150.0)))
    assert b["run_s"] == {"limit": 8.0, "value": None, "met": None}
    assert b["simulate_s"]["met"] is None  # no whole-process figures in this result
    assert b["planner_4000x4000_mib"]["met"] is None
    assert b["cycle_median_ratio_1000_to_10"]["met"] is False  # 3.0 > 1.5
    assert b["simulation_min_realtime_factor"]["met"] is False  # the slowest scenario counts


def test_simulation_rounds_take_the_scenarios_in_turn_and_keep_the_fastest(monkeypatch):
    from cocarry import bench

    order, factors = [], iter([10.0, 20.0, 30.0, 25.0, 5.0, 40.0])

    def timed(name):
        order.append(name)
        return {"scenario": name, "realtime_factor": next(factors)}

    monkeypatch.setattr(bench, "_time_episode", timed)
    out = bench.bench_simulations(["a", "b"], rounds=3)
    assert order == ["a", "b", "a", "b", "a", "b"]
    assert [r["scenario"] for r in out] == ["a", "b"]
    assert [r["realtime_factor"] for r in out] == [30.0, 40.0]
    assert out[0]["all_realtime_factors"] == [10.0, 30.0, 5.0]
    assert out[1]["all_realtime_factors"] == [20.0, 25.0, 40.0]


def test_the_peers_figures_from_hand_numbers():
    from cocarry import bench

    # 1500 ticks took 0.105 s for 15 s simulated: 70 µs a tick, 100 Hz; at 10 Hz that
    # tick would give 1 / (10 × 70 µs) = 1428.6× real time
    got = bench.peer_figures(0.105, 1500, 15.0)
    assert got["whole_tick_us"] == pytest.approx(70.0)
    assert got["ticks_per_simulated_s"] == pytest.approx(100.0)
    assert got["realtime_factor_at_10hz"] == pytest.approx(1e6 / 700.0)
