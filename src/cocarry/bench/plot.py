"""The scaling figure of ``cocarry bench --plot``."""

from __future__ import annotations

from pathlib import Path
from typing import Any


def plot_scaling(result: dict[str, Any], path: Path) -> None:
    """Cycle time against obstacles, plan time against cells, real-time factor per scenario."""
    from cocarry.experiments.reports.figures import plt, save_figure

    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    ax = axes[0]
    n = [c["obstacles"] for c in result["cycle"]]
    ax.plot(n, [c["median_us"] for c in result["cycle"]], "o-", label="median")
    ax.plot(n, [c["p99_us"] for c in result["cycle"]], "s--", label="p99")
    ax.axhline(25, color="tab:blue", lw=0.8, ls=":", label="budget: median 25 µs")
    ax.axhline(150, color="tab:orange", lw=0.8, ls=":", label="budget: p99 150 µs")
    ax.set(
        xscale="log", yscale="log", xlabel="polygon obstacles in the map", ylabel="time a tick (µs)"
    )
    ax.set_title("PIACycle.step (no replanning; quietest block)")
    ax.legend()
    ax = axes[1]
    cells = [p["cells"] for p in result["planner"]]
    ax.plot(cells, [p["query_ms"] for p in result["planner"]], "o-", label="query (the route)")
    ax.plot(
        cells,
        [p.get("field_ms", p["query_ms"]) for p in result["planner"]],
        "^-.",
        label="every cell's cost-to-go",
    )
    ax.plot(cells, [p["setup_s"] * 1e3 for p in result["planner"]], "s--", label="set-up")
    for p in result["planner"]:
        ax.annotate(
            p["grid"],
            (p["cells"], p["query_ms"]),
            fontsize=7,
            xytext=(3, -10),
            textcoords="offset points",
        )
    ax.set(xscale="log", yscale="log", xlabel="grid cells (5 cm)", ylabel="time (ms)")
    ax.set_title("global plan (8-connected, from the goal)")
    ax.legend()
    ax = axes[2]
    sims = result["simulation"]
    ax.bar([m["scenario"] for m in sims], [m["realtime_factor"] for m in sims], color="tab:green",
           label="fastest run, this host")  # fmt: skip
    ax.axhline(200, color="black", lw=0.8, ls=":", label="budget: 200× (on the reference host)")
    ax.set(ylim=(0, 1.15 * max([200.0, *(m["realtime_factor"] for m in sims)])))
    ax.set(ylabel="real-time factor (simulated s per wall s)")
    ax.set_title("simulation, volunteer1")
    ax.legend()
    fig.suptitle("cocarry bench: how the costs grow")
    fig.tight_layout()
    save_figure(fig, path, dpi=120)
