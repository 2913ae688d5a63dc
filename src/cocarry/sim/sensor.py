"""The wrist force/torque sensor: noise, bias, saturation and a sampling rate."""

from __future__ import annotations

import numpy as np

from cocarry.sim.noise import NormalBlocks
from cocarry.sim.params import SensorParams
from cocarry.types import Wrench2D


class ForceSensor:
    """Samples the true wrench at ``rate_hz`` and holds it; randomness from ``rng`` only.

    The sensor owns ``rng``: it draws its noise ahead, a block of samples at a time.
    """

    def __init__(self, params: SensorParams, rng: np.random.Generator) -> None:
        self.params = params
        self._noise = NormalBlocks(rng, 3)
        self._next_sample = 0.0
        self._reading = Wrench2D()
        self._stamp = 0.0

    def read(self, t: float, true: Wrench2D) -> tuple[Wrench2D, float]:
        """The reading at time ``t`` and the time it was sampled."""
        p = self.params
        if t + 1e-9 >= self._next_sample:
            r0, r1, r2 = self._noise.next()
            nx, ny, nt = r0 * p.noise_N, r1 * p.noise_N, r2 * p.noise_N
            lim = p.saturation_N
            fx = min(lim, max(-lim, true.fx + p.bias_N[0] + nx))
            fy = min(lim, max(-lim, true.fy + p.bias_N[1] + ny))
            self._reading = Wrench2D(fx, fy, true.tz + 0.1 * nt)
            self._stamp = t
            self._next_sample = t + 1.0 / p.rate_hz
        return self._reading, self._stamp
