"""Occupancy grid and clearance map built once per obstacle map.

Cell ``(row, col)`` covers ``x in [x0 + col·res, x0 + (col+1)·res)`` and likewise for y,
so rows run along +y. ``clearance_m`` is the distance from a cell's centre to the nearest
occupied cell or wall (0 in an occupied cell), accurate to about one cell.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import shapely
from numpy.typing import NDArray

from cocarry.errors import InvalidInputError
from cocarry.planning import kernels
from cocarry.planning.kernels import njit
from cocarry.planning.obstacles import ObstacleMap


@dataclass(frozen=True)
class OccupancyGrid:
    """A rasterised obstacle map with its clearance."""

    x0: float
    y0: float
    resolution_m: float
    occupied: NDArray[np.bool_]
    clearance_m: NDArray[np.float32]

    @property
    def shape(self) -> tuple[int, int]:
        return self.occupied.shape  # type: ignore[return-value]

    @cached_property
    def fingerprint(self) -> str:
        """A digest of the grid's contents: grids equal cell for cell have equal ones
        (the grid's arrays are not changed after it is made)."""
        digest = hashlib.blake2b(digest_size=20)
        digest.update(np.array([self.x0, self.y0, self.resolution_m], dtype=np.float64).tobytes())
        digest.update(np.array(self.shape, dtype=np.int64).tobytes())
        digest.update(np.ascontiguousarray(self.occupied, dtype=np.bool_).tobytes())
        digest.update(np.ascontiguousarray(self.clearance_m, dtype=np.float32).tobytes())
        return digest.hexdigest()

    def cell_of(self, x: float, y: float) -> tuple[int, int]:
        """The (row, col) holding ``(x, y)``, clipped to the grid."""
        rows, cols = self.shape
        col = math.floor((x - self.x0) / self.resolution_m)
        row = math.floor((y - self.y0) / self.resolution_m)
        return min(max(row, 0), rows - 1), min(max(col, 0), cols - 1)

    def centre_of(self, row: int, col: int) -> tuple[float, float]:
        return (
            self.x0 + (col + 0.5) * self.resolution_m,
            self.y0 + (row + 0.5) * self.resolution_m,
        )

    def clearance_along(self, points: NDArray[np.float64]) -> NDArray[np.float32]:
        """The clearance (m) of the cells holding ``points`` (k, 2), clipped to the grid."""
        rows, cols = self.shape
        c = np.clip(((points[:, 0] - self.x0) / self.resolution_m).astype(np.int64), 0, cols - 1)
        r = np.clip(((points[:, 1] - self.y0) / self.resolution_m).astype(np.int64), 0, rows - 1)
        return self.clearance_m[r, c]

    @cached_property
    def clearance_rise(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The clearance's gradient per cell (x and y parts, m per m): away from the
        nearest obstacle or wall."""
        gy, gx = np.gradient(self.clearance_m.astype(np.float64), self.resolution_m)
        return gx, gy

    def across(
        self, points: NDArray[np.float64], reach_m: float
    ) -> tuple[NDArray[np.float64], NDArray[np.float32]]:
        """``points`` (k, 2) each moved up its clearance's rise, away from the nearest
        obstacle, as long as the clearance grows (at most ``reach_m``), and the clearance
        there: the middle of a corridor or door a point stands in, at its half-width from
        the walls on either side."""
        gx, gy = self.clearance_rise
        rows, cols = self.shape
        c = np.clip(((points[:, 0] - self.x0) / self.resolution_m).astype(np.int64), 0, cols - 1)
        r = np.clip(((points[:, 1] - self.y0) / self.resolution_m).astype(np.int64), 0, rows - 1)
        ux, uy = gx[r, c], gy[r, c]
        n = np.hypot(ux, uy)
        n[n == 0.0] = np.inf  # no rise: the point stays
        step = np.column_stack((ux / n, uy / n)) * self.resolution_m
        best, best_clear = points.copy(), self.clearance_along(points)
        last = best_clear.copy()  # a step may stay in its cell: not rising, not falling
        rising = np.ones(len(points), dtype=bool)
        for k in range(1, int(reach_m / self.resolution_m) + 1):
            moved = points + k * step
            clear = self.clearance_along(moved)
            rising &= clear >= last
            if not rising.any():
                break
            higher = rising & (clear > best_clear)
            best[higher], best_clear[higher] = moved[higher], clear[higher]
            last = clear
        return best, best_clear

    def centres(self, flat_index: NDArray[np.int64]) -> NDArray[np.float64]:
        """World coordinates (n, 2) of cells given by flat index."""
        rows, cols = np.divmod(flat_index, self.shape[1])
        return np.column_stack(
            (self.x0 + (cols + 0.5) * self.resolution_m, self.y0 + (rows + 0.5) * self.resolution_m)
        )


def rasterise(obstacles: ObstacleMap, resolution_m: float) -> OccupancyGrid:
    """Rasterise ``obstacles`` at ``resolution_m``; a cell any obstacle touches is occupied."""
    if not (math.isfinite(resolution_m) and resolution_m > 0):
        raise InvalidInputError(f"grid resolution must be > 0, got {resolution_m}")
    xmin, ymin, xmax, ymax = obstacles.bounds
    cols = math.ceil((xmax - xmin) / resolution_m - 1e-9)
    rows = math.ceil((ymax - ymin) / resolution_m - 1e-9)
    if rows * cols > 64_000_000:
        raise InvalidInputError(
            f"a {rows}×{cols} grid is too large; use a coarser resolution than {resolution_m} m"
        )
    occupied = np.zeros((rows, cols), dtype=bool)
    half = resolution_m / 2
    for poly in obstacles.polygons:
        # every cell whose square the polygon touches: centres within half a cell (∞-norm)
        grown = shapely.buffer(poly, half, cap_style="square", join_style="mitre")
        bx0, by0, bx1, by1 = grown.bounds
        c0 = max(0, math.floor((bx0 - xmin) / resolution_m))
        c1 = min(cols, math.ceil((bx1 - xmin) / resolution_m) + 1)
        r0 = max(0, math.floor((by0 - ymin) / resolution_m))
        r1 = min(rows, math.ceil((by1 - ymin) / resolution_m) + 1)
        if c0 >= c1 or r0 >= r1:
            continue
        xs = xmin + (np.arange(c0, c1) + 0.5) * resolution_m
        ys = ymin + (np.arange(r0, r1) + 0.5) * resolution_m
        gx, gy = np.meshgrid(xs, ys)
        shapely.prepare(grown)
        occupied[r0:r1, c0:c1] |= shapely.contains_xy(grown, gx, gy)
    # distance from each free centre to the nearest occupied centre or the wall ring around
    padded = np.pad(~occupied, 1, constant_values=False)
    dist = distance_to_nearest_blocked(padded)[1:-1, 1:-1]
    clearance = np.maximum(dist * resolution_m - half, 0.0).astype(np.float32)
    clearance[occupied] = 0.0
    return OccupancyGrid(xmin, ymin, resolution_m, occupied, clearance)


def distance_to_nearest_blocked(free: NDArray[np.bool_]) -> NDArray[np.float64]:
    """The exact Euclidean distance, in cells, from each cell to the nearest cell that is
    not ``free`` (0 there); ``free``'s border must hold at least one blocked cell per row
    and column (the caller pads it with a ring).

    The square of every distance is an integer, found exactly (two passes of
    Felzenszwalb and Huttenlocher's lower envelope of parabolas), and its square root is
    the nearest double: the same numbers as scipy's ``distance_transform_edt``, which is
    what runs without numba (it costs 0.65 s to import; this, compiled, a few ms).
    """
    if kernels.in_use():
        squared = np.empty(free.shape, dtype=np.int64)
        _squared_distances(np.ascontiguousarray(free), squared)
    elif free.shape[0] * free.shape[1] ** 2 <= _BRUTE_FORCE_WORK:
        squared = squared_distances_numpy(free)
    else:  # pragma: no cover - large maps without numba
        from scipy import ndimage

        return ndimage.distance_transform_edt(free)
    return np.sqrt(squared.astype(np.float64))


_BRUTE_FORCE_WORK = 30_000_000  # rows × columns²: the paper's arena is 3 million


def squared_distances_numpy(free: NDArray[np.bool_]) -> NDArray[np.int64]:
    """The squared distances of :func:`distance_to_nearest_blocked` with numpy alone (no
    scipy import, 0.4 s, for the small maps of a plain install): down each column to its
    nearest blocked cell, then along each row the smallest ``(j - k)² + column[k]²``."""
    rows, cols = free.shape
    index = np.arange(rows)[:, None]
    above = np.maximum.accumulate(np.where(free, -1, index), axis=0)
    below = np.where(free, rows + cols, index)[::-1]
    below = np.minimum.accumulate(below, axis=0)[::-1]
    far = rows + cols  # no blocked cell in the column (not after the caller's ring)
    column = np.minimum(np.where(above >= 0, index - above, far), below - index)
    steps = (np.arange(cols)[:, None] - np.arange(cols)[None, :]) ** 2  # (j - k)²
    squared = np.empty((rows, cols), dtype=np.int64)
    chunk = max(1, 4_000_000 // (cols * cols))
    for r0 in range(0, rows, chunk):
        g = column[r0 : r0 + chunk].astype(np.int64) ** 2
        squared[r0 : r0 + chunk] = (g[:, None, :] + steps[None, :, :]).min(axis=2)
    return squared


@njit(cache=True, error_model="numpy")
def _squared_distances(free, out):  # pragma: no cover - compiled
    rows, cols = free.shape
    column = np.empty(rows, dtype=np.int64)
    for c in range(cols):  # down each column: the squared distance to its nearest blocked
        last = -1
        for r in range(rows):
            if not free[r, c]:
                last = r
            column[r] = r - last if last >= 0 else rows + cols
        last = -1
        for r in range(rows - 1, -1, -1):
            if not free[r, c]:
                last = r
            if last >= 0 and last - r < column[r]:
                column[r] = last - r
        for r in range(rows):
            out[r, c] = column[r] * column[r]
    f = np.empty(cols, dtype=np.int64)
    v = np.empty(cols, dtype=np.int64)
    z = np.empty(cols + 1, dtype=np.float64)
    for r in range(rows):  # along each row: the lower envelope of the columns' parabolas
        for c in range(cols):
            f[c] = out[r, c]
        k = 0
        v[0] = 0
        z[0] = -np.inf
        z[1] = np.inf
        for q in range(1, cols):
            s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * (q - v[k]))
            while s <= z[k]:
                k -= 1
                s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * (q - v[k]))
            k += 1
            v[k] = q
            z[k] = s
            z[k + 1] = np.inf
        k = 0
        for q in range(cols):
            while z[k + 1] < q:
                k += 1
            out[r, q] = (q - v[k]) * (q - v[k]) + f[v[k]]
