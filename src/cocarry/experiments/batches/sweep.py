"""Parameter sweeps: one scenario over a grid of parameter values, a table and a plot."""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cocarry.experiments.batches.protocol import run_specs
from cocarry.experiments.batches.specs import EpisodeSpec, Progress, ProtocolError
from cocarry.files import claim_folder, write_atomic
from cocarry.yamlfiles import StrictLoader

PLOTTED = ("success", "time_s", "mean_human_force_N", "human_effort_Ns")
# each plotted metric's panel title and y axis (with its unit)
LABELS = {
    "success": ("success rate", "runs that succeeded (%)"),
    "time_s": ("time to the goal", "time (s)"),
    "mean_human_force_N": ("the person's mean force", "mean |f_h| (N)"),
    "human_effort_Ns": ("the person's effort", "∫|f_h| dt (N·s)"),
}


def parse_set(text: str) -> tuple[str, list[Any]]:
    """``PATH=V1,V2,...`` to ``(path, values)``; values are read as YAML scalars, as the
    scenario files read them (``6e1`` is a number there too)."""
    if "=" not in text:
        raise ProtocolError(f"--set {text!r}: expected PATH=V1,V2,..., e.g. awareness.w_h=0.5,1,2")
    path, _, values = text.partition("=")
    path = path.strip()
    if not path or not values.strip():
        raise ProtocolError(f"--set {text!r}: expected PATH=V1,V2,...")
    parsed = []
    for raw in values.split(","):
        try:
            value = yaml.load(raw.strip(), Loader=StrictLoader)  # 6e1 a number, as in files
        except yaml.YAMLError:
            raise ProtocolError(f"--set {path}: cannot read the value {raw!r}") from None
        if isinstance(value, float) and not math.isfinite(value):
            raise ProtocolError(f"--set {path}: values must be finite, got {raw!r}")
        parsed.append(value)
    return path, parsed


def sweep_specs(
    scenario: str, sets: Sequence[tuple[str, list[Any]]], human: str, seeds: int
) -> list[EpisodeSpec]:
    """Every combination of the swept values × seeds, each validated up front."""
    from cocarry.experiments.batches.protocol import _load

    if seeds < 1:
        raise ProtocolError(f"--seeds must be at least 1, got {seeds}")
    paths = [p for p, _ in sets]
    if len(set(paths)) != len(paths):
        raise ProtocolError("--set names the same parameter twice")
    specs = []
    for combo in itertools.product(*(values for _, values in sets)):
        overrides = tuple(zip(paths, combo, strict=True))
        _load(scenario, overrides)  # fails here, naming the path, on a bad one
        label = "_".join(f"{p}={v}" for p, v in overrides).replace("/", "_").replace("..", "_")
        specs += [
            EpisodeSpec(scenario, human, k, overrides, f"runs/{label}/seed{k}")
            for k in range(seeds)
        ]
    return specs


def run_sweep(
    scenario: str,
    sets: Sequence[tuple[str, list[Any]]],
    out: Path,
    human: str = "volunteer1",
    seeds: int = 1,
    jobs: int = 1,
    progress: Progress | None = None,
    traces: str = "npz",
) -> list[dict[str, Any]]:
    """Run the sweep and write ``sweep.csv``, ``sweep.json`` and ``sweep.png`` into ``out``
    (``traces``: each episode's trace files, ``--traces``)."""
    specs = sweep_specs(scenario, sets, human, seeds)
    claim_folder(out, ("sweep.csv", "sweep.json", "sweep.png"))
    metrics = run_specs(specs, out, jobs=jobs, progress=progress, pictures="none", traces=traces)
    paths = [p for p, _ in sets]
    rows = []
    for spec, m in zip(specs, metrics, strict=True):
        row = dict(spec.overrides)
        row.update(
            {
                "seed": spec.seed,
                **{
                    k: m[k]
                    for k in (
                        "success",
                        "end_reason",
                        "failure",
                        "time_s",
                        "collisions",
                        "mean_human_force_N",
                        "peak_human_force_N",
                        "human_effort_Ns",
                    )
                },
            }
        )
        row.update({f"role_{r}": v for r, v in m["roles"].items()})
        row["folder"] = spec.folder
        rows.append(row)
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    write_atomic(out / "sweep.csv", buffer.getvalue().encode("utf-8"))
    write_atomic(
        out / "sweep.json",
        (
            json.dumps(
                {"scenario": scenario, "human": human, "parameters": paths, "rows": rows},
                indent=2,
                default=str,
            )
            + "\n"
        ).encode("utf-8"),
    )
    _plot(rows, paths, out / "sweep.png", scenario)
    return rows


def _plot(rows: list[dict[str, Any]], paths: list[str], path: Path, scenario: str) -> None:
    """Each metric against the first swept parameter: the mean over seeds, and a band of
    one standard deviation across them. A numeric parameter is drawn to scale (a log
    axis when its values are all positive and span more than a factor of 4)."""
    from cocarry.experiments.reports.figures import plt
    from cocarry.experiments.reports.figures import save_figure as save

    first = paths[0]
    others = paths[1:]
    fig, axes = plt.subplots(1, len(PLOTTED), figsize=(4 * len(PLOTTED), 3.6), squeeze=False)
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for row in rows:
        groups.setdefault(tuple(row[p] for p in others), []).append(row)
    values = {row[first] for row in rows}
    numeric = all(isinstance(v, int | float) and not isinstance(v, bool) for v in values)
    log = numeric and min(values) > 0 and max(values) / min(values) > 4
    seeds = max(len([r for r in rows if r[first] == v]) for v in values) // max(1, len(groups))
    for ax, metric in zip(axes[0], PLOTTED, strict=True):
        for key, members in groups.items():
            xs = sorted({m[first] for m in members}, key=lambda v: (str(type(v)), v))
            scale = 100.0 if metric == "success" else 1.0  # a share, in per cent
            samples = [[scale * float(m[metric]) for m in members if m[first] == x] for x in xs]
            means = np.array([np.mean(s) for s in samples])
            spread = np.array([np.std(s) for s in samples])
            at = xs if numeric else [str(x) for x in xs]
            label = ", ".join(f"{p}={v}" for p, v in zip(others, key, strict=True)) or None
            (line,) = ax.plot(at, means, marker="o", label=label)
            if seeds > 1:
                ax.fill_between(at, means - spread, means + spread, alpha=0.2, lw=0,
                                color=line.get_color())  # fmt: skip
        if log:
            ax.set_xscale("log")
        if numeric:
            ax.set_xticks(sorted(values), [f"{v:g}" for v in sorted(values)])
            ax.minorticks_off()
        ax.set_xlabel(first)
        title, y_name = LABELS[metric]
        ax.set_title(title)
        ax.set_ylabel(y_name)
        if metric == "success":
            ax.set_ylim(-5, 105)
        ax.grid(alpha=0.3)
    if others:
        axes[0][-1].legend()
    band = f"; mean of {seeds} seeds, band: ± one standard deviation" if seeds > 1 else ""
    fig.suptitle(f"{scenario}: sweep of {', '.join(paths)}{band}")
    fig.tight_layout()
    save(fig, path)
