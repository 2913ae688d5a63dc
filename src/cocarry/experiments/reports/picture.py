"""An episode's picture, ``trajectory.png``, drawn with Pillow (:mod:`.drawing`): a
twentieth of matplotlib's cost (no 0.8 s import, about 0.05 s a picture), so every
episode of a run can have one.

It draws what one episode needs: the map, what only the person knows, the routes, the
pair over time coloured by the person's role, the button presses and any contact, a
legend of what occurs, and a title that says how it ended and why. The map
(:class:`Canvas`, :func:`draw_map`) also serves the run's ``trajectories.png``
(:mod:`cocarry.experiments.reports.run_figures`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from cocarry.events import EventKind, parse_all
from cocarry.experiments.reports.drawing import SUPERSAMPLE, Drawing, rgba
from cocarry.types import Role

if TYPE_CHECKING:
    from cocarry.experiments.episode.result import EpisodeResult
    from cocarry.scenarios.loader import LoadedScenario

ROLE_COLOURS = {
    Role.MASTER.value: "#7b3294",
    Role.SLAVE.value: "#1f78b4",
    Role.COLLABORATIVE.value: "#33a02c",
    Role.NEUTRAL.value: "#9e9e9e",
    Role.ADVERSARIAL.value: "#e31a1c",
}
ROUTE, ROBOT, PERSON, PRESS, CONTACT = "#1f78b4", "#000000", "#b15928", "#ff7f00", "#ff0000"


class Canvas(Drawing):
    """A map in metres drawn into pixels: a plot area with metre ticks, a title above and
    room for a legend on the right."""

    def __init__(
        self,
        bounds: tuple[float, float, float, float],
        plot_px: int = 760,
        legend_px: int = 240,
        title_lines: int = 2,
    ):
        x0, y0, x1, y1 = bounds
        self.x0, self.y1 = x0 - 0.2, y1 + 0.2
        span_x, span_y = (x1 - x0) + 0.4, (y1 - y0) + 0.4
        k = SUPERSAMPLE
        self.px_per_m = k * plot_px / max(span_x, span_y)
        self.left, self.top = k * 56, k * (14 + 18 * title_lines)
        plot_w, plot_h = round(span_x * self.px_per_m), round(span_y * self.px_per_m)
        self.legend_x = self.left + plot_w + k * 16
        super().__init__((self.legend_x + k * legend_px, self.top + plot_h + k * 44))
        self.plot = (self.left, self.top, self.left + plot_w, self.top + plot_h)

    def px(self, x: float, y: float) -> tuple[float, float]:
        return (
            self.left + (x - self.x0) * self.px_per_m,
            self.top + (self.y1 - y) * self.px_per_m,
        )

    def circle(self, centre, radius_m: float, outline, width: float = 1.0, fill=None) -> None:
        cx, cy = self.px(*centre)
        r = radius_m * self.px_per_m
        self.draw.ellipse(
            (cx - r, cy - r, cx + r, cy + r), fill=fill, outline=outline, width=self.w(width)
        )

    def marker(self, centre, shape: str, colour, size: float = 10.0) -> None:
        """A marker of ``size`` pixels: ``^`` triangle, ``*`` star, ``P`` plus, ``X`` cross."""
        self.marker_px(self.px(*centre), shape, colour, size)

    def label(self, centre, text: str, colour="#000000", size: int = 10, dx=8, dy=-14) -> None:
        """Text beside a point of the map, ``dx``, ``dy`` pixels off."""
        x, y = self.px(*centre)
        self.text((x + SUPERSAMPLE * dx, y + SUPERSAMPLE * dy), text, colour, size)

    def axes(self) -> None:
        """The plot's frame, a tick every metre (every 5 or 10 on large maps), axis names."""
        x0, y0, x1, y1 = self.plot
        self.draw.rectangle(self.plot, outline=(0, 0, 0, 255), width=SUPERSAMPLE)
        span = (x1 - x0) / self.px_per_m
        step = 1 if span <= 15 else 5 if span <= 60 else 10
        xs = np.arange(math.ceil(self.x0 / step) * step, self.x0 + span + 1e-9, step)
        for v in xs:
            px, _ = self.px(v, 0.0)
            self.draw.line([(px, y1), (px, y1 + SUPERSAMPLE * 5)], fill="black", width=2)
            self.text((px, y1 + SUPERSAMPLE * 7), f"{v:g}", size=10, anchor="ma")
        top = self.y1
        ys = np.arange(math.ceil((top - (y1 - y0) / self.px_per_m) / step) * step, top, step)
        for v in ys:
            _, py = self.px(0.0, v)
            self.draw.line([(x0 - SUPERSAMPLE * 5, py), (x0, py)], fill="black", width=2)
            self.text((x0 - SUPERSAMPLE * 7, py), f"{v:g}", size=10, anchor="rm")
        self.text(((x0 + x1) / 2, y1 + SUPERSAMPLE * 22), "x (m)", size=11, anchor="ma")
        self.text((SUPERSAMPLE * 6, (y0 + y1) / 2), "y (m)", size=11, anchor="lm")
        self.notes["axes"].append({"x": "x (m)", "y": "y (m)"})

    def legend(self, entries: Sequence[tuple[str, str, str]]) -> None:
        """Rows of (kind, colour, text) right of the map (:meth:`Drawing.legend_at`)."""
        self.legend_at(entries, self.legend_x, self.top)


OBSTACLE, SIGN, PASSAGE, GOAL = "#5f5f5f", "#d00000", "#ff7f00", "#ffd700"


def draw_map(canvas: Canvas, loaded: LoadedScenario) -> list[tuple[str, str, str]]:
    """Arena, obstacles, signs with their forbidden regions, passages and the goal; the
    legend entries of what it drew (each drawn mark noted under its entry's text)."""
    s = loaded.scenario
    x0, y0, x1, y1 = s.bounds()
    canvas.polygon([(x0, y0), (x1, y0), (x1, y1), (x0, y1)], outline="black", width=2)
    entries = []
    for poly in loaded.obstacles.polygons:
        canvas.polygon(poly.exterior.coords, fill=OBSTACLE, outline="black", width=0.8)
    if loaded.obstacles.polygons:
        entries.append(("bar", OBSTACLE, "obstacle"))
    for i, sign in enumerate(loaded.signs):
        canvas.polygon(sign.forbidden.exterior.coords, fill=rgba("#ff0000", 0.1))
        canvas.line(sign.forbidden.exterior.coords, SIGN, width=0.8, dash=5)
        canvas.circle(sign.position, sign.sight_range_m, outline=rgba(SIGN, 0.4), width=0.7)
        canvas.marker(sign.position, "^", SIGN, size=12)
        canvas.label(sign.position, f"sign {i + 1}", "#a00000", size=9)
    if loaded.signs:
        entries += [
            ("^", SIGN, "sign (only the person reads it)"),
            ("area", SIGN, "the region it closes"),
            ("ring", SIGN, "where it can be read"),
        ]
    for passage in loaded.passages:
        canvas.line(passage.region.exterior.coords, PASSAGE, width=1.2, dash=6)
    if loaded.passages:
        entries.append(("dash", PASSAGE, "narrow passage"))
    canvas.marker(s.goal, "*", GOAL, size=18)
    entries.append(("*", GOAL, "goal"))
    for _, _, text in entries:
        canvas.mark(text)
    return entries


def trajectory_picture(result: EpisodeResult, loaded: LoadedScenario, path: Path) -> None:
    """``trajectory.png``: map, routes and replans, the pair over time coloured by the
    person's role, the signs and where buttons were pressed; the title says how it ended."""
    canvas = Canvas(loaded.scenario.bounds())
    canvas.axes()
    map_entries = draw_map(canvas, loaded)
    for k, route in enumerate(result.routes):
        canvas.line(route["points"], rgba(ROUTE, 0.55), width=1.0, dash=0 if k == 0 else 6)
    trace = result.trace
    cx, cy = result.column("c_x"), result.column("c_y")
    roles = trace.column("role_human")
    running = [not f for f in trace.column("fault")]  # a safe stop's tick has no frame C
    for first, last in role_runs(roles, running):
        pts = np.column_stack([cx[first : last + 1], cy[first : last + 1]])
        canvas.line(pts, ROLE_COLOURS[roles[first]], width=3.0)
    canvas.line(np.column_stack([result.column("robot_x"), result.column("robot_y")]),
                rgba(ROBOT, 0.7), width=0.8)  # fmt: skip
    canvas.line(np.column_stack([result.column("human_x"), result.column("human_y")]),
                rgba(PERSON, 0.9), width=0.8, dash=3)  # fmt: skip
    t = result.column("t")
    g = loaded.cycle_params.geometry
    step = max(1, round(2.0 / max(t[1] - t[0], 1e-6))) if len(t) > 1 else 1
    for i in [*range(0, len(t), step), len(t) - 1]:
        row = trace[i]
        canvas.line([(row["grasp_x"], row["grasp_y"]), (row["handle_x"], row["handle_y"])],
                    rgba("#444444", 0.6), width=2.0)  # fmt: skip
        canvas.circle((row["robot_x"], row["robot_y"]), g.robot_radius_m, rgba(ROBOT, 0.6), 0.8)
        canvas.circle((row["human_x"], row["human_y"]), g.human_radius_m, rgba(PERSON, 0.6), 0.8)
    presses = []  # the rows where the robot answered a press, and its first answer
    for i, events in enumerate(trace.column("events")):
        found = [e for e in parse_all(events) if e.kind in _ANSWERS] if events else []
        if found:
            presses.append((trace[i], found[0].text))
    for row, text in presses:
        canvas.marker((row["c_x"], row["c_y"]), "P", PRESS, size=12)
        canvas.label((row["c_x"], row["c_y"]), f"{row['t']:.1f} s: {text.split(':')[0]}", size=9,
                     dy=4)  # fmt: skip
    for c in result.contacts:
        canvas.marker((c["x"], c["y"]), "X", CONTACT, size=11)
    occurring = [r for r in ROLE_COLOURS if r in set(roles)]
    entries = [("thick", ROLE_COLOURS[r], f"midpoint: person {r}") for r in occurring]
    entries += [("line", ROUTE, "route")] if result.routes else []
    entries += [("dash", ROUTE, "replans")] if len(result.routes) > 1 else []
    entries += [("line", ROBOT, "robot"), ("dash", PERSON, "person")]
    entries += [("pair", ROBOT, "the pair every 2 s")]
    entries += [("P", PRESS, "button press")] if presses else []
    entries += [("X", CONTACT, "contact")] if result.contacts else []
    for _, _, text in entries:
        canvas.mark(text)
    canvas.legend(entries + map_entries)
    m = result.metrics
    # a failure's reason goes on its own line (an arrival with a contact is a failure)
    ended = f"success ({m.get('end_reason', '')})" if m.get("success") else "failed"
    title = (
        f"{title_name(result.scenario, loaded.scenario.name)} · {result.human} · seed "
        f"{result.seed}: {ended} in {m.get('time_s', 0):.1f} s"
    )
    canvas.text((canvas.left, 6 * SUPERSAMPLE), title, size=13)
    canvas.notes["title"] = title
    if m.get("failure"):
        canvas.text((canvas.left, 24 * SUPERSAMPLE), f"why: {m['failure']}"[:140], "#b00000", 10)
    canvas.save(path)


_ANSWERS = (EventKind.ACCEPTED, EventKind.REJECTED)


def _short(scenario: str) -> str:
    """A scenario as a title names it: a built-in's id, a file's name (not its folders)."""
    return Path(scenario).name if scenario.endswith((".yaml", ".yml")) else scenario


def title_name(scenario: str, name: str) -> str:
    """A scenario in a title: its ``name:``, with the file it came from when the file's
    name is another (``corridor test (lab-3.yaml)``)."""
    short = _short(scenario)
    if not short.endswith((".yaml", ".yml")) or Path(short).stem == name:
        return name if short.endswith((".yaml", ".yml")) else short
    return f"{name} ({short})"


def role_runs(roles: Sequence[str], running: Sequence[bool]) -> list[tuple[int, int]]:
    """The stretches of the midpoint's path drawn in one colour, as (first, last) tick
    indices: the segment from tick i to i + 1 has tick i's role, and is drawn only when
    both ticks know frame C. Each stretch ends on the tick where the next begins."""
    runs: list[tuple[int, int]] = []
    first = None
    for i in range(len(roles) - 1):
        drawn = running[i] and running[i + 1]
        if first is not None and (not drawn or roles[i] != roles[first]):
            runs.append((first, i))
            first = None
        if drawn and first is None:
            first = i
    if first is not None:
        runs.append((first, len(roles) - 1))
    return runs
