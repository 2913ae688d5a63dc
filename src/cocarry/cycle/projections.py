"""Projections (situation awareness, level 3): where each option takes the pair.

At their own rate, the cycle rolls out "none" (the robot's own way) and each active
intention's environment over the horizon, from the tick's pose, twist, controller state
and the person's force. The rollouts are made when first read
(:class:`~cocarry.model.projection.LazyProjections`): the decision never reads them.
"""

from __future__ import annotations

from functools import partial

from cocarry.control.pd import PDState
from cocarry.cycle.build import PairBuild
from cocarry.cycle.navigator import Navigator
from cocarry.errors import PlanningError
from cocarry.model.explicit import ActiveIntention, Environment, apply_intentions
from cocarry.model.intention import rotate_xy
from cocarry.model.projection import LazyProjections, RolloutRule, RolloutStart, project
from cocarry.params import CycleParams
from cocarry.planning.obstacles import ObstacleMap
from cocarry.types import Mode, Projection

XY = tuple[float, float]


class Projector:
    """Rollouts of the pair through the robot's own controller and limits."""

    def __init__(
        self, params: CycleParams, obstacles: ObstacleMap, build: PairBuild, navigator: Navigator
    ) -> None:
        self.params = params
        self.obstacles = obstacles
        self.build = build
        self.navigator = navigator

    def rollout(
        self,
        name: str,
        start: RolloutStart,
        env: Environment,
        target: XY,
        weights: XY | None = None,
    ) -> Projection:
        """Where ``env`` takes the pair from ``start``, pulled to ``target``."""
        params = self.params
        aw = params.awareness
        build = self.build

        def env_force(px: float, py: float, pth: float):
            _, goal, f_env = build.env_forces(self.obstacles, (px, py, pth), target, env)
            return f_env, goal

        rule = RolloutRule(
            build.c_offset(env.formation),
            build.control_offset(env.formation),
            weights or (aw.w_e, aw.w_h),
            params.force.f_max_N,
            params.controller,
            params.limits,
            aw.horizon_s,
            aw.projection_dt_s,
        )
        return project(name, start, env_force, rule)

    def at_rest(self, name: str, pose: tuple[float, float, float], env: Environment, target: XY):
        """The robot's own way (no human force) from rest at ``pose``."""
        return self.rollout(
            name, RolloutStart(pose, (0.0, 0.0), PDState(), (0.0, 0.0)), env, target
        )

    def lazily(
        self,
        start: RolloutStart,
        weights: XY,
        intentions: tuple[ActiveIntention, ...],
        waypoint: XY,
        goal: XY,
    ) -> LazyProjections:
        """This tick's projections, rolled out when first read (their inputs fixed now);
        ``start``'s human force is in frame C here."""
        return LazyProjections(partial(self._project, start, weights, intentions, waypoint, goal))

    def _project(
        self,
        start: RolloutStart,
        weights: XY,
        intentions: tuple[ActiveIntention, ...],
        waypoint: XY,
        goal: XY,
    ) -> tuple[Projection, ...]:
        """Roll out "none" and each active intention's environment over the horizon."""
        x, y, th = start.robot
        f_h = start.human_force_map
        f_h_map = (0.0, 0.0) if self.params.mode is Mode.TEACHER else rotate_xy(f_h[0], f_h[1], th)
        start = start._replace(human_force_map=f_h_map)
        nav = self.navigator
        options: list[tuple[str, Environment, XY]] = []
        base = apply_intentions((), goal)
        try:
            field_ = nav.field_for(base)
            cx, cy = self.build.points(x, y, th, base.formation)[0]
            route = field_.route(cx, cy)
            target = nav.waypoint_of(route, field_, cx, cy, nav.sight_mask(field_))
            options.append(("none", base, target))
        except PlanningError:
            pass
        for intention in intentions:
            env = apply_intentions((intention,), goal)
            target = intention.subgoal if intention.subgoal is not None else waypoint
            options.append((intention.kind.value, env, target))
        return tuple(
            self.rollout(name, start, env, target, weights) for name, env, target in options
        )
