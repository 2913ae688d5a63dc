"""Charts drawn with Pillow (:mod:`.drawing`): an x-y plot with its own scale on each
axis, for the run's figures (bars of role shares, forces over time, role timelines).

A :class:`Chart` is one panel: a title above, the plot area with ticks and a light grid,
axis names, and room for a legend on the right when asked. Panels are put side by side
with :func:`cocarry.experiments.reports.drawing.sheet`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from cocarry.experiments.reports.drawing import SUPERSAMPLE, TEXT_PX, Drawing

GRID = (0, 0, 0, 40)


def nice_ticks(low: float, high: float, most: int = 6) -> list[float]:
    """Round values from ``low`` to ``high``, at most ``most`` + 1 of them, a step of 1, 2,
    2.5 or 5 times a power of ten (0, 20, 40 … for 0 to 100)."""
    span = high - low
    if not span > 0 or not math.isfinite(span):
        return [low]
    raw = span / most
    power = 10.0 ** math.floor(math.log10(raw))
    step = next(m * power for m in (1, 2, 2.5, 5, 10) if m * power >= raw - 1e-12)
    first = math.ceil(low / step - 1e-9)
    return [k * step for k in range(first, math.floor(high / step + 1e-9) + 1)]


def tick_text(value: float) -> str:
    return f"{value:g}"


class Chart(Drawing):
    """One panel: ``x_range`` and ``y_range`` (data units; a reversed range turns the
    axis) drawn into a plot area of ``plot_size`` pixels, ``left`` pixels in from the
    panel's edge (room for the tick labels), with ``legend_px`` on the right and
    ``bottom`` below (room for the x ticks and the axis name)."""

    def __init__(
        self,
        x_range: tuple[float, float],
        y_range: tuple[float, float],
        plot_size: tuple[int, int] = (420, 300),
        title: str = "",
        left: int = 62,
        legend_px: int = 0,
        bottom: int = 52,
    ):
        k = SUPERSAMPLE
        self.x_range, self.y_range = _widened(x_range), _widened(y_range)
        top = k * (36 if title else 12)
        self.left = k * left
        width, height = k * plot_size[0], k * plot_size[1]
        self.legend_x = self.left + width + k * 12
        super().__init__((self.legend_x + k * legend_px, top + height + k * bottom))
        self.plot = (self.left, top, self.left + width, top + height)
        if title:
            size = TEXT_PX["panel"]
            self.text(((self.plot[0] + self.plot[2]) / 2, k * 10), title, size=size, anchor="ma")
            self.notes["title"] = title

    def px(self, x: float, y: float) -> tuple[float, float]:
        x0, y0, x1, y1 = self.plot
        (a, b), (c, d) = self.x_range, self.y_range
        return x0 + (x - a) / (b - a) * (x1 - x0), y1 - (y - c) / (d - c) * (y1 - y0)

    def axes(
        self,
        x_name: str = "",
        y_name: str = "",
        x_ticks: Sequence[tuple[float, str]] | None = None,
        y_ticks: Sequence[tuple[float, str]] | None = None,
        grid: bool = True,
        y_labels: bool = True,
    ) -> None:
        """Ticks (round numbers unless given as (value, label)), a light grid at them and
        the axis names; ``y_labels`` False leaves the y ticks unlabelled (a panel that
        shares its neighbour's scale). Draw the data next, then :meth:`frame`."""
        k = SUPERSAMPLE
        x0, y0, x1, y1 = self.plot
        xs = x_ticks if x_ticks is not None else _ticks(self.x_range)
        ys = y_ticks if y_ticks is not None else _ticks(self.y_range)
        for value, text in xs:
            px, _ = self.px(value, self.y_range[0])
            if grid and x_ticks is None:
                self.draw.line([(px, y0), (px, y1)], fill=GRID, width=1)
            self.draw.line([(px, y1), (px, y1 + k * 4)], fill="black", width=2)
            self.text((px, y1 + k * 6), text, size=TEXT_PX["tick"], anchor="ma")
        for value, text in ys:
            _, py = self.px(self.x_range[0], value)
            if grid and y_ticks is None:
                self.draw.line([(x0, py), (x1, py)], fill=GRID, width=1)
            self.draw.line([(x0 - k * 4, py), (x0, py)], fill="black", width=2)
            if y_labels:
                self.text((x0 - k * 6, py), text, size=TEXT_PX["tick"], anchor="rm")
        if x_name:
            self.text(((x0 + x1) / 2, y1 + k * 26), x_name, size=TEXT_PX["axis"], anchor="ma")
        if y_name:
            self.upright_text((k * 10, (y0 + y1) / 2), y_name, size=TEXT_PX["axis"])
        self.notes["axes"].append({
            "x": x_name, "y": y_name, "x_categories": x_ticks is not None,
            "y_categories": y_ticks is not None, "y_shared": not y_labels,
        })  # fmt: skip

    def frame(self) -> None:
        """The plot area's frame, over what is drawn in it."""
        self.draw.rectangle(self.plot, outline=(0, 0, 0, 255), width=SUPERSAMPLE)

    def bar(self, x: float, width: float, bottom: float, height: float, colour) -> None:
        """A bar centred on ``x``, from ``bottom`` to ``bottom + height``, edged white."""
        (ax, ay), (bx, by) = self.px(x - width / 2, bottom), self.px(x + width / 2, bottom + height)
        box = (min(ax, bx), min(ay, by), max(ax, bx), max(ay, by))
        self.draw.rectangle(box, fill=colour, outline="white", width=SUPERSAMPLE)

    def span(self, x0: float, x1: float, y0: float, y1: float, colour) -> None:
        """A filled box between two x and two y values."""
        (ax, ay), (bx, by) = self.px(x0, y0), self.px(x1, y1)
        self.draw.rectangle((min(ax, bx), min(ay, by), max(ax, bx), max(ay, by)), fill=colour)

    def vline(self, x: float, colour, width: float = 0.8, dash: float = 4.0) -> None:
        """A vertical line across the plot at ``x`` (dashed unless ``dash`` is 0)."""
        px, _ = self.px(x, self.y_range[0])
        self.line_px([(px, self.plot[3]), (px, self.plot[1])], colour, width, dash)

    def legend(self, entries: Sequence[tuple[str, str, str]], title: str | None = None,
               inside: bool = False) -> None:  # fmt: skip
        """Rows of (kind, colour, text): right of the plot, or ``inside`` its top right
        corner on white."""
        k, size = SUPERSAMPLE, TEXT_PX["legend"]
        if not inside:
            self.legend_at(entries, self.legend_x, self.plot[1], title, size=size)
            return
        wide = self.legend_width(entries, size)
        x, y = self.plot[2] - wide - k * 6, self.plot[1] + k * 8
        self.legend_at(entries, x, y, title, box=True, size=size)


def _widened(bounds: tuple[float, float]) -> tuple[float, float]:
    """A range of no width (an episode of one tick, a force of zero) made one unit wide."""
    low, high = bounds
    return (low, high) if high != low else (low, low + 1.0)


def _ticks(bounds: tuple[float, float]) -> list[tuple[float, str]]:
    low, high = min(bounds), max(bounds)
    return [(v, tick_text(v)) for v in nice_ticks(low, high)]
