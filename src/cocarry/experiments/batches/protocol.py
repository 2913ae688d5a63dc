"""The paper's protocol: every experiment for every volunteer and seed, in parallel.

Each episode is one :class:`EpisodeSpec`; it is run in a worker (a local process, or a
Dask worker), written to disk as soon as it finishes, and skipped by ``resume`` when its
results are already there with the same resolved inputs. The results do not depend on
how many workers ran them: every episode owns its seed.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import hashlib
import json
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

from cocarry import __version__, files, jit
from cocarry.experiments.batches.specs import (
    DEFAULT_SEEDS,
    PICTURES,
    VOLUNTEERS,
    EpisodeFiles,
    EpisodeSpec,
    Progress,
    ProtocolError,
    paper_specs,
)
from cocarry.files import RESUME_HINT, claim_file, claim_folder
from cocarry.scenarios.loader import BUILTIN

if TYPE_CHECKING:
    from cocarry.experiments.batches.pool import WorkerPool


@functools.cache
def _load(scenario: str, overrides: tuple[tuple[str, Any], ...], infer: bool = False):
    from cocarry.scenarios.loader import load_scenario, with_inference, with_overrides

    loaded = load_scenario(scenario)
    loaded = with_overrides(loaded, overrides) if overrides else loaded
    return with_inference(loaded) if infer else loaded


def inputs_hash(spec: EpisodeSpec) -> str:
    """A digest of everything that determines an episode's results."""
    from cocarry.humans.profiles import get_profile

    loaded = _load(spec.scenario, spec.overrides, spec.infer)
    data = {
        "scenario": loaded.resolved(),
        "human": dataclasses.asdict(get_profile(spec.human)),
        "seed": spec.seed,
        "version": __version__,
    }
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()


def run_spec(
    spec: EpisodeSpec,
    out: str,
    pictures: str = "all",
    record: str | None = None,
    run: str | None = None,
    traces: str = "npz",
) -> dict[str, Any]:
    """Run one episode and write its files under ``out``; return its metrics.
    ``pictures`` says whether it gets a ``trajectory.png`` (:data:`PICTURES`), ``traces``
    which trace files it gets (:data:`~cocarry.experiments.reports.outputs.TRACES`). With
    ``record`` (a folder), also write the episode's ROS 2 bag there. ``run`` is the run
    the episode belongs to (:func:`cocarry.files.begin_run`; a Dask worker does not
    inherit it).

    A top-level function, so process pools and Dask workers can call it. After its
    first episode the process settles (:func:`cocarry.jit.settle`).
    """
    from cocarry import files
    from cocarry.experiments.episode.loop import run_episode
    from cocarry.experiments.reports.outputs import write_episode
    from cocarry.humans.profiles import get_profile

    if run is not None and run != files.current_run():
        files.begin_run(run)
    loaded = _load(spec.scenario, spec.overrides, spec.infer)
    if record is not None:
        from cocarry.io.record import BagRecorder

        with BagRecorder(bag_path(spec, Path(record))) as recorder:
            result = run_episode(loaded, get_profile(spec.human), spec.seed, recorder=recorder)
    else:
        result = run_episode(loaded, get_profile(spec.human), spec.seed)
    folder = Path(out) / spec.folder
    write_episode(
        result,
        loaded,
        folder,
        figure=pictures == "all" or (pictures == "failed" and not result.metrics["success"]),
        extra_run={"inputs_hash": inputs_hash(spec), "overrides": list(spec.overrides)},
        traces=traces,
    )
    jit.settle()
    return result.metrics


def bag_path(spec: EpisodeSpec, record: Path) -> Path:
    """Where ``cocarry run --record DIR`` writes the bag of ``spec``."""
    return record / (spec.folder.replace("episodes/", "").replace("/", "_") + ".mcap")


def claim_outputs(specs: Sequence[EpisodeSpec], out: Path, record: Path | None) -> None:
    """Before any episode runs: refuse if one would replace what cocarry did not write."""
    from cocarry.experiments.reports.outputs import EPISODE_FILES

    claim_folder(out)
    if record is not None:
        claim_folder(record)
    for spec in specs:
        claim_folder(out / spec.folder, EPISODE_FILES, RESUME_HINT)
        if record is not None:
            claim_file(bag_path(spec, record), RESUME_HINT)


def finished(spec: EpisodeSpec, out: Path) -> dict[str, Any] | None:
    """The stored metrics of ``spec`` if its results are on disk with the same inputs."""
    folder = out / spec.folder
    try:
        run = json.loads((folder / "run.json").read_text())
        if run.get("inputs_hash") != inputs_hash(spec):
            return None
        return json.loads((folder / "episode.json").read_text())
    except (OSError, ValueError):
        return None


def _without_events(metrics: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in metrics.items() if k not in ("events", "contacts")}


def run_specs(
    specs: Sequence[EpisodeSpec],
    out: Path,
    jobs: int = 1,
    dask: str | None = None,
    resume: bool = False,
    progress: Progress | None = None,
    pictures: str = "all",
    record: Path | None = None,
    workers: WorkerPool | None = None,
    traces: str = "npz",
) -> list[dict[str, Any]]:
    """Run ``specs`` (skipping finished ones with ``resume``); metrics in ``specs`` order.
    ``pictures``: which episodes get a ``trajectory.png`` (:data:`PICTURES`); ``traces``:
    which trace files each gets (:data:`~cocarry.experiments.reports.outputs.TRACES`). With
    ``record`` (a folder), each episode also writes a ROS 2 bag there. ``jobs`` processes
    run them: this one and ``jobs - 1`` warm workers (``workers``, when the caller keeps
    them for more work, else started here).

    Interrupting (Ctrl-C) stops the remaining work; every finished episode is on disk.
    """
    if jobs < 1:
        raise ProtocolError(f"--jobs must be at least 1, got {jobs}")
    if pictures not in PICTURES:
        raise ProtocolError(f"--pictures must be one of {', '.join(PICTURES)}, got {pictures!r}")
    from cocarry.experiments.reports.outputs import TRACES

    if traces not in TRACES:
        raise ProtocolError(f"--traces must be one of {', '.join(TRACES)}, got {traces!r}")
    results: dict[int, dict[str, Any]] = {}
    todo = []
    for i, spec in enumerate(specs):
        done = finished(spec, out) if resume else None
        if done is not None:
            results[i] = _without_events(done)
        else:
            todo.append(i)
    if resume:
        files.adopt(out)  # a resumed run continues the earlier one: its files are this run's
    claim_outputs([specs[i] for i in todo], out, record)
    out.mkdir(parents=True, exist_ok=True)
    total = len(specs)
    if progress is not None:
        progress(len(results), total, None)

    def keep(i: int, metrics: dict[str, Any]) -> None:
        results[i] = _without_events(metrics)
        if progress is not None:
            progress(len(results), total, metrics)

    bags = None if record is None else str(record)
    if dask is not None:
        _run_dask(specs, todo, out, dask, keep, EpisodeFiles(pictures, traces), bags)
    elif jobs == 1 or len(todo) <= 1 or (workers is not None and not workers.procs):
        for i in todo:
            keep(i, run_spec(specs[i], str(out), pictures, bags, files.current_run(), traces))
    else:
        from cocarry.experiments.batches.pool import WorkerPool, job_line

        run = files.current_run()
        files_of = EpisodeFiles(pictures, traces)
        lines = [(i, job_line(specs[i], str(out), files_of, bags, run)) for i in todo]

        def here(i: int) -> dict[str, Any]:
            return run_spec(specs[i], str(out), pictures, bags, run, traces)

        with contextlib.ExitStack() as stack:
            if workers is None:
                workers = stack.enter_context(WorkerPool(min(jobs, len(todo)) - 1))
            workers.run(lines, here, keep)
    return [results[i] for i in range(total)]


def _run_dask(
    specs,
    todo: Sequence[int],
    out: Path,
    address: str,
    record,
    files_of: EpisodeFiles,
    bags: str | None,
) -> None:
    """The episodes ``todo`` on a Dask cluster, each writing ``files_of``."""
    pictures, traces = files_of
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ProtocolError("--dask needs the dask extra: pip install 'cocarry[dask]'") from None
    try:
        client = Client(address, timeout="5s")
    except (OSError, TimeoutError) as err:
        raise ProtocolError(f"cannot reach the Dask scheduler at {address}: {err}") from None
    try:
        futures = {
            client.submit(
                run_spec,
                specs[i],
                str(out),
                pictures,
                bags,
                files.current_run(),
                traces,
                pure=False,
            ): i
            for i in todo
        }
        for future in as_completed(futures):
            record(futures[future], future.result())
    finally:
        client.close()


def run_protocol(
    out: Path,
    seeds: int = DEFAULT_SEEDS,
    jobs: int = 1,
    dask: str | None = None,
    resume: bool = False,
    progress: Progress | None = None,
    record: Path | None = None,
    infer: bool = False,
    pictures: str = "failed",
    traces: str = "npz",
) -> dict[str, Any]:
    """Run the paper's protocol into ``out`` and write the summary, figures and report.
    ``pictures``: which episodes get a ``trajectory.png`` of their own (:data:`PICTURES`;
    the run's figures are always drawn); ``traces``: which trace files each episode gets
    (:data:`~cocarry.experiments.reports.outputs.TRACES`).

    ``infer`` also runs every experiment with the inference of unpressed intentions on,
    and the held-out maps, and adds their comparison to the summary and the report.
    """
    from cocarry.experiments.reports.outputs import SUMMARY_FILES, write_summary

    if resume:
        files.adopt(out)
    claim_folder(out, SUMMARY_FILES, RESUME_HINT)
    specs = paper_specs(seeds)
    extra = []
    if infer:
        from cocarry.experiments.batches.inference import inference_specs

        extra = inference_specs(seeds)
    if jobs < 1:
        raise ProtocolError(f"--jobs must be at least 1, got {jobs}")
    with contextlib.ExitStack() as stack:
        workers = None
        if jobs > 1 and dask is None:  # kept for the run's figures too
            from cocarry.experiments.batches.pool import WorkerPool

            workers = stack.enter_context(WorkerPool(jobs - 1))
        metrics = run_specs(
            specs + extra,
            out,
            jobs=jobs,
            dask=dask,
            resume=resume,
            progress=progress,
            record=record,
            pictures=pictures,
            workers=workers,
            traces=traces,
        )
        paper, inferred = metrics[: len(specs)], metrics[len(specs) :]
        protocol = {"scenarios": list(BUILTIN), "volunteers": list(VOLUNTEERS), "seeds": seeds}
        section = None
        if infer:
            from cocarry.experiments.batches.inference import evaluate

            section = evaluate(paper, inferred, extra)
            protocol["infer"] = True
        folders = [out / s.folder for s in specs]
        return write_summary(
            out,
            paper,
            folders,
            protocol,
            inference=section,
            elsewhere=workers if workers is not None and workers.procs else None,
        )
