"""Noise drawn in blocks is the noise drawn one call at a time."""

import numpy as np

from cocarry.sim.noise import NormalBlocks


def test_blocks_give_the_one_call_at_a_time_samples_in_order():
    blocks = NormalBlocks(np.random.default_rng(11), 3)
    reference = np.random.default_rng(11)
    for _ in range(700):  # past two block boundaries
        sample = blocks.next()
        assert sample == reference.normal(0.0, 1.0, 3).tolist()
        assert all(type(x) is float for x in sample)


def test_each_size_keeps_its_own_stream():
    pairs = NormalBlocks(np.random.default_rng(5), 2)
    drawn = [pairs.next() for _ in range(300)]
    expected = np.random.default_rng(5).normal(0.0, 1.0, (300, 2)).tolist()
    assert drawn == expected
    assert drawn[0] != drawn[1]
