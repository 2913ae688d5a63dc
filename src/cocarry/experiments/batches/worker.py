"""The worker's side of :mod:`cocarry.experiments.batches.pool`: ``python -m
cocarry.experiments.batches.worker`` imports cocarry once, then runs each job it reads (one JSON
line: an episode, or one of the run's figures) and answers each with one JSON line:
``{"metrics": …}``, or ``{"error": …}`` (with ``"internal": true`` for a bug, not bad
input)."""

from __future__ import annotations

import json
import os
import sys
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

from cocarry.errors import CocarryError
from cocarry.experiments.batches.protocol import _without_events, run_spec
from cocarry.experiments.batches.specs import EpisodeSpec


def _frozen(value: Any) -> Any:
    """A JSON list back as the tuple it was (an override's value, hashable again)."""
    return tuple(_frozen(v) for v in value) if isinstance(value, list) else value


def _episode(job: dict[str, Any]) -> dict[str, Any]:
    spec = EpisodeSpec(
        job["scenario"],
        job["human"],
        job["seed"],
        tuple((path, _frozen(value)) for path, value in job["overrides"]),
        job["label"],
        job["infer"],
    )
    metrics = run_spec(spec, job["out"], job["pictures"], job["record"], job["run"], job["traces"])
    return _without_events(metrics)


def _figure(job: dict[str, Any]) -> dict[str, Any]:
    from cocarry.experiments.reports.run_figures import FIGURES, traces_of

    episodes = job["episodes"]
    traces = traces_of(episodes, [Path(f) for f in job["folders"]])
    FIGURES[job["name"]](episodes, traces, Path(job["path"]))
    return {}


JOBS: dict[str, Callable[[dict[str, Any]], dict[str, Any]]] = {
    "episode": _episode,
    "figure": _figure,
}


def _answer(job: dict[str, Any]) -> dict[str, Any]:
    """What the parent is told of ``job``: its metrics, or the error that stopped it."""
    try:
        return {"metrics": JOBS[job["kind"]](job)}
    except CocarryError as err:
        return {"error": str(err)}
    except Exception as err:  # an internal error: say what it was, in the parent
        return {"error": f"{type(err).__name__}: {err}", "internal": True}


def serve(requests: IO[str], answers: IO[str]) -> None:
    """A worker's loop: run each job read from ``requests``, answer on ``answers``."""
    for line in requests:
        job = json.loads(line)
        answers.write(json.dumps(_answer(job)) + "\n")
        answers.flush()


def main() -> None:
    from cocarry import jit

    jit.skip_blas_probe()
    answers = os.fdopen(os.dup(sys.stdout.fileno()), "w", encoding="utf-8")
    sys.stdout = sys.stderr  # a stray print must not get into the answers
    try:
        serve(sys.stdin, answers)
    except KeyboardInterrupt:  # Ctrl-C reaches the whole process group: the parent stops us
        pass
    finally:
        import gc

        gc.freeze()  # a quick exit (see cocarry.cli.main)


if __name__ == "__main__":
    main()
