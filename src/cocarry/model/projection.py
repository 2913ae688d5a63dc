"""Projections: where each option's desired force takes the pair (situation awareness, level 3).

Each option (no explicit intention, or one of the active ones) is rolled ``horizon_s``
ahead through the same controller and limits the robot uses and a kinematic model of the
pair: the robot as a unicycle, frame C rigidly at ``c_offset`` in the robot frame, the
person's force held constant in the map frame (they keep pulling the way they pull now).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from typing import NamedTuple, overload

from cocarry.control.action import command_from_force
from cocarry.control.pd import PDState
from cocarry.model.awareness import desired_force_xy
from cocarry.model.intention import implicit_intention_xy, rotate_xy
from cocarry.params import ControllerParams, LimitParams
from cocarry.types import Projection

# (robot x, y, theta) -> (F_E^norm in C, goal force in C)
EnvForce = Callable[[float, float, float], tuple[tuple[float, float], tuple[float, float]]]


class RolloutStart(NamedTuple):
    """Where a rollout starts: the robot's pose ``(x, y, θ)`` and twist ``(v, ω)``, the
    controller's state and the person's force (map frame, held constant)."""

    robot: tuple[float, float, float]
    twist: tuple[float, float]
    pd_state: PDState
    human_force_map: tuple[float, float]


class RolloutRule(NamedTuple):
    """How a rollout goes: frame C's origin and the controller's steering point (robot
    frame), eq 14's weights, the controller and limits, the horizon and its step (s)."""

    c_offset: tuple[float, float]
    pivot: tuple[float, float]
    weights: tuple[float, float]
    f_max: float
    controller: ControllerParams
    limits: LimitParams
    horizon_s: float
    dt_s: float


def project(option: str, start: RolloutStart, env_force: EnvForce, rule: RolloutRule) -> Projection:
    """Roll one option forward through ``env_force`` and return the path of frame C."""
    robot, twist, pd_state, human_force_map = start
    c_offset, pivot, weights, f_max, controller, limits, horizon_s, dt_s = rule
    x, y, th = robot
    v, omega = twist
    w_e, w_h = weights
    state = pd_state
    path = []
    steps = max(1, round(horizon_s / dt_s))
    for _ in range(steps):
        (ex, ey), (gx, gy) = env_force(x, y, th)
        hx, hy = rotate_xy(human_force_map[0], human_force_map[1], -th)
        i_im = implicit_intention_xy(hx, hy, gx, gy)
        fx, fy = desired_force_xy(ex, ey, hx, hy, i_im, w_e, w_h)
        v, omega, state, _, _ = command_from_force(
            fx, fy, state, v, omega, dt_s, f_max, controller, limits, pivot
        )
        # exact unicycle step
        if abs(omega) > 1e-9:
            x += v / omega * (math.sin(th + omega * dt_s) - math.sin(th))
            y -= v / omega * (math.cos(th + omega * dt_s) - math.cos(th))
        else:
            x += v * dt_s * math.cos(th)
            y += v * dt_s * math.sin(th)
        th += omega * dt_s
        ox, oy = rotate_xy(c_offset[0], c_offset[1], th)
        path.append((x + ox, y + oy, th))
    return Projection(option=option, dt_s=dt_s, path=tuple(path))


class LazyProjections(Sequence[Projection]):
    """The projections of one tick, rolled out the first time they are looked at.

    The cycle's decision does not read its projections (the roles come from the forces,
    eqs 11-15); people and viewers do. ``make`` has the tick's inputs bound, so the
    projections are the same whenever they are read, and a batch run that never reads
    them does not pay for them. Behaves as a tuple (equality, indexing, pickling).
    """

    __slots__ = ("_items", "_make")

    def __init__(self, make: Callable[[], tuple[Projection, ...]]) -> None:
        self._make: Callable[[], tuple[Projection, ...]] | None = make
        self._items: tuple[Projection, ...] | None = None

    def _get(self) -> tuple[Projection, ...]:
        if self._items is None:
            assert self._make is not None
            self._items = tuple(self._make())
            self._make = None  # drop the bound inputs (and the cycle they point to)
        return self._items

    def __len__(self) -> int:
        return len(self._get())

    @overload
    def __getitem__(self, index: int) -> Projection: ...
    @overload
    def __getitem__(self, index: slice) -> tuple[Projection, ...]: ...
    def __getitem__(self, index):
        return self._get()[index]

    def __iter__(self) -> Iterator[Projection]:
        return iter(self._get())

    def __eq__(self, other: object) -> bool:
        if isinstance(other, LazyProjections | tuple):
            return self._get() == tuple(other)
        return NotImplemented

    def __hash__(self) -> int:
        return hash(self._get())

    def __repr__(self) -> str:
        return repr(self._get()) if self._items is not None else "LazyProjections(<not rolled out>)"

    def __reduce__(self):
        return (tuple, (self._get(),))
