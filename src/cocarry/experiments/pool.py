"""Episode workers that start once and run many episodes.

A worker is a ``python -m cocarry.experiments.worker`` process
(:mod:`cocarry.experiments.worker`). It imports cocarry and loads
the compiled kernels once, then reads one job per line on its standard input (an
:class:`EpisodeSpec` and where to write, or one of the run's figures, as JSON) and
answers each with one line on its standard output: the episode's metrics, or the error
that stopped it. The command's own
process runs episodes too, between reading the answers, so ``--jobs 2`` starts one worker,
not two.

Plain pipes and processes, no ``multiprocessing``: nothing is left running when the pool
closes. Closing a worker's input ends it; :meth:`WorkerPool.close` waits for every worker
and kills the ones that do not end (on Ctrl-C, say).
"""

from __future__ import annotations

import contextlib
import json
import os
import selectors
import subprocess
import sys
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

from cocarry.errors import CocarryError


class WorkerFailed(CocarryError):
    """A worker could not run an episode: bad input in the episode."""


class WorkerCrashed(RuntimeError):
    """A worker died, or hit an internal error (the command exits 1)."""


def job_line(spec, out: str, pictures: str, record: str | None, run: str) -> bytes:
    """One episode for a worker, as a JSON line."""
    job = {
        "kind": "episode",
        "scenario": spec.scenario,
        "human": spec.human,
        "seed": spec.seed,
        "overrides": [list(pair) for pair in spec.overrides],
        "label": spec.label,
        "infer": spec.infer,
        "out": out,
        "pictures": pictures,
        "record": record,
        "run": run,
    }
    return (json.dumps(job) + "\n").encode("utf-8")


def figure_line(name: str, episodes: Sequence[dict], folders: Sequence[str], path: str) -> bytes:
    """One of the run's figures for a worker to draw (:data:`run_figures.FIGURES`)."""
    job = {"kind": "figure", "name": name, "episodes": list(episodes), "folders": list(folders)}
    return (json.dumps({**job, "path": path}) + "\n").encode("utf-8")


PREPARE = b'{"kind": "prepare"}\n'  # import what the run's figures need; no answer


class WorkerPool:
    """``workers`` worker processes, started at once, warm for every job after."""

    def __init__(self, workers: int):
        self.procs: list[subprocess.Popen] = []
        self.owed: dict[subprocess.Popen, deque[int]] = {}  # the answers each one owes
        self.selector = selectors.DefaultSelector()
        for _ in range(workers):
            proc = subprocess.Popen(
                [sys.executable, "-m", "cocarry.experiments.worker"],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                env=os.environ.copy(),  # with the run (cocarry.files.begin_run)
            )
            self.procs.append(proc)
            self.owed[proc] = deque()
            self.selector.register(proc.stdout, selectors.EVENT_READ, proc)

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close(kill=exc[0] is not None)

    def close(self, kill: bool = False) -> None:
        """End every worker: close its input and wait (kill it at once with ``kill``, or
        when it has not ended within 10 s)."""
        for proc in self.procs:
            if kill:
                proc.kill()
            elif proc.stdin and not proc.stdin.closed:
                with contextlib.suppress(OSError):
                    proc.stdin.close()
        for proc in self.procs:
            try:
                proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            if proc.stdout:
                proc.stdout.close()
        self.selector.close()
        self.procs = []

    def send(self, line: bytes, tag: int = -1) -> None:
        """Give the job ``line`` to the worker that owes the fewest answers."""
        proc = min(self.procs, key=lambda p: len(self.owed[p]))
        _send(proc, line)
        self.owed[proc].append(tag)

    def settle(self) -> None:
        """Wait for every answer owed (the figures sent away, say)."""
        for proc in self.procs:
            while self.owed[proc]:
                self.owed[proc].popleft()
                _answer(proc)

    def run(
        self,
        jobs: Sequence[tuple[int, bytes]],
        here: Callable[[int], dict[str, Any]],
        keep: Callable[[int, dict[str, Any]], None],
        drained: Callable[[], None] | None = None,
    ) -> None:
        """Run ``jobs`` ((index, job line)) on the workers and, between their answers,
        ``here(index)`` in this process; hand every result to ``keep(index, metrics)``.
        A worker left without work imports the run's figures (:data:`PREPARE`) meanwhile,
        and this process calls ``drained()`` once when it has none left to take."""
        queue = deque(jobs)
        prepared: set[subprocess.Popen | None] = set()  # None: this process
        while queue or any(self.owed.values()):
            for proc in self.procs:
                if queue and not self.owed[proc]:
                    index, line = queue.popleft()
                    _send(proc, line)
                    self.owed[proc].append(index)
                elif not queue and not self.owed[proc] and proc not in prepared:
                    _send(proc, PREPARE)
                    prepared.add(proc)
            timeout = None
            if queue:  # this process takes the next episode itself
                index, _ = queue.popleft()
                keep(index, here(index))
                timeout = 0.0
            elif None not in prepared and drained is not None:  # and, out of work, too
                drained()
                prepared.add(None)
            for key, _ in self.selector.select(timeout):
                proc = key.data
                if self.owed[proc]:
                    index = self.owed[proc].popleft()
                    keep(index, _answer(proc))


def _send(proc: subprocess.Popen, line: bytes) -> None:
    try:
        proc.stdin.write(line)
        proc.stdin.flush()
    except (BrokenPipeError, OSError):
        raise WorkerCrashed(f"an episode worker ended early (exit code {proc.poll()})") from None


def _answer(proc: subprocess.Popen) -> dict[str, Any]:
    line = proc.stdout.readline()
    if not line:
        code = proc.wait()
        raise WorkerCrashed(f"an episode worker ended early (exit code {code})")
    answer = json.loads(line)
    if "error" in answer:
        raise (WorkerCrashed if answer.get("internal") else WorkerFailed)(answer["error"])
    return answer["metrics"]
