"""The compiled (numba) and the scipy planner give identical fields, and the next-cell
rule reproduces what scipy's own Dijkstra reports on the paper maps."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cocarry.planning import kernels
from cocarry.planning.search import GridPlanner, predecessors_from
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
        (weights.ravel(), planner._neighbours.ravel(), planner._indptr), shape=(n, n)
    )
    source = int(np.flatnonzero(field.cost_to_go == 0.0)[0])
    dist, pred = dijkstra(graph, directed=True, indices=source, return_predecessors=True)
    assert np.array_equal(dist, field.cost_to_go)
    reachable = np.isfinite(dist)
    assert np.array_equal(pred[reachable], field.next_cell[reachable])


@settings(max_examples=40, deadline=None)
@given(
    st.integers(3, 14),
    st.integers(3, 14),
    st.integers(0, 2**31 - 1),
)
def test_the_kernels_as_plain_python_match_the_explicit_graph(rows, cols, seed):
    """The kernels' source (run uncompiled, as without numba) against scipy on random
    blocked cells and costs: same distances, same next cells."""
    rng = np.random.default_rng(seed)
    blocked = rng.random((rows, cols)) < 0.25
    source = int(rng.integers(rows * cols))
    blocked.ravel()[source] = False
    cost = 1.0 + rng.random(rows * cols) * 3.0
    lengths = np.array([np.hypot(dr, dc) for dr, dc in kernels.STEPS]) * 0.05
    dijkstra_ = getattr(kernels.grid_dijkstra, "py_func", kernels.grid_dijkstra)
    preds_ = getattr(kernels.grid_predecessors, "py_func", kernels.grid_predecessors)
    flat = blocked.ravel()
    dist = dijkstra_(flat, cost, lengths, rows, cols, source, kernels._DR, kernels._DC)
    pred = preds_(flat, cost, lengths, rows, cols, dist, kernels._DR, kernels._DC)

    from cocarry.planning.grid import OccupancyGrid

    grid = OccupancyGrid(0.0, 0.0, 0.05, blocked, np.ones((rows, cols), np.float32))
    planner = GridPlanner(grid, engine="scipy")
    weights = planner._weights(slice(None), blocked, cost)
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    n = rows * cols
    graph = csr_matrix(
        (weights.ravel(), planner._neighbours.ravel(), planner._indptr), shape=(n, n)
    )
    expected = dijkstra(graph, directed=True, indices=source)
    assert np.array_equal(dist, expected)
    assert np.array_equal(pred, predecessors_from(planner._neighbours, weights, expected))
    # the chain of next cells from any reachable cell ends at the source, downhill
    for start in np.flatnonzero(np.isfinite(dist))[:10]:
        node, steps = int(start), 0
        while node != source:
            nxt = int(pred[node])
            assert dist[nxt] < dist[node]
            node, steps = nxt, steps + 1
            assert steps <= n


def test_asking_for_numba_without_it_says_how_to_install(monkeypatch):
    monkeypatch.setattr(kernels, "HAVE_NUMBA", False)
    grid = load_scenario("paper1").grid
    with pytest.raises(ImportError, match=r"pip install 'cocarry\[fast\]'"):
        GridPlanner(grid, engine="numba")
    assert GridPlanner(grid).engine == "scipy"  # auto falls back
    with pytest.raises(ValueError, match="engine must be one of"):
        GridPlanner(grid, engine="cuda")
