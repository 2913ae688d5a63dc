"""The compiled tick: :func:`~cocarry.cycle.tick.decide`, plain or compiled by numba (the
extra ``fast``), with what it takes for each environment.

The compiled twin gives the plain function's results to the last bit
(``tests/cycle/test_compiled.py``). It is chosen at the first tick
(:data:`cocarry.jit.ENABLED` is read then), warmed up on the goal when the cycle is made
(so that no control period waits for numba), and then called through the machine code
for its argument types directly (:func:`cocarry.jit.fixed`).
"""

from __future__ import annotations

import math
import types

import numpy as np

from cocarry import jit
from cocarry.control.action import IN_LINE_WIDEST_CURVE_M, DriveRule, Zones
from cocarry.cycle.build import PairBuild
from cocarry.cycle.tick import (
    Explicit,
    GoalTest,
    GridFrame,
    RoleRule,
    TickConstants,
    TickInputs,
    TickMemory,
    TickResult,
    decide,
    decide_as_tuple,
)
from cocarry.model.explicit import Environment, apply_intentions
from cocarry.model.pair import Steering
from cocarry.model.roles import ModeId, RolePair, RoleState, role_numbers
from cocarry.params import CycleParams
from cocarry.planning.grid import OccupancyGrid
from cocarry.planning.obstacles import ObstacleMap, border_vectors_packed, corner_near_packed
from cocarry.types import Formation, IntentionKind, Mode

NOMINAL_DT = 0.01  # s: the first tick's period, and the warm-up's
_new = tuple.__new__  # a named tuple without its Python-level __new__ (per tick: cheaper)
_compiled: list = []  # the tick's compiled twins, made on first use (see cocarry.jit)


def tick_functions() -> types.SimpleNamespace | None:
    """The compiled :func:`~cocarry.cycle.tick.decide_as_tuple`, or None: the plain
    :func:`~cocarry.cycle.tick.decide` then runs, with the same results."""
    if not jit.ENABLED:
        return None
    if not _compiled:
        _compiled.append(
            jit.compile_family(
                [decide_as_tuple],
                replace={
                    "border_vectors": border_vectors_packed,
                    "corner_near": corner_near_packed,
                },
            )
        )
    return _compiled[0]


class CompiledTick:
    """:func:`~cocarry.cycle.tick.decide` for one map, grid, goal and parameters."""

    def __init__(
        self,
        params: CycleParams,
        obstacles: ObstacleMap,
        grid: OccupancyGrid,
        goal,
        build: PairBuild,
    ) -> None:
        self.params = params
        self.obstacles = obstacles
        self.grid = grid
        self.goal = goal
        self.build = build
        p = params
        r, aw, pp = p.roles, p.awareness, p.planner
        self._roles = RoleRule(
            ModeId[p.mode.name].value,
            *(float(v) for v in (r.weak_force_N, r.collaborative_cos, r.adversarial_cos,
              r.min_dwell_s, aw.adversarial_w_e_gain)),
        )  # fmt: skip
        self._goal_test = GoalTest(
            (float(goal[0]), float(goal[1])),
            *(float(v) for v in (pp.goal_tolerance_m, pp.settle_radius_m, pp.settle_force_N,
              pp.settle_s)),
        )  # fmt: skip
        self._drive = DriveRule(
            p.controller.as_tuple,
            p.limits.as_tuple,
            Zones(float(p.stop_zone_m), float(p.slow_zone_m)),
        )
        self._grid = GridFrame(float(grid.x0), float(grid.y0), float(grid.resolution_m))
        self.weights = (float(aw.w_e), float(aw.w_h))
        self._twin: tuple[object, object] | None = None  # (compiled functions or None, obstacles)
        self._discs: tuple[object, np.ndarray] = ((), np.zeros((0, 3)))
        self._env: tuple[object, ...] = (None,)  # see inputs_for
        self.explicit = Explicit(False, False, False)  # of the environment last run in
        zero = (0.0, 0.0)
        self.at_rest = TickResult(  # a safe stop's: no forces, the parameters' weights
            zero, zero, zero, 0.0, zero, 0.0, RolePair.ROBOT_LEADS.value, role_numbers(RoleState()),
            0.0, aw.w_e, aw.w_h, zero, zero, False, math.nan, 0.0, 0.0, (0.0,) * 4, zero, 1.0,
            False,
        )  # fmt: skip

    def constants(self, env: Environment) -> TickConstants:
        """What :func:`decide` takes that stays while ``env`` does."""
        f = env.formation
        build, p = self.build, self.params
        steering = Steering(build.control_offset(f), env.attraction and p.mode is not Mode.SLAVE)
        force = p.force.as_tuple if env.repulsion else p.force.as_tuple._replace(w_rep=0.0)
        widest = IN_LINE_WIDEST_CURVE_M if f is Formation.IN_LINE else math.inf
        drive = self._drive._replace(widest_curve=widest)
        return TickConstants(
            build.body(f), steering, force, self._roles, self._goal_test, drive, self._grid
        )

    def _functions(self) -> tuple[object, object]:
        """The compiled twins (or None) and the obstacles in the form they take."""
        if self._twin is None:
            compiled = tick_functions()
            self._twin = (
                (None, self.obstacles) if compiled is None else (compiled, self.obstacles.packed())
            )
        return self._twin

    def inputs_for(self, env: Environment) -> tuple[object, ...]:
        """``(env, compiled or None, obstacles, discs, constants, explicit)`` for ``env``:
        the compiled twin takes the map's packed tables, the discs as an array and the
        constants as a one-row record. Kept while the environment stays."""
        if self._env[0] is env:
            return self._env
        compiled, obstacles = self._functions()
        discs = env.discs
        if compiled is not None:
            if self._discs[0] is not env.discs:
                self._discs = (env.discs, np.array(env.discs, dtype=float).reshape(-1, 3))
            discs = self._discs[1]
        kinds = env.kinds
        narrow = IntentionKind.NARROW_PASSAGE in kinds
        to_goal = narrow and math.dist(env.goal, self.goal) < self.params.planner.goal_tolerance_m
        explicit = Explicit(IntentionKind.TAKE_CONTROL in kinds, narrow, to_goal)
        k = self.constants(env)  # compiled: as a one-row record (cheaper to cross)
        constants = k if compiled is None else jit.one_row(k)
        self._env = (env, compiled, obstacles, discs, constants, explicit)
        self.explicit = explicit
        return self._env

    def run(self, env: Environment, now: TickInputs, memory: TickMemory) -> TickResult:
        """One tick in ``env``."""
        cached = self._env
        if cached[0] is not env:
            cached = self.inputs_for(env)
        _, compiled, obstacles, discs, k, explicit = cached
        clearance = self.grid.clearance_m
        if compiled is None:
            return decide(k, explicit, obstacles, clearance, discs, now, memory)
        values = compiled.decide_as_tuple(k, explicit, obstacles, clearance, discs, now, memory)
        return _new(TickResult, values)  # named again (see decide_as_tuple)

    def warm_up(self) -> None:
        """Run the compiled tick once, on the goal, so that numba compiles it (or loads it
        from its cache) now rather than in the first control period (on a robot, seconds
        without a command). Nothing it computes is kept."""
        env = apply_intentions((), self.goal)
        _, compiled, obstacles, discs, k, explicit = self.inputs_for(env)
        if compiled is None:
            return
        gx, gy = self._goal_test.goal
        zero = (0.0, 0.0)
        now = TickInputs(
            0.0, NOMINAL_DT, (gx, gy, 0.0), (gx, gy), (gx, gy), (gx, gy), zero, zero, 0.0, zero,
            self.weights,
        )  # fmt: skip
        memory = TickMemory(
            role_numbers(RoleState()), math.nan, False, (0.0, 0.0, 0.0, 0.0, False), zero
        )
        args = (k, explicit, obstacles, self.grid.clearance_m, discs, now, memory)
        compiled.decide_as_tuple(*args)
        # from here on the tick calls the machine code for these types directly
        fast = types.SimpleNamespace(decide_as_tuple=jit.fixed(compiled.decide_as_tuple, args))
        self._twin = (fast, obstacles)
        self._env = (None,)
