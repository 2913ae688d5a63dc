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
    assert set(b) == {budget.key for budget in BUDGETS}
    assert b["cycle_median_us"] == {
        "limit": 25.0, "value": 20.0, "host_factor": None, "on_reference": 20.0, "met": True
    }  # fmt: skip
    assert b["cycle_p99_us"]["met"] is False  # 160 > 150
    assert b["cycle_median_ratio_1000_to_10"]["value"] == 1.25
    assert b["planner_arena_ms"]["met"] is True
    assert b["simulation_min_realtime_factor"]["value"] == 210.0
    assert b["simulation_min_realtime_factor"]["met"] is True
    assert b["import_s"]["met"] is True


def test_the_whole_process_figures_are_judged_too():
    result = _result()
    result["user"] = {"simulate_s": 2.2, "simulate_peak_mib": 120.0, "scenarios_s": 0.3}
    b = budgets(result)
    assert (b["simulate_s"]["value"], b["simulate_s"]["met"]) == (2.2, False)
    assert b["simulate_peak_mib"]["met"] is True and b["scenarios_s"]["met"] is True


def test_unmeasured_budgets_are_none_and_minimum_budgets_fail_below():
    b = budgets(_result(median_1000=30.0, median_10=10.0, rtf=(250.0, 150.0)))
    assert (b["run_s"]["value"], b["run_s"]["met"]) == (None, None)
    assert b["simulate_s"]["met"] is None  # no whole-process figures in this result
    assert b["planner_4000x4000_mib"]["met"] is None
    assert b["cycle_median_ratio_1000_to_10"]["met"] is False  # 3.0 > 1.5
    assert b["simulation_min_realtime_factor"]["met"] is False  # the slowest scenario counts


def test_simulation_rounds_take_the_scenarios_in_turn_and_keep_the_fastest(monkeypatch):
    from cocarry import bench

    order, factors = [], iter([10.0, 20.0, 30.0, 25.0, 5.0, 40.0])

    def timed(name):
        order.append(name)
        rtf = next(factors)
        wall = 10.0 / rtf
        return {"scenario": name, "realtime_factor": rtf, "simulated_s": 10.0,
                "wall_s": wall, "block_s": [wall / 2], "block_ticks": 100}  # fmt: skip

    monkeypatch.setattr(bench.timing, "_time_episode", timed)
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


def _calibrated(result, **factors):
    result["host"] = {
        "reference_us": 100.0,
        "stages": {
            stage: {"calibrations_us": [100.0 * f, 130.0 * f]} for stage, f in factors.items()
        },
    }
    return result


def test_a_slow_host_is_judged_on_what_the_reference_host_would_measure():
    # the cycle stage's fastest calibration took 150 µs where the reference's takes 100:
    # the host ran 1.5× slower, so its 30 µs median is 20 µs on the reference (met), its
    # p99 of 160 µs 106.7 µs (met); the 1000/10 ratio is a ratio of one stage: as measured
    result = _calibrated(_result(median_1000=30.0, median_10=24.0, rtf=(150.0, 140.0)),
                         cycle=1.5, simulation=1.6)  # fmt: skip
    b = budgets(result)
    assert b["cycle_median_us"]["host_factor"] == pytest.approx(1.5)
    assert b["cycle_median_us"]["on_reference"] == pytest.approx(20.0)
    assert b["cycle_median_us"]["met"] is True
    assert b["cycle_p99_us"]["on_reference"] == pytest.approx(160.0 / 1.5)
    assert b["cycle_p99_us"]["met"] is True
    assert b["cycle_median_ratio_1000_to_10"]["host_factor"] is None
    assert b["cycle_median_ratio_1000_to_10"]["on_reference"] == pytest.approx(1.25)
    # a rate is multiplied: 140× on a host 1.6× slower is 224× on the reference
    assert b["simulation_min_realtime_factor"]["on_reference"] == pytest.approx(224.0)
    assert b["simulation_min_realtime_factor"]["met"] is True
    # a stage that was not calibrated is judged as measured
    assert b["planner_arena_ms"]["host_factor"] is None


def test_the_same_code_gets_the_same_verdict_in_a_busy_and_a_quiet_hour():
    # the busy hour: every time 1.4× longer, every rate 1.4× lower, and the calibration
    # 1.4× slower with them
    quiet = _calibrated(_result(median_1000=20.0, rtf=(250.0, 210.0)), cycle=1.0, simulation=1.0)
    busy = _calibrated(
        _result(median_1000=28.0, median_10=16.0 * 1.4, rtf=(250.0 / 1.4, 150.0)),
        cycle=1.4,
        simulation=1.4,
    )
    busy["cycle"][1]["p99_us"] = 160.0 * 1.4
    quiet, busy = budgets(quiet), budgets(busy)
    assert {k: v["met"] for k, v in quiet.items()} == {k: v["met"] for k, v in busy.items()}
    assert busy["simulation_min_realtime_factor"]["on_reference"] == pytest.approx(210.0)
    assert busy["cycle_p99_us"]["on_reference"] == pytest.approx(160.0)
    # judged raw, the busy hour would fail the simulation budget
    assert busy["simulation_min_realtime_factor"]["value"] < 200.0


def test_uncontended_takes_each_block_at_its_fastest_over_the_runs():
    from cocarry.bench.timing import uncontended

    # two runs of 300 ticks, 10 s simulated; the first run lost its second block to
    # another process, the second its first: the fastest blocks are 3, 3 and 2 ms, and
    # the set-up and metrics at their fastest 4 ms (19 - 14 against 13 - 9)
    runs = [
        {"block_s": [0.003, 0.009, 0.002], "wall_s": 0.019},
        {"block_s": [0.004, 0.003, 0.002], "wall_s": 0.013},
    ]
    for run in runs:
        run.update(block_ticks=300, simulated_s=10.0)
    got = uncontended(runs)
    assert got["uncontended_tick_us"] == pytest.approx(8e-3 / 300 * 1e6)
    assert got["uncontended_wall_s"] == pytest.approx(0.008 + 0.004)
    assert got["uncontended_realtime_factor"] == pytest.approx(10.0 / 0.012)


def test_the_calibration_workload_is_fixed():
    from cocarry.bench.calibration import calibrate, calibration_work, host_factor

    assert calibration_work() == calibration_work()  # the same work each time
    assert calibrate(units=3) > 0.0
    assert host_factor(150.0, 100.0) == 1.5


def test_the_scaling_figure_names_its_axes_and_budgets(tmp_path):
    from cocarry.bench import plot_scaling
    from tests.experiments.test_figure_notes import check, notes_of

    result = {
        "cycle": [{"obstacles": n, "median_us": 8.0, "p99_us": 30.0} for n in (10, 1000)],
        "planner": [
            {"grid": g, "cells": c, "query_ms": 1.0, "field_ms": 2.0, "setup_s": 0.01}
            for g, c in (("arena", 17784), ("1000x1000", 10**6))
        ],
        "simulation": [{"scenario": "paper1", "realtime_factor": 250.0}],
    }
    path = tmp_path / "scaling.png"
    plot_scaling(result, path)
    notes = notes_of(path)
    check(notes, y_only=True)  # the third panel's x: the scenarios by name
    assert "budget: 200× (on the reference host)" in notes["legend"]
