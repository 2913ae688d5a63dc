"""Episode workers that start once and run many episodes.

A worker is a ``python -m cocarry.experiments.batches.worker`` process
(:mod:`cocarry.experiments.batches.worker`). It imports cocarry and loads
the compiled kernels once, then reads one job per line on its standard input (an
:class:`EpisodeSpec` and where to write, or one of the run's figures, as JSON) and
answers each with one line on its standard output: the episode's metrics, or the error
that stopped it. The command's own process runs episodes too, between reading the
answers, so ``--jobs 2`` starts one worker, not two. While there is enough work left, a
worker holds its next episode in its pipe as it runs one, so it never waits for this
process to finish an episode of its own.

Plain pipes and processes, no ``multiprocessing``: nothing is left running when the pool
closes. Closing a worker's input ends it; :meth:`WorkerPool.close` waits for every worker
and kills the ones that do not end (on Ctrl-C, say).
"""

from __future__ import annotations

import contextlib
import json
import os
import queue
import selectors
import subprocess
import sys
import threading
from collections import deque
from collections.abc import Callable, Sequence
from typing import TYPE_CHECKING, Any

from cocarry.errors import CocarryError

if TYPE_CHECKING:
    from cocarry.experiments.batches.specs import EpisodeFiles


class WorkerFailed(CocarryError):
    """A worker could not run an episode: bad input in the episode."""


class WorkerCrashed(RuntimeError):
    """A worker died, or hit an internal error (the command exits 1)."""


def job_line(spec, out: str, files: EpisodeFiles, record: str | None, run: str) -> bytes:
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
        "pictures": files.pictures,
        "traces": files.traces,
        "record": record,
        "run": run,
    }
    return (json.dumps(job) + "\n").encode("utf-8")


def figure_line(name: str, episodes: Sequence[dict], folders: Sequence[str], path: str) -> bytes:
    """One of the run's figures for a worker to draw (:data:`run_figures.FIGURES`)."""
    job = {"kind": "figure", "name": name, "episodes": list(episodes), "folders": list(folders)}
    return (json.dumps({**job, "path": path}) + "\n").encode("utf-8")


class WorkerPool:
    """``workers`` worker processes, started at once, warm for every job after."""

    def __init__(self, workers: int):
        self.procs: list[subprocess.Popen] = []
        self.owed: dict[subprocess.Popen, deque[int]] = {}  # the answers each one owes
        self.inbox: dict[subprocess.Popen, _Inbox] = {}
        self.outbox: dict[subprocess.Popen, _Outbox] = {}
        self.selector = selectors.DefaultSelector()
        for _ in range(workers):
            proc = subprocess.Popen(
                [sys.executable, "-m", "cocarry.experiments.batches.worker"],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                bufsize=0,  # answers are read as they come (see _Inbox), nothing held back
                env=os.environ.copy(),  # with the run (cocarry.files.begin_run)
            )
            self.procs.append(proc)
            self.owed[proc] = deque()
            self.inbox[proc] = _Inbox(proc)
            self.outbox[proc] = _Outbox(proc)
            self.selector.register(proc.stdout, selectors.EVENT_READ, proc)

    def __enter__(self) -> WorkerPool:
        return self

    def __exit__(self, *exc) -> None:
        self.close(kill=exc[0] is not None)

    def close(self, kill: bool = False) -> None:
        """End every worker: close its input and wait (kill it at once with ``kill``, or
        when it has not ended within 10 s)."""
        for proc in self.procs:
            self.outbox[proc].close()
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
        """Give the job ``line`` to the worker that owes the fewest answers, without
        waiting for it to take the line (a figure's job is larger than a pipe holds, and
        the worker may still be busy)."""
        proc = min(self.procs, key=lambda p: len(self.owed[p]))
        self.outbox[proc].put(line)
        self.owed[proc].append(tag)

    def draw(self, name: str, episodes: Sequence[dict], folders: Sequence[str], path: str) -> None:
        """Have a worker draw one of the run's figures (:func:`figure_line`); the
        ``elsewhere`` of :func:`cocarry.experiments.reports.outputs.write_summary`."""
        self.send(figure_line(name, episodes, folders, path))

    def settle(self) -> None:
        """Wait for every answer owed (the figures sent away, say)."""
        for proc in self.procs:
            self.outbox[proc].flush()
            while self.owed[proc]:
                self.owed[proc].popleft()
                _answer(self.inbox[proc].wait())

    def run(
        self,
        jobs: Sequence[tuple[int, bytes]],
        here: Callable[[int], dict[str, Any]],
        keep: Callable[[int, dict[str, Any]], None],
    ) -> None:
        """Run ``jobs`` ((index, job line)) on the workers and, between their answers,
        ``here(index)`` in this process; hand every result to ``keep(index, metrics)``."""
        for proc in self.procs:
            self.outbox[proc].flush()  # the jobs below are written here, after those
        todo = deque(jobs)
        while todo or any(self.owed.values()):
            for proc in self.procs:
                while todo and len(self.owed[proc]) < self._ahead(len(todo)):
                    index, line = todo.popleft()
                    _send(proc, line)
                    self.owed[proc].append(index)
            timeout = None
            if todo:  # this process takes the next episode itself
                index, _ = todo.popleft()
                keep(index, here(index))
                timeout = 0.0
            for key, _ in self.selector.select(timeout):
                proc = key.data
                for line in self.inbox[proc].read():
                    keep(self.owed[proc].popleft(), _answer(line))

    def _ahead(self, left: int) -> int:
        """How many episodes a worker is given at once: one to run and, while there are
        more than enough for everyone, one waiting, so it never waits for this process to
        finish its own episode before it gets the next."""
        return 2 if left > len(self.procs) + 1 else 1


def _send(proc: subprocess.Popen, line: bytes) -> None:
    try:
        proc.stdin.write(line)
        proc.stdin.flush()
    except (BrokenPipeError, OSError):
        raise WorkerCrashed(f"an episode worker ended early (exit code {proc.poll()})") from None


class _Outbox:
    """Lines for a worker, written in order by a thread of its own (started on the first),
    so that giving a job never waits for the worker to read it."""

    def __init__(self, proc: subprocess.Popen):
        self.proc = proc
        self.lines: queue.Queue[bytes | None] = queue.Queue()
        self.thread: threading.Thread | None = None
        self.error: WorkerCrashed | None = None

    def put(self, line: bytes) -> None:
        if self.thread is None:
            self.thread = threading.Thread(target=self._write, daemon=True)
            self.thread.start()
        self.lines.put(line)

    def _write(self) -> None:
        while True:
            line = self.lines.get()
            try:
                if line is None:
                    return
                if self.error is None:
                    _send(self.proc, line)
            except WorkerCrashed as err:
                self.error = err
            finally:
                self.lines.task_done()

    def flush(self) -> None:
        """Wait until every line is written; raise if the worker could not take one."""
        self.lines.join()
        if self.error is not None:
            raise self.error

    def close(self) -> None:
        if self.thread is not None:
            self.lines.put(None)


class _Inbox:
    """A worker's answers, read from its pipe as they come: one read may bring several
    lines, or part of one (a line-buffered reader would keep the rest where the selector
    does not see it)."""

    def __init__(self, proc: subprocess.Popen):
        self.proc = proc
        self.partial = b""
        self.lines: deque[bytes] = deque()

    def read(self) -> list[bytes]:
        """Read what the pipe holds now (it is ready): the whole lines not yet taken."""
        data = os.read(self.proc.stdout.fileno(), 1 << 16)
        if not data:
            code = self.proc.wait()
            raise WorkerCrashed(f"an episode worker ended early (exit code {code})")
        *whole, self.partial = (self.partial + data).split(b"\n")
        taken = [*self.lines, *whole]  # any that wait() read ahead come first
        self.lines.clear()
        return taken

    def wait(self) -> bytes:
        """The next answer, waiting for it."""
        while not self.lines:
            self.lines.extend(self.read())
        return self.lines.popleft()


def _answer(line: bytes) -> dict[str, Any]:
    answer = json.loads(line)
    if "error" in answer:
        raise (WorkerCrashed if answer.get("internal") else WorkerFailed)(answer["error"])
    return answer["metrics"]
