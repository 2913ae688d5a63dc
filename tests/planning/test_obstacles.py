"""Nearest-border look-ups of the obstacle map."""

import math

import numpy as np
import pytest
from shapely.geometry import Polygon

from cocarry.errors import InvalidInputError
from cocarry.planning import ObstacleMap, box, disc


def same(vectors, expected):
    return np.allclose(sorted(vectors), sorted(expected), atol=1e-9)


def test_nearest_border_of_a_box_and_of_the_walls():
    m = ObstacleMap((0, 0, 10, 10), [box(5, 5, 2, 2)], reach_m=3.0)
    # from (2.5, 5): the box's left face is 1.5 m to the right; the left wall 2.5 m away
    vecs = m.border_vectors([(2.5, 5.0, 0.0)], within_m=3.0)
    assert same(vecs, [(1.5, 0.0), (-2.5, 0.0)])


def test_body_radius_shortens_the_vector():
    m = ObstacleMap((0, 0, 10, 10), [box(5, 5, 2, 2)], reach_m=3.0)
    vecs = m.border_vectors([(2.5, 5.0, 0.5)], within_m=1.5)
    assert same(vecs, [(1.0, 0.0)])


def test_closest_body_point_wins():
    m = ObstacleMap((0, 0, 10, 10), [box(5, 5, 2, 2)], reach_m=3.0)
    points = [(2.0, 5.0, 0.0), (3.5, 4.0, 0.0)]  # second is 0.5 m from the left face
    vecs = m.border_vectors(points, within_m=1.0, near=(2.5, 5.0))
    assert same(vecs, [(0.5, 0.0)])


def test_point_inside_gets_a_vector_pointing_into_the_obstacle():
    m = ObstacleMap((0, 0, 10, 10), [box(5, 5, 2, 2)], reach_m=3.0)
    ((vx, vy),) = [v for v in m.border_vectors([(4.2, 5.0, 0.0)], within_m=0.5)]
    # nearest border is 0.2 m to the left; the reported vector points right (inwards),
    # so -r, the direction of repulsion, pushes left and out
    assert vx > 0 and abs(vy) < 1e-12
    assert math.hypot(vx, vy) == pytest.approx(1e-6)


def test_far_obstacles_are_never_touched():
    obstacles = [box(x + 0.5, y + 0.5, 0.3, 0.3) for x in range(0, 40, 2) for y in range(0, 40, 2)]
    m = ObstacleMap((0, 0, 40, 40), obstacles, reach_m=2.5)
    assert m.n_obstacles == 400
    assert len(m.candidates(20.0, 20.0)) < 40


def test_clearance_and_contains():
    m = ObstacleMap((0, 0, 10, 10), [disc(5, 5, 1.0)])
    assert m.contains(5, 5) and m.contains(-1, 5)
    assert not m.contains(2, 5)
    assert m.clearance(2.0, 5.0) == pytest.approx(2.0, abs=0.01)
    assert m.clearance(5.0, 9.5) == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("bounds", "obstacles", "match"),
    [
        ((0, 0, -1, 5), [], "xmax > xmin"),
        ((0, 0, math.nan, 5), [], "finite"),
        ((0, 0, 5, 5), [Polygon([(0, 0), (1, 1), (0, 1), (1, 0)])], "0. is not a valid"),
        ((0, 0, 5, 5), ["box"], "obstacle 0 .counted from 0. is not a polygon"),
    ],
)
def test_bad_maps_are_refused(bounds, obstacles, match):
    with pytest.raises(InvalidInputError, match=match):
        ObstacleMap(bounds, obstacles)


def _random_map(n: int, rng: np.random.Generator) -> ObstacleMap:
    shapes = []
    for _ in range(n):
        x, y = rng.uniform(0.5, 9.5, 2)
        if rng.random() < 0.5:
            shapes.append(box(float(x), float(y), *rng.uniform(0.1, 1.2, 2), yaw=rng.uniform(0, 3)))
        else:
            shapes.append(disc(float(x), float(y), float(rng.uniform(0.05, 0.6))))
    return ObstacleMap((0.0, 0.0, 10.0, 8.0), shapes, reach_m=float(rng.uniform(1.5, 3.0)))


def _random_body(rng: np.random.Generator) -> list[tuple[float, float, float]]:
    x, y = rng.uniform(-0.3, 10.3), rng.uniform(-0.3, 8.3)  # off the map now and then
    return [
        (float(x + dx), float(y + dy), float(r))
        for dx, dy, r in [
            (0, 0, 0.3),
            (*rng.uniform(-0.6, 0.6, 2), 0.05),
            (*rng.uniform(-1, 1, 2), 0.25),
        ]
    ]


def _as_run(packed, how: str):
    """``packed`` as the plain code runs it, or compiled by numba (skipped without it)."""
    if how == "plain":
        return packed
    from cocarry import jit

    family = jit.compile_family([packed])
    if family is None:
        pytest.skip("needs the fast extra (numba)")
    return getattr(family, packed.__name__)


@pytest.mark.parametrize("how", ["plain", "compiled"])
def test_the_packed_look_up_gives_the_same_vectors(how):
    # the compiled cycle's look-up against the method, to the last bit, inside obstacles too
    from cocarry.planning.obstacles import border_vectors_packed

    look_up = _as_run(border_vectors_packed, how)
    rng = np.random.default_rng(3)
    found = inside = 0
    for n in (0, 3, 40):
        obstacles = _random_map(n, rng)
        tables = obstacles.packed()
        for _ in range(300 if how == "compiled" else 60):
            points = tuple(_random_body(rng))  # compiled code takes a tuple of tuples fast
            near = points[1][:2]
            within = float(rng.uniform(0.05, 1.2))
            expected = obstacles.border_vectors(list(points), within, near=near)
            assert list(look_up(tables, points, within, near)) == expected
            found += len(expected)
            inside += any(obstacles.contains(x, y) for x, y, _ in points)
    assert found > 100 and inside > 3  # the cases that matter were met


def test_the_corner_nearest_a_segment_by_hand():
    # a unit box with its lower-left corner at (2, 1); the segment from (0, 0.9) to (4,
    # 0.9) passes 0.1 below that corner (at t = 0.5) and the lower-right one (t = 0.75)
    obstacles = ObstacleMap((0.0, 0.0, 10.0, 8.0), [box(2.5, 1.5, 1.0, 1.0)])
    t, d = obstacles.corner_near((0.0, 0.9), (4.0, 0.9), 0.3, (2.0, 0.9))
    assert (t, d) == (pytest.approx(0.5), pytest.approx(0.1))  # the first of the two nearest
    assert obstacles.corner_near((0.0, 0.9), (4.0, 0.9), 0.05, (2.0, 0.9)) == (-1.0, math.inf)
    # beyond an end: the foot clamps to it, and the distance is to the end
    t, d = obstacles.corner_near((0.0, 0.6), (1.7, 0.6), 0.6, (1.0, 0.6))
    assert t == 1.0 and d == pytest.approx(math.hypot(0.3, 0.4))


@pytest.mark.parametrize("how", ["plain", "compiled"])
def test_the_packed_corner_look_up_gives_the_same_corner(how):
    from cocarry.planning.obstacles import corner_near_packed

    look_up = _as_run(corner_near_packed, how)
    rng = np.random.default_rng(4)
    found = tried = 0
    for n in (0, 3, 40):
        obstacles = _random_map(n, rng)
        tables = obstacles.packed()
        for _ in range(300 if how == "compiled" else 60):
            a = (float(rng.uniform(0, 10)), float(rng.uniform(0, 8)))
            b = (a[0] + float(rng.uniform(-1, 1)), a[1] + float(rng.uniform(-1, 1)))
            near = ((a[0] + b[0]) / 2, (a[1] + b[1]) / 2)
            within = float(rng.uniform(0.05, 0.5))
            expected = obstacles.corner_near(a, b, within, near)
            assert look_up(tables, a, b, within, near) == expected
            found += expected[0] >= 0.0
            tried += 1
    assert found > tried / 10  # corners were met
