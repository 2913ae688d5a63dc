"""The explicit intentions of eq 12: button presses turned into time-limited changes of
the environment, their validity and their expiry.

A press of "take control" makes the human master for its validity; "narrow passage" puts
the pair in line with a sub-goal beyond the passage ahead (done once the sub-goal is
reached); "route not allowed" drops a virtual obstacle on the route ahead, accepted only
when a way to the goal remains. Rejections say why. The same presses can come from the
inference of unpressed intentions, marked ``inferred``.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from cocarry.cycle.navigator import Navigator
from cocarry.errors import PlanningError
from cocarry.events import Event, EventKind, event
from cocarry.model.explicit import (
    ActiveIntention,
    apply_intentions,
    rising_edges,
    split_expired,
)
from cocarry.params import CycleParams
from cocarry.planning.route import narrow_stretch
from cocarry.types import Formation, IntentionKind, Mode, Perception

Candidate = tuple[ActiveIntention | None, tuple[ActiveIntention, ...], str]
_HERE = (math.nan, math.nan)  # _turning_place: the bar turns where the pair is


class ExplicitIntentions:
    """The active intentions and the handle's buttons."""

    def __init__(self, params: CycleParams, navigator: Navigator) -> None:
        self.params = params
        self.navigator = navigator
        self.reset()

    def reset(self) -> None:
        """No intention active, no button down, none pressed yet."""
        self.active: tuple[ActiveIntention, ...] = ()
        self.buttons: tuple[bool, ...] = ()
        self.presses = 0
        self._pressed_at: dict[int, float] = {}
        self.switch_at: tuple[float, float] | None = None  # a formation switch on its way
        shorter = self.params.planner.formation_policy == "when_shorter"
        self._next_shorter = -math.inf if shorter else math.inf  # when to compare the ways
        self._own: tuple[object, bool] = (None, False)  # own_in_line, per tuple of intentions
        # the tuple of intentions watched, its earliest end and its sub-goals
        self._watch: tuple[object, float, tuple] = (None, math.inf, ())

    def handle(self, p: Perception, cx: float, cy: float, events: list[Event]) -> None:
        """Expiry, completed passages and presses this tick (``(cx, cy)``: frame C)."""
        if not (self.active or any(p.buttons)):  # nothing active, nothing pressed
            self.buttons = tuple(p.buttons)
            return
        self._expire(p.t, cx, cy, events)
        buttons = tuple(p.buttons)
        if buttons == self.buttons:
            return  # no button went down
        ip = self.params.intention
        for index in rising_edges(self.buttons, buttons):
            if p.t - self._pressed_at.get(index, -math.inf) < ip.debounce_s:
                continue  # a contact bouncing, not a new press
            self._pressed_at[index] = p.t
            self.presses += 1
            kind = ip.buttons[index] if index < len(ip.buttons) else None
            if kind is None:
                events.append(event(EventKind.BUTTON_UNASSIGNED, index + 1))
            elif self.params.mode is not Mode.PIA:
                mode = self.params.mode.value
                events.append(event(EventKind.BUTTON_IGNORED, index + 1, kind.value, mode))
            else:
                self.press(kind, p.t, cx, cy, events)
        self.buttons = buttons

    def _expire(self, t: float, cx: float, cy: float, events: list[Event]) -> None:
        watch = self._watch
        if watch[0] is not self.active:  # the earliest end and the sub-goals, per tuple
            subgoals = tuple(  # (one at the goal is never done: the pair arrives in line)
                i.subgoal
                for i in self.active
                if i.kind is IntentionKind.NARROW_PASSAGE and i.subgoal and not self._at_goal(i)
            )
            ends = [i.t_end for i in self.active]
            watch = self._watch = (self.active, min(ends, default=math.inf), subgoals)
        if t >= watch[1]:  # one has run out
            kept, expired = split_expired(self.active, t)
        else:
            kept, expired = self.active, ()
        for gone in expired:
            events.append(event(EventKind.EXPIRED, gone.kind.value))
        # a narrow passage is done once its sub-goal is reached
        near = 2 * self.params.planner.goal_tolerance_m
        done: tuple[ActiveIntention, ...] = ()
        if watch[2] and any(math.hypot(x - cx, y - cy) < near for x, y in watch[2]):
            done = tuple(
                i
                for i in kept
                if i.kind is IntentionKind.NARROW_PASSAGE
                and i.subgoal
                and not self._at_goal(i)
                and math.hypot(i.subgoal[0] - cx, i.subgoal[1] - cy) < near
            )
        if expired or done:  # otherwise the same intentions: keep the tuple
            events.extend(event(EventKind.COMPLETED, "narrow_passage") for _ in done)
            self.active = tuple(i for i in kept if i not in done)

    def _at_goal(self, intention: ActiveIntention) -> bool:
        """Whether a narrow passage's sub-goal is the task's goal (then it is never done:
        the pair arrives in line, as :class:`~cocarry.cycle.tick.Explicit` has it)."""
        goal, tolerance = self.navigator.goal, self.params.planner.goal_tolerance_m
        return math.dist(intention.subgoal, goal) < tolerance

    def press(
        self,
        kind: IntentionKind,
        t: float,
        cx: float,
        cy: float,
        events: list[Event],
        inferred: bool = False,
        belief: float | None = None,
    ) -> bool:
        """Accept (or reject, saying why) an explicit intention; True when accepted.

        ``inferred``: the robot adopts it from the person's force (with that ``belief``),
        not from a button; the intention is the same, marked ``inferred``, and a rejection
        is not reported.
        """
        candidate, others, text = self.candidate(kind, t, cx, cy)
        if candidate is not None and kind is IntentionKind.ROUTE_NOT_ALLOWED:
            env = apply_intentions((*others, candidate), self.navigator.goal)
            try:  # the pair must still have a way to the goal
                self.navigator.field_for(env).route_from(cx, cy)
            except PlanningError as err:
                candidate, text = None, f"route_not_allowed: {err}"
        if candidate is None:
            if not inferred:
                events.append(event(EventKind.REJECTED, text))
            return False
        if inferred:
            candidate = replace(candidate, inferred=True)
            if belief is not None:
                text += f" (belief {belief:.2f})"
        self.active = (*others, candidate)
        events.append(event(EventKind.INFERRED if inferred else EventKind.ACCEPTED, text))
        return True

    def candidate(self, kind: IntentionKind, t: float, cx: float, cy: float) -> Candidate:
        """The intention a press of ``kind`` would make now, the intentions it would join,
        and what happened (the acceptance text, or why it cannot be made)."""
        ip = self.params.intention
        t_end = t + ip.validity(kind)
        others = tuple(
            i for i in self.active if i.kind is not kind or kind is IntentionKind.ROUTE_NOT_ALLOWED
        )
        if kind is IntentionKind.TAKE_CONTROL:
            return ActiveIntention(kind, t, t_end), others, "take_control"
        if kind is IntentionKind.NARROW_PASSAGE:
            return self._passage(t, t_end, cx, cy, others)
        # route not allowed: a virtual obstacle on the current route ahead of the pair
        route = self.navigator.route
        if route is None:
            return None, others, "route_not_allowed: no route yet"
        s_ahead = route.progress(cx, cy) + ip.virtual_obstacle_ahead_m
        if s_ahead + ip.virtual_obstacle_radius_m >= route.length_m:
            return None, others, "route_not_allowed: the goal is closer than the blocked point"
        vx, vy = route.point_at(s_ahead)
        candidate = ActiveIntention(kind, t, t_end, disc=(vx, vy, ip.virtual_obstacle_radius_m))
        return candidate, others, f"route_not_allowed: virtual obstacle at ({vx:.2f}, {vy:.2f})"

    def go_in_line(self, t: float, cx: float, cy: float, events: list[Event]) -> bool:
        """The robot's own intention to carry in line where the side-by-side pair has no
        route (``PlannerParams.formation_policy``): the narrow-passage intention, with its
        sub-goal beyond the whole narrow stretch ahead (the goal when it is all narrow),
        announced as a formation switch.

        The bar turns where it can: while the place where the bar's far end and the
        person can swing round (:meth:`_turning_place`) lies ahead on the in-line route,
        the pair first goes there side by side (:attr:`switch_at`, announced as the
        switch ahead), and switches on arriving. The intention lasts until its sub-goal (a
        press lasts its validity). False when the policy forbids it, the
        pair is in line already, or no in-line route exists either."""
        if self.params.planner.formation_policy == "never" or any(
            i.kind is IntentionKind.NARROW_PASSAGE for i in self.active
        ):
            return False
        if self.switch_at is None:  # not on the way to a turning place yet: find one
            place = self._turning_place(cx, cy)
            if place is not None and place is not _HERE:
                self.switch_at = place
                where = f"({place[0]:.2f}, {place[1]:.2f})"
                events.append(event(EventKind.SWITCH_AHEAD, where))
                return True
        self.switch_at = None  # here: there, or no side-by-side way there either
        t_end = math.inf  # until its sub-goal: running out mid-way would swing the bar there
        others = tuple(i for i in self.active if i.kind is not IntentionKind.NARROW_PASSAGE)
        candidate, _, text = self._passage(t, t_end, cx, cy, others, math.inf)
        if candidate is None:
            return False
        self.active = (*others, candidate)
        events.append(event(EventKind.FORMATION_SWITCH, "in line, " + text))
        return True

    @property
    def own_in_line(self) -> bool:
        """Whether the pair is in line by the robot's own switch (it lasts until its
        sub-goal; a press, its validity). Every tick: looked at once per tuple of
        intentions."""
        active, own = self._own
        if active is not self.active:
            narrow = IntentionKind.NARROW_PASSAGE
            own = any(i.kind is narrow and i.t_end == math.inf for i in self.active)
            self._own = (self.active, own)
        return own

    def other_formation(self, t: float, cx: float, cy: float, events: list[Event]) -> str:
        """A recovery's try of the other formation (:mod:`cocarry.cycle.recovery`): side
        by side again when in line (where side by side has no route, the next tick's
        planning turns the pair into line afresh, from here); else in line, as the robot's
        own switch. What it did."""
        if any(i.kind is IntentionKind.NARROW_PASSAGE for i in self.active):
            narrow = IntentionKind.NARROW_PASSAGE
            self.active = tuple(i for i in self.active if i.kind is not narrow)
            self.switch_at = None
            return "side by side"
        self.switch_at = None
        if self.go_in_line(t, cx, cy, events):
            return "in line"
        return "none (no in-line route, or the policy is never)"

    def shorter_in_line(self, t: float, cx: float, cy: float, events: list[Event]) -> bool:
        """Under the policy ``when_shorter``, the robot's own switch (:meth:`go_in_line`)
        where the in-line way from ``(cx, cy)`` plus ``switch_cost_m`` is shorter than
        ``shorter_factor`` times the rest of the side-by-side route; compared once a second,
        side by side. True when it switched (or set off for the turning place)."""
        if t < self._next_shorter:  # (never, unless the policy is when_shorter)
            return False
        pp, nav = self.params.planner, self.navigator
        self._next_shorter = t + 1.0
        side = nav.route
        if side is None or self.switch_at is not None or self.own_in_line:
            return False
        if any(i.kind is IntentionKind.NARROW_PASSAGE for i in self.active):
            return False
        env = replace(apply_intentions(self.active, nav.goal), formation=Formation.IN_LINE)
        try:
            in_line = nav.field_for(env, own=True).route(cx, cy)
        except PlanningError:
            return False
        rest = side.length_m - side.progress(cx, cy)
        if in_line.length_m + pp.switch_cost_m >= pp.shorter_factor * rest:
            return False
        return self.go_in_line(t, cx, cy, events)

    def reached_switch(self, cx: float, cy: float) -> bool:
        """Whether the pair has come to the place it switches at (then it switches)."""
        place = self.switch_at
        near = 2 * self.params.planner.goal_tolerance_m
        return place is not None and math.hypot(place[0] - cx, place[1] - cy) < near

    def _turning_place(self, cx: float, cy: float) -> tuple[float, float] | None:
        """The last point before the narrow stretch on the in-line route where the bar can
        turn: the grid's clearance there is at least
        :attr:`~cocarry.params.PairGeometry.turn_room_m` (the far end and the person swing
        round within that); short of such a place, the roomiest one before the
        stretch. :data:`_HERE` when that is here (as :meth:`reached_switch` has it), or
        when the way is narrow from here on (the pair is in a narrow place already)."""
        g, nav = self.params.geometry, self.navigator
        in_line = replace(
            apply_intentions(self.active, nav.goal), formation=Formation.IN_LINE, goal=nav.goal
        )
        try:
            route = nav.field_for(in_line, own=True).route(cx, cy)
        except PlanningError:
            return None
        here = route.progress(cx, cy)
        stretch = narrow_stretch(route, nav.grid, g.side_by_side_inflation_m, here, math.inf)
        if stretch is None or stretch[0] <= here:  # narrow from here on: turn where it is
            return _HERE
        grid = nav.grid
        need = g.turn_room_m
        near = 2 * self.params.planner.goal_tolerance_m  # as reached_switch has it
        best, room = (here, cx, cy), -math.inf
        for s in np.arange(stretch[0], here, -grid.resolution_m):  # back towards here
            x, y = route.point_at(float(s))
            clearance = float(grid.clearance_m[grid.cell_of(x, y)])
            if clearance >= need:
                best = (float(s), x, y)
                break
            if clearance > room:
                best, room = (float(s), x, y), clearance
        return _HERE if best[0] - here < near else (best[1], best[2])

    def _room_to_turn(self, route, s_end: float) -> float:
        """Where on ``route`` past a narrow stretch ending at ``s_end`` the pair turns back
        side by side: ``subgoal_beyond_m`` past it, or further on, at the first place where
        the bar can swing round (:meth:`_turning_place`'s clearance), as the bar must not
        swing into what it has just passed; the route's end when there is none."""
        grid = self.navigator.grid
        need = self.params.geometry.turn_room_m
        s = s_end + self.params.intention.subgoal_beyond_m
        while s < route.length_m:
            x, y = route.point_at(s)
            if float(grid.clearance_m[grid.cell_of(x, y)]) >= need:
                return s
            s += grid.resolution_m
        return route.length_m

    def _passage(
        self,
        t: float,
        t_end: float,
        cx: float,
        cy: float,
        others: tuple[ActiveIntention, ...],
        within_m: float | None = None,
    ) -> Candidate:
        """Narrow passage: in line, with a sub-goal beyond the passage on the in-line route
        (found within ``within_m`` ahead, the parameters' search distance by default)."""
        ip, goal = self.params.intention, self.navigator.goal
        in_line = replace(apply_intentions(others, goal), formation=Formation.IN_LINE, goal=goal)
        try:  # the robot's own switch (no search limit): its routes keep further off
            route = self.navigator.field_for(in_line, own=within_m is not None).route(cx, cy)
        except PlanningError as err:
            return None, others, f"narrow_passage: {err}"
        within = ip.passage_search_m if within_m is None else within_m
        stretch = narrow_stretch(
            route,
            self.navigator.grid,
            self.params.geometry.side_by_side_inflation_m,
            route.progress(cx, cy),
            within,
        )
        if stretch is None and within_m is None:
            return None, others, f"narrow_passage: no passage within {ip.passage_search_m} m ahead"
        # beyond the stretch (with no stretch found on a route the side-by-side pair cannot
        # take, the whole way: the goal)
        end = route.length_m if stretch is None else self._room_to_turn(route, stretch[1])
        subgoal = route.point_at(min(end, route.length_m))
        candidate = ActiveIntention(IntentionKind.NARROW_PASSAGE, t, t_end, subgoal=subgoal)
        return candidate, others, f"narrow_passage: sub-goal ({subgoal[0]:.2f}, {subgoal[1]:.2f})"
