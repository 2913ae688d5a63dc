"""Writing an episode's results: each file is written whole or not at all."""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path
from typing import TYPE_CHECKING

from cocarry import __version__
from cocarry.files import write_group

if TYPE_CHECKING:
    from cocarry.experiments.episode import EpisodeResult
    from cocarry.scenarios.loader import LoadedScenario


def episode_folder(scenario: str, human: str, seed: int) -> str:
    """Where an episode of the protocol goes under the output folder: plain names only,
    so a scenario given as a path (``../lab/run.yaml``) cannot lead outside it."""
    return f"episodes/{_safe_name(scenario)}/{_safe_name(human)}/seed{seed}"


def _safe_name(text: str) -> str:
    stem = Path(text).stem if text.endswith((".yaml", ".yml")) else Path(text).name
    return folder_name(stem)


def folder_name(text: str) -> str:
    """``text`` as one plain folder name: letters, digits, ``-``, ``_`` and ``.``, the
    rest (spaces, slashes) as ``_``; never empty, never ``..``."""
    cleaned = "".join(c if c.isalnum() or c in "-_." else "_" for c in text).strip(".")
    return cleaned or "scenario"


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
    "scenario.yaml",
    "trajectory.png",
    "episode.gif",
    "run.json",
)


def write_episode(
    result: EpisodeResult,
    loaded: LoadedScenario,
    out: Path,
    gif: bool = False,
    figure: bool = True,
    extra_run: dict | None = None,
) -> list[Path]:
    """Write ``episode.json``, ``trace.csv``, ``trajectory.png`` (unless not ``figure``),
    the scenario as run and, with ``gif``, ``episode.gif`` into ``out``; return the paths.

    ``run.json``, which says what reproduces the episode, is written last, so a folder
    with a ``run.json`` holds a finished episode; the folder is all old or all new
    (:func:`cocarry.files.write_group`), and nothing in it that cocarry did not write is
    replaced.
    """
    from cocarry.experiments.picture import trajectory_picture

    contents: dict = {
        "episode.json": episode_json(result),
        "trace.csv": trace_csv(result),
        "scenario.yaml": loaded.text.encode("utf-8"),
    }
    if figure:
        contents["trajectory.png"] = lambda path: trajectory_picture(result, loaded, path)
    if gif:
        from cocarry.experiments.figures import animation_gif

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
