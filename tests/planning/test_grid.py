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
