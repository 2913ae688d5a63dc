"""What a simulated person knows that the robot does not, and how they plan with it."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import shapely
from shapely.geometry import Polygon

from cocarry.errors import PlanningError
from cocarry.params import PlannerParams
from cocarry.planning import shared
from cocarry.planning.obstacles import ObstacleMap
from cocarry.planning.route import Route
from cocarry.planning.search import CostField, GridPlanner


@dataclass(frozen=True)
class Sign:
    """A forbidden-route sign at ``position``, legible within ``sight_range_m`` in line of sight.

    Once read, the person treats ``forbidden`` (a region of the map) as impassable.
    """

    position: tuple[float, float]
    sight_range_m: float
    forbidden: Polygon


@dataclass(frozen=True)
class Passage:
    """A narrow passage the person knows the pair can cross in line, and prefers to."""

    region: Polygon


def can_see(eye: tuple[float, float], sign: Sign, obstacles: ObstacleMap) -> bool:
    """True when ``sign`` is within sight range of ``eye`` and nothing stands between them."""
    dx, dy = sign.position[0] - eye[0], sign.position[1] - eye[1]
    dist = math.hypot(dx, dy)
    if dist > sign.sight_range_m:
        return False
    if dist < 1e-6 or not obstacles.polygons:
        return True
    # stop just short of the sign, which may hang on an obstacle's face
    k = max(0.0, (dist - 0.1) / dist)
    sight = shapely.LineString([eye, (eye[0] + k * dx, eye[1] + k * dy)])
    return not bool(shapely.intersects(obstacles.union, sight))


class PersonalPlanner:
    """The person's own route planner, over the map plus the regions they know are forbidden."""

    def __init__(self, obstacles: ObstacleMap, params: PlannerParams) -> None:
        self._obstacles = obstacles
        self._params = params
        self._planners: dict[frozenset[int], GridPlanner] = {}
        self._forbidden: list[Polygon] = []
        # the field to a goal depends on nothing else: plan it once per map and goal
        self._fields: dict[tuple[int, tuple[float, float], float], CostField] = {}

    def forbid(self, region: Polygon) -> None:
        self._forbidden.append(region)

    def _planner(self) -> GridPlanner:
        key = frozenset(range(len(self._forbidden)))
        if key not in self._planners:
            m = self._obstacles
            self._planners[key] = shared.planner_for(
                m.bounds, [*m.polygons, *self._forbidden], m.reach_m, self._params
            )
        return self._planners[key]

    def route(
        self, start: tuple[float, float], goal: tuple[float, float], inflation_m: float
    ) -> Route | None:
        """Their route from ``start`` to ``goal``, or ``None`` when they see none."""
        try:
            key = (len(self._forbidden), (float(goal[0]), float(goal[1])), inflation_m)
            if key not in self._fields:
                self._fields[key] = shared.field(self._planner(), goal, inflation_m)
            field = self._fields[key]
            return field.route(start[0], start[1], search_radius_m=3.0)
        except PlanningError:
            return None


def direction_along(route: Route, x: float, y: float, ahead_m: float) -> tuple[float, float]:
    """Unit vector from ``(x, y)`` to the route point ``ahead_m`` past the nearest one."""
    s = route.progress(x, y)
    px, py = route.point_at(s + ahead_m)
    d = np.hypot(px - x, py - y)
    if d < 1e-6:
        return 0.0, 0.0
    return float((px - x) / d), float((py - y) / d)
