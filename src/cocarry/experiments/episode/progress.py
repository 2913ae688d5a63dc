"""Whether an episode still gets anywhere: the bounded give-up of a pair that has no
route, or whose bar has stopped moving away from the goal.

A pair is stuck while its bar's midpoint stays within ``stuck_radius_m`` of where it
was (the circle moves on each time the midpoint leaves it) away from the goal (beyond
the planner's settle radius); after ``stuck_give_up_s`` so, the episode ends with
``end_reason: "stuck"``, where and what the robot was doing. After
``no_route_give_up_s`` of safe stops for want of a route it ends with ``"no route"``;
at once, when the robot itself stops for good having tried its recovery behaviours
(:mod:`cocarry.cycle.recovery`).
"""

from __future__ import annotations

import math

from cocarry.params import CycleParams

_COUNTS_AFTER_S = 3.0  # time_stuck_s counts standing still from this long on


class ProgressWatch:
    """One episode's watch: fed each tick, it says when to give up and why."""

    def __init__(self, params: CycleParams, goal: tuple[float, float]) -> None:
        self.params = params
        self.goal = goal
        self.anchor = (math.inf, math.inf)  # where the circle is (first tick: it moves)
        self.since = 0.0
        self.no_route_since: float | None = None
        self.time_stuck_s = 0.0
        self._radius2 = params.stuck_radius_m**2

    def check(self, t: float, dt: float, c: tuple[float, float], fault: str) -> str:
        """``""`` while the episode gets somewhere; else why it ends (``"stuck …"`` or
        ``"no route …"``), for the bar's midpoint ``c`` and the cycle's ``fault``. (Every
        tick: the usual one costs a subtraction or two.)"""
        p = self.params
        if fault.startswith(("stuck at ", "refused at ")):  # the robot tried its recoveries
            return fault
        if fault:
            if not fault.startswith("no route"):
                self.no_route_since = None
            elif self.no_route_since is None:
                self.no_route_since = t
            elif t - self.no_route_since >= p.no_route_give_up_s:
                why = fault.removeprefix("no route: ")
                return f"no route for {p.no_route_give_up_s:g} s: {why}"
        else:
            self.no_route_since = None
        dx, dy = c[0] - self.anchor[0], c[1] - self.anchor[1]
        if dx * dx + dy * dy > self._radius2:  # out of the circle: it moves with the pair
            self.anchor, self.since = c, t
            return ""
        still = t - self.since
        if still < _COUNTS_AFTER_S and still < p.stuck_give_up_s:
            return ""
        if math.dist(c, self.goal) <= p.planner.settle_radius_m:  # resting at the goal
            self.anchor, self.since = c, t
            return ""
        if still >= _COUNTS_AFTER_S:
            self.time_stuck_s += dt
        if still >= p.stuck_give_up_s:
            doing = fault or "driving"
            where = f"({self.anchor[0]:.2f}, {self.anchor[1]:.2f})"
            return f"stuck for {p.stuck_give_up_s:g} s ({doing}) at {where}"
        return ""
