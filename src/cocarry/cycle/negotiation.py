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
route now goes another way: what the person wanted) starts the count afresh. While the
robot backs off out of a stall nothing is taken back: a back-off's waypoint is no route,
and a person who goes along with it has not agreed to the route it leads back to (a rack
hall's aisle, the person pulling back out of it: a back-off between bouts of opposition
took back what they had shown, and the robot gave way 33 s later than it would have).
Their opposition to a back-off still counts. Once the count reaches
``CycleParams.give_way_after_s`` (20 s: longer than any of the paper's map-3 episodes
takes to replan on its own, 10–16 s), the robot takes the opposition for what it is, a
"route not allowed" the person cannot press: a virtual obstacle (eq 12) across the
narrowest place of its route ahead, where a way is closed with the least (a corridor's
mouth, a door), as wide as the way is there. It is announced (``gave way``), lasts as a
pressed one does, and is made only when a way to the goal is left, in either formation.

A pair that goes round in circles, the robot turning a whole turn one way while the
bar's midpoint stays within :data:`_ROUND_M` of one place away from the goal (a pair
held still, working its bar out of a tangle or dragged round as in map 3 turns to and
fro), is a refusal too: the robot's
route pulls one way, the person's force another, and the roles, read tick by tick as the
pair turns, need not say adversarial for long (a rack hall's aisle, the way out behind
the pair). Not in line
through a passage the person asked for, where the pair creeps while they work the bar
through. Where the robot had turned the pair into line itself, that switch is undone
first (a ``recovery`` event, ``round in circles``), and the next round gives way; the
turns were no agreement, so the count stands at half of ``give_way_after_s`` at least (a
stall with the person still against gives way at once, and 10 s more of opposition do).

A route that ends where the pair turns into line (the robot's switch ahead) is searched
on along the in-line way beyond it for the narrowest place: the leg to the turning place
alone may be too short to close anything (the give-way found nothing, and the struggle
went on for another 20 s).

A stall with the person against the route, where the pair is held by walls or obstacles
(a corridor's mouth the person will not enter), is the same refusal, plain: there the
robot gives way at once, before any recovery behaviour
(:meth:`~cocarry.cycle.recovery.Recovery.steer`). In the open the recovery stays patient,
as in map 3, where dragging the pair round brings the replan by itself.
"""

from __future__ import annotations

import math

from cocarry.cycle.intentions import ExplicitIntentions
from cocarry.cycle.navigator import Navigator
from cocarry.events import Event, EventKind, event
from cocarry.model.roles import RolePair
from cocarry.params import CycleParams
from cocarry.types import IntentionKind, Mode

_LEAK = 0.5  # a tick the person is not opposed takes back this share of its time
_STALLED_SHARE = 0.5  # a stall with the count this share of give_way_after_s gives way
_ROUND_M = 1.0  # the robot turning a whole turn with the midpoint this near one place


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
        # where the midpoint was when the watch began, the robot's turn since, its heading
        self._round: tuple[float, float, float, float] = (math.inf, math.inf, 0.0, math.nan)

    def update(
        self,
        dt: float,
        c: tuple[float, float],
        roles: int,
        t: float,
        events: list[Event],
        heading: float = math.nan,
        backing_off: bool = False,
    ) -> bool:
        """Count this tick's opposition (``roles``: the last tick's
        :class:`~cocarry.model.roles.RolePair` number; ``backing_off``: the robot backs
        off, nothing is taken back, see the module) and give way once it has lasted, or
        once the robot (``heading``, rad; NaN: not known) has gone round in circles; True
        when the robot gave way."""
        if self._after <= 0.0:
            return False
        if self._round_in_circles(c, heading):
            if self.intentions.own_in_line:  # its own switch to in line led round: undone
                done = self.intentions.other_formation(t, c[0], c[1], events)
                events.append(event(EventKind.RECOVERY, f"round in circles: {done}"))
                # the turns were no agreement: half a refusal is counted already
                self.opposed_s = max(self.opposed_s, _STALLED_SHARE * self._after)
                return True
            return self.give_way(c, t, events)
        switches = self.navigator.route_switches
        if switches != self._switches:  # the route went another way: what they wanted?
            self._switches, self.opposed_s = switches, 0.0
        if roles == RolePair.OPPOSED:
            self.opposed_s += dt
        elif self.opposed_s > 0.0:
            if not backing_off:
                self.opposed_s = max(0.0, self.opposed_s - _LEAK * dt)
            return False
        if self.opposed_s < self._after - 1e-9:  # (a sum of ticks: 2000 of 0.01 s is 20 s)
            return False
        return self.give_way(c, t, events)

    def _round_in_circles(self, c: tuple[float, float], heading: float) -> bool:
        """Whether the robot has turned a whole turn one way since the midpoint was last
        :data:`_ROUND_M` from where the watch began, away from the goal (see the module);
        the watch then starts afresh."""
        x, y, turned, last = self._round
        far = (c[0] - x) ** 2 + (c[1] - y) ** 2 > _ROUND_M * _ROUND_M
        if far or self.passing() or not (math.isfinite(last) and math.isfinite(heading)):
            self._round = (c[0], c[1], 0.0, heading)
            return False
        turned += (heading - last + math.pi) % (2 * math.pi) - math.pi
        if abs(turned) < 2 * math.pi:
            self._round = (x, y, turned, heading)
            return False
        self._round = (c[0], c[1], 0.0, heading)
        return math.dist(c, self.navigator.goal) > self.params.planner.settle_radius_m

    def passing(self) -> bool:
        """Whether the pair is in line through a passage the person asked for."""
        mine = self.intentions
        narrow = any(i.kind is IntentionKind.NARROW_PASSAGE for i in mine.active)
        return narrow and not mine.own_in_line

    def long_opposed(self) -> bool:
        """Whether the count has reached half of ``give_way_after_s``: a stall in the
        open with a person this long against the route is their refusal (a formation
        switch or a back-off there only puts off the way round), and the robot gives way
        at the stall (:meth:`~cocarry.cycle.recovery.Recovery.steer`)."""
        return self._after > 0.0 and self.opposed_s >= _STALLED_SHARE * self._after - 1e-9

    def give_way(self, c: tuple[float, float], t: float, events: list[Event]) -> bool:
        """Give way now (the count starts afresh): the robot's own "route not allowed"
        across the narrowest place ahead, where a way is left. True when it gave way."""
        self.opposed_s = 0.0
        then_in_line = self.intentions.switch_at is not None  # the route ends where it turns
        where = self.navigator.narrowest_ahead(c[0], c[1], then_in_line)
        if where is None or not self.intentions.give_way(t, c[0], c[1], where, events):
            return False
        self.given += 1
        return True
