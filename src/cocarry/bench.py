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
  ``ticks_per_simulated_s`` and ``realtime_factor_at_10hz``;
- ``run_s``: the wall time of the default ``cocarry run``, the median of three after one
  to warm up (with ``--full``; each in ``run_all_s``);
- ``import_s``: the time to import ``cocarry`` in a fresh interpreter;
- ``user``: what a user waits for, as whole processes: ``simulate_s`` (``cocarry simulate
  paper3``, trajectory.png written: the median of three after one to warm up, each in
  ``simulate_all_s``), ``simulate_peak_mib`` (its peak resident memory) and
  ``scenarios_s`` (``cocarry scenarios``, the median of five);
- ``budgets``: for each budget of the project (``cycle_median_us`` …), the ``limit``, the
  measured ``value`` and whether it is ``met`` (``null`` when not measured in this run).

``cocarry bench --plot PATH`` also measures the scaling series (cycle at 10 to 3000
obstacles, planner from the arena to 2000 × 2000 cells) and draws them with the
simulation's real-time factors in one figure.

Benchmarks are measurements, not tests: nothing here asserts a budget.
"""

from __future__ import annotations

import math
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np


def _obstacles(n: int, rng: np.random.Generator):
    from cocarry.planning import ObstacleMap, box

    size = max(8.0, math.sqrt(n) * 2.5)  # constant density: about one obstacle per 6 m²
    polys = []
    while len(polys) < n:
        x, y = rng.uniform(0.5, size - 0.5, 2)
        if abs(x - 2.0) < 1.6 and abs(y - 2.0) < 1.6:
            continue  # leave the pair room
        polys.append(box(float(x), float(y), 0.25, 0.25))
    return ObstacleMap((0.0, 0.0, size, size), polys), size


def bench_cycle(n_obstacles: int, steps: int = 16500, blocks: int = 10) -> dict[str, float]:
    from cocarry import CycleParams, Perception, PIACycle, Pose2D, Twist2D, Wrench2D
    from cocarry.params import AwarenessParams

    obstacles, size = _obstacles(n_obstacles, np.random.default_rng(0))
    params = CycleParams(awareness=AwarenessParams(projections_enabled=False))
    goal = next(
        (x, y)
        for x in np.arange(size - 1.3, 1.3, -0.25)
        for y in (size - 1.3, size / 2)
        if obstacles.clearance(float(x), float(y)) > 1.25
    )
    cycle = PIACycle(obstacles, goal=(float(goal[0]), float(goal[1])), params=params)
    times = np.empty(steps)
    for k in range(steps):
        p = Perception(
            t=k * 0.01,
            robot=Pose2D(1.6, 1.6, 0.4),
            human=Pose2D(1.7, 3.0, 0.4),
            wrench=Wrench2D(4.0, 1.0, 0.0),
            robot_twist=Twist2D(0.0, 0.0),
            sensor_yaw=math.pi / 2,
        )
        start = time.perf_counter()
        cycle.step(p)
        times[k] = time.perf_counter() - start
    times = times[steps - steps // (blocks + 1) * blocks :] * 1e6  # past the first plan
    # the quietest stretch: a shared machine's speed comes and goes (the same loop here
    # takes 9 to 16 ms from one moment to the next), and a slow stretch can double every
    # figure of a block it falls into
    quietest = min(np.array_split(times, blocks), key=np.median)
    return {
        "obstacles": n_obstacles,
        "median_us": float(np.median(quietest)),
        "p99_us": float(np.percentile(quietest, 99)),
        "all_median_us": float(np.median(times)),
        "all_p99_us": float(np.percentile(times, 99)),
    }


def _plan_once(cols: int, rows: int) -> dict[str, Any]:
    """Set up and query one plan in this process (``bench_planner`` runs it fresh)."""
    import resource

    from cocarry.planning import GridPlanner, ObstacleMap, box, rasterise

    res = 0.05
    w, h = cols * res, rows * res
    blocks = [
        box(w * fx, h * fy, w * 0.08, h * 0.3) for fx, fy in ((0.3, 0.35), (0.55, 0.65), (0.8, 0.4))
    ]
    # compile (or load the cached kernels) before anything is timed
    tiny = GridPlanner(rasterise(ObstacleMap((0.0, 0.0, 2.0, 2.0), []), res))
    tiny.plan((1.5, 1.5), 0.3).route_from(0.5, 0.5)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    start = time.perf_counter()
    planner = GridPlanner(rasterise(ObstacleMap((0.0, 0.0, w, h), blocks), res))
    planner._base_for(0.3)  # blocked cells and costs (and scipy's weights), once per formation
    setup = time.perf_counter() - start
    start = time.perf_counter()
    field = planner.plan((w - 0.6, h - 0.6), 0.3)
    field.route_from(0.6, 0.6)
    query = time.perf_counter() - start
    _ = field.cost_to_go  # the rest of the field (numba searches only as far as routes need)
    complete = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    return {
        "cells": cols * rows,
        "engine": planner.engine,
        "setup_s": setup,
        "query_ms": query * 1e3,
        "field_ms": complete * 1e3,
        "peak_mib": peak / 1024,
        "growth_mib": (peak - before) / 1024,
    }


def bench_planner(name: str, cols: int, rows: int) -> dict[str, Any]:
    """One plan in a fresh process: set-up, query, and that process's peak memory (RSS,
    which also counts the compiled kernel's arrays that tracemalloc cannot see)."""
    import json

    code = f"import json, cocarry.bench as b; print(json.dumps(b._plan_once({cols}, {rows})))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return {"grid": name, **json.loads(out.stdout.strip().splitlines()[-1])}


def bench_simulation(scenario: str, repeats: int = 3) -> dict[str, Any]:
    """The fastest of ``repeats`` runs of :func:`_time_episode`, with every run's factor."""
    return bench_simulations([scenario], repeats)[0]


def bench_simulations(scenarios: Sequence[str], rounds: int = 5) -> list[dict[str, Any]]:
    """For each scenario, the fastest of ``rounds`` runs of :func:`_time_episode`, with
    every run's factor in the order run. The rounds take the scenarios in turn, so the
    runs of one scenario are spread over the whole measurement: a minute in which the
    machine is busy with something else slows one run of each, not all of them."""
    runs: dict[str, list[dict[str, Any]]] = {name: [] for name in scenarios}
    for _ in range(rounds):
        for name in scenarios:
            runs[name].append(_time_episode(name))
    out = []
    for name in scenarios:
        best = max(runs[name], key=lambda r: r["realtime_factor"])
        out.append({**best, "all_realtime_factors": [r["realtime_factor"] for r in runs[name]]})
    return out


def _time_episode(scenario: str) -> dict[str, Any]:
    """One episode (volunteer1, seed 0) as ``run_episode`` runs it, timed part by part."""
    from cocarry.experiments.episode import Episode
    from cocarry.humans import get_profile
    from cocarry.scenarios import load_scenario

    loaded = load_scenario(scenario)
    clock = time.perf_counter
    person = cycle = record = 0.0  # the tick's parts (s), in locals: the timing's own cost
    start = clock()
    episode = Episode(loaded, get_profile("volunteer1"), 0)
    perceive, decide, advance = episode.perceive, episode.decide, episode.advance
    done = False
    while not done:
        t0 = clock()
        perceive()
        t1 = clock()
        decide()
        t2 = clock()
        done = advance()
        record += clock() - t2
        person += t1 - t0
        cycle += t2 - t1
    result = episode.finish()
    wall = clock() - start
    parts = {"person_and_sensor": person, "cycle": cycle, "record_and_world": record}
    simulated = result.metrics["time_s"]
    ticks = max(1, len(result.trace))
    return {
        "scenario": scenario,
        "simulated_s": simulated,
        "wall_s": wall,
        "realtime_factor": simulated / wall,
        "tick_us": {name: value / ticks * 1e6 for name, value in parts.items()},
        **peer_figures(sum(parts.values()), ticks, simulated),
    }


def peer_figures(ticks_s: float, ticks: int, simulated_s: float) -> dict[str, float]:
    """The figures other simulators report, from ``ticks`` ticks that took ``ticks_s`` of
    wall time for ``simulated_s`` simulated: ``whole_tick_us`` (one tick, every part),
    ``ticks_per_simulated_s`` (cocarry's control rate) and ``realtime_factor_at_10hz``
    (what that per-tick cost would give at 10 ticks per simulated second, the rate of a
    10 Hz simulator: set-up left out, so it compares ticks, not episodes)."""
    whole_us = ticks_s / ticks * 1e6
    return {
        "whole_tick_us": whole_us,
        "ticks_per_simulated_s": ticks / simulated_s if simulated_s > 0 else math.nan,
        "realtime_factor_at_10hz": 1e6 / (10.0 * whole_us) if whole_us > 0 else math.nan,
    }


def _warm_up() -> None:
    """Run the start of an episode untimed: numba compiles (or loads from its cache) on
    the first call, so no scenario is timed with the compiler in it. Then settle the
    process (:func:`cocarry.jit.settle`), as the episode workers of ``cocarry run`` do."""
    from cocarry.experiments.episode import Episode
    from cocarry.humans import get_profile
    from cocarry.scenarios import load_scenario

    episode = Episode(load_scenario("paper1"), get_profile("volunteer1"), 0)
    for _ in range(200):
        episode.perceive()
        episode.decide()
        if episode.advance():
            break
    del episode
    from cocarry import jit

    jit.settle()  # as the episode workers do after their first episode


def bench_import() -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import cocarry"], check=True)
    return time.perf_counter() - start


def _whole_process(args: Sequence[str], cwd: str) -> tuple[float, float | None]:
    """A ``cocarry`` command as a user runs it: its wall time (s) and peak memory (MiB,
    None where the system does not say)."""
    import os

    start = time.perf_counter()
    proc = subprocess.Popen(
        [sys.executable, "-m", "cocarry", *args],
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    if not hasattr(os, "wait4"):  # pragma: no cover - not on POSIX
        proc.wait()
        return time.perf_counter() - start, None
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - start
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise RuntimeError(f"cocarry {' '.join(args)} exited with {proc.returncode}")
    return wall, usage.ru_maxrss / 1024  # KiB on Linux


def bench_user(runs: int = 3) -> dict[str, Any]:
    """What a user waits for: whole ``cocarry simulate paper3`` processes (the median of
    ``runs`` after one to warm up, trajectory.png written) and their peak memory, and
    whole ``cocarry scenarios`` processes (the median of five)."""
    with tempfile.TemporaryDirectory() as tmp:
        _whole_process(["simulate", "paper3"], tmp)
        simulate = [_whole_process(["simulate", "paper3"], tmp) for _ in range(runs)]
        scenarios = [_whole_process(["scenarios"], tmp)[0] for _ in range(5)]
    peaks = [m for _, m in simulate if m is not None]
    return {
        "simulate_s": float(np.median([w for w, _ in simulate])),
        "simulate_all_s": [w for w, _ in simulate],
        "simulate_peak_mib": max(peaks) if peaks else None,
        "scenarios_s": float(np.median(scenarios)),
    }


def bench_run(runs: int = 3) -> dict[str, Any]:
    """Whole default ``cocarry run`` processes: the median of ``runs`` after one to warm
    up (the machine's caches and clock settle after the measurements before it)."""
    times = []
    for k in range(runs + 1):
        with tempfile.TemporaryDirectory() as tmp:
            start = time.perf_counter()
            subprocess.run(
                [sys.executable, "-m", "cocarry", "run", "--out", str(Path(tmp) / "r")],
                check=True,
                capture_output=True,
            )
            if k > 0:
                times.append(time.perf_counter() - start)
    return {"run_s": float(np.median(times)), "run_all_s": times}


# (key, limit, how the value is read from the results, "max" or "min")
BUDGETS: tuple[tuple[str, float, str], ...] = (
    ("cycle_median_us", 25.0, "max"),
    ("cycle_p99_us", 150.0, "max"),
    ("cycle_median_ratio_1000_to_10", 1.5, "max"),
    ("planner_arena_ms", 5.0, "max"),
    ("planner_1000x1000_ms", 100.0, "max"),
    ("planner_4000x4000_ms", 1500.0, "max"),
    ("planner_4000x4000_mib", 1024.0, "max"),
    ("simulation_min_realtime_factor", 200.0, "min"),
    ("run_s", 8.0, "max"),
    ("import_s", 0.5, "max"),
    ("simulate_s", 1.5, "max"),
    ("simulate_peak_mib", 150.0, "max"),
    ("scenarios_s", 0.5, "max"),
)


def budgets(result: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Each budget with its limit, the measured value (or None) and whether it is met."""
    cycle = {c["obstacles"]: c for c in result.get("cycle", [])}
    planner = {p["grid"]: p for p in result.get("planner", [])}
    values: dict[str, float | None] = {
        "cycle_median_us": cycle[1000]["median_us"] if 1000 in cycle else None,
        "cycle_p99_us": cycle[1000]["p99_us"] if 1000 in cycle else None,
        "cycle_median_ratio_1000_to_10": (
            cycle[1000]["median_us"] / cycle[10]["median_us"]
            if 1000 in cycle and 10 in cycle
            else None
        ),
        "simulation_min_realtime_factor": min(
            (m["realtime_factor"] for m in result.get("simulation", [])), default=None
        ),
        "run_s": result.get("run_s"),
        "import_s": result.get("import_s"),
        **{k: result.get("user", {}).get(k) for k in ("simulate_s", "simulate_peak_mib")},
        "scenarios_s": result.get("user", {}).get("scenarios_s"),
    }
    for name in ("arena", "1000x1000", "4000x4000"):
        values[f"planner_{name}_ms"] = planner[name]["query_ms"] if name in planner else None
    values["planner_4000x4000_mib"] = (
        planner["4000x4000"]["peak_mib"] if "4000x4000" in planner else None
    )
    out = {}
    for key, limit, sense in BUDGETS:
        value = values[key]
        met = None if value is None else (value <= limit if sense == "max" else value >= limit)
        out[key] = {"limit": limit, "value": value, "met": met}
    return out


def run_bench(full: bool = False, progress=None, scaling: bool = False) -> dict[str, Any]:
    """Every measurement; ``full`` adds the 4000 × 4000 plan and the default run,
    ``scaling`` the series for the scaling figure."""
    from cocarry.scenarios import BUILTIN

    def say(text: str) -> None:
        if progress is not None:
            progress(text)

    out: dict[str, Any] = {"import_s": bench_import()}
    say("whole processes: cocarry simulate paper3, cocarry scenarios")
    out["user"] = bench_user()
    out["cycle"] = []
    for n in (10, 100, 1000, 3000) if scaling else (10, 100, 1000):
        say(f"cycle with {n} obstacles")
        out["cycle"].append(bench_cycle(n))
    grids = [("arena", 156, 114), ("1000x1000", 1000, 1000)]
    if scaling:
        grids[1:1] = [("250x250", 250, 250), ("500x500", 500, 500)]
        grids.append(("2000x2000", 2000, 2000))
    if full:
        grids.append(("4000x4000", 4000, 4000))
    out["planner"] = []
    for name, cols, rows in grids:
        say(f"planner on {name}")
        out["planner"].append(bench_planner(name, cols, rows))
    _warm_up()
    say(f"simulation of {', '.join(BUILTIN)}, five rounds")
    out["simulation"] = bench_simulations(BUILTIN)
    if full:
        say("the default cocarry run")
        out.update(bench_run())
    out["budgets"] = budgets(out)
    return out


def plot_scaling(result: dict[str, Any], path: Path) -> None:
    """Cycle time against obstacles, plan time against cells, real-time factor per scenario."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    ax = axes[0]
    n = [c["obstacles"] for c in result["cycle"]]
    ax.plot(n, [c["median_us"] for c in result["cycle"]], "o-", label="median")
    ax.plot(n, [c["p99_us"] for c in result["cycle"]], "s--", label="p99")
    ax.axhline(25, color="tab:blue", lw=0.8, ls=":", label="budget: median 25 µs")
    ax.axhline(150, color="tab:orange", lw=0.8, ls=":", label="budget: p99 150 µs")
    ax.set(xscale="log", yscale="log", xlabel="polygon obstacles in the map", ylabel="µs")
    ax.set_title("PIACycle.step (no replanning; quietest block)")
    ax.legend(fontsize=7)
    ax = axes[1]
    cells = [p["cells"] for p in result["planner"]]
    ax.plot(cells, [p["query_ms"] for p in result["planner"]], "o-", label="query (the route)")
    ax.plot(
        cells,
        [p.get("field_ms", p["query_ms"]) for p in result["planner"]],
        "^-.",
        label="every cell's cost-to-go",
    )
    ax.plot(cells, [p["setup_s"] * 1e3 for p in result["planner"]], "s--", label="set-up")
    for p in result["planner"]:
        ax.annotate(
            p["grid"],
            (p["cells"], p["query_ms"]),
            fontsize=7,
            xytext=(3, -10),
            textcoords="offset points",
        )
    ax.set(xscale="log", yscale="log", xlabel="grid cells (5 cm)", ylabel="ms")
    ax.set_title("global plan (8-connected, from the goal)")
    ax.legend(fontsize=7)
    ax = axes[2]
    sims = result["simulation"]
    ax.bar([m["scenario"] for m in sims], [m["realtime_factor"] for m in sims], color="tab:green")
    ax.axhline(200, color="black", lw=0.8, ls=":", label="budget: 200×")
    ax.set(ylim=(0, 1.15 * max([200.0, *(m["realtime_factor"] for m in sims)])))
    ax.set(ylabel="simulated s per wall s (one core)")
    ax.set_title("simulation, volunteer1")
    ax.legend(fontsize=7)
    fig.tight_layout()
    from cocarry.files import staged

    try:
        with staged(path, suffix=path.suffix) as tmp:
            fig.savefig(tmp, dpi=120)
    finally:
        plt.close(fig)
