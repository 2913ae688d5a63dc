"""Search on the implicit 8-connected grid, compiled with numba when it is installed.

The optional extra ``fast`` (numba) compiles these kernels; without it the planner uses
scipy's Dijkstra over an explicit graph instead
(:class:`cocarry.planning.search.GridPlanner`). Both give identical routes and fields:

- the cost-to-go of every cell is the same number whichever correct search computes
  it, because every step weight is computed by the same floating-point expression
  ``(length · 0.5) · (cost[u] + cost[v])`` and every distance is ``dist[u] + w`` with
  ``dist[u]`` final: the distances are the one fixed point of
  ``dist[v] = min over u of (dist[u] + w(u, v))``, whatever order finds it;
- the next cell towards the goal is not left to the search's tie-breaking: it is derived
  from the distances by one rule (:func:`next_cell_of`, :func:`grid_predecessors`, and
  ``search.predecessors_from`` for the explicit graph) — of the neighbours ``u`` with
  ``dist[u] + w(u, v) == dist[v]``, the one with the smallest ``dist[u]``, then the first
  in the order of ``STEPS``. That is the neighbour a Dijkstra settles first, so it is
  what scipy reports as well (identical on every paper map, tested).

**Searching only as far as needed** (:func:`search_towards`, :class:`LazySearch`). A
route from a start ``s`` needs exact distances only on its optimal routes and at their
neighbours the rule weighs. The search from the goal is best-first on ``dist + h`` with
``h`` the octile distance to ``s`` times a little less than the cheapest cell cost (a
lower bound that is consistent with every step, with room for rounding), and queues a
cell again whenever its distance drops (label-correcting), so at any time a cell whose
distance is final has relaxed its neighbours or is queued. It stops once the smallest key
exceeds ``dist[s]`` (plus 1e-9 of it). Then every cell ``x`` with
``dist[x] + h(x) ≤ dist[s]`` is final: on an optimal route from the goal to ``x``, the
first cell that was not final would follow a final one whose key is at most ``x``'s,
hence below the stopping key, which has therefore been taken and has relaxed it. The
cells of ``s``'s optimal routes and the neighbours that tie there satisfy that bound. The
queue and distances carry over to the next query (a new start re-keys the queue), and a
query for no target (``-1``) completes the field. Corner to corner on an open grid that
settles a band along the diagonal instead of every cell.

The compiled search needs no graph in memory: 8 bytes of distance and 4 of queue
position per cell, and 12 per queued cell (the queue's arrays are reserved for every cell
but only the part in use is ever written, so the rest is never resident), which is what
lets a 4000 × 4000 grid plan in well under a gigabyte.
"""

from __future__ import annotations

import importlib.util
import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from cocarry import jit

# the extra ``fast``: installed, it is imported when a kernel first runs (0.4 s and
# 70 MiB), not with this module: a process that plans with numpy alone never pays it
HAVE_NUMBA = importlib.util.find_spec("numba") is not None


class _Deferred:
    """A kernel compiled on first use: then numba is imported and every deferred kernel
    of the module is put in its place (they call each other by their module's names)."""

    def __init__(self, plain: Callable, options: dict) -> None:
        self.plain, self.options = plain, options
        self.compiled: Callable | None = None

    def __call__(self, *args):
        return self.twin()(*args)

    def twin(self) -> Callable:
        """The compiled function (numba's dispatcher)."""
        if self.compiled is None:
            numba_njit = jit.import_numba().njit
            for kernel in _DEFERRED:
                if kernel.compiled is None:
                    kernel.compiled = numba_njit(**kernel.options)(kernel.plain)
                    kernel.plain.__globals__[kernel.plain.__name__] = kernel.compiled
        return self.compiled  # type: ignore[return-value]


_DEFERRED: list[_Deferred] = []


def njit(**options) -> Callable[[Callable], Callable]:
    """numba's ``njit(**options)``, deferred to the kernel's first use (:class:`_Deferred`);
    without numba the same source runs, slowly, as plain Python."""

    def wrap(plain: Callable) -> Callable:
        if not HAVE_NUMBA:
            return plain
        _DEFERRED.append(_Deferred(plain, options))
        return _DEFERRED[-1]

    return wrap


def in_use() -> bool:
    """Whether the compiled kernels run: numba installed and :data:`cocarry.jit.ENABLED`
    on (off, numba is not even imported)."""
    return HAVE_NUMBA and jit.ENABLED


def compiled(kernel: Callable) -> Callable:
    """The compiled twin of a kernel made with :func:`njit` (the kernel itself if it is
    not deferred, or compiled already)."""
    return kernel.twin() if isinstance(kernel, _Deferred) else kernel


STEPS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))
NO_PRED = -9999
_DR = np.array([s[0] for s in STEPS], dtype=np.int64)
_DC = np.array([s[1] for s in STEPS], dtype=np.int64)
_NONE = np.zeros(0, dtype=np.int64)  # no chain known yet
_NO_CENTRES = np.zeros((0, 2))
_NO_STEPS = np.zeros(0)


class SearchGraph(NamedTuple):
    """The grid as the search sees it: blocked cells and cell costs (flat, row by row),
    the lengths of the eight steps (m), the grid's shape, and the steps' row and column
    offsets (:data:`STEPS`)."""

    blocked: np.ndarray
    cost: np.ndarray
    lengths: np.ndarray
    rows: int
    cols: int
    dr: np.ndarray
    dc: np.ndarray


class Heap(NamedTuple):
    """The search's open cells: each entry's key and cell, and each cell's entry (-1: none)."""

    keys: np.ndarray
    nodes: np.ndarray
    pos: np.ndarray


class CellFrame(NamedTuple):
    """The grid's lower-left corner and cell (m), for cell centres."""

    x0: float
    y0: float
    cell: float


@njit(cache=True, error_model="numpy")
def grid_predecessors(g, dist):  # pragma: no cover
    """Each cell's next cell towards the source by the rule of the module doc."""
    n = g.rows * g.cols
    pred = np.empty(n, dtype=np.int32)
    for v in range(n):
        pred[v] = next_cell_of(v, g, dist)
    return pred


# --- a field searched only as far as its queries need ------------------------------------


@njit(cache=True, error_model="numpy")
def _heuristic(v, cols, tr, tc, h_straight, h_diagonal):  # pragma: no cover
    r = v // cols
    c = v - r * cols
    a = abs(r - tr)
    b = abs(c - tc)
    if a < b:
        a, b = b, a
    return h_straight * (a - b) + h_diagonal * b


@njit(cache=True, error_model="numpy", inline="always")
def _sift_down(keys, nodes, pos, size, i, key, node):  # pragma: no cover
    """Put ``(key, node)`` at heap index ``i`` and move it down to its place."""
    while True:
        child = 2 * i + 1
        if child >= size:
            break
        if child + 1 < size and keys[child + 1] < keys[child]:
            child += 1
        if key <= keys[child]:
            break
        keys[i] = keys[child]
        nodes[i] = nodes[child]
        pos[nodes[i]] = i
        i = child
    keys[i] = key
    nodes[i] = node
    pos[node] = i


@njit(cache=True, error_model="numpy")
def search_towards(g, dist, heap, size, target, h_scale):  # pragma: no cover
    """Resume the search from the goal until ``target``'s route is exact; the new heap size.

    Label-correcting, best first with ``dist + h`` towards ``target`` (``h`` a lower bound:
    the octile distance times ``h_scale``, the cheapest cell cost shrunk a little). A cell
    whose distance drops is queued again even if it was taken before, so every cell whose
    distance is final has relaxed its neighbours or is queued; the search stops once the
    smallest key exceeds the target's distance. Then every cell on an optimal route from
    the target, and every neighbour the next-cell rule weighs there, holds the distance a
    full Dijkstra gives it (proof in the module doc). The heap (of ``size`` entries) and
    ``dist`` carry over from query to query; ``g`` is the :class:`SearchGraph`.
    """
    blocked, cost, lengths, rows, cols, dr, dc = (
        g.blocked, g.cost, g.lengths, g.rows, g.cols, g.dr, g.dc,
    )  # fmt: skip
    keys, nodes, pos = heap.keys, heap.nodes, heap.pos
    tr = target // cols
    tc = target - tr * cols
    hs = lengths[1] * h_scale
    hd = lengths[0] * h_scale
    if target < 0:  # no target: search everything
        hs = hd = 0.0
    for i in range(size):  # the open cells, keyed for this target
        keys[i] = dist[nodes[i]] + _heuristic(nodes[i], cols, tr, tc, hs, hd)
    for start in range(size // 2 - 1, -1, -1):  # heapify
        _sift_down(keys, nodes, pos, size, start, keys[start], nodes[start])
    while size > 0:
        bound = dist[target] if target >= 0 else math.inf
        if keys[0] > bound + bound * 1e-9:  # never while the target is unreached (inf)
            break
        u = nodes[0]
        du = dist[u]
        pos[u] = -1
        size -= 1
        if size > 0:  # the last entry to the top, then down to its place
            _sift_down(keys, nodes, pos, size, 0, keys[size], nodes[size])
        r = u // cols
        c = u - r * cols
        for k in range(8):
            # the step and its weight, written out as in next_cell_of: a helper returning
            # (cell, weight), even inlined, made the search twice as slow (measured)
            vr = r + dr[k]
            vc = c + dc[k]
            if vr < 0 or vr >= rows or vc < 0 or vc >= cols:
                continue
            v = vr * cols + vc
            if blocked[u] or blocked[v]:
                continue
            if vr != r and vc != c and (blocked[vr * cols + c] or blocked[r * cols + vc]):
                continue
            w = lengths[k] * 0.5
            w = w * (cost[u] + cost[v])
            nd = du + w
            if nd < dist[v]:
                dist[v] = nd
                nk = nd + _heuristic(v, cols, tr, tc, hs, hd)
                if pos[v] == -1:
                    i = size
                    size += 1
                else:
                    i = pos[v]
                while i > 0:
                    parent = (i - 1) >> 1
                    if keys[parent] <= nk:
                        break
                    keys[i] = keys[parent]
                    nodes[i] = nodes[parent]
                    pos[nodes[i]] = i
                    i = parent
                keys[i] = nk
                nodes[i] = v
                pos[v] = i
    return size


@njit(cache=True, error_model="numpy")
def next_cell_of(v, g, dist):  # pragma: no cover
    """The next cell from ``v`` towards the goal by the rule of the module doc."""
    blocked, cost, lengths, rows, cols, dr, dc = (
        g.blocked, g.cost, g.lengths, g.rows, g.cols, g.dr, g.dc,
    )  # fmt: skip
    dv = dist[v]
    if dv == math.inf or dv == 0.0:
        return NO_PRED
    best = NO_PRED
    best_d = math.inf
    r = v // cols
    c = v - r * cols
    for k in range(8):
        ur = r + dr[k]
        uc = c + dc[k]
        if ur < 0 or ur >= rows or uc < 0 or uc >= cols:
            continue
        u = ur * cols + uc
        if blocked[v] or blocked[u]:
            continue
        if ur != r and uc != c and (blocked[ur * cols + c] or blocked[r * cols + uc]):
            continue
        w = lengths[k] * 0.5
        w = w * (cost[v] + cost[u])
        du = dist[u]
        if du + w == dv and du < best_d:
            best_d = du
            best = u
    return best


@njit(cache=True, error_model="numpy")
def walk_chain(start, known, known_at, g, dist, frame):  # pragma: no cover
    """The walk of ``CostField._chain`` in one call: the cells from ``start`` along the
    next cells (:func:`next_cell_of`) up to the source or the first cell in ``known``
    (sorted), the ``known_at`` entry of that cell (-1 if none), the cells' centres (as
    ``OccupancyGrid.centres``, on the grid's ``frame``) and the lengths of the steps
    between them and on to the cell joined (as ``np.hypot`` of the differences)."""
    rows, cols = g.rows, g.cols
    x0, y0, res = frame.x0, frame.y0, frame.cell
    out = np.empty(64, dtype=np.int64)
    m = 0
    node = start
    joined = -1
    for _ in range(rows * cols):
        i = np.searchsorted(known, node)
        if i < known.size and known[i] == node:
            joined = known_at[i]
            break
        if m == out.size:
            grown = np.empty(2 * m, dtype=np.int64)
            grown[:m] = out
            out = grown
        out[m] = node
        m += 1
        node = next_cell_of(node, g, dist)
        if node == NO_PRED:
            break
    ends = m + 1 if joined >= 0 else m  # the centres the steps run between
    centres = np.empty((ends, 2))
    for k in range(ends):
        cell = out[k] if k < m else node
        r = cell // cols
        centres[k, 0] = x0 + (cell - r * cols + 0.5) * res
        centres[k, 1] = y0 + (r + 0.5) * res
    steps = np.empty(max(ends - 1, 0))
    for k in range(ends - 1):
        steps[k] = np.hypot(centres[k + 1, 0] - centres[k, 0], centres[k + 1, 1] - centres[k, 1])
    return out[:m], joined, centres[:m], steps


@njit(cache=True, error_model="numpy")
def route_along(start, at, goal, last, g, dist, frame):  # pragma: no cover
    """:func:`walk_chain` and the route it makes, in one call: the walk's four results,
    then the route's points (k, 2), their arc lengths and the points' two columns.

    The points are the chain's centres (the walk's, then those of ``last``, the
    :class:`~cocarry.planning.search.LastChain`, from the cell joined), the first
    replaced by ``at`` and the last by the ``goal`` (added after a one-cell chain). The
    arc lengths are ``Route.from_points``'s: the centres' step lengths inside,
    ``np.hypot`` of the differences at the two ends, summed in order as ``np.cumsum``.
    """
    x, y = at
    gx, gy = goal
    last_centres, last_steps = last.centres, last.steps
    cells, joined, head, head_steps = walk_chain(start, last.known, last.known_at, g, dist, frame)
    m = cells.size
    tail = last_centres.shape[0] - joined if joined >= 0 else 0
    n = max(m + tail, 2)
    points = np.empty((n, 2))
    for i in range(m):
        points[i, 0] = head[i, 0]
        points[i, 1] = head[i, 1]
    for i in range(tail):
        points[m + i, 0] = last_centres[joined + i, 0]
        points[m + i, 1] = last_centres[joined + i, 1]
    points[0, 0] = x
    points[0, 1] = y
    points[n - 1, 0] = gx
    points[n - 1, 1] = gy
    s = np.empty(n)
    s[0] = 0.0
    total = 0.0
    for i in range(n - 1):
        if i == 0 or i == n - 2:  # the steps from the exact start and to the exact goal
            step = np.hypot(points[i + 1, 0] - points[i, 0], points[i + 1, 1] - points[i, 1])
        elif i < head_steps.size:
            step = head_steps[i]
        else:
            step = last_steps[joined + i - head_steps.size]
        total += step
        s[i + 1] = total
    return cells, joined, head, head_steps, points, s, points[:, 0].copy(), points[:, 1].copy()


class LazySearch:
    """The state of one field's search from its goal, resumed by each query."""

    def __init__(self, blocked: np.ndarray, cost: np.ndarray, lengths: np.ndarray, source: int):
        self.rows, self.cols = blocked.shape
        n = self.rows * self.cols
        self.blocked = np.ascontiguousarray(blocked.ravel())
        self.cost = np.ascontiguousarray(cost, dtype=np.float64)
        self.lengths = np.ascontiguousarray(lengths, dtype=np.float64)
        self.graph = SearchGraph(
            self.blocked, self.cost, self.lengths, self.rows, self.cols, _DR, _DC
        )
        if not (lengths[1] == lengths[3] == lengths[4] == lengths[6]):  # pragma: no cover
            raise ValueError("straight steps must share one length")
        free = ~self.blocked
        cheapest = float(self.cost[free].min()) if free.any() else 1.0
        self.h_scale = cheapest * (1.0 - 1e-6)  # strictly below every step's weight per metre
        self.dist = np.full(n, np.inf)
        self.pos = np.full(n, -1, dtype=np.int32)
        self.keys = np.empty(n, dtype=np.float64)
        self.nodes = np.empty(n, dtype=np.int32)
        self.dist[source] = 0.0
        self.keys[0] = 0.0
        self.nodes[0] = source
        self.pos[source] = 0
        self.size = 1
        self.heap = Heap(self.keys, self.nodes, self.pos)
        self.exact: set[int] = {source}  # targets whose routes are known exact
        self._entries: dict[object, object] = {}  # see _run
        self._frame: tuple[object, CellFrame | None] = (None, None)  # see frame_of

    def towards(self, target: int) -> None:
        """Search until the route from ``target`` is exact (all of it if unreachable)."""
        if target in self.exact or self.size == 0:
            return
        args = (self.graph, self.dist, self.heap, self.size, int(target), self.h_scale)
        self.size = self._run(search_towards, args)
        self.exact.add(target)

    def finish(self) -> None:
        """Search the whole grid (then every distance is final)."""
        if self.size:
            self.towards(-1)
        assert self.size == 0

    def walk(self, start: int, known: np.ndarray, known_at: np.ndarray, grid) -> tuple:
        """:func:`walk_chain` from ``start`` over this search's distances, on ``grid``."""
        args = (int(start), known, known_at, self.graph, self.dist, self.frame_of(grid))
        cells, joined, centres, steps = self._run(walk_chain, args)
        return cells, int(joined), centres, steps

    def route(self, start: int, x: float, y: float, goal: tuple[float, float], last, grid):
        """:func:`route_along` from ``start`` on ``grid``, joining ``last``, the field's
        :class:`~cocarry.planning.search.LastChain`."""
        at, to = (float(x), float(y)), (float(goal[0]), float(goal[1]))
        args = (int(start), at, to, last, self.graph, self.dist, self.frame_of(grid))
        return self._run(route_along, args)

    def next_of(self, v: int) -> int:
        return int(self._run(next_cell_of, (int(v), self.graph, self.dist)))

    def frame_of(self, grid) -> CellFrame:
        """``grid``'s corner and cell, kept while the grid stays."""
        if self._frame[0] is not grid:
            self._frame = (
                grid,
                CellFrame(float(grid.x0), float(grid.y0), float(grid.resolution_m)),
            )
        return self._frame[1]  # type: ignore[return-value]

    def _run(self, kernel, args: tuple):
        """``kernel(*args)`` through the machine code for this search's argument types
        (:func:`cocarry.jit.fixed`): numba types a named tuple in Python on every call,
        about 1.5 µs for each of the graph, the queue, the chain and the frame. The types
        stay those of the first call: the arrays are this search's and its chains' own
        (C-ordered, made here and in ``search``), and the numbers are cast above."""
        entry = self._entries.get(kernel)
        if entry is None:
            entry = self._entries[kernel] = jit.fixed(compiled(kernel), args)
        return entry(*args)
