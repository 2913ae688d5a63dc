"""``cocarry bench``: how fast the cycle, the planner and the simulator are on this machine.

Keys of ``--json`` (times in microseconds ``_us``, milliseconds ``_ms`` or seconds ``_s``):

- ``cycle``: for 10, 100 and 1000 polygon obstacles, ``median_us`` and ``p99_us`` of
  ``PIACycle.step`` without replanning or projections, in the quietest (lowest median)
  of ten blocks of 1500 ticks (15 s of control, 150 route refreshes each) after 1500 to
  warm up, and ``all_median_us`` and ``all_p99_us`` over all ten blocks;
- ``planner``: for the arena (5 cm grid) and 1000 × 1000 cells (and 4000 × 4000 with
  ``--full``): ``engine`` (numba or scipy), ``setup_s`` (rasterise, clearance, costs and
  scipy's graph), ``query_ms`` (one global plan: the optimal route from a corner to the
  goal in the far corner; numba's search stops once that route is exact, scipy's fills
  every cell), ``field_ms`` (until every cell's cost-to-go is known, the query included),
  ``peak_mib`` (peak resident memory of the process that planned, interpreter included)
  and ``growth_mib`` (of it, what set-up and query added);
- ``simulation``: for each built-in scenario, ``realtime_factor`` (simulated seconds per
  wall second, one core, the compiled code loaded first; the episode's set-up and its
  metrics included) of the fastest of five runs with ``volunteer1``, seed 0, taken in
  five rounds over the scenarios (``all_realtime_factors``: each run's, in order; the
  first run of a scenario plans its cost fields, the later ones find them planned, as
  the episodes after the first in a process do, see ``cocarry.planning.shared``), and
  its ``tick_us``: the mean tick's time in ``person_and_sensor``, ``cycle`` and
  ``record_and_world`` (recording the tick and the world's step); and the figures a
  10 Hz simulator reports (:func:`peer_figures`): ``whole_tick_us``,
  ``ticks_per_simulated_s`` and ``realtime_factor_at_10hz``; and the uncontended figures
  of all five runs (:func:`~cocarry.bench.timing.uncontended`: each block of 100 ticks
  at its fastest): ``uncontended_tick_us``, ``uncontended_wall_s`` and
  ``uncontended_realtime_factor``, the one the budget reads;
- ``run_s``: the wall time of the default ``cocarry run``, the median of three after one
  to warm up (with ``--full``; each in ``run_all_s``, the fastest in ``run_fastest_s``);
- ``import_s``: the time to import ``cocarry`` in a fresh interpreter (the fastest of
  three);
- ``user``: what a user waits for, as whole processes: ``simulate_s`` (``cocarry simulate
  paper3``, trajectory.png written: the median of three after one to warm up, each in
  ``simulate_all_s``, the fastest in ``simulate_fastest_s``), ``simulate_peak_mib`` (its
  peak resident memory) and ``scenarios_s`` (``cocarry scenarios``, the median of five;
  ``scenarios_fastest_s``);
- ``host``: the calibration (:mod:`cocarry.bench.calibration`): ``reference_us``, the
  fixed workload's time on the reference host, and for each stage (``user``, ``cycle``,
  ``planner``, ``simulation``, ``run``) its ``calibrations_us``, timed before and after
  each of the stage's measurements, and ``factor``, how many times slower than the
  reference host this host was then;
- ``budgets``: for each budget of the project (``cycle_median_us`` …,
  :mod:`cocarry.bench.budgets`), the ``limit`` (on the reference host), this host's
  ``value``, the stage's ``host_factor``, the value ``on_reference`` that the verdict
  reads, and whether it is ``met`` (``null`` when not measured in this run).

``cocarry bench --plot PATH`` also measures the scaling series (cycle at 10 to 3000
obstacles, planner from the arena to 2000 × 2000 cells) and draws them with the
simulation's real-time factors in one figure.

Benchmarks are measurements, not tests: nothing here asserts a budget.
"""

from __future__ import annotations

from typing import Any

from cocarry.bench.budgets import BUDGETS, Budget, budgets
from cocarry.bench.calibration import REFERENCE_US, calibrate, host_factor
from cocarry.bench.plot import plot_scaling
from cocarry.bench.timing import (
    _warm_up,
    bench_cycle,
    bench_import,
    bench_planner,
    bench_run,
    bench_simulations,
    bench_user,
    peer_figures,
)

__all__ = ["BUDGETS", "Budget", "budgets", "peer_figures", "plot_scaling", "run_bench"]


class _Stages:
    """The calibrations of each stage, taken around its measurements."""

    def __init__(self) -> None:
        self.calibrations: dict[str, list[float]] = {}

    def calibrate(self, stage: str) -> None:
        self.calibrations.setdefault(stage, []).append(calibrate())

    def around(self, stage: str, measure):
        """``measure()``, with a calibration before it and one after."""
        self.calibrate(stage)
        try:
            return measure()
        finally:
            self.calibrate(stage)

    def as_dict(self) -> dict[str, Any]:
        return {
            "reference_us": REFERENCE_US,
            "stages": {
                stage: {"calibrations_us": times, "factor": host_factor(min(times))}
                for stage, times in self.calibrations.items()
            },
        }


def run_bench(full: bool = False, progress=None, scaling: bool = False) -> dict[str, Any]:
    """Every measurement, each stage calibrated; ``full`` adds the 4000 × 4000 plan and
    the default run, ``scaling`` the series for the scaling figure."""
    from cocarry.scenarios import BUILTIN

    def say(text: str) -> None:
        if progress is not None:
            progress(text)

    stages = _Stages()
    out: dict[str, Any] = {"import_s": stages.around("user", bench_import)}
    say("whole processes: cocarry simulate paper3, cocarry scenarios")
    out["user"] = stages.around("user", bench_user)
    out["cycle"] = []
    for n in (10, 100, 1000, 3000) if scaling else (10, 100, 1000):
        say(f"cycle with {n} obstacles")
        out["cycle"].append(stages.around("cycle", lambda n=n: bench_cycle(n)))
    grids = [("arena", 156, 114), ("1000x1000", 1000, 1000)]
    if scaling:
        grids[1:1] = [("250x250", 250, 250), ("500x500", 500, 500)]
        grids.append(("2000x2000", 2000, 2000))
    if full:
        grids.append(("4000x4000", 4000, 4000))
    out["planner"] = []
    for name, cols, rows in grids:
        say(f"planner on {name}")
        out["planner"].append(
            stages.around("planner", lambda g=(name, cols, rows): bench_planner(*g))
        )
    _warm_up()
    say(f"simulation of {', '.join(BUILTIN)}, five rounds")
    out["simulation"] = bench_simulations(BUILTIN, between=lambda: stages.calibrate("simulation"))
    if full:
        say("the default cocarry run")
        out.update(stages.around("run", bench_run))
    out["host"] = stages.as_dict()
    out["budgets"] = budgets(out)
    return out
