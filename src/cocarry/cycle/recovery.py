"""The robot's way out of a stall: recovery behaviours in the spirit of Nav2's, in the PIA
cycle's own terms.

A pair is stalled while its bar's midpoint stays within :data:`_STALL_RADIUS_M` of one
place for ``CycleParams.recovery_after_s``, away from the goal, with the cycle running
(not in a safe stop), in any mode but ``slave`` (a slave goes where it is led), and not in
line through a narrow passage (there the pair creeps while the person works the bar
through: in ``paper5`` backing off from the gap undid passages that took a while; held
there :data:`_HELD_IN_PASSAGE_S` without moving, the bar jammed at a side way's mouth,
the robot works the bar out once, by moves that take the pair :data:`_THROUGH_M` further
along its route, as below). The robot tries, in turn, each announced as a ``recovery``
event:

1. **back off**: the waypoint moves, for a few seconds, to the roomiest place within
   :data:`_BACK_OFF_M` of the bar's midpoint on the side away from what it is stuck
   against (the clearance's rise at the body nearest an obstacle: the base, the bar's
   midpoint or its far end; a place past the obstacle may be roomier, but the way there
   is what the pair is stuck on). The tick runs as ever — virtual forces, the person's
   force, the collision monitor and the limits — only its attraction points elsewhere:
   out of the corner the forces held the pair in, and with room for the bar to turn. When
   the roles read the person collaborative as it begins, the robot leads it alone: eq 14
   takes no term of the person's force (``w_h = 0``), since a person still pushing the
   way that got stuck held the pair in the corner (the stress suite). A back-off that has
   not moved the midpoint :data:`_PROBE_M` in :data:`_PROBE_S` ends early. Then it
   replans the route from where the pair has got to. A pair pressed against obstacles
   (a body within :data:`_OPEN_M`) is tangled, and a turn on the way to a roomier place
   sweeps the bar into what holds it: it first works the bar out, by moves of the whole
   pair that the collision monitor lets be made (:mod:`cocarry.cycle.maneuver`: straight
   back or ahead, turns where they fit, until it is on its route facing along it or has
   room to turn), with the repulsion and the person's term left out of the tick while
   it does (the moves are what keeps it clear); where no such moves are found, as
   above;
2. **other formation**: in line if side by side (where an in-line route exists), side by
   side if in line (where side by side has no route, the cycle's planning turns the pair
   into line afresh, from where it is);
3. **back off further**: again, twice as far.

Each behaviour follows the last as soon as that one has shown it did not get the pair out
of the stall's circle (:data:`_SHOWS_S` after a back-off, :data:`_SWITCH_SHOWS_S` after a
switch). After ``CycleParams.recovery_give_up_s`` of the stall, or after the last
behaviour, the robot gives up: it stops, saying where and what it tried
(``"stuck at (x, y): tried …"``), and an episode ends as ``stuck``; with the person
against the route it gives way instead where a way is left, and where none is it says so
(``"refused at …"``, an episode's ``end_reason`` ``refused``). A person pushing against
the robot in the open (:meth:`Recovery.negotiating`) is a disagreement, not a deadlock:
then each behaviour waits :data:`_PATIENT` times as long, each is a stall of its own, and
there is no give-up bound but the episode's (with every behaviour tried, a long
opposition gives way as soon as a stall is due). Once the pair gets going again
(it leaves the stall's circle and keeps moving for :data:`_GOING_AGAIN_S`), the next
stall starts from the first behaviour.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import replace

import numpy as np

from cocarry.control.action import Zones
from cocarry.cycle.build import PairBuild
from cocarry.cycle.intentions import ExplicitIntentions
from cocarry.cycle.maneuver import Maneuver, MonitorRule, held_as, said_of, way_out
from cocarry.cycle.navigator import Navigator
from cocarry.cycle.negotiation import Negotiation
from cocarry.events import Event, EventKind, event
from cocarry.model.explicit import Environment
from cocarry.model.pair import PairAt, points_at
from cocarry.model.roles import RolePair
from cocarry.params import CycleParams
from cocarry.planning.grid import OccupancyGrid
from cocarry.types import Mode, Pose2D

XY = tuple[float, float]

_STALL_RADIUS_M = 0.3  # a pair whose midpoint stays this near one place is stalled
_STALL_R2 = _STALL_RADIUS_M * _STALL_RADIUS_M
_BACK_OFF_M = 1.0  # how far the first back-off looks for room (the second: twice)
_BACK_OFF_S = 3.0  # how long a back-off lasts at most
_GOING_AGAIN_S = 10.0  # moving this long after a recovery: the next stall starts afresh
_SHOWS_S = 1.0  # a back-off ended this long ago has shown whether it got the pair out
_SWITCH_SHOWS_S = 2.0  # so has a formation switch (the person walks to the new slot)
_PROBE_S, _PROBE_M = 1.0, 0.05  # a back-off that has not moved the bar this far this soon ends
_OPEN_M = 0.3  # every body this far from obstacles: the pair is in the open
_PATIENT = 1.5  # a person pushing against the robot: each behaviour this many times later
_MOVE_S = 2.0  # working the bar out: each move's share of the back-off's time
_HELD_IN_PASSAGE_S = 7.0  # held this long in a passage, the bar is worked out once ...
_THROUGH_M = 0.6  # ... until it is this much further along its route
BEHAVIOURS = ("back off", "other formation", "back off further")


class Recovery:
    """One episode's stall watch and recovery behaviours (see the module)."""

    def __init__(
        self,
        params: CycleParams,
        grid: OccupancyGrid,
        navigator: Navigator,
        intentions: ExplicitIntentions,
        pair: tuple[object, PairBuild] | None = None,
    ) -> None:
        """``pair``: the obstacles and the pair's build, for working the bar out of a
        tangle by moves the collision monitor lets be made (without: no such moves)."""
        self.params = params
        self.pair = pair
        self.grid = grid
        self.navigator = navigator
        self.intentions = intentions
        self.goal = navigator.goal
        self.negotiation = Negotiation(params, navigator, intentions)
        # stalled this long: a behaviour (a slave goes where it is led: never)
        self._after = 0.0 if params.mode is Mode.SLAVE else params.recovery_after_s
        self.reset()

    def reset(self) -> None:
        """No stall seen, no behaviour tried."""
        self.anchor: XY = (math.inf, math.inf)
        self.since = 0.0
        self.due: float | None = None  # the next behaviour's time, if not since + after
        self._shown = False  # due is when the last behaviour has shown what it did
        self.patient = False  # the behaviour on began with the person pushing against
        self.tried = 0  # behaviours tried since the pair last got going
        self.count = 0  # recoveries this episode
        self.waypoint: XY | None = None  # a back-off's, while it lasts
        self.maneuver: Maneuver | None = None  # a back-off's moves, when it works the bar out
        self._moving: tuple[Environment | None, Environment | None] = (None, None)
        self._pose: tuple[float, float, float] = (math.nan, math.nan, math.nan)
        self._human: Pose2D | None = None  # the person, as sensed (this tick)
        self.until = -math.inf
        # a back-off's start: when, the bar's midpoint, the robot's pose
        self._begun: tuple[float, XY, tuple[float, float, float]] = (
            -math.inf,
            (math.inf, math.inf),
            (math.nan, math.nan, math.nan),
        )
        self.going_since: float | None = None
        self.gave_up = False
        self.refused = False  # given up with the person against the only way left
        self._held_in_passage: float | None = None  # since when, in a passage (-inf: tried)
        self._lead_out = (math.nan, False)  # a back-off's end, and whether the robot leads it
        self.negotiation.reset()

    def negotiate(
        self, dt: float, c: XY, roles: int, t: float, events: list[Event], heading: float
    ) -> None:
        """Each running tick, before planning: the person's opposition counted, and given
        way to once it has lasted (:mod:`cocarry.cycle.negotiation`); the robot's ``heading``."""
        backing_off = self.waypoint is not None
        if self.negotiation.update(dt, c, roles, t, events, heading, backing_off):
            self._plan_afresh(c, t)

    def _give_way_instead(self, c: XY, t: float, events: list[Event]) -> bool:
        """The person's refusal (at a stall, or out of behaviours or time): the robot gives
        way (where a way is left) and starts afresh, no give-up standing. True if it did."""
        if not self.negotiation.give_way(c, t, events):
            return False
        self.gave_up = False
        self._plan_afresh(c, t)
        return True

    def _plan_afresh(self, c: XY, t: float) -> None:
        """Given way: a back-off on ends, and a stall of the new plan starts afresh."""
        self.waypoint, self.tried, self.going_since = None, 0, None
        self._restart(c, t)

    def shaped(self, env: Environment, weights: XY, roles: int) -> tuple[Environment, XY]:
        """The tick's environment and eq 14's ``(w_E, w_h)``: while the robot works the bar
        out of a tangle, its moves alone (no repulsion, whose push in a tangle outweighs the
        moves' pull, and no term of the person's force: the collision monitor keeps the
        bodies clear); else :meth:`weights`."""
        if self.maneuver is None:
            return env, self.weights(weights, roles)
        if self._moving[0] is not env:
            self._moving = (env, replace(env, repulsion=False))
        return self._moving[1], (weights[0], 0.0)

    def weights(self, weights: XY, roles: int) -> XY:
        """Eq 14's ``(w_E, w_h)`` this tick: without the person's term while the robot
        leads a back-off alone (:meth:`leads_out`)."""
        return (weights[0], 0.0) if self.leads_out(roles) else weights

    def leads_out(self, roles: int) -> bool:
        """Whether the robot leads the back-off that is on alone (see the module): when,
        as it began, the roles (a :class:`~cocarry.model.roles.RolePair` number) read the
        person as collaborative, pushing the way that got stuck. A person pushing against
        it, adversarial or neutral, is telling the robot something (paper3's hidden
        forbidden route). Decided once per back-off."""
        if self.waypoint is None:
            return False
        if self._lead_out[0] != self.until:
            self._lead_out = (self.until, roles == RolePair.TOGETHER)
        return self._lead_out[1]

    @property
    def target(self) -> XY:
        """The waypoint the tick steers for: a back-off's, or the route's."""
        return self.navigator.waypoint if self.waypoint is None else self.waypoint

    def steer(
        self,
        t: float,
        at: tuple[XY, tuple[float, float, float], int, Pose2D],
        goal_reached: bool,
        events: list[Event],
    ):
        """The tick's waypoint (:attr:`target`), with the behaviour a stall starts now
        (announced in ``events``); why the robot stops, once it has given up. ``at`` is
        the bar's midpoint ``c``, the robot's pose ``(x, y, θ)``, the roles (a
        :class:`~cocarry.model.roles.RolePair` number) of the last tick, and the person's
        place as sensed."""
        c, pose, roles, self._human = at
        base = (pose[0], pose[1])
        self._pose = pose
        if self.waypoint is None and self.going_since is None and not goal_reached:
            dx, dy = c[0] - self.anchor[0], c[1] - self.anchor[1]  # the usual tick: within
            if dx * dx + dy * dy <= _STALL_R2 and t - self.since < self._after:  # the circle,
                return self.navigator.waypoint  # no stall due yet (what watch would say)
        if self.gave_up:
            return self.give_up_reason()
        if goal_reached:
            return self.navigator.waypoint
        mine = self.intentions
        opposed = roles == RolePair.OPPOSED
        # nothing left to try, the person long against the route: no waiting for the give-up
        done_trying = self.tried >= len(BEHAVIOURS) and opposed
        if done_trying and self.negotiation.long_opposed() and self._give_way_instead(c, t, events):
            return self.target
        behaviour = self.watch(t, c, self._passing, lambda: self.negotiating(c, base, roles))
        if behaviour == "give up":
            against = self.patient or opposed or self.negotiation.long_opposed()
            if against and self._give_way_instead(c, t, events):
                return self.target
            self.refused = against  # no way left that avoids where they will not go
            return self.give_up_reason()
        held = opposed and not self.patient
        refused = behaviour in BEHAVIOURS and (held or self.negotiation.long_opposed())
        if refused and self._give_way_instead(c, t, events):
            # held against walls by a person who will not go this way, or long against it
            # in the open: given way, not tried
            self.count -= 1
            return self.target
        if behaviour == "work the bar out":  # held in a passage: only moves that fit
            self._work_out(t, c, pose, False, events, through_m=_THROUGH_M)
        elif behaviour in ("back off", "back off further"):
            further = behaviour == "back off further"
            if not self.back_off(t, c, base, further, events, heading=pose[2]):
                events.append(event(EventKind.RECOVERY, f"{behaviour}: no room nearby"))
        elif behaviour == "replan":  # a back-off has ended
            self.navigator.next_update = -math.inf  # the route from where the pair is
        elif behaviour == "other formation":
            done = mine.other_formation(t, c[0], c[1], events)
            events.append(event(EventKind.RECOVERY, "other formation: " + done))
        return self.target

    def _passing(self) -> bool:
        """Whether the pair is in line through a passage the person asked for."""
        return self.negotiation.passing()

    def watch(
        self,
        t: float,
        c: XY,
        in_passage: Callable[[], bool] = bool,
        against: Callable[[], bool] = bool,
    ) -> str:
        """Fed each running tick with the bar's midpoint ``c``: the behaviour to start now
        (one of :data:`BEHAVIOURS`), ``"replan"`` as a back-off ends, ``"give up"``, or
        ``""``. None while ``in_passage()`` (in line through a narrow passage, where the
        pair creeps as the person works it through); each later while ``against()`` (the
        person pushes against the robot). Both are asked only when a behaviour is due."""
        after = self._after
        if after <= 0.0 or self.gave_up:
            return ""
        if self.waypoint is not None:
            return self._backing_off(t, c)
        dx, dy = c[0] - self.anchor[0], c[1] - self.anchor[1]
        if dx * dx + dy * dy > _STALL_R2:
            self._restart(c, t)
            self._held_in_passage = None
            if self.tried and self.going_since is None:
                self.going_since = t
            return ""
        if self.going_since is not None and t - self.since >= 1.0:
            self.going_since = None  # it stopped again: not going yet
        if self.tried and self.going_since is not None and t - self.going_since >= _GOING_AGAIN_S:
            self.tried, self.going_since = 0, None
        out_of_time = self._out_of_time(t)
        if not out_of_time and t < (self.since + after if self.due is None else self.due):
            return ""
        if math.dist(c, self.goal) <= self.params.planner.settle_radius_m:
            self._restart(c, t)  # resting at the goal
            return ""
        if in_passage():  # creeping through as the person works the bar; unless held
            held = self.since if self._held_in_passage is None else self._held_in_passage
            self._held_in_passage = held
            self._restart(c, t)
            if held == -math.inf or t - held < _HELD_IN_PASSAGE_S:
                return ""
            self._held_in_passage = -math.inf  # (once a stall)
            return "work the bar out"
        if not out_of_time:
            self.patient = against()
            if self.patient and not self._shown and t - self.since < _PATIENT * after:
                return ""  # they may be saying where not to go (paper3): later
        if out_of_time or self.tried >= len(BEHAVIOURS):
            self.gave_up = True
            return "give up"
        behaviour = BEHAVIOURS[self.tried]
        self.tried += 1
        self.count += 1
        if self.patient:
            self._restart(c, t)
        elif behaviour == "other formation":
            self.due, self._shown = t + _SWITCH_SHOWS_S, True
        return behaviour

    def _backing_off(self, t: float, c: XY) -> str:
        """:meth:`watch` while a back-off is on: ``"replan"`` as it ends (there, out of its
        time, or not getting the pair anywhere), ``"give up"`` out of the stall's time."""
        dx, dy = c[0] - self.anchor[0], c[1] - self.anchor[1]
        if dx * dx + dy * dy > _STALL_R2:  # out of the circle: any stall starts afresh
            self.anchor, self.since = c, t  # (as the episode's own watch counts it)
            if self.going_since is None:
                self.going_since = t
        if self.maneuver is not None:  # the moves' next waypoint, from the pose now
            moving = self.maneuver.waypoint(self._pose)
            there = moving is None
            self.waypoint = self.waypoint if moving is None else moving
        else:
            there = math.dist(c, self.waypoint) < self.params.planner.goal_tolerance_m
        begun_t, begun_c, begun_pose = self._begun
        if t - begun_t >= _PROBE_S and self._not_moved(c, begun_c, begun_pose):
            there = True  # it does not get the pair anywhere: on to the next
        if self._out_of_time(t):
            self.waypoint, self.maneuver, self.gave_up = None, None, True
            return "give up"
        if t >= self.until or there:
            self.waypoint, self.maneuver = None, None
            if self.patient:  # as a stall of its own
                self._restart(c, t)
            else:
                self.due, self._shown = t + _SHOWS_S, True
            return "replan"  # the route from where the pair has got to
        return ""

    def _restart(self, c: XY, t: float) -> None:
        """A stall's circle from ``c`` at ``t``: no behaviour due before ``recovery_after_s``."""
        self.anchor, self.since, self.due = c, t, None
        self._shown = False

    def _out_of_time(self, t: float) -> bool:
        """Whether a stall the robot has tried something on, not negotiating, has lasted
        ``recovery_give_up_s``."""
        long = t - self.since >= self.params.recovery_give_up_s
        return self.tried > 0 and not self.patient and long

    def give_up_reason(self) -> str:
        """Why the robot stopped for good, where, and what it tried: ``refused at`` with the
        person against the only way left (negotiation cannot solve it), else ``stuck at``."""
        where = f"({self.anchor[0]:.2f}, {self.anchor[1]:.2f})"
        tried = "tried " + (", ".join(BEHAVIOURS[: self.tried]) or "nothing")
        if self.refused:
            return f"refused at {where}: the person steers against the only way left; {tried}"
        return f"stuck at {where}: {tried}"

    def back_off(
        self,
        t: float,
        c: XY,
        base: XY,
        further: bool,
        events: list[Event],
        heading: float | None = None,
    ) -> bool:
        """Start backing off from ``c`` (``base`` is the robot's position) within reach
        (twice as far ``further``): given the robot's ``heading`` and a tangled pair, by
        moves of the whole pair (:meth:`_work_out`); else to the roomiest place on the side
        away from what the pair is pressed against. False when no place there has more
        room than here."""
        if heading is not None and self._work_out(t, c, (*base, heading), further, events):
            return True
        return self._roomiest(t, c, base, further, events)

    def _work_out(
        self,
        t: float,
        c: XY,
        pose: tuple[float, float, float],
        further: bool,
        events: list[Event],
        through_m: float = 0.0,
    ) -> bool:
        """Back off by moves of the whole pair (:mod:`cocarry.cycle.maneuver`) where the
        bodies are pressed against obstacles and such moves get it out; False otherwise."""
        if self.pair is None or self._tightest(c, (pose[0], pose[1]))[0] >= _OPEN_M:
            return False  # nothing holds the pair: no tangle to work out of
        obstacles, build = self.pair
        formation = held_as(build, pose, c)
        steering = build.control_offset(formation)
        p, body = self.params, build.body(formation)
        rule = MonitorRule(
            Zones(p.stop_zone_m, p.slow_zone_m), p.limits.accel_max_mps2, steering[1]
        )
        human = (self._human.x, self._human.y) if self._human is not None else c
        start = (pose, c, points_at(PairAt(pose, c, human), body))
        moves = way_out(
            obstacles, self.grid, body, rule, start, self.navigator.route,
            p.geometry.turn_room_m, through_m,
        )  # fmt: skip
        if not moves:
            return False
        self.maneuver = Maneuver(moves, pose, steering)
        self.waypoint = self.maneuver.waypoint(pose) or c
        self.until = t + _BACK_OFF_S * (2.0 if further else 1.0) + _MOVE_S * len(moves)
        self._begun = (t, c, pose)
        said = ", ".join(said_of(m) for m in moves)
        events.append(event(EventKind.RECOVERY, f"work the bar out: {said}, then replan"))
        return True

    def _not_moved(self, c: XY, begun: XY, pose: tuple[float, float, float]) -> bool:
        """Whether a back-off on has not moved the pair since it began (the bar's midpoint
        at ``begun``, the robot at ``pose``): the midpoint, or, working the bar out (a turn
        moves the midpoint little), the robot's place and heading either."""
        if math.dist(c, begun) >= _PROBE_M:
            return False
        if self.maneuver is None:
            return True
        now = self._pose
        turned = abs(math.remainder(now[2] - pose[2], math.tau))
        return math.dist(now[:2], pose[:2]) < _PROBE_M and turned < math.radians(3.0)

    def _back_off_to(
        self, t: float, c: XY, to: XY, further: bool, events: list[Event], how: str = ""
    ) -> bool:
        self.waypoint, self.until = to, t + _BACK_OFF_S * (2.0 if further else 1.0)
        self._begun = (t, c, self._pose)
        x, y = to
        events.append(
            event(EventKind.RECOVERY, f"back off {how}to ({x:.2f}, {y:.2f}), then replan")
        )
        return True

    def _roomiest(self, t: float, c: XY, base: XY, further: bool, events: list[Event]) -> bool:
        """Back off to the roomiest place within reach on the side away from what the pair
        is pressed against; False when none has more room than here."""
        g = self.grid
        reach = _BACK_OFF_M * (2.0 if further else 1.0)
        row0, col0 = g.cell_of(c[0], c[1])
        n = int(reach / g.resolution_m)
        r0, c0 = max(0, row0 - n), max(0, col0 - n)
        window = g.clearance_m[r0 : row0 + n + 1, c0 : col0 + n + 1]
        rows, cols = np.ogrid[r0 : r0 + window.shape[0], c0 : c0 + window.shape[1]]
        room = np.where((rows - row0) ** 2 + (cols - col0) ** 2 <= n * n, window, -np.inf)
        away = self._away(c, base)
        room = np.where((rows - row0) * away[1] + (cols - col0) * away[0] >= 0.0, room, -np.inf)
        best = np.unravel_index(int(np.argmax(room)), room.shape)
        if not room[best] > g.clearance_m[row0, col0]:
            return False  # nowhere roomier within reach
        return self._back_off_to(
            t, c, g.centre_of(r0 + int(best[0]), c0 + int(best[1])), further, events
        )

    def _away(self, c: XY, base: XY) -> XY:
        """The direction ``(x, y)`` the clearance rises in at whichever of the base, the
        bar's midpoint and its far end is nearest an obstacle (for its size); ``(0, 0)``
        where the grid is flat or at its edge there."""
        _, row, col = self._tightest(c, base)
        if row < 0:
            return (0.0, 0.0)
        cl = self.grid.clearance_m
        return (
            float(cl[row, col + 1]) - float(cl[row, col - 1]),
            float(cl[row + 1, col]) - float(cl[row - 1, col]),
        )

    def _tightest(self, c: XY, base: XY) -> tuple[float, int, int]:
        """The room (m) of whichever of the base, the bar's midpoint and its far end is
        nearest an obstacle for its size, and its cell (``-1, -1``: all at the grid's
        edge)."""
        g, geo = self.grid, self.params.geometry
        far = (2.0 * c[0] - base[0], 2.0 * c[1] - base[1])
        rows, cols = g.clearance_m.shape
        tightest, where = math.inf, (-1, -1)
        for (x, y), size in ((base, geo.robot_radius_m), (c, 0.0), (far, geo.human_radius_m)):
            row, col = g.cell_of(x, y)
            if 1 <= row < rows - 1 and 1 <= col < cols - 1:
                room = float(g.clearance_m[row, col]) - size
                if room < tightest:
                    tightest, where = room, (row, col)
        return tightest, where[0], where[1]

    def negotiating(self, c: XY, base: XY, roles: int) -> bool:
        """Whether the person pushes against the robot with nothing holding the pair: the
        roles read them adversarial, and every body has :data:`_OPEN_M` of room. That is
        a disagreement (``paper3``'s hidden forbidden route: the person stands against the
        robot in the open for 6–11 s before it gives way), not a deadlock at an obstacle,
        and the robot is patient with it (see the module)."""
        return roles == RolePair.OPPOSED and self._tightest(c, base)[0] >= _OPEN_M
