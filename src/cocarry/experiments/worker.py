"""The worker's side of :mod:`cocarry.experiments.pool`: ``python -m
cocarry.experiments.worker`` imports cocarry once, then runs each job it reads (one JSON
line: an episode, or one of the run's figures) and answers each with one JSON line."""

from __future__ import annotations

import json
import os
import sys
from typing import IO, Any

from cocarry.errors import CocarryError


def _frozen(value: Any) -> Any:
    """A JSON list back as the tuple it was (an override's value, hashable again)."""
    return tuple(_frozen(v) for v in value) if isinstance(value, list) else value


def _serve(requests: IO[str], answers: IO[str]) -> None:
    """A worker's loop: run each job read from ``requests``, answer on ``answers``."""
    from cocarry.experiments.protocol import EpisodeSpec, _without_events, run_spec

    for line in requests:
        job = json.loads(line)
        if job["kind"] == "prepare":
            import cocarry.experiments.run_figures  # noqa: F401  (matplotlib: 0.8 s)

            continue
        if job["kind"] == "figure":
            answers.write(json.dumps(_draw(job)) + "\n")
            answers.flush()
            continue
        spec = EpisodeSpec(
            job["scenario"],
            job["human"],
            job["seed"],
            tuple((path, _frozen(value)) for path, value in job["overrides"]),
            job["label"],
            job["infer"],
        )
        try:
            metrics = run_spec(spec, job["out"], job["pictures"], job["record"], job["run"])
            answer = {"metrics": _without_events(metrics)}
        except CocarryError as err:
            answer = {"error": str(err)}
        except Exception as err:  # an internal error: say what it was, in the parent
            answer = {"error": f"{type(err).__name__}: {err}", "internal": True}
        answers.write(json.dumps(answer) + "\n")
        answers.flush()


def _draw(job: dict[str, Any]) -> dict[str, Any]:
    from pathlib import Path

    from cocarry.experiments.run_figures import FIGURES, traces_of

    try:
        episodes = job["episodes"]
        traces = traces_of(episodes, [Path(f) for f in job["folders"]])
        FIGURES[job["name"]](episodes, traces, Path(job["path"]))
        return {"metrics": {}}
    except CocarryError as err:
        return {"error": str(err)}
    except Exception as err:
        return {"error": f"{type(err).__name__}: {err}", "internal": True}


def main() -> None:
    from cocarry import jit

    jit.skip_blas_probe()
    answers = os.fdopen(os.dup(sys.stdout.fileno()), "w", encoding="utf-8")
    sys.stdout = sys.stderr  # a stray print must not get into the answers
    try:
        _serve(sys.stdin, answers)
    except KeyboardInterrupt:  # Ctrl-C reaches the whole process group: the parent stops us
        pass
    finally:
        import gc

        gc.freeze()  # a quick exit (see cocarry.cli.main)


if __name__ == "__main__":
    main()
