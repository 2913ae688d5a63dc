"""Routes over (cell, formation): one search that knows both footprints.

The graph has two layers of the planner's grid, one per formation. In each layer a cell is
blocked by that formation's inflation, and a step costs what it costs the planner
(:mod:`cocarry.planning.search`: its length weighted by the clearance cost of its two
cells). The in-line layer prices clearance as the robot's own in-line routes do
(:meth:`~cocarry.params.PlannerParams.keep_off`), and its steps count ``in_line_factor``
times. Between the layers, a cell where the bar can turn — the grid's clearance there is at
least :attr:`~cocarry.params.PairGeometry.turn_room_m`, so the far end and the person
swing round without touching — has a switch edge each way of half ``switch_cost_m``.
Turning back side by side costs ``in_line_factor ×`` :data:`WORTH_TURNING_BACK_M` more:
between two in-line stretches, a side-by-side one shorter than 3 m is carried in line
rather than turned for twice. The start's own cell may switch as well, wherever it is: a
pair with no room to turn ahead turns where it stands, as it would have to.

``in_line_factor`` is the policy: :data:`ONLY_WHERE_NEEDED` (the policy ``when_needed``)
makes a metre in line cost as much as a hundred side by side, so the route goes in line
only where the side-by-side footprint has no way, and switches at the last place with
room before such a stretch and back at the first one past it; ``1 / shorter_factor``
(``when_shorter``) takes an in-line way when it, with its switches, is that much shorter.

One Dijkstra over both layers (scipy's, on the explicit graph the planner's scipy engine
builds) gives the route and its legs: :func:`plan_over_formations`. On a map larger than
:data:`WINDOW_M` around the pair, it searches that window only (a building's 1000² cells
would take two layers of 18 million edges), towards where a given route to the goal
leaves it: the switches it places are the near ones, and the pair stays in line to the
goal when the in-line leg reaches the window's edge. Where the window's route has no
in-line leg (the narrow part lies beyond it: a goal in an office off a long corridor),
the whole map is searched.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from cocarry.errors import UnreachableGoalError
from cocarry.params import PairGeometry
from cocarry.planning.grid import OccupancyGrid
from cocarry.planning.search import Disc, GridPlanner
from cocarry.types import Formation

ONLY_WHERE_NEEDED = 100.0  # the in-line factor of the policy when_needed
WINDOW_M = 15.0  # m: the search looks this far round the pair (a square twice as wide)
WORTH_TURNING_BACK_M = 3.0  # a side-by-side stretch shorter than this is carried in line
_START_SEARCH_M = 1.5  # a start in a blocked cell leaves through a free one this near
_LAYERS = (Formation.SIDE_BY_SIDE, Formation.IN_LINE)


class Leg(NamedTuple):
    """A stretch of a route in one formation: its cells' centres (k, 2), the first where the
    pair starts the leg (where it switched into this formation, or the start's cell)."""

    formation: Formation
    points: NDArray[np.float64]


def arrival_formation(
    grid: OccupancyGrid, goal: tuple[float, float], geometry: PairGeometry
) -> Formation | None:
    """The formation the pair can stand at ``goal`` in: side by side where the goal has
    that footprint's clearance, in line where it has only the in-line pair's (an office
    behind a door, a corridor's end), None where neither fits or the goal is off the map.
    The planner blocks a cell by the same rule (:meth:`GridPlanner.blocked_mask`)."""
    gx, gy = goal
    rows, cols = grid.shape
    res = grid.resolution_m
    if not (grid.x0 <= gx <= grid.x0 + cols * res and grid.y0 <= gy <= grid.y0 + rows * res):
        return None  # (outside, or not finite)
    row, col = grid.cell_of(gx, gy)
    if grid.occupied[row, col]:
        return None
    clearance = float(grid.clearance_m[row, col])
    for formation in _LAYERS:
        if clearance >= geometry.inflation_m(formation):
            return formation
    return None


def goal_clearance_message(
    grid: OccupancyGrid, goal: tuple[float, float], geometry: PairGeometry
) -> str:
    """Why no formation stands at ``goal``: the clearance it has and the ones it needs."""
    gx, gy = goal
    row, col = grid.cell_of(gx, gy)
    if grid.occupied[row, col]:
        return f"goal ({gx:.2f}, {gy:.2f}) is inside an obstacle"
    return (
        f"goal ({gx:.2f}, {gy:.2f}) is {float(grid.clearance_m[row, col]):.2f} m from the "
        f"nearest obstacle or wall, but the pair needs {geometry.in_line_inflation_m:.2f} m "
        f"of clearance in line ({geometry.side_by_side_inflation_m:.2f} m side by side)"
    )


def plan_over_formations(
    planner: GridPlanner,
    geometry: PairGeometry,
    start: tuple[float, float],
    formation: Formation,
    goal: tuple[float, float],
    discs: Sequence[Disc] = (),
    in_line_factor: float = ONLY_WHERE_NEEDED,
    toward: NDArray[np.float64] | None = None,
) -> tuple[Leg, ...]:
    """The cheapest route from ``start``, in ``formation`` now, to ``goal`` in either
    formation, as its legs (see the module). ``toward``: route points (k, 2) from the
    start to the goal; where the goal lies beyond :data:`WINDOW_M`, the search ends at the
    last of them within the window instead. Raises
    :class:`~cocarry.errors.UnreachableGoalError` when neither footprint reaches the goal."""
    from scipy.sparse import csr_matrix  # imported here: slow to import, and rarely needed
    from scipy.sparse.csgraph import dijkstra

    near, near_goal = _window(planner, start, goal, toward)
    if near is not planner:  # the window first; the whole map when it has no in-line leg
        legs = plan_over_formations(
            near, geometry, start, formation, near_goal, discs, in_line_factor
        )
        if any(leg.formation is Formation.IN_LINE for leg in legs):
            return legs
    grid, params = planner.grid, planner.params
    n = grid.occupied.size
    neighbours = planner.graph.neighbours
    blocked, weights = [], []
    for layer in _LAYERS:
        own = layer is Formation.IN_LINE
        mask, layer_weights = planner.explicit_weights(
            geometry.inflation_m(layer), discs, params.keep_off(own_in_line=own)
        )
        blocked.append(mask.ravel())
        weights.append(layer_weights * (in_line_factor if own else 1.0))
    first = _start_node(grid, blocked, formation, start)
    turn = np.flatnonzero(
        (grid.clearance_m.ravel() >= geometry.turn_room_m) & ~blocked[0] & ~blocked[1]
    )
    half = 0.5 * params.switch_cost_m
    # into line, and back: with a pocket of side by side under WORTH_TURNING_BACK_M between
    # two in-line stretches cheaper carried in line (its metres cost in_line_factor - 1 more)
    extra = max(0.0, (in_line_factor - 1.0) * WORTH_TURNING_BACK_M - params.switch_cost_m)
    switch = (half, half + extra)
    cells = np.repeat(np.arange(n, dtype=np.int32), 8)  # (int32: 2·n is far below 2³¹)
    turn = turn.astype(np.int32)
    tails, heads, costs = [], [], []
    for k in range(2):
        ok = np.isfinite(weights[k]).ravel()
        tails += [cells[ok] + k * n, turn + k * n]
        heads += [neighbours.ravel()[ok] + k * n, turn + (1 - k) * n]
        costs += [weights[k].ravel()[ok], np.full(turn.size, switch[k])]
    here, other = first % n, (1 - first // n) * n + first % n
    if not blocked[other // n][here]:  # the start's own cell: turning where it stands
        tails.append(np.array([first], dtype=np.int32))
        heads.append(np.array([other], dtype=np.int32))
        costs.append(np.array([switch[first // n]]))
    graph = csr_matrix(
        (np.concatenate(costs), (np.concatenate(tails), np.concatenate(heads))),
        shape=(2 * n, 2 * n),
    )
    dist, pred = dijkstra(graph, directed=True, indices=first, return_predecessors=True)
    row, col = grid.cell_of(*goal)
    ends = [k * n + row * grid.shape[1] + col for k in range(2)]
    end = min(ends, key=lambda node: dist[node])
    if not math.isfinite(dist[end]):
        raise UnreachableGoalError(
            f"no collision-free route from ({start[0]:.2f}, {start[1]:.2f}) to goal "
            f"({goal[0]:.2f}, {goal[1]:.2f}) side by side or in line"
        )
    return _legs(grid, _walk(pred, first, end), n)


def _window(
    planner: GridPlanner, at: tuple[float, float], goal: tuple[float, float], toward
) -> tuple[GridPlanner, tuple[float, float]]:
    """The planner on the grid within :data:`WINDOW_M` of ``at``, and the goal there: the
    goal itself when inside, else the last point of ``toward`` inside (half a metre from
    the window's edge). The planner itself when the window holds the whole grid."""
    grid = planner.grid
    rows, cols = grid.shape
    res, k = grid.resolution_m, math.ceil(WINDOW_M / grid.resolution_m)
    row, col = grid.cell_of(*at)
    r0, r1, c0, c1 = (
        max(0, row - k),
        min(rows, row + k + 1),
        max(0, col - k),
        min(cols, col + k + 1),
    )
    if (r0, r1, c0, c1) == (0, rows, 0, cols):
        return planner, goal
    x0, y0 = grid.x0 + c0 * res, grid.y0 + r0 * res
    x1, y1 = grid.x0 + c1 * res, grid.y0 + r1 * res

    def inside(p) -> bool:
        return x0 + 0.5 <= p[0] <= x1 - 0.5 and y0 + 0.5 <= p[1] <= y1 - 0.5

    if not inside(goal):
        if toward is None or not len(toward) or not inside(toward[0]):
            raise UnreachableGoalError(f"goal ({goal[0]:.2f}, {goal[1]:.2f}) beyond the window")
        last = next((i for i, p in enumerate(toward) if not inside(p)), len(toward)) - 1
        goal = (float(toward[last][0]), float(toward[last][1]))
    sub = OccupancyGrid(x0, y0, res, grid.occupied[r0:r1, c0:c1], grid.clearance_m[r0:r1, c0:c1])
    return GridPlanner(sub, planner.params, planner.engine, planner.disc_margin_m), goal


def _start_node(grid, blocked: list[NDArray[np.bool_]], formation: Formation, at) -> int:
    """The graph node the route starts from: the start's cell in its formation's layer, or
    else in the other one (a pair with no room for its formation here turns where it
    stands: as it must, to get anywhere); where neither is free, the nearest free cell
    within :data:`_START_SEARCH_M` of either layer (of the formation's own, at equal
    distance)."""
    rows, cols = grid.shape
    row, col = grid.cell_of(*at)
    order = (0, 1) if formation is Formation.SIDE_BY_SIDE else (1, 0)
    for layer in order:
        if not blocked[layer][row * cols + col]:
            return layer * rows * cols + row * cols + col
    k = math.ceil(_START_SEARCH_M / grid.resolution_m)
    r0, r1 = max(0, row - k), min(rows, row + k + 1)
    c0, c1 = max(0, col - k), min(cols, col + k + 1)
    nearest = []
    for layer in order:
        rr, cc = np.nonzero(~blocked[layer].reshape(rows, cols)[r0:r1, c0:c1])
        if rr.size:
            d2 = (rr + r0 - row) ** 2 + (cc + c0 - col) ** 2
            best = int(np.argmin(d2))
            cell = int((rr[best] + r0) * cols + cc[best] + c0)
            nearest.append((int(d2[best]), len(nearest), layer * rows * cols + cell))
    if nearest and min(nearest)[0] <= k * k:
        return min(nearest)[2]
    raise UnreachableGoalError(
        f"no free cell within {_START_SEARCH_M} m of ({at[0]:.2f}, {at[1]:.2f}) "
        "for either formation"
    )


def _walk(pred: NDArray[np.int32], first: int, end: int) -> NDArray[np.int64]:
    """The nodes from ``first`` to ``end`` along the search's predecessors."""
    nodes = [end]
    while nodes[-1] != first:
        nodes.append(int(pred[nodes[-1]]))
    return np.array(nodes[::-1], dtype=np.int64)


def _legs(grid, nodes: NDArray[np.int64], n: int) -> tuple[Leg, ...]:
    """The route's nodes as legs, one per run of nodes in one layer."""
    layer = nodes // n
    cuts = np.flatnonzero(np.diff(layer)) + 1
    legs = []
    for part in np.split(nodes, cuts):
        legs.append(Leg(_LAYERS[int(part[0] // n)], grid.centres(part % n)))
    return tuple(legs)
