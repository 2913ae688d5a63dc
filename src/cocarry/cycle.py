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
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from functools import partial

import numpy as np

from cocarry.control.action import command_from_force
from cocarry.control.limits import limit_twist
from cocarry.control.pd import PDState
from cocarry.control.watchdog import input_fault
from cocarry.errors import InvalidInputError, PlanningError
from cocarry.info import CycleInfo
from cocarry.model.awareness import desired_force_xy, human_contribution_xy
from cocarry.model.environment import attraction_xy, environment_force_xy, repulsion_sum_xy
from cocarry.model.explicit import (
    ActiveIntention,
    Environment,
    apply_intentions,
    rising_edges,
    split_expired,
)
from cocarry.model.inference import HYPOTHESES, BeliefTracker, expected_direction
from cocarry.model.intention import (
    cos_angle_xy,
    human_force_at_sensor_xy,
    implicit_intention_xy,
    point_acceleration_xy,
    rotate_xy,
    saturate_xy,
    sensor_to_object_xy,
)
from cocarry.model.projection import LazyProjections, project
from cocarry.model.roles import RoleState, classify_roles, update_roles
from cocarry.params import CycleParams
from cocarry.planning.grid import OccupancyGrid, rasterise
from cocarry.planning.obstacles import ObstacleMap
from cocarry.planning.route import Route, narrow_stretch, pick_waypoint
from cocarry.planning.search import CostField, GridPlanner
from cocarry.types import (
    Command,
    Formation,
    IntentionKind,
    Mode,
    Perception,
    Projection,
    Role,
)

_NOMINAL_DT = 0.01
_MAX_DT = 0.2


@dataclass
class _State:
    t_prev: float | None = None
    v_cmd: float = 0.0
    omega_cmd: float = 0.0
    v_meas: float = 0.0
    omega_meas: float = 0.0
    pd: PDState = field(default_factory=PDState)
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
    settled_since: float | None = None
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
            obstacles = ObstacleMap(obstacles.bounds, obstacles.polygons, reach_m=reach)
        self.obstacles = obstacles
        self.goal = (float(goal[0]), float(goal[1]))
        self.grid = grid or rasterise(obstacles, p.planner.resolution_m)
        self.planner = GridPlanner(self.grid, p.planner)
        self._fields: dict[tuple[object, ...], CostField] = {}
        self._sight_field: CostField | None = None
        self._sight = np.zeros(self.grid.shape, dtype=bool)
        self._hypothesis_fields: dict[tuple[object, ...], CostField] = {}
        self._field_for(apply_intentions((), self.goal))  # fails early on a bad goal
        self.reset()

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
            self._fields[key] = self.planner.plan(env.goal, inflation, env.discs)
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
        s = self._s
        if not s.intentions and not any(p.buttons):
            s.buttons = tuple(p.buttons)  # nothing active, nothing pressed: nothing to do
            return
        kept, expired = split_expired(s.intentions, p.t)
        for gone in expired:
            events.append(f"expired {gone.kind.value}")
        # a narrow passage is done once its sub-goal is reached
        done = tuple(
            i
            for i in kept
            if i.kind is IntentionKind.NARROW_PASSAGE
            and i.subgoal
            and math.hypot(i.subgoal[0] - cx, i.subgoal[1] - cy)
            < 2 * self.params.planner.goal_tolerance_m
        )
        events.extend("completed narrow_passage" for _ in done)
        s.intentions = tuple(i for i in kept if i not in done)
        mapping = self.params.intention.buttons
        for index in rising_edges(s.buttons, p.buttons):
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
        s.buttons = tuple(p.buttons)

    # --- forces -------------------------------------------------------------------------

    def _body_points(
        self, x: float, y: float, th: float, formation: Formation
    ) -> tuple[tuple[float, float], list[tuple[float, float, float]]]:
        """Frame C's origin and the pair's body points (x, y, radius) for a robot pose."""
        g = self.params.geometry
        ox, oy = self._c_offset(formation)
        cx, cy = rotate_xy(ox, oy, th)
        hx, hy = rotate_xy(2 * ox - g.grasp_x_m, 2 * oy - g.grasp_y_m, th)
        return (x + cx, y + cy), [
            (x, y, g.robot_radius_m),
            (x + cx, y + cy, 0.05),
            (x + hx, y + hy, g.human_radius_m),
        ]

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
        """``(repulsion, goal force, F_E^norm)`` in frame C.

        Repulsion comes from the nearest border of each obstacle to any of the pair's
        ``points`` (the robot's base first). The goal pulls the control point towards
        ``target`` (see :meth:`_control_offset`).
        """
        fp = self.params.force
        borders = self.obstacles.border_vectors(points, fp.d_max_m, near=c)
        for dx, dy, radius in env.discs:
            best = math.inf
            vec = (0.0, 0.0)
            for px, py, rad in points:
                rx, ry = dx - px, dy - py
                dist = math.hypot(rx, ry)
                gap = dist - radius - rad
                if gap < best and dist > 0:
                    best, vec = gap, (rx / dist, ry / dist)
            if best < fp.d_max_m:
                length = max(best, 1e-6)
                borders.append((vec[0] * length, vec[1] * length))
        rotated = [rotate_xy(bx, by, -th) for bx, by in borders]
        rep = repulsion_sum_xy(rotated, fp.f_rep_max_N, fp.d_max_m, fp.obstacle_weighting)
        ox, oy = rotate_xy(*self._control_offset(env.formation), th)
        px, py = points[0][0] + ox, points[0][1] + oy
        gx, gy = rotate_xy(target[0] - px, target[1] - py, -th)
        goal = attraction_xy(gx, gy, fp.f_att_max_N, fp.d_goal_m)
        att = goal if env.attraction and self.params.mode is not Mode.SLAVE else (0.0, 0.0)
        return rep, goal, environment_force_xy(rep, att, fp.w_rep, fp.w_att)

    def _human_force(self, p: Perception, dt: float, formation: Formation) -> tuple[float, float]:
        """Eqs 8-10: the human's force in frame C, with the bar's inertia discounted."""
        s = self._s
        g = self.params.geometry
        v, omega = p.robot_twist.v, p.robot_twist.omega
        if s.t_prev is not None and dt > 0:
            dv, domega = (v - s.v_meas) / dt, (omega - s.omega_meas) / dt
        else:
            dv = domega = 0.0
        ox, oy = self._c_offset(formation)
        ax, ay = point_acceleration_xy(v, omega, dv, domega, ox, oy)
        ax, ay = rotate_xy(ax, ay, -p.sensor_yaw)  # into the sensor frame
        hx, hy = human_force_at_sensor_xy(p.wrench.fx, p.wrench.fy, g.bar_mass_kg, ax, ay)
        hx, hy = sensor_to_object_xy(hx, hy, p.sensor_yaw)
        return hx, hy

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
        if p.handle is not None:
            g = params.geometry
            gx, gy = rotate_xy(g.grasp_x_m, g.grasp_y_m, th)
            c = ((x + gx + p.handle[0]) / 2, (y + gy + p.handle[1]) / 2)
        else:
            c = self._body_points(x, y, th, env.formation)[0]
        presses_before = s.button_presses
        self._handle_intentions(p, c[0], c[1], events)
        if s.env is not None and s.intentions == s.env_from:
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

        g = params.geometry
        points = [
            (x, y, g.robot_radius_m),
            (c[0], c[1], 0.05),
            (p.human.x, p.human.y, g.human_radius_m),
        ]
        f_rep, f_goal, f_env = self._env_forces(points, c, th, s.waypoint, env)
        raw = self._human_force(p, dt, env.formation)
        if math.hypot(*raw) > params.safety_force_N:
            # power and force limiting (ISO/TS 15066): a pull this hard is no intention
            return self._stop(
                p,
                dt,
                f"force {math.hypot(*raw):.0f} N above the safety "
                f"limit of {params.safety_force_N:.0f} N",
                events,
            )
        f_h = saturate_xy(raw[0], raw[1], params.force.f_max_N)
        force = math.hypot(*f_h)
        cos_phi = cos_angle_xy(f_h[0], f_h[1], f_goal[0], f_goal[1])

        suggested, immediate = classify_roles(params.mode, env.kinds, force, cos_phi, params.roles)
        s.roles = update_roles(s.roles, suggested, immediate, t, params.roles.min_dwell_s)
        roles = s.roles.current

        aw = params.awareness
        w_e, w_h = weights if weights is not None else (aw.w_e, aw.w_h)
        i_im = implicit_intention_xy(f_h[0], f_h[1], f_goal[0], f_goal[1])
        if roles.human is Role.ADVERSARIAL:
            w_e *= aw.adversarial_w_e_gain  # situation D: the robot favours the task
            i_im = 0.0
        f_human_term = f_h if params.mode is not Mode.TEACHER else (0.0, 0.0)
        f_des = desired_force_xy(
            f_env[0], f_env[1], f_human_term[0], f_human_term[1], i_im, w_e, w_h
        )

        if (
            not s.goal_reached
            and IntentionKind.NARROW_PASSAGE not in env.kinds
            and self._at_goal(t, c, f_des)
        ):
            s.goal_reached = True
            events.append("goal reached")
        if s.goal_reached:
            v, omega = limit_twist(0.0, 0.0, s.v_cmd, s.omega_cmd, dt, params.limits)
            ux = uy = 0.0
            reason = "goal reached"
        else:
            v, omega, s.pd, ux, uy = command_from_force(
                f_des[0],
                f_des[1],
                s.pd,
                s.v_cmd,
                s.omega_cmd,
                dt,
                params.force.f_max_N,
                params.controller,
                params.limits,
                self._control_offset(env.formation),
            )
            reason = ""
            scale = self._monitor(x, y, th, v, omega, points, c, env)
            if scale < 1.0:
                # the collision monitor: slow down, and stop, before contact
                v, omega = limit_twist(
                    scale * v,
                    scale * omega,
                    s.v_cmd,
                    s.omega_cmd,
                    dt,
                    params.limits,
                    coordinated=scale > 0.0,
                )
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
                    s.pd,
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
        info = CycleInfo(
            t=t,
            dt=dt,
            mode=params.mode,
            fault="",
            goal_reached=s.goal_reached,
            formation=env.formation,
            c_origin=c,
            waypoint=s.waypoint,
            f_rep=f_rep,
            f_goal=f_goal,
            f_env=f_env,
            f_h=f_h,
            i_im=i_im,
            cos_phi=cos_phi,
            f_human_contribution=human_contribution_xy(f_h[0], f_h[1], i_im),
            f_des=f_des,
            w_e=w_e,
            w_h=w_h,
            effort=(ux, uy),
            roles=roles,
            suggested_roles=suggested,
            **self._bookkeeping(events),
        )
        return command, info

    def _bookkeeping(self, events: list[str]) -> dict[str, object]:
        """The fields of ``CycleInfo`` that report the cycle's memory rather than this tick."""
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

    def _monitor(
        self,
        x: float,
        y: float,
        th: float,
        v: float,
        omega: float,
        points: list[tuple[float, float, float]],
        c: tuple[float, float],
        env: Environment,
    ) -> float:
        """Speed factor of the collision monitor (Nav2's idea).

        When the robot, the bar or the person is near an obstacle and the command would
        bring it closer, the speed is capped so that braking at the deceleration limit
        still ends ``stop_zone_m`` short of contact (``v ≤ sqrt(2·a·(d - stop))``), and
        the robot is held within ``stop_zone_m``; it looks at least ``slow_zone_m`` ahead.
        Moving away is always allowed. Returns 1 when nothing needs doing.
        """
        sp = self.params
        if sp.slow_zone_m <= 0.0:
            return 1.0
        a = sp.limits.accel_max_mps2
        reach = sp.stop_zone_m + max(sp.slow_zone_m, v * v / (2 * a) + 0.05)
        body = self._with_bar(points, x, y, th, c)
        if self._clear_on_grid(body, reach):
            return 1.0
        near = self._clearance(body, c, reach)
        if near >= reach:
            return 1.0
        tau = 0.1  # how far ahead the command is judged (s), to tell approaching from leaving
        heading = th + omega * tau / 2
        x1, y1 = x + v * tau * math.cos(heading), y + v * tau * math.sin(heading)
        th1 = th + omega * tau
        c1, moved = self._body_points(x1, y1, th1, env.formation)
        later = self._clearance(self._with_bar(moved, x1, y1, th1, c1), c1, reach)
        if later >= near:
            return 1.0
        allowed = math.sqrt(2 * a * max(0.0, near - sp.stop_zone_m))
        speed = max(abs(v), abs(omega) * sp.geometry.bar_length_m, 1e-9)
        return min(1.0, allowed / speed)

    def _with_bar(self, points, x: float, y: float, th: float, c: tuple[float, float]):
        """The body points plus the bar's two ends (the bar is thin: 2 cm)."""
        g = self.params.geometry
        gx, gy = rotate_xy(g.grasp_x_m, g.grasp_y_m, th)
        grasp = (x + gx, y + gy)
        far = (2 * c[0] - grasp[0], 2 * c[1] - grasp[1])
        return [*points, (grasp[0], grasp[1], 0.02), (far[0], far[1], 0.02)]

    def _clear_on_grid(self, points: list[tuple[float, float, float]], within: float) -> bool:
        """True when the clearance grid alone shows every body point more than ``within``
        from any obstacle or wall. The grid's clearance (from a cell's centre to the nearest
        occupied centre, less half a cell) is at most about two cells more than the exact
        distance from any point of the cell, so it is trusted only with that margin: when
        this says clear, the exact look-up would too."""
        grid = self.grid
        res = grid.resolution_m
        margin = 2.0 * res
        clearance = grid.clearance_m
        rows, cols = clearance.shape
        x0, y0 = grid.x0, grid.y0
        for px, py, rad in points:
            col = math.floor((px - x0) / res)
            row = math.floor((py - y0) / res)
            if not (0 <= row < rows and 0 <= col < cols):
                return False  # off the grid: let the exact look-up judge
            if float(clearance[row, col]) - rad - margin < within:
                return False
        return True

    def _clearance(
        self, points: list[tuple[float, float, float]], c: tuple[float, float], within: float
    ) -> float:
        vectors = self.obstacles.border_vectors(points, within, near=c)
        return min((math.hypot(vx, vy) for vx, vy in vectors), default=within)

    def _off_map(self, p: Perception) -> str:
        """A position far outside the map is a bad reading, not a place to go."""
        x0, y0, x1, y1 = self.obstacles.bounds
        margin = 1.0
        points = [(p.robot.x, p.robot.y), (p.human.x, p.human.y)]
        if p.handle is not None:
            points.append(p.handle)
        for x, y in points:
            if not (x0 - margin <= x <= x1 + margin and y0 - margin <= y <= y1 + margin):
                return "pose is outside the map"
        return ""

    def _at_goal(self, t: float, c: tuple[float, float], f_des: tuple[float, float]) -> bool:
        """Within the goal tolerance, or settled in the equilibrium just short of it.

        The paper notes that obstacles near the goal move the pair's equilibrium to some
        distance short of it; resting there (``|F_Des|`` under ``settle_force_N`` for
        ``settle_s``) within ``settle_radius_m`` counts as arriving.
        """
        pp = self.params.planner
        s = self._s
        dist = math.hypot(self.goal[0] - c[0], self.goal[1] - c[1])
        if dist < pp.goal_tolerance_m:
            return True
        if dist < pp.settle_radius_m and math.hypot(*f_des) < pp.settle_force_N:
            if s.settled_since is None:
                s.settled_since = t
            return t - s.settled_since >= pp.settle_s
        s.settled_since = None
        return False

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
        s.pd = PDState()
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
            cache[key] = self.planner.plan(env.goal, inflation, env.discs)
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
