"""Buildings for the stress suite: the map_server maps, and seeded buildings with signs.

Three fixed floors are drawn as map_server PGM (offices off a corridor, a hall of
shelves, a floor whose closed corridor has a way round only in line). The generated
kinds are the paper's story in buildings: the person alone reads a sign that closes the
robot's way, and the pair must end on a way round that it fits.

- ``signed_narrow``: two halls joined by a corridor of 2.6–3.4 m that a sign closes, and a
  side way of 1.0–1.15 m that only the pair in line fits;
- ``signed_wide``: the same, with a side way of 2.5–3 m, side by side;
- ``racks``: a hall of racks, the pair in an aisle whose way ahead a sign closes: the way
  is back out of the aisle and round;
- ``office``: offices off a corridor, the goal in a narrow office behind a door of
  0.9–1.1 m, where only the pair in line stands.

Each signed layout is written twice, with the handle's buttons and without
(``…+buttons.yaml``). Each kind draws from a generator of its own, seeded from the suite's
seed and the kind, so that adding a kind changes no other kind's layouts.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np

from cocarry.errors import CocarryError
from cocarry.files import write_atomic
from cocarry.types import Formation

BUILDING_KINDS = ("signed_narrow", "signed_wide", "racks", "office")
SIGNED_KINDS = ("signed_narrow", "signed_wide", "racks")
_TRIES = 40  # draws per layout before the kind gives up on it


def box_line(cx: float, cy: float, w: float, h: float, yaw: float = 0.0) -> str:
    return (
        f"  - {{type: rectangle, center: [{cx:.3f}, {cy:.3f}], size: [{w:.3f}, {h:.3f}], "
        f"yaw: {yaw:.3f}}}"
    )


def wall_line(x0: float, y0: float, x1: float, y1: float) -> str:
    """A wall filling the axis-aligned box from (x0, y0) to (x1, y1)."""
    return box_line((x0 + x1) / 2, (y0 + y1) / 2, abs(x1 - x0), abs(y1 - y0))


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


# --- generated buildings with signs, as scenario files ---------------------------------


def _scenario(name: str, kind: str, size, start, goal, walls: list[str], signs: str = "") -> str:
    w, h = size
    return (
        f"name: {name}\ndescription: generated {kind} building (cocarry stress)\n"
        f"arena: {{width: {w:.3f}, height: {h:.3f}}}\n"
        f"start: {{robot: [{start[0]:.3f}, {start[1]:.3f}, {start[2]:.3f}]}}\n"
        f"goal: [{goal[0]:.3f}, {goal[1]:.3f}]\ntime_limit_s: 200\n"
        "obstacles:\n" + "\n".join(walls) + "\n" + signs
    )


def _sign(x: float, y: float, forbidden: tuple[float, float, float, float]) -> str:
    """A sign at ``(x, y)``, read from 3 m, that closes the box ``(x0, y0, x1, y1)``."""
    x0, y0, x1, y1 = forbidden
    return (
        f"signs:\n  - position: [{x:.3f}, {y:.3f}]\n    sight_range: 3.0\n"
        f"    forbidden: {{type: rectangle, center: [{(x0 + x1) / 2:.3f}, {(y0 + y1) / 2:.3f}], "
        f"size: [{x1 - x0:.3f}, {y1 - y0:.3f}]}}\n"
    )


def _two_halls(name: str, kind: str, rng: np.random.Generator) -> str:
    """Two halls, a corridor between them that a sign closes, and a side way below it."""
    u = rng.uniform
    w, h = u(16, 22), u(9, 12)
    xa, xb = u(5, 7), w - u(5, 7)
    c, yc = u(2.6, 3.4), u(0.5 * h, 0.65 * h)
    side = u(1.0, 1.15) if kind == "signed_narrow" else u(2.5, 3.0)
    ys = u(0.5, 1.0)
    walls = [
        wall_line(xa, 0, xb, ys),  # below the side way
        wall_line(xa, ys + side, xb, yc - c / 2),  # between the side way and the corridor
        wall_line(xa, yc + c / 2, xb, h),  # above the corridor
    ]
    sign = _sign(xa - u(1.0, 1.8), yc + u(-0.5, 0.5), (xa + 0.5, yc - c / 2, xb - 0.5, yc + c / 2))
    start = (1.5, yc + u(-0.5, 0.5), 0.0)
    goal = (w - 1.8, yc + u(-1.0, 1.0))
    return _scenario(name, kind, (w, h), start, goal, walls, sign)


def _racks(name: str, kind: str, rng: np.random.Generator) -> str:
    """Long racks across a hall; the pair starts in an aisle whose way on a sign closes."""
    u = rng.uniform
    aisle, depth = u(3.3, 3.8), 0.8
    n = int(rng.integers(3, 5))  # racks
    x0, w = u(3.0, 4.0), u(16, 20)
    x1 = w - u(3.0, 4.0)
    h = 1.0 + n * depth + (n - 1) * aisle + 1.0 + 2 * u(1.5, 2.5)
    y0 = (h - (n * depth + (n - 1) * aisle)) / 2
    walls = [wall_line(x0, y0 + k * (depth + aisle), x1, y0 + k * (depth + aisle) + depth)
             for k in range(n)]  # fmt: skip
    j = int(rng.integers(0, n - 1))  # the aisle the pair is in
    lo = y0 + j * (depth + aisle) + depth
    ya = lo + aisle / 2
    sx = x0 + u(1.5, 2.5)
    sign = _sign(sx + 1.5, ya + u(-0.3, 0.3), (sx + 3.0, lo, x1 - 0.5, lo + aisle))
    goal = (w - 1.8, ya + u(-1.0, 1.0))
    return _scenario(name, kind, (w, h), (sx, ya, 0.0), goal, walls, sign)


def _office(name: str, kind: str, rng: np.random.Generator) -> str:
    """A corridor with a row of narrow offices above it; the goal in one, behind its door."""
    u = rng.uniform
    w, below, cw, depth = u(14, 20), u(0.3, 0.8), u(2.4, 3.0), u(3.0, 4.0)
    top = below + cw  # the corridor's upper wall starts here
    h = top + 0.2 + depth
    office = u(1.8, 2.1)  # inside: the pair in line stands there, side by side not
    first = u(3.0, 5.0)
    count = int((w - 1.0 - first) // (office + 0.2))
    k = int(rng.integers(max(1, count // 2), count))  # the goal's office
    door = u(0.9, 1.1)
    walls = [wall_line(0, 0, w, below)] if below > 0.05 else []
    left = first + k * (office + 0.2)  # the goal office's inner left wall
    d0 = left + (office - door) / 2
    walls += [wall_line(0, top, d0, top + 0.2), wall_line(d0 + door, top, w, top + 0.2)]
    walls += [wall_line(first + i * (office + 0.2) - 0.2, top, first + i * (office + 0.2), h)
              for i in range(count + 1)]  # fmt: skip
    goal = (left + office / 2, top + 0.2 + u(1.2, depth - 1.2))
    start = (1.5, below + 0.45, 0.0)  # the robot low in the corridor, the person above
    return _scenario(name, kind, (w, h), start, goal, walls)


_DRAW: dict[str, Callable[[str, str, np.random.Generator], str]] = {
    "signed_narrow": _two_halls,
    "signed_wide": _two_halls,
    "racks": _racks,
    "office": _office,
}


_WAY_ROUND = {
    "signed_narrow": Formation.IN_LINE,
    "signed_wide": Formation.SIDE_BY_SIDE,
    "racks": Formation.SIDE_BY_SIDE,
}


def _way_round(loaded) -> Formation | None:
    """The formation whose pair has a way from the start to the goal round what the signs
    close (side by side first), or None: what the person knows, as a planner sees it."""
    from cocarry.errors import PlanningError
    from cocarry.planning import shared

    m, g = loaded.obstacles, loaded.cycle_params.geometry
    polygons = [*m.polygons, *(sign.forbidden for sign in loaded.signs)]
    planner = shared.planner_for(m.bounds, polygons, m.reach_m, loaded.cycle_params.planner)
    x, y, _ = loaded.scenario.start.robot
    for formation in (Formation.SIDE_BY_SIDE, Formation.IN_LINE):
        try:
            planner.plan(loaded.scenario.goal, g.inflation_m(formation)).route_from(x, y)
        except PlanningError:
            continue
        return formation
    return None


def generate_buildings(count: int, seed: int, folder: Path) -> list[Path]:
    """``count`` buildings of each generated kind that the loader accepts, drawn from the
    kind's own generator, into ``folder`` as ``buildingNNN-KIND.yaml`` (a signed kind's
    also as ``buildingNNN-KIND+buttons.yaml``, with the buttons on). An office's goal is
    one only the pair in line stands at."""
    from cocarry.scenarios.loader import parse_scenario

    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for k, kind in enumerate(BUILDING_KINDS):
        rng = np.random.default_rng([seed, 1 + k])
        for i in range(count):
            name = f"building{i:03d}-{kind}"
            for _ in range(_TRIES):
                text = _DRAW[kind](name, kind, rng)
                try:
                    loaded = parse_scenario(text, name)
                except CocarryError:
                    continue
                if kind == "office" and loaded.arrival is not Formation.IN_LINE:
                    continue
                if kind in SIGNED_KINDS and _way_round(loaded) != _WAY_ROUND[kind]:
                    continue  # the way round the closed region is not the kind's
                break
            else:
                continue
            variants = [(name, text)]
            if kind in SIGNED_KINDS:
                variants.append((f"{name}+buttons", text + "buttons_enabled: true\n"))
            for stem, body in variants:
                path = folder / f"{stem}.yaml"
                write_atomic(path, body.encode())
                paths.append(path)
    return paths
