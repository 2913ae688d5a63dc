"""The measurements of ``cocarry bench``: the cycle, the planner, the simulation and whole
processes, each as this host runs it (:mod:`cocarry.bench` says what the figures are)."""

from __future__ import annotations

import math
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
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

    plan = f"b._plan_once({cols}, {rows})"
    code = f"import json, cocarry.bench.timing as b; print(json.dumps({plan}))"
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return {"grid": name, **json.loads(out.stdout.strip().splitlines()[-1])}


def bench_simulation(scenario: str, repeats: int = 3) -> dict[str, Any]:
    """The fastest of ``repeats`` runs of :func:`_time_episode`, with every run's factor."""
    return bench_simulations([scenario], repeats)[0]


def bench_simulations(
    scenarios: Sequence[str], rounds: int = 5, between: Callable[[], object] | None = None
) -> list[dict[str, Any]]:
    """For each scenario, the fastest of ``rounds`` runs of :func:`_time_episode`, with
    every run's factor in the order run, and the uncontended figures of them all
    (:func:`uncontended`). The rounds take the scenarios in turn, so the runs of one
    scenario are spread over the whole measurement: a minute in which the machine is
    busy with something else slows one run of each, not all of them. ``between`` is
    called before the first round and after each (the bench calibrates there)."""
    runs: dict[str, list[dict[str, Any]]] = {name: [] for name in scenarios}
    if between is not None:
        between()
    for _ in range(rounds):
        for name in scenarios:
            runs[name].append(_time_episode(name))
        if between is not None:
            between()
    out = []
    for name in scenarios:
        best = max(runs[name], key=lambda r: r["realtime_factor"])
        out.append(
            {
                **{k: v for k, v in best.items() if k != "block_s"},
                "all_realtime_factors": [r["realtime_factor"] for r in runs[name]],
                **uncontended(runs[name]),
            }
        )
    return out


BLOCK_TICKS = 100  # the ticks of one block of :func:`_time_episode`'s ``block_s``


def uncontended(runs: Sequence[dict[str, Any]]) -> dict[str, float]:
    """What repeated runs of one deterministic episode take when nothing else takes the
    core: each block of :data:`BLOCK_TICKS` ticks at its fastest over the runs (every run
    does the same work block for block), and the set-up and metrics (the rest of the
    wall time) at their fastest. Another process taking turns on the core lengthens
    some blocks of some runs; the fastest of each is what the code costs.

    ``uncontended_tick_us`` (the whole tick), ``uncontended_wall_s`` and
    ``uncontended_realtime_factor``."""
    if len({len(r["block_s"]) for r in runs}) > 1:  # not the same episode: no pairing
        runs = [max(runs, key=lambda r: r["realtime_factor"])]
    blocks = zip(*(r["block_s"] for r in runs), strict=True)
    ticks_s = sum(min(times) for times in blocks)
    ticks = runs[0]["block_ticks"]
    rest = min(r["wall_s"] - sum(r["block_s"]) for r in runs)  # set-up and metrics
    wall = ticks_s + max(rest, 0.0)
    simulated = runs[0]["simulated_s"]
    return {
        "uncontended_tick_us": ticks_s / ticks * 1e6,
        "uncontended_wall_s": wall,
        "uncontended_realtime_factor": simulated / wall if wall > 0 else math.nan,
    }


def _time_episode(scenario: str) -> dict[str, Any]:
    """One episode (volunteer1, seed 0) as ``run_episode`` runs it, timed part by part,
    and block by block (``block_s``: the ticks' time in each block of
    :data:`BLOCK_TICKS`, the last one shorter)."""
    from cocarry.experiments.episode.loop import Episode
    from cocarry.humans import get_profile
    from cocarry.scenarios import load_scenario

    loaded = load_scenario(scenario)
    clock = time.perf_counter
    person = cycle = record = 0.0  # the tick's parts (s), in locals: the timing's own cost
    blocks: list[float] = []
    block_start = 0.0
    ticks = 0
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
        ticks += 1
        if ticks % BLOCK_TICKS == 0 or done:
            blocks.append(person + cycle + record - block_start)
            block_start = person + cycle + record
    result = episode.finish()
    wall = clock() - start
    parts = {"person_and_sensor": person, "cycle": cycle, "record_and_world": record}
    simulated = result.metrics["time_s"]
    ticks = max(1, ticks)
    return {
        "scenario": scenario,
        "simulated_s": simulated,
        "wall_s": wall,
        "realtime_factor": simulated / wall,
        "tick_us": {name: value / ticks * 1e6 for name, value in parts.items()},
        "block_s": blocks,
        "block_ticks": ticks,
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
    from cocarry.experiments.episode.loop import Episode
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


def bench_import(runs: int = 3) -> float:
    """The fastest of ``runs`` fresh interpreters importing cocarry (s)."""
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import cocarry"], check=True)
        times.append(time.perf_counter() - start)
    return min(times)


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
    ``runs`` after one to warm up, trajectory.png written, and the fastest) and their
    peak memory, and whole ``cocarry scenarios`` processes (the median of five, and the
    fastest)."""
    with tempfile.TemporaryDirectory() as tmp:
        _whole_process(["simulate", "paper3"], tmp)
        simulate = [_whole_process(["simulate", "paper3"], tmp) for _ in range(runs)]
        scenarios = [_whole_process(["scenarios"], tmp)[0] for _ in range(5)]
    peaks = [m for _, m in simulate if m is not None]
    return {
        "simulate_s": float(np.median([w for w, _ in simulate])),
        "simulate_fastest_s": min(w for w, _ in simulate),
        "simulate_all_s": [w for w, _ in simulate],
        "simulate_peak_mib": max(peaks) if peaks else None,
        "scenarios_s": float(np.median(scenarios)),
        "scenarios_fastest_s": min(scenarios),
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
    return {"run_s": float(np.median(times)), "run_fastest_s": min(times), "run_all_s": times}
