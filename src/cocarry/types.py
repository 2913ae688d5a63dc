"""Value types that flow through the PIA cycle.

All quantities are SI (metres, seconds, radians, newtons) and all frames follow REP-103:
x forward, y left, angles counter-clockwise. World-frame quantities are in the map frame
(REP-105 ``map``); ``Wrench2D`` is in the wrist-sensor frame unless a name says otherwise.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from enum import StrEnum
from typing import TypeVar

_T = TypeVar("_T")


def record(cls: type[_T]) -> type[_T]:
    """``cls`` as a frozen, slotted dataclass that is quick to make.

    A frozen dataclass's ``__init__`` sets each field through ``object.__setattr__``, a
    call per field (the records of a simulated tick have some eighty fields). A record is
    made as a plain slotted object of the same layout, whose fields are set as any
    attribute is, and then becomes an instance of ``cls`` (``__class__`` assignment
    between classes of the same slots): a third of the dataclass's cost. Everything else
    is the dataclass's own: the same signature, defaults, equality, hash, ``repr``,
    ``dataclasses.replace`` and pickling, and assigning a field still raises. Fields take
    plain defaults only (no ``default_factory``), there is no ``__post_init__``, and a
    record is not subclassed.
    """
    cls = dataclass(frozen=True, slots=True)(cls)
    if hasattr(cls, "__post_init__"):
        raise TypeError(f"record {cls.__name__} cannot have __post_init__")
    fields = dataclasses.fields(cls)
    names = tuple(f.name for f in fields)
    # the same slots, settable: what a record is while it is filled in
    filler = type(f"{cls.__name__}Filler", (), {"__slots__": names, "__module__": cls.__module__})
    scope: dict[str, object] = {"_make": object.__new__, "_filler": filler}
    params = []
    for f in fields:
        if f.default_factory is not dataclasses.MISSING:
            raise TypeError(f"record {cls.__name__}.{f.name} cannot have a default_factory")
        if f.default is dataclasses.MISSING:
            params.append(f.name)
        else:
            scope[f"_default_{f.name}"] = f.default
            params.append(f"{f.name}=_default_{f.name}")
    body = "".join(f"    _record.{n} = {n}\n" for n in names)
    exec(
        f"def __new__(_cls, {', '.join(params)}):\n    _record = _make(_filler)\n{body}"
        "    _record.__class__ = _cls\n    return _record\n",
        scope,
    )
    new = scope["__new__"]
    new.__qualname__ = f"{cls.__qualname__}.__new__"  # type: ignore[attr-defined]
    new.__annotations__ = dict(cls.__init__.__annotations__)  # type: ignore[attr-defined]
    cls.__new__ = staticmethod(new)  # type: ignore[assignment]
    del cls.__init__  # object's, which takes what __new__ took
    cls.__reduce__ = _reduce_record  # type: ignore[assignment]
    return cls


def _reduce_record(self: object) -> tuple[type, tuple[object, ...]]:
    """Pickle and copy a record as its class called with its fields."""
    return type(self), tuple(getattr(self, f.name) for f in dataclasses.fields(self))  # type: ignore[arg-type]


class Role(StrEnum):
    """Action roles of Section V of the paper."""

    MASTER = "master"
    SLAVE = "slave"
    COLLABORATIVE = "collaborative"
    NEUTRAL = "neutral"
    ADVERSARIAL = "adversarial"


class Mode(StrEnum):
    """How the robot behaves: the full cycle, or one of the paper's two training modes."""

    PIA = "pia"
    TEACHER = "teacher"  # robot is master, the human's force is ignored (experiment 1)
    SLAVE = "slave"  # robot follows the human and only avoids obstacles (experiment 2)


class Formation(StrEnum):
    """How the pair holds the bar relative to the robot's heading."""

    SIDE_BY_SIDE = "side_by_side"  # bar across the heading, person beside the robot
    IN_LINE = "in_line"  # bar along the heading, person behind the robot


class IntentionKind(StrEnum):
    """Explicit intentions a person can give with the handle's buttons (Section VII)."""

    TAKE_CONTROL = "take_control"
    NARROW_PASSAGE = "narrow_passage"
    ROUTE_NOT_ALLOWED = "route_not_allowed"


@record
class Pose2D:
    """A planar pose: position in metres, heading ``theta`` in radians (CCW from +x)."""

    x: float
    y: float
    theta: float = 0.0

    def is_finite(self) -> bool:
        return math.isfinite(self.x) and math.isfinite(self.y) and math.isfinite(self.theta)


@record
class Twist2D:
    """Base velocity in the robot frame: forward speed ``v`` (m/s), yaw rate ``omega`` (rad/s)."""

    v: float = 0.0
    omega: float = 0.0

    def is_finite(self) -> bool:
        return math.isfinite(self.v) and math.isfinite(self.omega)


@record
class Wrench2D:
    """Planar force (N) and torque about z (N·m) in the frame the reading names."""

    fx: float = 0.0
    fy: float = 0.0
    tz: float = 0.0

    def is_finite(self) -> bool:
        return math.isfinite(self.fx) and math.isfinite(self.fy) and math.isfinite(self.tz)


@record
class Perception:
    """What the robot knows at one control tick.

    ``wrench`` is the reading of the wrist sensor: the force the bar exerts on the robot,
    in the sensor frame, whose yaw relative to the robot base is ``sensor_yaw`` (rad).
    ``buttons`` holds the pressed state of each handle button (index 0 is button 1).
    ``wrench_stamp`` and ``pose_stamp`` are the times (s) the latest wrench and the
    latest poses were measured; the cycle stops the robot when they go stale.
    ``handle`` is the person's grasp point in the map frame; when it is ``None`` the
    person's own position stands in for it.
    """

    t: float
    robot: Pose2D
    human: Pose2D
    wrench: Wrench2D
    robot_twist: Twist2D = Twist2D()
    sensor_yaw: float = 0.0
    buttons: tuple[bool, ...] = ()
    wrench_stamp: float | None = None
    pose_stamp: float | None = None
    handle: tuple[float, float] | None = None


@record
class Command:
    """What the cycle asks of the robot's base and arm at one tick.

    ``v`` (m/s) and ``omega`` (rad/s) are the base velocity in the robot frame, always
    within the configured limits. ``formation`` is the grasp the arm should hold.
    ``stopping`` is true while a guard (stale or bad input, goal reached) brings the robot
    to rest; ``reason`` says which.
    """

    v: float
    omega: float
    formation: Formation = Formation.SIDE_BY_SIDE
    stopping: bool = False
    reason: str = ""


@record
class Roles:
    """The role of each agent at one tick."""

    human: Role
    robot: Role


@record
class Projection:
    """Where one option (an explicit intention, or none) takes the pair.

    ``path`` holds (x, y, theta) of the object frame C at each step of ``dt_s``.
    """

    option: str
    dt_s: float
    path: tuple[tuple[float, float, float], ...] = field(default=())

    @property
    def end(self) -> tuple[float, float, float] | None:
        return self.path[-1] if self.path else None
