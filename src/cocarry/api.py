"""cocarry from Python: an episode or the paper's protocol, with results as objects.

>>> import cocarry
>>> result = cocarry.simulate("paper3", human="volunteer2", seed=1, set={"awareness.w_h": 2})
>>> result.metrics["success"], result.metrics["roles"]["adversarial"]
>>> t, force = result.column("t"), result.column("human_force_N")   # numpy arrays, per tick
>>> cocarry.write(result, "my-episode")    # episode.json, trace.csv, trajectory.png, …

What the command line does with the same arguments, to the same numbers
(docs/api.md lists the fields).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from cocarry.experiments.episode.result import EpisodeResult


def simulate(
    scenario: str | Path = "paper1",
    human: str = "volunteer1",
    seed: int = 0,
    *,
    set: Mapping[str, Any] | None = None,
    infer: bool = False,
) -> EpisodeResult:
    """One episode of ``scenario`` (a built-in id or a YAML file) with the simulated
    person ``human``; ``set`` changes parameters by path (``{"awareness.w_h": 2}``, see
    ``cocarry params``). Same seed, same result. Bad input raises a
    :class:`cocarry.errors.CocarryError` naming what is wrong."""
    from cocarry.errors import CocarryError
    from cocarry.experiments.episode.loop import run_episode
    from cocarry.humans.profiles import get_profile
    from cocarry.scenarios.loader import load_scenario, with_inference, with_overrides

    if not (isinstance(seed, int) and seed >= 0):
        raise CocarryError(f"seed must be an int, 0 or more, got {seed!r}")
    loaded = load_scenario(scenario)
    if set:
        loaded = with_overrides(loaded, list(set.items()))
    if infer:
        loaded = with_inference(loaded)
    return run_episode(loaded, get_profile(human), seed)


def write(result: EpisodeResult, out: str | Path, gif: bool = False) -> list[Path]:
    """Write ``result`` (from :func:`simulate`) as ``cocarry simulate`` does into the
    folder ``out``; never over anything this run did not write. Returns the paths."""
    from cocarry.errors import CocarryError
    from cocarry.experiments.reports.outputs import write_episode

    if result.loaded is None:
        raise CocarryError("write() takes an episode from cocarry.simulate()")
    return write_episode(result, result.loaded, Path(out), gif=gif)


def run(out: str | Path, seeds: int = 3, jobs: int = 1, infer: bool = False) -> dict[str, Any]:
    """The paper's protocol (``cocarry run``) into ``out``; returns ``summary.json``'s
    content: every episode's metrics, the aggregates and the paper's checks."""
    from cocarry.experiments.batches.protocol import run_protocol

    return run_protocol(Path(out), seeds=seeds, jobs=jobs, infer=infer)
