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
