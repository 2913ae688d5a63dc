"""The compiled (numba) and the scipy planner give identical fields, and the next-cell
rule reproduces what scipy's own Dijkstra reports on the paper maps."""

import contextlib

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cocarry.planning import kernels
from cocarry.planning.explicit import predecessors_from
from cocarry.planning.search import GridPlanner
from cocarry.scenarios import load_scenario
from cocarry.types import Formation

numba_only = pytest.mark.skipif(not kernels.HAVE_NUMBA, reason="needs the fast extra (numba)")


@pytest.fixture(scope="module", params=["paper1", "paper3", "paper5"])
def paper(request):
    return load_scenario(request.param)


@numba_only
@pytest.mark.parametrize("formation", list(Formation))
@pytest.mark.parametrize("discs", [(), ((3.0, 1.2, 0.3),), ((2.5, 3.0, 0.4), (5.0, 2.0, 0.3))])
def test_numba_and_scipy_give_identical_fields(paper, formation, discs):
    g = paper.cycle_params.geometry
    fields = [
        GridPlanner(paper.grid, paper.cycle_params.planner, engine=e).plan(
            tuple(paper.scenario.goal), g.inflation_m(formation), discs
        )
        for e in ("numba", "scipy")
    ]
    assert np.array_equal(fields[0].cost_to_go, fields[1].cost_to_go)  # bit for bit
    assert np.array_equal(fields[0].next_cell, fields[1].next_cell)
    assert np.array_equal(fields[0].blocked, fields[1].blocked)


@pytest.mark.parametrize("formation", list(Formation))
def test_the_next_cell_rule_is_what_scipys_dijkstra_reports(paper, formation):
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    planner = GridPlanner(paper.grid, paper.cycle_params.planner, engine="scipy")
    field = planner.plan(
        tuple(paper.scenario.goal), paper.cycle_params.geometry.inflation_m(formation)
    )
    _, _, weights = planner._base_for(paper.cycle_params.geometry.inflation_m(formation))
    n = field.cost_to_go.size
    graph = csr_matrix(
        (weights.ravel(), planner.graph.neighbours.ravel(), planner.graph.indptr), shape=(n, n)
    )
    source = int(np.flatnonzero(field.cost_to_go == 0.0)[0])
    dist, pred = dijkstra(graph, directed=True, indices=source, return_predecessors=True)
    assert np.array_equal(dist, field.cost_to_go)
    reachable = np.isfinite(dist)
    assert np.array_equal(pred[reachable], field.next_cell[reachable])


def _random_grid(rows, cols, seed):
    rng = np.random.default_rng(seed)
    blocked = rng.random((rows, cols)) < 0.25
    source = int(rng.integers(rows * cols))
    blocked.ravel()[source] = False
    cost = 1.0 + rng.random(rows * cols) * 3.0
    lengths = np.array([np.hypot(dr, dc) for dr, dc in kernels.STEPS]) * 0.05
    return rng, blocked, source, cost, lengths


def _scipy_field(blocked, cost, source):
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    from cocarry.planning.grid import OccupancyGrid

    rows, cols = blocked.shape
    grid = OccupancyGrid(0.0, 0.0, 0.05, blocked, np.ones((rows, cols), np.float32))
    planner = GridPlanner(grid, engine="scipy")
    weights = planner._weights(slice(None), blocked, cost)
    n = rows * cols
    graph = csr_matrix(
        (weights.ravel(), planner.graph.neighbours.ravel(), planner.graph.indptr), shape=(n, n)
    )
    dist = dijkstra(graph, directed=True, indices=source)
    return dist, predecessors_from(planner.graph.neighbours, weights, dist)


@contextlib.contextmanager
def plain_kernels(plain):
    """The kernels' source run uncompiled (as without numba) when ``plain``."""
    names = ("search_towards", "next_cell_of", "_heuristic", "_sift_down")
    saved = {name: getattr(kernels, name) for name in names}
    if plain:
        for name, f in saved.items():
            setattr(kernels, name, getattr(f, "py_func", f))
    try:
        yield
    finally:
        for name, f in saved.items():
            setattr(kernels, name, f)


@settings(max_examples=40, deadline=None)
@given(st.integers(3, 14), st.integers(3, 14), st.integers(0, 2**31 - 1))
def test_the_kernels_as_plain_python_match_the_explicit_graph(rows, cols, seed):
    """On random blocked cells and costs: the search run to the end gives scipy's
    distances, and the rule scipy's next cells."""
    _, blocked, source, cost, lengths = _random_grid(rows, cols, seed)
    lazy = kernels.LazySearch(blocked, cost, lengths, source)
    search = getattr(kernels.search_towards, "py_func", kernels.search_towards)
    preds_ = getattr(kernels.grid_predecessors, "py_func", kernels.grid_predecessors)
    lazy.size = search(lazy.graph, lazy.dist, lazy.heap, lazy.size, -1, lazy.h_scale)
    expected, expected_pred = _scipy_field(blocked, cost, source)
    assert lazy.size == 0
    assert np.array_equal(lazy.dist, expected)
    pred = preds_(lazy.graph, lazy.dist)
    assert np.array_equal(pred, expected_pred)
    # the chain of next cells from any reachable cell ends at the source, downhill
    for start in np.flatnonzero(np.isfinite(lazy.dist))[:10]:
        node, steps = int(start), 0
        while node != source:
            nxt = int(pred[node])
            assert lazy.dist[nxt] < lazy.dist[node]
            node, steps = nxt, steps + 1
            assert steps <= rows * cols


def _chain(lazy, start):
    cells = [start]
    while lazy.dist[cells[-1]] != 0.0:
        cells.append(lazy.next_of(cells[-1]))
    return cells


@settings(max_examples=60, deadline=None)
@given(st.integers(3, 24), st.integers(3, 24), st.integers(0, 2**31 - 1))
def test_a_search_stopped_early_gives_the_full_fields_routes(rows, cols, seed):
    """Query after query from random starts on one field, never completed: each route,
    cell by cell, and each distance on it are what the full Dijkstra gives."""
    for plain in (False, True):
        with plain_kernels(plain):
            _check_early_stops(*_random_grid(rows, cols, seed))


def _check_early_stops(rng, blocked, source, cost, lengths):
    rows, cols = blocked.shape
    expected, expected_pred = _scipy_field(blocked, cost, source)
    lazy = kernels.LazySearch(blocked, cost, lengths, source)
    for start in rng.integers(rows * cols, size=6):
        start = int(start)
        lazy.towards(start)
        if not np.isfinite(expected[start]):
            assert lazy.size == 0 and not np.isfinite(lazy.dist[start])  # searched it all
            continue
        cells = _chain(lazy, start)
        want = [start]
        while expected[want[-1]] != 0.0:
            want.append(int(expected_pred[want[-1]]))
        assert cells == want
        assert np.array_equal(lazy.dist[cells], expected[cells])


@numba_only
def test_a_corner_to_corner_route_searches_a_fraction_of_an_open_grid():
    from cocarry.planning import ObstacleMap, rasterise

    grid = rasterise(ObstacleMap((0.0, 0.0, 20.0, 20.0), []), 0.05)
    planner = GridPlanner(grid, engine="numba")
    field_ = planner.plan((19.0, 19.0), 0.3)
    route = field_.route_from(1.0, 1.0)
    searched = np.isfinite(field_.dist).mean()
    assert searched < 0.2  # a band along the diagonal
    reference = GridPlanner(grid, engine="scipy").plan((19.0, 19.0), 0.3)
    assert np.array_equal(route, reference.route_from(1.0, 1.0))
    assert np.array_equal(field_.cost_to_go, reference.cost_to_go)  # completes on demand
    assert np.isfinite(field_.dist).mean() > 0.9


def test_asking_for_numba_without_it_says_how_to_install(monkeypatch):
    monkeypatch.setattr(kernels, "HAVE_NUMBA", False)
    grid = load_scenario("paper1").grid
    with pytest.raises(ImportError, match=r"pip install 'cocarry\[fast\]'"):
        GridPlanner(grid, engine="numba")
    assert GridPlanner(grid).engine == "scipy"  # auto falls back
    with pytest.raises(ValueError, match="engine must be one of"):
        GridPlanner(grid, engine="cuda")
