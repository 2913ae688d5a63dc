"""Writing an episode's results: each file is written whole or not at all."""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

from cocarry import __version__
from cocarry.experiments.reports.summary import aggregate, metrics_csv, paper_checks
from cocarry.files import write_atomic, write_group

if TYPE_CHECKING:
    from cocarry.experiments.episode.result import EpisodeResult
    from cocarry.scenarios.loader import LoadedScenario


def trace_csv(result: EpisodeResult) -> bytes:
    buffer = io.StringIO()
    trace = result.trace
    if trace:
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(trace.columns)
        writer.writerows(trace.values())
    return buffer.getvalue().encode("utf-8")


def episode_json(result: EpisodeResult) -> bytes:
    data = dict(result.metrics)
    data["events"] = result.events
    data["contacts"] = result.contacts
    return (json.dumps(data, indent=2, sort_keys=False) + "\n").encode("utf-8")


EPISODE_FILES = (
    "episode.json",
    "trace.csv",
    "trace.npz",
    "scenario.yaml",
    "trajectory.png",
    "episode.gif",
    "run.json",
)


TRACES = ("csv", "npz", "both")
"""Which trace files an episode folder gets: ``trace.csv`` (text, for a spreadsheet; what
``simulate`` writes), ``trace.npz`` (numpy's archive, five times quicker to write: the
batch runs' default) or both."""


def write_episode(
    result: EpisodeResult,
    loaded: LoadedScenario,
    out: Path,
    gif: bool = False,
    figure: bool = True,
    extra_run: dict | None = None,
    traces: str = "csv",
) -> list[Path]:
    """Write ``episode.json``, the trace (``traces``: ``trace.csv``, ``trace.npz`` or
    ``both``, see :data:`TRACES`), ``trajectory.png`` (unless not ``figure``), the
    scenario as run and, with ``gif``, ``episode.gif`` into ``out``; return the paths.

    ``run.json``, which says what reproduces the episode, is written last, so a folder
    with a ``run.json`` holds a finished episode; the folder is all old or all new
    (:func:`cocarry.files.write_group`), and nothing in it that cocarry did not write is
    replaced.
    """
    from cocarry.experiments.episode.trace import npz_bytes
    from cocarry.experiments.reports.picture import trajectory_picture

    if traces not in TRACES:
        raise ValueError(f"traces must be one of {', '.join(TRACES)}, got {traces!r}")
    contents: dict = {"episode.json": episode_json(result)}
    if traces in ("csv", "both"):
        contents["trace.csv"] = trace_csv(result)
    if traces in ("npz", "both"):
        contents["trace.npz"] = npz_bytes(result.trace)
    contents["scenario.yaml"] = loaded.text.encode("utf-8")
    if figure:
        contents["trajectory.png"] = lambda path: trajectory_picture(result, loaded, path)
    if gif:
        from cocarry.experiments.reports.figures import animation_gif

        contents["episode.gif"] = lambda path: animation_gif(result, loaded, path)
    run = {
        "cocarry_version": __version__,
        "scenario": result.scenario,
        "human": result.human,
        "seed": result.seed,
        **(extra_run or {}),
        "resolved_scenario": loaded.resolved(),
    }
    contents["run.json"] = (json.dumps(run, indent=2, default=str) + "\n").encode("utf-8")
    stale = [n for n in EPISODE_FILES if n not in contents]
    return write_group(out, contents, last="run.json", stale=stale)


SUMMARY_FILES = (
    "summary.json",
    "metrics.csv",
    "report.md",
    "report.html",
    "roles_map3_vs_map4.png",
    "force_map3_vs_map4.png",
    "trajectories.png",
    "role_timelines.png",
    "inference_map3.png",
)


class Elsewhere(Protocol):
    """Who may draw some of the run's figures while the rest are drawn here (the run's
    warm workers: :class:`cocarry.experiments.batches.pool.WorkerPool`)."""

    def draw(self, name: str, episodes: Sequence[dict], folders: Sequence[str], path: str) -> None:
        """Start drawing figure ``name`` of ``episodes`` (their ``folders``) to ``path``."""

    def settle(self) -> None:
        """Wait until every figure started is drawn."""


def write_summary(
    out: Path,
    episodes: Sequence[dict[str, Any]],
    folders: Sequence[Path],
    protocol: dict[str, Any],
    inference: dict[str, Any] | None = None,
    elsewhere: Elsewhere | None = None,
) -> dict[str, Any]:
    """Write ``summary.json``, ``metrics.csv``, the figures and the report into ``out``;
    ``inference`` (from ``cocarry run --infer``) adds its section and figure. With
    ``elsewhere`` (the run's warm workers), they draw the two slowest figures meanwhile."""
    from cocarry.experiments.reports.report import write_report
    from cocarry.experiments.reports.run_figures import FIGURES, traces_of

    summary = {
        "cocarry_version": __version__,
        "protocol": protocol,
        "episodes": list(episodes),
        "by_scenario": aggregate(episodes, ("scenario",)),
        "by_volunteer": aggregate(episodes, ("human",)),
        "by_scenario_and_volunteer": aggregate(episodes, ("scenario", "human")),
        "paper_checks": paper_checks(episodes),
    }
    if inference is not None:
        summary["inference"] = inference
    names = list(FIGURES)
    away = ["trajectories.png", "role_timelines.png"] if elsewhere is not None else []
    for name in away:
        elsewhere.draw(name, episodes, [str(f) for f in folders], str(out / name))
    write_atomic(out / "summary.json", (json.dumps(summary, indent=2) + "\n").encode("utf-8"))
    write_atomic(out / "metrics.csv", metrics_csv(episodes))
    traces = traces_of(episodes, folders)
    for name in names:
        if name not in away:
            FIGURES[name](episodes, traces, out / name)
    if inference is not None:
        from cocarry.experiments.reports.figures import inference_figure

        names.append("inference_map3.png")
        inference_figure(inference, out / "inference_map3.png")
    if elsewhere is not None:
        elsewhere.settle()
    write_report(out, summary, names)
    return summary
