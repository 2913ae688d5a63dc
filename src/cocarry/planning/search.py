"""Optimal grid search: a cost-to-go field from the goal over an 8-connected grid.

A query searches from the goal (numba's compiled kernel over the implicit grid with the
extra ``fast``, only as far as each route needs; else Dijkstra's search over an explicit
graph, every cell at once: scipy's, or the same in plain Python for a command that plans a
few routes and ends, see ``explicit``; identical routes and fields, see ``kernels``) over an octile
graph — straight steps cost one cell, diagonal steps √2 cells, and a diagonal step may not
cut the corner of a blocked cell — with each step's length weighted by the mean cell cost
of its two ends. The result is a field: the optimal route from *any* start follows its
predecessors, so the robot gets a new route from wherever it has been pushed to without a
new search, and only a changed goal, formation or virtual obstacle needs one.

A cell is blocked when its clearance is below the formation's inflation radius or it lies
within a virtual obstacle grown by that radius. Past the inflation the cost grows towards
the obstacles: ``1 + clearance_weight·(1 - (clearance - inflation)/band)²`` inside the band.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np
from numpy.typing import NDArray

from cocarry.errors import GoalBlockedError, StartBlockedError, UnreachableGoalError
from cocarry.params import PlannerParams
from cocarry.planning.explicit import (
    NO_PRED,
    STEPS,
    ExplicitGraph,
    distances,
    explicit_graph,
    predecessors_from,
    step_weights,
)
from cocarry.planning.grid import OccupancyGrid
from cocarry.planning.route import Route

if TYPE_CHECKING:
    from cocarry.planning.kernels import LazySearch

Disc = tuple[float, float, float]  # x, y, radius (m)
KeepOff = tuple[float, float]  # the clearance cost's weight and band (m)

_NONE = np.zeros(0, dtype=np.int64)  # no chain known yet


class LastChain(NamedTuple):
    """The chain a field followed last, as the compiled route takes it: its cells sorted
    with each one's place in the chain, and the chain's centres and step lengths."""

    known: NDArray[np.int64]
    known_at: NDArray[np.int64]
    centres: NDArray[np.float64]
    steps: NDArray[np.float64]


NO_CHAIN = LastChain(_NONE, _NONE, np.zeros((0, 2)), np.zeros(0))


@dataclass
class ChainMemo:
    """What a cost field keeps of the routes asked of it: the last chain of cells it
    followed to the goal (their centres and step lengths), so that the next route from a
    cell on it costs only its new cells, and every cell's next cell once asked for."""

    cells: NDArray[np.int64] | None = None
    centres: NDArray[np.float64] | None = None
    steps: NDArray[np.float64] | None = None
    known: LastChain = NO_CHAIN  # compiled: the chain sorted, with each cell's place
    where: dict[int, int] = field(default_factory=dict)  # plain: each cell's place
    pred: NDArray[np.int32] | None = None

    def forget_chain(self) -> None:
        """Forget the last chain (a route from the goal is not one to build on)."""
        self.cells = self.centres = self.steps = None
        self.known = NO_CHAIN
        self.where = {}


@dataclass(frozen=True)
class CostField:
    """Cost-to-go (m, weighted) from every cell to ``goal``, and each cell's next step.

    With the compiled engine the field is searched only as far as its queries need
    (``search``, resumed by each :meth:`route_from`); :attr:`cost_to_go` and
    :attr:`next_cell` complete it. Either way every value read is the full Dijkstra's.
    """

    grid: OccupancyGrid
    goal: tuple[float, float]
    inflation_m: float
    discs: tuple[Disc, ...]
    blocked: NDArray[np.bool_]
    dist: NDArray[np.float64]  # final where searched (everywhere without ``search``)
    pred: NDArray[np.int32] | None = None  # every cell's next cell, when computed
    search: LazySearch | None = field(default=None, compare=False, repr=False)

    memo: ChainMemo = field(default_factory=ChainMemo, compare=False, repr=False)

    @property
    def cost_to_go(self) -> NDArray[np.float64]:
        """Every cell's cost-to-go (inf where the goal cannot be reached)."""
        if self.search is not None:
            self.search.finish()
        return self.dist

    @property
    def next_cell(self) -> NDArray[np.int32]:
        """Every cell's next cell towards the goal (``-9999`` at the goal, unreachable)."""
        if self.pred is not None:
            return self.pred
        memo = self.memo
        if memo.pred is None:
            from cocarry.planning.kernels import grid_predecessors

            lazy = self.search
            assert lazy is not None
            lazy.finish()
            memo.pred = grid_predecessors(lazy.graph, self.dist)
        return memo.pred

    def _dist_at(self, cell: int) -> float:
        if self.search is not None:
            self.search.towards(cell)
        return float(self.dist[cell])

    def _chain(
        self, start: int
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
        """The cells from ``start`` to the goal along the next cells, their centres (n, 2)
        and the lengths of the steps between the centres (n - 1,).

        The chain from a cell is unique, so once the walk meets a cell of the last chain
        it follows that chain to the goal, and the centres and step lengths of that part
        are the last chain's: the route from a pair moving along its route costs only the
        few new cells (each value computed as it would be afresh, element by element).
        """
        memo = self.memo
        last = memo.cells
        if self.search is not None:  # compiled: the walk, centres and steps in one call
            known = memo.known
            new, joined, head, head_steps = self.search.walk(
                start, known.known, known.known_at, self.grid
            )
        else:
            where = memo.where
            cells = []
            node = start
            joined = -1
            for _ in range(self.dist.size):
                if node in where:
                    joined = where[node]
                    break
                cells.append(node)
                node = int(self.pred[node])  # type: ignore[index]
                if node == NO_PRED:
                    break
            new = np.asarray(cells, dtype=np.int64)
            head = self.grid.centres(new)
            if joined >= 0 and new.size:
                assert memo.centres is not None
                head_steps = _step_lengths(np.concatenate([head, memo.centres[joined:][:1]]))
            else:
                head_steps = _step_lengths(head)
        if joined >= 0 and not new.size:  # the start is on the last chain: a view of it
            assert last is not None and memo.centres is not None and memo.steps is not None
            return last[joined:], memo.centres[joined:], memo.steps[joined:]
        return self._remember(new, joined, head, head_steps)

    def _remember(
        self,
        new: NDArray[np.int64],
        joined: int,
        head: NDArray[np.float64],
        head_steps: NDArray[np.float64],
    ) -> tuple[NDArray[np.int64], NDArray[np.float64], NDArray[np.float64]]:
        """The chain of a walk (its new cells, centres and step lengths, joining the last
        chain at ``joined``, or not when -1), kept as the last chain when it has a new
        stretch (more than 8 new cells) or is the first."""
        memo = self.memo
        last = memo.cells
        if joined >= 0:
            assert last is not None and memo.centres is not None and memo.steps is not None
            chain = np.concatenate([new, last[joined:]])
            centres = np.concatenate([head, memo.centres[joined:]])
            steps = np.concatenate([head_steps, memo.steps[joined:]])
        else:
            chain, centres, steps = new, head, head_steps
        if new.size > 8 or last is None:  # a new stretch: remember this chain instead
            memo.cells = chain
            if self.search is not None:  # sorted, with each cell's place in the chain
                order = np.argsort(chain, kind="stable")
                memo.known = LastChain(chain[order], order, centres, steps)
            else:
                memo.where = {int(c): i for i, c in enumerate(chain)}
            memo.centres = centres
            memo.steps = steps
        return chain, centres, steps

    def reachable(self, x: float, y: float) -> bool:
        row, col = self.grid.cell_of(x, y)
        return math.isfinite(self._dist_at(row * self.grid.shape[1] + col))

    def route_from(self, x: float, y: float, search_radius_m: float = 1.5) -> NDArray[np.float64]:
        """The optimal route (k, 2) from ``(x, y)`` to the goal, both ends exact.

        A start in a blocked cell (inside the inflation, say) leaves through the nearest
        cell that reaches the goal, within ``search_radius_m``.
        """
        return self._route_points(self._start_cell(x, y, search_radius_m), x, y)[0]

    def _start_cell(self, x: float, y: float, search_radius_m: float) -> int:
        grid = self.grid
        cols = grid.shape[1]
        row, col = grid.cell_of(x, y)
        start = row * cols + col
        if not math.isfinite(self._dist_at(start)):
            start = self._nearest_reachable(row, col, search_radius_m)
            if start < 0:
                if grid.occupied[row, col]:
                    raise StartBlockedError(
                        f"start ({x:.2f}, {y:.2f}) is inside an obstacle with no free cell "
                        f"within {search_radius_m} m"
                    )
                raise UnreachableGoalError(
                    f"no collision-free route from ({x:.2f}, {y:.2f}) to goal "
                    f"({self.goal[0]:.2f}, {self.goal[1]:.2f}) for a pair needing "
                    f"{self.inflation_m:.2f} m of clearance"
                )
        return start

    def route(self, x: float, y: float, search_radius_m: float = 1.5) -> Route:
        """:meth:`route_from` as a :class:`Route` (the same as ``Route.from_points`` of it,
        with the step lengths of the part it shares with the last route reused)."""
        start = self._start_cell(x, y, search_radius_m)
        if self.search is not None:  # compiled: the walk and the route in one call
            new, joined, head, head_steps, points, s, xs, ys = self.search.route(
                start, x, y, self.goal, self.memo.known, self.grid
            )
            if new.size > 8 or self.memo.cells is None:
                self._remember(new, int(joined), head, head_steps)
            return Route.of_columns(points, s, xs, ys)
        points, centre_steps = self._route_points(start, x, y)
        m = len(points)
        if m == 2:
            steps = _step_lengths(points)
        else:  # the first and last steps end at the exact start and goal
            (x0, y0), (x1, y1) = points[:2].tolist()
            (xa, ya), (xb, yb) = points[m - 2 :].tolist()
            # np.hypot of the differences, as np.diff and np.hypot give them
            steps = np.concatenate(
                [
                    [np.hypot(x1 - x0, y1 - y0)],
                    centre_steps[1 : m - 2],
                    [np.hypot(xb - xa, yb - ya)],
                ]
            )
        return Route(points, np.concatenate([[0.0], np.cumsum(steps)]))

    def _route_points(
        self, start: int, x: float, y: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        _, centres, steps = self._chain(start)
        points = centres.copy()
        points[0] = (x, y)
        if len(points) == 1:
            points = np.vstack([points, self.goal])
        else:
            points[-1] = self.goal
        return points, steps

    def _nearest_reachable(self, row: int, col: int, radius_m: float) -> int:
        grid = self.grid
        rows, cols = grid.shape
        k = max(1, math.ceil(radius_m / grid.resolution_m))
        r0, r1 = max(0, row - k), min(rows, row + k + 1)
        c0, c1 = max(0, col - k), min(cols, col + k + 1)
        window = self.cost_to_go.reshape(rows, cols)[r0:r1, c0:c1]
        rr, cc = np.nonzero(np.isfinite(window))
        if rr.size == 0:
            return -1
        d2 = (rr + r0 - row) ** 2 + (cc + c0 - col) ** 2
        best = int(np.argmin(d2))
        if d2[best] > k * k:
            return -1
        return int((rr[best] + r0) * cols + cc[best] + c0)


def _step_lengths(points: NDArray[np.float64]) -> NDArray[np.float64]:
    """Lengths of the steps between consecutive points (n, 2), as ``Route.from_points``."""
    if len(points) < 2:
        return np.zeros(0)
    return np.hypot(*np.diff(points, axis=0).T)


ENGINES = ("auto", "numba", "scipy")


class GridPlanner:
    """Plans routes on one occupancy grid.

    ``engine``: ``"numba"`` searches the implicit grid with the compiled kernel (extra
    ``fast``), ``"scipy"`` builds the graph once and uses Dijkstra's search over it
    (:func:`~cocarry.planning.explicit.distances`: scipy's, or the same in plain Python
    for a short command's first small maps), ``"auto"`` (default) the first available.
    They give identical fields (see ``kernels``).

    ``disc_margin_m``: a virtual obstacle (a disc) blocks at least this far beyond its
    radius, whatever the inflation. The cycle gives the side-by-side pair's inflation: a
    way the person refused stays refused when the pair goes in line (grown by the in-line
    inflation only, a disc in a 3 m corridor left the in-line pair a way past it).
    """

    def __init__(
        self,
        grid: OccupancyGrid,
        params: PlannerParams | None = None,
        engine: str = "auto",
        disc_margin_m: float = 0.0,
    ) -> None:
        from cocarry.planning import kernels

        if engine not in ENGINES:
            raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
        if engine == "numba" and not kernels.HAVE_NUMBA:
            raise ImportError("the numba engine needs the fast extra: pip install 'cocarry[fast]'")
        self.grid = grid
        self.params = params or PlannerParams()
        self.disc_margin_m = float(disc_margin_m)
        self.engine = "numba" if engine == "auto" and kernels.in_use() else engine
        if self.engine == "auto":
            self.engine = "scipy"
        self._lengths = np.array([math.hypot(dr, dc) for dr, dc in STEPS]) * grid.resolution_m
        self._base: dict[
            tuple[float, KeepOff],
            tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64] | None],
        ] = {}
        self._graph: ExplicitGraph | None = None  # the scipy engine's (built once)

    @property
    def graph(self) -> ExplicitGraph:
        """The grid as an explicit graph (:mod:`cocarry.planning.explicit`), built once."""
        if self._graph is None:
            self._graph = explicit_graph(*self.grid.shape)
        return self._graph

    def explicit_weights(
        self, inflation_m: float, discs: Sequence[Disc] = (), keep_off: KeepOff | None = None
    ) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
        """The blocked cells and the weight (n, 8) of each step to the :attr:`graph`'s
        neighbours (``inf`` where none may be taken) for a pair needing ``inflation_m``
        among ``discs``, with :meth:`plan`'s clearance cost ``keep_off``."""
        blocked = self.blocked_mask(inflation_m, discs)
        keep_off = self.params.keep_off() if keep_off is None else keep_off
        cost = self._cell_cost(inflation_m, (float(keep_off[0]), float(keep_off[1])))
        return blocked, self._weights(slice(None), blocked, cost)

    def blocked_mask(self, inflation_m: float, discs: Sequence[Disc] = ()) -> NDArray[np.bool_]:
        """Cells the pair's reference point may not enter for this inflation and these discs."""
        blocked = self.grid.clearance_m < inflation_m
        blocked |= self.grid.occupied
        for x, y, r in discs:
            self._mark_disc(blocked, x, y, r + max(inflation_m, self.disc_margin_m))
        return blocked

    def _mark_disc(self, mask: NDArray[np.bool_], x: float, y: float, radius: float) -> None:
        g = self.grid
        rows, cols = g.shape
        c0 = max(0, int((x - radius - g.x0) // g.resolution_m))
        c1 = min(cols, int((x + radius - g.x0) // g.resolution_m) + 2)
        r0 = max(0, int((y - radius - g.y0) // g.resolution_m))
        r1 = min(rows, int((y + radius - g.y0) // g.resolution_m) + 2)
        if c0 >= c1 or r0 >= r1:
            return
        xs = g.x0 + (np.arange(c0, c1) + 0.5) * g.resolution_m
        ys = g.y0 + (np.arange(r0, r1) + 0.5) * g.resolution_m
        inside = (xs[None, :] - x) ** 2 + (ys[:, None] - y) ** 2 <= radius * radius
        mask[r0:r1, c0:c1] |= inside

    def _cell_cost(self, inflation_m: float, keep_off: KeepOff) -> NDArray[np.float64]:
        weight, band = keep_off
        extra = np.clip(1.0 - (self.grid.clearance_m - inflation_m) / band, 0.0, 1.0)
        return (1.0 + weight * extra**2).astype(np.float64).ravel()

    def _weights(
        self,
        rows_idx: NDArray[np.int64] | slice,
        blocked: NDArray[np.bool_],
        cost: NDArray[np.float64],
    ) -> NDArray[np.float64]:
        return step_weights(self.graph, self._lengths, rows_idx, blocked, cost)

    def _base_for(
        self, inflation_m: float, keep_off: KeepOff | None = None
    ) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64] | None]:
        """Per inflation and clearance cost (:meth:`plan`'s ``keep_off``), built once:
        blocked cells, cell costs and (scipy) the weights."""
        keep_off = self.params.keep_off() if keep_off is None else keep_off
        keep_off = (float(keep_off[0]), float(keep_off[1]))
        key = (round(float(inflation_m), 6), keep_off)
        if key not in self._base:
            blocked = self.blocked_mask(inflation_m)
            cost = self._cell_cost(inflation_m, keep_off)
            weights = self._weights(slice(None), blocked, cost) if self.engine == "scipy" else None
            self._base[key] = (blocked, cost, weights)
        return self._base[key]

    def plan(
        self,
        goal: tuple[float, float],
        inflation_m: float,
        discs: Sequence[Disc] = (),
        keep_off: KeepOff | None = None,
    ) -> CostField:
        """The cost-to-go field towards ``goal`` for a pair needing ``inflation_m`` of clearance,
        with the clearance cost ``keep_off`` (``(weight, band_m)``; the parameters'
        ``clearance_weight`` and ``clearance_band_m`` by default).

        Raises :class:`GoalBlockedError` when the goal is outside the arena, inside an
        obstacle or a virtual obstacle, or closer to one than the inflation allows.
        """
        g = self.grid
        gx, gy = goal
        xmin, ymin = g.x0, g.y0
        rows, cols = g.shape
        if not (math.isfinite(gx) and math.isfinite(gy)):
            raise GoalBlockedError(f"goal ({gx}, {gy}) is not finite")
        if not (
            xmin <= gx <= xmin + cols * g.resolution_m
            and ymin <= gy <= ymin + rows * g.resolution_m
        ):
            raise GoalBlockedError(f"goal ({gx:.2f}, {gy:.2f}) is outside the arena")
        blocked_base, cost, weights = self._base_for(inflation_m, keep_off)
        if discs:
            blocked = blocked_base.copy()
            for x, y, r in discs:
                self._mark_disc(blocked, x, y, r + max(inflation_m, self.disc_margin_m))
            changed = np.flatnonzero(blocked.ravel() != blocked_base.ravel())
            if changed.size and weights is not None:
                weights = weights.copy()
                touched = np.unique(
                    np.concatenate([changed, self.graph.neighbours[changed].ravel()])
                )
                weights[touched] = self._weights(touched, blocked, cost)
        else:
            blocked = blocked_base
        row, col = g.cell_of(gx, gy)
        if blocked[row, col]:
            clearance = float(g.clearance_m[row, col])
            if g.occupied[row, col]:
                why = "inside an obstacle"
            elif clearance < inflation_m:
                why = (
                    f"{clearance:.2f} m from the nearest obstacle or wall, but the pair "
                    f"needs {inflation_m:.2f} m of clearance"
                )
            else:
                why = "inside a virtual obstacle"
            raise GoalBlockedError(f"goal ({gx:.2f}, {gy:.2f}) is {why}")
        source = row * cols + col
        if self.engine == "numba":
            from cocarry.planning.kernels import LazySearch

            lazy = LazySearch(blocked, cost, self._lengths, source)
            return CostField(
                grid=g,
                goal=(float(gx), float(gy)),
                inflation_m=float(inflation_m),
                discs=tuple(discs),
                blocked=blocked,
                dist=lazy.dist,
                search=lazy,
            )
        else:
            dist = distances(self.graph, weights, source)
            pred = predecessors_from(self.graph.neighbours, weights, dist)
        return CostField(
            grid=g,
            goal=(float(gx), float(gy)),
            inflation_m=float(inflation_m),
            discs=tuple(discs),
            blocked=blocked,
            dist=dist,
            pred=pred,
        )
