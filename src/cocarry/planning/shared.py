"""Cost fields, planners and obstacle maps shared by the episodes of one process.

Each episode builds its robot's cycle and its person afresh, and each plans the same few
fields on the same map: towards the task's goal for each formation, and the person's own
with the regions they learn are forbidden. A field gives the full Dijkstra's values
whatever was asked of it before (:mod:`cocarry.planning.kernels`), so the field one
episode planned serves the next on an equal grid unchanged, already searched as far as
the last one needed, and the results are the same as with a field of its own (tested).

The caches are small and least-recently-used, and hold only grids of up to a million
cells (a large map's field is too big to keep around). Each thread has its own: a field's
search moves on with every route asked of it, so two threads never share one.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable, Sequence
from typing import TypeVar

from shapely.geometry import Polygon

from cocarry.params import PlannerParams
from cocarry.planning.grid import rasterise
from cocarry.planning.obstacles import ObstacleMap
from cocarry.planning.search import CostField, Disc, GridPlanner, KeepOff

MAX_CELLS = 1_000_000  # larger grids are planned afresh each time
_MAX_FIELDS = 32
_MAX_PLANNERS = 8

_T = TypeVar("_T")
_local = threading.local()  # this thread's caches: fields, planners and obstacle maps


def _caches() -> dict[str, OrderedDict]:
    caches = getattr(_local, "caches", None)
    if caches is None:
        caches = _local.caches = {
            "fields": OrderedDict(),
            "planners": OrderedDict(),
            "maps": OrderedDict(),
        }
    return caches


def field(
    planner: GridPlanner,
    goal: tuple[float, float],
    inflation_m: float,
    discs: Sequence[Disc] = (),
    keep_off: KeepOff | None = None,
) -> CostField:
    """``planner.plan(goal, inflation_m, discs, keep_off)``, or the field planned before for
    an equal grid, planner and request."""
    grid = planner.grid
    if grid.occupied.size > MAX_CELLS:
        return planner.plan(goal, inflation_m, discs, keep_off)
    key = (
        grid.fingerprint,
        planner.engine,
        planner.params,
        planner.disc_margin_m,
        (float(goal[0]), float(goal[1])),
        float(inflation_m),
        tuple(tuple(float(v) for v in d) for d in discs),
        keep_off,
    )
    return _cached(
        "fields", _MAX_FIELDS, key, lambda: planner.plan(goal, inflation_m, discs, keep_off)
    )


def planner(obstacles: ObstacleMap, params: PlannerParams) -> GridPlanner:
    """A planner on ``obstacles`` rasterised at ``params.resolution_m``, or the one made
    before for an equal map and parameters."""
    return planner_for(obstacles.bounds, obstacles.polygons, obstacles.reach_m, params)


def planner_for(
    bounds: Sequence[float], polygons: Sequence[Polygon], reach_m: float, params: PlannerParams
) -> GridPlanner:
    """:func:`planner` for the map ``ObstacleMap(bounds, polygons, reach_m=reach_m)``,
    which is only made when no planner for an equal one is kept."""
    key = (
        tuple(float(v) for v in bounds),
        tuple(p.wkb for p in polygons),
        float(reach_m),
        params,
    )

    def make() -> GridPlanner:
        obstacles = ObstacleMap(tuple(bounds), list(polygons), reach_m=reach_m)
        return GridPlanner(rasterise(obstacles, params.resolution_m), params)

    made = _cached("planners", _MAX_PLANNERS, key, make)
    if made.grid.occupied.size > MAX_CELLS:  # too big to keep: made afresh next time
        _caches()["planners"].pop(key, None)
    return made


def obstacles(bounds: Sequence[float], polygons: Sequence[Polygon], reach_m: float) -> ObstacleMap:
    """``ObstacleMap(bounds, polygons, reach_m=reach_m)``, or the one made before for an
    equal map (an obstacle map does not change once made)."""
    key = (tuple(float(v) for v in bounds), tuple(p.wkb for p in polygons), float(reach_m))
    return _cached(
        "maps",
        _MAX_PLANNERS,
        key,
        lambda: ObstacleMap(tuple(bounds), list(polygons), reach_m=reach_m),
    )


def clear() -> None:
    """Forget every field, planner and obstacle map this thread shares."""
    for cache in _caches().values():
        cache.clear()


def _cached(name: str, size: int, key: Hashable, make: Callable[[], _T]) -> _T:
    cache = _caches()[name]
    if key in cache:
        cache.move_to_end(key)
        return cache[key]
    value = make()  # (an error is raised, not kept)
    cache[key] = value
    while len(cache) > size:
        cache.popitem(last=False)
    return value


__all__ = ["MAX_CELLS", "clear", "field", "obstacles", "planner", "planner_for"]
