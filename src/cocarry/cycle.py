"""The Perception-Intention-Action cycle: the one place that runs model, planning and control.

``PIACycle.step(perception) -> (command, info)`` does, in order:

1. guards: stale, missing or non-finite input stops the robot within its limits;
2. intention: expiry and button presses (eq 12), the human's force in frame C (eqs 8-10);
3. planning: the route from wherever the pair is, and a waypoint in line of sight;
4. perception: repulsion and attraction (eqs 2-7) in the environment the intentions shape;
5. awareness: implicit intention (eq 11), roles (Section V), desired force (eqs 13-15),
   and, at their own lower rate, projections of each option;
6. action: the PD task controller and the limits (Section VI).

The cycle is deterministic given its inputs and parameters and keeps all its memory in
itself; the same object runs against a simulator, a recording or a robot.
"""

from __future__ import annotations

import math
import types
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from cocarry import jit
from cocarry.control.action import drive
from cocarry.control.limits import limit_twist, limit_twist_xy
from cocarry.control.pd import PDState
from cocarry.control.watchdog import input_fault
from cocarry.errors import InvalidInputError, PlanningError
from cocarry.info import CycleInfo
from cocarry.model.awareness import desired_force_xy, human_contribution_xy
from cocarry.model.explicit import (
    ActiveIntention,
    Environment,
    apply_intentions,
    rising_edges,
    split_expired,
)
from cocarry.model.inference import HYPOTHESES, BeliefTracker, expected_direction
from cocarry.model.intention import implicit_intention_xy, rotate_xy
from cocarry.model.pair import Body, body_points, env_forces, sense
from cocarry.model.projection import LazyProjections, project
from cocarry.model.roles import (
    MODES,
    OPPOSED,
    PAIRS,
    RoleState,
    classify_numbers,
    role_numbers,
    role_state,
    update_numbers,
)
from cocarry.params import CycleParams
from cocarry.planning import shared
from cocarry.planning.grid import OccupancyGrid, rasterise
from cocarry.planning.obstacles import ObstacleMap, border_vectors_packed
from cocarry.planning.route import Route, narrow_stretch, pick_waypoint
from cocarry.planning.search import CostField, GridPlanner
from cocarry.types import (
    Command,
    Formation,
    IntentionKind,
    Mode,
    Perception,
    Projection,
)

_NOMINAL_DT = 0.01
_MAX_DT = 0.2
_compiled: list = []  # the tick's compiled twins, made on first use (see cocarry.jit)


def _tick_functions() -> types.SimpleNamespace | None:
    """The compiled :func:`decide` (with the extra ``fast``), or None: the plain one then
    runs, with the same results."""
    if not jit.ENABLED:
        return None
    if not _compiled:
        _compiled.append(
            jit.compile_family([decide], replace={"border_vectors": border_vectors_packed})
        )
    return _compiled[0]


def pack(
    body, control, attract, force, c_offset, bar_mass, mode, role_params, adversarial_gain,
    goal, goal_params, controller, limits, grid_frame, zones,
):  # fmt: skip
    """What :func:`decide` takes that stays while the environment does, as one list of
    numbers (bools as 0 or 1): one argument instead of fifty, each of which compiled
    code would otherwise take apart on every call. :func:`unpack` gives it back.
    ``grid_frame`` is the grid's origin and cell, the rest as :func:`decide` names them."""
    return [
        *body, *control, float(attract), *force[:2], float(force[2]), *force[3:], *c_offset,
        bar_mass, float(mode), *role_params, adversarial_gain, *goal, *goal_params,
        *controller[:5], float(controller[5]), *limits, *grid_frame, *zones,
    ]  # fmt: skip


def unpack(k):
    """:func:`pack`'s arguments from its list (or an array of it)."""
    return (
        (k[0], k[1], k[2], k[3], k[4], k[5], k[6]),  # body
        (k[7], k[8]),  # control
        k[9] != 0.0,  # attract
        (k[10], k[11], k[12] != 0.0, k[13], k[14], k[15], k[16], k[17]),  # force
        (k[18], k[19]),  # c_offset
        k[20],  # bar_mass
        int(k[21]),  # mode
        (k[22], k[23], k[24], k[25]),  # role_params
        k[26],  # adversarial_gain
        (k[27], k[28]),  # goal
        (k[29], k[30], k[31], k[32]),  # goal_params
        (k[33], k[34], k[35], k[36], k[37], k[38] != 0.0),  # controller
        (k[39], k[40], k[41], k[42], k[43]),  # limits
        (k[44], k[45], k[46]),  # grid_frame
        (k[47], k[48]),  # zones
    )


def decide(
    k, obstacles, clearance, discs, pose, c, human, waypoint, twist, accel, sensor_yaw,
    wrench, explicit, roles, t, weights, settled_since, goal_reached, pd, previous, dt,
):  # fmt: skip
    """One tick of perception, awareness and action on plain numbers, in the cycle's order.

    ``k`` holds what stays while the environment does (:func:`pack`): the pair's body, the
    control point, whether the goal attracts, the force parameters, frame C's origin and
    the bar's mass (as :func:`~cocarry.model.pair.sense` takes them), the mode's number,
    the role parameters (weak force, collaborative cos, adversarial cos, min dwell), the
    adversarial gain of ``w_E``, the task's goal, the goal test's parameters (tolerance,
    settle radius, settle force, settle time), the controller, the limits, the grid's
    frame (with ``clearance``, the grid as the collision monitor takes it) and the
    monitor's zones (as :func:`~cocarry.control.action.drive` takes them).

    In order: :func:`~cocarry.model.pair.sense` (eqs 2-10); the roles
    (:func:`~cocarry.model.roles.classify_numbers`, ``explicit`` as (take control, narrow
    passage) active, then :func:`~cocarry.model.roles.update_numbers` on ``roles``); the
    implicit intention and the desired force (eqs 11, 13-15, with ``weights`` ``(w_E,
    w_h)``, ``w_E`` times the adversarial gain and no potentiation for an adversarial
    human, no human term for the teacher); the goal test (:func:`at_goal`,
    ``settled_since`` NaN when not resting, unless ``goal_reached`` or a narrow passage is
    active); then, unless at the goal, :func:`~cocarry.control.action.drive` on the
    desired force, and at the goal the quickest coordinated stop.

    Returns sense's forces ``(rx, ry, gx, gy, ex, ey, raw, hx, hy, |f_h|, cos φ)``, the
    suggested pair and whether at once, the new role numbers (five), ``(i_im, w_E, w_h,
    f_des x, y, F_H x, y)``, ``(arrived, settled_since)`` and drive's nine numbers (at the
    goal the PD's are zero and the monitor's factor 1).
    """
    (
        body, control, attract, force, c_offset, bar_mass, mode, role_params,
        adversarial_gain, goal, goal_params, controller, limits, grid_frame, zones,
    ) = unpack(k)  # fmt: skip
    grid = (clearance, grid_frame[0], grid_frame[1], grid_frame[2])
    rx, ry, gx, gy, ex, ey, _, _, raw, hx, hy, magnitude, cos_phi = sense(
        obstacles, pose, c, human, body, waypoint, discs, control, attract, force, twist,
        accel, c_offset, sensor_yaw, wrench, bar_mass,
    )  # fmt: skip
    weak, collaborative, adversarial, dwell = role_params
    suggested, immediate = classify_numbers(
        mode, explicit[0], explicit[1], magnitude, cos_phi, (weak, collaborative, adversarial)
    )
    current, candidate, since, switches, from_command = update_numbers(
        roles, suggested, immediate, t, dwell
    )
    w_e, w_h = weights
    i_im = implicit_intention_xy(hx, hy, gx, gy)
    if current == OPPOSED:  # situation D: the robot favours the task
        w_e *= adversarial_gain
        i_im = 0.0
    if mode == 1:  # teacher: the human's force is no input
        fdx, fdy = desired_force_xy(ex, ey, 0.0, 0.0, i_im, w_e, w_h)
    else:
        fdx, fdy = desired_force_xy(ex, ey, hx, hy, i_im, w_e, w_h)
    fhx, fhy = human_contribution_xy(hx, hy, i_im)
    arrived = False
    if not goal_reached and not explicit[1]:
        arrived, settled_since = at_goal(t, c, (fdx, fdy), goal, goal_params, settled_since)
    if goal_reached or arrived:
        v, omega = limit_twist_xy(0.0, 0.0, previous[0], previous[1], dt, limits, True)
        e_x = e_y = de_x = de_y = ux = uy = 0.0
        scale = 1.0
    else:
        v, omega, e_x, e_y, de_x, de_y, ux, uy, scale = drive(
            (fdx, fdy), pd, previous, dt, force[7], controller, limits, control, obstacles,
            grid, pose, c, human, body, zones,
        )  # fmt: skip
    return (
        rx, ry, gx, gy, ex, ey, raw, hx, hy, magnitude, cos_phi,
        suggested, immediate, current, candidate, since, switches, from_command,
        i_im, w_e, w_h, fdx, fdy, fhx, fhy, arrived, settled_since,
        v, omega, e_x, e_y, de_x, de_y, ux, uy, scale,
    )  # fmt: skip


def at_goal(t, c, f_des, goal, params, settled_since):
    """Within the goal tolerance, or settled in the equilibrium just short of it, and
    since when the pair has rested (NaN: it has not).

    The paper notes that obstacles near the goal move the pair's equilibrium to some
    distance short of it; resting there (``|F_Des|`` under the settle force for the
    settle time) within the settle radius counts as arriving. ``params`` is
    ``(goal_tolerance_m, settle_radius_m, settle_force_N, settle_s)``.
    """
    tolerance, radius, settle_force, settle_s = params
    dist = math.hypot(goal[0] - c[0], goal[1] - c[1])
    if dist < tolerance:
        return True, settled_since
    if dist < radius and math.hypot(f_des[0], f_des[1]) < settle_force:
        if math.isnan(settled_since):
            settled_since = t
        return t - settled_since >= settle_s, settled_since
    return False, math.nan


_PLAIN = types.SimpleNamespace(decide=decide)


@dataclass
class _State:
    t_prev: float | None = None
    v_cmd: float = 0.0
    omega_cmd: float = 0.0
    v_meas: float = 0.0
    omega_meas: float = 0.0
    pd: tuple[float, float, float, float, bool] = (0.0, 0.0, 0.0, 0.0, False)  # PDState's
    buttons: tuple[bool, ...] = ()
    intentions: tuple[ActiveIntention, ...] = ()
    env: Environment | None = None
    env_from: tuple[ActiveIntention, ...] = ()  # the intentions ``env`` was made from
    cost_field: CostField | None = None
    route: Route | None = None
    waypoint: tuple[float, float] = (0.0, 0.0)
    next_route_update: float = -math.inf
    next_projection: float = -math.inf
    projections: Sequence[Projection] = ()
    roles: RoleState = field(default_factory=RoleState)
    replans: int = 0
    route_switches: int = 0
    button_presses: int = 0
    goal_reached: bool = False
    settled_since: float = math.nan  # since when resting near the goal (NaN: not)
    fault: str = ""
    monitor: str = ""
    pressed_at: dict[int, float] = field(default_factory=dict)
    tracker: BeliefTracker | None = None
    belief: tuple[float, ...] = ()
    hypotheses: tuple[Projection, ...] = ()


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
        self.params = params or CycleParams()
        p = self.params
        g = p.geometry
        half = g.bar_length_m / 2
        self._c_offsets = {  # the geometry is fixed: frame C's origin for each formation
            f: (
                g.grasp_x_m + half * math.cos(g.bar_yaw(f)),
                g.grasp_y_m + half * math.sin(g.bar_yaw(f)),
            )
            for f in Formation
        }
        if not all(math.isfinite(v) for v in goal):
            raise InvalidInputError(f"goal must be finite, got {goal}")
        reach = p.force.d_max_m + p.geometry.bar_length_m + p.geometry.robot_radius_m + 0.5
        if obstacles.reach_m < reach:
            obstacles = shared.obstacles(obstacles.bounds, obstacles.polygons, reach)
        self.obstacles = obstacles
        bx0, by0, bx1, by1 = obstacles.bounds
        self._near_map = (bx0 - 1.0, by0 - 1.0, bx1 + 1.0, by1 + 1.0)
        self.goal = (float(goal[0]), float(goal[1]))
        self.grid = grid or rasterise(obstacles, p.planner.resolution_m)
        self.planner = GridPlanner(self.grid, p.planner)
        self._fields: dict[tuple[object, ...], CostField] = {}
        self._sight_field: CostField | None = None
        self._sight = np.zeros(self.grid.shape, dtype=bool)
        self._hypothesis_fields: dict[tuple[object, ...], CostField] = {}
        self._field_for(apply_intentions((), self.goal))  # fails early on a bad goal
        # what the tick's functions take, as floats (a parameter given as an int would
        # otherwise make numba compile again, mid-run)
        self._body: dict[Formation, Body] = {
            f: tuple(float(v) for v in (*self._c_offsets[f], g.grasp_x_m, g.grasp_y_m,
                     g.robot_radius_m, g.human_radius_m, g.bar_length_m))
            for f in Formation
        }  # fmt: skip
        c = p.controller
        self._controller = (
            *(float(v) for v in (c.k_p, c.k_d, c.derivative_tau_s, c.linear_gain_mps,
              c.angular_gain_radps)),
            bool(c.pivot_compensation),
        )  # fmt: skip
        grid_ = self.grid  # its origin and cell, as the collision monitor takes them
        self._grid_frame = (float(grid_.x0), float(grid_.y0), float(grid_.resolution_m))
        self._zones = (float(p.stop_zone_m), float(p.slow_zone_m))
        r, aw, pp = p.roles, p.awareness, p.planner
        self._mode = MODES.index(p.mode)
        self._role_params = tuple(
            float(v)
            for v in (r.weak_force_N, r.collaborative_cos, r.adversarial_cos, r.min_dwell_s)
        )
        self._weights = (float(aw.w_e), float(aw.w_h))
        self._adversarial_gain = float(aw.adversarial_w_e_gain)
        self._goal_params = tuple(
            float(v)
            for v in (pp.goal_tolerance_m, pp.settle_radius_m, pp.settle_force_N, pp.settle_s)
        )
        self._roles: tuple[RoleState | None, tuple] = (None, ())  # see step
        self._watch: tuple[object, float, tuple] = (None, math.inf, ())  # _handle_intentions
        self._bar_mass = float(g.bar_mass_kg)
        self._grasp = (g.grasp_x_m, g.grasp_y_m)  # as given: the arithmetic is rotate_xy's
        self._discs: tuple[object, np.ndarray] = ((), np.zeros((0, 3)))
        self._tick: tuple[types.SimpleNamespace, object] | None = None
        self._env_inputs: tuple[object, ...] = (None,)  # see _inputs_for
        self.reset()
        self._warm_up()

    def _warm_up(self) -> None:
        """Run the tick's compiled functions once, on the goal, so that numba compiles
        them (or loads them from its cache) now rather than in the first control period
        (on a robot, seconds without a command). Nothing it computes is kept."""
        env = apply_intentions((), self.goal)
        field_ = self._field_for(env)
        gx, gy = float(self.goal[0]), float(self.goal[1])  # of the types the tick has
        route = field_.route(gx, gy)
        self._waypoint_of(route, field_, gx, gy, self._sight_mask(field_))
        route.distance_to(gx, gy)
        for key in ("cells", "known", "where", "centres", "steps"):
            field_._memo.pop(key, None)  # the route from the goal is not one to build on
        tick, obstacles, discs = self._tick_inputs(env)
        if tick is _PLAIN:
            return
        goal, pose, zero = (gx, gy), (gx, gy, 0.0), (0.0, 0.0)
        args = (
            np.array(self._constants(env), dtype=np.float64), obstacles, self.grid.clearance_m,
            discs, pose, goal, goal, goal, zero, zero, 0.0, zero, (False, False),
            role_numbers(RoleState()), 0.0, self._weights, math.nan, False,
            (0.0, 0.0, 0.0, 0.0, False), zero, _NOMINAL_DT,
        )  # fmt: skip
        tick.decide(*args)
        # from here on the tick calls the machine code for these types directly
        self._tick = (types.SimpleNamespace(decide=jit.fixed(tick.decide, args)), obstacles)

    def reset(self) -> None:
        """Forget everything about the episode so far (the map and plans stay cached)."""
        self._s = _State()

    # --- planning -----------------------------------------------------------------------

    def _field_for(self, env: Environment) -> CostField:
        inflation = self.params.geometry.inflation_m(env.formation)
        key = (env.goal, inflation, env.discs)
        if key not in self._fields:
            if len(self._fields) > 16:
                self._fields.clear()
            self._fields[key] = shared.field(self.planner, env.goal, inflation, env.discs)
        return self._fields[key]

    def _sight_of(self, field_: CostField) -> np.ndarray:
        """Cells a line of sight may not cross: the field's blocked cells plus a margin."""
        margin = self.params.planner.sight_margin_m
        return field_.blocked | (self.grid.clearance_m < field_.inflation_m + margin)

    def _sight_mask(self, field_: CostField) -> np.ndarray:
        """:meth:`_sight_of` the robot's own field, kept while the field stays."""
        if self._sight_field is not field_:  # the field itself: an id can be reused
            self._sight = self._sight_of(field_)
            self._sight_field = field_
        return self._sight

    def _waypoint_of(
        self, route: Route, field_: CostField, cx: float, cy: float, sight: np.ndarray
    ) -> tuple[float, float]:
        """The waypoint on ``route`` in line of sight of ``(cx, cy)``."""
        wx, wy, _ = pick_waypoint(
            route,
            cx,
            cy,
            sight,
            self.grid,
            self.params.planner.waypoint_max_ahead_m,
            goal_blocked=field_.blocked,
        )
        return wx, wy

    def _set_environment(self, env: Environment, events: list[str]) -> None:
        s = self._s
        if s.env is env or s.env == env:
            return
        s.cost_field = self._field_for(env)
        if s.env is not None:
            s.replans += 1
            events.append("replanned")
        s.env = env
        s.next_route_update = -math.inf

    def _update_route(self, t: float, cx: float, cy: float, events: list[str]) -> None:
        s = self._s
        assert s.cost_field is not None
        new = s.cost_field.route(cx, cy)
        old = s.route
        if old is not None and old.goal == new.goal:
            ahead = self.params.planner.route_switch_m
            px, py = new.point_at(min(new.length_m, 2 * ahead))
            if old.distance_to(px, py) > ahead:
                s.route_switches += 1
                events.append("route switched")
        s.route = new
        s.waypoint = self._waypoint_of(new, s.cost_field, cx, cy, self._sight_mask(s.cost_field))
        s.next_route_update = t + self.params.planner.update_period_s

    # --- explicit intentions ------------------------------------------------------------

    def _candidate(
        self, kind: IntentionKind, t: float, cx: float, cy: float
    ) -> tuple[ActiveIntention | None, tuple[ActiveIntention, ...], str]:
        """The intention a press of ``kind`` would make now, the intentions it would join,
        and what happened (the acceptance text, or why it cannot be made)."""
        s = self._s
        ip = self.params.intention
        t_end = t + ip.validity(kind)
        others = tuple(
            i for i in s.intentions if i.kind is not kind or kind is IntentionKind.ROUTE_NOT_ALLOWED
        )
        if kind is IntentionKind.TAKE_CONTROL:
            return ActiveIntention(kind, t, t_end), others, "take_control"
        if kind is IntentionKind.NARROW_PASSAGE:
            in_line = replace(
                apply_intentions(others, self.goal), formation=Formation.IN_LINE, goal=self.goal
            )
            try:
                route = self._field_for(in_line).route(cx, cy)
            except PlanningError as err:
                return None, others, f"narrow_passage: {err}"
            stretch = narrow_stretch(
                route,
                self.grid,
                self.params.geometry.side_by_side_inflation_m,
                route.progress(cx, cy),
                ip.passage_search_m,
            )
            if stretch is None:
                return (
                    None,
                    others,
                    f"narrow_passage: no passage within {ip.passage_search_m} m ahead",
                )
            subgoal = route.point_at(stretch[1] + ip.subgoal_beyond_m)
            return (
                ActiveIntention(kind, t, t_end, subgoal=subgoal),
                others,
                f"narrow_passage: sub-goal ({subgoal[0]:.2f}, {subgoal[1]:.2f})",
            )
        # route not allowed: a virtual obstacle on the current route ahead of the pair
        route = s.route
        if route is None:
            return None, others, "route_not_allowed: no route yet"
        s_ahead = route.progress(cx, cy) + ip.virtual_obstacle_ahead_m
        if s_ahead + ip.virtual_obstacle_radius_m >= route.length_m:
            return None, others, "route_not_allowed: the goal is closer than the blocked point"
        vx, vy = route.point_at(s_ahead)
        candidate = ActiveIntention(kind, t, t_end, disc=(vx, vy, ip.virtual_obstacle_radius_m))
        return candidate, others, f"route_not_allowed: virtual obstacle at ({vx:.2f}, {vy:.2f})"

    def _press(
        self,
        kind: IntentionKind,
        t: float,
        cx: float,
        cy: float,
        events: list[str],
        inferred: bool = False,
    ) -> bool:
        """Accept (or reject, saying why) an explicit intention; True when accepted.

        ``inferred``: the robot adopts it from the person's force, not from a button; the
        intention is the same, marked ``inferred``, and a rejection is not reported.
        """
        s = self._s
        candidate, others, text = self._candidate(kind, t, cx, cy)
        if candidate is not None and kind is IntentionKind.ROUTE_NOT_ALLOWED:
            try:  # the pair must still have a way to the goal
                self._field_for(apply_intentions((*others, candidate), self.goal)).route_from(
                    cx, cy
                )
            except PlanningError as err:
                candidate, text = None, f"route_not_allowed: {err}"
        if candidate is None:
            if not inferred:
                events.append(f"rejected {text}")
            return False
        if inferred:
            candidate = replace(candidate, inferred=True)
        s.intentions = (*others, candidate)
        events.append(f"{'inferred' if inferred else 'accepted'} {text}")
        return True

    def _handle_intentions(self, p: Perception, cx: float, cy: float, events: list[str]) -> None:
        """Expiry, completed passages and presses, when an intention is active or a button
        is down (:meth:`step` skips the rest)."""
        s = self._s
        watch = self._watch
        if watch[0] is not s.intentions:  # the earliest end and the sub-goals, per tuple
            subgoals = tuple(
                i.subgoal
                for i in s.intentions
                if i.kind is IntentionKind.NARROW_PASSAGE and i.subgoal
            )
            ends = [i.t_end for i in s.intentions]
            watch = self._watch = (s.intentions, min(ends, default=math.inf), subgoals)
        if p.t >= watch[1]:  # one has run out
            kept, expired = split_expired(s.intentions, p.t)
        else:
            kept, expired = s.intentions, ()
        for gone in expired:
            events.append(f"expired {gone.kind.value}")
        # a narrow passage is done once its sub-goal is reached
        near = 2 * self.params.planner.goal_tolerance_m
        done: tuple[ActiveIntention, ...] = ()
        if watch[2] and any(math.hypot(x - cx, y - cy) < near for x, y in watch[2]):
            done = tuple(
                i
                for i in kept
                if i.kind is IntentionKind.NARROW_PASSAGE
                and i.subgoal
                and math.hypot(i.subgoal[0] - cx, i.subgoal[1] - cy) < near
            )
        if expired or done:  # otherwise the same intentions: keep the tuple
            events.extend("completed narrow_passage" for _ in done)
            s.intentions = tuple(i for i in kept if i not in done)
        buttons = tuple(p.buttons)
        if buttons == s.buttons:
            return  # no button went down
        mapping = self.params.intention.buttons
        for index in rising_edges(s.buttons, buttons):
            if p.t - s.pressed_at.get(index, -math.inf) < self.params.intention.debounce_s:
                continue  # a contact bouncing, not a new press
            s.pressed_at[index] = p.t
            s.button_presses += 1
            kind = mapping[index] if index < len(mapping) else None
            if kind is None:
                events.append(f"button {index + 1} is unassigned: ignored")
            elif self.params.mode is not Mode.PIA:
                events.append(
                    f"button {index + 1} ({kind.value}) ignored in mode {self.params.mode.value}"
                )
            else:
                self._press(kind, p.t, cx, cy, events)
        s.buttons = buttons

    # --- forces -------------------------------------------------------------------------

    def _body_points(
        self, x: float, y: float, th: float, formation: Formation
    ) -> tuple[tuple[float, float], list[tuple[float, float, float]]]:
        """Frame C's origin and the pair's body points (x, y, radius) for a robot pose."""
        return body_points(x, y, th, self._body[formation])

    def _c_offset(self, formation: Formation) -> tuple[float, float]:
        """Frame C's origin (the bar's midpoint) in the robot frame, for a formation."""
        return self._c_offsets[formation]

    def _control_offset(self, formation: Formation) -> tuple[float, float]:
        """The point (robot frame) the goal pulls and the controller steers.

        Side by side it is frame C's origin, the bar's midpoint beside the robot; the
        controller turns the pair about it. In line the bar's midpoint trails behind the
        base, and steering a point behind the wheels is unstable (like reversing a
        trailer), so the gripper, just ahead of them, leads instead.
        """
        if formation is Formation.IN_LINE:
            g = self.params.geometry
            return g.grasp_x_m, g.grasp_y_m
        return self._c_offsets[formation]

    def _env_forces(
        self,
        points: list[tuple[float, float, float]],
        c: tuple[float, float],
        th: float,
        target: tuple[float, float],
        env: Environment,
    ) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """``(repulsion, goal force, F_E^norm)`` in frame C: :func:`~cocarry.model.pair.env_forces`
        in ``env``, pulling the control point (see :meth:`_control_offset`) to ``target``."""
        attract = env.attraction and self.params.mode is not Mode.SLAVE
        control = self._control_offset(env.formation)
        force = self.params.force.as_tuple
        return env_forces(self.obstacles, points, c, th, target, env.discs, control, attract, force)

    def _tick_inputs(self, env: Environment) -> tuple[types.SimpleNamespace, object, object]:
        """The tick's functions and what they take for the obstacles and ``env``'s discs:
        the compiled twins take the map's packed tables and the discs as an array. Chosen
        at the first tick (:data:`cocarry.jit.ENABLED` is read then)."""
        if self._tick is None:
            compiled = _tick_functions()
            self._tick = (
                (_PLAIN, self.obstacles)
                if compiled is None
                else (compiled, self.obstacles.packed())
            )
        tick, obstacles = self._tick
        if tick is _PLAIN:
            return tick, obstacles, env.discs
        if self._discs[0] is not env.discs:
            self._discs = (env.discs, np.array(env.discs, dtype=float).reshape(-1, 3))
        return tick, obstacles, self._discs[1]

    def _inputs_for(self, env: Environment) -> tuple[object, ...]:
        """What the tick's function takes that follows from ``env`` alone: ``env``, then
        :meth:`_tick_inputs`, :func:`pack`'s constants (a list for the plain function,
        an array for the compiled one) and whether take control and a narrow passage are
        active. Kept while the environment stays."""
        tick, obstacles, discs = self._tick_inputs(env)
        constants = self._constants(env)
        if tick is not _PLAIN:
            constants = np.array(constants, dtype=np.float64)
        kinds = env.kinds  # take control and narrow passage: active or not
        explicit = (IntentionKind.TAKE_CONTROL in kinds, IntentionKind.NARROW_PASSAGE in kinds)
        return env, tick, obstacles, discs, constants, explicit

    def _constants(self, env: Environment) -> list[float]:
        f = env.formation
        p = self.params
        return pack(
            self._body[f], self._control_offset(f),
            env.attraction and p.mode is not Mode.SLAVE, p.force.as_tuple, self._c_offset(f),
            self._bar_mass, self._mode, self._role_params, self._adversarial_gain, self.goal,
            self._goal_params, self._controller, p.limits.as_tuple, self._grid_frame,
            self._zones,
        )  # fmt: skip

    # --- the tick -----------------------------------------------------------------------

    def step(
        self, perception: Perception, weights: tuple[float, float] | None = None
    ) -> tuple[Command, CycleInfo]:
        """Run one tick of the cycle on ``perception``; ``weights`` replaces eq 14's
        ``(w_E, w_h)`` for this tick (a learning policy's choice; default: the parameters)."""
        p = perception
        s = self._s
        params = self.params
        if weights is not None and not (
            len(weights) == 2 and all(math.isfinite(w) and w >= 0.0 for w in weights)
        ):
            raise InvalidInputError(f"weights must be two finite numbers >= 0, got {weights!r}")
        events: list[str] = []
        t = p.t
        if s.t_prev is None:
            dt = _NOMINAL_DT
        elif math.isfinite(t) and t > s.t_prev:
            dt = min(t - s.t_prev, _MAX_DT)
        else:
            dt = 0.0
        fault = input_fault(p, params.stale_timeout_s) or self._off_map(p)
        if fault:
            return self._stop(p, dt, fault, events)

        x, y, th = p.robot.x, p.robot.y, p.robot.theta
        env = s.env or apply_intentions(s.intentions, self.goal)
        if p.handle is not None:  # the gripper (rotate_xy of its offset, written out)
            ax, ay = self._grasp
            ct, st = math.cos(th), math.sin(th)
            c = (
                (x + (ct * ax - st * ay) + p.handle[0]) / 2,
                (y + (st * ax + ct * ay) + p.handle[1]) / 2,
            )
        else:
            c = self._body_points(x, y, th, env.formation)[0]
        presses_before = s.button_presses
        if s.intentions or any(p.buttons):
            self._handle_intentions(p, c[0], c[1], events)
        else:  # nothing active, nothing pressed: nothing to do
            s.buttons = tuple(p.buttons)
        if s.env is not None and (s.intentions is s.env_from or s.intentions == s.env_from):
            env = s.env  # the intentions it was made from: the same environment
        else:
            env = apply_intentions(s.intentions, self.goal)
        try:
            self._set_environment(env, events)
            s.env_from = s.intentions
            if t >= s.next_route_update or events:
                self._update_route(t, c[0], c[1], events)
        except PlanningError as err:
            return self._stop(p, dt, f"no route: {err}", events)

        # perception (eqs 2-7) and the human's force (eqs 8-10), in frame C
        if self._env_inputs[0] is not env:
            self._env_inputs = self._inputs_for(env)
        _, tick, obstacles, discs, constants, _ = self._env_inputs
        twist = (p.robot_twist.v, p.robot_twist.omega)
        if s.t_prev is not None and dt > 0:
            accel = ((twist[0] - s.v_meas) / dt, (twist[1] - s.omega_meas) / dt)
        else:
            accel = (0.0, 0.0)
        human = (p.human.x, p.human.y)
        if self._roles[0] is not s.roles:  # the role state's numbers, kept while it stays
            self._roles = (s.roles, role_numbers(s.roles))
        aw = params.awareness
        if weights is not None:
            weights = (float(weights[0]), float(weights[1]))
        explicit = self._env_inputs[5]
        narrow = explicit[1]
        (
            rx, ry, gx, gy, ex, ey, raw, hx, hy, _, cos_phi,
            suggested, _, *role_numbers_now, i_im, w_e, w_h, fdx, fdy, fhx, fhy,
            arrived, settled_since, v, omega, e_x, e_y, de_x, de_y, ux, uy, scale,
        ) = tick.decide(
            constants, obstacles, self.grid.clearance_m, discs, (x, y, th), c, human,
            s.waypoint, twist, accel, p.sensor_yaw, (p.wrench.fx, p.wrench.fy),
            explicit, self._roles[1], t,
            weights or self._weights, s.settled_since, s.goal_reached,
            s.pd, (s.v_cmd, s.omega_cmd), dt,
        )  # fmt: skip
        f_rep, f_goal, f_env, f_h, f_des = (rx, ry), (gx, gy), (ex, ey), (hx, hy), (fdx, fdy)
        if raw > params.safety_force_N:
            # power and force limiting (ISO/TS 15066): a pull this hard is no intention
            return self._stop(
                p,
                dt,
                f"force {raw:.0f} N above the safety limit of {params.safety_force_N:.0f} N",
                events,
            )

        # the roles (Section V), with the dwell rule
        numbers = tuple(role_numbers_now)
        if numbers != self._roles[1]:
            s.roles = role_state(numbers)
            self._roles = (s.roles, numbers)
        roles = s.roles.current
        suggested_roles = PAIRS[suggested]

        # the goal test, the PD controller, the limits and the collision monitor (VI)
        if not s.goal_reached and not narrow:
            s.settled_since = settled_since
        if arrived:
            s.goal_reached = True
            events.append("goal reached")
        if s.goal_reached:
            reason = "goal reached"
        else:
            s.pd = (e_x, e_y, de_x, de_y, True)
            reason = ""
            if scale < 1.0:  # the collision monitor slows down, and stops, before contact
                reason = "collision monitor: " + ("stop" if scale == 0.0 else "slow")
                if s.monitor != reason:
                    events.append(reason)
            s.monitor = reason

        if params.inference.enabled and params.mode is Mode.PIA and not s.goal_reached:
            self._infer(t, x, y, th, c, f_h, p, env, presses_before != s.button_presses, events)

        if aw.projections_enabled and t >= s.next_projection:
            # rolled out when first looked at: nothing in the decision reads them, and the
            # inputs are fixed here, so they are the same whenever they are read
            s.projections = LazyProjections(
                partial(
                    self._project,
                    (x, y, th),
                    (v, omega),
                    f_h,
                    (w_e, w_h),
                    s.intentions,
                    s.waypoint,
                    PDState(*s.pd),
                    self.goal,
                )
            )
            s.next_projection = t + aw.projection_period_s

        s.t_prev = t
        s.v_cmd, s.omega_cmd = v, omega
        s.v_meas, s.omega_meas = p.robot_twist.v, p.robot_twist.omega
        if s.fault:
            events.append("resumed: input is good again")
            s.fault = ""
        command = Command(v, omega, env.formation, stopping=s.goal_reached, reason=reason)
        info = CycleInfo(  # positional, in its fields' order: a keyword costs 30 ns
            t,  # t
            dt,  # dt
            params.mode,  # mode
            "",  # fault
            s.goal_reached,  # goal_reached
            env.formation,  # formation
            c,  # c_origin
            s.waypoint,  # waypoint
            f_rep,  # f_rep
            f_goal,  # f_goal
            f_env,  # f_env
            f_h,  # f_h
            i_im,  # i_im
            cos_phi,  # cos_phi
            (fhx, fhy),  # f_human_contribution
            f_des,  # f_des
            w_e,  # w_e
            w_h,  # w_h
            (ux, uy),  # effort
            roles,  # roles
            suggested_roles,  # suggested_roles
            # what _bookkeeping gives, written out: this runs every tick
            s.intentions,  # intentions
            tuple(events),  # events
            s.route,  # route
            s.replans,  # replans
            s.route_switches,  # route_switches
            s.button_presses,  # button_presses
            s.roles.switches,  # role_switches
            s.projections,  # projections
            s.belief,  # belief
            s.hypotheses,  # hypotheses
        )
        return command, info

    def _bookkeeping(self, events: list[str]) -> dict[str, object]:
        """The fields of ``CycleInfo`` that report the cycle's memory rather than this tick
        (:meth:`step` writes them out as well)."""
        s = self._s
        return {
            "intentions": s.intentions,
            "events": tuple(events),
            "route": s.route,
            "replans": s.replans,
            "route_switches": s.route_switches,
            "button_presses": s.button_presses,
            "role_switches": s.roles.switches,
            "projections": s.projections,
            "belief": s.belief,
            "hypotheses": s.hypotheses,
        }

    def _off_map(self, p: Perception) -> str:
        """A position far outside the map is a bad reading, not a place to go."""
        x0, y0, x1, y1 = self._near_map  # the map's bounds and a metre beyond
        r, h, handle = p.robot, p.human, p.handle
        if (
            x0 <= r.x <= x1
            and y0 <= r.y <= y1
            and x0 <= h.x <= x1
            and y0 <= h.y <= y1
            and (handle is None or (x0 <= handle[0] <= x1 and y0 <= handle[1] <= y1))
        ):
            return ""
        return "pose is outside the map"

    def _stop(
        self, p: Perception, dt: float, reason: str, events: list[str]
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
        formation = s.env.formation if s.env else Formation.SIDE_BY_SIDE
        if s.fault != reason:
            events.append(f"safe stop: {reason}")  # once, when a stop (or its cause) begins
        s.fault = reason
        zero = (0.0, 0.0)
        info = CycleInfo(
            t=p.t,
            dt=dt,
            mode=self.params.mode,
            fault=reason,
            goal_reached=s.goal_reached,
            formation=formation,
            c_origin=zero,
            waypoint=s.waypoint,
            f_rep=zero,
            f_goal=zero,
            f_env=zero,
            f_h=zero,
            i_im=0.0,
            cos_phi=0.0,
            f_human_contribution=zero,
            f_des=zero,
            w_e=self.params.awareness.w_e,
            w_h=self.params.awareness.w_h,
            effort=zero,
            roles=s.roles.current,
            suggested_roles=s.roles.current,
            **self._bookkeeping(events),
        )
        return Command(v, omega, formation, stopping=True, reason=reason), info

    # --- inference of unpressed intentions ----------------------------------------------

    def _infer(
        self,
        t: float,
        x: float,
        y: float,
        th: float,
        c: tuple[float, float],
        f_h: tuple[float, float],
        p: Perception,
        env: Environment,
        pressed: bool,
        events: list[str],
    ) -> None:
        """Update the belief over what the person wants; adopt a hypothesis it is sure of."""
        s = self._s
        ip = self.params.inference
        if s.tracker is None:
            s.tracker = BeliefTracker(ip)
        tracker = s.tracker
        if pressed:
            tracker.reset(t)  # a button says it; the force is explained
            s.belief = tracker.belief
            return
        tracker.observe(rotate_xy(f_h[0], f_h[1], th))
        if tracker.due(t):
            # the velocity of frame C in the map
            v, omega = p.robot_twist.v, p.robot_twist.omega
            ox, oy = rotate_xy(c[0] - x, c[1] - y, -th)
            v_pair = rotate_xy(v - omega * oy, omega * ox, th)
            directions, projections = self._hypotheses(t, x, y, th, c, env)
            expected = [
                None if d is None else expected_direction(d, v_pair, ip.wanted_speed_mps)
                for d in directions
            ]
            tracker.update(t, expected)
            s.hypotheses = projections
        s.belief = tracker.belief
        kind = tracker.ready(t)
        if kind is not None:
            belief = max(tracker.belief)
            if self._press(IntentionKind(kind), t, c[0], c[1], events, inferred=True):
                events[-1] += f" (belief {belief:.2f})"
            tracker.reset(t)
            s.belief = tracker.belief

    def _hypotheses(
        self,
        t: float,
        x: float,
        y: float,
        th: float,
        c: tuple[float, float],
        env: Environment,
    ) -> tuple[list[tuple[float, float] | None], tuple[Projection, ...]]:
        """Per hypothesis, the direction its projection takes frame C (None: not possible
        now), and the projections themselves."""
        s = self._s
        cx, cy = c
        options: dict[str, tuple[Environment, tuple[float, float]]] = {"none": (env, s.waypoint)}
        for kind in (IntentionKind.ROUTE_NOT_ALLOWED, IntentionKind.NARROW_PASSAGE):
            candidate, others, _ = self._candidate(kind, t, cx, cy)
            if candidate is None:
                continue
            env_h = apply_intentions((*others, candidate), self.goal)
            try:
                field_ = self._hypothesis_field(env_h)
                route = field_.route(cx, cy)
            except PlanningError:
                continue
            target = self._waypoint_of(route, field_, cx, cy, self._sight_of(field_))
            options[kind.value] = (env_h, target)
        directions: list[tuple[float, float] | None] = []
        projections = []
        for name in HYPOTHESES:
            if name not in options:
                directions.append(None)
                continue
            env_h, target = options[name]
            proj = self._rollout(name, x, y, th, env_h, target)
            projections.append(proj)
            end = proj.end
            d = (end[0] - cx, end[1] - cy) if end is not None else (0.0, 0.0)
            if math.hypot(*d) < 0.05:  # the rollout hardly moves: the way to its waypoint
                d = (target[0] - cx, target[1] - cy)
            directions.append(d)
        return directions, tuple(projections)

    def _hypothesis_field(self, env: Environment) -> CostField:
        """Cost fields of hypotheses, kept apart so they never push out the robot's own."""
        inflation = self.params.geometry.inflation_m(env.formation)
        key = (env.goal, inflation, env.discs)
        if key in self._fields:
            return self._fields[key]
        cache = self._hypothesis_fields
        if key not in cache:
            if len(cache) >= 4:
                cache.pop(next(iter(cache)))
            cache[key] = shared.field(self.planner, env.goal, inflation, env.discs)
        return cache[key]

    def _rollout(
        self,
        name: str,
        x: float,
        y: float,
        th: float,
        env: Environment,
        target: tuple[float, float],
        twist: tuple[float, float] = (0.0, 0.0),
        pd: PDState | None = None,
        f_h_map: tuple[float, float] = (0.0, 0.0),
        weights: tuple[float, float] | None = None,
    ) -> Projection:
        """Where ``env`` takes the pair from this pose: by default the robot's own way
        (F_Des,e: no human force) from rest; the paper's projections pass the current
        twist, controller state, the person's force (map frame) and the weights."""
        params = self.params
        aw = params.awareness

        def env_force(px: float, py: float, pth: float):
            c, points = self._body_points(px, py, pth, env.formation)
            _, goal, f_env = self._env_forces(points, c, pth, target, env)
            return f_env, goal

        return project(
            name,
            (x, y, th),
            twist,
            pd or PDState(),
            f_h_map,
            env_force,
            self._c_offset(env.formation),
            weights or (aw.w_e, aw.w_h),
            params.force.f_max_N,
            params.controller,
            params.limits,
            aw.horizon_s,
            aw.projection_dt_s,
            pivot=self._control_offset(env.formation),
        )

    # --- projections --------------------------------------------------------------------

    def _project(
        self,
        pose: tuple[float, float, float],
        twist: tuple[float, float],
        f_h: tuple[float, float],
        weights: tuple[float, float],
        intentions: tuple[ActiveIntention, ...],
        waypoint: tuple[float, float],
        pd: PDState,
        goal: tuple[float, float],
    ) -> tuple[Projection, ...]:
        """Roll out "none" and each active intention's environment over the horizon,
        from the tick's pose, twist, human force (frame C), weights, intentions, waypoint,
        controller state and goal."""
        params = self.params
        x, y, th = pose
        f_h_map = rotate_xy(f_h[0], f_h[1], th)
        if params.mode is Mode.TEACHER:
            f_h_map = (0.0, 0.0)
        options: list[tuple[str, Environment, tuple[float, float]]] = []
        base = apply_intentions((), goal)
        try:
            field_ = self._field_for(base)
            cx, cy = self._body_points(x, y, th, base.formation)[0]
            route = field_.route(cx, cy)
            target = self._waypoint_of(route, field_, cx, cy, self._sight_mask(field_))
            options.append(("none", base, target))
        except PlanningError:
            pass
        for intention in intentions:
            env = apply_intentions((intention,), goal)
            target = intention.subgoal if intention.subgoal is not None else waypoint
            options.append((intention.kind.value, env, target))
        return tuple(
            self._rollout(name, x, y, th, env, target, twist, pd, f_h_map, weights)
            for name, env, target in options
        )
