"""The grid planner: optimality, clearance, virtual obstacles and failures."""

import heapq
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cocarry.errors import GoalBlockedError, UnreachableGoalError
from cocarry.params import PlannerParams
from cocarry.planning import GridPlanner, ObstacleMap, Route, box, rasterise
from cocarry.planning.grid import OccupancyGrid

FLAT = PlannerParams(clearance_weight=0.0)


def test_empty_grid_route_has_octile_length():
    m = ObstacleMap((0, 0, 4, 3), [])
    planner = GridPlanner(rasterise(m, 0.05), FLAT)
    # cell centres (0.525, 0.525) -> (2.525, 1.525): 40 by 20 cells,
    # octile = 20·√2 + 20 cells = 48.2843 cells = 2.41421 m
    field = planner.plan((2.525, 1.525), inflation_m=0.0)
    row, col = planner.grid.cell_of(0.525, 0.525)
    assert field.cost_to_go[row * planner.grid.shape[1] + col] == pytest.approx(2.414214, abs=1e-5)
    route = Route.from_points(field.route_from(0.525, 0.525))
    assert route.length_m == pytest.approx(2.414214, abs=1e-5)


def test_rasterised_box_and_clearance():
    grid = rasterise(ObstacleMap((0, 0, 4, 3), [box(2.0, 1.5, 1.0, 1.0)]), 0.05)
    assert grid.occupied[grid.cell_of(2.0, 1.5)]
    assert not grid.occupied[grid.cell_of(1.4, 1.5)]
    # cell centre (0.975, 1.525) is 0.525 m from the box face at x = 1.5, 0.975 from the wall
    assert grid.clearance_m[grid.cell_of(0.975, 1.525)] == pytest.approx(0.525, abs=0.05)


def test_a_thin_wall_does_not_leak():
    wall = box(2.0, 1.2, 0.01, 2.4)  # 1 cm thick, from the floor to y = 2.4
    planner = GridPlanner(rasterise(ObstacleMap((0, 0, 4, 3), [wall]), 0.05), FLAT)
    route = Route.from_points(planner.plan((3.5, 1.0), 0.0).route_from(0.5, 1.0))
    assert route.points[:, 1].max() > 2.4  # went round the end of the wall


def test_route_keeps_the_inflation_clearance():
    m = ObstacleMap((0, 0, 8, 6), [box(4, 3, 1.0, 2.0)])
    grid = rasterise(m, 0.05)
    route = Route.from_points(GridPlanner(grid).plan((6.5, 3.0), 0.8).route_from(1.5, 3.0))
    inner = route.points[1:-1]
    assert min(m.clearance(x, y) for x, y in inner) >= 0.8 - 0.05


def test_virtual_obstacle_moves_the_route_to_the_other_side():
    m = ObstacleMap((0, 0, 8, 6), [box(4, 3, 1.0, 1.0)])
    planner = GridPlanner(rasterise(m, 0.05))
    start, goal = (1.0, 2.8), (7.0, 2.8)
    below = Route.from_points(planner.plan(goal, 0.5).route_from(*start))
    side = np.sign(np.mean(below.points[:, 1]) - 3.0)
    blocked_x, blocked_y = 4.0, 3.0 + side * 1.6  # in the corridor the route used
    other = Route.from_points(
        planner.plan(goal, 0.5, [(blocked_x, blocked_y, 0.3)]).route_from(*start)
    )
    assert np.sign(np.mean(other.points[:, 1]) - 3.0) == -side
    assert min(math.hypot(x - blocked_x, y - blocked_y) for x, y in other.points) > 0.8


def test_goal_inside_an_obstacle_is_refused():
    planner = GridPlanner(rasterise(ObstacleMap((0, 0, 8, 6), [box(4, 3, 1.0, 1.0)]), 0.05))
    with pytest.raises(GoalBlockedError, match="inside an obstacle"):
        planner.plan((4.0, 3.0), 0.5)
    with pytest.raises(GoalBlockedError, match="clearance"):
        planner.plan((4.0, 3.7), 0.5)
    with pytest.raises(GoalBlockedError, match="outside the arena"):
        planner.plan((9.0, 3.0), 0.5)


def test_unreachable_goal_is_reported():
    wall = box(4.0, 3.0, 0.2, 6.0)  # splits the arena in two
    planner = GridPlanner(rasterise(ObstacleMap((0, 0, 8, 6), [wall]), 0.05))
    field = planner.plan((6.0, 3.0), 0.3)
    with pytest.raises(UnreachableGoalError, match="no collision-free route"):
        field.route_from(2.0, 3.0)


def _reference_dijkstra(free: np.ndarray, goal: tuple[int, int]) -> np.ndarray:
    rows, cols = free.shape
    dist = np.full(free.shape, np.inf)
    dist[goal] = 0.0
    heap = [(0.0, goal)]
    while heap:
        d, (r, c) = heapq.heappop(heap)
        if d > dist[r, c]:
            continue
        for dr in (-1, 0, 1):
            for dc in (-1, 0, 1):
                nr, nc = r + dr, c + dc
                if (dr, dc) == (0, 0) or not (0 <= nr < rows and 0 <= nc < cols):
                    continue
                if not free[nr, nc] or (dr and dc and not (free[r + dr, c] and free[r, c + dc])):
                    continue
                nd = d + math.hypot(dr, dc)
                if nd < dist[nr, nc]:
                    dist[nr, nc] = nd
                    heapq.heappush(heap, (nd, (nr, nc)))
    return dist


@settings(max_examples=40, deadline=None)
@given(st.lists(st.booleans(), min_size=64, max_size=64), st.integers(0, 63))
def test_cost_to_go_is_optimal_against_a_reference(cells, goal_index):
    occupied = np.array(cells, dtype=bool).reshape(8, 8)
    goal = divmod(goal_index, 8)
    occupied[goal] = False
    grid = OccupancyGrid(0.0, 0.0, 1.0, occupied, np.where(occupied, 0.0, 10.0).astype(np.float32))
    planner = GridPlanner(grid, PlannerParams(resolution_m=1.0, clearance_weight=0.0))
    field = planner.plan((goal[1] + 0.5, goal[0] + 0.5), 0.0)
    expected = _reference_dijkstra(~occupied, goal)
    assert np.allclose(field.cost_to_go.reshape(8, 8), expected)


def test_routes_reuse_the_last_chain_and_stay_the_same():
    m = ObstacleMap((0, 0, 8, 6), [box(4, 3, 1.0, 2.0), box(2, 1.5, 0.6, 0.6)])
    grid = rasterise(m, 0.05)
    planner = GridPlanner(grid)
    rng = np.random.default_rng(3)
    starts = rng.uniform((0.8, 0.8), (7.2, 5.2), size=(40, 2))
    reused = planner.plan((6.5, 3.0), 0.5)
    for x, y in starts:
        if not reused.reachable(x, y):
            continue
        fresh = planner.plan((6.5, 3.0), 0.5)  # a new field: no memory of earlier routes
        fresh.memo.forget_chain()
        assert np.array_equal(reused.route_from(x, y), fresh.route_from(x, y))


@pytest.mark.parametrize("engine", ["scipy", "numba"])
def test_route_reuses_the_last_chain_and_equals_a_fresh_route(engine):
    # a pair walking along its route, pushed off it now and then: every Route the field
    # builds (reusing the last chain's centres and step lengths) equals the one built
    # from the points afresh, bit for bit
    from cocarry.planning import kernels

    if engine == "numba" and not kernels.HAVE_NUMBA:
        pytest.skip("needs the fast extra (numba)")
    m = ObstacleMap((0, 0, 8, 6), [box(4.0, 3.0, 1.0, 2.0), box(6.0, 1.5, 0.5, 0.5)])
    planner = GridPlanner(rasterise(m, 0.05), engine=engine)
    field = planner.plan((7.2, 5.2), 0.3)
    rng = np.random.default_rng(3)
    x, y = 0.7, 0.8
    reused = 0
    for k in range(80):
        route = field.route(x, y)
        fresh = Route.from_points(field.route_from(x, y))
        assert np.array_equal(route.points, fresh.points)
        assert np.array_equal(route.s, fresh.s)
        reused += field.memo.cells is not None and len(route.points) > 10
        # walk 8 cm along it, sometimes a push of up to 30 cm to the side
        x, y = route.point_at(0.08)
        if k % 9 == 4:
            x, y = x + rng.uniform(-0.3, 0.3), y + rng.uniform(-0.3, 0.3)
    assert reused > 50


@settings(max_examples=100, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5)), min_size=2, max_size=40),
    st.floats(-6, 6),
    st.floats(-6, 6),
)
def test_distance_to_a_route_is_the_smallest_hypot(points, x, y):
    route = Route.from_points(np.array(points))
    pts = np.array(points)
    assert route.distance_to(x, y) == float(np.min(np.hypot(pts[:, 0] - x, pts[:, 1] - y)))


@pytest.mark.parametrize("engine", ["scipy", "numba"])
def test_a_route_from_the_goals_own_cell_and_its_neighbours(engine):
    # one-cell and two-cell chains: the start and the goal are the route's only points
    from cocarry.planning import kernels

    if engine == "numba" and not kernels.HAVE_NUMBA:
        pytest.skip("needs the fast extra (numba)")
    planner = GridPlanner(rasterise(ObstacleMap((0, 0, 4, 3), []), 0.05), engine=engine)
    field = planner.plan((2.0125, 1.5125), 0.3)
    for x, y in [(2.01, 1.51), (2.02, 1.52), (2.06, 1.51), (2.06, 1.56), (1.96, 1.46)]:
        route = field.route(x, y)
        fresh = Route.from_points(field.route_from(x, y))
        assert route.points[0].tolist() == [x, y]
        assert route.points[-1].tolist() == [2.0125, 1.5125]
        assert len(route.points) <= 3
        assert np.array_equal(route.points, fresh.points)
        assert np.array_equal(route.s, fresh.s)
        assert np.array_equal(route.xs, route.points[:, 0])
        assert np.array_equal(route.ys, route.points[:, 1])
