"""The person's force, hand and feet in one tick: plain numbers in named tuples, compiled
with the extra ``fast`` (:mod:`cocarry.jit`), the same bits either way.

:func:`move` is the simulated person's arithmetic per tick: the force they mean
(:func:`intent`, by their :func:`_style`), then their tremor, their hold on the handle and
their walk to keep their place at the bar (:func:`hold_and_walk`). What they decide (their
own way, whether they agree, the buttons) is :class:`cocarry.humans.person.SimulatedPerson`'s.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from cocarry import jit
from cocarry.humans.profiles import HumanProfile
from cocarry.jit import as_tuple
from cocarry.params import PairGeometry
from cocarry.planning.grid import OccupancyGrid
from cocarry.sim.state import standing_slot
from cocarry.types import Mode

_TRACK_GAIN = 4.0  # 1/s: how firmly they walk back to their place at the bar
_WANTED_SPEED = 0.5  # m/s: the pace they would like the pair to go at
_STALL_GRACE_S = 1.0  # s: a pair getting no further this long is not yet stuck, to them
_LOOK_AHEAD_S = 0.15  # s: how far ahead they watch their step near walls
_BAR_END_ROOM_M = 0.15  # m: nearer a wall than this, they push the bar's end along it only
IN_LINE_YAW = 1.9  # rad: the arm's yaw beyond which the bar has turned in line, to the person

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


class Temper(NamedTuple):
    """How the person pushes: the rule of their :func:`_style`, their lead and push
    forces (N), the force they disagree with (N), and their patience (s)."""

    style: int
    lead: float
    push: float
    dissent: float
    patience: float


class PersonBody(NamedTuple):
    """The person's body and arm as :func:`hold_and_walk` takes them."""

    dt: float  # the tick (s)
    noise_rate: float  # dt / τ of their tremor
    noise_gain: float
    max_force: float  # their strength (N)
    walk_speed: float  # m/s
    walk_accel: float  # m/s²
    arm_stiffness: float  # N/m
    clearance: float  # what they need from walls and obstacles (m)
    grid_x0: float  # the clearance grid's corner and cell (m)
    grid_y0: float
    grid_cell: float


class PersonConstants(NamedTuple):
    """What :func:`move` takes that stays over an episode."""

    temper: Temper
    body: PersonBody
    goal: tuple[float, float]  # the task's goal (m, map frame)


class Judgement(NamedTuple):
    """What the person makes of the pair this tick: their own way ``plan`` and the pair's
    direction (unit vectors), whether they agree with where it goes, whether it moves, how
    long they have disagreed (s), the pair's velocity (m/s), and how long it has got no
    further their way while they agreed (s)."""

    plan: tuple[float, float]
    pair_dir: tuple[float, float]
    agree: bool
    moving: bool
    impatience: float
    pair_velocity: tuple[float, float]
    stalled: float


class Grip(NamedTuple):
    """Where the bar's end and the person are (map frame): the handle, the bar's angle,
    the robot's heading, the handle's velocity, the body, the bar's midpoint and the arm's
    yaw (rad)."""

    handle: tuple[float, float]
    bar_angle: float
    heading: float
    handle_velocity: tuple[float, float]
    body: tuple[float, float]
    c: tuple[float, float]
    arm_yaw: float


class Stride(NamedTuple):
    """The person's memory of the last tick: their tremor's state (N) and walking
    velocity (m/s)."""

    noise: tuple[float, float]
    walk: tuple[float, float]


class PersonStep(NamedTuple):
    """One tick of the person: the new tremor and walk, and the hand's offset from the
    body (m)."""

    noise: tuple[float, float]
    walk: tuple[float, float]
    hand: tuple[float, float]


def person_constants(
    profile: HumanProfile,
    mode: Mode,
    goal: tuple[float, float],
    geometry: PairGeometry,
    grid: OccupancyGrid,
    dt: float,
) -> PersonConstants:
    """The person's constants as floats (an int would make numba compile again)."""
    p = profile
    k = dt / p.noise_tau_s
    body = PersonBody(
        *(float(v) for v in (dt, k, p.noise_N * math.sqrt(2 * k), p.max_force_N,
          p.walk_speed_mps, p.walk_accel_mps2, p.arm_stiffness_N_per_m,
          geometry.human_radius_m + 0.08, grid.x0, grid.y0, grid.resolution_m))
    )  # fmt: skip
    temper = Temper(
        _style(p, mode),
        *(float(v) for v in (p.lead_N, p.push_N, p.dissent_fraction * p.max_force_N,
          p.patience_s)),
    )  # fmt: skip
    return PersonConstants(temper, body, (float(goal[0]), float(goal[1])))


def intent(temper: Temper, seen: Judgement, agree: bool, taper: float) -> tuple[float, float]:
    """The force (N, map frame) the person means to apply.

    Agreeing, they push gently along their own way ``plan``. Disagreeing, they add a force
    that steers the pair's velocity towards the one they want, along ``v_wanted - v_pair``
    (so a pair heading the wrong way is first held back), growing with that velocity error
    and with how long the disagreement has lasted against their patience. A leader (or a
    person whose robot is the slave) pushes their way with their lead force; a follower
    (or one whose robot is the teacher) not at all; an adversary against the pair's way
    whenever it moves. ``taper`` fades the push near the goal. Plain numbers, compiled
    with the extra ``fast``.
    """
    style, plan = temper.style, seen.plan
    if style == _ADVERSARY:
        if not seen.moving:
            return 0.0, 0.0
        return -seen.pair_dir[0] * temper.dissent, -seen.pair_dir[1] * temper.dissent
    if style == _STILL:
        return 0.0, 0.0
    if style == _LEADS:
        f = temper.lead * taper
        return plan[0] * f, plan[1] * f
    push = temper.push
    if agree:  # a gentle push; on a pair that gets no further, a firmer one, then a rest
        f = (push + (temper.dissent - push) * _effort(seen.stalled, temper.patience)) * taper
        return plan[0] * f, plan[1] * f
    level = min(1.0, seen.impatience / temper.patience)
    vx, vy = seen.pair_velocity
    ex, ey = _WANTED_SPEED * plan[0] - vx, _WANTED_SPEED * plan[1] - vy
    n = math.hypot(ex, ey)
    ux, uy = (ex / n, ey / n) if n > 1e-6 else plan
    miss = min(1.0, n / _WANTED_SPEED)  # 1 when stopped or going the wrong way
    f = (temper.dissent - push) * level * miss
    return plan[0] * push + ux * f, plan[1] * push + uy * f


def _effort(stalled: float, patience: float) -> float:
    """How much of their firm push (0 to 1) a person adds when the pair has got no further
    their way for ``stalled`` seconds: nothing for :data:`_STALL_GRACE_S`; then more and
    more over their ``patience``; held as long again; eased off over one more (the bar
    does not give: they stop pushing harder into it); a rest as long; and again."""
    x = stalled - _STALL_GRACE_S
    if x <= 0.0:
        return 0.0
    x = x % (4.0 * patience)
    if x < patience:
        return x / patience
    if x < 2.0 * patience:
        return 1.0
    if x < 3.0 * patience:
        return 3.0 - x / patience
    return 0.0


def move(
    k: PersonConstants, seen: Judgement, grip: Grip, stride: Stride, draws, grid
) -> PersonStep:
    """The tick's force (:func:`intent`, fading within 0.8 m of the goal from the pair's
    centre) and then :func:`hold_and_walk`'s hand and feet, in one call. Once the bar
    turns in line (the arm's yaw beyond :data:`IN_LINE_YAW`) they agree: the robot has
    taken up their intention, so they walk round behind it and only push gently along
    (unless they asked for the bar in line, they pass no stall then, nor do they press a
    button against it: :class:`~cocarry.humans.person.
    SimulatedPerson`). ``draws`` are this tick's standard normal samples for the tremor,
    ``grid`` the clearance (m, per cell). Plain numbers, compiled with the extra
    ``fast``."""
    goal, c = k.goal, grip.c
    taper = min(1.0, math.hypot(goal[0] - c[0], goal[1] - c[1]) / 0.8)
    agree = seen.agree or abs(grip.arm_yaw) > IN_LINE_YAW
    force = intent(k.temper, seen, agree, taper)
    return hold_and_walk(force, k.body, grip, stride, draws, grid)


def move_as_tuple(constants, seen: Judgement, grip: Grip, stride: Stride, draws, grid):
    """:func:`move` as compiled code takes it and gives it back: the constants as a
    one-row record (:func:`cocarry.jit.one_row`), the result as a plain tuple
    (:func:`cocarry.jit.as_tuple`); both cross cheaper so."""
    return as_tuple(move(constants[0], seen, grip, stride, draws, grid))


def hold_and_walk(
    force: tuple[float, float], k: PersonBody, grip: Grip, stride: Stride, draws, grid
) -> PersonStep:
    """The person's hand and feet this tick, from the force they mean (N, map frame).

    The force gets their tremor, an Ornstein-Uhlenbeck process per axis (the stride's
    ``noise``, ``draws`` this tick's standard normal samples), and is held within their
    strength. They walk to keep their place at the bar's end (the standing slot, stepped
    out of walls and obstacles along the grid's clearance gradient), within their speed
    and acceleration, and hold the hand where the arm's spring gives the force. Plain
    numbers, compiled with the extra ``fast``.
    """
    dt, rate, gain, max_force = k.dt, k.noise_rate, k.noise_gain, k.max_force
    x0, y0, res, need = k.grid_x0, k.grid_y0, k.grid_cell, k.clearance
    handle, body, walk = grip.handle, grip.body, stride.walk
    n0, n1 = stride.noise
    n0, n1 = n0 + (-n0 * rate + gain * draws[0]), n1 + (-n1 * rate + gain * draws[1])
    fx, fy = force[0] + n0, force[1] + n1
    fx, fy = _not_into(fx, fy, handle, _BAR_END_ROOM_M, k, grid)  # the bar's end at a wall
    norm = math.hypot(fx, fy)
    if norm > max_force:
        fx, fy = fx * max_force / norm, fy * max_force / norm
    # their place at the bar's end, out of walls and obstacles
    x, y = standing_slot(handle, grip.bar_angle, grip.heading)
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
    handle_v = grip.handle_velocity
    wx = handle_v[0] + _TRACK_GAIN * (x - body[0])
    wy = handle_v[1] + _TRACK_GAIN * (y - body[1])
    wx, wy = _limit(wx, wy, k.walk_speed)
    ax, ay = _limit((wx - walk[0]) / dt, (wy - walk[1]) / dt, k.walk_accel)
    walk_x, walk_y = walk[0] + ax * dt, walk[1] + ay * dt
    ahead = (body[0] + walk_x * _LOOK_AHEAD_S, body[1] + walk_y * _LOOK_AHEAD_S)
    walk_x, walk_y = _not_into(walk_x, walk_y, ahead, k.clearance, k, grid)
    hand_x, hand_y = handle[0] + fx / k.arm_stiffness, handle[1] + fy / k.arm_stiffness
    return PersonStep((n0, n1), (walk_x, walk_y), (hand_x - body[0], hand_y - body[1]))


def _not_into(
    x: float, y: float, at: tuple[float, float], room: float, k: PersonBody, grid
) -> tuple[float, float]:
    """The vector ``(x, y)`` (a walk, a push) without its part towards the nearest wall or
    obstacle, where that is nearer ``at`` than ``room`` (the grid's clearance; its
    gradient points away). Like anyone carrying something, they slide along a wall rather
    than walk into it, and do not push the bar's end on into one: a jam is no way."""
    x0, y0, res = k.grid_x0, k.grid_y0, k.grid_cell
    rows, cols = grid.shape
    col = min(max(math.floor((at[0] - x0) / res), 0), cols - 1)
    row = min(max(math.floor((at[1] - y0) / res), 0), rows - 1)
    if float(grid[row, col]) >= room:
        return x, y
    gx = float(grid[row, min(col + 1, cols - 1)] - grid[row, max(col - 1, 0)])
    gy = float(grid[min(row + 1, rows - 1), col] - grid[max(row - 1, 0), col])
    n = math.hypot(gx, gy)
    if n == 0.0:
        return x, y  # no way out to be seen from here
    gx, gy = gx / n, gy / n
    inward = x * gx + y * gy
    if inward >= 0.0:
        return x, y  # away from it already
    return x - inward * gx, y - inward * gy


_twins: list = []


def compiled_twins():
    """The compiled :func:`move_as_tuple`, or None (no numba, or compiled code off)."""
    if not jit.ENABLED:
        return None
    if not _twins:
        _twins.append(jit.compile_family([move_as_tuple]))
    return _twins[0]


def _limit(x: float, y: float, limit: float) -> tuple[float, float]:
    n = math.hypot(x, y)
    return (x, y) if n <= limit else (x * limit / n, y * limit / n)
