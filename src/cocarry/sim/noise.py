"""Gaussian noise drawn ahead in blocks, the same samples as drawn one call at a time."""

from __future__ import annotations

import numpy as np

_BLOCK = 256


class NormalBlocks:
    """Standard normal samples of ``size`` values each, drawn from ``rng`` a block at a time.

    The samples are ``rng.normal(0.0, 1.0, size)``'s, call after call, as Python floats:
    a generator draws the same values one call at a time or many at once, and the block
    saves numpy's per-call cost. Give it a generator of its own: it draws ahead.
    """

    def __init__(self, rng: np.random.Generator, size: int) -> None:
        self._rng = rng
        self._size = size
        self._block: list[list[float]] = []
        self._next = _BLOCK

    def next(self) -> list[float]:
        if self._next == _BLOCK:
            self._block = self._rng.normal(0.0, 1.0, (_BLOCK, self._size)).tolist()
            self._next = 0
        sample = self._block[self._next]
        self._next += 1
        return sample
