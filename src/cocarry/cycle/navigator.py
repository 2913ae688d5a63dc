"""The navigator: the environment the intentions make, its cost field, the route and the
waypoint in line of sight, replans and route switches.

Eq 12's intentions change the environment (a virtual obstacle, a sub-goal, the in-line
formation); each new environment is a replan on its own cost field (kept for the next time
the same environment comes back). Along the field the route is followed from wherever the
pair is, renewed at the planner's period, and the waypoint is the furthest point of it in
line of sight (:func:`~cocarry.planning.route.pick_waypoint`).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from cocarry.errors import GoalBlockedError, PlanningError
from cocarry.events import REPLANNED, ROUTE_SWITCHED, Event
from cocarry.model.explicit import ActiveIntention, Environment, apply_intentions
from cocarry.params import CycleParams
from cocarry.planning import shared
from cocarry.planning.formations import arrival_formation, goal_clearance_message
from cocarry.planning.grid import OccupancyGrid
from cocarry.planning.route import Route, pick_waypoint
from cocarry.planning.search import CostField, GridPlanner
from cocarry.types import Formation

_MAX_FIELDS = 16  # the robot's own cost fields kept (one per environment seen)
ON_ROUTE_M = 0.15  # this close to its route, the pair looks ahead from the route itself
LEAD_MARGIN_M = 0.05  # the robot leading in line sees past what is this near its body
_REFUSED_FROM_M = 1.0  # a refused way's narrowest place is looked for from this far ahead
_ACROSS_REACH_M = 2.0  # ... in the middle of its corridor, at most this far off the route
_MAX_HYPOTHESIS_FIELDS = 4


class Navigator:
    """Cost fields, the route and its waypoint for one map and task goal."""

    def __init__(self, grid: OccupancyGrid, goal: tuple[float, float], params: CycleParams):
        self.grid = grid
        self.goal = goal
        self.params = params
        margin = params.geometry.side_by_side_inflation_m  # a refused way: in any formation
        self.planner = GridPlanner(grid, params.planner, disc_margin_m=margin)
        self._fields: dict[tuple[object, ...], CostField] = {}
        self._hypothesis_fields: dict[tuple[object, ...], CostField] = {}
        self._sight: tuple[CostField | None, np.ndarray] = (None, np.zeros(grid.shape, bool))
        self._lead_sight: tuple[CostField | None, np.ndarray] = (None, self._sight[1])
        arrival = arrival_formation(grid, goal, params.geometry)
        if arrival is None:
            raise GoalBlockedError(goal_clearance_message(grid, goal, params.geometry))
        #: the formation the pair arrives in: in line where only that footprint fits there
        self.arrival = arrival
        self.field_for(self.arrival_environment)  # fails early on a bad goal
        self.reset()

    @property
    def arrival_environment(self) -> Environment:
        """The task's environment with no intention, in the formation that arrives."""
        return replace(apply_intentions((), self.goal), formation=self.arrival)

    def reset(self) -> None:
        """Forget the episode's route (the fields stay cached)."""
        self.env: Environment | None = None
        self.env_from: tuple[ActiveIntention, ...] = ()  # the intentions env was made from
        self.env_goal: tuple[float, float] | None = None  # and the goal, if not the task's
        self.env_own = False  # in line by the robot's own switch
        self.cost_field: CostField | None = None
        self.route: Route | None = None
        self.waypoint: tuple[float, float] = (0.0, 0.0)
        self.next_update = -math.inf
        self.replans = 0
        self.route_switches = 0

    # --- cost fields ----------------------------------------------------------------------

    def field_for(self, env: Environment, own: bool = False) -> CostField:
        """The robot's cost field for ``env`` (its goal, its formation's inflation, its
        virtual obstacles); ``own``: in line by the robot's own switch, whose routes keep
        further off (:meth:`~cocarry.params.PlannerParams.keep_off`)."""
        key = self._key(env, own)
        if key not in self._fields:
            if len(self._fields) > _MAX_FIELDS:
                self._fields.clear()
            self._fields[key] = shared.field(self.planner, env.goal, key[1], env.discs, key[3])
        return self._fields[key]

    def hypothesis_field(self, env: Environment) -> CostField:
        """Cost fields of hypotheses, kept apart so they never push out the robot's own."""
        key = self._key(env)
        if key in self._fields:
            return self._fields[key]
        cache = self._hypothesis_fields
        if key not in cache:
            if len(cache) >= _MAX_HYPOTHESIS_FIELDS:
                cache.pop(next(iter(cache)))
            cache[key] = shared.field(self.planner, env.goal, key[1], env.discs, key[3])
        return cache[key]

    def _key(self, env: Environment, own: bool = False) -> tuple[object, ...]:
        own_in_line = own and env.formation is Formation.IN_LINE
        inflation = self.params.geometry.inflation_m(env.formation)
        return (env.goal, inflation, env.discs, self.params.planner.keep_off(own_in_line))

    def sight_of(self, field_: CostField) -> np.ndarray:
        """Cells a line of sight may not cross: the field's blocked cells plus a margin."""
        margin = self.params.planner.sight_margin_m
        return field_.blocked | (self.grid.clearance_m < field_.inflation_m + margin)

    def sight_mask(self, field_: CostField) -> np.ndarray:
        """:meth:`sight_of` the robot's own field, kept while the field stays."""
        if self._sight[0] is not field_:  # the field itself: an id can be reused
            self._sight = (field_, self.sight_of(field_))
        return self._sight[1]

    def lead_sight_mask(self, field_: CostField) -> np.ndarray:
        """Cells a line of sight from the robot leading the pair in line may not cross:
        those within the robot's radius plus :data:`LEAD_MARGIN_M` of an obstacle, and the
        field's virtual obstacles grown as much. The person walks behind, in the robot's
        track, so the way ahead needs the robot's room, not the pair's inflation (in a
        1.0 m door that leaves the robot a 0.34 m band to see through; the inflation's
        band is 0.1 m wide). Kept while the field stays."""
        if self._lead_sight[0] is not field_:
            reach = self.params.geometry.robot_radius_m + LEAD_MARGIN_M
            self._lead_sight = (field_, self.planner.blocked_mask(reach, field_.discs))
        return self._lead_sight[1]

    def waypoint_of(
        self, route: Route, field_: CostField, cx: float, cy: float, sight: np.ndarray
    ) -> tuple[float, float]:
        """The waypoint on ``route`` in line of sight of ``(cx, cy)``.

        Within :data:`ON_ROUTE_M` of the route, the sight is taken from the route's nearest
        point instead. In line through a door, the inflation leaves a free band a few
        centimetres wide; a midpoint just beside it sees no route point inside the door,
        so the waypoint stayed at the door's mouth and its weak pull lost to the jambs'
        (a stall, stress suite). The band is the inflation's, so the real obstacles stay
        at least the inflation less :data:`ON_ROUTE_M` from the line the pair is pulled
        along."""
        px, py = route.point_at(route.progress(cx, cy))
        if math.hypot(px - cx, py - cy) < ON_ROUTE_M:
            cx, cy = float(px), float(py)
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

    def between_the_bodies(
        self, waypoint: tuple[float, float], c: tuple[float, float], lead: tuple[float, float]
    ) -> tuple[float, float]:
        """``waypoint`` moved for the pair in line led by the robot at ``lead``: the robot's
        body rides ``grasp_y_m`` to the right of the bar's line, the person's on it, so the
        waypoint of the bar's midpoint ``c`` moves half that to the left, and the two
        bodies straddle the route's centre line. (In a 1.0 m door the robot rode 3 cm off
        a jamb, and the collision monitor held it there.) The robot's heading follows from
        where it stands: ``lead - c`` is its ``(bar/2 - grasp_x, -grasp_y)``."""
        g = self.params.geometry
        along, aside = 0.5 * g.bar_length_m - g.grasp_x_m, g.grasp_y_m
        heading = math.atan2(lead[1] - c[1], lead[0] - c[0]) + math.atan2(aside, along)
        k = 0.5 * aside
        return waypoint[0] - k * math.sin(heading), waypoint[1] + k * math.cos(heading)

    def narrowest_ahead(
        self, cx: float, cy: float, then_in_line: bool = False
    ) -> tuple[float, float, float] | None:
        """The narrowest place of the route within ``passage_search_m`` ahead of the pair,
        as a disc ``(x, y, r)`` reaching its walls on either side (its middle, at least
        the virtual obstacle's radius: a route that keeps to one side of a corridor would
        leave the other open), of those whose disc, as the planner grows it, leaves the
        pair where it stands free (a disc over the pair closes nothing ahead and traps
        it). Where a way is closed with the least: a corridor's mouth, a door.

        ``then_in_line``: the route ends where the pair turns into line (a switch ahead),
        and the way goes on from there in line to the goal: the search goes on along it
        (the route to the turning place alone may be too short to close anything)."""
        route, grid = self.route, self.grid
        if route is None:
            return None
        ip = self.params.intention
        s0 = route.progress(cx, cy) + _REFUSED_FROM_M
        s1 = s0 + ip.passage_search_m
        step = grid.resolution_m
        ahead = [route.point_at(float(s)) for s in np.arange(s0, min(route.length_m, s1), step)]
        if then_in_line and s1 > route.length_m:
            ahead += self._in_line_beyond(route, s0 - route.length_m, s1 - route.length_m)
        if not ahead:
            return None
        points, half_width = grid.across(np.array(ahead), _ACROSS_REACH_M)
        radius = np.maximum(half_width, ip.virtual_obstacle_radius_m)
        grown = radius + self.planner.disc_margin_m
        clear = np.hypot(points[:, 0] - cx, points[:, 1] - cy) > grown
        if not clear.any():
            return None
        k = int(np.argmin(np.where(clear, radius, np.inf)))
        return float(points[k, 0]), float(points[k, 1]), float(radius[k])

    def _in_line_beyond(self, route: Route, s0: float, s1: float) -> list[np.ndarray]:
        """Points every cell along the in-line route from ``route``'s end to the task's goal,
        from ``s0`` (at least 0) to ``s1`` along it; none without one."""
        assert self.env is not None
        in_line = replace(self.env, formation=Formation.IN_LINE, goal=self.goal)
        x, y = route.points[-1]
        try:
            on = self.field_for(in_line, own=True).route(float(x), float(y))
        except PlanningError:
            return []
        along = np.arange(max(0.0, s0), min(on.length_m, s1), self.grid.resolution_m)
        return [on.point_at(float(s)) for s in along]

    def warm_up(self) -> None:
        """Plan from the goal once, so that the route's compiled look-ups are ready; the
        route from the goal is not one to build on, so its chains are forgotten."""
        field_ = self.field_for(self.arrival_environment)
        gx, gy = float(self.goal[0]), float(self.goal[1])  # of the types the tick has
        route = field_.route(gx, gy)
        self.waypoint_of(route, field_, gx, gy, self.sight_mask(field_))
        route.distance_to(gx, gy)
        field_.memo.forget_chain()

    # --- the episode ----------------------------------------------------------------------

    def follow(
        self,
        intentions: tuple[ActiveIntention, ...],
        t: float,
        c: tuple[float, float],
        events: list[Event],
        goal: tuple[float, float] | None = None,
        lead: tuple[float, float] | None = None,
        own: bool = False,
    ) -> Environment:
        """The environment of ``intentions``, replanned if it changed, and the route and
        waypoint from ``c`` renewed when due (or when anything happened this tick);
        ``goal``: another goal than the task's for now (where the pair will change its
        formation). In line, the waypoint is picked from ``lead`` when given: the robot at
        the front, leading the pair through (the bar's midpoint trails it by half the bar:
        a waypoint ahead of the midpoint can be beside the robot, and pull it nowhere).
        ``own``: in line by the robot's own switch (its routes keep further off,
        :meth:`field_for`). Raises
        :class:`~cocarry.errors.PlanningError` when there is no route."""
        env = self.env
        if (
            env is None
            or goal != self.env_goal
            or not (intentions is self.env_from or intentions == self.env_from)
        ):
            env = apply_intentions(intentions, self.goal if goal is None else goal)
        try:
            self.env_goal = goal
            if not (self.env is env or self.env == env) or own != self.env_own:
                self.cost_field = self.field_for(env, own)
                self.env_own = own
                if self.env is not None:
                    self.replans += 1
                    events.append(REPLANNED)
                self.env = env
                self.next_update = -math.inf
            self.env_from = intentions
            if t >= self.next_update or events:
                led = lead is not None and self.env.formation is Formation.IN_LINE
                self._update_route(t, c, events, lead if led else None)
        except PlanningError as err:
            if env.goal == self.goal:
                raise
            raise type(err)(self._towards_task_goal(c, env)) from None
        return self.env

    def _towards_task_goal(self, c: tuple[float, float], env: Environment) -> str:
        """Why there is no route, said of the task's goal: the point the route was planned
        to for now (a formation switch, a passage's sub-goal) is the robot's, not the
        user's, and is named as what it is."""
        (cx, cy), (gx, gy), (ix, iy) = c, self.goal, env.goal
        need = self.params.geometry.inflation_m(env.formation)
        return (
            f"no collision-free route from ({cx:.2f}, {cy:.2f}) to goal ({gx:.2f}, {gy:.2f}) "
            f"for a pair needing {need:.2f} m of clearance (planned by way of "
            f"({ix:.2f}, {iy:.2f}), where the robot meant to change formation)"
        )

    def _update_route(
        self,
        t: float,
        c: tuple[float, float],
        events: list[Event],
        lead: tuple[float, float] | None,
    ) -> None:
        """The route from the bar's midpoint ``c``, and its waypoint seen from there, or
        from ``lead`` (the robot leading in line: :meth:`lead_sight_mask`)."""
        cx, cy = c
        field_ = self.cost_field
        assert field_ is not None
        new = field_.route(cx, cy)
        old = self.route
        if old is not None and old.goal == new.goal:
            ahead = self.params.planner.route_switch_m
            px, py = new.point_at(min(new.length_m, 2 * ahead))
            if old.distance_to(px, py) > ahead:
                self.route_switches += 1
                events.append(ROUTE_SWITCHED)
        self.route = new
        if lead is None:
            self.waypoint = self.waypoint_of(new, field_, cx, cy, self.sight_mask(field_))
        else:
            sight = self.lead_sight_mask(field_)
            waypoint = self.waypoint_of(new, field_, lead[0], lead[1], sight)
            self.waypoint = self.between_the_bodies(waypoint, c, lead)
        self.next_update = t + self.params.planner.update_period_s
