"""What one episode produced: :class:`EpisodeResult`."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

from cocarry.experiments.episode.trace import Trace
from cocarry.scenarios.loader import LoadedScenario


@dataclass
class EpisodeResult:
    """Everything one episode produced: metadata, per-tick trace, routes, events, metrics."""

    scenario: str
    human: str
    seed: int
    trace: Trace = field(default_factory=Trace)
    routes: list[dict[str, Any]] = field(default_factory=list)  # {t, reason, points}
    events: list[dict[str, Any]] = field(default_factory=list)  # {t, source, text}
    contacts: list[dict[str, Any]] = field(default_factory=list)
    end_reason: str = ""
    end_detail: str = ""  # where and why, for an episode given up ("stuck", "no route")
    time_stuck_s: float = 0.0  # standing still away from the goal (see experiments.progress)
    metrics: dict[str, Any] = field(default_factory=dict)
    loaded: LoadedScenario | None = field(default=None, repr=False, compare=False)  # as run

    def column(self, name: str) -> np.ndarray:
        return np.array(self.trace.column(name))
