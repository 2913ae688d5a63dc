"""The verbs of many episodes: run, sweep, export, bench."""

from __future__ import annotations

from pathlib import Path

import typer

from cocarry.cli.app import app
from cocarry.cli.common import (
    HUMAN_HELP,
    check_numbers,
    claim_outputs,
    fail,
    jobs_option,
    progress_bar,
    traces_option,
)
from cocarry.errors import CocarryError


@app.command(short_help="The paper's five experiments in simulation, and the report.")
def run(
    out: Path = typer.Option(
        None,
        "--out",
        help="Output folder [default: cocarry-results, or cocarry-results-2, … when taken; "
        "with --resume, the last of them].",
    ),
    seeds: int = typer.Option(3, "--seeds", help="Seeds per experiment and volunteer."),
    jobs: int = jobs_option(),
    dask: str = typer.Option(
        None,
        "--dask",
        metavar="ADDRESS",
        help="Run on an existing Dask scheduler (tcp://host:port).",
    ),
    resume: bool = typer.Option(
        False, "--resume", help="Finish an earlier run in --out: keep its finished episodes."
    ),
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
    pictures: str = typer.Option(
        "failed",
        "--pictures",
        help="Which episodes get a trajectory.png of their own: all, failed or none "
        "(the run's figures are always drawn).",
    ),
    traces: str = traces_option(),
) -> None:
    """Run the paper's experiments (paper1 … paper5 × volunteer1..3 × seeds) and write
    summary.json, metrics.csv, the figures and report.md / report.html."""
    import os

    from cocarry import files
    from cocarry.experiments.batches.protocol import run_protocol

    if out is None:
        base = Path("cocarry-results")
        out = files.latest(base) if resume else files.fresh(base)
    check_numbers(jobs=jobs)
    jobs = jobs or os.cpu_count() or 1
    with progress_bar() as bar:
        task = bar.add_task("cocarry run", total=None, last="")

        def progress(done: int, total: int, episode: dict | None) -> None:
            last = (
                ""
                if episode is None
                else (
                    f"{episode['scenario']} · {episode['human']} · seed {episode['seed']}: "
                    f"{'ok' if episode['success'] else episode.get('failure') or 'no success'}"
                )
            )
            bar.update(task, completed=done, total=total, last=last)

        try:
            with files.hold(out, "cocarry run"):
                summary = run_protocol(
                    out,
                    seeds=seeds,
                    jobs=jobs,
                    dask=dask,
                    resume=resume,
                    progress=progress,
                    record=record,
                    infer=infer,
                    pictures=pictures,
                    traces=traces,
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
            fail(str(err), 2)
    from cocarry.experiments.reports.verdicts import terminal_lines, verdicts

    for line in terminal_lines(verdicts(summary)):
        typer.echo(line)
    typer.echo(f"report → {out}/report.html")


@app.command(short_help="Generated rooms and buildings, every volunteer: what fails.")
def stress(
    out: Path = typer.Option(
        None, "--out", help="Output folder [default: cocarry-stress, or cocarry-stress-2, …]."
    ),
    layouts: int = typer.Option(200, "--layouts", help="Generated layouts (× 3 volunteers)."),
    seed: int = typer.Option(0, "--seed", help="The generator's seed."),
    jobs: int = jobs_option(),
    infer: bool = typer.Option(
        False, "--infer", help="Infer the intentions the person does not press (beyond the paper)."
    ),
    traces: str = traces_option(),
) -> None:
    """Run the pair beyond the paper's rooms: seeded generated layouts (boxes, corridors,
    doors, L-turns, dead ends, clutter), building-like maps and buildings with signs, with
    every volunteer; write stress.json, metrics.csv, causes.csv and failures.html."""
    import os

    from cocarry import files
    from cocarry.experiments.batches.stress import run_stress, signed_lines

    out = out or files.fresh(Path("cocarry-stress"))
    if layouts < 1:
        fail(f"--layouts must be at least 1, got {layouts}", 2)
    check_numbers(seed=seed, jobs=jobs)
    jobs = jobs or os.cpu_count() or 1
    with progress_bar() as bar:
        task = bar.add_task("cocarry stress", total=None, last="")

        def progress(done: int, total: int, episode: dict | None) -> None:
            last = "" if episode is None else (
                f"{episode['scenario'].rsplit('/', 1)[-1]} · {episode['human']}: "
                f"{'ok' if episode['success'] else episode.get('failure', 'no success')}"
            )  # fmt: skip
            bar.update(task, completed=done, total=total, last=last)

        try:
            with files.hold(out, "cocarry stress"):
                summary = run_stress(
                    out,
                    layouts=layouts,
                    seed=seed,
                    jobs=jobs,
                    progress=progress,
                    infer=infer,
                    traces=traces,
                )
        except KeyboardInterrupt:
            bar.stop()
            typer.echo(f"cocarry: interrupted; finished episodes are kept in {out}", err=True)
            raise typer.Exit(130) from None
        except CocarryError as err:
            bar.stop()
            fail(str(err), 2)
    typer.echo(
        f"{summary['succeeded']}/{summary['episodes']} episodes succeeded "
        f"({summary['success_rate']:.1%}; without collision {summary['collision_free_rate']:.1%}) "
        f"on {summary['layouts']} layouts → {out}/failures.html"
    )
    for why, count in summary["causes"].items():
        typer.echo(f"  {count:4d}  {why}")
    for f in summary["failures"]:
        typer.echo(f"  failed: {f['layout']} · {f['human']}: {f['failure']} ({out / f['folder']})")
    stalled = summary.get("stalled_over_10_s", [])
    typer.echo(f"{len(stalled)} episodes stood still over 10 s away from the goal")
    for s in stalled:
        typer.echo(f"  stalled: {s['layout']} · {s['human']}: {s['time_stuck_s']:.1f} s")
    for line in signed_lines(summary["signed"]):
        typer.echo(line)


@app.command(short_help="One scenario over a grid of parameter values.")
def sweep(
    scenario: str = typer.Argument(..., help="A built-in id or a scenario YAML file."),
    set_: list[str] = typer.Option(
        ...,
        "--set",
        metavar="PATH=V1,V2,...",
        help="Parameter values to sweep, e.g. awareness.w_h=0.5,1,2.",
    ),
    human: str = typer.Option("volunteer1", "--human", help=HUMAN_HELP),
    seeds: int = typer.Option(1, "--seeds", help="Seeds per combination."),
    jobs: int = jobs_option(),
    out: Path = typer.Option(
        None, "--out", help="Output folder [default: cocarry-sweep, or cocarry-sweep-2, …]."
    ),
    traces: str = traces_option(),
) -> None:
    """Run SCENARIO over a grid of parameter values; write sweep.csv, sweep.json, sweep.png."""
    import os

    from cocarry import files
    from cocarry.experiments.batches.sweep import parse_set, run_sweep
    from cocarry.humans.profiles import get_profile

    out = out or files.fresh(Path("cocarry-sweep"))
    check_numbers(jobs=jobs)
    try:
        sets = [parse_set(text) for text in set_]
        get_profile(human)
        with progress_bar() as bar, files.hold(out, "cocarry sweep"):
            task = bar.add_task(f"sweep {scenario}", total=None, last="")
            rows = run_sweep(
                scenario,
                sets,
                out,
                human=human,
                seeds=seeds,
                jobs=jobs or os.cpu_count() or 1,
                progress=lambda d, t, e: bar.update(task, completed=d, total=t),
                traces=traces,
            )
    except CocarryError as err:
        fail(str(err), 2)
    failed = [r for r in rows if not r["success"]]
    typer.echo(
        f"{len(rows) - len(failed)}/{len(rows)} runs succeeded → {out}/sweep.csv, {out}/sweep.png"
    )
    paths = [path for path, _ in sets]
    for r in failed:
        values = ", ".join(f"{path}={r[path]}" for path in paths)
        typer.echo(f"  failed: {values} · seed {r['seed']}: {r['failure']} ({out / r['folder']})")


@app.command(short_help="Every parameter and its default.")
def params(
    prefix: str = typer.Argument("", help="Only the parameters whose path starts so."),
) -> None:
    """List every parameter and its default: set one with --set PATH=VALUE (simulate, sweep)
    or in a scenario file's params: / sim: (docs/parameters.md)."""
    from cocarry.experiments.batches.parameters import listing

    lines = listing(prefix)
    if not lines:
        fail(f"no parameter starts with {prefix!r}; run cocarry params for all of them", 2)
    typer.echo("\n".join(lines))


@app.command(short_help="Episodes as one tidy table (parquet, csv, npz).")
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
            runs,
            fmt,
            out,
            horizon,
            warn=lambda text: typer.echo(f"warning: {text}", err=True),
            say=lambda text: typer.echo(f"cocarry: {text}", err=True),
        )
    except CocarryError as err:
        fail(str(err), 2)
    except OSError as err:
        fail(f"cannot write the export: {err}", 2)
    typer.echo(f"{episodes} episodes, {rows} rows → {path} (columns: {path}.columns.json)")


@app.command(short_help="How fast the cycle, planner and simulator are here.")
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

    claim_outputs(files=(plot,))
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
    user = result["user"]
    peak = user["simulate_peak_mib"]
    typer.echo(
        f"whole processes: cocarry simulate paper3 {user['simulate_s']:.2f} s (median of "
        f"{', '.join(f'{w:.2f}' for w in user['simulate_all_s'])}), peak memory "
        + ("—" if peak is None else f"{peak:.0f} MiB")
        + f"; cocarry scenarios {user['scenarios_s']:.2f} s"
    )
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
        runs = m["all_realtime_factors"]
        typer.echo(
            f"simulation {m['scenario']}: {m['realtime_factor']:5.1f}× real time "
            f"({m['simulated_s']:.1f} s in {m['wall_s']:.2f} s); a tick: person "
            f"{tick['person_and_sensor']:.0f} µs, cycle {tick['cycle']:.0f} µs, "
            f"record and world {tick['record_and_world']:.0f} µs; of {len(runs)} runs, the "
            f"fastest (all: {', '.join(f'{r:.0f}×' for r in runs)})"
        )
    typer.echo("as other simulators report it (per tick, and per simulated second):")
    for m in result["simulation"]:
        typer.echo(
            f"  {m['scenario']}: a whole tick {m['whole_tick_us']:.0f} µs at "
            f"{m['ticks_per_simulated_s']:.0f} ticks per simulated second: "
            f"{m['realtime_factor']:.0f}× real time; at 10 ticks per simulated second "
            f"(a 10 Hz simulator's rate) the same tick would give "
            f"{m['realtime_factor_at_10hz']:.0f}×"
        )
    if "run_s" in result:
        each = ", ".join(f"{t:.1f}" for t in result["run_all_s"])
        typer.echo(f"default cocarry run: {result['run_s']:.1f} s (median of {each})")
    host = result["host"]
    typer.echo(
        f"this host against the reference host (a fixed workload, {host['reference_us']:.0f} µs "
        "there, timed around each stage; > 1: slower):"
    )
    typer.echo(
        "  " + ", ".join(f"{stage} {s['factor']:.2f}×" for stage, s in host["stages"].items())
    )
    typer.echo(
        "budgets (limits on the reference host; judged on this host's figure over its factor):"
    )
    for key, b in result["budgets"].items():
        mark = {True: "met", False: "NOT met", None: "not measured (--full)"}[b["met"]]
        value = "—" if b["value"] is None else f"{b['value']:.3g}"
        judged = ""
        if b["value"] is not None and b["host_factor"] is not None:
            judged = f", {b['on_reference']:.3g} on the reference"
        typer.echo(f"  {key:32s} {value:>8} here{judged} (limit {b['limit']:g}): {mark}")
    if plot is not None:
        typer.echo(f"scaling figure: {plot}")
