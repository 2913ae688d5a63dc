"""The protocol's figures: the paper's Fig. 4 and Fig. 5, trajectories and role timelines.

They read episode metrics and traces from disk only.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from cocarry.experiments.figures import draw_map
from cocarry.experiments.picture import ROLE_COLOURS
from cocarry.experiments.summary import ROLES, read_trace
from cocarry.files import staged

Traces = Mapping[tuple[str, str, int], Path]
VOLUNTEER_COLOURS = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02")


def save(fig: plt.Figure, path: Path, dpi: int = 110) -> None:
    """Save through a temporary file, so a half-drawn figure never replaces a good one."""
    try:
        with staged(path, suffix=path.suffix) as tmp:
            fig.savefig(tmp, dpi=dpi)
    finally:
        plt.close(fig)


def _volunteers(episodes: Sequence[dict[str, Any]]) -> list[str]:
    return sorted({e["human"] for e in episodes})


def roles_figure(episodes: Sequence[dict[str, Any]], path: Path) -> None:
    """Fig. 4: the share of each role detected per volunteer, map 3 beside map 4."""
    people = _volunteers(episodes)
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for ax, scenario, title in (
        (axes[0], "paper3", "map 3 (buttons disabled)"),
        (axes[1], "paper4", "map 4 (buttons enabled)"),
    ):
        bottom = np.zeros(len(people))
        for role in ROLES:
            share = (
                np.array(
                    [
                        np.mean(
                            [
                                e["roles"][role]
                                for e in episodes
                                if e["scenario"] == scenario and e["human"] == h
                            ]
                            or [0.0]
                        )
                        for h in people
                    ]
                )
                * 100
            )
            bars = ax.bar(
                people,
                share,
                bottom=bottom,
                color=ROLE_COLOURS[role],
                label=role,
                edgecolor="white",
            )
            for bar, value, base in zip(bars, share, bottom, strict=True):
                if value >= 6:
                    ax.text(
                        bar.get_x() + bar.get_width() / 2,
                        base + value / 2,
                        f"{value:.0f}%",
                        ha="center",
                        va="center",
                        fontsize=8,
                        color="white",
                    )
            bottom += share
        ax.set_title(title)
        ax.set_ylim(0, 100)
    axes[0].set_ylabel("share of the episode (%)")
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, title="human role")
    fig.suptitle("Roles of the person detected by the robot (cf. the paper's Fig. 4)", fontsize=11)
    fig.tight_layout()
    save(fig, path)


def force_figure(episodes: Sequence[dict[str, Any]], traces: Traces, path: Path) -> None:
    """Fig. 5: the person's force over time per volunteer in map 3 and map 4, each on its
    own scale, with the moment the sign was seen."""
    people = _volunteers(episodes)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    for ax, scenario, title in (
        (axes[0], "paper3", "map 3 (buttons disabled)"),
        (axes[1], "paper4", "map 4 (buttons enabled)"),
    ):
        for colour, human in zip(VOLUNTEER_COLOURS, people, strict=False):
            runs = sorted(
                (e for e in episodes if e["scenario"] == scenario and e["human"] == human),
                key=lambda e: e["seed"],
            )
            if not runs:
                continue
            e = runs[0]
            trace = read_trace(traces[(scenario, human, e["seed"])])
            ax.plot(
                trace["t"],
                trace["human_force_N"],
                color=colour,
                lw=1.0,
                label=f"{human} (seed {e['seed']})",
            )
            if e.get("sign_seen_s") is not None:
                ax.axvline(e["sign_seen_s"], color=colour, ls="--", lw=0.8)
        ax.set_title(title)
        ax.set_xlabel("time (s)")
        ax.set_ylabel("|f_h| (N)")
        ax.grid(alpha=0.3)
    axes[0].plot([], [], color="grey", ls="--", lw=0.8, label="sign seen")
    axes[0].legend(fontsize=8)
    fig.suptitle(
        "The person's force (cf. the paper's Fig. 5; note the different scales)", fontsize=11
    )
    fig.tight_layout()
    save(fig, path)


def trajectories_figure(episodes: Sequence[dict[str, Any]], traces: Traces, path: Path) -> None:
    """The bar's midpoint in every experiment, each volunteer's first seed, on its map."""
    from cocarry.scenarios.loader import load_scenario

    scenarios = sorted({e["scenario"] for e in episodes})
    people = _volunteers(episodes)
    cols = min(3, len(scenarios))
    rows = int(np.ceil(len(scenarios) / cols))
    fig, axes = plt.subplots(
        rows, cols, figsize=(5 * cols, 3.7 * rows + 0.8), squeeze=False, layout="constrained"
    )
    seeds = set()
    for ax, scenario in zip(axes.ravel(), scenarios, strict=False):
        draw_map(ax, load_scenario(scenario))
        for colour, human in zip(VOLUNTEER_COLOURS, people, strict=False):
            runs = sorted(
                (e for e in episodes if e["scenario"] == scenario and e["human"] == human),
                key=lambda e: e["seed"],
            )
            if runs:
                seeds.add(runs[0]["seed"])
                trace = read_trace(traces[(scenario, human, runs[0]["seed"])])
                ax.plot(trace["c_x"], trace["c_y"], color=colour, lw=1.4, label=human)
        ax.set_title(scenario, fontsize=10)
        ax.label_outer()  # axis names on the outer panels only
    for ax in axes.ravel()[len(scenarios) :]:
        ax.axis("off")
    handles = [
        matplotlib.lines.Line2D([], [], color=c, lw=1.4, label=h)
        for c, h in zip(VOLUNTEER_COLOURS, people, strict=False)
    ]
    fig.legend(handles=handles, loc="outside lower center", ncols=len(people), fontsize=9)
    which = ", ".join(f"seed {k}" for k in sorted(seeds))
    fig.suptitle(f"Path of the bar's midpoint in each experiment (each volunteer's {which})")
    save(fig, path, dpi=90)


def role_timelines(episodes: Sequence[dict[str, Any]], traces: Traces, path: Path) -> None:
    """The person's role over time in each experiment, one band per volunteer (first seed)."""
    pairs = sorted({(e["scenario"], e["human"]) for e in episodes})
    colour_index = {r: i for i, r in enumerate(ROLES)}
    fig, ax = plt.subplots(figsize=(10, 0.38 * len(pairs) + 1.2))
    cmap = matplotlib.colors.ListedColormap([ROLE_COLOURS[r] for r in ROLES])
    t_max = 0.0
    for row, (scenario, human) in enumerate(pairs):
        runs = sorted(
            (e for e in episodes if e["scenario"] == scenario and e["human"] == human),
            key=lambda e: e["seed"],
        )
        trace = read_trace(traces[(scenario, human, runs[0]["seed"])])
        codes = np.array([[colour_index[r] for r in trace["role_human"]]])
        t = trace["t"]
        t_max = max(t_max, float(t[-1]))
        ax.imshow(
            codes,
            aspect="auto",
            cmap=cmap,
            vmin=-0.5,
            vmax=len(ROLES) - 0.5,
            extent=(0, float(t[-1]), row + 0.9, row + 0.1),
            interpolation="nearest",
        )
    ax.set_xlim(0, t_max)
    ax.set_ylim(len(pairs), 0)
    ax.set_yticks([i + 0.5 for i in range(len(pairs))])
    ax.set_yticklabels([f"{s} · {h}" for s, h in pairs], fontsize=8)
    ax.set_xlabel("time (s)")
    handles = [matplotlib.patches.Patch(color=ROLE_COLOURS[r], label=r) for r in ROLES]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    ax.set_title("The person's role over time", fontsize=11)
    fig.tight_layout()
    save(fig, path)


def traces_of(episodes: Sequence[dict[str, Any]], folders: Sequence[Path]) -> dict:
    """Where each episode's trace is, by (scenario, human, seed)."""
    return {
        (e["scenario"], e["human"], e["seed"]): folder
        for e, folder in zip(episodes, folders, strict=True)
    }


FIGURES = {  # the run's figures, each drawn from (episodes, traces, path)
    "roles_map3_vs_map4.png": lambda episodes, traces, path: roles_figure(episodes, path),
    "force_map3_vs_map4.png": force_figure,
    "trajectories.png": trajectories_figure,
    "role_timelines.png": role_timelines,
}
