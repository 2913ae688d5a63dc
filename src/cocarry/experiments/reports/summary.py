"""What a protocol run adds up to: aggregates, the paper's figures, and the report.

Everything here reads the results on disk (``episode.json`` and the trace of each
episode), never the running simulation.
"""

from __future__ import annotations

import csv
import functools
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cocarry.types import Role

ROLES = [r.value for r in Role]
NUMERIC = (
    "time_s",
    "path_length_m",
    "collisions",
    "min_clearance_m",
    "human_effort_Ns",
    "mean_human_force_N",
    "peak_human_force_N",
    "human_positive_work_J",
    "human_negative_work_J",
    "mean_bar_force_N",
    "peak_bar_force_N",
    "rms_jerk_mps3",
    "role_switches",
    "mean_role_dwell_s",
    "button_presses",
    "replans",
)


def _stats(values: Sequence[float]) -> dict[str, float]:
    a = np.asarray([v for v in values if v is not None], dtype=float)
    if a.size == 0:
        return {"mean": math.nan, "std": math.nan, "min": math.nan, "max": math.nan, "n": 0}
    return {
        "mean": float(a.mean()),
        "std": float(a.std()),
        "min": float(a.min()),
        "max": float(a.max()),
        "n": int(a.size),
    }


def aggregate(episodes: Sequence[dict[str, Any]], keys: Sequence[str]) -> dict[str, Any]:
    """Mean, spread and range of each metric, grouped by the ``keys`` of the episodes."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for e in episodes:
        groups.setdefault("/".join(str(e[k]) for k in keys), []).append(e)
    out = {}
    for name, members in sorted(groups.items()):
        entry = {m: _stats([e[m] for e in members]) for m in NUMERIC}
        entry["success_rate"] = float(np.mean([e["success"] for e in members]))
        entry["roles"] = {r: _stats([e["roles"][r] for e in members]) for r in ROLES}
        entry["episodes"] = len(members)
        out[name] = entry
    return out


def paper_checks(episodes: Sequence[dict[str, Any]]) -> list[dict[str, Any]]:
    """The paper's claims of Section VII-B beside the measured numbers."""

    def share(scenario: str, roles: Sequence[str]) -> float:
        eps = [e for e in episodes if e["scenario"] == scenario]
        return float(np.mean([sum(e["roles"][r] for r in roles) for e in eps])) if eps else math.nan

    def mean_of(scenario: str, metric: str) -> float:
        eps = [e for e in episodes if e["scenario"] == scenario]
        return float(np.mean([e[metric] for e in eps])) if eps else math.nan

    a3, a4 = (
        share("paper3", ("adversarial", "neutral")),
        share("paper4", ("adversarial", "neutral")),
    )
    c3, c4 = (
        share("paper3", ("collaborative", "master")),
        share("paper4", ("collaborative", "master")),
    )
    f3, f4 = mean_of("paper3", "mean_human_force_N"), mean_of("paper4", "mean_human_force_N")
    p3, p4 = mean_of("paper3", "peak_human_force_N"), mean_of("paper4", "peak_human_force_N")
    all_success = all(e["success"] for e in episodes)
    return [
        {
            "claim": "Without buttons (map 3) the person is read as adversarial or neutral more "
            "than with them (map 4)",
            "measured": f"adversarial + neutral: map 3 {a3:.0%}, map 4 {a4:.0%}",
            "holds": a3 > a4,
        },
        {
            "claim": "With buttons (map 4) the person is mostly collaborative (or master)",
            "measured": f"collaborative + master: map 4 {c4:.0%}, map 3 {c3:.0%}",
            "holds": c4 > c3 and c4 > 0.5,
        },
        {
            "claim": "Without buttons the person needs much more force (Fig. 5, note the scales)",
            "measured": f"mean force: map 3 {f3:.1f} N, map 4 {f4:.1f} N; "
            f"peak: map 3 {p3:.0f} N, map 4 {p4:.0f} N",
            "holds": f3 > 1.5 * f4 and p3 > 1.5 * p4,
        },
        {
            "claim": "Every experiment is completed (goal reached without collision in time)",
            "measured": f"{sum(e['success'] for e in episodes)} of {len(episodes)} episodes",
            "holds": all_success,
        },
    ]


def metrics_csv(episodes: Sequence[dict[str, Any]]) -> bytes:
    fields = [
        "scenario",
        "human",
        "seed",
        "success",
        "end_reason",
        *NUMERIC,
        *[f"role_{r}" for r in ROLES],
        "press_to_replan_s",
        "sign_seen_s",
        # beyond the paper's rooms (docs/stress.md): why it failed, and how it got on
        "failure",
        "time_stuck_s",
        "recoveries",
        "formation_switches",
    ]
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=fields, lineterminator="\n", extrasaction="ignore")
    writer.writeheader()
    for e in episodes:
        row = dict(e)
        row.update({f"role_{r}": e["roles"][r] for r in ROLES})
        writer.writerow(row)
    return buffer.getvalue().encode("utf-8")


def read_trace(folder: Path) -> dict[str, np.ndarray]:
    """The columns of an episode's trace that the figures need, from its ``trace.npz``
    or else its ``trace.csv`` (read once per folder: several figures draw the same
    episode)."""
    return _read_trace(str(folder))


_FIGURE_COLUMNS = ("t", "c_x", "c_y", "human_force_N", "role_human")


@functools.lru_cache(maxsize=64)
def _read_trace(folder: str) -> dict[str, np.ndarray]:
    from cocarry.experiments.episode.trace import read_npz

    wanted = _FIGURE_COLUMNS
    archive = Path(folder) / "trace.npz"
    if archive.is_file():
        columns = read_npz(archive, wanted)
        return {n: v if n == "role_human" else v.astype(float) for n, v in columns.items()}
    with (Path(folder) / "trace.csv").open() as f:
        reader = csv.reader(f)
        header = next(reader)
        at = [header.index(name) for name in wanted]
        columns = list(zip(*([row[i] for i in at] for row in reader), strict=True)) or [()] * 5
    out = {}
    for name, values in zip(wanted, columns, strict=True):
        out[name] = np.array(values) if name == "role_human" else np.array(values, dtype=float)
    return out
