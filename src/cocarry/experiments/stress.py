"""The stress suite: the pair beyond the paper's five rooms.

A seeded generator makes rooms of six kinds (scattered and rotated boxes, a corridor of
1.2–3 m, two rooms with a door of 0.9–1.2 m, an L-turn, a dead end beside the way, and
clutter); only those the scenario loader accepts are kept, so each is a valid scenario
file. Three building-like map_server maps are drawn as PGM (offices off a corridor, a
hall of shelves, and a floor whose closed corridor has a way round only in line, signed
for the person). Every layout runs with every volunteer; the outputs are ``run``'s
(episode folders, ``metrics.csv``) plus ``stress.json``, a table of the failures by cause
(``causes.csv``) and a failure gallery (``failures.html``: each failed episode's picture
and why it failed).
"""

from __future__ import annotations

import csv
import html
import io
import json
import math
import re
from collections import Counter
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from cocarry.errors import CocarryError
from cocarry.files import claim_folder, write_atomic
from cocarry.types import Formation

KINDS = ("boxes", "corridor", "door", "lturn", "deadend", "clutter")
STRESS_FILES = ("stress.json", "causes.csv", "failures.html", "metrics.csv")
_TRIES = 40  # attempts per layout before the generator gives up on a kind's draw


def _box(cx: float, cy: float, w: float, h: float, yaw: float = 0.0) -> str:
    return (
        f"  - {{type: rectangle, center: [{cx:.3f}, {cy:.3f}], size: [{w:.3f}, {h:.3f}], "
        f"yaw: {yaw:.3f}}}"
    )


def _wall(x0: float, y0: float, x1: float, y1: float) -> str:
    """A wall filling the axis-aligned box from (x0, y0) to (x1, y1)."""
    return _box((x0 + x1) / 2, (y0 + y1) / 2, abs(x1 - x0), abs(y1 - y0))


def _scenario(name: str, kind: str, w: float, h: float, start, goal, boxes: list[str]) -> str:
    return (
        f"name: {name}\ndescription: generated {kind} layout (cocarry stress)\n"
        f"arena: {{width: {w:.3f}, height: {h:.3f}}}\n"
        f"start: {{robot: [{start[0]:.3f}, {start[1]:.3f}, {start[2]:.3f}]}}\n"
        f"goal: [{goal[0]:.3f}, {goal[1]:.3f}]\ntime_limit_s: 150\n"
        + ("obstacles:\n" + "\n".join(boxes) + "\n" if boxes else "")
    )


def _ends(name: str, kind: str, w: float, h: float, rng, boxes: list[str]) -> str:
    """A layout from the left edge to the right one, at heights drawn from ``rng``."""
    start, goal = (1.0, rng.uniform(1.0, h - 1.0), 0.0), (w - 1.2, rng.uniform(1.0, h - 1.0))
    return _scenario(name, kind, w, h, start, goal, boxes)


def _draw(kind: str, name: str, rng: np.random.Generator) -> str:
    """One draw of a layout of ``kind`` (not yet checked by the loader)."""
    u = rng.uniform
    if kind in ("boxes", "clutter"):
        w, h = u(6, 14), u(5, 10)
        count = int(rng.integers(2, 9)) if kind == "boxes" else int(rng.integers(10, 26))
        big = (0.3, 1.5) if kind == "boxes" else (0.2, 0.6)
        boxes = [
            _box(u(2.0, w - 2.0), u(1.0, h - 1.0), u(*big), u(*big), u(-math.pi, math.pi))
            for _ in range(count)
        ]
        return _ends(name, kind, w, h, rng, boxes)
    if kind == "corridor":  # a room at each end of a corridor
        w, h, c = u(10, 16), u(6, 9), u(1.2, 3.0)
        y = u(c / 2 + 1.0, h - c / 2 - 1.0)
        x0, x1 = u(2.5, 3.5), w - u(2.5, 3.5)
        boxes = [_wall(x0, 0, x1, y - c / 2), _wall(x0, y + c / 2, x1, h)]
        return _ends(name, kind, w, h, rng, boxes)
    if kind == "door":  # two rooms, one door in the wall between
        w, h, d = u(8, 13), u(5, 9), u(0.9, 1.2)
        x, y = u(w * 0.4, w * 0.6), u(d / 2 + 0.6, h - d / 2 - 0.6)
        boxes = [_wall(x - 0.1, 0, x + 0.1, y - d / 2), _wall(x - 0.1, y + d / 2, x + 0.1, h)]
        return _ends(name, kind, w, h, rng, boxes)
    if kind == "lturn":  # a room, a corridor along the bottom, up the right side, a room
        w, h, c = u(10, 14), u(8, 12), u(1.2, 3.0)
        boxes = [
            _wall(3.5, c + 0.4, w - c - 0.4, h),  # solid inside the L
            _wall(3.5, 0, w - 3.5, 0.4),  # the corridor's lower wall, below it
            _wall(w - 0.4, 0, w, h - 3.5),  # the right-hand wall of the way up
        ]
        return _scenario(name, kind, w, h, (1.5, u(1.0, h - 2.0), 0.0), (w - 2.0, h - 1.5), boxes)
    if kind == "deadend":  # a corridor with a branch that ends in a wall
        w, h, c = u(10, 15), u(8, 11), u(1.4, 3.0)
        y = h / 2
        boxes = [
            _wall(2.5, 0, w - 2.5, y - c / 2),  # below the corridor
            _wall(2.5, y + c / 2, w * 0.5 - c / 2, h),  # above it, left of the branch
            _wall(w * 0.5 + c / 2, y + c / 2, w - 2.5, h),  # above it, right of the branch
            _wall(w * 0.5 - c / 2, h - 1.0, w * 0.5 + c / 2, h),  # the branch's end
        ]
        return _scenario(name, kind, w, h, (1.0, y, 0.0), (w - 1.2, u(1.0, h - 1.0)), boxes)
    raise ValueError(f"unknown layout kind {kind!r}")


def generate(count: int, seed: int, folder: Path) -> list[Path]:
    """``count`` layouts the loader accepts, drawn from ``seed``, written into ``folder``
    as ``layoutNNN-KIND.yaml`` (the kinds in turn)."""
    from cocarry.scenarios.loader import parse_scenario

    rng = np.random.default_rng(seed)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for i in range(count):
        kind = KINDS[i % len(KINDS)]
        name = f"layout{i:03d}-{kind}"
        for _ in range(_TRIES):
            text = _draw(kind, name, rng)
            try:
                loaded = parse_scenario(text, name)
            except CocarryError:
                continue
            if loaded.arrival is not Formation.SIDE_BY_SIDE:
                continue  # these kinds' goals are the side-by-side pair's (offices: in line)
            break
        else:
            continue  # no valid draw of this kind this time: the count is short by one
        path = folder / f"{name}.yaml"
        write_atomic(path, text.encode())
        paths.append(path)
    return paths


# --- building-like maps, drawn as map_server PGM ------------------------------------------

_RES = 0.05  # m per pixel


def _pgm(path: Path, free: np.ndarray) -> None:
    """``free`` (rows from the bottom) as a map_server PGM: 254 free, 0 occupied."""
    img = np.where(free[::-1], 254, 0).astype(np.uint8)
    rows, cols = img.shape
    write_atomic(path, f"P5\n{cols} {rows}\n255\n".encode() + img.tobytes())


class _Floor:
    """A floor plan in metres on a pixel grid: everything starts solid; rooms are carved."""

    def __init__(self, w: float, h: float) -> None:
        self.free = np.zeros((round(h / _RES), round(w / _RES)), bool)

    def carve(self, x0: float, y0: float, x1: float, y1: float, free: bool = True) -> None:
        r0, r1 = round(y0 / _RES), round(y1 / _RES)
        c0, c1 = round(x0 / _RES), round(x1 / _RES)
        self.free[r0:r1, c0:c1] = free


def _offices() -> _Floor:
    f = _Floor(24, 14)
    f.carve(0.2, 5.5, 23.8, 8.5)  # the corridor, 3 m wide
    for k in range(4):  # four offices below, four above, each with a 1.0-1.4 m door
        x0 = 0.2 + k * 5.9
        f.carve(x0, 0.2, x0 + 5.7, 5.3)
        f.carve(x0, 8.7, x0 + 5.7, 13.8)
        door = 1.0 + 0.13 * k
        f.carve(x0 + 2.0, 5.2, x0 + 2.0 + door, 5.6)
        f.carve(x0 + 3.0, 8.4, x0 + 3.0 + door, 8.8)
        f.carve(x0 + 1.0, 1.0, x0 + 2.2, 1.8, free=False)  # a desk in each lower office
    return f


def _hall() -> _Floor:
    f = _Floor(20, 12)
    f.carve(0.2, 0.2, 19.8, 11.8)
    for k in range(5):  # rows of shelves with aisles of 2.6 m and cross gaps
        x = 3.0 + k * 3.2
        f.carve(x, 1.5, x + 0.6, 5.0, free=False)
        f.carve(x, 7.0, x + 0.6, 10.5, free=False)
    return f


def _signed_floor() -> _Floor:
    """Two halls joined by a wide corridor (closed: a sign says so) and a 1.1 m side way."""
    f = _Floor(18, 10)
    f.carve(0.2, 0.2, 6.0, 9.8)
    f.carve(12.0, 0.2, 17.8, 9.8)
    f.carve(5.9, 4.0, 12.1, 7.0)  # the wide corridor: signed closed
    f.carve(5.9, 0.6, 12.1, 1.7)  # the side way: in line only
    return f


BUILDINGS: dict[str, tuple[Callable[[], _Floor], str]] = {
    "offices": (
        _offices,
        "start: {robot: [2.0, 6.3, 0.0]}\ngoal: [21.0, 3.0]\ntime_limit_s: 150\n",
    ),
    "hall": (_hall, "start: {robot: [1.5, 6.0, 0.0]}\ngoal: [18.5, 3.0]\ntime_limit_s: 150\n"),
    "signed": (
        _signed_floor,
        "start: {robot: [2.0, 5.5, 0.0]}\ngoal: [15.5, 5.5]\ntime_limit_s: 150\n"
        "signs:\n  - position: [5.0, 5.5]\n    sight_range: 3.0\n"
        "    forbidden: {type: rectangle, center: [9.0, 5.5], size: [5.0, 3.0]}\n",
    ),
}


def draw_buildings(folder: Path) -> list[Path]:
    """The building-like maps (PGM and map YAML) and a scenario for each, into ``folder``."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, (plan, task) in BUILDINGS.items():
        _pgm(folder / f"{name}.pgm", plan().free)
        write_atomic(
            folder / f"{name}-map.yaml",
            f"image: {name}.pgm\nresolution: {_RES}\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
            "occupied_thresh: 0.65\nfree_thresh: 0.196\n".encode(),
        )
        text = f"name: building-{name}\ndescription: building-like map (cocarry stress)\n"
        text += f"map: {name}-map.yaml\n{task}"
        path = folder / f"building-{name}.yaml"
        write_atomic(path, text.encode())
        paths.append(path)
    return paths


# --- the run -------------------------------------------------------------------------------


def cause(metrics: dict[str, Any]) -> str:
    """Why an episode failed, as a class (``""`` for a success): the metrics' ``failure``
    with the numbers and places that differ from episode to episode taken out."""
    if metrics.get("success"):
        return ""
    text = str(metrics.get("failure") or metrics.get("end_reason") or "unknown")
    text = re.sub(r"\s*(at |from |to )?\(-?[\d.]+, -?[\d.]+\)", "", text)  # places: at (x, y)
    text = re.sub(r"-?\d+(\.\d+)?(e[-+]?\d+)?", "#", text)
    return re.sub(r"\s+", " ", text).strip()


def run_stress(
    out: Path,
    layouts: int = 200,
    seed: int = 0,
    jobs: int = 1,
    progress: Any = None,
    buildings: bool = True,
) -> dict[str, Any]:
    """Generate the layouts (and the buildings), run them with every volunteer into
    ``out``, and write ``stress.json``, ``metrics.csv``, ``causes.csv`` and
    ``failures.html``. Returns the summary."""
    from cocarry.experiments.protocol import VOLUNTEERS, EpisodeSpec, run_specs
    from cocarry.experiments.summary import metrics_csv

    claim_folder(out, STRESS_FILES)
    paths = generate(layouts, seed, out / "layouts")
    if buildings:
        paths += draw_buildings(out / "buildings")
    specs = [
        EpisodeSpec(str(p), human, 0, label=f"episodes/{p.stem}/{human}")
        for p in paths
        for human in VOLUNTEERS
    ]
    metrics = run_specs(specs, out, jobs=jobs, progress=progress, pictures="failed")
    rows = []
    for spec, m in zip(specs, metrics, strict=True):
        kind = Path(spec.scenario).stem.split("-", 1)[1] if "-" in Path(spec.scenario).stem else ""
        rows.append({**m, "layout": Path(spec.scenario).stem, "kind": kind, "folder": spec.folder,
                     "cause": cause(m)})  # fmt: skip
    failed = [r for r in rows if r["cause"]]
    causes = Counter(r["cause"] for r in failed)
    n = len(rows)
    summary = {
        "seed": seed,
        "layouts": len(paths),
        "episodes": n,
        "succeeded": n - len(failed),
        "success_rate": (n - len(failed)) / n if n else 0.0,
        "collision_free_rate": sum(r.get("collisions", 0) == 0 for r in rows) / n if n else 0.0,
        "by_kind": {
            k: {
                "episodes": sum(r["kind"] == k for r in rows),
                "succeeded": sum(r["kind"] == k and not r["cause"] for r in rows),
            }
            for k in sorted({r["kind"] for r in rows})
        },
        "causes": dict(causes.most_common()),
        "failures": [
            {key: r.get(key) for key in ("layout", "human", "cause", "end_reason", "folder")}
            for r in failed
        ],
    }
    write_atomic(out / "stress.json", (json.dumps(summary, indent=2) + "\n").encode())
    write_atomic(out / "metrics.csv", metrics_csv(metrics))
    table = io.StringIO()
    writer = csv.writer(table)
    writer.writerow(["cause", "episodes"])
    writer.writerows(causes.most_common())
    write_atomic(out / "causes.csv", table.getvalue().encode())
    write_atomic(out / "failures.html", _gallery(summary, failed).encode())
    return summary


def _gallery(summary: dict[str, Any], failed: list[dict[str, Any]]) -> str:
    """One picture per failed episode (its trajectory figure) with why it failed."""
    head = (
        f"<h1>cocarry stress: {summary['succeeded']} of {summary['episodes']} episodes "
        f"succeeded</h1>\n<table><tr><th>cause</th><th>episodes</th></tr>\n"
        + "".join(
            f"<tr><td>{html.escape(c)}</td><td>{k}</td></tr>\n"
            for c, k in summary["causes"].items()
        )
        + "</table>\n"
    )
    cards = "".join(
        f'<figure><img src="{html.escape(r["folder"])}/trajectory.png" width="480">'
        f"<figcaption>{html.escape(r['layout'])} · {html.escape(r['human'])}: "
        f"{html.escape(r['cause'])}</figcaption></figure>\n"
        for r in failed
    )
    return f"<!doctype html><meta charset=utf-8><title>cocarry stress</title>\n{head}{cards}"
