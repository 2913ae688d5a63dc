"""Writing an episode's results: each file is written whole or not at all."""

from __future__ import annotations

import csv
import io
import json
import os
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING

from cocarry import __version__

if TYPE_CHECKING:
    from cocarry.experiments.episode import EpisodeResult
    from cocarry.scenarios.loader import LoadedScenario


def _umask_mode() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def write_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file, so a crash leaves the old file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, _umask_mode())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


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
    with a ``run.json`` holds a finished episode.
    """
    from cocarry.experiments.figures import animation_gif, trajectory_figure

    out.mkdir(parents=True, exist_ok=True)
    written = []
    for name, data in (
        ("episode.json", episode_json(result)),
        ("trace.csv", trace_csv(result)),
        ("scenario.yaml", loaded.text.encode("utf-8")),
    ):
        write_atomic(out / name, data)
        written.append(out / name)
    drawings = [("trajectory.png", trajectory_figure)] if figure else []
    if gif:
        drawings.append(("episode.gif", animation_gif))
    for name, draw in drawings:
        fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{name}.", suffix=Path(name).suffix)
        os.close(fd)
        try:
            draw(result, loaded, Path(tmp))
            os.chmod(tmp, _umask_mode())
            os.replace(tmp, out / name)
        finally:
            Path(tmp).unlink(missing_ok=True)
        written.append(out / name)
    run = {
        "cocarry_version": __version__,
        "scenario": result.scenario,
        "human": result.human,
        "seed": result.seed,
        **(extra_run or {}),
        "resolved_scenario": loaded.resolved(),
    }
    write_atomic(out / "run.json", (json.dumps(run, indent=2, default=str) + "\n").encode("utf-8"))
    written.append(out / "run.json")
    return written
