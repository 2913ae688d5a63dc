"""Physics of the simulated world, with expectations derived by hand."""

import math

import numpy as np
import pytest
import shapely

from cocarry.params import PairGeometry
from cocarry.planning import ObstacleMap, box, rasterise
from cocarry.sim import ArmParams, ForceSensor, HumanAction, SensorParams, SimParams, World
from cocarry.types import Command, Formation, Pose2D, Wrench2D

GEOMETRY = PairGeometry()


STRONG_ARM = ArmParams(400.0, 40.0, 200.0)
START = Pose2D(2.0, 1.0, 0.0)
STILL = Command(0.0, 0.0)


def make_world(obstacles=(), arm=STRONG_ARM, start=START):
    m = ObstacleMap((0, 0, 8, 6), list(obstacles))
    return World(m, rasterise(m, 0.05), GEOMETRY, SimParams(), start, Formation.SIDE_BY_SIDE, arm)


def hold(world, offset, seconds=2.0, command=STILL):
    state = world.state()
    base = (state.handle[0] - state.human.x, state.handle[1] - state.human.y)
    for _ in range(int(seconds * 100)):
        state = world.step(
            command, HumanAction((0.0, 0.0), (base[0] + offset[0], base[1] + offset[1]))
        )
    return state


def in_base_frame(state):
    c, s = math.cos(state.arm_yaw), math.sin(state.arm_yaw)
    w = state.wrench
    return c * w.fx - s * w.fy, s * w.fx + c * w.fy


def test_a_pull_along_the_bar_reads_as_that_force():
    # hand 5 cm beyond the bar's end, away from the robot (+y): the arm gives
    # 400·(0.05 - x) with the wrist stretching x = F/8000, so F = 20/1.05 = 19.05 N, +y
    state = hold(make_world(), (0.0, 0.05))
    fx, fy = in_base_frame(state)
    assert fy == pytest.approx(19.05, abs=0.1)
    assert fx == pytest.approx(0.0, abs=0.1)
    assert state.human_force == pytest.approx((fx, fy), abs=0.1)


def test_a_push_across_the_bar_reads_forward_and_turns_the_arm():
    # hand 5 cm ahead (+x): the arm (600 N·m/rad) yields by δ = 1.2·F/600 at the bar's
    # 1.2 m lever and the wrist by F/8000, so F = 400·(0.05 - 1.2·δ - F/8000)
    # = 20 - 0.96·F - 0.05·F: F = 20/2.01 = 9.95 N forward
    state = hold(make_world(), (0.05, 0.0))
    fx, fy = in_base_frame(state)
    assert fx == pytest.approx(9.95, abs=0.1)
    assert abs(fy) < 0.3
    assert state.arm_yaw == pytest.approx(math.pi / 2 - 1.2 * 9.95 / 600, abs=0.003)
    # the torque at the wrist is the lever times the push: 1.2 m × 9.95 N, clockwise
    assert state.wrench.tz == pytest.approx(-11.94, abs=0.3)


def test_the_sensor_adds_bias_noise_and_saturates():
    sensor = ForceSensor(
        SensorParams(noise_N=0.0, bias_N=(1.0, -2.0), saturation_N=50.0), np.random.default_rng(0)
    )
    reading, stamp = sensor.read(0.0, Wrench2D(10.0, -80.0, 0.0))
    assert (reading.fx, reading.fy) == (11.0, -50.0)
    assert stamp == 0.0
    noisy = ForceSensor(SensorParams(noise_N=1.0, rate_hz=50.0), np.random.default_rng(1))
    first, t0 = noisy.read(0.0, Wrench2D())
    held, t1 = noisy.read(0.01, Wrench2D())  # between samples at 50 Hz: held
    assert held == first and t1 == t0 == 0.0
    fresh, t2 = noisy.read(0.02, Wrench2D())
    assert fresh != first and t2 == 0.02


def test_the_wheels_follow_the_command_with_a_first_order_lag():
    world = make_world()
    state = world.state()
    for _ in range(10):  # 0.1 s = one time constant: 1 - e^-1 of the step
        state = world.step(Command(0.5, 0.0), HumanAction((0.5, 0.0), (0.0, 0.0)))
    assert state.robot_twist.v == pytest.approx(0.5 * (1 - math.exp(-1)), abs=0.01)


def test_a_bar_driven_into_a_wall_registers_a_contact_and_does_not_pass():
    # a wall across the bar's path (the bar sticks out to the robot's left, y 1.15 .. 2.35)
    wall = box(3.0, 2.6, 0.06, 1.8)
    world = make_world([wall], arm=ArmParams(1.0, 0.0, 1e-6))
    penetration = 0.0
    for _ in range(300):
        state = world.step(Command(0.6, 0.0), HumanAction((0.6, 0.0), (0.0, 0.0)))
        bar = shapely.LineString([state.grasp, state.handle])
        if bar.intersects(wall):
            penetration = max(penetration, bar.intersection(wall).length)
    assert [c.body for c in world.contacts].count("bar") >= 1
    assert penetration < 0.05  # the bar is pushed back, it does not tunnel through
    assert state.handle[0] < 3.0 or state.handle[1] < 1.7  # still on the near side, or swung under


def test_the_bodies_clearance_from_the_grid_compiled_and_plain():
    from cocarry import jit
    from cocarry.sim import world as world_module

    obstacles = ObstacleMap((0.0, 0.0, 4.0, 3.0), [box(2.0, 1.5, 0.6, 0.4)])
    grid = rasterise(obstacles, 0.05)
    compiled = jit.compile_family([world_module.body_clearance])
    rng = np.random.default_rng(2)
    for _ in range(500):
        rx, ry, bx, by, nx, ny, hx, hy = (float(v) for v in rng.uniform(-0.3, 4.3, 8))
        frame = world_module.ClearanceFrame(grid.x0, grid.y0, grid.resolution_m, 0.3, 0.25, 0.02)
        args = (grid.clearance_m, frame, (rx, ry), (bx, by), (nx, ny), (hx, hy))
        plain = world_module.body_clearance(*args)
        # by hand: each point's cell, clipped to the grid, less its radius
        points = [(rx, ry, 0.3), (bx, by, 0.25)] + [
            (nx + f * (hx - nx), ny + f * (hy - ny), 0.02) for f in (0.0, 0.25, 0.5, 0.75, 1.0)
        ]
        assert plain == min(float(grid.clearance_m[grid.cell_of(x, y)]) - r for x, y, r in points)
        if compiled is not None:
            assert compiled.body_clearance(*args) == plain


def test_the_exact_clearance_is_geos_distance_from_new_geometries():
    # the world moves its own body geometries to each call's coordinates: the distances
    # are those of geometries made afresh, call after call (and inside an obstacle, 0)
    from shapely.geometry import Point

    world = make_world([box(4.0, 3.0, 1.0, 0.8), Point(2.0, 4.5).buffer(0.4)])
    targets = [world._walls, world._union]
    radii = world._radii
    rng = np.random.default_rng(9)
    for _ in range(2000):
        robot, human, near, far = (tuple(float(v) for v in p) for p in rng.uniform(-0.5, 8, (4, 2)))
        bodies = [shapely.Point(robot), shapely.Point(human), shapely.LineString([near, far])]
        want = min(
            shapely.distance(t, b) - r for t in targets for b, r in zip(bodies, radii, strict=True)
        )
        assert world._exact_clearance(robot, human, near, far) == want


def test_the_clock_is_rounded_to_the_nanosecond_as_round_does():
    from cocarry.sim.world import round_ns

    rng = np.random.default_rng(3)
    values = [
        *rng.uniform(0.0, 1000.0, 50_000), *rng.uniform(-1.0, 1.0, 20_000),
        *(k * 0.002 for k in range(50_000)),
        *(k * 0.01 + 1e-12 * rng.normal() for k in range(20_000)),
        *((k + 0.5) * 1e-9 for k in range(-1000, 20_000)),  # halves: round's own decision
        1e7, 4.1e6, 0.0, -0.0, -1e-12, 1e-12, 5e-324, math.inf, -math.inf,
    ]  # fmt: skip
    for v in map(float, values):
        got, want = round_ns(v), round(v, 9)
        assert got == want and math.copysign(1.0, got) == math.copysign(1.0, want), v
    assert math.isnan(round_ns(math.nan))
