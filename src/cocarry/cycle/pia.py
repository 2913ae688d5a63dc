"""The PIA cycle object: one map and task goal, one tick per control period.

:meth:`PIACycle.step` runs the steps of :mod:`cocarry.cycle` in order and keeps the
controller's memory (the last command, the PD's state, the roles, the goal test); its
parts keep theirs: :class:`~cocarry.cycle.intentions.ExplicitIntentions`,
:class:`~cocarry.cycle.navigator.Navigator`, :class:`~cocarry.cycle.compiled.CompiledTick`,
:class:`~cocarry.cycle.projections.Projector` and
:class:`~cocarry.cycle.unpressed.UnpressedIntentions`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass, field

from cocarry.control.limits import limit_twist
from cocarry.control.pd import PDState
from cocarry.control.watchdog import input_fault
from cocarry.cycle.build import PairBuild
from cocarry.cycle.compiled import NOMINAL_DT, CompiledTick
from cocarry.cycle.intentions import ExplicitIntentions
from cocarry.cycle.navigator import Navigator
from cocarry.cycle.projections import Projector
from cocarry.cycle.recovery import Recovery
from cocarry.cycle.tick import Explicit, TickInputs, TickMemory, TickResult
from cocarry.cycle.unpressed import UnpressedIntentions
from cocarry.errors import InvalidInputError, PlanningError
from cocarry.events import GOAL_REACHED, RESUMED, Event, EventKind, event
from cocarry.info import CycleInfo
from cocarry.model.explicit import Environment, apply_intentions
from cocarry.model.projection import RolloutStart
from cocarry.model.roles import PAIRS, RoleNumbers, RoleState, role_numbers, role_state
from cocarry.params import CycleParams
from cocarry.planning import shared
from cocarry.planning.grid import OccupancyGrid, rasterise
from cocarry.planning.obstacles import ObstacleMap
from cocarry.types import Command, Formation, Mode, Perception, Projection

_MAX_DT = 0.2  # s: a longer gap between ticks counts as this long
_NUMBER = re.compile(r"-?\d+(\.\d+)?")  # a stop's reason without its readings
_IN_LINE_WITHIN = math.radians(20.0)  # the bar is in line once this near it
XY = tuple[float, float]


@dataclass
class _Memory:
    """The controller's memory from tick to tick."""

    t_prev: float | None = None
    v_cmd: float = 0.0
    omega_cmd: float = 0.0
    v_meas: float = 0.0
    omega_meas: float = 0.0
    pd: tuple[float, float, float, float, bool] = (0.0, 0.0, 0.0, 0.0, False)  # PDState's
    roles: RoleState = field(default_factory=RoleState)
    role_numbers: RoleNumbers = field(default_factory=lambda: role_numbers(RoleState()))  # roles'

    goal_reached: bool = False
    settled_since: float = math.nan  # since when resting near the goal (NaN: not)
    fault: str = ""
    monitor: str = ""
    next_projection: float = -math.inf
    projections: Sequence[Projection] = ()

    def for_tick(
        self, p: Perception, dt: float, pose: tuple[float, float, float], c: XY, waypoint: XY,
        weights: XY,
    ) -> tuple[TickInputs, TickMemory]:  # fmt: skip
        """The tick's inputs (the base's acceleration from the twist measured last), and
        what it takes of this memory."""
        twist = (p.robot_twist.v, p.robot_twist.omega)
        if self.t_prev is not None and dt > 0:
            accel = ((twist[0] - self.v_meas) / dt, (twist[1] - self.omega_meas) / dt)
        else:
            accel = (0.0, 0.0)
        now = (
            p.t, dt, pose, c, (p.human.x, p.human.y), waypoint, twist, accel, p.sensor_yaw,
            (p.wrench.fx, p.wrench.fy), weights,
        )  # fmt: skip
        previous = (self.v_cmd, self.omega_cmd)
        memory = (self.role_numbers, self.settled_since, self.goal_reached, self.pd, previous)
        return _new(TickInputs, now), _new(TickMemory, memory)

    def keep(self, r: TickResult, explicit: Explicit, events: list[Event]) -> str:
        """Keep the tick's roles (Section V), goal test (unless in a narrow passage short
        of the goal, as ``explicit`` says) and controller state; the command's reason (the
        goal, or the collision monitor's doing)."""
        if r.roles != self.role_numbers:
            self.roles = role_state(r.roles)
            self.role_numbers = _new(RoleNumbers, r.roles)  # named (compiled: a tuple)
        if not self.goal_reached and (not explicit.narrow_passage or explicit.to_goal_in_line):
            self.settled_since = r.settled_since
        if r.arrived:
            self.goal_reached = True
            events.append(GOAL_REACHED)
        if self.goal_reached:
            return "goal reached"
        self.pd = (*r.pd, True)
        reason = ""
        scale = r.monitor_scale
        if scale < 1.0:  # the collision monitor slows down, and stops, before contact
            doing = "slow" if scale > 0.0 else ("slide" if r.monitor_slid else "stop")
            reason = "collision monitor: " + doing
            if self.monitor != reason:
                events.append(event(EventKind.MONITOR, doing))
        self.monitor = reason
        return reason


# tuple.__new__ makes a named tuple without its Python-level __new__: a third of the cost,
# for the few the cycle makes every tick
_new = tuple.__new__


def _held(r: TickResult, s: _Memory, dt: float, params: CycleParams) -> TickResult:
    """The tick ``r`` braking to rest: on its own formation switch the robot waits while
    the bar comes round and the person walks behind."""
    v, omega = limit_twist(0.0, 0.0, s.v_cmd, s.omega_cmd, dt, params.limits, True)
    return r._replace(v=v, omega=omega)


def _off_line(arm_yaw: float) -> bool:
    """Whether the bar is still more than 20° from in line (the arm's yaw from π)."""
    return abs(math.remainder(arm_yaw - math.pi, math.tau)) > _IN_LINE_WITHIN


def checked_weights(weights) -> tuple[float, float]:
    """Eq 14's ``(w_E, w_h)`` for a tick, as given: two finite numbers >= 0."""
    if not (len(weights) == 2 and all(math.isfinite(w) and w >= 0.0 for w in weights)):
        raise InvalidInputError(f"weights must be two finite numbers >= 0, got {weights!r}")
    return float(weights[0]), float(weights[1])


class PIACycle:
    """The robot's decision cycle for one map and one task goal.

    ``obstacles`` is the static map; ``goal`` the task's goal (m, map frame) for the
    pair's reference point, the bar's midpoint. Raises :class:`GoalBlockedError` when the
    goal cannot be stood on by the side-by-side pair.
    """

    def __init__(
        self,
        obstacles: ObstacleMap,
        goal: tuple[float, float],
        params: CycleParams | None = None,
        grid: OccupancyGrid | None = None,
    ) -> None:
        self.params = p = params or CycleParams()
        if not all(math.isfinite(v) for v in goal):
            raise InvalidInputError(f"goal must be finite, got {goal}")
        reach = p.force.d_max_m + p.geometry.bar_length_m + p.geometry.robot_radius_m + 0.5
        if obstacles.reach_m < reach:
            obstacles = shared.obstacles(obstacles.bounds, obstacles.polygons, reach)
        self.obstacles = obstacles
        x0, y0, x1, y1 = obstacles.bounds
        self.near_map = (x0 - 1.0, y0 - 1.0, x1 + 1.0, y1 + 1.0)  # a reading beyond: bad
        self.goal = (float(goal[0]), float(goal[1]))
        self.grid = grid or rasterise(obstacles, p.planner.resolution_m)
        build = PairBuild(p)  # the pair's geometry: the tick's (self.tick.build)
        self.navigator = Navigator(self.grid, self.goal, p)
        self.intentions = ExplicitIntentions(p, self.navigator)
        self.projector = Projector(p, obstacles, build, self.navigator)
        self.inference = UnpressedIntentions(
            p.inference, self.intentions, self.navigator, self.projector
        )
        self.tick = CompiledTick(p, obstacles, self.grid, self.goal, build)
        self.recovery = Recovery(p, self.grid, self.navigator, self.intentions, (obstacles, build))
        self.reset()
        self.navigator.warm_up()
        self.tick.warm_up()

    def reset(self) -> None:
        """Forget everything about the episode so far (the map and plans stay cached)."""
        self._s = _Memory()
        self.navigator.reset()
        self.intentions.reset()
        self.inference.reset()
        self.recovery.reset()

    @property
    def last_command(self) -> tuple[float, float]:
        """The last ``(v, ω)`` commanded (m/s, rad/s)."""
        return self._s.v_cmd, self._s.omega_cmd

    def step(
        self, perception: Perception, weights: tuple[float, float] | None = None
    ) -> tuple[Command, CycleInfo]:
        """Run one tick of the cycle on ``perception``; ``weights`` replaces eq 14's
        ``(w_E, w_h)`` for this tick (a learning policy's choice; default: the parameters)."""
        p, s, params, nav = perception, self._s, self.params, self.navigator
        weights = self.tick.weights if weights is None else checked_weights(weights)
        events: list[Event] = []
        t, dt = p.t, NOMINAL_DT
        if s.t_prev is not None:
            dt = min(t - s.t_prev, _MAX_DT) if math.isfinite(t) and t > s.t_prev else 0.0
        # 1. guards: stale, missing, non-finite or impossible input stops the robot
        fault = input_fault(p, params.stale_timeout_s, self.near_map)
        if fault:
            return self._stop(p, dt, fault, events)
        # 2. intention: expiry and presses (eq 12), from where frame C is
        pose = (p.robot.x, p.robot.y, p.robot.theta)
        c = self._frame_c(p, pose)
        presses = self.intentions.presses
        self.intentions.handle(p, c[0], c[1], events)
        # 3. planning: the environment the intentions make, its route and waypoint
        env = self._environment(t, dt, c, pose, events)
        if isinstance(env, str):  # no route: why
            return self._stop(p, dt, env, events)
        at = (c, pose, s.role_numbers.current, p.human)
        waypoint = self.recovery.steer(t, at, s.goal_reached, events)  # a stall's way out
        if isinstance(waypoint, str):  # every behaviour tried: why it stops
            return self._stop(p, dt, waypoint, events)
        env, weights = self.recovery.shaped(env, weights, s.role_numbers.current)  # backing off
        # 4-6. perception (eqs 2-10), awareness (11-15, roles) and action: the tick
        now, memory = s.for_tick(p, dt, pose, c, waypoint, weights)
        r = self.tick.run(env, now, memory)
        if r.f_h_raw_norm > params.safety_force_N:
            # power and force limiting (ISO/TS 15066): a pull this hard is no intention
            limit = f"{params.safety_force_N:.0f} N"
            return self._stop(
                p, dt, f"force {r.f_h_raw_norm:.0f} N above the safety limit of {limit}", events
            )
        reason = s.keep(r, self.tick.explicit, events)
        if not reason and self.intentions.own_in_line and _off_line(p.sensor_yaw):
            r, reason = _held(r, s, dt, params), "formation switch: the bar turns"
        if params.inference.enabled and params.mode is Mode.PIA and not s.goal_reached:
            pressed = presses != self.intentions.presses
            self.inference.update(t, pose, c, r.f_h, p.robot_twist, env, pressed, events)
        aw = params.awareness
        if aw.projections_enabled and t >= s.next_projection:
            start = RolloutStart(pose, (r.v, r.omega), PDState(*s.pd), r.f_h)
            weights_now = (r.w_e, r.w_h)
            s.projections = self.projector.lazily(
                start, weights_now, self.intentions.active, nav.waypoint, self.goal
            )
            s.next_projection = t + aw.projection_period_s
        s.t_prev = t
        s.v_cmd, s.omega_cmd = r.v, r.omega
        s.v_meas, s.omega_meas = p.robot_twist.v, p.robot_twist.omega
        if s.fault:
            events.append(RESUMED)
            s.fault = ""
        command = Command(r.v, r.omega, env.formation, s.goal_reached, reason)
        return command, self._info(t, dt, "", env.formation, c, r, events)

    def _environment(
        self, t: float, dt: float, c: XY, pose: tuple[float, float, float], events: list[Event]
    ) -> Environment | str:
        """The environment the intentions make, with its route and waypoint renewed (in
        line, the robot at the front leads: the waypoint is picked from the robot's place
        in ``pose``, through the person's passage as on its own switch); where the
        side-by-side pair has no route, the robot's own switch
        to in line first (``PlannerParams.formation_policy``); or why there is no route.
        First, a person opposing the route for long refuses it (the robot gives way)."""
        lead = (pose[0], pose[1])
        if not self._s.goal_reached:
            roles = self._s.role_numbers.current
            self.recovery.negotiate(dt, c, roles, t, events, heading=pose[2])
        mine = self.intentions
        if mine.switch_at is not None and mine.reached_switch(c[0], c[1]):
            mine.go_in_line(t, c[0], c[1], events)  # where the pair turns into line: now
        for attempt in range(3):
            own = mine.own_in_line
            try:
                env = self.navigator.follow(mine.active, t, c, events, mine.switch_at, lead, own)
            except PlanningError as err:
                if attempt == 2 or not mine.go_in_line(t, c[0], c[1], events):
                    return f"no route: {err}"
                continue
            if attempt == 2 or not mine.shorter_in_line(t, c[0], c[1], events):
                return env  # (policy when_shorter: in line, if that is much shorter)
        raise AssertionError("unreachable")  # pragma: no cover

    def _frame_c(self, p: Perception, pose: tuple[float, float, float]) -> tuple[float, float]:
        """Frame C's origin: between the gripper and the handle when the handle is seen,
        else where the formation puts it."""
        x, y, th = pose
        if p.handle is not None:  # the gripper (rotate_xy of its offset, written out)
            ax, ay = self.tick.build.grasp
            ct, st = math.cos(th), math.sin(th)
            gx, gy = x + (ct * ax - st * ay), y + (st * ax + ct * ay)
            return (gx + p.handle[0]) / 2, (gy + p.handle[1]) / 2
        env = self.navigator.env or apply_intentions(self.intentions.active, self.goal)
        return self.tick.build.c_origin(x, y, th, env.formation)

    def _stop(
        self, p: Perception, dt: float, reason: str, events: list[Event]
    ) -> tuple[Command, CycleInfo]:
        """Decelerate to rest as fast as the limits allow, and say why."""
        s = self._s
        v, omega = limit_twist(
            0.0, 0.0, s.v_cmd, s.omega_cmd, dt, self.params.limits, coordinated=False
        )
        if math.isfinite(p.t) and (s.t_prev is None or p.t > s.t_prev):
            s.t_prev = p.t
        s.v_cmd, s.omega_cmd = v, omega
        if p.robot_twist.is_finite():
            s.v_meas, s.omega_meas = p.robot_twist.v, p.robot_twist.omega
        s.pd = (0.0, 0.0, 0.0, 0.0, False)  # a PDState's at rest
        env = self.navigator.env
        formation = env.formation if env else Formation.SIDE_BY_SIDE
        # announced as a stop begins, not again for each new reading (its numbers)
        if s.fault != reason and _NUMBER.sub("#", s.fault) != _NUMBER.sub("#", reason):
            events.append(event(EventKind.SAFE_STOP, reason))
        s.fault = reason
        info = self._info(p.t, dt, reason, formation, (0.0, 0.0), None, events)
        return Command(v, omega, formation, stopping=True, reason=reason), info

    def _info(
        self,
        t: float,
        dt: float,
        fault: str,
        formation: Formation,
        c: tuple[float, float],
        r: TickResult | None,
        events: list[Event],
    ) -> CycleInfo:
        """The tick's :class:`CycleInfo`: the tick's forces ``r`` (None in a safe stop:
        :attr:`CompiledTick.at_rest`'s zeros), and what the cycle's parts remember."""
        s, nav, mine = self._s, self.navigator, self.intentions
        current = s.roles.current
        if r is None:  # a safe stop: no forces this tick
            r, suggested = self.tick.at_rest, current
        else:
            suggested = PAIRS[r.suggested]
        return CycleInfo(  # positional, in its fields' order: a keyword costs 30 ns
            t, dt, self.params.mode, fault, s.goal_reached, formation, c, self.recovery.target,
            r.f_rep, r.f_goal, r.f_env, r.f_h, r.i_im, r.cos_phi, r.f_human, r.f_des, r.w_e,
            r.w_h, r.effort, current, suggested, mine.active, tuple(events), nav.route,
            nav.replans, nav.route_switches, mine.presses, s.roles.switches, s.projections,
            self.inference.belief, self.inference.hypotheses,
        )  # fmt: skip
