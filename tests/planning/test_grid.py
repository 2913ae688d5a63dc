"""The occupancy grid's clearance: an exact distance transform."""

import numpy as np


def test_the_distance_transform_is_scipys_to_the_last_bit():
    from scipy import ndimage

    from cocarry.planning.grid import distance_to_nearest_blocked

    rng = np.random.default_rng(7)
    for _ in range(200):
        rows, cols = rng.integers(1, 60, 2)
        free = np.pad(rng.random((rows, cols)) > rng.uniform(0, 0.7), 1, constant_values=False)
        got = distance_to_nearest_blocked(free)
        assert got.dtype == np.float64
        assert np.array_equal(got, ndimage.distance_transform_edt(free))
    # by hand: a 3 × 5 free block in its ring; the middle cell is 2 from the ring's sides
    free = np.pad(np.ones((3, 5), dtype=bool), 1, constant_values=False)
    got = distance_to_nearest_blocked(free)
    assert got[2, 3] == 2.0 and got[1, 1] == 1.0 and got[0, 0] == 0.0


def test_the_plain_distance_transform_gives_the_same_squares():
    from scipy import ndimage

    from cocarry.planning.grid import squared_distances_numpy

    rng = np.random.default_rng(8)
    for _ in range(100):
        rows, cols = rng.integers(1, 40, 2)
        free = np.pad(rng.random((rows, cols)) > rng.uniform(0, 0.7), 1, constant_values=False)
        got = np.sqrt(squared_distances_numpy(free).astype(np.float64))
        assert np.array_equal(got, ndimage.distance_transform_edt(free))


def test_a_point_moved_across_to_the_middle_of_its_corridor_by_hand():
    from cocarry.planning import ObstacleMap, rasterise

    # a 6 × 3 m room at 5 cm: its walls at y = 0 and y = 3, the middle at y = 1.5
    grid = rasterise(ObstacleMap((0.0, 0.0, 6.0, 3.0), []), 0.05)
    points = np.array([[3.0, 0.5], [3.0, 2.6], [3.0, 1.52]])
    moved, half_width = grid.across(points, 2.0)
    # 0.5 m above the lower wall: up its clearance's rise to the middle, 1.5 m from both
    assert moved[0, 0] == 3.0 and 1.40 <= moved[0, 1] <= 1.60
    assert 1.40 <= half_width[0] <= 1.55
    assert moved[1, 0] == 3.0 and 1.40 <= moved[1, 1] <= 1.60  # and down, from the upper
    assert abs(moved[2, 1] - 1.52) <= 0.05  # in the middle already: (nearly) stays
    # within reach only: 0.3 m from the wall, 0.5 m of reach, the clearance 0.8 there
    moved, half_width = grid.across(np.array([[3.0, 0.3]]), 0.5)
    assert moved[0, 1] == 0.8 and 0.75 <= half_width[0] <= 0.85
