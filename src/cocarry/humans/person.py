"""A simulated person carrying the bar with the robot.

The person sees what a person would — their own body, the bar, the robot and how it moves,
signs within sight — and wants to get the bar to the shared goal by the way they think
right. They never see the robot's roles, forces or plans. Each tick they:

1. plan their own route (which avoids every forbidden region they have read a sign for,
   and goes through a narrow passage in line if they prefer one) and take the direction
   it leaves the pair's centre in;
2. compare it with where the pair is actually heading;
3. push: gently along their way while they agree; harder, growing with the disagreement
   and with their impatience, when they do not; steadily when they lead (robot as slave);
   hardly at all when they follow (robot as teacher);
4. press the handle's buttons, when the scenario enables them, after their reaction time:
   "route not allowed" when the robot keeps heading for a route they know is forbidden,
   "narrow passage" when the passage they prefer comes near, "take control" if they are
   the kind who does when a button did not help;
5. walk to keep their place at the bar's end (beside the robot or, once the bar has turned
   in line, behind it), stepping out of the way of walls, within their speed and
   acceleration.

The arm force comes from where they hold their hand, through the spring-damper arm the
world simulates, so it is bounded by their strength and physically consistent.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely

from cocarry import jit
from cocarry.events import Event, EventKind, event
from cocarry.humans.knowledge import Passage, PersonalPlanner, Sign, can_see, direction_along
from cocarry.humans.motion import (
    IN_LINE_YAW,
    Grip,
    Judgement,
    Stride,
    compiled_twins,
    move,
    person_constants,
)
from cocarry.humans.profiles import HumanProfile
from cocarry.params import PairGeometry, PlannerParams
from cocarry.planning.grid import OccupancyGrid
from cocarry.planning.obstacles import ObstacleMap
from cocarry.planning.route import Route
from cocarry.sim.noise import NormalBlocks
from cocarry.sim.world import HumanAction, WorldState, move_geometries
from cocarry.types import Mode

_new = tuple.__new__
_PLAN_PERIOD_S = 0.2
_HOLD_BUTTON_S = 0.15
_AGREE_COS = 0.0  # they put up with the robot's manoeuvres up to 90° off their way
_CONVINCED_S = 1.0  # how long the pair must go their way before they stop insisting
_LOOK_AHEAD_M = 2.5  # how far ahead they judge where the pair is heading
_PASSAGE_NOTICE_M = 3.5  # how near a preferred passage must be before they ask for it
_GETTING_ON_MPS = 0.05  # the pair going their way slower than this gets no further, to them


@dataclass(frozen=True)
class Task:
    """What the person is told about the task: goal, buttons, the robot's training mode."""

    goal: tuple[float, float]
    buttons_enabled: bool
    mode: Mode
    signs: tuple[Sign, ...] = ()
    passages: tuple[Passage, ...] = ()
    buttons: tuple[str | None, ...] = (
        "take_control",
        "narrow_passage",
        "route_not_allowed",
        None,
        None,
    )


class SimulatedPerson:
    """One person's behaviour; randomness only through ``rng``."""

    def __init__(
        self,
        profile: HumanProfile,
        task: Task,
        obstacles: ObstacleMap,
        grid: OccupancyGrid,
        geometry: PairGeometry,
        planner_params: PlannerParams,
        rng: np.random.Generator,
        dt: float,
    ) -> None:
        self.profile = profile
        self.task = task
        self.geometry = geometry
        self._obstacles = obstacles
        self._noise_draws = NormalBlocks(rng, 2)  # the person owns rng: it draws ahead
        self._dt = dt
        self._planner = PersonalPlanner(obstacles, planner_params)
        self._grid = grid
        self._constants = person_constants(profile, task.mode, task.goal, geometry, grid, dt)
        self._move = move
        compiled = compiled_twins()
        if compiled is not None:  # compile (or load) now, for arguments of the tick's types
            self._constants = jit.one_row(self._constants)  # as compiled code takes them
            z = (0.0, 0.0)
            example = (
                self._constants, Judgement(z, z, True, True, 0.0, z, 0.0),
                Grip(z, 0.0, 0.0, z, z, z, 0.0), Stride(z, z), z, grid.clearance_m,
            )  # fmt: skip
            compiled.move_as_tuple(*example)
            self._move = jit.fixed(compiled.move_as_tuple, example)
        self._inflation = (
            geometry.in_line_inflation_m if task.passages else geometry.side_by_side_inflation_m
        )
        self._seen: set[int] = set()
        self._route: Route | None = None
        self._next_plan = -math.inf
        self._plan_dir = (0.0, 0.0)
        self._pair_velocity = (0.0, 0.0)
        self._last_c: tuple[float, float] | None = None
        self._impatience_s = 0.0
        self._stalled_s = 0.0  # the pair getting no further their way while they agree
        self._disagree_since: float | None = None
        self._convinced_since: float | None = None
        self._quiet_until = -math.inf
        self._noise = (0.0, 0.0)
        self._sign_bounds = tuple(tuple(sign.forbidden.bounds) for sign in task.signs)
        self._passage_bounds = tuple(tuple(p.region.bounds) for p in task.passages)
        self._passage_vertices = tuple(
            tuple(map(tuple, shapely.get_coordinates(p.region).tolist())) for p in task.passages
        )
        self._walk = (0.0, 0.0)
        self._ray = np.empty(1, dtype=object)  # the line they look ahead along
        self._ray[0] = shapely.linestrings([(0.0, 0.0), (1.0, 0.0)])
        self._ray_coords = np.zeros((2, 2))
        self._press_at: dict[int, float] = {}
        self._presses: dict[int, int] = {}
        self._holding: dict[int, float] = {}  # each button's last press
        self._last_press = -math.inf
        self._released = (False,) * max(5, len(task.buttons))
        self._presses_buttons = task.buttons_enabled and task.mode is Mode.PIA
        # each button's index by name (the first, as tuple.index finds it)
        self._button_at = {
            name: i for i, name in reversed(list(enumerate(task.buttons))) if name is not None
        }
        self._passage_pressed = False
        self._asked_in_line = False  # the bar in line at their asking ("narrow passage") ...
        self._asked_turned = False  # ... and it has turned in line since
        self._way_in_line = False  # their way is one only the pair in line takes
        self._was_in_line = False
        self._passage_done = False
        self.log: list[tuple[float, Event]] = []

    # --- what they know and want --------------------------------------------------------

    def _look(self, t: float, eye: tuple[float, float]) -> None:
        if len(self._seen) == len(self.task.signs):
            return  # every sign read (or none to read)
        for i, sign in enumerate(self.task.signs):
            if i not in self._seen and can_see(eye, sign, self._obstacles):
                self._seen.add(i)
                self._planner.forbid(sign.forbidden)
                self._next_plan = -math.inf
                self.log.append((t, event(EventKind.SAW_SIGN, i + 1)))

    def _plan(self, t: float, c: tuple[float, float]) -> None:
        if t < self._next_plan:
            return
        route = self._planner.route(c, self.task.goal, self._inflation)
        self._way_in_line = False
        if route is None and self._inflation > self.geometry.in_line_inflation_m:
            # no way side by side: one in line, behind the robot, will do
            route = self._planner.route(c, self.task.goal, self.geometry.in_line_inflation_m)
            self._way_in_line = route is not None
        if route is not None:
            self._route = route
        if self._route is not None:
            self._plan_dir = direction_along(self._route, c[0], c[1], 1.0)
        self._next_plan = t + _PLAN_PERIOD_S

    def _heading_into_forbidden(
        self, c: tuple[float, float], direction: tuple[float, float]
    ) -> bool:
        """True when the pair is heading for a region they have read a sign for."""
        if not self._seen:
            return False
        cx, cy = c
        ex, ey = cx + _LOOK_AHEAD_M * direction[0], cy + _LOOK_AHEAD_M * direction[1]
        # the ray's box: min and max as the builtins pick them (NaN included), written out
        x0, x1 = (ex if ex < cx else cx), (ex if ex > cx else cx)
        y0, y1 = (ey if ey < cy else cy), (ey if ey > cy else cy)
        ray = None
        bounds = self._sign_bounds
        for i in self._seen:
            bx0, by0, bx1, by1 = bounds[i]
            if bx0 > x1 or bx1 < x0 or by0 > y1 or by1 < y0:
                continue  # boxes apart: no intersection (what GEOS would say, without it)
            if ray is None:  # their own line, moved here (in place: cheaper than a new one)
                self._ray_coords[0] = c
                self._ray_coords[1] = (ex, ey)
                ray = move_geometries(self._ray, self._ray_coords)[0]
            if shapely.intersects(self.task.signs[i].forbidden, ray):
                return True
        return False

    def _agreement(
        self,
        t: float,
        cos_agree: float,
        plan: tuple[float, float],
        moving: bool,
        into_forbidden: bool,
    ) -> bool:
        """Whether they agree with where the pair goes, with some stubbornness.

        They start to disagree as soon as the pair heads more than 90° off their way, or
        for a region they know is forbidden; once disagreeing, they are satisfied only
        after the pair has actually moved their way (within 60°) for ``_CONVINCED_S``.
        """
        if plan == (0.0, 0.0):
            self._disagree_since = None
            return True
        if self._disagree_since is None:
            if cos_agree >= _AGREE_COS and not into_forbidden:
                return True
            self._disagree_since = t
            self._convinced_since = None
            return False
        if moving and cos_agree >= 0.5 and not into_forbidden:
            if self._convinced_since is None:
                self._convinced_since = t
            if t - self._convinced_since >= _CONVINCED_S:
                self._disagree_since = None
                return True
        else:
            self._convinced_since = None
        return False

    def _watch_pair(self, c: tuple[float, float]) -> None:
        """Low-pass the pair's velocity: where it is heading, as the person sees it."""
        if self._last_c is not None:
            vx, vy = (c[0] - self._last_c[0]) / self._dt, (c[1] - self._last_c[1]) / self._dt
            a = min(1.0, self._dt / 0.3)
            px, py = self._pair_velocity
            self._pair_velocity = (px + a * (vx - px), py + a * (vy - py))
        self._last_c = c

    # --- buttons ------------------------------------------------------------------------

    def _button_index(self, name: str) -> int | None:
        return self._button_at.get(name)

    def _schedule(self, t: float, name: str, max_presses: int, gap_s: float) -> None:
        index = self._button_index(name)
        if index is None or index in self._press_at:
            return
        if self._presses.get(index, 0) >= max_presses:
            return
        last = self._holding.get(index, -math.inf)
        if t - last < gap_s:
            return
        self._press_at[index] = t + self.profile.reaction_s

    def _buttons(self, t: float) -> tuple[bool, ...]:
        if not self._press_at and t - self._last_press >= _HOLD_BUTTON_S:
            return self._released  # nothing due, every button let go (the common tick)
        pressed = [False] * len(self._released)
        for index, when in list(self._press_at.items()):
            if t >= when:
                del self._press_at[index]
                self._holding[index] = t
                self._last_press = t
                self._presses[index] = self._presses.get(index, 0) + 1
                self._quiet_until = t + 1.5  # give the robot time to act on it
                self._impatience_s = 0.0
                self.log.append((t, event(EventKind.PRESSED, index + 1, self.task.buttons[index])))
                if self.task.buttons[index] == "narrow_passage":
                    self._asked_in_line, self._asked_turned = True, False
        for index, since in self._holding.items():
            if t - since < _HOLD_BUTTON_S:
                pressed[index] = True
        return tuple(pressed)

    def _decide_buttons(
        self, t: float, c: tuple[float, float], agree: bool, bar_in_line: bool
    ) -> None:
        if not self._presses_buttons:
            return
        p = self.profile
        if (
            self._seen
            and not agree
            and self._disagree_since is not None
            and t - self._disagree_since >= 0.3
        ):
            self._schedule(t, "route_not_allowed", max_presses=3, gap_s=2.5 * p.patience_s)
            route_index = self._button_index("route_not_allowed")
            if (
                p.takes_control
                and route_index is not None
                and self._presses.get(route_index, 0)
                and t - self._holding.get(route_index, t) > 2 * p.patience_s
            ):
                self._schedule(t, "take_control", max_presses=1, gap_s=0.0)
        # they ask to go behind the robot; having read a sign, only once the robot goes
        # their way (first "route not allowed": the robot's in-line way could be the closed one)
        if self._way_in_line and not bar_in_line and (agree or not self._seen):
            self._schedule(t, "narrow_passage", max_presses=2, gap_s=5.0)
        if not self.task.passages:
            return
        for passage, bounds, vertices in zip(
            self.task.passages, self._passage_bounds, self._passage_vertices, strict=True
        ):
            if bar_in_line:
                self._was_in_line = True
            elif self._was_in_line:
                self._passage_done = True  # through it, and back side by side
            if self._passage_done or bar_in_line:
                continue  # what follows is for a pair side by side, short of the passage
            if not _nearer_than(passage.region, bounds, vertices, c, _PASSAGE_NOTICE_M):
                continue
            if not self._passage_pressed:
                self._schedule(t, "narrow_passage", max_presses=2, gap_s=5.0)
                self._passage_pressed = True
            index = self._button_index("narrow_passage")
            if index is not None and t - self._holding.get(index, t) > 5.0:
                self._schedule(t, "narrow_passage", max_presses=2, gap_s=5.0)

    # --- the tick -----------------------------------------------------------------------

    def act(self, s: WorldState) -> HumanAction:
        """Decide this tick's walking, hand position and buttons from the visible world."""
        t = s.t
        dt = self._dt
        (ax, ay), (bx, by) = s.grasp, s.handle
        c = ((ax + bx) / 2, (ay + by) / 2)
        body = (s.human.x, s.human.y)
        heading = s.robot.theta
        self._look(t, body)
        self._plan(t, c)
        self._watch_pair(c)
        vx, vy = self._pair_velocity
        speed = math.hypot(vx, vy)
        moving = speed >= 0.08
        # hardly moving: they read the robot's intent from its heading instead
        pair_dir = (vx / speed, vy / speed) if moving else (math.cos(heading), math.sin(heading))
        plan = self._plan_dir
        cos_agree = pair_dir[0] * plan[0] + pair_dir[1] * plan[1]
        into_forbidden = self._heading_into_forbidden(c, pair_dir)
        agree = self._agreement(t, cos_agree, plan, moving, into_forbidden)
        # once the bar has turned in line the robot has taken up their intention, as their
        # push says (motion.move): no button against it, unless it heads for a region
        # they know is closed
        in_line = abs(s.arm_yaw) > IN_LINE_YAW
        content = agree or (in_line and not into_forbidden)
        if agree:
            self._impatience_s = max(0.0, self._impatience_s - dt)
        elif t >= self._quiet_until:
            self._impatience_s += dt
        further = vx * plan[0] + vy * plan[1] >= _GETTING_ON_MPS  # their way, as they see it
        self._stalled_s = 0.0 if further or plan == (0.0, 0.0) else self._stalled_s + dt
        bar_in_line = abs(s.arm_yaw) > 2.4
        self._decide_buttons(t, c, content, bar_in_line)
        buttons = self._buttons(t)
        if self._asked_in_line:  # until the bar, turned in line, is side by side again
            if in_line:
                self._asked_turned = True
            elif self._asked_turned:
                self._asked_in_line = False
        # in line by the robot's doing, not at their asking, they are content and push
        # gently (motion.move), never firmer on a pair that gets no further: the firm push
        # shoved pairs turning into line in a corner into the boxes beside them
        gentle = in_line and not agree and not self._asked_in_line
        stalled = 0.0 if gentle else self._stalled_s

        r0, r1 = self._noise_draws.next()
        # tuple.__new__: the named tuples without their Python-level __new__ (per tick)
        seen = (
            plan, pair_dir, agree, moving, self._impatience_s, self._pair_velocity, stalled
        )  # fmt: skip
        judgement = _new(Judgement, seen)
        grip = _new(Grip, (s.handle, s.bar_angle, heading, s.handle_velocity, body, c, s.arm_yaw))
        stride = _new(Stride, (self._noise, self._walk))
        self._noise, self._walk, hand = self._move(
            self._constants, judgement, grip, stride, (r0, r1), self._grid.clearance_m
        )
        return HumanAction(  # positional, in its fields' order
            self._walk,  # walk_velocity
            hand,  # hand_offset
            buttons,  # buttons
            s.handle_velocity,  # hand_velocity: the arm moves the hand along with the bar
        )


def _nearer_than(
    region: shapely.Polygon,
    bounds: tuple[float, float, float, float],
    vertices: tuple[tuple[float, float], ...],
    point: tuple[float, float],
    limit_m: float,
) -> bool:
    """Whether ``region`` is nearer than ``limit_m`` to ``point``, as GEOS measures it.

    GEOS costs several microseconds a call, and two bounds settle most points without it
    (each with a margin far above rounding): the region lies inside its bounding box
    ``bounds``, so it is no nearer than the box; and its ``vertices`` are points of it,
    so it is no farther than the nearest of them.
    """
    x0, y0, x1, y1 = bounds
    x, y = point
    if math.hypot(max(x0 - x, 0.0, x - x1), max(y0 - y, 0.0, y - y1)) >= limit_m + 1e-9:
        return False
    near = limit_m - 1e-9
    for vx, vy in vertices:  # one vertex nearer than the limit will do
        if math.hypot(vx - x, vy - y) < near:
            return True
    return bool(region.distance(shapely.Point(point)) < limit_m)
