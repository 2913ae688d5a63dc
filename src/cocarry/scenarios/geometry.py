"""The scenario's geometry checked before anything runs: polygons, the goal, the start
(robot, the person's place, the bar), a route for the pair, and the slips of units that
geometry gives away (a heading in degrees, a sight range in centimetres)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from cocarry.errors import InvalidInputError, PlanningError
from cocarry.params import CycleParams
from cocarry.planning.formations import arrival_formation, goal_clearance_message
from cocarry.planning.grid import OccupancyGrid, rasterise
from cocarry.planning.obstacles import ObstacleMap
from cocarry.planning.search import GridPlanner
from cocarry.scenarios.schema import Scenario, polygon_is_valid
from cocarry.scenarios.strict import _Locator
from cocarry.sim.state import standing_slot
from cocarry.types import Formation
from cocarry.yamlfiles import beyond_a_turn

LARGE_M = 100.0  # an arena side beyond which a grid too large suggests centimetres
MAX_EXTENT_M = 10_000.0  # a shape's number beyond this is beyond any arena (sides ≤ 1000 m)


def _beyond_any_arena(
    shape: Any, origin: tuple[float, float]
) -> tuple[tuple[Any, ...], str] | None:
    """The field of a shape (obstacle, region) holding a number no arena reaches, and why;
    None when every number is within reach: a size or radius, or a place (from the arena's
    ``origin``), beyond :data:`MAX_EXTENT_M`. Such a number overflows the shape's area and
    would read as "no area" or be drawn as nothing."""
    fields: list[tuple[tuple[Any, ...], float]] = []
    for name in ("center", "size", "points", "radius"):
        value = getattr(shape, name, None)
        if isinstance(value, int | float):
            fields.append(((name,), value))
        elif name == "size" and value is not None:
            fields.extend(((name, i), v) for i, v in enumerate(value))
        elif value is not None:
            places = [value] if name == "center" else value
            for i, place in enumerate(places):
                at = (name,) if name == "center" else (name, i)
                fields.extend(
                    ((*at, j), v - o) for j, (v, o) in enumerate(zip(place, origin, strict=True))
                )
    for path, value in fields:
        if not abs(value) <= MAX_EXTENT_M:
            return path, (
                f"{value:g} m is beyond any arena (a side is at most 1000 m, a shape within "
                f"{MAX_EXTENT_M:g} m of its origin): is it in metres?"
            )
    return None


def _obstacle_name(i: int) -> str:
    """An obstacle as a message names it: its YAML index, and its place in the list."""
    return f"obstacles[{i}] (the {_ordinal(i + 1)} obstacle)"


def _ordinal(n: int) -> str:
    suffix = "th" if 10 <= n % 100 <= 20 else {1: "st", 2: "nd", 3: "rd"}.get(n % 10, "th")
    return f"{n}{suffix}"


def check_geometry(
    s: Scenario, params: CycleParams, loc: _Locator, extra: Sequence[Any] = ()
) -> tuple[ObstacleMap, OccupancyGrid]:
    import shapely

    shapes = [(("obstacles", i), o) for i, o in enumerate(s.obstacles)]
    shapes += [(("passages", i, "region"), p.region) for i, p in enumerate(s.passages)]
    shapes += [(("signs", i, "forbidden"), sign.forbidden) for i, sign in enumerate(s.signs)]
    origin = s.arena.origin if s.arena is not None else (0.0, 0.0)
    for where, shape in shapes:
        problem = _beyond_any_arena(shape, origin)
        if problem is not None:
            raise loc.error((*where, *problem[0]), problem[1])
        why = beyond_a_turn("the yaw", getattr(shape, "yaw", 0.0))
        if why:
            raise loc.error((*where, "yaw"), why)
    polygons = s.obstacle_polygons()
    for i, poly in enumerate(polygons):
        if not polygon_is_valid(poly):
            raise loc.error(
                ("obstacles", i), "the polygon is not valid (self-intersecting or no area)"
            )
    for i, passage in enumerate(s.passages):
        if not polygon_is_valid(passage.region.polygon()):
            raise loc.error(
                ("passages", i, "region"),
                "the region is not a valid polygon (self-intersecting or no area)",
            )
    for i, sign in enumerate(s.signs):
        if not polygon_is_valid(sign.forbidden.polygon()):
            raise loc.error(("signs", i, "forbidden"), "the region is not a valid polygon")
    named = [(_obstacle_name(i), poly) for i, poly in enumerate(polygons)]
    named += [("an occupied cell of the map", poly) for poly in extra]
    polygons = [poly for _, poly in named]
    try:
        obstacles = ObstacleMap(s.bounds(), polygons)
    except InvalidInputError as err:
        raise loc.error(("obstacles",), str(err)) from None
    x0, y0, x1, y1 = s.bounds()
    gx, gy = s.goal
    if not (x0 < gx < x1 and y0 < gy < y1):
        raise loc.error(
            ("goal",), f"goal ({gx}, {gy}) is outside the {x1 - x0:g} × {y1 - y0:g} m arena"
        )
    for name, poly in named:
        if poly.contains(shapely.Point(gx, gy)):
            raise loc.error(("goal",), f"goal ({gx}, {gy}) is inside {name}")
    g = params.geometry
    x, y, th = s.start.robot
    why = beyond_a_turn("the heading", th, "headings")
    if why:
        raise loc.error(("start", "robot"), why)
    diagonal = math.hypot(x1 - x0, y1 - y0)
    for i, sign in enumerate(s.signs):
        if sign.sight_range > 2 * diagonal:
            raise loc.error(
                ("signs", i, "sight_range"),
                f"{sign.sight_range:g} m is more than twice the arena's {diagonal:.1f} m "
                "diagonal: in metres?",
            )
    robot = shapely.Point(x, y).buffer(g.robot_radius_m)
    arena = shapely.box(x0, y0, x1, y1)
    if not arena.contains(robot):
        raise loc.error(("start", "robot"), f"the robot at ({x}, {y}) is not inside the arena")
    for name, poly in named:
        if poly.intersects(robot):
            raise loc.error(("start", "robot"), f"the robot at ({x}, {y}) overlaps {name}")
    formation = Formation(s.start.formation)
    yaw = th + g.bar_yaw(formation)
    c, sn = math.cos(th), math.sin(th)
    gx, gy = x + c * g.grasp_x_m - sn * g.grasp_y_m, y + sn * g.grasp_x_m + c * g.grasp_y_m
    hx, hy = gx + g.bar_length_m * math.cos(yaw), gy + g.bar_length_m * math.sin(yaw)
    px, py = standing_slot((hx, hy), yaw, th)  # where the simulated person stands
    person = shapely.Point(px, py).buffer(g.human_radius_m)
    if not arena.contains(person):
        raise loc.error(("start",), f"the person's place ({px:.2f}, {py:.2f}) is outside the arena")
    bar = shapely.LineString([(gx, gy), (hx, hy)]).buffer(0.02)
    for name, poly in named:
        for what, shape in ((f"the person's place ({px:.2f}, {py:.2f})", person), ("the bar", bar)):
            if poly.intersects(shape):
                raise loc.error(("start",), f"{what} overlaps {name}")
    try:
        grid = rasterise(obstacles, params.planner.resolution_m)
    except InvalidInputError as err:
        raise loc.error(("arena",), str(err)) from None
    planner = GridPlanner(grid, params.planner)
    arrival = arrival_formation(grid, s.goal, g)  # side by side where it fits, else in line
    if arrival is None:
        raise loc.error(("goal",), goal_clearance_message(grid, s.goal, g))
    try:
        planner.plan(s.goal, g.inflation_m(arrival))
    except PlanningError as err:
        raise loc.error(("goal",), str(err)) from None
    try:
        planner.plan(s.goal, g.in_line_inflation_m).route_from((gx + hx) / 2, (gy + hy) / 2)
    except PlanningError as err:
        raise loc.error(("goal",), f"no route at all from the start: {err}") from None
    return obstacles, grid
