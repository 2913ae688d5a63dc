"""What the verbs share: the one-line failure, the output checks, the recorders, the
progress bar."""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

import typer

from cocarry.errors import CocarryError
from cocarry.files import claim_file, claim_folder, claim_new_folder, staged
from cocarry.humans.profiles import PROFILES

PROFILE_NAMES = ", ".join(PROFILES)
HUMAN_HELP = f"A built-in simulated person: {PROFILE_NAMES}."


def fail(message: str, code: int) -> None:
    """Print ``cocarry: message`` on stderr and exit with ``code``."""
    typer.echo(f"cocarry: {message}", err=True)
    raise typer.Exit(code)


def jobs_option():
    """The ``--jobs`` option of the verbs that run many episodes (0: one per core)."""
    return typer.Option(
        0,
        "--jobs",
        help="Processes to run episodes on (0: one per core).",
        show_default="0: one per core",
    )


def traces_option():
    """The ``--traces`` option of the verbs that run many episodes."""
    return typer.Option(
        "npz",
        "--traces",
        help="Each episode's trace: npz (trace.npz, numpy's archive, five times quicker to "
        "write), csv (trace.csv, for a spreadsheet) or both; `cocarry export` reads either.",
    )


def check_numbers(seed: int | None = None, jobs: int | None = None) -> None:
    """Refuse (exit 2, one line) a negative ``--seed`` or ``--jobs``."""
    if seed is not None and seed < 0:
        fail(f"--seed must be 0 or more, got {seed}", 2)
    if jobs is not None and jobs < 0:
        fail(f"--jobs must be 0 (one per core) or more, got {jobs}", 2)


def claim_outputs(
    episode: Path | None = None,
    record: Path | None = None,
    files: tuple[Path | None, ...] = (),
) -> None:
    """Refuse (exit 2) before any work an output that would replace what cocarry did not
    write: an episode folder's files, a bag, single files."""
    from cocarry.experiments.reports.outputs import EPISODE_FILES

    try:
        if episode is not None:
            claim_folder(episode, EPISODE_FILES)
        if record is not None:
            claim_file(record) if record.suffix == ".mcap" else claim_new_folder(record)
        for path in files:
            if path is not None:
                claim_file(path)
    except CocarryError as err:
        fail(str(err), 2)


@contextlib.contextmanager
def holding(folder: Path, command: str):
    """``folder`` marked in use by ``command`` while the block runs
    (:func:`cocarry.files.hold`); one already in use is refused (exit 2, one line)."""
    from cocarry.files import hold

    with contextlib.ExitStack() as stack:
        try:
            stack.enter_context(hold(folder, command))
        except CocarryError as err:
            fail(str(err), 2)
        yield


@contextlib.contextmanager
def recorders(record: Path | None, foxglove: Path | None, live: bool, host: str, port: int):
    """What listens to an episode: a bag, a Foxglove MCAP, a live Foxglove server."""
    with contextlib.ExitStack() as stack:
        parts = []
        if record is not None:
            from cocarry.io.record import BagRecorder

            parts.append(stack.enter_context(BagRecorder(record)))
        if foxglove is not None or live:
            from cocarry.io.foxglove_scene import FoxgloveScene, _foxglove

            fg, _, _ = _foxglove()
            context = fg.Context()
            if foxglove is not None:
                tmp = stack.enter_context(staged(foxglove, suffix=".mcap"))
                writer = fg.open_mcap(str(tmp), allow_overwrite=True, context=context)
                stack.callback(writer.close)
            if live:
                try:
                    server = fg.start_server(host=host, port=port, context=context)
                except Exception as err:
                    raise CocarryError(f"cannot serve on {host}:{port}: {err}") from None
                stack.callback(server.stop)
                typer.echo(f"live: ws://{host}:{server.port} (open it in Foxglove)", err=True)
            parts.append(FoxgloveScene(context, realtime=live))
        if not parts:
            yield None
        else:
            from cocarry.io.foxglove_scene import Recorders

            yield Recorders(*parts)


def progress_bar():
    """A progress bar on a terminal (with the time left); piped (``| tee``), a line every
    10 s instead, so a log shows that the work goes on."""
    if not sys.stderr.isatty():
        return LineProgress()
    # the times before the last episode's line, which takes what width is left and is
    # cut short with "…": a long layout name never pushes the time left off the line
    import shutil

    from rich.progress import (
        BarColumn,
        MofNCompleteColumn,
        Progress,
        TextColumn,
        TimeElapsedColumn,
        TimeRemainingColumn,
    )
    from rich.table import Column

    room = max(10, shutil.get_terminal_size().columns - 62)
    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(bar_width=12),
        MofNCompleteColumn(),
        TimeElapsedColumn(),
        TextColumn("left"),
        TimeRemainingColumn(),
        TextColumn(
            "{task.fields[last]}",
            table_column=Column(no_wrap=True, overflow="ellipsis", max_width=room),
        ),
    )


class LineProgress:
    """Progress as lines on stderr, at most one every ``every_s`` seconds, and the last."""

    def __init__(self, every_s: float = 10.0):
        import time

        self.clock = time.monotonic
        self.every_s = every_s
        self.tasks: dict[int, dict] = {}

    def __enter__(self) -> LineProgress:
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    def add_task(self, description: str, total=None, **fields) -> int:
        now = self.clock()
        task = {"description": description, "total": total, "completed": 0, "fields": fields}
        task.update(start=now, said=now, done=False)
        self.tasks[len(self.tasks)] = task
        return len(self.tasks) - 1

    def update(self, task_id: int, completed=None, total=None, **fields) -> None:
        task = self.tasks[task_id]
        if completed is not None:
            task["completed"] = completed
        if total is not None:
            task["total"] = total
        task["fields"].update(fields)
        now = self.clock()
        finished = task["total"] is not None and task["completed"] >= task["total"]
        if (now - task["said"] >= self.every_s or finished) and not task["done"]:
            task["said"], task["done"] = now, finished
            typer.echo(self._line(task, now), err=True)

    def _line(self, task: dict, now: float) -> str:
        done, total = task["completed"], task["total"]
        elapsed = now - task["start"]
        text = f"{task['description']}: {done:g}/{total:g}" if total else task["description"]
        text += f", {elapsed:.0f} s"
        if total and 0 < done < total:
            text += f", about {elapsed * (total - done) / done:.0f} s left"
        last = task["fields"].get("last")
        return f"{text}; {last}" if last else text

    def stop(self) -> None:
        pass
