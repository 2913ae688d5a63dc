"""One tick of perception, awareness and action on plain numbers in named tuples.

:func:`decide` is the cycle's arithmetic for one control period, in the cycle's order,
written so that numba compiles it as it stands (:mod:`cocarry.jit`): what stays while the
environment does comes in as :class:`TickConstants`, this tick's readings as
:class:`TickInputs`, the cycle's memory of the last tick as :class:`TickMemory`, and out
comes a :class:`TickResult`. Named tuples cost what plain tuples cost inside compiled
code; the result crosses back into Python as a plain tuple (:func:`decide_as_tuple`) and
is named again there, because numba builds a named tuple through its Python constructor
(measured in ``docs/architecture.md``).
"""

from __future__ import annotations

import math
from typing import NamedTuple

from cocarry.control.action import Drive, DriveRule, DriveState, drive
from cocarry.control.limits import limit_twist_xy
from cocarry.control.monitor import GridClearance
from cocarry.jit import as_tuple
from cocarry.model.awareness import desired_force_xy, human_contribution_xy
from cocarry.model.intention import implicit_intention_xy
from cocarry.model.pair import XY, Body, PairAt, Steering, WristReading, sense
from cocarry.model.roles import ModeId, RoleNumbers, RolePair, classify_numbers, update_numbers
from cocarry.params import ForceNumbers


class RoleRule(NamedTuple):
    """How Section V's rule is applied: the robot's mode and the thresholds."""

    mode: int  # a ModeId
    weak_force: float  # N
    collaborative_cos: float
    adversarial_cos: float
    min_dwell_s: float
    adversarial_gain: float  # w_E's factor against an adversarial human


class GoalTest(NamedTuple):
    """When the pair has arrived (see :func:`at_goal`)."""

    goal: XY
    tolerance: float
    settle_radius: float
    settle_force: float
    settle_s: float


class GridFrame(NamedTuple):
    """The clearance grid's lower-left corner and cell (m); the array comes apart."""

    x0: float
    y0: float
    cell: float


class TickConstants(NamedTuple):
    """What :func:`decide` takes that stays while the environment (eq 12) does."""

    body: Body  # of the environment's formation
    steering: Steering
    force: ForceNumbers
    roles: RoleRule
    goal_test: GoalTest
    drive: DriveRule
    grid: GridFrame


class Explicit(NamedTuple):
    """The explicit intentions that change the roles, active or not."""

    take_control: bool
    narrow_passage: bool
    to_goal_in_line: bool  # the narrow passage's sub-goal is the goal: it arrives in line


class TickInputs(NamedTuple):
    """This tick: the time, where the pair is (map frame), the waypoint, what the wrist
    reads (eqs 8-10: the base's twist and its rate, the sensor frame's yaw to the base,
    the force in the sensor frame) and eq 14's weights. One level: made every tick."""

    t: float
    dt: float
    pose: tuple[float, float, float]  # the base (x, y, θ)
    c: XY  # frame C's origin
    human: XY
    waypoint: XY
    twist: XY  # (v, ω)
    accel: XY
    sensor_yaw: float
    wrench: XY
    weights: XY  # (w_E, w_h)


class TickMemory(NamedTuple):
    """What the cycle remembers of the last tick."""

    roles: RoleNumbers
    settled_since: float  # since when resting near the goal (NaN: not)
    goal_reached: bool
    pd: tuple[float, float, float, float, bool]  # the PD's state
    previous: XY  # the last command (v, ω)


class TickResult(NamedTuple):
    """What one tick computed: forces in frame C (N), the roles, eq 14's terms, the
    goal test and the command (the :class:`~cocarry.control.action.Drive`'s fields).
    Flat, with vectors as pairs: it crosses into Python, where a nested named tuple would
    have to be named again."""

    f_rep: XY
    f_goal: XY
    f_env: XY
    f_h_raw_norm: float  # |f_h| before saturation, for the safety limit
    f_h: XY
    cos_phi: float
    suggested: int  # the RolePair this tick alone suggests
    roles: RoleNumbers  # after the dwell rule (from compiled code: a tuple of its layout)
    i_im: float
    w_e: float
    w_h: float
    f_des: XY
    f_human: XY  # F_H, eq 13
    arrived: bool
    settled_since: float
    v: float  # the command (m/s, rad/s)
    omega: float
    pd: tuple[float, float, float, float]  # the PD's new error and its rate, x and y
    effort: XY  # the PD's output (N)
    monitor_scale: float  # the collision monitor's factor: 1 when it did nothing
    monitor_slid: bool  # it stopped the command but kept its turn or its drive alone


def decide(
    k: TickConstants,
    explicit: Explicit,
    obstacles,
    clearance,
    discs,
    now: TickInputs,
    memory: TickMemory,
) -> TickResult:
    """One tick of perception, awareness and action, in the cycle's order.

    ``k``, ``explicit`` (the intentions that change the roles), ``obstacles``, the grid's
    ``clearance`` and the virtual obstacles ``discs`` stay while the environment does.
    In order: :func:`~cocarry.model.pair.sense` (eqs 2-10); the roles
    (:func:`~cocarry.model.roles.classify_numbers`, then the dwell rule of
    :func:`~cocarry.model.roles.update_numbers`); the implicit intention and the desired
    force (eqs 11, 13-15: ``w_E`` times the adversarial gain and no potentiation against
    an adversarial human, no human term for the teacher); the goal test (:func:`at_goal`,
    unless reached or a narrow passage short of the goal is on); then, unless at the goal,
    :func:`~cocarry.control.action.drive` on the desired force (the collision monitor
    reads ``clearance`` first), and at the goal the quickest coordinated stop.
    """
    rule = k.roles
    at = PairAt(now.pose, now.c, now.human)
    wrist = WristReading(now.twist, now.accel, now.sensor_yaw, now.wrench)
    sensed = sense(obstacles, discs, at, now.waypoint, wrist, k.body, k.steering, k.force)
    thresholds = (rule.weak_force, rule.collaborative_cos, rule.adversarial_cos)
    suggested, immediate = classify_numbers(
        rule.mode,
        explicit.take_control,
        explicit.narrow_passage,
        sensed.f_h_norm,
        sensed.cos_phi,
        thresholds,
    )
    roles = update_numbers(memory.roles, suggested, immediate, now.t, rule.min_dwell_s)
    w_e, w_h = now.weights
    hx, hy = sensed.f_h
    ex, ey = sensed.f_env
    i_im = implicit_intention_xy(hx, hy, sensed.f_goal[0], sensed.f_goal[1])
    if roles.current == RolePair.OPPOSED:  # situation D: the robot favours the task
        w_e *= rule.adversarial_gain
        i_im = 0.0
    if rule.mode == ModeId.TEACHER:  # the human's force is no input
        f_des = desired_force_xy(ex, ey, 0.0, 0.0, i_im, w_e, w_h)
    else:
        f_des = desired_force_xy(ex, ey, hx, hy, i_im, w_e, w_h)
    f_human = human_contribution_xy(hx, hy, i_im)
    arrived = False
    settled_since = memory.settled_since
    if not memory.goal_reached and (not explicit.narrow_passage or explicit.to_goal_in_line):
        arrived, settled_since = at_goal(now.t, at.c, f_des, k.goal_test, settled_since)
    previous, limits = memory.previous, k.drive.limits
    if memory.goal_reached or arrived:
        v, omega = limit_twist_xy(0.0, 0.0, previous[0], previous[1], now.dt, limits, True)
        command = Drive(v, omega, (0.0, 0.0, 0.0, 0.0), (0.0, 0.0), 1.0, False)
    else:
        grid = GridClearance(clearance, k.grid.x0, k.grid.y0, k.grid.cell)
        state = DriveState(memory.pd, previous, now.dt)
        pivot, f_max = k.steering.point, k.force.f_max
        command = drive(f_des, state, k.drive, pivot, f_max, obstacles, grid, at, k.body)
    return TickResult(
        sensed.f_rep, sensed.f_goal, sensed.f_env, sensed.f_h_raw_norm, sensed.f_h,
        sensed.cos_phi, suggested, roles, i_im, w_e, w_h, f_des, f_human, arrived,
        settled_since, command.v, command.omega, command.pd, command.effort, command.scale,
        command.slid,
    )  # fmt: skip


def decide_as_tuple(
    constants, explicit: Explicit, obstacles, clearance, discs, now: TickInputs, memory: TickMemory
):
    """:func:`decide` as compiled code takes it and gives it back: the constants as a
    one-row record (:func:`cocarry.jit.one_row`, read as the named tuple), the result as a
    plain tuple of the same layout (the caller names it again with ``tuple.__new__``). Both
    cross between Python and compiled code several times cheaper so
    (``docs/architecture.md``)."""
    return as_tuple(decide(constants[0], explicit, obstacles, clearance, discs, now, memory))


def at_goal(t: float, c: XY, f_des: XY, test: GoalTest, settled_since: float) -> tuple[bool, float]:
    """Within the goal tolerance, or settled in the equilibrium just short of it, and
    since when the pair has rested (NaN: it has not).

    The paper notes that obstacles near the goal move the pair's equilibrium to some
    distance short of it; resting there (``|F_Des|`` under the settle force for the
    settle time) within the settle radius counts as arriving.
    """
    goal = test.goal
    dist = math.hypot(goal[0] - c[0], goal[1] - c[1])
    if dist < test.tolerance:
        return True, settled_since
    if dist < test.settle_radius and math.hypot(f_des[0], f_des[1]) < test.settle_force:
        if math.isnan(settled_since):
            settled_since = t
        return t - settled_since >= test.settle_s, settled_since
    return False, math.nan
