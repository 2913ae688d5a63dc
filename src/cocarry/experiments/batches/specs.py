"""What a batch runs: :class:`EpisodeSpec`, the volunteers, and the paper's protocol."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

from cocarry.errors import CocarryError
from cocarry.experiments.episode.folders import episode_folder
from cocarry.scenarios.loader import BUILTIN

VOLUNTEERS = ("volunteer1", "volunteer2", "volunteer3")
DEFAULT_SEEDS = 3
# which episodes of a batch get their trajectory.png: every one, the failed ones, none
PICTURES = ("all", "failed", "none")


class EpisodeFiles(NamedTuple):
    """What each episode of a batch writes beside its ``episode.json``: whether it gets a
    ``trajectory.png`` of its own (:data:`PICTURES`) and which trace files
    (:data:`cocarry.experiments.reports.outputs.TRACES`)."""

    pictures: str
    traces: str


Progress = Callable[[int, int, dict[str, Any] | None], None]  # (done, total, finished episode)


class ProtocolError(CocarryError, ValueError):
    """Bad arguments to a protocol run (seeds, jobs, a cluster that cannot be reached)."""


@dataclass(frozen=True)
class EpisodeSpec:
    """One episode to run: a scenario (id or YAML text), a person, a seed, overrides."""

    scenario: str
    human: str
    seed: int
    overrides: tuple[tuple[str, Any], ...] = ()  # (dotted parameter path, value)
    label: str = ""  # where the episode goes under the output folder
    infer: bool = False  # inference of unpressed intentions on

    @property
    def folder(self) -> str:
        """Where the episode goes under the output folder: plain names only, so a scenario
        given as a path (``../lab/run.yaml``) cannot lead outside it."""
        return self.label or episode_folder(self.scenario, self.human, self.seed)


def paper_specs(seeds: int) -> list[EpisodeSpec]:
    """The default protocol: ``paper1`` … ``paper5`` × ``volunteer1..3`` × ``seeds``."""
    if seeds < 1:
        raise ProtocolError(f"--seeds must be at least 1, got {seeds}")
    return [EpisodeSpec(s, h, k) for s in BUILTIN for h in VOLUNTEERS for k in range(seeds)]
