"""One episode: the simulated world, a simulated person and the unchanged PIA cycle.

The runner owns the clock and the random generator. Each tick the person acts on the
world as they see it, the robot's sensors read the same world, the cycle decides, and the
world advances under both. Every tick becomes one row of the trace; the metrics and the
figures are computed from the trace alone.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from cocarry.cycle import PIACycle
from cocarry.events import EventKind, any_of, logged
from cocarry.experiments.episode.metrics import NUMBERS, episode_metrics
from cocarry.experiments.episode.progress import ProgressWatch
from cocarry.experiments.episode.result import EpisodeResult
from cocarry.experiments.episode.trace import Trace
from cocarry.humans.person import SimulatedPerson, Task
from cocarry.humans.profiles import HumanProfile
from cocarry.info import ROW_KEYS, CycleInfo
from cocarry.scenarios.loader import LoadedScenario
from cocarry.sim.faults import FaultInjector, faults_from
from cocarry.sim.sensor import ForceSensor
from cocarry.sim.world import ArmParams, HumanAction, World, WorldState
from cocarry.types import Command, Mode, Perception

Progress = Callable[[float, float], None]  # (simulated seconds so far, time limit)

_SETTLE_SPEED = 0.05  # m/s: the pair has stopped at the goal


@functools.lru_cache(maxsize=256)
def _buttons_text(buttons: tuple[bool, ...]) -> str:
    """The buttons' states as a string of 0s and 1s (button 1 first)."""
    return "".join("1" if b else "0" for b in buttons)


# the world's and the command's columns of a trace row, after its "t"
WORLD_COLUMNS = (
    "robot_x", "robot_y", "robot_theta", "v", "omega", "v_cmd", "omega_cmd", "stopping",
    "monitor", "human_x", "human_y", "grasp_x", "grasp_y", "handle_x", "handle_y", "handle_vx",
    "handle_vy", "bar_angle", "arm_yaw", "human_fx", "human_fy", "human_force_N",
    "wrench_fx", "wrench_fy", "wrench_tz", "buttons", "contacts", "clearance_m",
)  # fmt: skip
# a row's columns with the cycle's own record: its "t" first, the world's, then its others
TRACE_COLUMNS = ("t", *WORLD_COLUMNS, *ROW_KEYS[1:])


def end_reason_of(give_up: str) -> str:
    """An episode's ``end_reason`` when it is given up: ``no route``, ``refused`` (the robot
    stopped with the person against the only way left) or ``stuck``."""
    if give_up.startswith("no route"):
        return "no route"
    return "refused" if give_up.startswith("refused at") else "stuck"


def monitor_of(reason: str) -> str:
    """What the collision monitor did to the command: ``slow``, ``slide``, ``stop`` or ``""``."""
    return reason[_MONITOR_AT:] if reason.startswith("collision monitor: ") else ""


_MONITOR_AT = len("collision monitor: ")


def _world_values(state: WorldState, command: Command, action: HumanAction) -> tuple[Any, ...]:
    """The values of WORLD_COLUMNS."""
    fx, fy = state.human_force
    robot, twist, human = state.robot, state.robot_twist, state.human
    grasp, handle, hv, wrench = state.grasp, state.handle, state.handle_velocity, state.wrench
    return (
        robot.x, robot.y, robot.theta, twist.v, twist.omega, command.v, command.omega,
        command.stopping, monitor_of(command.reason), human.x, human.y, grasp[0], grasp[1],
        handle[0], handle[1], hv[0], hv[1], state.bar_angle, state.arm_yaw, fx, fy,
        math.hypot(fx, fy), wrench.fx, wrench.fy, wrench.tz, _buttons_text(action.buttons),
        state.contacts, state.clearance_m,
    )  # fmt: skip


def _row_values(
    state: WorldState, info: CycleInfo, command: Command, action: HumanAction
) -> tuple[Any, ...]:
    """A trace row's values with the cycle's own record, in the order of TRACE_COLUMNS."""
    cycle = info.row_values()
    # concatenated, not unpacked into a new tuple: quicker for some sixty values
    return (cycle[0],) + _world_values(state, command, action) + cycle[1:]  # noqa: RUF005


def _row(state: WorldState, info: Any, command: Command, action: HumanAction) -> dict[str, Any]:
    """A trace row with anything that has the cycle record's ``row()`` (its columns after
    the world's, its "t" first, or the world's time to the microsecond without one)."""
    cycle = info.row()
    row: dict[str, Any] = {"t": cycle["t"] if "t" in cycle else round(state.t, 6)}
    row.update(zip(WORLD_COLUMNS, _world_values(state, command, action), strict=True))
    row.update(cycle)
    return row


class Episode:
    """One episode that advances a tick at a time (``run_episode`` runs one to its end).

    ``person`` replaces the simulated person built from ``profile`` (anything with
    ``act(state) -> HumanAction`` and a ``log`` list of ``(t, text)``), e.g. a person at
    the keyboard; the profile still gives the arm. After each :meth:`step` the last
    ``state``, ``perception``, ``command``, ``info`` and ``action`` are available.
    """

    def __init__(
        self,
        loaded: LoadedScenario,
        profile: HumanProfile,
        seed: int,
        recorder: Any = None,
        person: Any = None,
        human_name: str | None = None,
    ) -> None:
        s = loaded.scenario
        params = loaded.cycle_params
        sim = loaded.sim_params
        self.loaded = loaded
        self.recorder = recorder
        sensor_seed, person_seed, fault_seed = np.random.SeedSequence(seed).spawn(3)
        self.faults = FaultInjector(
            faults_from(s.faults), np.random.default_rng(fault_seed), sim.dt
        )
        arm = ArmParams(
            profile.arm_stiffness_N_per_m, profile.arm_damping_N_s_per_m, profile.max_force_N
        )
        self._faults = self.faults if self.faults.faults else None
        self.world = World(
            loaded.obstacles, loaded.grid, params.geometry, sim, loaded.start, loaded.formation, arm
        )
        self.sensor = ForceSensor(sim.sensor, np.random.default_rng(sensor_seed))
        if person is None:
            buttons = tuple(None if k is None else k.value for k in params.intention.buttons)
            task = Task(
                goal=tuple(s.goal),
                buttons_enabled=s.buttons_enabled,
                mode=Mode(s.robot_mode),
                signs=loaded.signs,
                passages=loaded.passages,
                buttons=buttons,
            )
            person = SimulatedPerson(
                profile,
                task,
                loaded.obstacles,
                loaded.grid,
                params.geometry,
                params.planner,
                np.random.default_rng(person_seed),
                sim.dt,
            )
        self.person = person
        # the simulated base applies each command for one tick of the simulation
        self.cycle = PIACycle(
            loaded.obstacles, tuple(s.goal), params.on_base_clock(sim.dt), grid=loaded.grid
        )
        self.result = EpisodeResult(
            scenario=loaded.origin, human=human_name or profile.name, seed=seed, loaded=loaded
        )
        self.state = self.world.state()
        self.perception: Perception | None = None
        self.command: Command | None = None
        self.info: CycleInfo | None = None
        self.action: HumanAction | None = None
        self.n_ticks = math.ceil(s.time_limit_s / sim.dt)
        self.tick = 0
        self.done = False
        self.reason = "time limit"
        self.watch = ProgressWatch(params, (float(s.goal[0]), float(s.goal[1])))
        self._dt = sim.dt
        self._last_route_id: int | None = None
        self._person_log_seen = 0
        if recorder is not None:
            recorder.start(loaded)

    def step(self) -> bool:
        """Run one tick (person, sensor, cycle, world); True once the episode has ended."""
        if self.done:
            return True
        self.perceive()
        self.decide()
        return self.advance()

    def perceive(self) -> Perception:
        """The person acts on the world as they see it and the robot's sensors read it."""
        state = self.state
        faults = self._faults  # None without any: nothing to apply
        action = self.person.act(state)
        if faults is not None:
            action = faults.act(action, state)
        wrench, stamp = self.sensor.read(state.t, state.wrench)
        self.action = action
        perception = Perception(  # positional, in its fields' order
            state.t,  # t
            state.robot,  # robot
            state.human,  # human
            wrench,  # wrench
            state.robot_twist,  # robot_twist
            state.arm_yaw,  # sensor_yaw
            action.buttons,  # buttons
            stamp,  # wrench_stamp
            state.t,  # pose_stamp
            state.handle,  # handle
        )
        self.perception = perception if faults is None else faults.perceive(perception)
        return self.perception

    def decide(self, weights: tuple[float, float] | None = None) -> tuple[Command, CycleInfo]:
        """The cycle's command for the last perception (``weights``: eq 14's, this tick)."""
        assert self.perception is not None, "perceive() first"
        self.command, self.info = self.cycle.step(self.perception, weights)
        return self.command, self.info

    def advance(self, command: Command | None = None, info: Any = None) -> bool:
        """Record the tick with the command sent (default: the cycle's), see whether the
        episode has ended, and move the world on; True once it has ended.

        ``info`` stands in for the cycle's record of the tick when the cycle runs
        elsewhere (the live rig): anything with ``row()``, ``events``, ``route`` and
        ``goal_reached``.
        """
        if info is None:
            info = self.info
        assert self.perception is not None and info is not None, "decide() first"
        if command is None:
            command = self.command
        else:
            self.command = command
        s = self.loaded.scenario
        params = self.loaded.cycle_params
        state, perception, action = self.state, self.perception, self.action
        result = self.result
        if self.recorder is not None:
            self.recorder.tick(perception, command, info, params.geometry)
        trace = result.trace
        if type(info) is CycleInfo and (trace.columns is None or trace.columns is TRACE_COLUMNS):
            if trace.columns is None:
                result.trace = trace = Trace(TRACE_COLUMNS, numbers=NUMBERS)
            trace.append_values(_row_values(state, info, command, action))
        else:  # a stand-in for the cycle's record (the live rig's): its own columns
            trace.append(_row(state, info, command, action))
        events = info.events
        for e in events:
            result.events.append(logged(state.t, "robot", e))
        log = self.person.log
        if len(log) > self._person_log_seen:  # (mostly nothing new)
            for t_log, e in log[self._person_log_seen :]:
                result.events.append(logged(t_log, "person", e))
            self._person_log_seen = len(log)
        route = info.route
        if route is not None:
            last, now = self._last_route_id, id(route)
            replanned = bool(events) and any_of(events, EventKind.REPLANNED)
            if now != last and (
                last is None
                or replanned
                or (bool(events) and any_of(events, EventKind.ROUTE_SWITCHED))
            ):
                why = "start" if last is None else ("replan" if replanned else "switch")
                result.routes.append({"t": state.t, "reason": why, "points": route.points.tolist()})
            self._last_route_id = now

        (ax, ay), (bx, by) = state.grasp, state.handle
        cx, cy = (ax + bx) / 2, (ay + by) / 2
        at_goal = info.goal_reached
        if not at_goal:
            at_goal = math.hypot(s.goal[0] - cx, s.goal[1] - cy) < params.planner.goal_tolerance_m
        if (
            at_goal
            and abs(state.robot_twist.v) < _SETTLE_SPEED
            and abs(state.robot_twist.omega) < 0.1
        ):
            return self._end("goal reached")
        if s.collision_policy == "end" and self.world.contacts:
            return self._end("collision")
        give_up = self.watch.check(state.t, self._dt, (cx, cy), getattr(info, "fault", ""))
        if give_up:  # bounded: no route, or stuck, for too long
            result.end_detail = give_up
            return self._end(end_reason_of(give_up))
        if self.tick == self.n_ticks:
            return self._end("time limit")
        self.state = self.world.step(command, action)
        self.tick += 1
        return False

    def _end(self, reason: str) -> bool:
        self.done = True
        self.reason = reason
        return True

    def finish(self, reason: str | None = None) -> EpisodeResult:
        """The result so far with its metrics (``reason`` ends it early, e.g. ``quit``)."""
        if reason is not None and not self.done:
            self._end(reason)
        result = self.result
        result.end_reason = self.reason
        result.time_stuck_s = self.watch.time_stuck_s
        result.contacts = [
            {"t": c.t, "body": c.body, "x": c.x, "y": c.y} for c in self.world.contacts
        ]
        result.metrics = episode_metrics(result, self.loaded, self.loaded.sim_params.dt)
        return result


def run_episode(
    loaded: LoadedScenario,
    profile: HumanProfile,
    seed: int,
    progress: Progress | None = None,
    recorder: Any = None,
) -> EpisodeResult:
    """Run one episode of ``loaded`` with the person ``profile``; same seed, same result.

    ``recorder`` (a :class:`cocarry.io.record.BagRecorder`, open) receives every tick.
    """
    episode = Episode(loaded, profile, seed, recorder=recorder)
    limit = loaded.scenario.time_limit_s
    while not episode.step():
        if progress is not None and episode.tick % 50 == 0:
            progress(episode.state.t, limit)
    result = episode.finish()
    if progress is not None:
        progress(episode.state.t, limit)
    return result
