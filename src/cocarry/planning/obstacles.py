"""The obstacle map: polygons in a rectangular arena, and fast nearest-border look-ups.

Obstacles are shapely 2 polygons (kept for rasterising and validation). For the per-tick
force computation each polygon is also kept as plain-float edges, and a bucket index
(a uniform grid of cells about ``reach`` wide) lists the obstacles that can be within
``reach`` of any point in a cell, so a query touches only nearby obstacles however many
the map holds. The arena's four walls are obstacles too, one per side, so that a corner
pushes from both walls.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Sequence

import numpy as np
import shapely
from shapely.geometry import Polygon

from cocarry.errors import InvalidInputError

Edge = tuple[float, float, float, float, float]  # ax, ay, dx, dy, 1/|d|²
XY = tuple[float, float]


def box(cx: float, cy: float, width: float, height: float, yaw: float = 0.0) -> Polygon:
    """A rectangle centred on ``(cx, cy)`` (m), rotated by ``yaw`` (rad)."""
    if not (width > 0 and height > 0):
        raise InvalidInputError(f"a box needs width and height > 0, got {width}, {height}")
    c, s = math.cos(yaw), math.sin(yaw)
    hw, hh = width / 2, height / 2
    corners = [(-hw, -hh), (hw, -hh), (hw, hh), (-hw, hh)]
    return Polygon([(cx + c * x - s * y, cy + s * x + c * y) for x, y in corners])


def disc(cx: float, cy: float, radius: float, segments: int = 24) -> Polygon:
    """A circle of ``radius`` (m) as a regular polygon whose edges touch the circle from outside."""
    if not radius > 0:
        raise InvalidInputError(f"a circle needs radius > 0, got {radius}")
    r = radius / math.cos(math.pi / segments)
    return Polygon(
        [
            (
                cx + r * math.cos(2 * math.pi * (k + 0.5) / segments),
                cy + r * math.sin(2 * math.pi * (k + 0.5) / segments),
            )
            for k in range(segments)
        ]
    )


def _edges_of(coords: Sequence[tuple[float, float]]) -> tuple[Edge, ...]:
    edges = []
    for (ax, ay), (bx, by) in itertools.pairwise(coords):
        dx, dy = bx - ax, by - ay
        length2 = dx * dx + dy * dy
        if length2 > 0:
            edges.append((ax, ay, dx, dy, 1.0 / length2))
    return tuple(edges)


def _inside(x: float, y: float, ring: Sequence[tuple[float, float]]) -> bool:
    inside = False
    for (ax, ay), (bx, by) in itertools.pairwise(ring):
        if (ay > y) != (by > y) and x < ax + (y - ay) * (bx - ax) / (by - ay):
            inside = not inside
    return inside


class ObstacleMap:
    """Polygonal obstacles in the arena ``bounds = (xmin, ymin, xmax, ymax)`` (m).

    ``reach_m`` is the largest distance a query needs (the force range ``d_max`` plus the
    pair's size); obstacles farther than that from a point are never looked at.
    """

    def __init__(
        self,
        bounds: tuple[float, float, float, float],
        obstacles: Iterable[Polygon] = (),
        reach_m: float = 2.5,
    ) -> None:
        xmin, ymin, xmax, ymax = (float(v) for v in bounds)
        if not all(math.isfinite(v) for v in (xmin, ymin, xmax, ymax)):
            raise InvalidInputError(f"arena bounds must be finite, got {bounds}")
        if not (xmax > xmin and ymax > ymin):
            raise InvalidInputError(
                f"arena bounds must have xmax > xmin and ymax > ymin, got {bounds}"
            )
        if not (math.isfinite(reach_m) and reach_m > 0):
            raise InvalidInputError(f"reach_m must be > 0, got {reach_m}")
        self.bounds = (xmin, ymin, xmax, ymax)
        self.reach_m = float(reach_m)
        polygons = []
        for i, poly in enumerate(obstacles):
            if not isinstance(poly, Polygon):
                raise InvalidInputError(
                    f"obstacle {i} (counted from 0) is not a polygon: {type(poly).__name__}"
                )
            coords = np.asarray(poly.exterior.coords, dtype=float)
            if poly.is_empty or not np.all(np.isfinite(coords)):
                raise InvalidInputError(
                    f"obstacle {i} (counted from 0) is empty or has non-finite coordinates"
                )
            if not poly.is_valid or poly.area <= 0:
                raise InvalidInputError(
                    f"obstacle {i} (counted from 0) is not a valid polygon with positive area"
                )
            polygons.append(poly)
        self.polygons: tuple[Polygon, ...] = tuple(polygons)
        self.arena = shapely.box(xmin, ymin, xmax, ymax)
        self.union = shapely.union_all(self.polygons) if polygons else shapely.Polygon()
        shapely.prepare(self.union)

        # Plain-float copies for the hot path: per obstacle its edges, closed ring, bbox.
        rings: list[tuple[tuple[float, float], ...]] = []
        edges: list[tuple[Edge, ...]] = []
        bboxes: list[tuple[float, float, float, float]] = []
        for poly in polygons:
            ring = tuple((float(x), float(y)) for x, y in poly.exterior.coords)
            rings.append(ring)
            edges.append(_edges_of(ring))
            bboxes.append(tuple(float(v) for v in poly.bounds))  # type: ignore[arg-type]
        walls = [
            ((xmin, ymin), (xmax, ymin)),
            ((xmax, ymin), (xmax, ymax)),
            ((xmax, ymax), (xmin, ymax)),
            ((xmin, ymax), (xmin, ymin)),
        ]
        for a, b in walls:
            rings.append(())  # a wall has no inside
            edges.append(_edges_of((a, b)))
            bboxes.append((min(a[0], b[0]), min(a[1], b[1]), max(a[0], b[0]), max(a[1], b[1])))
        self._rings = tuple(rings)
        self._edges = tuple(edges)
        self._bboxes = tuple(bboxes)
        self._build_buckets()
        self._packed: tuple[np.ndarray, np.ndarray] | None = None

    @property
    def n_obstacles(self) -> int:
        """Number of polygon obstacles (the walls not counted)."""
        return len(self.polygons)

    def _build_buckets(self) -> None:
        xmin, ymin, xmax, ymax = self.bounds
        size = self.reach_m
        self._bucket_size = size
        self._nx = max(1, math.ceil((xmax - xmin) / size))
        self._ny = max(1, math.ceil((ymax - ymin) / size))
        buckets: dict[tuple[int, int], list[int]] = {}
        r = self.reach_m
        for k, (bx0, by0, bx1, by1) in enumerate(self._bboxes):
            i0, i1 = self._cell_x(bx0 - r), self._cell_x(bx1 + r)
            j0, j1 = self._cell_y(by0 - r), self._cell_y(by1 + r)
            for i in range(i0, i1 + 1):
                for j in range(j0, j1 + 1):
                    buckets.setdefault((i, j), []).append(k)
        self._buckets = {key: tuple(ids) for key, ids in buckets.items()}

    def _cell_x(self, x: float) -> int:
        return min(self._nx - 1, max(0, int((x - self.bounds[0]) // self._bucket_size)))

    def _cell_y(self, y: float) -> int:
        return min(self._ny - 1, max(0, int((y - self.bounds[1]) // self._bucket_size)))

    def candidates(self, x: float, y: float) -> tuple[int, ...]:
        """Indices of the obstacles (walls last) that may lie within ``reach_m`` of ``(x, y)``."""
        return self._buckets.get((self._cell_x(x), self._cell_y(y)), ())

    def border_vectors(
        self,
        points: Sequence[tuple[float, float, float]],
        within_m: float,
        near: tuple[float, float] | None = None,
    ) -> list[tuple[float, float]]:
        """Vectors from the pair to the nearest border of each obstacle in range.

        ``points`` are body points ``(x, y, radius)`` of the pair; for each obstacle the
        closest point wins, and its vector is shortened by that point's radius, so the
        length is the clearance of the body's surface (at least 1 µm, keeping the
        direction). A body point inside an obstacle gets a vector pointing into it, so that
        the repulsion pushes it out. Only obstacles whose clearance is below ``within_m``
        are returned. ``near`` picks the bucket (default: the first point); it must be
        within ``reach_m - within_m`` of every point.
        """
        cx, cy = near if near is not None else (points[0][0], points[0][1])
        out: list[tuple[float, float]] = []
        # the box around all points grown by the range: an obstacle whose bounding box
        # misses it is out of range of every point (a margin keeps rounding out of it)
        lo_x = hi_x = points[0][0]
        lo_y = hi_y = points[0][1]
        big = points[0][2]
        for px, py, rad in points:  # one pass: min/max over generators cost more here
            if px < lo_x:
                lo_x = px
            elif px > hi_x:
                hi_x = px
            if py < lo_y:
                lo_y = py
            elif py > hi_y:
                hi_y = py
            if rad > big:
                big = rad
        grow = within_m + big + 1e-9
        lo_x, hi_x, lo_y, hi_y = lo_x - grow, hi_x + grow, lo_y - grow, hi_y + grow
        bboxes = self._bboxes
        for k in self.candidates(cx, cy):
            bx0, by0, bx1, by1 = bboxes[k]
            if bx0 > hi_x or bx1 < lo_x or by0 > hi_y or by1 < lo_y:
                continue
            best = math.inf
            best_v = (0.0, 0.0)
            for px, py, rad in points:
                # a cheap lower bound from the bounding box first
                gx = bx0 - px if px < bx0 else px - bx1 if px > bx1 else 0.0
                gy = by0 - py if py < by0 else py - by1 if py > by1 else 0.0
                if math.hypot(gx, gy) - rad >= min(best, within_m):
                    continue
                dist, vx, vy = self._nearest_on(k, px, py)
                if dist - rad < best:
                    best = dist - rad
                    best_v = (vx, vy)
            if best < within_m:
                vx, vy = best_v
                norm = math.hypot(vx, vy)
                if norm == 0.0:
                    continue
                length = max(best, 1e-6)
                out.append((vx / norm * length, vy / norm * length))
        return out

    def corner_near(self, a: XY, b: XY, within_m: float, near: XY) -> tuple[float, float]:
        """The obstacles' corner nearest the segment from ``a`` to ``b``: ``(t, distance)``,
        ``t`` its foot's place along the segment (0 at ``a``, 1 at ``b``), or ``(-1, inf)``
        when no corner is within ``within_m``. With the ends' distances this is the
        segment's: a segment nears a polygon at an end or at a corner. ``near`` picks
        the bucket, as in :meth:`border_vectors`."""
        ax, ay = a
        ex, ey = b[0] - ax, b[1] - ay
        length2 = ex * ex + ey * ey
        lo_x, hi_x = min(ax, b[0]) - within_m, max(ax, b[0]) + within_m
        lo_y, hi_y = min(ay, b[1]) - within_m, max(ay, b[1]) + within_m
        best, best_t = math.inf, -1.0
        for k in self.candidates(near[0], near[1]):
            bx0, by0, bx1, by1 = self._bboxes[k]
            if bx0 > hi_x or bx1 < lo_x or by0 > hi_y or by1 < lo_y:
                continue
            ring = self._rings[k]
            for m in range(len(ring) - 1):  # a ring's last point is its first
                qx, qy = ring[m]
                t = ((qx - ax) * ex + (qy - ay) * ey) / length2 if length2 > 0.0 else 0.0
                t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
                d = math.hypot(qx - ax - t * ex, qy - ay - t * ey)
                if d < best and d < within_m:
                    best, best_t = d, t
        return best_t, best

    def _nearest_on(self, k: int, px: float, py: float) -> tuple[float, float, float]:
        """Distance to obstacle ``k``'s border and the vector from the point to it."""
        best2 = math.inf
        vx = vy = 0.0
        for ax, ay, dx, dy, inv in self._edges[k]:
            t = ((px - ax) * dx + (py - ay) * dy) * inv
            t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
            qx, qy = ax + t * dx - px, ay + t * dy - py
            d2 = qx * qx + qy * qy
            if d2 < best2:
                best2, vx, vy = d2, qx, qy
        ring = self._rings[k]
        if ring and _inside(px, py, ring):
            # inside: the way out is towards the border, so report the vector reversed
            return 0.0, -vx, -vy
        return math.sqrt(best2), vx, vy

    def packed(self) -> tuple[np.ndarray, np.ndarray]:
        """The look-up tables as two arrays ``(floats, ints)`` for :func:`border_vectors_packed`.

        ``ints`` starts with ``[K, nx, ny]`` and the offsets of its tables (first edge and
        first ring point of each of the K obstacles, walls last, with an end entry; first
        id of each bucket ``i·ny + j``, with an end entry; the ids) and of the float
        tables; ``floats`` starts with ``[x0, y0, bucket size]`` and holds the bounding
        boxes (4 per obstacle), edges (5 per edge, as :data:`Edge`) and ring points (2).
        """
        if self._packed is None:
            k = len(self._edges)
            edge_start = np.cumsum([0, *(len(e) for e in self._edges)])
            ring_start = np.cumsum([0, *(len(r) for r in self._rings)])
            cells = [
                self._buckets.get((i, j), ()) for i in range(self._nx) for j in range(self._ny)
            ]
            bucket_start = np.cumsum([0, *(len(ids) for ids in cells)])
            ids = [k_ for ids_ in cells for k_ in ids_]
            head = 10  # the entries before the tables
            tables = [edge_start, ring_start, bucket_start, np.asarray(ids, dtype=np.int64)]
            offsets = np.cumsum([head, *(len(t) for t in tables)])[:-1]
            bbox = np.asarray(self._bboxes, dtype=float).reshape(-1)
            edges = np.asarray([e for es in self._edges for e in es], dtype=float).reshape(-1)
            rings = np.asarray([q for r in self._rings for q in r], dtype=float).reshape(-1)
            f_offsets = np.cumsum([3, len(bbox), len(edges)])
            ints = np.concatenate([[k, self._nx, self._ny], offsets, f_offsets, *tables]).astype(
                np.int64
            )
            floats = np.concatenate(
                [[self.bounds[0], self.bounds[1], self._bucket_size], bbox, edges, rings]
            )
            self._packed = (floats, ints)
        return self._packed

    def contains(self, x: float, y: float) -> bool:
        """True when ``(x, y)`` lies inside an obstacle or outside the arena."""
        xmin, ymin, xmax, ymax = self.bounds
        if not (xmin <= x <= xmax and ymin <= y <= ymax):
            return True
        return bool(shapely.contains_xy(self.union, x, y)) if self.polygons else False

    def clearance(self, x: float, y: float) -> float:
        """Distance (m) from ``(x, y)`` to the nearest obstacle or wall; 0 inside one."""
        if self.contains(x, y):
            return 0.0
        xmin, ymin, xmax, ymax = self.bounds
        wall = min(x - xmin, xmax - x, y - ymin, ymax - y)
        if not self.polygons:
            return wall
        return min(wall, float(shapely.distance(self.union, shapely.Point(x, y))))


# --- the same look-up over the packed tables, for compiled code ------------------------------


def border_vectors(
    obstacles: ObstacleMap,
    points: Sequence[tuple[float, float, float]],
    within_m: float,
    near: tuple[float, float],
) -> list[tuple[float, float]]:
    """:meth:`ObstacleMap.border_vectors` as a function, the plain twin of
    :func:`border_vectors_packed` (compiled code calls that one instead)."""
    return obstacles.border_vectors(points, within_m, near=near)


def corner_near(
    obstacles: ObstacleMap, a: XY, b: XY, within_m: float, near: XY
) -> tuple[float, float]:
    """:meth:`ObstacleMap.corner_near` as a function, the plain twin of
    :func:`corner_near_packed`."""
    return obstacles.corner_near(a, b, within_m, near)


def corner_near_packed(tables, a, b, within_m, near):  # pragma: no cover - compiled
    """:meth:`ObstacleMap.corner_near` over ``tables = ObstacleMap.packed()``, step for step."""
    fl, it = tables
    nx, ny = it[1], it[2]
    o_ring, o_bucket, o_ids = it[4], it[5], it[6]
    o_bbox, o_rings = it[7], it[9]
    x0, y0, size = fl[0], fl[1], fl[2]
    ax, ay = a
    ex, ey = b[0] - ax, b[1] - ay
    length2 = ex * ex + ey * ey
    lo_x, hi_x = min(ax, b[0]) - within_m, max(ax, b[0]) + within_m
    lo_y, hi_y = min(ay, b[1]) - within_m, max(ay, b[1]) + within_m
    best, best_t = math.inf, -1.0
    i = min(nx - 1, max(0, int((near[0] - x0) // size)))
    j = min(ny - 1, max(0, int((near[1] - y0) // size)))
    cell = i * ny + j
    for m in range(it[o_bucket + cell], it[o_bucket + cell + 1]):
        k = it[o_ids + m]
        q = o_bbox + 4 * k
        if fl[q] > hi_x or fl[q + 2] < lo_x or fl[q + 1] > hi_y or fl[q + 3] < lo_y:
            continue
        r0, r1 = it[o_ring + k], it[o_ring + k + 1]
        for r in range(o_rings + 2 * r0, o_rings + 2 * (r1 - 1), 2):
            qx, qy = fl[r], fl[r + 1]
            t = ((qx - ax) * ex + (qy - ay) * ey) / length2 if length2 > 0.0 else 0.0
            t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
            d = math.hypot(qx - ax - t * ex, qy - ay - t * ey)
            if d < best and d < within_m:
                best, best_t = d, t
    return best_t, best


def border_vectors_packed(tables, points, within_m, near):  # pragma: no cover - compiled
    """:meth:`ObstacleMap.border_vectors` over ``tables = ObstacleMap.packed()``: the same
    steps in the same order, so the same vectors to the last bit (tested)."""
    fl, it = tables
    nx, ny = it[1], it[2]
    o_edge, o_ring, o_bucket, o_ids = it[3], it[4], it[5], it[6]
    o_bbox, o_edges, o_rings = it[7], it[8], it[9]
    x0, y0, size = fl[0], fl[1], fl[2]
    cx, cy = near
    out = [(0.0, 0.0)]
    out.pop()
    lo_x = hi_x = points[0][0]
    lo_y = hi_y = points[0][1]
    big = points[0][2]
    for px, py, rad in points:
        if px < lo_x:
            lo_x = px
        elif px > hi_x:
            hi_x = px
        if py < lo_y:
            lo_y = py
        elif py > hi_y:
            hi_y = py
        if rad > big:
            big = rad
    grow = within_m + big + 1e-9
    lo_x, hi_x, lo_y, hi_y = lo_x - grow, hi_x + grow, lo_y - grow, hi_y + grow
    i = min(nx - 1, max(0, int((cx - x0) // size)))
    j = min(ny - 1, max(0, int((cy - y0) // size)))
    cell = i * ny + j
    for m in range(it[o_bucket + cell], it[o_bucket + cell + 1]):
        k = it[o_ids + m]
        b = o_bbox + 4 * k
        bx0, by0, bx1, by1 = fl[b], fl[b + 1], fl[b + 2], fl[b + 3]
        if bx0 > hi_x or bx1 < lo_x or by0 > hi_y or by1 < lo_y:
            continue
        best = math.inf
        best_vx = best_vy = 0.0
        for px, py, rad in points:
            gx = bx0 - px if px < bx0 else px - bx1 if px > bx1 else 0.0
            gy = by0 - py if py < by0 else py - by1 if py > by1 else 0.0
            if math.hypot(gx, gy) - rad >= min(best, within_m):
                continue
            best2 = math.inf
            vx = vy = 0.0
            for e in range(o_edges + 5 * it[o_edge + k], o_edges + 5 * it[o_edge + k + 1], 5):
                ax, ay, dx, dy, inv = fl[e], fl[e + 1], fl[e + 2], fl[e + 3], fl[e + 4]
                t = ((px - ax) * dx + (py - ay) * dy) * inv
                t = 0.0 if t < 0.0 else 1.0 if t > 1.0 else t
                qx, qy = ax + t * dx - px, ay + t * dy - py
                d2 = qx * qx + qy * qy
                if d2 < best2:
                    best2, vx, vy = d2, qx, qy
            r0, r1 = it[o_ring + k], it[o_ring + k + 1]
            inside = False
            for r in range(o_rings + 2 * r0, o_rings + 2 * (r1 - 1), 2):
                ax, ay, bx, by = fl[r], fl[r + 1], fl[r + 2], fl[r + 3]
                if (ay > py) != (by > py) and px < ax + (py - ay) * (bx - ax) / (by - ay):
                    inside = not inside
            if inside:
                dist, vx, vy = 0.0, -vx, -vy
            else:
                dist = math.sqrt(best2)
            if dist - rad < best:
                best = dist - rad
                best_vx, best_vy = vx, vy
        if best < within_m:
            norm = math.hypot(best_vx, best_vy)
            if norm == 0.0:
                continue
            length = max(best, 1e-6)
            out.append((best_vx / norm * length, best_vy / norm * length))
    return out
