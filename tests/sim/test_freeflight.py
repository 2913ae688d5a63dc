"""Free flight gives pymunk's bits: the same world stepped both ways, tick by tick."""

import math

import numpy as np
import pytest

from cocarry import jit
from cocarry.params import PairGeometry
from cocarry.planning import ObstacleMap, box, rasterise
from cocarry.sim import ArmParams, HumanAction, SimParams, World, freeflight
from cocarry.types import Command, Formation, Pose2D

GEOMETRY = PairGeometry()


def make_pair(start, obstacles=(), arm=None):
    arm = arm or ArmParams()
    m = ObstacleMap((0, 0, 8, 6), list(obstacles))
    grid = rasterise(m, 0.05)

    def world(free):
        return World(
            m, grid, GEOMETRY, SimParams(), start, Formation.SIDE_BY_SIDE, arm, free_flight=free
        )

    return world(True), world(False)


def drive_both(fast, reference, rng, ticks, v_mean=0.3, omega_sd=0.3, formations=False):
    """Random commands and hand movements, the same for both worlds; every state equal."""
    used = {"free": 0, "pymunk": 0, "clamped": 0}
    free_calls = fast._step_free

    def counted(*args):
        used["free"] += 1
        return free_calls(*args)

    fast._step_free = counted
    for k in range(ticks):
        formation = Formation.IN_LINE if formations and (k // 300) % 2 else Formation.SIDE_BY_SIDE
        command = Command(
            float(np.clip(rng.normal(v_mean, 0.2), -0.3, 0.8)),
            float(np.clip(rng.normal(0.0, omega_sd), -1.0, 1.0)),
            formation,
        )
        state = reference.state()
        offset = (
            state.handle[0] - state.human.x + rng.normal(0, 0.05),
            state.handle[1] - state.human.y + rng.normal(0, 0.05),
        )
        action = HumanAction(
            walk_velocity=(
                state.robot_twist.v * math.cos(state.robot.theta),
                state.robot_twist.v * math.sin(state.robot.theta),
            ),
            hand_offset=offset,
            hand_velocity=(rng.normal(0, 0.2), rng.normal(0, 0.2)) if k % 7 == 0 else None,
            grip=k % 500 != 250,
            force=(30.0, -10.0) if 400 <= k % 600 < 405 else None,
        )
        a, b = fast.step(command, action), reference.step(command, action)
        assert a == b, f"tick {k}: free flight {a} != pymunk {b}"
        used["clamped"] += math.hypot(*a.human_force) == pytest.approx(fast.arm.max_force_N)
    used["pymunk"] = ticks - used["free"]
    assert fast.contacts == reference.contacts
    return used


@pytest.fixture(params=["compiled", "plain"])
def kernel(request, monkeypatch):
    """Free flight compiled (when numba is installed) and as its plain source."""
    if request.param == "compiled":
        if freeflight.compiled_twins() is None:
            pytest.skip("needs the fast extra (numba)")
    else:
        monkeypatch.setattr(jit, "ENABLED", False)
    return request.param


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_random_driving_in_the_open_is_bit_identical(seed, kernel):
    fast, reference = make_pair(Pose2D(2.0, 3.0, 0.0), [box(6.5, 3.0, 0.3, 0.3)])
    used = drive_both(fast, reference, np.random.default_rng(seed), 900, formations=True)
    assert used["free"] > 600  # the open arena is mostly free flight


def test_a_weak_arm_at_its_limit_is_still_bit_identical(kernel):
    # 3 N of strength: the person's force is clamped on most substeps, where its norm
    # decides; the compiled kernel has CPython's hypot, so it agrees to the last bit too
    fast, reference = make_pair(Pose2D(2.0, 3.0, 0.0), arm=ArmParams(400.0, 40.0, 3.0))
    used = drive_both(fast, reference, np.random.default_rng(7), 400)
    assert used["free"] > 300
    assert used["clamped"] > 200  # at the limit, where the norm decides


def test_driving_into_a_wall_hands_over_to_pymunk_and_back(kernel):
    # straight at the block: free flight while far, pymunk near it, contacts the same
    fast, reference = make_pair(Pose2D(2.0, 3.0, 0.0), [box(4.2, 3.0, 0.3, 1.5)])
    used = drive_both(fast, reference, np.random.default_rng(5), 1200, v_mean=0.45, omega_sd=0.05)
    assert used["free"] > 50 and used["pymunk"] > 50
    assert reference.contacts  # it did hit the block
    # and a first contact happens only in pymunk's ticks, with the bodies where pymunk put them
    assert [c.body for c in fast.contacts] == [c.body for c in reference.contacts]


def test_free_flight_is_only_taken_clear_of_everything():
    # a post 2.5 cm beside the bar: pymunk steps; 6.5 cm beside it: free flight
    from cocarry.sim import world as world_module

    margin = world_module._FREE_FLIGHT_MARGIN_M
    near, _ = make_pair(Pose2D(2.0, 3.0, 0.0))
    hx, hy = near.state().handle
    near, _ = make_pair(Pose2D(2.0, 3.0, 0.0), [box(hx + 0.07, hy - 0.4, 0.05, 0.05)])
    assert 0.0 < near.state().clearance_m < margin
    assert not near._far_from_everything(HumanAction())
    beside, _ = make_pair(Pose2D(2.0, 3.0, 0.0), [box(hx + 0.11, hy - 0.4, 0.05, 0.05)])
    assert margin < beside.state().clearance_m < 0.1
    assert beside._far_from_everything(HumanAction())
    fast2, _ = make_pair(Pose2D(2.0, 3.0, 0.0))
    assert fast2._far_from_everything(HumanAction())
    # fast movers are not trusted to free flight
    assert not fast2._far_from_everything(HumanAction(walk_velocity=(4.0, 0.0)))
