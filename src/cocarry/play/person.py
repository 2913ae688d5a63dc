"""The person at the keyboard: input state turned into the simulated arm and body.

What the player controls goes through the same arm the simulated people use (a
saturating spring-damper from the hand to the bar's end, within the arm's reach), so the
force on the bar is bounded and physical whatever the mouse does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from cocarry.events import Event, EventKind, event
from cocarry.planning.grid import OccupancyGrid
from cocarry.sim.world import HumanAction, WorldState, standing_slot
from cocarry.types import IntentionKind

_TRACK_GAIN = 4.0  # 1/s: how firmly the body walks back to its place at the bar's end


@dataclass
class PlayInput:
    """What the player is doing now.

    ``mouse`` is a map point (m) the hand is held at (dragging); ``pull`` an offset (m)
    from the bar's end the hand keeps (a steady pull, e.g. from a gamepad stick or a
    script); with neither, the hand just holds the bar. ``walk`` is a direction (map frame,
    length ≤ 1) from the keys or a stick; zero lets the body keep its place at the bar.
    """

    mouse: tuple[float, float] | None = None
    pull: tuple[float, float] | None = None
    walk: tuple[float, float] = (0.0, 0.0)
    buttons: list[bool] = field(default_factory=lambda: [False] * 5)


class PlayedPerson:
    """``act(state)`` from a :class:`PlayInput`, like :class:`SimulatedPerson` does from a model."""

    def __init__(
        self,
        inputs: PlayInput,
        grid: OccupancyGrid,
        human_radius_m: float,
        dt: float,
        buttons_enabled: bool,
        mapping: tuple[IntentionKind | None, ...],
        walk_speed_mps: float = 1.0,
        walk_accel_mps2: float = 2.0,
    ) -> None:
        self.inputs = inputs
        self.grid = grid
        self.human_radius_m = human_radius_m
        self.dt = dt
        self.buttons_enabled = buttons_enabled
        self.mapping = mapping
        self.walk_speed_mps = walk_speed_mps
        self.walk_accel_mps2 = walk_accel_mps2
        self.log: list[tuple[float, Event]] = []
        self._walk = (0.0, 0.0)
        self._held = [False] * 5
        self.hand: tuple[float, float] | None = None  # where the hand was held, for the view

    def _button_log(self, t: float) -> tuple[bool, ...]:
        now = [bool(b) for b in self.inputs.buttons[:5]] + [False] * (5 - len(self.inputs.buttons))
        for i, (was, pressed) in enumerate(zip(self._held, now, strict=True)):
            if pressed and not was:
                kind = self.mapping[i] if i < len(self.mapping) else None
                name = kind.value if kind is not None else "unassigned"
                if self.buttons_enabled:
                    self.log.append((t, event(EventKind.PRESSED, i + 1, name)))
                else:
                    self.log.append((t, event(EventKind.BUTTONS_OFF, i + 1, name)))
        self._held = now
        return tuple(now) if self.buttons_enabled else (False,) * 5

    def act(self, s: WorldState) -> HumanAction:
        i = self.inputs
        buttons = self._button_log(s.t)
        if i.pull is not None:
            hand = (s.handle[0] + i.pull[0], s.handle[1] + i.pull[1])
            hand_v = s.handle_velocity  # the pull moves with the bar
        elif i.mouse is not None:
            hand = i.mouse
            hand_v = (0.0, 0.0)  # the hand is held at a place
        else:
            hand = s.handle
            hand_v = s.handle_velocity
        self.hand = hand
        wx, wy = i.walk
        norm = math.hypot(wx, wy)
        if norm > 1e-9:
            scale = self.walk_speed_mps / max(1.0, norm)
            tx, ty = wx * scale, wy * scale
        else:
            slot = standing_slot(s.handle, s.bar_angle, s.robot.theta)
            tx = s.handle_velocity[0] + _TRACK_GAIN * (slot[0] - s.human.x)
            ty = s.handle_velocity[1] + _TRACK_GAIN * (slot[1] - s.human.y)
            speed = math.hypot(tx, ty)
            if speed > self.walk_speed_mps:
                tx, ty = tx * self.walk_speed_mps / speed, ty * self.walk_speed_mps / speed
        ax, ay = (tx - self._walk[0]) / self.dt, (ty - self._walk[1]) / self.dt
        a = math.hypot(ax, ay)
        if a > self.walk_accel_mps2:
            ax, ay = ax * self.walk_accel_mps2 / a, ay * self.walk_accel_mps2 / a
        self._walk = (self._walk[0] + ax * self.dt, self._walk[1] + ay * self.dt)
        return HumanAction(
            walk_velocity=self._walk,
            hand_offset=(hand[0] - s.human.x, hand[1] - s.human.y),
            buttons=buttons,
            hand_velocity=hand_v,
        )
