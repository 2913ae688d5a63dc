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
from cocarry.planning.formations import ONLY_WHERE_NEEDED, Leg, plan_over_formations
from cocarry.planning.route import narrow_stretch
from cocarry.types import Formation, IntentionKind, Mode, Perception

Candidate = tuple[ActiveIntention | None, tuple[ActiveIntention, ...], str]
IN_LINE_LENGTH_M = 2.0  # the in-line pair from the robot's front to the person's back, about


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
        lasted = False
        if t >= watch[1]:  # one has run out
            kept, expired = split_expired(self.active, t)
            kept, expired, lasted = self._in_the_narrows(kept, expired, t, cx, cy)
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
        if expired or done or lasted:  # otherwise the same intentions: keep the tuple
            events.extend(event(EventKind.COMPLETED, "narrow_passage") for _ in done)
            self.active = tuple(i for i in kept if i not in done)
            self.switch_at = None  # planned afresh from here: no earlier switch survives

    def _in_the_narrows(
        self,
        kept: tuple[ActiveIntention, ...],
        expired: tuple[ActiveIntention, ...],
        t: float,
        cx: float,
        cy: float,
    ) -> tuple[tuple[ActiveIntention, ...], tuple[ActiveIntention, ...], bool]:
        """A narrow passage that runs out where the bar has no room to turn lasts another
        second, and so on until there is room: running out mid-way would swing the bar
        there (a side way of 8 m took longer than the press's validity). The intentions
        kept and expired, and whether one lasted on."""
        grid = self.navigator.grid
        if float(grid.clearance_m[grid.cell_of(cx, cy)]) >= self.params.geometry.turn_room_m:
            return kept, expired, False
        narrow = IntentionKind.NARROW_PASSAGE
        longer = tuple(replace(i, t_end=t + 1.0) for i in expired if i.kind is narrow)
        gone = tuple(i for i in expired if i.kind is not narrow)
        return (*kept, *longer), gone, bool(longer)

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
            closing = self._closing(candidate, others, cx, cy)
            if closing is not candidate:
                candidate, (x, y, r) = closing, closing.disc
                text = (
                    f"route_not_allowed: virtual obstacle at ({x:.2f}, {y:.2f}), r {r:.2f} m, "
                    "across the narrowest place ahead"
                )
            others, dropped = self._outside(candidate.disc, others)
            if dropped:  # a narrow passage through the refused way goes with it
                text += f" (ending {dropped} through it)"
            way = self._way_left((*others, candidate), cx, cy)
            if isinstance(way, PlanningError):
                candidate, text = None, f"route_not_allowed: {way}"
            elif way is Formation.IN_LINE:
                text += " (the way left is one for the pair in line)"
        if candidate is None:
            if not inferred:
                events.append(event(EventKind.REJECTED, text))
            return False
        if inferred:
            candidate = replace(candidate, inferred=True)
            if belief is not None:
                text += f" (belief {belief:.2f})"
        self.active = (*others, candidate)
        if kind is not IntentionKind.TAKE_CONTROL:
            # a new environment: its route is planned afresh, and a switch the robot had
            # planned on the old one goes (a narrow passage's sub-goal replaces it; the
            # switch was behind the pair once the passage was done, and the robot drove back)
            self.switch_at = None
        events.append(event(EventKind.INFERRED if inferred else EventKind.ACCEPTED, text))
        return True

    def _outside(
        self, disc: tuple[float, float, float], intentions: tuple[ActiveIntention, ...]
    ) -> tuple[tuple[ActiveIntention, ...], str]:
        """``intentions`` without the narrow passages whose sub-goal a refused way's
        ``disc`` covers (as the planner grows it), and what went (``""``: none)."""
        x, y, r = disc
        reach = r + self.navigator.planner.disc_margin_m
        narrow = IntentionKind.NARROW_PASSAGE

        def inside(i: ActiveIntention) -> bool:
            sub = i.subgoal
            return i.kind is narrow and sub is not None and math.dist(sub, (x, y)) <= reach

        kept = tuple(i for i in intentions if not inside(i))
        return kept, ("the narrow passage" if len(kept) < len(intentions) else "")

    def _closing(
        self,
        candidate: ActiveIntention,
        others: tuple[ActiveIntention, ...],
        cx: float,
        cy: float,
    ) -> ActiveIntention:
        """A "route not allowed" that closes the way: the press's own disc (eq 12, the
        paper's, on the route ahead), or, where the route round that disc still passes the
        narrowest place of the route ahead (the disc stood in a hall before the corridor
        the person refuses, and the pair went on into it), one across that place."""
        place = self.navigator.narrowest_ahead(cx, cy)
        if place is None:
            return candidate
        env = apply_intentions((*others, candidate), self.navigator.goal)
        try:
            new = self.navigator.field_for(env).route(cx, cy)
        except PlanningError:
            return candidate  # no way side by side: closed enough (the way left decides)
        px, py, r = place
        if new.distance_to(px, py) > r:
            return candidate
        return replace(candidate, disc=place)

    def _way_left(
        self, intentions: tuple[ActiveIntention, ...], cx: float, cy: float
    ) -> Formation | PlanningError:
        """The formation that still has a way from ``(cx, cy)`` to the goal among
        ``intentions`` (side by side first: the planning switches into line where only
        that is left), or why neither has."""
        env = apply_intentions(intentions, self.navigator.goal)
        try:
            self.navigator.field_for(env).route_from(cx, cy)
            return Formation.SIDE_BY_SIDE
        except PlanningError as err:
            if self.params.planner.formation_policy == "never":
                return err
        try:
            in_line = replace(env, formation=Formation.IN_LINE)
            self.navigator.field_for(in_line, own=True).route_from(cx, cy)
        except PlanningError as err:
            if env.goal == self.navigator.goal:
                return err
            # planned to a passage's sub-goal: said of the task's goal, the sub-goal named
            (gx, gy), (ix, iy) = self.navigator.goal, env.goal
            need = self.params.geometry.in_line_inflation_m
            return type(err)(
                f"no collision-free route from ({cx:.2f}, {cy:.2f}) to goal ({gx:.2f}, "
                f"{gy:.2f}) for a pair needing {need:.2f} m of clearance (by way of the "
                f"narrow passage asked for, its sub-goal ({ix:.2f}, {iy:.2f}))"
            )
        return Formation.IN_LINE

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

    def give_way(
        self,
        t: float,
        cx: float,
        cy: float,
        disc: tuple[float, float, float],
        events: list[Event],
    ) -> bool:
        """The robot's own "route not allowed" (:mod:`cocarry.cycle.negotiation`): a virtual
        obstacle ``disc`` where the person's opposition says the route is refused, lasting
        as a pressed one does; made only when a way to the goal is left (in either
        formation). True when made."""
        kind = IntentionKind.ROUTE_NOT_ALLOWED
        candidate = ActiveIntention(kind, t, t + self.params.intention.validity(kind), disc=disc)
        others, dropped = self._outside(disc, self.active)  # as a press does
        way = self._way_left((*others, candidate), cx, cy)
        if isinstance(way, PlanningError):
            return False
        self.active = (*others, candidate)
        self.switch_at = None  # planned afresh, as after a press
        x, y, r = disc
        text = f"the person refuses this route: virtual obstacle at ({x:.2f}, {y:.2f}), r {r:.2f} m"
        if dropped:
            text += f" (ending {dropped} through it)"
        if way is Formation.IN_LINE:
            text += " (the way left is one for the pair in line)"
        events.append(event(EventKind.GAVE_WAY, text))
        return True

    def go_in_line(
        self, t: float, cx: float, cy: float, events: list[Event], here: bool = False
    ) -> bool:
        """The robot's own intention to carry in line where the side-by-side pair has no
        route (``PlannerParams.formation_policy``): the narrow-passage intention, with its
        sub-goal where the route over both formations
        (:func:`~cocarry.planning.formations.plan_over_formations`) turns back side by side
        (the goal when it stays in line), announced as a formation switch.

        The bar turns where that route says: while its first in-line leg starts ahead, the
        pair first goes there side by side (:attr:`switch_at`, announced as the switch
        ahead), and switches on arriving. ``here``: in line from where the pair is (a
        recovery's other formation). The intention lasts until its sub-goal (a press lasts
        its validity). False when the policy forbids it, the pair is in line already, or
        the route over both formations has no in-line leg."""
        if self.params.planner.formation_policy == "never" or any(
            i.kind is IntentionKind.NARROW_PASSAGE for i in self.active
        ):
            return False
        leg = self._in_line_leg(cx, cy, here)
        if leg is None:
            return False
        (sx, sy), subgoal = leg
        near = 2 * self.params.planner.goal_tolerance_m  # as reached_switch has it
        if self.switch_at is None and not here and math.hypot(sx - cx, sy - cy) >= near:
            self.switch_at = (sx, sy)  # not here: side by side to where the bar turns
            events.append(event(EventKind.SWITCH_AHEAD, f"({sx:.2f}, {sy:.2f})"))
            return True
        self.switch_at = None  # here: there, or from where the pair is
        others = tuple(i for i in self.active if i.kind is not IntentionKind.NARROW_PASSAGE)
        # until its sub-goal: running out mid-way would swing the bar there
        candidate = ActiveIntention(IntentionKind.NARROW_PASSAGE, t, math.inf, subgoal=subgoal)
        self.active = (*others, candidate)
        where = f"({subgoal[0]:.2f}, {subgoal[1]:.2f})"
        events.append(
            event(EventKind.FORMATION_SWITCH, f"in line, narrow_passage: sub-goal {where}")
        )
        return True

    def _in_line_leg(
        self, cx: float, cy: float, here: bool
    ) -> tuple[tuple[float, float], tuple[float, float]] | None:
        """Where the first in-line leg of the route over both formations from ``(cx, cy)``
        starts, and where it ends (the goal, when the route arrives in line); None when
        the route has no in-line leg, or there is none. Side by side now, or in line
        ``here``; the policy's factor on the in-line metres (``when_needed``:
        :data:`~cocarry.planning.formations.ONLY_WHERE_NEEDED`; ``when_shorter``:
        ``1 / shorter_factor``)."""
        pp, nav = self.params.planner, self.navigator
        factor = (
            ONLY_WHERE_NEEDED if pp.formation_policy == "when_needed" else 1 / pp.shorter_factor
        )
        now = Formation.IN_LINE if here else Formation.SIDE_BY_SIDE
        env = apply_intentions(self.active, nav.goal)
        in_line = replace(env, formation=Formation.IN_LINE, goal=nav.goal)
        try:  # (the in-line route: where the goal lies beyond the search's window)
            toward = nav.field_for(in_line, own=True).route(cx, cy).points
            legs = plan_over_formations(
                nav.planner, self.params.geometry, (cx, cy), now, nav.goal, env.discs, factor,
                toward,
            )  # fmt: skip
        except PlanningError:
            return None
        for k, leg in enumerate(legs):
            if leg.formation is Formation.IN_LINE:
                sx, sy = leg.points[0]
                if k == len(legs) - 1:
                    return (float(sx), float(sy)), nav.goal
                return (float(sx), float(sy)), self._back_side_by_side(leg, legs[k + 1 :])
        return None

    def _back_side_by_side(self, leg: Leg, rest: tuple[Leg, ...]) -> tuple[float, float]:
        """Where the pair turns back side by side after the in-line ``leg``: where the route
        over both formations turns back, or further on the side-by-side leg after it,
        until that is at least :data:`IN_LINE_LENGTH_M` along past the leg's last point too
        narrow for the side-by-side pair: all of the pair is past it then. (The first place
        with room to turn lies at the narrow stretch's very edge; turning there, the pair
        jammed with the person still in the narrow part.) The goal when that leg ends
        there."""
        grid, geometry = self.navigator.grid, self.params.geometry
        points = np.vstack([leg.points, rest[0].points])
        cells = grid.clearance_along(points)
        narrow = np.flatnonzero(cells[: len(leg.points)] < geometry.side_by_side_inflation_m)
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(points, axis=0).T))])
        past = along[narrow[-1]] if narrow.size else along[len(leg.points) - 1]
        beyond = max(self.params.intention.subgoal_beyond_m, IN_LINE_LENGTH_M)
        for j in range(len(leg.points) - 1, len(points)):
            if along[j] - past >= beyond and cells[j] >= geometry.turn_room_m:
                return float(points[j, 0]), float(points[j, 1])
        if len(rest) == 1:  # the side-by-side leg ends at the goal
            return self.navigator.goal
        x, y = leg.points[-1]
        return float(x), float(y)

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
        if self.go_in_line(t, cx, cy, events, here=True):
            return "in line"
        return "none (no in-line route, or the policy is never)"

    def shorter_in_line(self, t: float, cx: float, cy: float, events: list[Event]) -> bool:
        """Under the policy ``when_shorter``, once a second side by side: the robot's own
        switch (:meth:`go_in_line`) where the route over both formations, its in-line
        metres counted ``1 / shorter_factor`` times, takes an in-line way. True when it
        switched (or set off for the turning place)."""
        if t < self._next_shorter:  # (never, unless the policy is when_shorter)
            return False
        self._next_shorter = t + 1.0
        if self.navigator.route is None or self.switch_at is not None or self.own_in_line:
            return False
        if any(i.kind is IntentionKind.NARROW_PASSAGE for i in self.active):
            return False
        return self.go_in_line(t, cx, cy, events)

    def reached_switch(self, cx: float, cy: float) -> bool:
        """Whether the pair has come to the place it switches at (then it switches)."""
        place = self.switch_at
        near = 2 * self.params.planner.goal_tolerance_m
        return place is not None and math.hypot(place[0] - cx, place[1] - cy) < near

    def _room_to_turn(self, route, s_end: float) -> float:
        """Where on ``route`` past a narrow stretch ending at ``s_end`` the pair turns back
        side by side: ``subgoal_beyond_m`` past it, or further on, at the first place where
        the bar can swing round (``PairGeometry.turn_room_m``), as the bar must not swing
        into what it has just passed; the route's end when there is none."""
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
        self, t: float, t_end: float, cx: float, cy: float, others: tuple[ActiveIntention, ...]
    ) -> Candidate:
        """Narrow passage, as the person asks for it: in line, with a sub-goal beyond the
        passage found on the in-line route within ``passage_search_m`` ahead."""
        ip, goal = self.params.intention, self.navigator.goal
        in_line = replace(apply_intentions(others, goal), formation=Formation.IN_LINE, goal=goal)
        try:
            route = self.navigator.field_for(in_line).route(cx, cy)
        except PlanningError as err:
            return None, others, f"narrow_passage: {err}"
        stretch = narrow_stretch(
            route,
            self.navigator.grid,
            self.params.geometry.side_by_side_inflation_m,
            route.progress(cx, cy),
            ip.passage_search_m,
        )
        if stretch is None:
            return None, others, f"narrow_passage: no passage within {ip.passage_search_m} m ahead"
        end = self._room_to_turn(route, stretch[1])
        subgoal = route.point_at(min(end, route.length_m))
        candidate = ActiveIntention(IntentionKind.NARROW_PASSAGE, t, t_end, subgoal=subgoal)
        return candidate, others, f"narrow_passage: sub-goal ({subgoal[0]:.2f}, {subgoal[1]:.2f})"
