"""Dijkstra's search over the explicit graph in plain Python gives scipy's distances to
the last bit, and a short command hands its searches to scipy once that pays."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cocarry.planning import explicit
from cocarry.planning.explicit import explicit_graph, plain_distances, step_weights

_LENGTHS = np.array([math.hypot(dr, dc) for dr, dc in explicit.STEPS]) * 0.05


def _weights(blocked: np.ndarray, cost: np.ndarray) -> tuple[explicit.ExplicitGraph, np.ndarray]:
    graph = explicit_graph(*blocked.shape)
    return graph, step_weights(graph, _LENGTHS, slice(None), blocked, cost)


def _scipy(graph, weights, source):
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import dijkstra

    n = len(weights)
    matrix = csr_matrix((weights.ravel(), graph.neighbours.ravel(), graph.indptr), shape=(n, n))
    return dijkstra(matrix, directed=True, indices=source)


def test_a_row_of_three_cells_by_hand():
    """Steps of 5 cm weighted by the mean cost of their two cells: 0.05·(1+2)/2 = 0.075 to
    the middle cell, then 0.05·(2+3)/2 = 0.125 on: 0.2 m from the first."""
    graph, weights = _weights(np.zeros((1, 3), bool), np.array([1.0, 2.0, 3.0]))
    dist, settled = plain_distances(graph.neighbours, weights, 0)
    assert dist.tolist() == pytest.approx([0.0, 0.075, 0.2], abs=1e-15)
    assert settled == 3


def test_a_diagonal_may_not_cut_a_blocked_corner():
    """2 × 2 cells of cost 1, the top right one blocked: the bottom right cell is reached
    round the corner, 5 + 5 cm, not by the 7.07 cm diagonal; the blocked cell not at all."""
    blocked = np.array([[False, True], [False, False]])
    graph, weights = _weights(blocked, np.ones(4))
    dist, settled = plain_distances(graph.neighbours, weights, 0)
    assert dist[2] == pytest.approx(0.05) and dist[3] == pytest.approx(0.10)
    assert dist[1] == math.inf and settled == 3


@settings(max_examples=60, deadline=None)
@given(st.integers(1, 16), st.integers(1, 16), st.integers(0, 2**31 - 1))
def test_plain_distances_are_scipys_to_the_last_bit(rows, cols, seed):
    rng = np.random.default_rng(seed)
    blocked = rng.random((rows, cols)) < rng.uniform(0.0, 0.5)
    source = int(rng.integers(rows * cols))
    blocked.ravel()[source] = False
    cost = 1.0 + rng.random(rows * cols) * rng.uniform(0.0, 20.0)
    graph, weights = _weights(blocked, cost)
    dist, settled = plain_distances(graph.neighbours, weights, source)
    expected = _scipy(graph, weights, source)
    assert np.array_equal(dist.view(np.int64), expected.view(np.int64))  # bit for bit
    assert settled == np.isfinite(expected).sum()


def test_plain_search_runs_until_scipy_pays_and_only_where_asked(monkeypatch):
    """Within plain_search: plain while fewer than PLAIN_CELLS cells are settled so and
    scipy is not imported (here: said not to be); after that, and for a grid larger than
    the limit, scipy. Outside it (a run, the live bridge): scipy from the first search."""
    monkeypatch.setattr(explicit, "PLAIN_CELLS", 60)
    monkeypatch.setattr(explicit, "_plain_settled", [0])
    monkeypatch.setattr(explicit, "_scipy_imported", lambda: False)
    plain_runs = []

    def spy(neighbours, weights, source):
        plain_runs.append(len(weights))
        return plain_distances(neighbours, weights, source)

    monkeypatch.setattr(explicit, "plain_distances", spy)
    graph, weights = _weights(np.zeros((5, 5), bool), np.ones(25))
    assert np.array_equal(explicit.distances(graph, weights, 0), _scipy(graph, weights, 0))
    assert plain_runs == []  # not asked for
    with explicit.plain_search():
        for source in range(4):  # 25 cells settled each: plain, plain, plain (75), scipy
            dist = explicit.distances(graph, weights, source)
            assert np.array_equal(dist, _scipy(graph, weights, source))
        assert plain_runs == [25, 25, 25]
        monkeypatch.setattr(explicit, "_plain_settled", [0])
        big, big_weights = _weights(np.zeros((8, 8), bool), np.ones(64))  # 64 cells > 60
        assert np.array_equal(explicit.distances(big, big_weights, 0), _scipy(big, big_weights, 0))
        assert plain_runs == [25, 25, 25]
        monkeypatch.setattr(explicit, "_scipy_imported", lambda: True)  # imported: scipy's
        explicit.distances(graph, weights, 0)
        assert plain_runs == [25, 25, 25]
    monkeypatch.setattr(explicit, "_scipy_imported", lambda: False)
    monkeypatch.setattr(explicit, "_plain_settled", [0])
    explicit.distances(graph, weights, 0)
    assert plain_runs == [25, 25, 25]  # after it, as before it
