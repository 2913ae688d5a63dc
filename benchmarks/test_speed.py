"""pytest-benchmark cases (not part of the test suite): ``pytest benchmarks``.

Install with ``pip install -e '.[bench]'``. They time the same work as ``cocarry bench``
with pytest-benchmark's calibrated rounds, so results can be compared across commits
with ``--benchmark-autosave`` and ``--benchmark-compare``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from cocarry import CycleParams, Perception, PIACycle, Pose2D, Twist2D, Wrench2D
from cocarry.bench.timing import _obstacles
from cocarry.params import AwarenessParams
from cocarry.planning import GridPlanner, ObstacleMap, box, rasterise


@pytest.mark.parametrize("n_obstacles", [10, 100, 1000])
def test_cycle_step(benchmark, n_obstacles):
    obstacles, size = _obstacles(n_obstacles, np.random.default_rng(0))
    params = CycleParams(awareness=AwarenessParams(projections_enabled=False))
    goal = next(
        (float(x), float(y))
        for x in np.arange(size - 1.3, 1.3, -0.25)
        for y in (size - 1.3, size / 2)
        if obstacles.clearance(float(x), float(y)) > 1.25
    )
    cycle = PIACycle(obstacles, goal=goal, params=params)
    clock = iter(range(10**9))

    def step():
        k = next(clock)
        cycle.step(
            Perception(
                t=k * 0.01,
                robot=Pose2D(1.6, 1.6, 0.4),
                human=Pose2D(1.7, 3.0, 0.4),
                wrench=Wrench2D(4.0, 1.0, 0.0),
                robot_twist=Twist2D(0.0, 0.0),
                sensor_yaw=math.pi / 2,
            )
        )

    for _ in range(50):
        step()  # past the first plan
    benchmark(step)


@pytest.mark.parametrize("cells", [(156, 114), (1000, 1000)], ids=["arena", "1000x1000"])
def test_planner_query(benchmark, cells):
    cols, rows = cells
    w, h = cols * 0.05, rows * 0.05
    blocks = [box(w * 0.3, h * 0.35, w * 0.08, h * 0.3), box(w * 0.55, h * 0.65, w * 0.08, h * 0.3)]
    planner = GridPlanner(rasterise(ObstacleMap((0.0, 0.0, w, h), blocks), 0.05))
    planner.plan((w - 0.6, h - 0.6), 0.3)  # set-up (graph weights) outside the timing
    benchmark(lambda: planner.plan((w - 0.6, h - 0.6), 0.3).route_from(0.6, 0.6))


@pytest.mark.parametrize("scenario", ["paper1", "paper5"])
def test_simulation_episode(benchmark, scenario):
    from cocarry.experiments.episode.loop import run_episode
    from cocarry.humans import get_profile
    from cocarry.scenarios import load_scenario

    loaded = load_scenario(scenario)
    benchmark.pedantic(
        run_episode, args=(loaded, get_profile("volunteer1"), 0), rounds=3, iterations=1
    )


@pytest.mark.parametrize("free_flight", [True, False], ids=["free-flight", "pymunk"])
def test_world_tick(benchmark, free_flight):
    from cocarry.params import PairGeometry
    from cocarry.sim import ArmParams, HumanAction, SimParams, World
    from cocarry.types import Command, Formation

    m = ObstacleMap((0.0, 0.0, 8.0, 6.0), [box(6.5, 3.0, 0.3, 0.3)])
    world = World(
        m,
        rasterise(m, 0.05),
        PairGeometry(),
        SimParams(),
        Pose2D(2.0, 3.0, 0.0),
        Formation.SIDE_BY_SIDE,
        ArmParams(),
        free_flight=free_flight,
    )
    command, action = Command(0.01, 0.0), HumanAction(walk_velocity=(0.01, 0.0))
    benchmark(world.step, command, action)
