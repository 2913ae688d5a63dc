"""The scenario file format (YAML), as pydantic models: every field typed, no unknown keys.

A scenario describes one experiment: the arena and its obstacles, where the pair starts
and which goal it carries the bar to, what only the person knows (forbidden-route signs,
passages they prefer), whether the handle's buttons work, the robot's mode, the time limit,
what ends an episode, and overrides of the cycle's and the simulator's parameters.
"""

from __future__ import annotations

from typing import Annotated, Any, Literal

import shapely
from pydantic import BaseModel, ConfigDict, Field, PositiveFloat
from shapely.geometry import Polygon

from cocarry.planning.obstacles import box, disc

Point = tuple[float, float]
MAX_FORCE_N = 5000.0  # far beyond any person and any wrist sensor (docs/safety.md)


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


class Rectangle(_Strict):
    """A rectangle: ``center`` [x, y] (m), ``size`` [width, height] (m), ``yaw`` (rad)."""

    type: Literal["rectangle"]
    center: Point
    size: tuple[PositiveFloat, PositiveFloat]
    yaw: float = 0.0

    def polygon(self) -> Polygon:
        return box(self.center[0], self.center[1], self.size[0], self.size[1], self.yaw)


class Circle(_Strict):
    """A circle: ``center`` [x, y] (m) and ``radius`` (m)."""

    type: Literal["circle"]
    center: Point
    radius: PositiveFloat

    def polygon(self) -> Polygon:
        return disc(self.center[0], self.center[1], self.radius)


class PolygonShape(_Strict):
    """A simple polygon: ``points``, at least three [x, y] corners (m)."""

    type: Literal["polygon"]
    points: Annotated[list[Point], Field(min_length=3)]

    def polygon(self) -> Polygon:
        return Polygon(self.points)


Shape = Annotated[Rectangle | Circle | PolygonShape, Field(discriminator="type")]


class Arena(_Strict):
    """The rectangular arena from ``origin`` (default (0, 0)) to ``origin + (width, height)``
    (m)."""

    width: PositiveFloat
    height: PositiveFloat
    origin: Point = (0.0, 0.0)


class Start(_Strict):
    """The robot's start pose [x, y, theta] (m, rad) and how the pair holds the bar."""

    robot: tuple[float, float, float]
    formation: Literal["side_by_side", "in_line"] = "side_by_side"


class SignSpec(_Strict):
    """A forbidden-route sign only the person can read: where it is, from how far, and
    the region of the map it forbids."""

    position: Point
    sight_range: PositiveFloat = 2.0
    forbidden: Shape


class PassageSpec(_Strict):
    """A narrow passage the person knows the pair can cross in line, and prefers."""

    region: Shape


class SensorSpec(_Strict):
    """Wrist sensor settings: noise (N), bias [x, y] (N), saturation (N), rate (Hz)."""

    noise_N: Annotated[float, Field(ge=0, le=MAX_FORCE_N)] = 0.3
    bias_N: Point = (0.0, 0.0)
    saturation_N: Annotated[float, Field(gt=0, le=MAX_FORCE_N)] = 200.0
    rate_hz: Annotated[float, Field(ge=1, le=10_000)] = 100.0  # a period of 0.1 ms to 1 s


class FaultSpec(_Strict):
    """A fault to inject (see :mod:`cocarry.sim.faults` for the kinds and their fields)."""

    kind: Literal[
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
    ]
    start_s: Annotated[float, Field(ge=0)] = 0.0
    duration_s: PositiveFloat | None = None
    rate_per_s: Annotated[float, Field(ge=0, le=100)] | None = None
    value: Literal["nan", "inf"] | None = None
    rate_N_per_s: Point | None = None
    force_N: Annotated[float, Field(gt=0, le=MAX_FORCE_N)] | None = None
    std_s: Annotated[float, Field(ge=0, le=1)] | None = None
    delay_s: Annotated[float, Field(ge=0, le=5)] | None = None
    button: Annotated[int, Field(ge=1, le=5)] | None = None
    period_s: Annotated[float, Field(ge=0.001, le=3600)] | None = None  # 1 ms at the least


class Scenario(_Strict):
    """One experiment. ``goal`` is where the bar's midpoint should end up (m)."""

    name: str
    description: str = ""
    arena: Arena | None = None  # may be left out when ``map`` gives it
    map: str | None = None  # a ROS map_server YAML, relative to the scenario file
    obstacles: list[Shape] = []
    start: Start
    goal: Point
    signs: list[SignSpec] = []
    passages: list[PassageSpec] = []
    buttons_enabled: bool = False
    robot_mode: Literal["pia", "teacher", "slave"] = "pia"
    time_limit_s: PositiveFloat = 90.0
    collision_policy: Literal["count", "end"] = "count"
    sensor: SensorSpec = SensorSpec()
    faults: list[FaultSpec] = []
    params: dict[str, Any] = {}  # parameter groups, and the cycle's own few numbers
    sim: dict[str, Any] = {}

    def obstacle_polygons(self) -> list[Polygon]:
        return [shape.polygon() for shape in self.obstacles]

    def bounds(self) -> tuple[float, float, float, float]:
        assert self.arena is not None
        ox, oy = self.arena.origin
        return ox, oy, ox + self.arena.width, oy + self.arena.height


def polygon_is_valid(poly: Polygon) -> bool:
    return bool(poly.is_valid) and poly.area > 0 and bool(shapely.is_valid(poly))
