"""Dijkstra on the implicit 8-connected grid, compiled with numba when it is installed.

The optional extra ``fast`` (numba) compiles :func:`grid_dijkstra`; without it the
planner uses scipy's Dijkstra over an explicit graph instead
(:class:`cocarry.planning.search.GridPlanner`). Both give identical fields:

- the cost-to-go of every cell is the same number whichever correct Dijkstra computes
  it, because every step weight is computed by the same floating-point expression
  ``(length · 0.5) · (cost[u] + cost[v])`` and every distance is ``dist[u] + w`` with
  ``dist[u]`` final; by induction over the settled order no cell can end with another
  value;
- the next cell towards the goal is not left to the search's tie-breaking: it is derived
  from the distances by one rule (:func:`grid_predecessors`, and
  ``search.predecessors_from`` for the explicit graph) — of the neighbours ``u`` with
  ``dist[u] + w(u, v) == dist[v]``, the one with the smallest ``dist[u]``, then the first
  in the order of ``STEPS``. That is the neighbour a Dijkstra settles first, so it is
  what scipy reports as well (identical on every paper map, tested).

The compiled search needs no graph in memory: 8 bytes of distance, 4 of predecessor and
16 of heap per cell, which is what lets a 4000 × 4000 grid plan in well under a gigabyte.
"""

from __future__ import annotations

import math

import numpy as np

try:  # the extra ``fast``
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised where numba is absent
    HAVE_NUMBA = False

    def njit(*args, **kwargs):  # the same source runs, slowly, as plain Python
        if args and callable(args[0]):
            return args[0]
        return lambda f: f


STEPS = ((-1, -1), (-1, 0), (-1, 1), (0, -1), (0, 1), (1, -1), (1, 0), (1, 1))
NO_PRED = -9999
_DR = np.array([s[0] for s in STEPS], dtype=np.int64)
_DC = np.array([s[1] for s in STEPS], dtype=np.int64)


@njit(cache=True, error_model="numpy")
def grid_dijkstra(blocked, cost, lengths, rows, cols, source, dr, dc):  # pragma: no cover
    """Distances from ``source`` over the grid (flat arrays; inf where unreachable)."""
    n = rows * cols
    dist = np.full(n, np.inf)
    pos = np.full(n, -1, dtype=np.int32)  # where a cell sits in the heap; -2 once settled
    keys = np.empty(n, dtype=np.float64)
    nodes = np.empty(n, dtype=np.int32)
    size = 0
    dist[source] = 0.0
    keys[0] = 0.0
    nodes[0] = source
    pos[source] = 0
    size = 1
    while size > 0:
        u = nodes[0]
        du = keys[0]
        pos[u] = -2
        size -= 1
        if size > 0:  # the last entry to the top, then down to its place
            key = keys[size]
            node = nodes[size]
            i = 0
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
        r = u // cols
        c = u - r * cols
        for k in range(8):
            vr = r + dr[k]
            vc = c + dc[k]
            if vr < 0 or vr >= rows or vc < 0 or vc >= cols:
                continue
            v = vr * cols + vc
            if pos[v] == -2:
                continue
            # the step's weight (written out here and below: a call costs 15× the loop)
            if blocked[u] or blocked[v]:
                continue
            if vr != r and vc != c and (blocked[vr * cols + c] or blocked[r * cols + vc]):
                continue  # a diagonal may not cut a blocked corner
            w = lengths[k] * 0.5
            w = w * (cost[u] + cost[v])
            nd = du + w
            if nd < dist[v]:
                dist[v] = nd
                if pos[v] == -1:  # a new entry at the bottom, or a lower key where it is
                    i = size
                    size += 1
                else:
                    i = pos[v]
                while i > 0:  # then up to its place (the heap's calls written out: speed)
                    parent = (i - 1) >> 1
                    if keys[parent] <= nd:
                        break
                    keys[i] = keys[parent]
                    nodes[i] = nodes[parent]
                    pos[nodes[i]] = i
                    i = parent
                keys[i] = nd
                nodes[i] = v
                pos[v] = i
    return dist


@njit(cache=True, error_model="numpy")
def grid_predecessors(blocked, cost, lengths, rows, cols, dist, dr, dc):  # pragma: no cover
    """Each cell's next cell towards the source by the rule of the module doc."""
    n = rows * cols
    pred = np.full(n, NO_PRED, dtype=np.int32)
    for v in range(n):
        dv = dist[v]
        if dv == math.inf or dv == 0.0:
            continue
        best = -1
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
        if best >= 0:
            pred[v] = best
    return pred


def plan_field(
    blocked: np.ndarray, cost: np.ndarray, lengths: np.ndarray, source: int
) -> tuple[np.ndarray, np.ndarray]:
    """Cost-to-go and next cell for every cell of the grid ``blocked`` (rows, cols)."""
    rows, cols = blocked.shape
    flat = np.ascontiguousarray(blocked.ravel())
    cost = np.ascontiguousarray(cost, dtype=np.float64)
    lengths = np.ascontiguousarray(lengths, dtype=np.float64)
    dist = grid_dijkstra(flat, cost, lengths, rows, cols, source, _DR, _DC)
    pred = grid_predecessors(flat, cost, lengths, rows, cols, dist, _DR, _DC)
    return dist, pred
