"""The grid as an explicit graph, for Dijkstra's search (the planner's scipy engine, and the
search over both formations): each cell's eight neighbours, the weight of each step, each
cell's distance from the goal and its next cell from the distances.

A step costs its length weighted by the mean cell cost of its two ends; it may not leave
the grid, enter or leave a blocked cell, or, diagonally, cut the corner of a blocked cell.

The distances are scipy's Dijkstra's, or the same doubles from :func:`plain_distances`:
importing ``scipy.sparse.csgraph`` takes 0.4 s (measured 2026-12-18), more than a plain
install's ``cocarry simulate`` plans in plain Python, which settles a cell in about 3 µs
(scipy: a tenth of that). So a command that plans a few routes and ends asks for
:func:`plain_search`: within it, :func:`distances` searches in plain Python until the
process has settled :data:`PLAIN_CELLS` cells so (some 0.4 s of searching), and hands
larger grids, and every search after that, to scipy. Everything else (runs of many
episodes, the live bridge, whose control loop must not wait for an import or a slow
search mid-run) uses scipy's from its first plan, as before.
"""

from __future__ import annotations

import contextlib
import heapq
import math
import sys
from collections.abc import Iterator
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

STEPS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))
NO_PRED = -9999


class ExplicitGraph(NamedTuple):
    """Each cell's 8 neighbours (n, 8; itself where it has none), which of them exist, for
    each diagonal step the two orthogonal ones whose cells it must not cut, and the CSR
    row pointers of the (n, 8) layout."""

    neighbours: NDArray[np.int32]
    valid: NDArray[np.bool_]
    corners: dict[int, tuple[int, int]]
    indptr: NDArray[np.int64]


def explicit_graph(rows: int, cols: int) -> ExplicitGraph:
    """The explicit graph of a ``rows × cols`` grid."""
    n = rows * cols
    index = np.arange(n, dtype=np.int64).reshape(rows, cols)
    neighbours = np.empty((n, 8), dtype=np.int32)
    valid = np.zeros((n, 8), dtype=bool)
    for k, (dr, dc) in enumerate(STEPS):
        target = np.full((rows, cols), -1, dtype=np.int64)
        rs = slice(max(0, -dr), rows - max(0, dr))
        rt = slice(max(0, dr), rows - max(0, -dr))
        cs = slice(max(0, -dc), cols - max(0, dc))
        ct = slice(max(0, dc), cols - max(0, -dc))
        target[rs, cs] = index[rt, ct]
        ok = target >= 0
        valid[:, k] = ok.ravel()
        neighbours[:, k] = np.where(ok, target, index).ravel()
    lookup = {step: k for k, step in enumerate(STEPS)}
    corners = {
        k: (lookup[(dr, 0)], lookup[(0, dc)]) for k, (dr, dc) in enumerate(STEPS) if dr and dc
    }
    return ExplicitGraph(neighbours, valid, corners, np.arange(0, 8 * n + 1, 8, dtype=np.int64))


def step_weights(
    graph: ExplicitGraph,
    lengths: NDArray[np.float64],
    rows_idx: NDArray[np.int64] | slice,
    blocked: NDArray[np.bool_],
    cost: NDArray[np.float64],
) -> NDArray[np.float64]:
    """The weights of the steps out of the cells ``rows_idx`` (``inf`` where a step may not
    be taken), the steps' ``lengths`` weighted by the mean ``cost`` of their two cells."""
    nb = graph.neighbours[rows_idx]
    flat_blocked = blocked.ravel()
    own = np.arange(blocked.size)[rows_idx]
    bad = ~graph.valid[rows_idx] | flat_blocked[nb] | flat_blocked[own][:, None]
    for k, (ka, kb) in graph.corners.items():
        bad[:, k] |= flat_blocked[nb[:, ka]] | flat_blocked[nb[:, kb]]
    w = lengths[None, :] * 0.5 * (cost[own][:, None] + cost[nb])
    w[bad] = np.inf
    return w


def predecessors_from(
    neighbours: NDArray[np.int32], weights: NDArray[np.float64], dist: NDArray[np.float64]
) -> NDArray[np.int32]:
    """Each cell's next cell towards the goal, from the distances (the rule of
    :mod:`cocarry.planning.kernels`): of the neighbours ``u`` with ``dist[u] + w == dist[v]``,
    the one with the smallest ``dist[u]``, then the first in the order of the steps."""
    via = dist[neighbours]
    candidate = via + weights  # the edge out of v towards u weighs what u's towards v does
    ok = np.isfinite(candidate) & (candidate == dist[:, None])
    key = np.where(ok, via, np.inf)
    choose = ok & (key == key.min(axis=1)[:, None])
    k = np.argmax(choose, axis=1)
    found = choose.any(axis=1) & (dist != 0.0)
    pred = np.where(found, neighbours[np.arange(dist.size), k], NO_PRED)
    return pred.astype(np.int32)


PLAIN_CELLS = 100_000  # cells a process settles in plain Python before scipy takes over
_plain_settled = [0]  # how many it has settled so far
_plain_wanted = [False]  # within plain_search()


@contextlib.contextmanager
def plain_search() -> Iterator[None]:
    """Within it, :func:`distances` may search in plain Python (see the module): for a
    command that plans a few routes and ends. Afterwards as before."""
    previous = _plain_wanted[0]
    _plain_wanted[0] = True
    try:
        yield
    finally:
        _plain_wanted[0] = previous


def distances(
    graph: ExplicitGraph, weights: NDArray[np.float64], source: int
) -> NDArray[np.float64]:
    """Each cell's distance from ``source`` along steps of ``weights`` (n, 8; ``inf``:
    no step): within :func:`plain_search`, :func:`plain_distances` while this process
    has not imported scipy's graph search and has settled fewer than :data:`PLAIN_CELLS`
    cells in plain Python, on a grid of at most that many cells; else scipy's Dijkstra.
    The same doubles either way."""
    n = len(weights)
    if (
        _plain_wanted[0]
        and n <= PLAIN_CELLS
        and _plain_settled[0] < PLAIN_CELLS
        and not _scipy_imported()
    ):
        dist, settled = plain_distances(graph.neighbours, weights, source)
        _plain_settled[0] += settled
        return dist
    from scipy.sparse import csr_matrix  # imported here: slow to import
    from scipy.sparse.csgraph import dijkstra

    matrix = csr_matrix((weights.ravel(), graph.neighbours.ravel(), graph.indptr), shape=(n, n))
    return dijkstra(matrix, directed=True, indices=source)


def _scipy_imported() -> bool:
    return "scipy.sparse.csgraph" in sys.modules


def plain_distances(
    neighbours: NDArray[np.int32], weights: NDArray[np.float64], source: int
) -> tuple[NDArray[np.float64], int]:
    """Dijkstra's search from ``source`` in plain Python, and how many cells it settled.

    Its distances are scipy's to the last bit: both settle each cell at the least
    ``dist[u] + w(u, v)`` over its neighbours, and a cell settled later has no smaller
    distance (weights are >= 0, so the sum rounds to no less than ``dist[u]``), so both
    find the one fixed point of ``dist[v] = min(dist[u] + w(u, v))`` in floating point.
    """
    steps = memoryview(np.ascontiguousarray(neighbours, dtype=np.int32).reshape(-1))
    step_weight = memoryview(np.ascontiguousarray(weights, dtype=np.float64).reshape(-1))
    n = len(weights)
    dist = [math.inf] * n
    dist[source] = 0.0
    settled = bytearray(n)
    count = 0
    queue = [(0.0, source)]
    while queue:
        d, u = heapq.heappop(queue)
        if settled[u]:
            continue  # an older, longer entry of a cell settled since
        settled[u] = 1
        count += 1
        for k in range(8 * u, 8 * u + 8):
            through = d + step_weight[k]
            v = steps[k]
            if through < dist[v]:
                dist[v] = through
                heapq.heappush(queue, (through, v))
    return np.array(dist), count
