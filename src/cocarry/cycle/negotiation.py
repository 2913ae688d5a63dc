"""The robot gives way: a person who keeps steering against the route refuses it.

In the paper's map 3 the person, who alone has read the sign, drags the pair away from
the robot's route until the robot replans round the other way (Fig. 5's extra force). In
a room that replan comes by itself: dragged far enough, the other way becomes the
shorter. In a building it may never come: the only other way is one the robot's
side-by-side plan does not take (a side corridor only the pair in line fits), or it lies
behind the pair, and the person fights the robot until its recovery gives up.

So the robot keeps count of the person's opposition: every tick the roles read them
adversarial (:attr:`~cocarry.model.roles.RolePair.OPPOSED`, the paper's situation D)
adds its time, every other tick takes back half of its time, and a route switch (the
route now goes another way: what the person wanted) starts the count afresh. Once the count reaches
``CycleParams.give_way_after_s`` (20 s: longer than any of the paper's map-3 episodes
takes to replan on its own, 10–16 s), the robot takes the opposition for what it is, a
"route not allowed" the person cannot press: a virtual obstacle (eq 12) across the
narrowest place of its route ahead, where a way is closed with the least (a corridor's
mouth, a door), as wide as the way is there. It is announced (``gave way``), lasts as a
pressed one does, and is made only when a way to the goal is left, in either formation.

A stall with the person against the route, where the pair is held by walls or obstacles
(a corridor's mouth the person will not enter), is the same refusal, plain: there the
robot gives way at once, before any recovery behaviour
(:meth:`~cocarry.cycle.recovery.Recovery.steer`). In the open the recovery stays patient,
as in map 3, where dragging the pair round brings the replan by itself.
"""

from __future__ import annotations

from cocarry.cycle.intentions import ExplicitIntentions
from cocarry.cycle.navigator import Navigator
from cocarry.events import Event
from cocarry.model.roles import RolePair
from cocarry.params import CycleParams
from cocarry.types import Mode

_LEAK = 0.5  # a tick the person is not opposed takes back this share of its time


class Negotiation:
    """One episode's count of the person's opposition, and the robot giving way."""

    def __init__(
        self, params: CycleParams, navigator: Navigator, intentions: ExplicitIntentions
    ) -> None:
        self.params = params
        self.navigator = navigator
        self.intentions = intentions
        self._after = params.give_way_after_s if params.mode is Mode.PIA else 0.0
        self.reset()

    def reset(self) -> None:
        """No opposition counted, no way given."""
        self.opposed_s = 0.0
        self.given = 0  # times the robot gave way this episode
        self._switches = 0  # the navigator's route switches, when last counted

    def update(
        self, dt: float, c: tuple[float, float], roles: int, t: float, events: list[Event]
    ) -> bool:
        """Count this tick's opposition (``roles``: the last tick's
        :class:`~cocarry.model.roles.RolePair` number) and give way once it has lasted;
        True when the robot gave way."""
        if self._after <= 0.0:
            return False
        switches = self.navigator.route_switches
        if switches != self._switches:  # the route went another way: what they wanted?
            self._switches, self.opposed_s = switches, 0.0
        if roles == RolePair.OPPOSED:
            self.opposed_s += dt
        elif self.opposed_s > 0.0:
            self.opposed_s = max(0.0, self.opposed_s - _LEAK * dt)
            return False
        if self.opposed_s < self._after - 1e-9:  # (a sum of ticks: 2000 of 0.01 s is 20 s)
            return False
        return self.give_way(c, t, events)

    def give_way(self, c: tuple[float, float], t: float, events: list[Event]) -> bool:
        """Give way now (the count starts afresh): the robot's own "route not allowed"
        across the narrowest place ahead, where a way is left. True when it gave way."""
        self.opposed_s = 0.0
        where = self.navigator.narrowest_ahead(c[0], c[1])
        if where is None or not self.intentions.give_way(t, c[0], c[1], where, events):
            return False
        self.given += 1
        return True
