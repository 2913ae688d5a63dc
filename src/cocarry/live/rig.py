"""The loop-back rig: the simulator's world, person and sensor over ROS topics, in real time.

It stands where a robot would: each control period it lets the simulated person act,
publishes what the robot's sensors read (wrench, poses, odometry, the arm's yaw, the
handle's buttons) stamped with the middleware's clock, and moves the world under the last
``cmd_vel`` (and grasp) the bridge sent — nothing if none has come. The bridge's state
messages carry its cycle's per-tick record; the rig joins them to its own physical
record, so the episode it writes (``episode.json``, ``trace.csv``, ``trajectory.png``)
has the same fields as ``cocarry simulate``'s, ``cmd_vel.csv`` holds every command as
received, and ``rig.json`` the loop's input-to-command latency: from the rig publishing a
wrench to the first state of the bridge that used it (published right after its command).
``kill_wrench_at`` stops the wrench publisher at that simulated time, as if its driver died.

The middleware is a :class:`RigLink`: ``cocarry.live.ros1.Ros1RigLink`` or
``cocarry.live.ros2.Ros2RigLink``. With ROS 2's ``use_sim_time`` the rig's clock is
``/clock``: the seconds since the rig began while it waits for the bridge, then that wait
plus the episode's simulated time.
"""

from __future__ import annotations

import csv
import io
import json
import threading
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any, Protocol

from cocarry import jit
from cocarry.events import parse
from cocarry.experiments.episode.loop import Episode
from cocarry.experiments.episode.result import EpisodeResult
from cocarry.experiments.reports.outputs import write_episode
from cocarry.files import write_atomic
from cocarry.humans.profiles import HumanProfile
from cocarry.live import messages
from cocarry.live.config import LiveConfig
from cocarry.live.runner import percentiles
from cocarry.scenarios.loader import LoadedScenario
from cocarry.types import Command, Formation


class _BridgeRow:
    """The bridge's record of one tick, standing in for a ``CycleInfo`` in the episode."""

    route = None  # the bridge keeps its route to itself

    def __init__(self, row: dict[str, Any], events: list[str]) -> None:
        self._row = row
        self.events = tuple(parse(text) for text in events)  # the bridge sends their texts
        self.goal_reached = row.get("goal_reached") in (True, "True")

    def row(self) -> dict[str, Any]:
        return dict(self._row)


MessageMaker = Callable[[dict, Any], Any]  # (message classes, stamp) → message


class RigLink(Protocol):
    """What a middleware gives the rig."""

    def start(self, rig: Rig) -> None:
        """Deliver the bridge's messages to ``rig.on_command``, ``on_formation``, ``on_state``."""

    def publish_map(self, grid: Any) -> None:
        """Serve the scenario's map (latched / transient-local)."""

    def publish_inputs(self, inputs: dict[str, MessageMaker], clock_s: float) -> float:
        """Publish the sensors' messages, stamped now (``clock_s`` under simulated time);
        the stamp in seconds, as the bridge will read it."""

    def stop_wrench(self) -> None:
        """The wrench publisher goes away, as a dead driver's does."""

    def close(self) -> None:
        """Leave the middleware."""


class Rig:
    """One episode of the simulated world, served over a :class:`RigLink` (module doc)."""

    def __init__(
        self,
        loaded: LoadedScenario,
        profile: HumanProfile,
        seed: int,
        config: LiveConfig,
        link: RigLink,
        kill_wrench_at: float | None = None,
    ) -> None:
        self.loaded = loaded
        self.config = config
        self.link = link
        self.kill_wrench_at = kill_wrench_at
        self.episode = Episode(loaded, profile, seed)
        self._lock = threading.Lock()
        self._command = Command(0.0, 0.0, loaded.formation)
        self._formation = loaded.formation
        self._bridge_row: dict[str, Any] | None = None
        self._bridge_events: list[str] = []
        self.received: list[tuple[float, float, float, float]] = []  # wall, sim t, v, omega
        self._sent: dict[float, float] = {}  # wrench stamp (s) → when published (monotonic)
        self.latency_ms: list[float] = []
        self.last_wrench_stamp: float | None = None  # s, the middleware's clock
        self._began = time.monotonic()
        self._waited: float | None = None  # s waited for the bridge (the clock's offset)
        link.start(self)

    # --- from the bridge (the link's threads) ---------------------------------------------

    def on_command(self, v: float, omega: float) -> None:
        with self._lock:
            self._command = Command(v, omega, self._formation)
            self.received.append((time.time(), self.episode.state.t, v, omega))

    def on_formation(self, text: str) -> None:
        try:
            formation = Formation(text)
        except ValueError:
            return
        with self._lock:
            self._formation = formation
            self._command = Command(self._command.v, self._command.omega, formation)

    def on_state(self, text: str) -> None:
        try:
            data = json.loads(text)
        except ValueError:
            return
        arrived = time.monotonic()
        row = data.get("row")
        with self._lock:
            if isinstance(row, dict):
                self._bridge_row = row
            self._bridge_events.extend(data.get("events", []))
            stamp = data.get("wrench_stamp")
            sent = self._sent.pop(stamp, None)
            if sent is not None:  # the first state from this wrench: the loop's latency
                self.latency_ms.append((arrived - sent) * 1e3)
                for older in [s for s in self._sent if s < stamp]:  # never to be used
                    del self._sent[older]

    # --- to the bridge --------------------------------------------------------------------

    def _publish_inputs(self, p, state) -> None:
        frames = self.config.frames
        inputs: dict[str, MessageMaker] = {
            "robot_pose": lambda m, st: messages.pose(
                m, st, frames.map, p.robot.x, p.robot.y, p.robot.theta
            ),
            "human_pose": lambda m, st: messages.pose(m, st, frames.map, p.human.x, p.human.y),
            "handle_pose": lambda m, st: messages.pose(
                m, st, frames.map, state.handle[0], state.handle[1]
            ),
            "odom": lambda m, st: messages.odometry(m, st, frames.map, frames.base, p.robot_twist),
            "arm_yaw": lambda m, st: m["Float64"](data=float(p.sensor_yaw)),
            "joy": lambda m, st: messages.joy(m, st, frames.base, p.buttons),
        }
        alive = self.kill_wrench_at is None or state.t < self.kill_wrench_at
        if alive:
            inputs["wrench"] = lambda m, st: messages.wrench(m, st, "wrist_ft_link", p.wrench)
        else:
            self.link.stop_wrench()
        stamp_s = self.link.publish_inputs(inputs, self._clock(state.t))
        if alive:
            self.last_wrench_stamp = stamp_s
            with self._lock:
                self._sent[stamp_s] = time.monotonic()

    def _clock(self, sim_t: float) -> float:
        """The rig's clock (s): while it waits for the bridge, the time since it began;
        then that wait plus the simulated time (module doc)."""
        if self._waited is None:
            return time.monotonic() - self._began
        return self._waited + sim_t

    # --- the episode ----------------------------------------------------------------------

    def wait_for_bridge(self, timeout_s: float = 30.0) -> None:
        """Publish inputs until the bridge answers with a state (it needs them to start)."""
        ep = self.episode
        deadline = time.monotonic() + timeout_s
        p = self._first = ep.perceive()  # the world holds still until the bridge is there
        while self._bridge_row is None or self._bridge_row.get("fault"):
            if time.monotonic() > deadline:
                raise TimeoutError(
                    f"the bridge did not answer within {timeout_s:.0f} s (is `cocarry live` "
                    "running with the same configuration?)"
                )
            self._publish_inputs(p, ep.state)
            time.sleep(0.01)
        with self._lock:
            self._bridge_events.clear()
            self._sent.clear()
            self.latency_ms.clear()
        self._waited = time.monotonic() - self._began

    def run(self, progress=None) -> EpisodeResult:
        """The episode in real time, the bridge deciding; the result as ``simulate``'s."""
        ep = self.episode
        s = self.loaded.scenario
        dt = self.loaded.sim_params.dt
        # no full collection of the set-up's objects inside the loop (jit.settle); before
        # the bridge is waited for, which starts its ticks at once
        jit.settle()
        self.link.publish_map(self.loaded.grid)
        self.wait_for_bridge()
        start = time.monotonic()
        while True:
            state = ep.state
            p = self._first if ep.tick == 0 else ep.perceive()
            self._publish_inputs(p, state)
            with self._lock:
                command = self._command
                row = dict(self._bridge_row or {})
                events, self._bridge_events = self._bridge_events, []
            row["t"] = state.t
            row["events"] = " | ".join(events)  # every event since the last tick
            if ep.advance(command, info=_BridgeRow(row, events)):
                break
            if progress is not None and ep.tick % 50 == 0:
                progress(ep.state.t, s.time_limit_s)
            # real time: the next tick when the wall clock gets there
            time.sleep(max(0.0, start + ep.tick * dt - time.monotonic()))
        result = ep.finish()
        result.metrics["live"] = True
        return result

    def latency(self) -> dict[str, float | int]:
        """The input-to-command latency (ms): median, p99, max and how many were measured."""
        median, p99 = percentiles(self.latency_ms)
        return {
            "median_ms": median,
            "p99_ms": p99,
            "max_ms": max(self.latency_ms, default=0.0),
            "measured": len(self.latency_ms),
        }

    def write(self, result: EpisodeResult, out: Path) -> None:
        write_episode(result, self.loaded, out)
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(["wall_s", "t", "v", "omega"])
        writer.writerows(self.received)
        write_atomic(out / "cmd_vel.csv", buffer.getvalue().encode())
        data = {
            "ros": self.config.ros,
            "input_to_command": self.latency(),
            "last_wrench_stamp": self.last_wrench_stamp,
        }
        write_atomic(out / "rig.json", (json.dumps(data, indent=2) + "\n").encode())

    def close(self) -> None:
        self.link.close()


def rig_link(config: LiveConfig) -> RigLink:
    """The rig's side of the configuration's ROS (1 or 2)."""
    if config.ros == 2:
        from cocarry.live.ros2 import Ros2RigLink

        return Ros2RigLink(config)
    from cocarry.live.ros1 import Ros1RigLink

    return Ros1RigLink(config)
