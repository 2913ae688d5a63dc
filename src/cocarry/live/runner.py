"""The fixed-rate loop around the PIA cycle, free of any middleware.

Each tick the runner assembles a :class:`Perception` from the latest inputs with their
time stamps (an input never received is missing: the cycle stops the robot), steps the
:class:`PIACycle` — whose watchdog stops the robot within its limits when the wrench or
the poses go stale, and whose limits bound every command exactly as in simulation — and
publishes the command (not with ``dry_run``) and its state. It measures its own loop:
``jitter`` is how late each tick starts against its schedule, ``period`` the time from one
tick's start to the next; once a second it hands the transport a :class:`LoopHealth`
(ROS 2 publishes it as ``/diagnostics``). A clock that does not advance (``/clock`` of a
paused simulator) is not ticked on: the tick waits for time to move.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from cocarry import jit
from cocarry.cycle import PIACycle
from cocarry.errors import CocarryError
from cocarry.info import CycleInfo
from cocarry.scenarios.loader import LoadedScenario
from cocarry.types import Command, Perception, Pose2D, Twist2D, Wrench2D

_NAN = math.nan
INPUTS = ("wrench", "robot_pose", "human_pose", "odom", "arm_yaw", "handle_pose", "joy", "goal")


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
        self.goal: tuple[float, float, str] | None = None  # a new goal (x, y, frame), untaken
        self.counts: dict[str, int] = {}
        self.arrived: dict[str, float] = {}  # input → when its last message came (monotonic)

    def _count(self, name: str) -> None:
        self.counts[name] = self.counts.get(name, 0) + 1
        self.arrived[name] = time.monotonic()

    def ages(self) -> dict[str, float | None]:
        """Seconds since each input's last message arrived (None: never)."""
        now = time.monotonic()
        with self._lock:
            return {
                name: now - self.arrived[name] if name in self.arrived else None for name in INPUTS
            }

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
            self._count("handle_pose")

    def set_arm_yaw(self, yaw: float) -> None:
        with self._lock:
            self.arm_yaw = yaw
            self._count("arm_yaw")

    def set_buttons(self, buttons: tuple[bool, ...]) -> None:
        with self._lock:
            self.buttons = tuple(bool(b) for b in buttons)
            self._count("joy")

    def set_goal(self, x: float, y: float, frame: str) -> None:
        with self._lock:
            self.goal = (x, y, frame)
            self._count("goal")

    def take_goal(self) -> tuple[float, float, str] | None:
        """The goal that came since the last call, once (None: none came)."""
        with self._lock:
            goal, self.goal = self.goal, None
            return goal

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

    def publish_state(self, command: Command, info: CycleInfo, wrench_stamp: float) -> None:
        """Send roles, intentions and forces for people and tools to see (and the stamp of
        the wrench the tick used)."""

    def publish_health(self, health: LoopHealth) -> None:
        """Send how the loop keeps up and how old each input is (once a second)."""

    def ok(self) -> bool:
        """False once the middleware is shutting down."""

    def close(self) -> None:
        """Stop delivering and publishing."""


def percentiles(values: list[float]) -> tuple[float, float]:
    """Median and 99th percentile (0 of nothing)."""
    a = np.asarray(values) if values else np.zeros(1)
    return float(np.median(a)), float(np.percentile(a, 99))


@dataclass
class LoopStats:
    """How the loop kept its rate: per tick lateness, period and step (ms), overruns (ticks
    more than a period behind), safe stops, and ticks waited for a clock that stood still."""

    rate_hz: float
    lateness_ms: list[float] = field(default_factory=list)
    step_ms: list[float] = field(default_factory=list)
    period_ms: list[float] = field(default_factory=list)
    overruns: int = 0
    safe_stop_ticks: int = 0
    clock_waits: int = 0

    def summary(self) -> dict[str, float | int]:
        late_median, late_p99 = percentiles(self.lateness_ms)
        step_median, step_p99 = percentiles(self.step_ms)
        period_median, period_p99 = percentiles(self.period_ms)
        return {
            "rate_hz": self.rate_hz,
            "ticks": len(self.lateness_ms),
            "jitter_median_ms": late_median,
            "jitter_p99_ms": late_p99,
            "jitter_max_ms": max(self.lateness_ms, default=0.0),
            "period_median_ms": period_median,
            "period_p99_ms": period_p99,
            "step_median_ms": step_median,
            "step_p99_ms": step_p99,
            "overruns": self.overruns,
            "safe_stop_ticks": self.safe_stop_ticks,
            "clock_waits": self.clock_waits,
        }


@dataclass(frozen=True)
class LoopHealth:
    """The loop over the last second, for a lab's diagnostics: what it achieved, how late,
    how old each input is, and why it stops the robot (``fault``, empty when it does not)."""

    rate_hz: float  # the configured rate
    achieved_hz: float  # ticks in the last second
    late_ticks: int  # of those, more than a period behind their schedule
    jitter_p99_ms: float
    step_p99_ms: float
    input_age_s: dict[str, float | None]  # since each input's last message (None: never)
    fault: str
    safe_stop_ticks: int  # since the start
    ticks: int  # since the start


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
        say: Callable[[str], None] = lambda text: None,
        map_frame: str = "map",
    ) -> None:
        self.loaded = loaded
        self.transport = transport
        self.rate_hz = rate_hz
        self.dry_run = dry_run
        self.sleep = sleep
        self.on_tick = on_tick
        self.say = say
        self.map_frame = map_frame
        self.params = loaded.cycle_params.on_base_clock(1.0 / rate_hz)  # unless limits say
        self.cycle = PIACycle(
            loaded.obstacles, tuple(loaded.scenario.goal), self.params, grid=loaded.grid
        )
        self.buffer = InputBuffer()
        self.stats = LoopStats(rate_hz)
        self._stop = threading.Event()
        self._fault = "no tick yet"
        self._second: list[float] = []  # the lateness (ms) of this second's ticks

    def health(self) -> LoopHealth:
        """The loop over the last second (see :class:`LoopHealth`)."""
        s, second = self.stats, self._second
        period_ms = 1e3 / self.rate_hz
        return LoopHealth(
            rate_hz=self.rate_hz,
            achieved_hz=float(len(second)),
            late_ticks=sum(1 for late_ms in second if late_ms > period_ms),
            jitter_p99_ms=percentiles(second)[1],
            step_p99_ms=percentiles(s.step_ms[-len(second) :] if second else [])[1],
            input_age_s=self.buffer.ages(),
            fault=self._fault,
            safe_stop_ticks=s.safe_stop_ticks,
            ticks=len(s.lateness_ms),
        )

    def stop(self) -> None:
        self._stop.set()

    def retarget(self) -> None:
        """Take a new task goal from the goal topic, if one came: a fresh cycle for it,
        only while the robot is at rest (a cycle starts from rest; stop the robot first),
        and only a goal in the map's frame that the pair can stand on (else it is refused
        and the old one kept). Either way :attr:`say` tells why."""
        taken = self.buffer.take_goal()
        if taken is None:
            return
        goal, frame = taken[:2], taken[2]
        where = f"({goal[0]:.2f}, {goal[1]:.2f})"
        if frame not in ("", self.map_frame):
            self.say(f"goal {where} in frame {frame!r} ignored: goals are in {self.map_frame!r}")
            return
        x0, y0, x1, y1 = self.loaded.obstacles.bounds
        if not (x0 <= goal[0] <= x1 and y0 <= goal[1] <= y1):  # NaN too
            extent = f"x {x0:g} to {x1:g} m, y {y0:g} to {y1:g} m"
            self.say(f"goal {where} ignored: outside the map ({extent})")
            return
        if self.cycle.last_command != (0.0, 0.0):
            self.say(f"goal {where} ignored: the robot is moving (stop it, then send it again)")
            return
        try:
            cycle = PIACycle(self.loaded.obstacles, goal, self.params, grid=self.loaded.grid)
        except CocarryError as err:
            self.say(f"goal {where} refused, the goal stays {self.cycle.goal}: {err}")
            return
        self.cycle = cycle
        self.say(f"new goal {where}")

    def tick(self, now: float) -> tuple[Command, CycleInfo]:
        """One tick at ``now``: a new goal if one came, perceive, decide, publish."""
        self.retarget()
        perception = self.buffer.perception(now)
        command, info = self.cycle.step(perception)
        if not self.dry_run:
            self.transport.publish_command(command)
        self.transport.publish_state(command, info, perception.wrench_stamp)
        self._fault = info.fault
        if info.fault:
            self.stats.safe_stop_ticks += 1
        if self.on_tick is not None:
            self.on_tick(command, info)
        return command, info

    def run(self, duration_s: float | None = None) -> LoopStats:
        """Tick at the fixed rate until ``stop()``, the transport ends or ``duration_s``."""
        period = 1.0 / self.rate_hz
        t = self.transport
        jit.settle()  # no full collection of the set-up's objects inside the loop (jit.settle)
        t.start(self.buffer)
        start = t.now()
        deadline, last, next_health = start, -math.inf, start + 1.0
        try:
            while not self._stop.is_set() and t.ok():
                now = t.now()
                if duration_s is not None and now - start >= duration_s:
                    break
                if now <= last:  # the clock stands still (a paused /clock): wait for it
                    self.stats.clock_waits += 1
                    self.sleep(period)
                    continue
                lateness_ms = max(0.0, now - deadline) * 1e3
                self.stats.lateness_ms.append(lateness_ms)
                self._second.append(lateness_ms)
                if last > -math.inf:
                    self.stats.period_ms.append((now - last) * 1e3)
                last = now
                begin = time.perf_counter()
                self.tick(now)
                self.stats.step_ms.append((time.perf_counter() - begin) * 1e3)
                if now >= next_health:  # once a second of the transport's clock
                    t.publish_health(self.health())
                    self._second, next_health = [], now + 1.0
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
