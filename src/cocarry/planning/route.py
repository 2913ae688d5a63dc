"""A route as a polyline: progress along it, waypoints with line of sight, narrow stretches."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from cocarry import jit
from cocarry.planning.grid import OccupancyGrid


@dataclass(frozen=True)
class Route:
    """Route points (k, 2) in the map frame, from the pair to the goal, and their arc length."""

    points: NDArray[np.float64]
    s: NDArray[np.float64]
    # the columns, contiguous: a strided column costs numpy a copy in every look-up
    xs: NDArray[np.float64] = field(init=False, repr=False, compare=False)
    ys: NDArray[np.float64] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "xs", np.ascontiguousarray(self.points[:, 0]))
        object.__setattr__(self, "ys", np.ascontiguousarray(self.points[:, 1]))

    @classmethod
    def of_columns(
        cls,
        points: NDArray[np.float64],
        s: NDArray[np.float64],
        xs: NDArray[np.float64],
        ys: NDArray[np.float64],
    ) -> Route:
        """``Route(points, s)`` given its columns ``xs``, ``ys`` as well (contiguous copies
        of ``points[:, 0]`` and ``points[:, 1]``), without making them again."""
        route = object.__new__(cls)
        route.__dict__.update(points=points, s=s, xs=xs, ys=ys)
        return route

    @classmethod
    def from_points(cls, points: NDArray[np.float64]) -> Route:
        pts = np.asarray(points, dtype=float)
        steps = np.hypot(*np.diff(pts, axis=0).T) if len(pts) > 1 else np.zeros(0)
        return cls(pts, np.concatenate([[0.0], np.cumsum(steps)]))

    @property
    def length_m(self) -> float:
        return float(self.s[-1])

    @property
    def goal(self) -> tuple[float, float]:
        return float(self.points[-1, 0]), float(self.points[-1, 1])

    def progress(self, x: float, y: float) -> float:
        """Arc length (m) of the route point nearest to ``(x, y)``."""
        loops = _loops()
        if loops is not None:
            return float(self.s[loops.nearest_index(self.xs, self.ys, x, y)])
        d2 = (self.xs - x) ** 2 + (self.ys - y) ** 2
        return float(self.s[int(np.argmin(d2))])

    def point_at(self, s: float) -> tuple[float, float]:
        """The point at arc length ``s``, clipped to the route."""
        loops = _loops()
        if loops is not None:
            return loops.point_along(self.s, self.xs, self.ys, float(s))
        s = min(max(s, 0.0), self.length_m)
        x = float(np.interp(s, self.s, self.xs))
        y = float(np.interp(s, self.s, self.ys))
        return x, y

    def distance_to(self, x: float, y: float) -> float:
        """Distance (m) from ``(x, y)`` to the nearest route point."""
        loops = _loops()
        if loops is not None:
            return loops.nearest_distance(self.xs, self.ys, x, y)
        dx, dy = self.xs - x, self.ys - y
        d2 = dx * dx + dy * dy
        # the smallest hypot is among the points whose squared distance is within
        # rounding of the smallest: hypot only those (the same minimum, far fewer calls)
        near = d2 <= d2.min() * (1.0 + 1e-9)
        return float(np.min(np.hypot(dx[near], dy[near])))


def unit_samples(n: int) -> NDArray[np.float64]:
    """``np.linspace(0, 1, n)`` for ``n >= 2``, value for value, without its overhead
    (it multiplies ``arange(n)`` by ``1 / (n - 1)`` and sets the last to 1, as numpy does)."""
    t = np.arange(n, dtype=np.float64)
    t *= 1.0 / (n - 1)
    t[-1] = 1.0
    return t


def line_of_sight(
    blocked: NDArray[np.bool_],
    occupied: NDArray[np.bool_],
    grid: OccupancyGrid,
    a: tuple[float, float],
    b: tuple[float, float],
) -> bool:
    """True when the straight segment from ``a`` to ``b`` crosses no blocked cell.

    A start that is already inside the blocked band (the pair close to a wall) may leave it
    along the segment, as long as it crosses no occupied cell while doing so.
    """
    loops = _loops()
    if loops is not None:
        shape = (grid.x0, grid.y0, grid.resolution_m)
        return loops.sight_along(blocked, occupied, shape, a[0], a[1], b[0], b[1])
    length = math.hypot(b[0] - a[0], b[1] - a[1])
    n = max(2, math.ceil(length / (0.5 * grid.resolution_m)) + 1)
    t = unit_samples(n)
    xs = a[0] + t * (b[0] - a[0])
    ys = a[1] + t * (b[1] - a[1])
    rows, cols = grid.shape
    # cells, clipped to the grid (np.minimum/maximum: np.clip's wrapper costs more here)
    c = np.minimum(np.maximum(((xs - grid.x0) / grid.resolution_m).astype(np.int64), 0), cols - 1)
    r = np.minimum(np.maximum(((ys - grid.y0) / grid.resolution_m).astype(np.int64), 0), rows - 1)
    hit = blocked[r, c]
    if not hit.any():
        return True
    if occupied[r, c].any():
        return False
    # tolerate only a leading blocked stretch (the start's own band)
    first_free = int(np.argmin(hit))
    if hit[first_free]:
        return False
    return not hit[first_free:].any()


def pick_waypoint(
    route: Route,
    x: float,
    y: float,
    blocked: NDArray[np.bool_],
    grid: OccupancyGrid,
    max_ahead_m: float,
    step_m: float = 0.25,
    goal_blocked: NDArray[np.bool_] | None = None,
) -> tuple[float, float, float]:
    """The farthest route point within ``max_ahead_m`` that ``(x, y)`` can see.

    Returns ``(wx, wy, s)``. The paper's condition for eq 5 is that no obstacle stands
    between the pair and its next goal; when none is visible the nearest candidate ahead
    is used. The route's last point, the goal, is checked against ``goal_blocked`` when
    given (a goal may sit closer to a wall than a line of sight's safety margin).
    """
    loops = _loops()
    if loops is not None:
        has_goal = goal_blocked is not None
        sight = (  # SightMasks' fields, and RouteColumns' (see waypoint_along)
            blocked, grid.occupied, goal_blocked if has_goal else blocked, has_goal,
            (float(grid.x0), float(grid.y0), float(grid.resolution_m)),
        )  # fmt: skip
        columns = (route.s, route.xs, route.ys)
        at, ahead = (float(x), float(y)), (float(max_ahead_m), float(step_m))
        return loops.waypoint_along(columns, at, sight, ahead)
    s0 = route.progress(x, y)
    end = min(route.length_m, s0 + max_ahead_m)
    if goal_blocked is not None and end >= route.length_m:
        gx, gy = route.goal
        if line_of_sight(goal_blocked, grid.occupied, grid, (x, y), (gx, gy)):
            return gx, gy, route.length_m
    candidates = np.arange(end, s0, -step_m)
    for s in candidates:
        wx, wy = route.point_at(float(s))
        if line_of_sight(blocked, grid.occupied, grid, (x, y), (wx, wy)):
            return wx, wy, float(s)
    s = min(route.length_m, s0 + step_m)
    wx, wy = route.point_at(s)
    return wx, wy, s


def narrow_stretch(
    route: Route, grid: OccupancyGrid, clearance_needed_m: float, from_s: float, within_m: float
) -> tuple[float, float] | None:
    """The first stretch ``(s_start, s_end)`` ahead of ``from_s`` where clearance is too small.

    Looks ``within_m`` along the route from ``from_s`` for route points whose clearance is
    below ``clearance_needed_m`` (where the side-by-side pair would not fit) and returns the
    arc lengths where that stretch begins and ends, or ``None``.
    """
    sel = (route.s >= from_s) & (route.s <= from_s + within_m)
    idx = np.flatnonzero(sel)
    if idx.size == 0:
        return None
    tight = grid.clearance_along(route.points[idx]) < clearance_needed_m
    if not tight.any():
        return None
    first = int(np.argmax(tight))
    rest = tight[first:]
    last = first + (int(np.argmin(rest)) - 1 if not rest.all() else rest.size - 1)
    return float(route.s[idx[first]]), float(route.s[idx[last]])


# --- the same look-ups as loops, compiled with the extra ``fast`` ------------------------
# numpy's versions above cost a microsecond or two per call whatever the size; these are
# their element-by-element twins (the same values to the last bit, tested), which only
# pay off compiled, so the plain source keeps numpy's.

_compiled: list = []


def _loops():
    """The compiled loops, or None (no numba, or :data:`cocarry.jit.ENABLED` off)."""
    if not jit.ENABLED:
        return None
    if not _compiled:
        _compiled.append(
            jit.compile_family(
                [nearest_index, nearest_distance, sight_along, point_along, waypoint_along]
            )
        )
    return _compiled[0]


def nearest_index(xs, ys, x, y):  # pragma: no cover - compiled
    """``np.argmin((xs - x) ** 2 + (ys - y) ** 2)``: the first of the nearest points."""
    best = math.inf
    k = 0
    for i in range(len(xs)):
        dx, dy = xs[i] - x, ys[i] - y
        d2 = dx * dx + dy * dy
        if d2 < best:
            best, k = d2, i
    return k


def nearest_distance(xs, ys, x, y):  # pragma: no cover - compiled
    """:meth:`Route.distance_to`: ``hypot`` (numpy's) of the points whose squared distance
    is within rounding of the smallest."""
    low = math.inf
    for i in range(len(xs)):
        dx, dy = xs[i] - x, ys[i] - y
        d2 = dx * dx + dy * dy
        if d2 < low:
            low = d2
    near = low * (1.0 + 1e-9)
    best = math.inf
    for i in range(len(xs)):
        dx, dy = xs[i] - x, ys[i] - y
        if dx * dx + dy * dy <= near:
            d = np.hypot(dx, dy)
            if d < best:
                best = d
    return best


def sight_along(blocked, occupied, shape, ax, ay, bx, by):  # pragma: no cover - compiled
    """:func:`line_of_sight` sample by sample; ``shape`` is ``(x0, y0, resolution)``."""
    x0, y0, res = shape
    rows, cols = blocked.shape
    length = math.hypot(bx - ax, by - ay)
    n = max(2, math.ceil(length / (0.5 * res)) + 1)
    step = 1.0 / (n - 1)
    any_hit = any_occupied = hit_after_free = seen_free = False
    for k in range(n):
        t = 1.0 if k == n - 1 else k * step
        c = int((ax + t * (bx - ax) - x0) / res)
        r = int((ay + t * (by - ay) - y0) / res)
        c = min(max(c, 0), cols - 1)
        r = min(max(r, 0), rows - 1)
        if occupied[r, c]:
            any_occupied = True
        if blocked[r, c]:
            any_hit = True
            if seen_free:
                hit_after_free = True
        else:
            seen_free = True
        if any_hit and any_occupied:
            return False
    if not any_hit:
        return True
    return seen_free and not hit_after_free  # only a leading blocked stretch


def interp_at(x, xp, fp):  # pragma: no cover - compiled
    """``np.interp(x, xp, fp)`` for one ``x`` within ``[xp[0], xp[-1]]`` (xp ascending),
    as numpy computes it: the interval ``xp[j] <= x < xp[j + 1]`` (the last such ``j``
    where values repeat), ``fp[j]`` at a knot, else ``slope·(x - xp[j]) + fp[j]``, and
    from the right end when that is NaN."""
    n = len(xp)
    if n == 1 or x == xp[n - 1]:
        return fp[n - 1]
    lo, hi = 0, n  # the first index whose value exceeds x
    while lo < hi:
        mid = (lo + hi) // 2
        if xp[mid] <= x:
            lo = mid + 1
        else:
            hi = mid
    j = lo - 1
    if j < 0:
        return fp[0]
    if j >= n - 1:
        return fp[n - 1]
    if xp[j] == x:
        return fp[j]
    slope = (fp[j + 1] - fp[j]) / (xp[j + 1] - xp[j])
    value = slope * (x - xp[j]) + fp[j]
    if math.isnan(value):
        value = slope * (x - xp[j + 1]) + fp[j + 1]
        if math.isnan(value) and fp[j] == fp[j + 1]:
            value = fp[j]
    return value


def point_along(s, xs, ys, at):  # pragma: no cover - compiled
    """:meth:`Route.point_at` on the route's arc lengths and columns."""
    at = min(max(at, 0.0), s[len(s) - 1])
    return interp_at(at, s, xs), interp_at(at, s, ys)


class RouteColumns(NamedTuple):
    """A route as the compiled look-ups take it: arc lengths and the points' columns."""

    s: NDArray[np.float64]
    xs: NDArray[np.float64]
    ys: NDArray[np.float64]


class SightMasks(NamedTuple):
    """What a line of sight may not cross: the route's blocked cells, the occupied ones,
    those for the goal (read only when ``has_goal``), and the grid's corner and cell."""

    blocked: NDArray[np.bool_]
    occupied: NDArray[np.bool_]
    goal_blocked: NDArray[np.bool_]
    has_goal: bool
    shape: tuple[float, float, float]


def waypoint_along(
    columns: tuple, at: tuple[float, float], masks: tuple, ahead: tuple[float, float]
):  # pragma: no cover - compiled
    """:func:`pick_waypoint` on the route's columns from ``at``, looking ``ahead`` (the
    most, and the step between candidates, m). The candidates are
    ``np.arange(end, s0, -step)``'s: ``ceil((s0 - end) / -step)`` of them, the first two
    ``end`` and ``end - step``, the rest ``end + i·delta`` with ``delta`` the difference of
    the first two, as numpy fills them.

    ``columns`` and ``masks`` come as plain tuples of the fields of :class:`RouteColumns`
    and :class:`SightMasks`, named here: numba types a plain tuple in C at each call, a
    named one in Python (1.4 µs more a call, measured)."""
    route, sight = RouteColumns(*columns), SightMasks(*masks)
    s, xs, ys = route.s, route.xs, route.ys
    x, y = at
    max_ahead, step = ahead
    blocked, occupied, shape = sight.blocked, sight.occupied, sight.shape
    n = len(s)
    length = s[n - 1]
    s0 = s[nearest_index(xs, ys, x, y)]
    end = min(length, s0 + max_ahead)
    if sight.has_goal and end >= length:
        gx, gy = xs[n - 1], ys[n - 1]
        if sight_along(sight.goal_blocked, occupied, shape, x, y, gx, gy):
            return gx, gy, length
    span = (s0 - end) / -step
    count = max(math.ceil(span), 0) if span != 0.0 or s0 == end else 1
    second = end + -step
    delta = second - end
    for i in range(count):
        at = end if i == 0 else (second if i == 1 else end + i * delta)
        wx, wy = point_along(s, xs, ys, at)
        if sight_along(blocked, occupied, shape, x, y, wx, wy):
            return wx, wy, at
    at = min(length, s0 + step)
    wx, wy = point_along(s, xs, ys, at)
    return wx, wy, at
