"""The verbs of the live bridge: live, live-rig."""

from __future__ import annotations

from pathlib import Path

import typer

from cocarry.cli.app import app
from cocarry.cli.common import HUMAN_HELP, check_numbers, claim_outputs, fail
from cocarry.errors import CocarryError


@app.command(short_help="The PIA cycle as a ROS 2 (or ROS 1) node.")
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
    """Run the PIA cycle as a ROS 2 (or ROS 1) node at a fixed rate (Ctrl-C stops it,
    braking)."""
    from cocarry.live.runner import LiveRunner
    from cocarry.live.session import live_session

    if out is not None:
        claim_outputs(files=(out / "live_trace.csv", out / "live.json"))
    try:
        session = live_session(config, infer=infer)
    except CocarryError as err:
        fail(str(err), 2)
    for note in getattr(session.transport, "notes", ()):
        typer.echo(f"live: {note}", err=True)
    runner = LiveRunner(
        session.loaded,
        session.transport,
        rate_hz=session.config.rate_hz,
        dry_run=dry_run,
        on_tick=session.record,
        say=lambda text: typer.echo(f"live: {text}", err=True),
        map_frame=session.config.frames.map,
    )
    typer.echo(
        f"live: {session.loaded.scenario.name} at {session.config.rate_hz:g} Hz, "
        + _where(session.config)
        + (" (dry run: nothing on cmd_vel)" if dry_run else ""),
        err=True,
    )
    try:
        stats = runner.run(duration)
    except KeyboardInterrupt:
        runner.stop()
        stats = runner.stats
    except CocarryError as err:  # e.g. no /clock under use_sim_time
        fail(str(err), 2)
    summary = stats.summary()
    if out is not None:
        session.write(out, summary, runner.buffer.counts)
    typer.echo(
        f"live: {summary['ticks']} ticks, jitter median {summary['jitter_median_ms']:.2f} ms, "
        f"p99 {summary['jitter_p99_ms']:.2f} ms, {summary['overruns']} overruns, "
        f"{summary['safe_stop_ticks']} ticks in a safe stop"
    )


def _where(config) -> str:
    """Which ROS and how far it reaches, for the first line."""
    if config.ros == 1:
        return f"ROS 1 (master {config.master_uri or 'from $ROS_MASTER_URI'}, host {config.host})"
    r = config.ros2
    reach = "this machine only" if r.network == "localhost" else "every interface"
    clock = ", /clock" if r.use_sim_time else ""
    return f"ROS 2 (domain {r.domain_id}, {reach}{clock})"


@app.command("live-rig", short_help="The simulated world over the bridge's topics.")
def live_rig(
    config: Path = typer.Option(..., "--config", help="The same YAML as the bridge's."),
    human: str = typer.Option("volunteer1", "--human", help=HUMAN_HELP),
    seed: int = typer.Option(0, "--seed", help="Random seed."),
    out: Path = typer.Option(
        None, "--out", help="Output folder [default: cocarry-live-rig, or cocarry-live-rig-2, …]."
    ),
    kill_wrench_at: float = typer.Option(
        None, "--kill-wrench-at", help="Stop publishing the wrench at this simulated time (s)."
    ),
) -> None:
    """Play the simulator's world over the bridge's topics, in real time (a loop-back test)."""
    from cocarry.files import fresh
    from cocarry.humans.profiles import get_profile
    from cocarry.live.config import load_live_config, scenario_source
    from cocarry.live.rig import Rig, rig_link
    from cocarry.scenarios.loader import load_scenario

    check_numbers(seed=seed)
    out = out or fresh(Path("cocarry-live-rig"))
    claim_outputs(out, files=(out / "cmd_vel.csv", out / "rig.json"))
    try:
        cfg = load_live_config(config)
        loaded = load_scenario(scenario_source(cfg, config))
        profile = get_profile(human)
        link = rig_link(cfg)
    except CocarryError as err:
        fail(str(err), 2)
    for note in getattr(link, "notes", ()):
        typer.echo(f"live-rig: {note}", err=True)
    rig = Rig(loaded, profile, seed, cfg, link, kill_wrench_at=kill_wrench_at)
    try:
        result = rig.run()
        rig.write(result, out)
    except TimeoutError as err:
        fail(str(err), 2)
    finally:
        rig.close()
    from cocarry.experiments.episode.metrics import outcome

    m, latency = result.metrics, rig.latency()
    typer.echo(
        f"live-rig {loaded.scenario.name} · {human} · seed {seed}: "
        f"{outcome(m)} in "
        f"{m['time_s']:.1f} s; input to command: median {latency['median_ms']:.1f} ms, "
        f"p99 {latency['p99_ms']:.1f} ms → {out}"
    )
