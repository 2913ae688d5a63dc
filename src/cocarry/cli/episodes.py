"""The verbs of one episode: scenarios, simulate, play, replay."""

from __future__ import annotations

import contextlib
import os
import sys
from pathlib import Path

import typer

from cocarry.cli.app import app
from cocarry.cli.common import (
    HUMAN_HELP,
    PROFILE_NAMES,
    check_numbers,
    claim_outputs,
    fail,
    holding,
    recorders,
)
from cocarry.errors import CocarryError
from cocarry.files import fresh


@app.command(short_help="The built-in scenarios; show or check one.")
def scenarios(
    show: str = typer.Option(
        None,
        "--show",
        metavar="ID|FILE",
        help="Print a built-in scenario as YAML, or a file's with every default filled in.",
    ),
    check: str = typer.Option(
        None,
        "--check",
        metavar="ID|FILE",
        help="Load a scenario as simulate would and say what it holds, or why it cannot run.",
    ),
    preview: Path = typer.Option(
        None, "--preview", metavar="PNG", help="With --check: also draw its layout."
    ),
) -> None:
    """List the built-in scenarios, one line each; print one (--show) or check your own
    (--check, --preview)."""
    from cocarry.planning.explicit import plain_search
    from cocarry.scenarios.catalogue import BUILTIN, builtin_text, entries

    if preview is not None and check is None:
        fail("--preview needs --check SCENARIO", 2)
    if show is not None:
        if show in BUILTIN:
            typer.echo(builtin_text(show), nl=False)
            return
        if not show.endswith((".yaml", ".yml")) and not Path(show).exists():
            fail(f"unknown scenario {show!r}; built-in: {', '.join(BUILTIN)}, or a YAML file", 2)
        with plain_search():  # a few plans and done: scipy's import would cost more
            typer.echo(_resolved_yaml(show), nl=False)
        return
    if check is not None:
        with plain_search():
            _check_scenario(check, preview)
        return
    for e in entries():
        buttons = "buttons on " if e.buttons_enabled else "buttons off"
        typer.echo(f"{e.name:8s} {e.robot_mode:8s} {buttons}  {e.summary}")


def _resolved_yaml(source: str) -> str:
    import yaml

    from cocarry.scenarios.loader import load_scenario

    try:
        loaded = load_scenario(source)
    except CocarryError as err:
        fail(str(err), 2)
    data = loaded.scenario.model_dump(mode="json", exclude_none=True)
    return yaml.safe_dump(data, sort_keys=False, allow_unicode=True)


def _check_scenario(source: str, preview: Path | None) -> None:
    """``scenarios --check``: load strictly, then say what the scenario holds."""
    from cocarry.errors import PlanningError
    from cocarry.planning.route import Route
    from cocarry.planning.search import GridPlanner
    from cocarry.scenarios.loader import load_scenario

    if preview is not None:
        claim_outputs(files=(preview,))
    try:
        loaded = load_scenario(source)
    except CocarryError as err:
        fail(str(err), 2)
    s, g = loaded.scenario, loaded.cycle_params.geometry
    x0, y0, x1, y1 = s.bounds()
    x, y, _ = s.start.robot
    lines = [
        f"{source}: loads; {x1 - x0:g} × {y1 - y0:g} m arena, "
        f"{len(loaded.obstacles.polygons)} obstacles, {len(loaded.signs)} signs, "
        f"{len(loaded.passages)} passages; mode {s.robot_mode}, "
        f"buttons {'on' if s.buttons_enabled else 'off'}, time limit {s.time_limit_s:g} s",
        f"  start ({x:g}, {y:g}) {s.start.formation}, goal ({s.goal[0]:g}, {s.goal[1]:g})",
        "  " + _arrival_line(loaded),
    ]
    planner = GridPlanner(loaded.grid, loaded.cycle_params.planner)
    no_room = None  # the clearance of the widest formation without a route, for the preview
    for name, inflation in (
        ("side by side", g.side_by_side_inflation_m),
        ("in line", g.in_line_inflation_m),
    ):
        try:
            route = Route.from_points(planner.plan(s.goal, inflation).route_from(x, y))
            lines.append(f"  route {name} ({inflation:.2f} m clearance): {route.length_m:.1f} m")
        except PlanningError:
            shaded = "; shaded in the preview where it has no room" if preview else ""
            lines.append(f"  route {name} ({inflation:.2f} m clearance): none{shaded}")
            no_room = inflation if no_room is None else no_room
    typer.echo("\n".join(lines))
    if preview is not None:
        from cocarry.experiments.reports.figures import layout_figure
        from cocarry.files import staged

        with staged(preview, suffix=".png") as tmp:
            layout_figure(loaded, tmp, no_room=no_room)
        typer.echo(f"  layout → {preview}")


def _arrival_line(loaded) -> str:
    """How the pair arrives at the goal, and why, as ``--check`` says it."""
    from cocarry.types import Formation

    g = loaded.cycle_params.geometry
    row, col = loaded.grid.cell_of(*loaded.scenario.goal)
    room = float(loaded.grid.clearance_m[row, col])
    if loaded.arrival is Formation.SIDE_BY_SIDE:
        return f"arrives side by side ({room:.2f} m of clearance at the goal)"
    return (
        f"arrives in line: the goal has {room:.2f} m of clearance, the side-by-side pair "
        f"needs {g.side_by_side_inflation_m:.2f} m, the pair in line "
        f"{g.in_line_inflation_m:.2f} m"
    )


@app.command(short_help="One episode: episode.json, trace.csv, trajectory.png.")
def simulate(
    scenario: str = typer.Argument(
        ..., help="A built-in id (paper1 … paper5) or a scenario YAML file."
    ),
    human: str = typer.Option("volunteer1", "--human", help=HUMAN_HELP),
    seed: int = typer.Option(
        0, "--seed", help="Random seed (0 or more): the same seed gives the same episode."
    ),
    out: Path = typer.Option(
        None,
        "--out",
        help="Output folder [default: cocarry-episodes/SCENARIO-HUMAN-sSEED; -2, … if taken].",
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
    set_: list[str] = typer.Option(
        None,
        "--set",
        metavar="PATH=VALUE",
        help="Change a parameter, e.g. awareness.w_h=2 (again for more; cocarry params lists "
        "them).",
    ),
    compiled: bool = typer.Option(
        False,
        "--compiled",
        help="Run the compiled kernels (the extra fast), for a long episode: loading them "
        "takes longer than one of the paper's episodes runs without them (same results).",
    ),
) -> None:
    """Run one episode and write episode.json, trace.csv and trajectory.png."""
    from cocarry import jit
    from cocarry.planning.explicit import plain_search

    # plain: numba is not even imported, nor scipy's graph search (performance.md)
    with jit.compiled_only(compiled), plain_search():
        from cocarry.experiments.episode.folders import folder_name
        from cocarry.experiments.episode.loop import run_episode
        from cocarry.experiments.reports.outputs import write_episode
        from cocarry.humans.profiles import get_profile
        from cocarry.scenarios.loader import load_scenario

        check_numbers(seed=seed)
        try:
            loaded = load_scenario(scenario)
            profile = get_profile(human)
        except CocarryError as err:
            fail(str(err), 2)
        if set_:
            loaded = _with_sets(loaded, set_)
        if infer:
            from cocarry.scenarios.loader import with_inference

            loaded = with_inference(loaded)
        name = loaded.scenario.name  # a file's own name: its name:, not the file's
        out = out or fresh(Path("cocarry-episodes") / f"{folder_name(name)}-{human}-s{seed}")
        claim_outputs(out, record, (foxglove,))
        with holding(out, "cocarry simulate"):
            with _episode_bar() as bar:
                task = bar.add_task(
                    f"{name} · {human} · seed {seed}", total=loaded.scenario.time_limit_s
                )

                def go(recorder=None):
                    return run_episode(
                        loaded,
                        profile,
                        seed,
                        recorder=recorder,
                        progress=lambda t, total: bar.update(task, completed=t),
                    )

                try:
                    with recorders(record, foxglove, live, host, port) as recorder:
                        result = go(recorder)
                except CocarryError as err:
                    fail(str(err), 2)
                except KeyboardInterrupt:
                    bar.stop()
                    _say_interrupted(out, record)
                    raise typer.Exit(130) from None
            if gif:
                typer.echo(
                    "cocarry: drawing the animation, episode.gif (about a minute)…", err=True
                )
            try:
                write_episode(result, loaded, out, gif=gif)
            except OSError as err:
                fail(f"{out}: cannot write results: {err.strerror}", 2)
            from cocarry.experiments.episode.metrics import count, outcome

            m = result.metrics
            typer.echo(
                f"{name} · {human} · seed {seed}: {outcome(m)} in {m['time_s']:.1f} s, "
                f"{count(m['collisions'], 'collision')}, "
                f"peak force {m['peak_human_force_N']:.0f} N, human "
                + ", ".join(f"{k} {v:.0%}" for k, v in m["roles"].items() if v > 0)
                + f" → {out}"
            )


def _say_interrupted(out: Path, record: Path | None) -> None:
    """What an interrupted ``simulate`` kept: the episode's files are written at its end,
    so none; a bag being recorded is kept under a name that says so."""
    kept = ""
    if record is not None:
        partial = record.with_name(f"{record.stem}.partial{record.suffix}")
        kept = f"; the bag so far is kept as {partial}" if partial.exists() else ""
    typer.echo(
        f"cocarry: interrupted; the episode was not finished, so nothing was written to {out} "
        f"(run it again: the same seed gives the same episode){kept}",
        err=True,
    )


def _episode_bar():
    """Simulated time against the time limit on a terminal; nothing where none is shown
    (then rich is not even imported)."""
    if not sys.stderr.isatty():
        return _NoBar()
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    return Progress(
        TextColumn("[bold]{task.description}"),
        BarColumn(),
        TextColumn("{task.completed:.1f}/{task.total:.0f} s simulated"),
        TimeElapsedColumn(),
        transient=True,
    )


class _NoBar(contextlib.nullcontext):
    def __enter__(self) -> _NoBar:
        return self

    def add_task(self, *args, **kwargs) -> int:
        return 0

    def update(self, *args, **kwargs) -> None:
        pass

    def stop(self) -> None:
        pass


@app.command(short_help="Be the person at the bar's end, in a window.")
def play(
    scenario: str = typer.Argument(
        ..., help="A built-in id (paper1 … paper5) or a scenario YAML file."
    ),
    arm: str = typer.Option(
        "volunteer1", "--arm", help="Whose arm and walk the player gets: " + PROFILE_NAMES
    ),
    seed: int = typer.Option(0, "--seed", help="Random seed of the sensor noise and faults."),
    out: Path = typer.Option(
        None,
        "--out",
        help="Output folder [default: cocarry-episodes/SCENARIO-player-sSEED; -2, … if taken].",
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
    from cocarry.experiments.reports.outputs import write_episode
    from cocarry.humans.profiles import get_profile
    from cocarry.play.display import headless, no_display_message, pygame_ce, why_no_display
    from cocarry.play.script import load_script
    from cocarry.scenarios.loader import load_scenario

    check_numbers(seed=seed)
    try:
        pygame_ce()
    except CocarryError as err:
        fail(str(err), 2)
    why = why_no_display(scripted=script is not None)
    if why is not None:
        fail(no_display_message(why), 2)
    if headless():
        os.environ["SDL_VIDEODRIVER"] = "dummy"  # a script plays without a window
    from cocarry.play.app import NotedSignals, run_play

    try:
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
        fail(str(err), 2)
    name = loaded.scenario.name if scenario == loaded.scenario.name else Path(scenario).stem
    out = out or fresh(Path("cocarry-episodes") / f"{name}-player-s{seed}")
    elements = None if screenshot is None else screenshot.with_suffix(".elements.json")
    claim_outputs(out, record, (screenshot, elements))
    with holding(out, "cocarry play"):
        try:
            with recorders(record, None, False, "127.0.0.1", 0) as recorder:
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
            fail(str(err), 2)
        with NotedSignals() as noted:  # a second Ctrl-C must not cut the writing short
            try:
                write_episode(outcome.result, loaded, out)
            except OSError as err:
                fail(f"{out}: cannot write results: {err.strerror}", 2)
        m = outcome.result.metrics
        if outcome.interrupted is not None:
            typer.echo(
                f"cocarry: play interrupted ({outcome.interrupted}) at {m['time_s']:.1f} s; the "
                f"episode so far is kept in {out} (end_reason: interrupted)",
                err=True,
            )
            raise typer.Exit(130)
        from cocarry.experiments.episode.metrics import count, outcome

        typer.echo(
            f"{name} · player: {outcome(m)} in {m['time_s']:.1f} s, "
            f"{count(m['collisions'], 'collision')}, "
            f"peak force {m['peak_human_force_N']:.0f} N, human "
            + ", ".join(f"{k} {v:.0%}" for k, v in m["roles"].items() if v > 0)
            + f" → {out}"
        )
        noted.raise_received()  # (a signal during the writing ends the command as it would have)


def _with_sets(loaded, texts: list[str]):
    """``loaded`` with each ``PATH=VALUE`` of ``--set`` (one value each), checked as the
    same key in a scenario file would be."""
    from cocarry.experiments.batches.sweep import parse_set
    from cocarry.scenarios.loader import with_overrides

    try:
        pairs = []
        for text in texts:
            path, values = parse_set(text)
            if len(values) != 1:
                raise CocarryError(f"--set {text!r}: one value here (sweep takes several)")
            pairs.append((path, values[0]))
        return with_overrides(loaded, pairs)
    except CocarryError as err:
        fail(str(err), 2)


@app.command(short_help="Feed a ROS 2 bag through the PIA cycle offline.")
def replay(
    bag: Path = typer.Argument(..., help="A ROS 2 bag: a *.mcap file or a bag folder."),
    out: Path = typer.Option(
        None,
        "--out",
        help="Output folder [default: cocarry-episodes/replay-NAME; -2, … if taken].",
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
    from cocarry.experiments.reports.outputs import write_episode
    from cocarry.io.replay import replay as run_replay
    from cocarry.io.topics import Topics, load_topics

    out = out or fresh(Path("cocarry-episodes") / f"replay-{bag.stem}")
    claim_outputs(out)
    with holding(out, "cocarry replay"):
        try:
            names = load_topics(topics) if topics is not None else Topics()
            result, loaded = run_replay(bag, names, scenario, infer=infer)
        except CocarryError as err:
            fail(str(err), 2)
        try:
            write_episode(result, loaded, out)
        except OSError as err:
            fail(f"{out}: cannot write results: {err.strerror}", 2)
        for warning in result.metrics.get("replay_warnings", []):
            typer.echo(f"warning: {warning}", err=True)
        m = result.metrics
        typer.echo(
            f"{bag}: {len(result.trace)} ticks replayed ({m['end_reason']}), "
            f"{m['safety_stops']} safety stops, human "
            + ", ".join(f"{k} {v:.0%}" for k, v in m["roles"].items() if v > 0)
            + f" → {out}"
        )
