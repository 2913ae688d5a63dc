"""``cocarry/CoCarry-v0``: the robot's side of carrying the bar, as a Gymnasium environment.

The same world, simulated person, sensor and ``PIACycle`` as ``cocarry simulate`` (one
:class:`cocarry.experiments.episode.loop.Episode`); a step is one control tick (10 ms by
default).

**Actions** (``action_mode``):

- ``"twist"`` — the base command ``[v, ω]`` (m/s, rad/s), ``Box`` within the velocity
  limits; the acceleration limits are applied on top, so what reaches the base is always
  within the robot's limits. The cycle still runs (for the observation), and its own
  command for the current observation is ``info["pia_command"]``: passing it back as
  the action drives the robot exactly as ``simulate`` does.
- ``"weights"`` — residual weights ``[Δw_E, Δw_h]`` added to eq 14's ``(w_E, w_h)``
  for this tick (each kept ≥ 0.05): the policy learns how much to follow the person
  and the PIA cycle turns that into the command.

**Observation**: a ``Dict`` of float32 ``Box`` es (SI units, map frame unless said) —
``robot_pose`` ``[x, y, θ]`` (m, m, rad); ``robot_twist`` ``[v, ω]`` (m/s, rad/s, as
measured); ``person_position`` ``[x, y]`` (m); ``bar_angle`` ``[yaw]`` (rad, map frame);
``wrist_force`` ``[fx, fy, τz]`` (N, N, N·m, in the wrist sensor's frame, as read);
``route_direction`` ``[x, y]`` (unit vector from the bar's midpoint to the waypoint of
the robot's route; before the first tick of the ``weights`` mode, towards the goal);
``goal_vector`` ``[x, y]`` (m, from the bar's midpoint to the goal); ``obstacle_vectors``
``(K, 2)`` (m, from the pair's body to the nearest border of the K nearest obstacles
within ``d_max``, nearest first, zero where there are fewer) with ``obstacle_present``
``MultiBinary(K)``; ``buttons`` ``MultiBinary(5)`` (the handle's buttons as pressed).
``gymnasium.wrappers.FlattenObservation`` turns it into one ``Box``.

**Reward** per step, with :class:`RewardWeights`: ``progress`` × (the decrease of the
bar midpoint's distance to the goal, m) − ``effort`` × |f_h| × dt (the person's effort,
N·s) − ``collision`` × (new contacts) − ``time`` × dt, and + ``goal`` once at the goal.
``terminated`` at the goal or at the first contact; ``truncated`` at the scenario's time
limit. ``reset(seed=...)`` seeds the episode (person, sensor, faults): same seed, same
rollout. ``render_mode="rgb_array"`` draws the current tick with the plotting code of
the episode figures; nothing is drawn inside ``step``.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any, ClassVar

import gymnasium
import numpy as np
from gymnasium import spaces

from cocarry.control.limits import limit_twist
from cocarry.errors import InvalidInputError
from cocarry.experiments.episode.loop import Episode
from cocarry.experiments.episode.result import EpisodeResult
from cocarry.humans.profiles import HumanProfile, get_profile
from cocarry.scenarios.loader import LoadedScenario, load_scenario, with_inference
from cocarry.types import Command

ENV_ID = "cocarry/CoCarry-v0"
ACTION_MODES = ("twist", "weights")


@dataclass(frozen=True)
class RewardWeights:
    """Weights of the reward's terms (see the module doc)."""

    progress: float = 1.0
    effort: float = 0.01
    collision: float = 10.0
    goal: float = 10.0
    time: float = 0.0

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if not math.isfinite(value):
                raise InvalidInputError(f"RewardWeights.{name} must be finite, got {value}")


class CoCarryEnv(gymnasium.Env):
    """The robot's side of the collaborative transport (module doc)."""

    metadata: ClassVar[dict[str, Any]] = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(
        self,
        scenario: str | LoadedScenario = "paper1",
        human: str | HumanProfile = "volunteer1",
        action_mode: str = "twist",
        reward_weights: RewardWeights | dict[str, float] | None = None,
        n_obstacles: int = 4,
        infer: bool = False,
        render_mode: str | None = None,
        frame_size: tuple[int, int] = (640, 480),
    ) -> None:
        if action_mode not in ACTION_MODES:
            raise InvalidInputError(
                f"action_mode must be one of {', '.join(ACTION_MODES)}, got {action_mode!r}"
            )
        if render_mode not in (None, "rgb_array"):
            raise InvalidInputError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        if not (isinstance(n_obstacles, int) and 1 <= n_obstacles <= 64):
            raise InvalidInputError(f"n_obstacles must be an integer in [1, 64], got {n_obstacles}")
        loaded = scenario if isinstance(scenario, LoadedScenario) else load_scenario(scenario)
        self.loaded = with_inference(loaded) if infer else loaded
        self.profile = human if isinstance(human, HumanProfile) else get_profile(human)
        self.action_mode = action_mode
        if isinstance(reward_weights, dict):
            reward_weights = RewardWeights(**reward_weights)
        self.reward_weights = reward_weights or RewardWeights()
        self.n_obstacles = n_obstacles
        self.render_mode = render_mode
        self.frame_size = frame_size
        p = self.loaded.cycle_params
        lim = p.limits
        if action_mode == "twist":
            self.action_space = spaces.Box(
                np.array([lim.v_min_mps, -lim.omega_max_radps], dtype=np.float32),
                np.array([lim.v_max_mps, lim.omega_max_radps], dtype=np.float32),
                dtype=np.float32,
            )
        else:
            self.action_space = spaces.Box(
                np.array([-0.95, -0.95], dtype=np.float32),
                np.array([2.0, 2.0], dtype=np.float32),
                dtype=np.float32,
            )
        inf = np.inf

        def box(*shape):
            return spaces.Box(-inf, inf, shape=shape, dtype=np.float32)

        self.observation_space = spaces.Dict(
            {
                "robot_pose": box(3),
                "robot_twist": box(2),
                "person_position": box(2),
                "bar_angle": box(1),
                "wrist_force": box(3),
                "route_direction": spaces.Box(-1.0, 1.0, shape=(2,), dtype=np.float32),
                "goal_vector": box(2),
                "obstacle_vectors": box(n_obstacles, 2),
                "obstacle_present": spaces.MultiBinary(n_obstacles),
                "buttons": spaces.MultiBinary(5),
            }
        )
        self.episode: Episode | None = None
        self._seed = 0

    # --- the loop -------------------------------------------------------------------------

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        self._seed = int(self.np_random.integers(0, 2**31 - 1))
        self.episode = Episode(self.loaded, self.profile, self._seed)
        ep = self.episode
        ep.perceive()
        if self.action_mode == "twist":
            ep.decide()
        self._contacts = 0
        self._distance = self._goal_distance()
        return self._observation(), self._info()

    def step(self, action):
        ep = self.episode
        if ep is None:
            raise RuntimeError("call reset() before step()")
        if ep.done:
            raise RuntimeError("the episode has ended: call reset()")
        a = np.asarray(action, dtype=np.float64).reshape(-1)
        if a.shape != (2,) or not np.all(np.isfinite(a)):
            raise InvalidInputError(f"the action must be two finite numbers, got {action!r}")
        a = np.clip(a, self.action_space.low, self.action_space.high)
        p = self.loaded.cycle_params
        if self.action_mode == "weights":
            aw = p.awareness
            ep.decide(weights=(max(0.05, aw.w_e + a[0]), max(0.05, aw.w_h + a[1])))
            command = None  # the cycle's, under these weights
        else:
            previous = ep.result.trace[-1] if ep.result.trace else None
            v_prev = previous["v_cmd"] if previous else 0.0
            w_prev = previous["omega_cmd"] if previous else 0.0
            v, omega = limit_twist(
                float(a[0]), float(a[1]), v_prev, w_prev, self.loaded.sim_params.dt, p.limits
            )
            suggested = ep.command
            command = Command(v, omega, suggested.formation if suggested else ep.info.formation)
        state_before = ep.state
        ended = ep.advance(command)
        dt = self.loaded.sim_params.dt
        w = self.reward_weights
        new_contacts = len(ep.world.contacts) - self._contacts
        self._contacts = len(ep.world.contacts)
        distance = self._goal_distance()
        reward = (
            w.progress * (self._distance - distance)
            - w.effort * math.hypot(*state_before.human_force) * dt
            - w.collision * new_contacts
            - w.time * dt
        )
        self._distance = distance
        terminated = (ended and ep.reason in ("goal reached", "collision")) or new_contacts > 0
        truncated = ended and ep.reason == "time limit" and not terminated
        if ended and ep.reason == "goal reached":
            reward += w.goal
        if not ended:
            ep.perceive()
            if self.action_mode == "twist":
                ep.decide()
        if terminated and not ep.done:
            ep._end("collision")  # the first contact ends a learning episode
        return self._observation(), float(reward), bool(terminated), bool(truncated), self._info()

    # --- observation, info, rendering ----------------------------------------------------

    def _goal_distance(self) -> float:
        s = self.episode.state
        cx, cy = (s.grasp[0] + s.handle[0]) / 2, (s.grasp[1] + s.handle[1]) / 2
        gx, gy = self.loaded.scenario.goal
        return math.hypot(gx - cx, gy - cy)

    def _observation(self) -> dict[str, np.ndarray]:
        ep = self.episode
        s = ep.state
        p = ep.perception
        info = ep.info
        cx, cy = (s.grasp[0] + s.handle[0]) / 2, (s.grasp[1] + s.handle[1]) / 2
        gx, gy = self.loaded.scenario.goal
        wx, wy = info.waypoint if info is not None else (gx, gy)
        dx, dy = wx - cx, wy - cy
        n = math.hypot(dx, dy)
        route = (dx / n, dy / n) if n > 1e-9 else (0.0, 0.0)
        g = self.loaded.cycle_params.geometry
        points = [
            (s.robot.x, s.robot.y, g.robot_radius_m),
            (cx, cy, 0.05),
            (s.human.x, s.human.y, g.human_radius_m),
        ]
        vectors = ep.cycle.obstacles.border_vectors(
            points, self.loaded.cycle_params.force.d_max_m, near=(cx, cy)
        )
        vectors.sort(key=lambda v: math.hypot(*v))
        k = self.n_obstacles
        obs_vec = np.zeros((k, 2), dtype=np.float32)
        present = np.zeros(k, dtype=np.int8)
        for i, v in enumerate(vectors[:k]):
            obs_vec[i] = v
            present[i] = 1
        w = p.wrench
        wrench = (w.fx, w.fy, w.tz) if all(map(math.isfinite, (w.fx, w.fy, w.tz))) else (0, 0, 0)
        f32 = np.float32
        return {
            "robot_pose": np.array([s.robot.x, s.robot.y, s.robot.theta], dtype=f32),
            "robot_twist": np.array([s.robot_twist.v, s.robot_twist.omega], dtype=f32),
            "person_position": np.array([s.human.x, s.human.y], dtype=f32),
            "bar_angle": np.array([s.bar_angle], dtype=f32),
            "wrist_force": np.array(wrench, dtype=f32),
            "route_direction": np.array(route, dtype=f32),
            "goal_vector": np.array([gx - cx, gy - cy], dtype=f32),
            "obstacle_vectors": obs_vec,
            "obstacle_present": present,
            "buttons": np.array([1 if b else 0 for b in p.buttons[:5]], dtype=np.int8),
        }

    def _info(self) -> dict[str, Any]:
        ep = self.episode
        info = ep.info
        out: dict[str, Any] = {
            "t": ep.state.t,
            "seed": self._seed,
            "end_reason": ep.reason if ep.done else "",
        }
        if ep.command is not None and self.action_mode == "twist":
            out["pia_command"] = np.array([ep.command.v, ep.command.omega], dtype=np.float32)
        if info is not None:
            out["role_human"] = info.roles.human.value
            out["role_robot"] = info.roles.robot.value
            out["i_im"] = info.i_im
        return out

    def render(self):
        if self.render_mode != "rgb_array" or self.episode is None:
            return None
        from cocarry.experiments.reports.figures import frame_rgb

        ep = self.episode
        row = ep.result.trace[-1] if ep.result.trace else None
        return frame_rgb(self.loaded, ep.state, row, self.frame_size)

    # --- results -------------------------------------------------------------------------

    def result(self) -> EpisodeResult:
        """The episode so far as ``simulate`` would report it (trace, events, metrics)."""
        if self.episode is None:
            raise RuntimeError("call reset() first")
        return self.episode.finish(None if self.episode.done else "stopped")

    def write(self, out: str | Path) -> Path:
        """Write the episode's ``episode.json``, ``trace.csv`` and figure into ``out``."""
        from cocarry.experiments.reports.outputs import write_episode

        out = Path(out)
        write_episode(self.result(), self.loaded, out)
        return out
