"""The fixed-rate loop around the PIA cycle, free of any middleware.

Each tick the runner assembles a :class:`Perception` from the latest inputs with their
time stamps (an input never received is missing: the cycle stops the robot), steps the
:class:`PIACycle` — whose watchdog stops the robot within its limits when the wrench or
the poses go stale, and whose limits bound every command exactly as in simulation — and
publishes the command (not with ``dry_run``) and its state. It measures its own loop:
``jitter`` is how late each tick starts against its schedule.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from cocarry.cycle import PIACycle
from cocarry.info import CycleInfo
from cocarry.scenarios.loader import LoadedScenario
from cocarry.types import Command, Perception, Pose2D, Twist2D, Wrench2D

_NAN = math.nan


class InputBuffer:
    """The latest value of each input and when it was measured (thread-safe)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.wrench = (_NAN, _NAN, _NAN)
        self.wrench_stamp: float | None = None
        self.robot = (_NAN, _NAN, _NAN)
        self.robot_stamp: float | None = None
        self.twist = (0.0, 0.0)
        self.human = (_NAN, _NAN)
        self.human_stamp: float | None = None
        self.handle: tuple[float, float] | None = None
        self.arm_yaw = _NAN
        self.buttons: tuple[bool, ...] = ()
        self.counts: dict[str, int] = {}

    def _count(self, name: str) -> None:
        self.counts[name] = self.counts.get(name, 0) + 1

    def set_wrench(self, stamp: float, fx: float, fy: float, tz: float) -> None:
        with self._lock:
            self.wrench, self.wrench_stamp = (fx, fy, tz), stamp
            self._count("wrench")

    def set_robot_pose(self, stamp: float, x: float, y: float, theta: float) -> None:
        with self._lock:
            self.robot, self.robot_stamp = (x, y, theta), stamp
            self._count("robot_pose")

    def set_twist(self, v: float, omega: float) -> None:
        with self._lock:
            self.twist = (v, omega)
            self._count("odom")

    def set_human_pose(self, stamp: float, x: float, y: float) -> None:
        with self._lock:
            self.human, self.human_stamp = (x, y), stamp
            self._count("human_pose")

    def set_handle(self, x: float, y: float) -> None:
        with self._lock:
            self.handle = (x, y)

    def set_arm_yaw(self, yaw: float) -> None:
        with self._lock:
            self.arm_yaw = yaw

    def set_buttons(self, buttons: tuple[bool, ...]) -> None:
        with self._lock:
            self.buttons = tuple(bool(b) for b in buttons)
            self._count("joy")

    def perception(self, now: float) -> Perception:
        """What the robot knows at ``now``; stamps say how old each part is."""
        with self._lock:
            stamps = [s for s in (self.robot_stamp, self.human_stamp) if s is not None]
            pose_stamp = min(stamps) if len(stamps) == 2 else -math.inf
            return Perception(
                t=now,
                robot=Pose2D(*self.robot),
                human=Pose2D(self.human[0], self.human[1], 0.0),
                wrench=Wrench2D(*self.wrench),
                robot_twist=Twist2D(*self.twist),
                sensor_yaw=self.arm_yaw,
                buttons=self.buttons,
                wrench_stamp=self.wrench_stamp if self.wrench_stamp is not None else -math.inf,
                pose_stamp=pose_stamp,
                handle=self.handle,
            )


class Transport(Protocol):
    """What a middleware provides: inputs into the buffer, outputs from the runner."""

    def start(self, buffer: InputBuffer) -> None:
        """Begin delivering inputs into ``buffer``."""

    def now(self) -> float:
        """The clock the input stamps use (s)."""

    def publish_command(self, command: Command) -> None:
        """Send the base command (and the grasp the arm should hold)."""

    def publish_state(self, command: Command, info: CycleInfo) -> None:
        """Send roles, intentions and forces for people and tools to see."""

    def ok(self) -> bool:
        """False once the middleware is shutting down."""

    def close(self) -> None:
        """Stop delivering and publishing."""


@dataclass
class LoopStats:
    """How the loop kept its rate: per tick lateness (ms), overruns, safe stops."""

    rate_hz: float
    lateness_ms: list[float] = field(default_factory=list)
    step_ms: list[float] = field(default_factory=list)
    overruns: int = 0
    safe_stop_ticks: int = 0

    def summary(self) -> dict[str, float | int]:
        late = np.asarray(self.lateness_ms) if self.lateness_ms else np.zeros(1)
        step = np.asarray(self.step_ms) if self.step_ms else np.zeros(1)
        return {
            "rate_hz": self.rate_hz,
            "ticks": len(self.lateness_ms),
            "jitter_median_ms": float(np.median(late)),
            "jitter_p99_ms": float(np.percentile(late, 99)),
            "jitter_max_ms": float(late.max()),
            "step_median_ms": float(np.median(step)),
            "step_p99_ms": float(np.percentile(step, 99)),
            "overruns": self.overruns,
            "safe_stop_ticks": self.safe_stop_ticks,
        }


class LiveRunner:
    """The PIA cycle at ``rate_hz`` against a transport (module doc)."""

    def __init__(
        self,
        loaded: LoadedScenario,
        transport: Transport,
        rate_hz: float = 100.0,
        dry_run: bool = False,
        sleep: Callable[[float], None] = time.sleep,
        on_tick: Callable[[Command, CycleInfo], None] | None = None,
    ) -> None:
        self.loaded = loaded
        self.transport = transport
        self.rate_hz = rate_hz
        self.dry_run = dry_run
        self.sleep = sleep
        self.on_tick = on_tick
        params = loaded.cycle_params.on_base_clock(1.0 / rate_hz)  # unless the limits say
        self.cycle = PIACycle(
            loaded.obstacles, tuple(loaded.scenario.goal), params, grid=loaded.grid
        )
        self.buffer = InputBuffer()
        self.stats = LoopStats(rate_hz)
        self._stop = threading.Event()

    def stop(self) -> None:
        self._stop.set()

    def tick(self, now: float) -> tuple[Command, CycleInfo]:
        """One tick at ``now``: perceive, decide, publish."""
        command, info = self.cycle.step(self.buffer.perception(now))
        if not self.dry_run:
            self.transport.publish_command(command)
        self.transport.publish_state(command, info)
        if info.fault:
            self.stats.safe_stop_ticks += 1
        if self.on_tick is not None:
            self.on_tick(command, info)
        return command, info

    def run(self, duration_s: float | None = None) -> LoopStats:
        """Tick at the fixed rate until ``stop()``, the transport ends or ``duration_s``."""
        period = 1.0 / self.rate_hz
        t = self.transport
        t.start(self.buffer)
        start = t.now()
        deadline = start
        try:
            while not self._stop.is_set() and t.ok():
                now = t.now()
                if duration_s is not None and now - start >= duration_s:
                    break
                self.stats.lateness_ms.append(max(0.0, now - deadline) * 1e3)
                begin = time.perf_counter()
                self.tick(now)
                self.stats.step_ms.append((time.perf_counter() - begin) * 1e3)
                deadline += period
                after = t.now()
                if after > deadline + period:  # fell more than a tick behind: skip, realign
                    self.stats.overruns += 1
                    deadline = after
                self.sleep(max(0.0, deadline - t.now()))
        finally:
            try:
                if not self.dry_run and t.ok():
                    # leave the base at rest: decelerate within the limits, then zero
                    self._brake(period)
            finally:
                t.close()
        return self.stats

    def _brake(self, period: float) -> None:
        from cocarry.control.limits import limit_twist

        v, w = self.cycle.last_command
        limits = self.loaded.cycle_params.limits
        for _ in range(int(3.0 / period)):
            if v == 0.0 and w == 0.0:
                break
            v, w = limit_twist(0.0, 0.0, v, w, period, limits, coordinated=False)
            self.transport.publish_command(Command(v, w, stopping=True, reason="bridge stopping"))
            self.sleep(period)
        self.transport.publish_command(Command(0.0, 0.0, stopping=True, reason="bridge stopped"))
