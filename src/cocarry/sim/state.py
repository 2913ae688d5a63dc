"""What the world takes and gives each tick: the person's action, the world's state, the
contacts; and the small geometry helpers the world and the people share (map frame, SI)."""

from __future__ import annotations

import math

import numpy as np
import shapely

from cocarry.types import Pose2D, Twist2D, Wrench2D, record


def move_geometries(geometries: np.ndarray, coords: np.ndarray) -> np.ndarray:
    """``shapely.set_coordinates(geometries, coords)`` for an object array of geometries
    and a C-contiguous float64 array of all their coordinates, in place: shapely's own
    function, less the checks and copies of its Python wrapper (a few microseconds a
    call), where its C function is there to call."""
    if _SET_COORDINATES is None:  # pragma: no cover - a shapely without the C function
        return shapely.set_coordinates(geometries, coords)
    _SET_COORDINATES(geometries, coords)
    return geometries


_SET_COORDINATES = getattr(getattr(shapely, "lib", None), "set_coordinates", None)


def round_ns(t: float) -> float:
    """``round(t, 9)``, quicker: the nearest integer ``n`` to ``t·10⁹`` and then ``n / 10⁹``,
    which is the double nearest to ``n`` nanoseconds (one correctly rounded division of
    exact numbers), as ``round`` gives it. That ``n`` is ``round``'s own unless ``t·10⁹``
    lies near a half (then ``round`` itself decides, as it does for huge or non-finite
    times). Python's ``round`` with digits goes through decimal digits: a microsecond a
    tick."""
    y = t * 1e9
    if abs(y) < 4e15:  # within 2**52: n and n / 10**9 are exact and correctly rounded
        n = round(y)
        if abs(y - n) < 0.25:  # far from a half: the product's rounding cannot matter
            return n / 1e9 if n else 0.0 * t  # (a zero keeps t's sign, as round's does)
    return round(t, 9)


def standing_slot(hand: tuple[float, float], bar_yaw: float, heading: float) -> tuple[float, float]:
    """Where a person holding the bar's end at ``hand`` stands: 0.1 m past it, 0.15 m back."""
    return (
        hand[0] + 0.1 * math.cos(bar_yaw) - 0.15 * math.cos(heading),
        hand[1] + 0.1 * math.sin(bar_yaw) - 0.15 * math.sin(heading),
    )


@record
class HumanAction:
    """What the person does this tick: walk, hold their hand, press buttons.

    ``walk_velocity`` is the body's velocity (m/s, map frame); ``hand_offset`` is where
    they hold their hand relative to their body at the start of the tick (m, map frame),
    and ``hand_velocity`` how it moves during the tick. The arm, a spring-damper, pulls the
    bar's end towards the hand; the hand stays within the arm's reach of the body.
    """

    walk_velocity: tuple[float, float] = (0.0, 0.0)
    hand_offset: tuple[float, float] = (0.0, 0.0)
    buttons: tuple[bool, ...] = (False,) * 5
    hand_velocity: tuple[float, float] | None = None  # None: the hand moves with the body
    grip: bool = True  # False: the person has let go of the bar
    force: tuple[float, float] | None = None  # a force applied as is (a fault), not by the arm


@record
class Contact:
    """A contact that began: when, which body (``bar``, ``robot``, ``human``), where."""

    t: float
    body: str
    x: float
    y: float


@record
class WorldState:
    """The true state of the world after a tick (map frame, SI)."""

    t: float
    robot: Pose2D
    robot_twist: Twist2D
    human: Pose2D
    human_velocity: tuple[float, float]
    bar_angle: float
    grasp: tuple[float, float]  # the bar's near end, in the gripper
    handle: tuple[float, float]  # the bar's far end, in the person's hand
    handle_velocity: tuple[float, float]
    human_force: tuple[float, float]  # the person's arm force on the bar
    wrench: Wrench2D  # true force the bar exerts on the robot, sensor frame
    arm_yaw: float  # bar yaw relative to the robot heading (the arm's joint reading)
    clearance_m: float  # smallest clearance of robot, bar and person this tick
    contacts: int
