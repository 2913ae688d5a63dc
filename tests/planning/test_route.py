"""Routes: progress, line of sight, waypoints and narrow stretches."""

import numpy as np
import pytest

from cocarry.planning import GridPlanner, ObstacleMap, Route, box, rasterise
from cocarry.planning.route import line_of_sight, narrow_stretch, pick_waypoint


def test_route_arc_length_and_interpolation():
    r = Route.from_points(np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 4.0]]))
    assert r.length_m == 7.0
    assert r.point_at(5.0) == (3.0, 2.0)
    assert r.progress(2.9, 0.3) == 3.0


def test_waypoint_is_the_farthest_visible_route_point():
    m = ObstacleMap((0, 0, 8, 6), [box(4, 2, 1.0, 4.0)])  # a wall from y=0 to y=4
    grid = rasterise(m, 0.05)
    planner = GridPlanner(grid)
    field = planner.plan((7.0, 1.0), 0.4)
    route = Route.from_points(field.route_from(1.0, 1.0))
    wx, wy, _ = pick_waypoint(route, 1.0, 1.0, field.blocked, grid, max_ahead_m=20.0)
    assert line_of_sight(field.blocked, grid.occupied, grid, (1.0, 1.0), (wx, wy))
    assert wy > 3.5  # it aims for the end of the wall, not through it
    assert not line_of_sight(field.blocked, grid.occupied, grid, (1.0, 1.0), (7.0, 1.0))


def test_narrow_stretch_finds_the_passage_ahead():
    # two blocks leave a 1.0 m gap at x in [3.5, 4.5]
    m = ObstacleMap((0, 0, 8, 4), [box(4, 0.75, 1.0, 1.5), box(4, 3.25, 1.0, 1.5)])
    grid = rasterise(m, 0.05)
    field = GridPlanner(grid).plan((7.0, 2.0), 0.4)
    route = Route.from_points(field.route_from(1.0, 2.0))
    stretch = narrow_stretch(route, grid, 1.0, 0.0, 6.0)
    assert stretch is not None
    start, end = (route.point_at(s)[0] for s in stretch)
    assert start < 3.5 < 4.5 < end + 0.05
    assert narrow_stretch(route, grid, 0.3, 0.0, 6.0) is None
    assert narrow_stretch(route, grid, 1.0, 0.0, 1.0) is None  # not within 1 m
    # clearance < 1 m along y = 2 wherever the corners at x = 3.5 and 4.5 are nearer than
    # 1 m: (3.5 - x)² + 0.5² < 1 gives x > 2.634, and x < 5.366 by symmetry: 2.73 m long
    assert stretch[1] - stretch[0] == pytest.approx(2.73, abs=0.1)


def test_unit_samples_are_linspace_value_for_value():
    from cocarry.planning.route import unit_samples

    for n in range(2, 3000):
        assert np.array_equal(unit_samples(n), np.linspace(0.0, 1.0, n)), n


def _both(monkeypatch, call):
    """``call()`` with the compiled loops and with numpy's versions."""
    from cocarry import jit
    from cocarry.planning import route as route_module

    if route_module._loops() is None:
        pytest.skip("needs the fast extra (numba)")
    compiled = call()
    monkeypatch.setattr(jit, "ENABLED", False)
    plain = call()
    monkeypatch.setattr(jit, "ENABLED", True)
    return compiled, plain


def test_the_compiled_route_look_ups_give_numpys_values(monkeypatch):
    rng = np.random.default_rng(11)
    for _ in range(200):
        n = int(rng.integers(1, 400))
        points = np.cumsum(rng.normal(0.0, 0.05, (n, 2)), axis=0) + rng.uniform(0, 5, 2)
        if n > 3:
            points[n // 2] = points[n // 3]  # a tie: the first of them counts
        route = Route.from_points(points)
        x, y = (float(v) for v in points[int(rng.integers(n))] + rng.normal(0, 0.3, 2))
        compiled, plain = _both(
            monkeypatch, lambda r=route, x=x, y=y: (r.progress(x, y), r.distance_to(x, y))
        )
        assert compiled == plain
    loop = Route.from_points(np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 0.0]]))
    compiled, plain = _both(monkeypatch, lambda: loop.progress(0.0, 0.0))
    assert compiled == plain == 0.0  # of two nearest points, the first


def test_the_compiled_line_of_sight_gives_numpys_answer(monkeypatch):
    obstacles = ObstacleMap((0, 0, 6, 4), [box(3.0, 2.0, 1.0, 0.8), box(1.2, 3.2, 0.3, 0.3)])
    grid = rasterise(obstacles, 0.05)
    field = GridPlanner(grid).plan((5.5, 0.5), 0.3)
    blocked = field.blocked
    rng = np.random.default_rng(5)
    answers = set()
    for _ in range(3000):
        a = tuple(float(v) for v in rng.uniform(-0.2, [6.2, 4.2]))
        b = tuple(float(v) for v in a + rng.normal(0.0, 1.5, 2))
        compiled, plain = _both(
            monkeypatch, lambda a=a, b=b: line_of_sight(blocked, grid.occupied, grid, a, b)
        )
        assert compiled == plain, (a, b)
        # which case of the answer it was: clear, through an obstacle, out of a band
        hits = [blocked[grid.cell_of(*p)] for p in np.linspace(a, b, 50)]
        answers.add((plain, hits[0], any(hits)))
    assert {(True, False, False), (False, False, True), (True, True, True)} <= answers


def test_the_compiled_interpolation_is_numpys(monkeypatch):
    # arc lengths with repeats (a zero step), points at the knots, between, at the ends
    from cocarry.planning import route as route_module

    if route_module._loops() is None:
        pytest.skip("needs the fast extra (numba)")
    interp = route_module._loops().point_along
    rng = np.random.default_rng(8)
    for _ in range(300):
        n = int(rng.integers(1, 60))
        steps = rng.exponential(0.1, n - 1) * (rng.random(n - 1) > 0.2)  # some zero
        s = np.concatenate([[0.0], np.cumsum(steps)])
        xs, ys = rng.normal(0, 3, n), rng.normal(0, 3, n)
        xs[rng.random(n) < 0.1] = np.inf  # a slope of inf or NaN: numpy's way around
        ats = [*rng.uniform(-0.5, s[-1] + 0.5, 20), *s, 0.0, s[-1]]
        for at in ats:
            clipped = min(max(float(at), 0.0), float(s[-1]))
            want = (float(np.interp(clipped, s, xs)), float(np.interp(clipped, s, ys)))
            got = interp(s, xs, ys, float(at))
            assert np.array_equal(got, want, equal_nan=True), (s, xs, at)


def test_the_compiled_waypoint_is_the_plain_one(monkeypatch):
    obstacles = ObstacleMap((0, 0, 8, 6), [box(4.0, 3.0, 1.0, 2.0), box(2.0, 1.2, 0.5, 0.5)])
    grid = rasterise(obstacles, 0.05)
    field = GridPlanner(grid).plan((7.2, 5.2), 0.3)
    rng = np.random.default_rng(21)
    seen = set()
    for k in range(400):
        x, y = (float(v) for v in rng.uniform((0.4, 0.4), (7.6, 5.6)))
        if not field.reachable(x, y):
            continue
        route = field.route(x, y)
        ahead, step = float(rng.choice([0.0, 0.3, 1.5, 20.0])), float(rng.choice([0.25, 0.1]))
        goal = field.blocked if k % 2 else None
        qx, qy = x + float(rng.normal(0, 0.2)), y + float(rng.normal(0, 0.2))
        compiled, plain = _both(
            monkeypatch,
            lambda r=route, a=ahead, s=step, g=goal, qx=qx, qy=qy: pick_waypoint(
                r, qx, qy, field.blocked, grid, a, step_m=s, goal_blocked=g
            ),
        )
        assert compiled == plain, (x, y, ahead, step)
        seen.add((plain[2] == route.length_m, plain[2] == route.progress(qx, qy) + step))
    assert len(seen) >= 2  # the goal itself, a point along, the fallback ahead


def test_the_candidates_are_numpys_arange():
    # waypoint_along's count and values, written out, against np.arange(end, s0, -step)
    import math

    rng = np.random.default_rng(4)
    for _ in range(20000):
        s0 = float(rng.uniform(0, 30))
        end = s0 + float(rng.choice([0.0, rng.uniform(0, 2), rng.uniform(0, 1e-12)]))
        step = float(rng.choice([0.25, 0.1, rng.uniform(0.01, 1.0)]))
        want = np.arange(end, s0, -step).tolist()
        span = (s0 - end) / -step
        count = max(math.ceil(span), 0) if span != 0.0 or s0 == end else 1
        second = end + -step
        delta = second - end
        got = [end if i == 0 else (second if i == 1 else end + i * delta) for i in range(count)]
        assert got == want, (end, s0, step)
