"""Pictures drawn with Pillow: the primitives that an episode's map
(:class:`cocarry.experiments.reports.picture.Canvas`) and the run's charts
(:class:`cocarry.experiments.reports.charts.Chart`) share.

Everything is drawn at :data:`SUPERSAMPLE` times the size and scaled down when saved:
smooth lines without antialiasing. A :class:`Drawing` has a plot area (``plot``, in
pixels) and a place for data in it (:meth:`Drawing.px`, given by each kind); sizes in
the methods are in pixels of the saved picture.

One style for every figure, these and matplotlib's (:func:`cocarry.experiments.reports.
figures.use_style`): the font is DejaVu Sans (:data:`FONT_FILE`, the one matplotlib
ships), in the sizes of :data:`TEXT_PX`. Each drawing notes what it says (its title, its
axes' names, its legend) and which marks it drew (:attr:`Drawing.notes`), and the saved
PNG carries the notes as a text chunk (:data:`NOTES_KEY`): a test reads them back from
the file and checks that every mark drawn has its legend entry and every axis its unit.
"""

from __future__ import annotations

import functools
import itertools
import math
from collections.abc import Iterable, Sequence
from pathlib import Path

SUPERSAMPLE = 2
NOTES_KEY = "cocarry:figure"  # the PNG text chunk with a figure's notes (JSON)
# the text's sizes in pixels of the saved picture, for every figure
TEXT_PX = {"title": 14, "panel": 13, "axis": 13, "tick": 12, "legend": 12, "label": 10}


def _font_file() -> str | None:
    """DejaVu Sans, as matplotlib ships it (found without importing matplotlib), or None
    (Pillow's own font) where matplotlib is not installed."""
    import importlib.util
    import os

    spec = importlib.util.find_spec("matplotlib")
    if spec is None or not spec.submodule_search_locations:
        return None
    path = os.path.join(spec.submodule_search_locations[0], "mpl-data/fonts/ttf/DejaVuSans.ttf")
    return path if os.path.exists(path) else None


FONT_FILE = _font_file()


def rgba(colour: str, alpha: float = 1.0) -> tuple[int, int, int, int]:
    """``#rrggbb`` as an RGBA tuple with ``alpha`` in [0, 1]."""
    red, green, blue = (int(colour[i : i + 2], 16) for i in (1, 3, 5))
    return red, green, blue, round(255 * alpha)


@functools.cache
def font(size: int):
    """The figures' font (:data:`FONT_FILE`) at ``size`` pixels of the saved picture
    (made once)."""
    from PIL import ImageFont

    if FONT_FILE is None:
        return ImageFont.load_default(size=SUPERSAMPLE * size)
    return ImageFont.truetype(FONT_FILE, SUPERSAMPLE * size)


def empty_notes() -> dict:
    """What a figure says and shows: its ``title``, each panel's ``axes`` (x and y
    names), its ``legend`` texts, and the ``marks`` drawn (each named as its legend
    entry names it)."""
    return {"title": "", "axes": [], "legend": [], "marks": []}


class Drawing:
    """A white image of ``size`` supersampled pixels (:data:`SUPERSAMPLE` times the saved
    picture's) with a plot area ``plot`` (a box in them, set by the kind of drawing)."""

    def __init__(self, size: tuple[int, int]):
        from PIL import Image, ImageDraw

        self.image = Image.new("RGB", (round(size[0]), round(size[1])), "white")
        self.draw = ImageDraw.Draw(self.image, "RGBA")
        self.plot = (0, 0, self.image.width, self.image.height)
        self.notes = empty_notes()

    def mark(self, name: str) -> None:
        """Note that a mark the legend calls ``name`` was drawn."""
        if name not in self.notes["marks"]:
            self.notes["marks"].append(name)

    def _noted_legend(self, entries: Sequence[tuple[str, str, str]]) -> None:
        for _, _, text in entries:
            if text not in self.notes["legend"]:
                self.notes["legend"].append(text)

    def px(self, x: float, y: float) -> tuple[float, float]:
        raise NotImplementedError

    def pts(self, points: Iterable[Sequence[float]]) -> list[tuple[float, float]]:
        return [self.px(float(p[0]), float(p[1])) for p in points]

    @staticmethod
    def w(width: float) -> int:
        return max(1, round(SUPERSAMPLE * width))

    def polygon(self, points, fill=None, outline=None, width: float = 1.0) -> None:
        self.draw.polygon(self.pts(points), fill=fill, outline=outline, width=self.w(width))

    def line(self, points, colour, width: float = 1.0, dash: float = 0.0) -> None:
        """A polyline; ``dash`` > 0 draws it in dashes of that many pixels."""
        self.line_px(_thinned(self.pts(points), SUPERSAMPLE * 1.5), colour, width, dash)

    def line_px(self, xy: list[tuple[float, float]], colour, width: float, dash: float) -> None:
        if len(xy) < 2:
            return
        if dash <= 0:
            self.draw.line(xy, fill=colour, width=self.w(width), joint="curve")
            return
        on, run = True, SUPERSAMPLE * dash
        left = run
        for (ax, ay), (bx, by) in itertools.pairwise(xy):
            seg = math.hypot(bx - ax, by - ay)
            done = 0.0
            while done < seg:
                step = min(left, seg - done)
                if on:
                    f0, f1 = done / seg, (done + step) / seg
                    self.draw.line(
                        [(ax + (bx - ax) * f0, ay + (by - ay) * f0),
                         (ax + (bx - ax) * f1, ay + (by - ay) * f1)],
                        fill=colour,
                        width=self.w(width),
                    )  # fmt: skip
                done += step
                left -= step
                if left <= 1e-9:
                    on, left = not on, run

    def marker_px(self, at: tuple[float, float], shape: str, colour, size: float) -> None:
        """A marker of ``size`` pixels: ``^`` triangle, ``*`` star, ``P`` plus, ``X`` cross."""
        cx, cy = at
        r = SUPERSAMPLE * size / 2
        edge = (0, 0, 0, 255)
        if shape == "^":
            pts = [(cx, cy - r), (cx - r, cy + 0.8 * r), (cx + r, cy + 0.8 * r)]
        elif shape == "*":
            pts = [
                (cx + (r if i % 2 == 0 else 0.45 * r) * math.sin(i * math.pi / 5),
                 cy - (r if i % 2 == 0 else 0.45 * r) * math.cos(i * math.pi / 5))
                for i in range(10)
            ]  # fmt: skip
        else:  # a plus, or a cross: the plus turned by 45°
            t, turn = 0.34 * r, (math.pi / 4 if shape == "X" else 0.0)
            base = [(t, r), (t, t), (r, t), (r, -t), (t, -t), (t, -r)]
            base += [(-x, -y) for x, y in base]
            c, s = math.cos(turn), math.sin(turn)
            pts = [(cx + x * c - y * s, cy + x * s + y * c) for x, y in base]
        self.draw.polygon(pts, fill=colour, outline=edge, width=SUPERSAMPLE)

    def text(self, xy_px, text: str, colour="#000000", size: int = 11, anchor="la") -> None:
        self.draw.text(xy_px, text, fill=colour, font=font(size), anchor=anchor)

    def text_width(self, text: str, size: int) -> float:
        """The width of ``text`` in supersampled pixels."""
        return self.draw.textlength(text, font=font(size))

    def upright_text(self, centre_px, text: str, size: int = 11) -> None:
        """Text turned a quarter to the left (an axis name beside a vertical axis)."""
        from PIL import Image, ImageDraw

        width = math.ceil(self.text_width(text, size)) + 4
        strip = Image.new("L", (width, SUPERSAMPLE * (size + 6)), 0)
        ImageDraw.Draw(strip).text((2, 0), text, fill=255, font=font(size))
        strip = strip.rotate(90, expand=True)
        x, y = round(centre_px[0] - strip.width / 2), round(centre_px[1] - strip.height / 2)
        self.image.paste((0, 0, 0), (x, y, x + strip.width, y + strip.height), strip)

    def legend_at(self, entries: Sequence[tuple[str, str, str]], x: float, y: float,
                  title: str | None = None, box: bool = False, size: int = 10) -> None:  # fmt: skip
        """Rows of (kind, colour, text) from (``x``, ``y``), supersampled pixels; kind is
        ``line``, ``dash``, ``thick``, ``bar`` or a marker shape. With ``box``, on white
        inside a thin frame (a legend over the plot); ``size``: of the text."""
        k = SUPERSAMPLE
        pitch = k * (size + 8)
        rows = len(entries) + (title is not None)
        if box:
            wide = self.legend_width(entries, size)
            self.draw.rectangle((x - k * 4, y - k * 3, x + wide, y + pitch * rows + k),
                                fill="white", outline=(170, 170, 170, 255), width=1)  # fmt: skip
        self._noted_legend(entries)
        if title is not None:
            self.text((x, y + pitch / 2), title, size=size + 1, anchor="lm")
            y += pitch
        for kind, colour, text in entries:
            mid = y + pitch / 2
            self._sample(kind, colour, x, mid)
            self.text((x + k * 30, mid), text, size=size, anchor="lm")
            y += pitch

    def legend_width(self, entries: Sequence[tuple[str, str, str]], size: int = 10) -> float:
        """The width of :meth:`legend_at`'s rows (its sample and longest text)."""
        return max(self.text_width(t, size) for _, _, t in entries) + SUPERSAMPLE * 38

    def legend_row(self, entries: Sequence[tuple[str, str, str]], centre_x: float,
                   y: float, size: int = 10) -> None:  # fmt: skip
        """The entries side by side, centred on ``centre_x`` (a legend under the panels)."""
        k = SUPERSAMPLE
        self._noted_legend(entries)
        widths = [k * 30 + self.text_width(text, size) + k * 16 for _, _, text in entries]
        x = centre_x - sum(widths) / 2
        for (kind, colour, text), wide in zip(entries, widths, strict=True):
            self._sample(kind, colour, x, y)
            self.text((x + k * 30, y), text, size=size, anchor="lm")
            x += wide

    def _sample(self, kind: str, colour, x: float, mid: float) -> None:
        k = SUPERSAMPLE
        if kind == "dash":
            for i in range(3):
                a = x + k * 8 * i
                self.draw.line([(a, mid), (a + k * 5, mid)], fill=colour, width=self.w(1.2))
        elif kind == "bar":
            self.draw.rectangle((x, mid - k * 5, x + k * 22, mid + k * 5), fill=colour)
        elif kind in ("line", "thick"):
            width = 3 if kind == "thick" else 1.2
            self.draw.line([(x, mid), (x + k * 22, mid)], fill=colour, width=self.w(width))
        elif kind == "area":  # a region: filled lightly, edged dashed
            box = (x, mid - k * 5, x + k * 22, mid + k * 5)
            self.draw.rectangle(box, fill=rgba(colour, 0.15))
            edge = [(x, mid - k * 5), (x + k * 22, mid - k * 5), (x + k * 22, mid + k * 5),
                    (x, mid + k * 5), (x, mid - k * 5)]  # fmt: skip
            self.line_px(edge, colour, 0.8, 3)
        elif kind == "ring":  # a circle's outline
            r = k * 6
            self.draw.ellipse((x + k * 11 - r, mid - r, x + k * 11 + r, mid + r),
                              outline=colour, width=self.w(0.8))  # fmt: skip
        elif kind == "pair":  # the robot's and the person's bodies joined by the bar
            r = k * 4
            self.draw.line([(x + r, mid), (x + k * 22 - r, mid)], fill="#444444", width=self.w(2))
            for cx, c in ((x + r, colour), (x + k * 22 - r, "#b15928")):
                self.draw.ellipse((cx - r, mid - r, cx + r, mid + r), outline=c, width=self.w(0.8))
        else:  # a marker
            self.marker_px((x + 11 * k, mid), kind, colour, 10.0)

    def save(self, path: Path) -> None:
        """Scaled down to its saved size and written as PNG to ``path``, its notes in the
        file (:data:`NOTES_KEY`)."""
        import json

        from PIL.PngImagePlugin import PngInfo

        info = PngInfo()
        info.add_text(NOTES_KEY, json.dumps(self.notes, ensure_ascii=False))
        self.image.reduce(SUPERSAMPLE).save(path, format="PNG", compress_level=3, pnginfo=info)


def sheet(panels: Sequence[Drawing], cols: int, title: str,
          legend: Sequence[tuple[str, str, str]] = (), size: int = 14) -> Drawing:  # fmt: skip
    """The panels in rows of ``cols``, each as wide as it is, under ``title`` (text of
    ``size`` pixels), with an optional row of legend entries beneath them."""
    k = SUPERSAMPLE
    rows = [panels[i : i + cols] for i in range(0, len(panels), cols)]
    heights = [max(p.image.height for p in row) for row in rows]
    head, foot = k * (size + 16), (k * 30 if legend else k * 6)
    width = max(sum(p.image.width for p in row) for row in rows)
    page = Drawing((width, head + sum(heights) + foot))
    y = head
    for row, height in zip(rows, heights, strict=True):
        x = 0
        for panel in row:
            page.image.paste(panel.image, (x, y))
            x += panel.image.width
        y += height
    page.text((width / 2, k * 8), title, size=size, anchor="ma")
    page.notes["title"] = title
    for panel in panels:
        page.notes["axes"] += panel.notes["axes"]
        for name in panel.notes["marks"]:
            page.mark(name)
        page._noted_legend([("", "", t) for t in panel.notes["legend"]])
    if legend:
        page.legend_row(legend, width / 2, page.image.height - k * 17, size=size - 2)
    return page


def _thinned(xy: list[tuple[float, float]], min_px: float) -> list[tuple[float, float]]:
    """``xy`` without the points closer than ``min_px`` to the last one kept (the ends stay):
    a 100 Hz trace has far more points than the picture has pixels."""
    if len(xy) <= 2:
        return xy
    kept = [xy[0]]
    for p in xy[1:-1]:
        if abs(p[0] - kept[-1][0]) + abs(p[1] - kept[-1][1]) >= min_px:
            kept.append(p)
    kept.append(xy[-1])
    return kept
