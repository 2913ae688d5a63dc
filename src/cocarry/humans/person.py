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
from cocarry.humans.profiles import HumanProfile
from cocarry.params import PairGeometry, PlannerParams
from cocarry.planning.grid import OccupancyGrid
from cocarry.planning.obstacles import ObstacleMap
from cocarry.planning.route import Route
from cocarry.sim.noise import NormalBlocks
from cocarry.sim.world import HumanAction, WorldState, move_geometries, standing_slot
from cocarry.types import Mode

_PLAN_PERIOD_S = 0.2
_HOLD_BUTTON_S = 0.15
_AGREE_COS = 0.0  # they put up with the robot's manoeuvres up to 90° off their way
_CONVINCED_S = 1.0  # how long the pair must go their way before they stop insisting
_LOOK_AHEAD_M = 2.5  # how far ahead they judge where the pair is heading
_PASSAGE_NOTICE_M = 3.5  # how near a preferred passage must be before they ask for it
_TRACK_GAIN = 4.0  # 1/s: how firmly they walk back to their place at the bar
_WANTED_SPEED = 0.5  # m/s: the pace they would like the pair to go at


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
        k = dt / profile.noise_tau_s
        self._body_constants = tuple(
            float(v)
            for v in (
                dt, k, profile.noise_N * math.sqrt(2 * k), profile.max_force_N,
                profile.walk_speed_mps, profile.walk_accel_mps2, profile.arm_stiffness_N_per_m,
                geometry.human_radius_m + 0.08, grid.x0, grid.y0, grid.resolution_m,
            )
        )  # fmt: skip
        self._style = _style(profile, task.mode)
        self._strength = tuple(
            float(v)
            for v in (
                profile.lead_N, profile.push_N, profile.dissent_fraction * profile.max_force_N,
                profile.patience_s,
            )
        )  # fmt: skip
        self._move = move
        compiled = _compiled()
        if compiled is not None:  # compile (or load) now, for arguments of the tick's types
            z = (0.0, 0.0)
            example = (
                self._style, self._strength, z, z, True, True, 0.0, z, z, z, 0.0,
                z, z, self._body_constants, z, 0.0, 0.0, z, z, z, grid.clearance_m,
            )  # fmt: skip
            compiled.move(*example)
            self._move = jit.fixed(compiled.move, example)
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
        agree = self._agreement(
            t, cos_agree, plan, moving, self._heading_into_forbidden(c, pair_dir)
        )
        if agree:
            self._impatience_s = max(0.0, self._impatience_s - dt)
        elif t >= self._quiet_until:
            self._impatience_s += dt
        bar_in_line = abs(s.arm_yaw) > 2.4
        self._decide_buttons(t, c, agree, bar_in_line)
        buttons = self._buttons(t)

        r0, r1 = self._noise_draws.next()
        n0, n1, walk_x, walk_y, hand_x, hand_y = self._move(
            self._style, self._strength, plan, pair_dir, agree, moving, self._impatience_s,
            self._pair_velocity, self.task.goal, c, s.arm_yaw,
            self._noise, (r0, r1), self._body_constants, s.handle, s.bar_angle, heading,
            s.handle_velocity, body, self._walk, self._grid.clearance_m,
        )  # fmt: skip
        self._noise = (n0, n1)
        self._walk = (walk_x, walk_y)
        return HumanAction(  # positional, in its fields' order
            self._walk,  # walk_velocity
            (hand_x, hand_y),  # hand_offset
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


# how a person's force follows from their archetype and the robot's mode (see _style)
_ADVERSARY, _STILL, _LEADS, _VOLUNTEER = 0, 1, 2, 3


def _style(profile: HumanProfile, mode: Mode) -> int:
    """Which of :func:`intent`'s rules the person follows."""
    if profile.archetype == "adversary":
        return _ADVERSARY  # against the pair whenever it moves
    if mode is Mode.TEACHER or profile.archetype == "follower":
        return _STILL  # they let the robot lead
    if mode is Mode.SLAVE or profile.archetype == "leader":
        return _LEADS  # they lead, steadily
    return _VOLUNTEER


def intent(style, strength, plan, pair_dir, agree, taper, moving, impatience, pair_velocity):
    """The force (N, map frame) the person means to apply.

    Agreeing, they push gently along their own way ``plan``. Disagreeing, they add a force
    that steers the pair's velocity ``pair_velocity`` towards the one they want, along
    ``v_wanted - v_pair`` (so a pair heading the wrong way is first held back), growing
    with that velocity error and with how long the disagreement has lasted
    (``impatience``, s) against their patience. A leader (or a person whose robot is the
    slave) pushes their way with their lead force; a follower (or one whose robot is the
    teacher) not at all; an adversary against ``pair_dir`` whenever the pair moves.
    ``strength``: their lead and push forces (N), the dissent force (the fraction of their
    strength they disagree with, N) and their patience (s); ``taper`` fades the push
    near the goal. Plain numbers, compiled with the extra ``fast``.
    """
    lead, push, dissent, patience = strength
    if style == _ADVERSARY:
        if not moving:
            return 0.0, 0.0
        return -pair_dir[0] * dissent, -pair_dir[1] * dissent
    if style == _STILL:
        return 0.0, 0.0
    if style == _LEADS:
        f = lead * taper
        return plan[0] * f, plan[1] * f
    if agree:
        f = push * taper
        return plan[0] * f, plan[1] * f
    level = min(1.0, impatience / patience)
    vx, vy = pair_velocity
    ex, ey = _WANTED_SPEED * plan[0] - vx, _WANTED_SPEED * plan[1] - vy
    n = math.hypot(ex, ey)
    ux, uy = (ex / n, ey / n) if n > 1e-6 else plan
    miss = min(1.0, n / _WANTED_SPEED)  # 1 when stopped or going the wrong way
    f = (dissent - push) * level * miss
    return plan[0] * push + ux * f, plan[1] * push + uy * f


def move(
    style, strength, plan, pair_dir, agree, moving, impatience, pair_velocity, goal, c,
    arm_yaw, noise, draws, k, handle, bar_angle, heading, handle_v, body, walk, grid,
):  # fmt: skip
    """The tick's force (:func:`intent`, fading within 0.8 m of the ``goal`` from the
    pair's centre ``c``) and then :func:`hold_and_walk`'s hand and feet, in one call.
    Once the bar turns in line (``arm_yaw`` beyond 1.9 rad) they agree: the robot has
    taken up their intention, so they walk round behind it and only push gently along.
    Plain numbers, compiled with the extra ``fast``."""
    taper = min(1.0, math.hypot(goal[0] - c[0], goal[1] - c[1]) / 0.8)
    agree = agree or abs(arm_yaw) > 1.9
    force = intent(style, strength, plan, pair_dir, agree, taper, moving, impatience, pair_velocity)
    return hold_and_walk(
        force, noise, draws, k, handle, bar_angle, heading, handle_v, body, walk, grid
    )


def hold_and_walk(force, noise, draws, k, handle, bar_angle, heading, handle_v, body, walk, grid):
    """The person's hand and feet this tick, from the force they mean (N, map frame).

    The force gets their tremor, an Ornstein-Uhlenbeck process per axis (``noise`` its
    state, ``draws`` this tick's standard normal samples), and is held within their
    strength. They walk to keep their place at the bar's end (the standing slot, stepped
    out of walls and obstacles along the grid's clearance gradient), within their speed
    and acceleration, and hold the hand where the arm's spring gives the force.

    ``k`` holds the person's constants: tick (s), noise rate ``dt / τ``, noise gain, their
    strength (N), walking speed (m/s) and acceleration (m/s²), arm stiffness (N/m), the
    clearance they need (m), and the grid's origin and cell (m). ``body`` and ``walk`` are
    the body's position and last walking velocity; ``grid`` the clearance (m, per cell).
    Returns the tremor's new state, the walking velocity and the hand's offset from the
    body. Plain numbers, compiled with the extra ``fast``.
    """
    dt, rate, gain, max_force, walk_speed, walk_accel, arm_k, need, x0, y0, res = k
    n0, n1 = noise
    n0, n1 = n0 + (-n0 * rate + gain * draws[0]), n1 + (-n1 * rate + gain * draws[1])
    fx, fy = force[0] + n0, force[1] + n1
    norm = math.hypot(fx, fy)
    if norm > max_force:
        fx, fy = fx * max_force / norm, fy * max_force / norm
    # their place at the bar's end, out of walls and obstacles
    x, y = standing_slot(handle, bar_angle, heading)
    rows, cols = grid.shape
    for _ in range(3):
        col = min(max(math.floor((x - x0) / res), 0), cols - 1)
        row = min(max(math.floor((y - y0) / res), 0), rows - 1)
        clearance = float(grid[row, col])
        if clearance >= need:
            break
        gx = float(grid[row, min(col + 1, cols - 1)] - grid[row, max(col - 1, 0)])
        gy = float(grid[min(row + 1, rows - 1), col] - grid[max(row - 1, 0), col])
        n = math.hypot(gx, gy)
        if n == 0.0:
            break
        x += gx / n * (need - clearance)
        y += gy / n * (need - clearance)
    wx = handle_v[0] + _TRACK_GAIN * (x - body[0])
    wy = handle_v[1] + _TRACK_GAIN * (y - body[1])
    wx, wy = _limit(wx, wy, walk_speed)
    ax, ay = _limit((wx - walk[0]) / dt, (wy - walk[1]) / dt, walk_accel)
    walk_x, walk_y = walk[0] + ax * dt, walk[1] + ay * dt
    hand_x, hand_y = handle[0] + fx / arm_k, handle[1] + fy / arm_k
    return n0, n1, walk_x, walk_y, hand_x - body[0], hand_y - body[1]


_twins: list = []


def _compiled():
    """The compiled :func:`move`, or None (no numba, or compiled code off)."""
    if not jit.ENABLED:
        return None
    if not _twins:
        _twins.append(jit.compile_family([move]))
    return _twins[0]


def _limit(x: float, y: float, limit: float) -> tuple[float, float]:
    n = math.hypot(x, y)
    return (x, y) if n <= limit else (x * limit / n, y * limit / n)
