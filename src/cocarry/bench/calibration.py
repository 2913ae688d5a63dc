"""How fast this host is at the moment, timed beside each of the bench's measurements.

A shared machine's speed comes and goes: the same tick here takes 35 µs in one hour and
75 µs in another. A budget judged on the raw figure would pass or fail with the hour. So
the bench times, before and after each stage, a fixed workload that uses no cocarry
code (a change to the project cannot move it) and is made of what a tick is made of:
Python's attribute look-ups, calls and float arithmetic on small objects, a dict, and a
small numpy call. Its fastest unit, against the same unit's time on the reference host
(:data:`REFERENCE_US`), says how much slower this host is just then
(:func:`host_factor`), and each timed figure is judged on what it would be on the
reference host: the raw figure divided by that factor (a rate multiplied).

Both sides are uncontended figures (the fastest unit, the quietest block, the fastest
ticks of repeated runs), so another process taking turns on the same core slows neither
the verdict: the bench asks what the code costs on this kind of host, not how busy the
host was.
"""

from __future__ import annotations

import gc
import math
import time

import numpy as np

# The fastest calibration unit (µs) on the reference host: the project's 2-core machine,
# measured on 2026-12-24 (115–125 µs over a dozen runs on either core, the middle taken).
REFERENCE_US = 120.0


class _Body:
    __slots__ = ("vx", "vy", "x", "y")

    def __init__(self, x: float, y: float) -> None:
        self.x, self.y, self.vx, self.vy = x, y, 0.0, 0.0


def calibration_work(steps: int = 10) -> float:
    """The fixed workload: 32 bodies pulled to the origin for ``steps`` steps (about
    0.1 ms here). Returns a number that depends on every step, so nothing is skipped."""
    bodies = [_Body(math.cos(k), math.sin(k)) for k in range(32)]
    table = {k: float(k) for k in range(64)}
    samples = np.linspace(0.0, 1.0, 16)
    total = 0.0
    for step in range(steps):
        for b in bodies:
            d = math.hypot(b.x, b.y) + 1e-3
            b.vx += -b.x / d * 0.01 + table[step % 64] * 1e-4
            b.vy += -b.y / d * 0.01
            b.x, b.y = b.x + b.vx * 0.01, b.y + b.vy * 0.01
            total += min(d, 2.0)
        total += float(np.interp(0.3, samples, samples * step))
    return total


def calibrate(units: int = 25) -> float:
    """The fastest of ``units`` runs of :func:`calibration_work` (µs), after one untimed,
    with the garbage collector held: a process that holds many objects (numba's, a
    planner's) would otherwise time its collections, not the host."""
    clock = time.perf_counter
    best = math.inf
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        calibration_work()
        for _ in range(units):
            start = clock()
            calibration_work()
            best = min(best, clock() - start)
    finally:
        if was_enabled:
            gc.enable()
    return best * 1e6


def host_factor(calibration_us: float, reference_us: float = REFERENCE_US) -> float:
    """How many times slower than the reference host this host was (> 1: slower)."""
    return calibration_us / reference_us
