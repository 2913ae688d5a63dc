"""The protocol's figures: the paper's Fig. 4 and Fig. 5, trajectories and role timelines.

They read episode metrics and traces from disk only, and are drawn with Pillow
(:mod:`.charts`, :mod:`.picture`): no matplotlib import (0.8 s a process), about 0.1 s a
figure, so the run's last seconds are not spent drawing.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cocarry.experiments.reports.charts import Chart
from cocarry.experiments.reports.drawing import SUPERSAMPLE, Drawing, sheet
from cocarry.experiments.reports.picture import ROLE_COLOURS, Canvas, draw_map
from cocarry.experiments.reports.summary import ROLES, read_trace
from cocarry.files import staged

Traces = Mapping[tuple[str, str, int], Path]
VOLUNTEER_COLOURS = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02")
PAPER_MAPS = (("paper3", "map 3 (buttons disabled)"), ("paper4", "map 4 (buttons enabled)"))
SEEN = "sign seen (dashed, in the volunteer's colour)"


def save(drawing: Drawing, path: Path) -> None:
    """Save through a temporary file, so a half-drawn figure never replaces a good one."""
    with staged(path, suffix=path.suffix) as tmp:
        drawing.save(tmp)


def _volunteers(episodes: Sequence[dict[str, Any]]) -> list[str]:
    return sorted({e["human"] for e in episodes})


def _first_seed(episodes: Sequence[dict[str, Any]], scenario: str, human: str) -> dict | None:
    runs = [e for e in episodes if e["scenario"] == scenario and e["human"] == human]
    return min(runs, key=lambda e: e["seed"]) if runs else None


def roles_figure(episodes: Sequence[dict[str, Any]], path: Path) -> None:
    """Fig. 4: the share of each role detected per volunteer, map 3 beside map 4."""
    people = _volunteers(episodes)
    x_range = (-0.5, len(people) - 0.5)
    panels = []
    for k, (scenario, title) in enumerate(PAPER_MAPS):
        last = k == len(PAPER_MAPS) - 1
        chart = Chart(x_range, (0, 100), (400, 300), title, left=70 if k == 0 else 20,
                      legend_px=140 if last else 0, bottom=26)  # fmt: skip
        chart.axes(
            y_name="share of the episode (%)" if k == 0 else "",
            x_ticks=[(i, h) for i, h in enumerate(people)],
            y_labels=k == 0,
        )
        for i, human in enumerate(people):
            bottom = 0.0
            for role in ROLES:
                runs = [e["roles"][role] for e in episodes
                        if e["scenario"] == scenario and e["human"] == human]  # fmt: skip
                share = float(np.mean(runs)) * 100 if runs else 0.0
                chart.bar(i, 0.8, bottom, share, ROLE_COLOURS[role])
                chart.mark(role)
                if share >= 6:
                    chart.text(chart.px(i, bottom + share / 2), f"{share:.0f}%", "white", 11,
                               anchor="mm")  # fmt: skip
                bottom += share
        chart.frame()
        if last:
            chart.legend([("bar", ROLE_COLOURS[r], r) for r in ROLES], title="human role")
        panels.append(chart)
    title = "Roles of the person detected by the robot (cf. the paper's Fig. 4)"
    save(sheet(panels, len(panels), title), path)


def force_figure(episodes: Sequence[dict[str, Any]], traces: Traces, path: Path) -> None:
    """Fig. 5: the person's force over time per volunteer in map 3 and map 4, each on its
    own scale, with the moment the sign was seen."""
    people = _volunteers(episodes)
    panels, legend = [], {}
    for scenario, title in PAPER_MAPS:
        lines, seen = [], []
        for colour, human in zip(VOLUNTEER_COLOURS, people, strict=False):
            e = _first_seed(episodes, scenario, human)
            if e is None:
                continue
            trace = read_trace(traces[(scenario, human, e["seed"])])
            lines.append(
                (colour, f"{human} (seed {e['seed']})", trace["t"], trace["human_force_N"])
            )
            if e.get("sign_seen_s") is not None:
                seen.append((colour, e["sign_seen_s"]))
        t_end = max((float(t[-1]) for _, _, t, _ in lines if len(t)), default=1.0)
        f_top = max((float(np.max(f)) for *_, f in lines if len(f)), default=1.0)
        chart = Chart((0.0, t_end), (0.0, 1.05 * f_top or 1.0), (460, 300), title, left=70)
        chart.axes("time (s)", "the person's force on the bar (N)")
        for colour, at in seen:
            chart.vline(at, colour)
            chart.mark(SEEN)
        for colour, label, t, force in lines:
            chart.line(np.column_stack([t, force]), colour, width=1.0)
            chart.mark(label)
        chart.frame()
        for colour, label, *_ in lines:
            legend.setdefault(label, ("line", colour, label))
        if seen:
            legend.setdefault(SEEN, ("dash", "#808080", SEEN))
        panels.append(chart)
    title = "The person's force (cf. the paper's Fig. 5; note the different scales)"
    save(sheet(panels, len(panels), title, list(legend.values())), path)


def trajectories_figure(episodes: Sequence[dict[str, Any]], traces: Traces, path: Path) -> None:
    """The bar's midpoint in every experiment, each volunteer's first seed, on its map."""
    from cocarry.scenarios.loader import load_scenario

    scenarios = sorted({e["scenario"] for e in episodes})
    people = _volunteers(episodes)
    seeds, panels, drawn = set(), [], {}
    for scenario in scenarios:
        loaded = load_scenario(scenario)
        canvas = Canvas(loaded.scenario.bounds(), plot_px=380, legend_px=0, title_lines=1)
        canvas.axes()
        for entry in draw_map(canvas, loaded):
            drawn.setdefault(entry[2], entry)
        for colour, human in zip(VOLUNTEER_COLOURS, people, strict=False):
            e = _first_seed(episodes, scenario, human)
            if e is not None:
                seeds.add(e["seed"])
                trace = read_trace(traces[(scenario, human, e["seed"])])
                canvas.line(np.column_stack([trace["c_x"], trace["c_y"]]), colour, width=1.4)
                canvas.mark(human)
        centre = (canvas.plot[0] + canvas.plot[2]) / 2
        canvas.text((centre, SUPERSAMPLE * 8), scenario, size=11, anchor="ma")
        panels.append(canvas)
    legend = [("line", c, h) for c, h in zip(VOLUNTEER_COLOURS, people, strict=False)]
    legend += list(drawn.values())
    which = ", ".join(f"seed {k}" for k in sorted(seeds))
    title = f"Path of the bar's midpoint in each experiment (each volunteer's {which})"
    save(sheet(panels, min(3, len(panels)), title, legend), path)


def role_timelines(episodes: Sequence[dict[str, Any]], traces: Traces, path: Path) -> None:
    """The person's role over time in each experiment, one band per volunteer (first seed)."""
    pairs = sorted({(e["scenario"], e["human"]) for e in episodes})
    bands, seeds = [], set()
    for scenario, human in pairs:
        e = _first_seed(episodes, scenario, human)
        seeds.add(e["seed"])
        trace = read_trace(traces[(scenario, human, e["seed"])])
        bands.append((trace["t"], trace["role_human"]))
    t_max = max((float(t[-1]) for t, _ in bands if len(t)), default=1.0)
    which = ", ".join(f"seed {k}" for k in sorted(seeds))
    title = f"The person's role over time (each volunteer's {which})"
    chart = Chart((0.0, t_max), (len(pairs), 0), (760, 22 * len(pairs)), title, left=170,
                  legend_px=130)  # fmt: skip
    chart.axes("time (s)", y_ticks=[(i + 0.5, f"{s} · {h}") for i, (s, h) in enumerate(pairs)])
    for row, (t, roles) in enumerate(bands):
        for first, last in _runs(roles):
            end = t[last + 1] if last + 1 < len(t) else t[last]
            chart.span(
                float(t[first]), float(end), row + 0.1, row + 0.9, ROLE_COLOURS[roles[first]]
            )
            chart.mark(str(roles[first]))
    chart.frame()
    chart.legend([("bar", ROLE_COLOURS[r], r) for r in ROLES])
    save(chart, path)


def _runs(values: Sequence[str]) -> list[tuple[int, int]]:
    """The stretches of equal values, as (first, last) indices."""
    runs, first = [], 0
    for i in range(1, len(values) + 1):
        if i == len(values) or values[i] != values[first]:
            runs.append((first, i - 1))
            first = i
    return runs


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
