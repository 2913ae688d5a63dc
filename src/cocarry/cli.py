"""The command line: thin verbs over the library (``cocarry --help``).

Exit codes: 0 on success, 2 on bad input with a one-line message naming the file and the
field, 1 on an internal error.
"""

from __future__ import annotations

import contextlib
import sys
from pathlib import Path

import typer

from cocarry import __version__
from cocarry.errors import CocarryError
from cocarry.files import claim_file, claim_folder, claim_new_folder, staged

app = typer.Typer(
    name="cocarry",
    help="Human-robot collaborative transport with the Perception-Intention-Action cycle.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)


def _version(value: bool) -> None:
    if value:
        typer.echo(f"cocarry {__version__}")
        raise typer.Exit()


def _fail(message: str, code: int) -> None:
    typer.echo(f"cocarry: {message}", err=True)
    raise typer.Exit(code)


@app.callback()
def root(
    version: bool = typer.Option(
        False, "--version", callback=_version, is_eager=True, help="Print the version and exit."
    ),
) -> None:
    """Human-robot collaborative transport with the Perception-Intention-Action cycle."""


@app.command()
def scenarios(
    show: str = typer.Option(
        None, "--show", metavar="ID", help="Print one built-in scenario as YAML."
    ),
) -> None:
    """List the built-in scenarios, one line each, or print one as scenario YAML."""
    from cocarry.scenarios.loader import BUILTIN, builtin_text, load_scenario

    if show is not None:
        if show not in BUILTIN:
            _fail(f"unknown scenario {show!r}; built-in: {', '.join(BUILTIN)}", 2)
        typer.echo(builtin_text(show), nl=False)
        return
    for name in BUILTIN:
        s = load_scenario(name).scenario
        summary = s.description.split(":")[0].strip()
        buttons = "buttons on " if s.buttons_enabled else "buttons off"
        typer.echo(f"{name:8s} {s.robot_mode:8s} {buttons}  {summary}")


def _claim_outputs(
    episode: Path | None = None,
    record: Path | None = None,
    files: tuple[Path | None, ...] = (),
) -> None:
    """Refuse (exit 2) before any work an output that would replace what cocarry did not
    write: an episode folder's files, a bag, single files."""
    from cocarry.experiments.outputs import EPISODE_FILES

    try:
        if episode is not None:
            claim_folder(episode, EPISODE_FILES)
        if record is not None:
            claim_file(record) if record.suffix == ".mcap" else claim_new_folder(record)
        for path in files:
            if path is not None:
                claim_file(path)
    except CocarryError as err:
        _fail(str(err), 2)


@contextlib.contextmanager
def _recorders(record: Path | None, foxglove: Path | None, live: bool, host: str, port: int):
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


@app.command()
def simulate(
    scenario: str = typer.Argument(
        ..., help="A built-in id (paper1 … paper5) or a scenario YAML file."
    ),
    human: str = typer.Option("volunteer1", "--human", help="A built-in simulated person."),
    seed: int = typer.Option(
        0, "--seed", help="Random seed: the same seed gives the same episode."
    ),
    out: Path = typer.Option(
        None, "--out", help="Output folder [default: cocarry-results/SCENARIO-HUMAN-sSEED]."
    ),
    gif: bool = typer.Option(False, "--gif", help="Also write an animation with the force arrows."),
    record: Path = typer.Option(
        None,
        "--record",
        metavar="PATH",
        help="Also write a ROS 2 bag (PATH.mcap: one MCAP file; else a bag folder).",
    ),
    foxglove: Path = typer.Option(
        None,
        "--foxglove",
        metavar="PATH.mcap",
        help="Also write a Foxglove scene (MCAP) of the episode.",
    ),
    live: bool = typer.Option(
        False, "--live", help="Serve the episode live to Foxglove, in real time."
    ),
    host: str = typer.Option("127.0.0.1", "--host", help="Address the live server binds to."),
    port: int = typer.Option(8765, "--port", help="Port of the live server."),
    infer: bool = typer.Option(
        False, "--infer", help="Infer the intentions the person does not press (beyond the paper)."
    ),
) -> None:
    """Run one episode and write episode.json, trace.csv and trajectory.png."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from cocarry.experiments.episode import run_episode
    from cocarry.experiments.outputs import write_episode
    from cocarry.humans.profiles import get_profile
    from cocarry.scenarios.loader import load_scenario

    try:
        loaded = load_scenario(scenario)
        profile = get_profile(human)
    except CocarryError as err:
        _fail(str(err), 2)
    if infer:
        from cocarry.scenarios.loader import with_inference

        loaded = with_inference(loaded)
    name = loaded.scenario.name if scenario == loaded.scenario.name else Path(scenario).stem
    out = out or Path("cocarry-results") / f"{name}-{human}-s{seed}"
    _claim_outputs(out, record, (foxglove,))
    with Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.0f} s simulated"),
        TimeElapsedColumn(),
        transient=True,
        disable=not sys.stderr.isatty(),
    ) as bar:
        task = bar.add_task(f"{name} · {human} · seed {seed}", total=loaded.scenario.time_limit_s)

        def go(recorder=None):
            return run_episode(
                loaded,
                profile,
                seed,
                recorder=recorder,
                progress=lambda t, total: bar.update(task, completed=t),
            )

        try:
            with _recorders(record, foxglove, live, host, port) as recorder:
                result = go(recorder)
        except CocarryError as err:
            _fail(str(err), 2)
    try:
        write_episode(result, loaded, out, gif=gif)
    except OSError as err:
        _fail(f"{out}: cannot write results: {err.strerror}", 2)
    m = result.metrics
    typer.echo(
        f"{name} · {human} · seed {seed}: {'success' if m['success'] else 'no success'} "
        f"({m['end_reason']}) in {m['time_s']:.1f} s, {m['collisions']} collisions, "
        f"peak force {m['peak_human_force_N']:.0f} N, human "
        + ", ".join(f"{k} {v:.0%}" for k, v in m["roles"].items() if v > 0)
        + f" → {out}"
    )


@app.command()
def play(
    scenario: str = typer.Argument(
        ..., help="A built-in id (paper1 … paper5) or a scenario YAML file."
    ),
    arm: str = typer.Option(
        "volunteer1", "--arm", help="Whose arm and walk (a built-in person) the player gets."
    ),
    seed: int = typer.Option(0, "--seed", help="Random seed of the sensor noise and faults."),
    out: Path = typer.Option(
        None, "--out", help="Output folder [default: cocarry-results/SCENARIO-player-sSEED]."
    ),
    script: Path = typer.Option(
        None, "--script", help="Play a timed list of input events (YAML) instead of live input."
    ),
    screenshot: Path = typer.Option(None, "--screenshot", help="Save the final frame (PNG)."),
    record: Path = typer.Option(
        None,
        "--record",
        metavar="PATH",
        help="Also write a ROS 2 bag (PATH.mcap: one MCAP file; else a bag folder).",
    ),
    size: str = typer.Option("1280x800", "--size", help="Window size WIDTHxHEIGHT (pixels)."),
    realtime: bool = typer.Option(
        None, "--realtime/--fast", help="Pace to the wall clock [default: live yes, script no]."
    ),
    infer: bool = typer.Option(
        False, "--infer", help="Infer the intentions the person does not press (beyond the paper)."
    ),
) -> None:
    """Be the person at the bar's end: mouse pulls, keys walk and press the buttons."""
    from cocarry.experiments.outputs import write_episode
    from cocarry.humans.profiles import get_profile
    from cocarry.play.script import load_script
    from cocarry.scenarios.loader import load_scenario

    try:
        from cocarry.play.app import _pygame, run_play

        _pygame()
        loaded = load_scenario(scenario)
        if infer:
            from cocarry.scenarios.loader import with_inference

            loaded = with_inference(loaded)
        profile = get_profile(arm)
        events = load_script(script) if script is not None else None
        w, _, h = size.lower().partition("x")
        if not (w.isdigit() and h.isdigit() and 320 <= int(w) <= 10000 and 240 <= int(h) <= 10000):
            raise CocarryError(f"--size must be WIDTHxHEIGHT from 320x240, got {size!r}")
    except CocarryError as err:
        _fail(str(err), 2)
    name = loaded.scenario.name if scenario == loaded.scenario.name else Path(scenario).stem
    out = out or Path("cocarry-results") / f"{name}-player-s{seed}"
    elements = None if screenshot is None else screenshot.with_suffix(".elements.json")
    _claim_outputs(out, record, (screenshot, elements))
    try:
        with _recorders(record, None, False, "127.0.0.1", 0) as recorder:
            outcome = run_play(
                loaded,
                profile,
                seed,
                script=events,
                screenshot=screenshot,
                size=(int(w), int(h)),
                realtime=realtime,
                recorder=recorder,
            )
    except CocarryError as err:
        _fail(str(err), 2)
    try:
        write_episode(outcome.result, loaded, out)
    except OSError as err:
        _fail(f"{out}: cannot write results: {err.strerror}", 2)
    m = outcome.result.metrics
    typer.echo(
        f"{name} · player: {'success' if m['success'] else 'no success'} "
        f"({m['end_reason']}) in {m['time_s']:.1f} s, {m['collisions']} collisions, "
        f"peak force {m['peak_human_force_N']:.0f} N, human "
        + ", ".join(f"{k} {v:.0%}" for k, v in m["roles"].items() if v > 0)
        + f" → {out}"
    )


def _progress_bar():
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        MofNCompleteColumn(),
        TextColumn("{task.fields[last]}"),
        TimeElapsedColumn(),
        disable=not sys.stderr.isatty(),
    )


@app.command()
def run(
    out: Path = typer.Option(Path("cocarry-results"), "--out", help="Output folder."),
    seeds: int = typer.Option(3, "--seeds", help="Seeds per experiment and volunteer."),
    jobs: int = typer.Option(0, "--jobs", help="Local worker processes [default: all cores]."),
    dask: str = typer.Option(
        None,
        "--dask",
        metavar="ADDRESS",
        help="Run on an existing Dask scheduler (tcp://host:port).",
    ),
    resume: bool = typer.Option(False, "--resume", help="Skip episodes already finished in --out."),
    record: Path = typer.Option(
        None,
        "--record",
        metavar="DIR",
        help="Also write one ROS 2 bag (MCAP) per episode into DIR.",
    ),
    infer: bool = typer.Option(
        False,
        "--infer",
        help="Also run every experiment with inference of unpressed intentions, and held-out "
        "maps, and report both.",
    ),
) -> None:
    """Run the paper's experiments (paper1 … paper5 × volunteer1..3 × seeds) and write
    summary.json, metrics.csv, the figures and report.md / report.html."""
    import os

    from cocarry.experiments.protocol import run_protocol

    jobs = jobs or os.cpu_count() or 1
    with _progress_bar() as bar:
        task = bar.add_task("cocarry run", total=None, last="")

        def progress(done: int, total: int, episode: dict | None) -> None:
            last = (
                ""
                if episode is None
                else (
                    f"{episode['scenario']} · {episode['human']} · seed {episode['seed']}: "
                    f"{'ok' if episode['success'] else 'no success'}"
                )
            )
            bar.update(task, completed=done, total=total, last=last)

        try:
            summary = run_protocol(
                out,
                seeds=seeds,
                jobs=jobs,
                dask=dask,
                resume=resume,
                progress=progress,
                record=record,
                infer=infer,
            )
        except KeyboardInterrupt:
            bar.stop()
            typer.echo(
                f"cocarry: interrupted; every finished episode is kept in {out}; "
                "run again with --resume to finish the rest",
                err=True,
            )
            raise typer.Exit(130) from None
        except CocarryError as err:
            bar.stop()
            _fail(str(err), 2)
    episodes = summary["episodes"]
    ok = sum(e["success"] for e in episodes)
    typer.echo(f"{ok}/{len(episodes)} episodes succeeded → {out}/report.html")
    for check in summary["paper_checks"]:
        typer.echo(
            f"  [{'agrees' if check['holds'] else 'does not agree'}] {check['claim']}: "
            f"{check['measured']}"
        )


@app.command()
def sweep(
    scenario: str = typer.Argument(..., help="A built-in id or a scenario YAML file."),
    set_: list[str] = typer.Option(
        ...,
        "--set",
        metavar="PATH=V1,V2,...",
        help="Parameter values to sweep, e.g. awareness.w_h=0.5,1,2.",
    ),
    human: str = typer.Option("volunteer1", "--human", help="A built-in simulated person."),
    seeds: int = typer.Option(1, "--seeds", help="Seeds per combination."),
    jobs: int = typer.Option(0, "--jobs", help="Local worker processes [default: all cores]."),
    out: Path = typer.Option(Path("cocarry-sweep"), "--out", help="Output folder."),
) -> None:
    """Run SCENARIO over a grid of parameter values; write sweep.csv, sweep.json, sweep.png."""
    import os

    from cocarry.experiments.sweep import parse_set, run_sweep
    from cocarry.humans.profiles import get_profile

    try:
        sets = [parse_set(text) for text in set_]
        get_profile(human)
        with _progress_bar() as bar:
            task = bar.add_task(f"sweep {scenario}", total=None, last="")
            rows = run_sweep(
                scenario,
                sets,
                out,
                human=human,
                seeds=seeds,
                jobs=jobs or os.cpu_count() or 1,
                progress=lambda d, t, e: bar.update(task, completed=d, total=t),
            )
    except CocarryError as err:
        _fail(str(err), 2)
    typer.echo(f"{len(rows)} runs → {out}/sweep.csv, {out}/sweep.png")


@app.command()
def replay(
    bag: Path = typer.Argument(..., help="A ROS 2 bag: a *.mcap file or a bag folder."),
    out: Path = typer.Option(
        None, "--out", help="Output folder [default: cocarry-results/replay-NAME]."
    ),
    topics: Path = typer.Option(
        None, "--topics", metavar="FILE", help="YAML mapping of cocarry's topic names to the bag's."
    ),
    scenario: str = typer.Option(
        None, "--scenario", help="The map, goal and parameters, for a bag that does not carry them."
    ),
    infer: bool = typer.Option(
        False, "--infer", help="Infer the intentions the person does not press (beyond the paper)."
    ),
) -> None:
    """Feed a bag through the PIA cycle offline; write episode.json, trace.csv (with the
    commands the cycle would have sent beside the recorded ones) and trajectory.png."""
    from cocarry.experiments.outputs import write_episode
    from cocarry.io.replay import replay as run_replay
    from cocarry.io.topics import Topics, load_topics

    out = out or Path("cocarry-results") / f"replay-{bag.stem}"
    _claim_outputs(out)
    try:
        names = load_topics(topics) if topics is not None else Topics()
        result, loaded = run_replay(bag, names, scenario, infer=infer)
    except CocarryError as err:
        _fail(str(err), 2)
    try:
        write_episode(result, loaded, out)
    except OSError as err:
        _fail(f"{out}: cannot write results: {err.strerror}", 2)
    for warning in result.metrics.get("replay_warnings", []):
        typer.echo(f"warning: {warning}", err=True)
    m = result.metrics
    typer.echo(
        f"{bag}: {len(result.trace)} ticks replayed ({m['end_reason']}), "
        f"{m['safety_stops']} safety stops, human "
        + ", ".join(f"{k} {v:.0%}" for k, v in m["roles"].items() if v > 0)
        + f" → {out}"
    )


@app.command()
def export(
    runs: Path = typer.Argument(
        ..., help="A folder of episodes (from simulate, run, play, replay)."
    ),
    fmt: str = typer.Option("parquet", "--format", help="parquet, csv or npz."),
    out: Path = typer.Option(None, "--out", help="Output file [default: RUNS/dataset.FORMAT]."),
    horizon: float = typer.Option(
        1.0, "--horizon", help="Seconds ahead for the force-prediction target columns."
    ),
) -> None:
    """Turn episodes into one tidy table, one row per tick (columns: cocarry.io.export)."""
    from cocarry.io.export import export_runs

    try:
        path, episodes, rows = export_runs(
            runs, fmt, out, horizon, warn=lambda text: typer.echo(f"warning: {text}", err=True)
        )
    except CocarryError as err:
        _fail(str(err), 2)
    except OSError as err:
        _fail(f"cannot write the export: {err}", 2)
    typer.echo(f"{episodes} episodes, {rows} rows → {path} (columns: {path}.columns.json)")


@app.command()
def live(
    config: Path = typer.Option(
        ..., "--config", help="The bridge's YAML (topics, scenario, rate)."
    ),
    dry_run: bool = typer.Option(False, "--dry-run", help="Publish nothing on cmd_vel."),
    duration: float = typer.Option(None, "--duration", help="Stop after this many seconds."),
    out: Path = typer.Option(
        None, "--out", help="Write live.json (loop statistics) and live_trace.csv here."
    ),
    infer: bool = typer.Option(False, "--infer", help="Infer unpressed intentions."),
) -> None:
    """Run the PIA cycle as a ROS 1 node at a fixed rate (Ctrl-C stops it, braking)."""
    from cocarry.live.runner import LiveRunner
    from cocarry.live.session import live_session

    if out is not None:
        _claim_outputs(files=(out / "live_trace.csv", out / "live.json"))
    try:
        session = live_session(config, infer=infer)
    except CocarryError as err:
        _fail(str(err), 2)
    runner = LiveRunner(
        session.loaded,
        session.transport,
        rate_hz=session.config.rate_hz,
        dry_run=dry_run,
        on_tick=session.record,
    )
    typer.echo(
        f"live: {session.loaded.scenario.name} at {session.config.rate_hz:g} Hz"
        + (" (dry run: nothing on cmd_vel)" if dry_run else ""),
        err=True,
    )
    try:
        stats = runner.run(duration)
    except KeyboardInterrupt:
        runner.stop()
        stats = runner.stats
    summary = stats.summary()
    if out is not None:
        session.write(out, summary, runner.buffer.counts)
    typer.echo(
        f"live: {summary['ticks']} ticks, jitter median {summary['jitter_median_ms']:.2f} ms, "
        f"p99 {summary['jitter_p99_ms']:.2f} ms, {summary['overruns']} overruns, "
        f"{summary['safe_stop_ticks']} ticks in a safe stop"
    )


@app.command("live-rig")
def live_rig(
    config: Path = typer.Option(..., "--config", help="The same YAML as the bridge's."),
    human: str = typer.Option("volunteer1", "--human", help="A built-in simulated person."),
    seed: int = typer.Option(0, "--seed", help="Random seed."),
    out: Path = typer.Option(Path("cocarry-results/live-rig"), "--out", help="Output folder."),
    kill_wrench_at: float = typer.Option(
        None, "--kill-wrench-at", help="Stop publishing the wrench at this simulated time (s)."
    ),
) -> None:
    """Play the simulator's world over the bridge's topics, in real time (a loop-back test)."""
    from cocarry.humans.profiles import get_profile
    from cocarry.live.config import load_live_config, scenario_source
    from cocarry.live.rig import Rig
    from cocarry.scenarios.loader import load_scenario

    _claim_outputs(out, files=(out / "cmd_vel.csv",))
    try:
        cfg = load_live_config(config)
        loaded = load_scenario(scenario_source(cfg, config))
        rig = Rig(loaded, get_profile(human), seed, cfg, kill_wrench_at=kill_wrench_at)
    except CocarryError as err:
        _fail(str(err), 2)
    try:
        result = rig.run()
        rig.write(result, out)
    except TimeoutError as err:
        _fail(str(err), 2)
    finally:
        rig.close()
    m = result.metrics
    typer.echo(
        f"live-rig {loaded.scenario.name} · {human} · seed {seed}: "
        f"{'success' if m['success'] else 'no success'} ({m['end_reason']}) in "
        f"{m['time_s']:.1f} s → {out}"
    )


@app.command()
def bench(
    as_json: bool = typer.Option(
        False, "--json", help="Print one JSON object (keys: cocarry.bench)."
    ),
    full: bool = typer.Option(False, "--full", help="Add the 4000×4000 plan and the default run."),
    plot: Path | None = typer.Option(
        None, "--plot", help="Also measure the scaling series and draw them to this PNG."
    ),
) -> None:
    """Measure the cycle, the planner and the simulator on this machine."""
    import json as json_

    from cocarry.bench import plot_scaling, run_bench

    _claim_outputs(files=(plot,))
    result = run_bench(
        full=full,
        progress=None if as_json else (lambda s: typer.echo(f"… {s}", err=True)),
        scaling=plot is not None,
    )
    if plot is not None:
        plot_scaling(result, plot)
    if as_json:
        typer.echo(json_.dumps(result, indent=2))
        return
    typer.echo(f"import cocarry: {result['import_s']:.2f} s")
    for c in result["cycle"]:
        typer.echo(
            f"cycle, {c['obstacles']:4d} obstacles: median {c['median_us']:6.1f} µs, "
            f"p99 {c['p99_us']:6.1f} µs in the quietest block "
            f"(all: {c['all_median_us']:.1f}, {c['all_p99_us']:.0f} µs)"
        )
    for p in result["planner"]:
        typer.echo(
            f"planner {p['grid']:>9}: set-up {p['setup_s']:6.2f} s, query {p['query_ms']:8.1f} ms, "
            f"every cell {p['field_ms']:8.1f} ms, memory {p['growth_mib']:6.0f} MiB "
            f"(process peak {p['peak_mib']:.0f}), {p['engine']}"
        )
    for m in result["simulation"]:
        tick = m["tick_us"]
        typer.echo(
            f"simulation {m['scenario']}: {m['realtime_factor']:5.1f}× real time "
            f"({m['simulated_s']:.1f} s in {m['wall_s']:.2f} s); a tick: person "
            f"{tick['person_and_sensor']:.0f} µs, cycle {tick['cycle']:.0f} µs, "
            f"record and world {tick['record_and_world']:.0f} µs; of three runs, the "
            f"fastest (all: {', '.join(f'{r:.0f}×' for r in m['all_realtime_factors'])})"
        )
    if "run_s" in result:
        typer.echo(f"default cocarry run: {result['run_s']:.1f} s")
    typer.echo("budgets:")
    for key, b in result["budgets"].items():
        mark = {True: "met", False: "NOT met", None: "not measured (--full)"}[b["met"]]
        value = "—" if b["value"] is None else f"{b['value']:.3g}"
        typer.echo(f"  {key:32s} {value:>8} (limit {b['limit']:g}): {mark}")
    if plot is not None:
        typer.echo(f"scaling figure: {plot}")


def _terminate(signum, frame) -> None:
    raise KeyboardInterrupt  # SIGTERM ends a run like Ctrl-C: finished results stay


def main() -> None:
    import signal

    signal.signal(signal.SIGTERM, _terminate)
    try:
        app()
    except CocarryError as err:  # bad input that slipped past a verb's own handling
        typer.echo(f"cocarry: {err}", err=True)
        sys.exit(2)
    except KeyboardInterrupt:
        typer.echo("cocarry: interrupted", err=True)
        sys.exit(130)
    except Exception as err:
        typer.echo(f"cocarry: internal error: {type(err).__name__}: {err}", err=True)
        sys.exit(1)
