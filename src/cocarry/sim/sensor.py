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
        lim = params.saturation_N
        self._constants = (params.noise_N, lim, -lim, *params.bias_N[:2], 1.0 / params.rate_hz)

    def read(self, t: float, true: Wrench2D) -> tuple[Wrench2D, float]:
        """The reading at time ``t`` and the time it was sampled."""
        if t + 1e-9 >= self._next_sample:
            noise, lim, low, bias_x, bias_y, period = self._constants
            r0, r1, r2 = self._noise.next()
            fx = min(lim, max(low, true.fx + bias_x + r0 * noise))
            fy = min(lim, max(low, true.fy + bias_y + r1 * noise))
            self._reading = Wrench2D(fx, fy, true.tz + 0.1 * (r2 * noise))
            self._stamp = t
            self._next_sample = t + period
        return self._reading, self._stamp
