"""Fault injection: what goes wrong with sensors, the control loop, the handle and the
person, configured in a scenario's ``faults:`` list.

Each fault acts on what the robot perceives (``perceive``) or on what the person does
(``act``) during its window, ``start_s`` to ``start_s + duration_s``. Random faults draw
from the episode's generator only.

| kind | effect |
|---|---|
| `wrench_dropout` | no new wrist readings: the last is held with its old stamp |
| `wrench_nan` | the wrist reads NaN (or `value: inf`) |
| `bias_drift` | the wrist's bias grows by `rate_N_per_s` [x, y] from `start_s` on |
| `spike` | the wrist reads `force_N` along its x axis, beyond its range |
| `jitter` | the loop runs late by \\|N(0, `std_s`)\\|: the cycle's clock jitters |
| `latency` | every reading reaches the cycle `delay_s` late |
| (random) | `wrench_dropout` with `rate_per_s`: dropouts of `duration_s` start at random |
| `pose_dropout` | no new motion-capture poses: the last ones are held with their old stamp |
| `button_stuck` | `button` (1-5) reads pressed |
| `button_bounce` | `button` toggles every `period_s` |
| `let_go` | the person lets go of the bar |
| `over_force` | the person pulls back with `force_N`, past any safety limit |
"""

from __future__ import annotations

import collections
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from cocarry.sim.world import HumanAction, WorldState
from cocarry.types import Perception, Wrench2D

KINDS = (
    "wrench_dropout",
    "wrench_nan",
    "bias_drift",
    "spike",
    "jitter",
    "latency",
    "pose_dropout",
    "button_stuck",
    "button_bounce",
    "let_go",
    "over_force",
)


@dataclass(frozen=True)
class Fault:
    kind: str
    start_s: float = 0.0
    duration_s: float = math.inf
    rate_per_s: float = 0.0
    value: str = "nan"
    rate_N_per_s: tuple[float, float] = (0.0, 0.0)
    force_N: float = 300.0
    std_s: float = 0.005
    delay_s: float = 0.05
    button: int = 3
    period_s: float = 0.1

    def active(self, t: float) -> bool:
        return self.start_s <= t < self.start_s + self.duration_s


class FaultInjector:
    """Applies ``faults`` tick by tick; keeps what it needs to hold old readings."""

    def __init__(self, faults: Sequence[Fault], rng: np.random.Generator, dt: float) -> None:
        self.faults = tuple(faults)
        self._rng = rng
        self._dt = dt
        self._held_wrench: tuple[Wrench2D, float | None] | None = None
        self._held_pose: Perception | None = None
        self._queue: collections.deque[Perception] = collections.deque()
        self._random_until = -math.inf

    def _dropping_wrench(self, t: float) -> bool:
        for f in self.faults:
            if f.kind != "wrench_dropout":
                continue
            if f.rate_per_s > 0:
                if t < self._random_until:
                    return True
                if self._rng.random() < f.rate_per_s * self._dt:
                    self._random_until = t + f.duration_s
                    return True
            elif f.active(t):
                return True
        return False

    def perceive(self, p: Perception) -> Perception:
        """What the cycle gets instead of ``p``."""
        if not self.faults:
            return p
        t = p.t
        if self._dropping_wrench(t) and self._held_wrench is not None:
            p = replace(p, wrench=self._held_wrench[0], wrench_stamp=self._held_wrench[1])
        self._held_wrench = (p.wrench, p.wrench_stamp)
        for f in self.faults:
            if f.kind == "pose_dropout" and f.active(t) and self._held_pose is not None:
                h = self._held_pose
                p = replace(
                    p,
                    robot=h.robot,
                    human=h.human,
                    handle=h.handle,
                    robot_twist=h.robot_twist,
                    pose_stamp=h.pose_stamp,
                )
        self._held_pose = p
        w = p.wrench
        for f in self.faults:
            if not f.active(t) and f.kind != "bias_drift":
                continue
            if f.kind == "wrench_nan":
                bad = math.inf if f.value == "inf" else math.nan
                w = Wrench2D(bad, w.fy, w.tz)
            elif f.kind == "bias_drift" and t >= f.start_s:
                k = min(t, f.start_s + f.duration_s) - f.start_s
                w = Wrench2D(w.fx + f.rate_N_per_s[0] * k, w.fy + f.rate_N_per_s[1] * k, w.tz)
            elif f.kind == "spike":
                w = Wrench2D(f.force_N, w.fy, w.tz)
            elif f.kind in ("button_stuck", "button_bounce"):
                buttons = list(p.buttons) + [False] * max(0, f.button - len(p.buttons))
                on = (
                    True if f.kind == "button_stuck" else int((t - f.start_s) / f.period_s) % 2 == 0
                )
                buttons[f.button - 1] = on
                p = replace(p, buttons=tuple(buttons))
            elif f.kind == "jitter":
                p = replace(p, t=t + abs(float(self._rng.normal(0.0, f.std_s))))
        p = replace(p, wrench=w)
        latency = max(
            (f.delay_s for f in self.faults if f.kind == "latency" and f.active(t)), default=0.0
        )
        self._queue.append(p)
        while self._queue and self._queue[0].t < t - latency - 1e-9:
            self._queue.popleft()
        delayed = self._queue[0]
        return replace(delayed, t=p.t) if latency else p

    def act(self, action: HumanAction, state: WorldState) -> HumanAction:
        """What the person does instead of ``action``."""
        t = state.t
        for f in self.faults:
            if not f.active(t):
                continue
            if f.kind == "let_go":
                action = replace(action, grip=False)
            elif f.kind == "over_force":
                # pull the bar's end back, against the robot's heading, with force_N
                th = state.robot.theta
                action = replace(
                    action, force=(-f.force_N * math.cos(th), -f.force_N * math.sin(th))
                )
        return action


def faults_from(specs: Sequence[Any]) -> list[Fault]:
    """Faults from the scenario's validated ``faults`` entries."""
    out = []
    for spec in specs:
        data = spec.model_dump()
        if data.get("rate_N_per_s") is not None:
            data["rate_N_per_s"] = tuple(data["rate_N_per_s"])
        out.append(Fault(**{k: v for k, v in data.items() if v is not None}))
    return out
