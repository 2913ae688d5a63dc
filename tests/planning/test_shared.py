"""Fields and planners shared between episodes give the results of fields of their own."""

import numpy as np
import pytest
from shapely.geometry import box

from cocarry.experiments.episode.loop import run_episode
from cocarry.humans import get_profile
from cocarry.planning import ObstacleMap, rasterise, shared
from cocarry.planning.route import Route
from cocarry.planning.search import GridPlanner
from cocarry.scenarios import load_scenario


def _map(width=8.0):
    return ObstacleMap((0, 0, width, 6), [box(4.0, 3.0, 5.0, 4.5), box(1.5, 1.0, 2.0, 2.0)])


def test_an_equal_grid_gets_the_same_field_and_a_different_request_another():
    shared.clear()
    a = GridPlanner(rasterise(_map(), 0.05))
    b = GridPlanner(rasterise(_map(), 0.05))  # another grid object, equal cell for cell
    assert a.grid is not b.grid and a.grid.fingerprint == b.grid.fingerprint
    field = shared.field(a, (7.0, 5.0), 0.3)
    assert shared.field(b, (7.0, 5.0), 0.3) is field
    assert shared.field(a, (7.0, 5.0), 0.35) is not field
    assert shared.field(a, (7.0, 5.0), 0.3, ((3.0, 2.0, 0.4),)) is not field
    assert shared.field(a, (6.5, 5.0), 0.3) is not field
    other = GridPlanner(rasterise(_map(width=8.05), 0.05))
    assert other.grid.fingerprint != a.grid.fingerprint
    assert shared.field(other, (7.0, 5.0), 0.3) is not field


def test_a_shared_field_routes_as_a_field_of_its_own():
    # one field asked for routes from everywhere (as episode after episode would), and
    # a fresh field per route: the same routes, bit for bit
    shared.clear()
    planner = GridPlanner(rasterise(_map(), 0.05))
    used = shared.field(planner, (7.0, 5.0), 0.3)
    rng = np.random.default_rng(11)
    checked = 0
    for x, y in rng.uniform((0.5, 0.5), (7.5, 5.5), size=(60, 2)):
        fresh = planner.plan((7.0, 5.0), 0.3)
        if not fresh.reachable(x, y):
            continue
        mine, theirs = used.route(x, y), fresh.route(x, y)
        assert np.array_equal(mine.points, theirs.points)
        assert np.array_equal(mine.s, theirs.s)
        assert isinstance(mine, Route)
        checked += 1
    assert checked > 30


def test_planners_are_shared_by_map_and_parameters():
    shared.clear()
    params = load_scenario("paper1").cycle_params.planner
    a = shared.planner(_map(), params)
    assert shared.planner(_map(), params) is a
    assert shared.planner(_map(width=7.0), params) is not a


def test_large_grids_are_not_kept(monkeypatch):
    shared.clear()
    monkeypatch.setattr(shared, "MAX_CELLS", 100)
    planner = GridPlanner(rasterise(_map(), 0.05))
    assert shared.field(planner, (7.0, 5.0), 0.3) is not shared.field(planner, (7.0, 5.0), 0.3)


def test_a_planning_error_is_raised_each_time_and_not_kept():
    from cocarry.errors import GoalBlockedError

    shared.clear()
    planner = GridPlanner(rasterise(_map(), 0.05))
    for _ in range(2):
        with pytest.raises(GoalBlockedError):
            shared.field(planner, (4.5, 3.5), 0.3)  # inside the block


@pytest.mark.parametrize("name", ["paper3", "paper4"])
def test_an_episode_after_others_on_the_map_is_the_episode_alone(name, monkeypatch):
    # paper3: the person's field changes when they read the sign; paper4: the robot's
    # with the buttons (a virtual obstacle, a formation). Alone: nothing shared at all;
    # then each run's fields come from the runs before it but the first.
    with monkeypatch.context() as m:
        m.setattr(shared, "MAX_CELLS", 0)
        alone = run_episode(load_scenario(name), get_profile("volunteer2"), 3)
    shared.clear()
    after = [run_episode(load_scenario(name), get_profile("volunteer2"), 3) for _ in range(3)]
    assert any(e["text"].startswith("accepted") for e in alone.events) == (name == "paper4")
    for result in after:
        assert result.trace == alone.trace
        assert result.events == alone.events
        assert result.metrics == alone.metrics


def test_each_thread_has_its_own_fields():
    # a field's search moves on with each route asked of it: threads never share one
    import threading

    shared.clear()
    planner = GridPlanner(rasterise(_map(), 0.05))
    mine = shared.field(planner, (7.0, 5.0), 0.3)
    theirs = []
    worker = threading.Thread(target=lambda: theirs.append(shared.field(planner, (7.0, 5.0), 0.3)))
    worker.start()
    worker.join()
    assert theirs[0] is not mine and shared.field(planner, (7.0, 5.0), 0.3) is mine
