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
from pathlib import Path
from typing import Any

import numpy as np

from cocarry.errors import CocarryError
from cocarry.experiments.batches.buildings import (
    box_line,
    draw_buildings,
    generate_buildings,
    wall_line,
)
from cocarry.files import claim_folder, write_atomic
from cocarry.types import Formation

KINDS = ("boxes", "corridor", "door", "lturn", "deadend", "clutter")
STRESS_FILES = ("stress.json", "causes.csv", "failures.html", "metrics.csv")
_TRIES = 40  # attempts per layout before the generator gives up on a kind's draw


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
            box_line(u(2.0, w - 2.0), u(1.0, h - 1.0), u(*big), u(*big), u(-math.pi, math.pi))
            for _ in range(count)
        ]
        return _ends(name, kind, w, h, rng, boxes)
    if kind == "corridor":  # a room at each end of a corridor
        w, h, c = u(10, 16), u(6, 9), u(1.2, 3.0)
        y = u(c / 2 + 1.0, h - c / 2 - 1.0)
        x0, x1 = u(2.5, 3.5), w - u(2.5, 3.5)
        boxes = [wall_line(x0, 0, x1, y - c / 2), wall_line(x0, y + c / 2, x1, h)]
        return _ends(name, kind, w, h, rng, boxes)
    if kind == "door":  # two rooms, one door in the wall between
        w, h, d = u(8, 13), u(5, 9), u(0.9, 1.2)
        x, y = u(w * 0.4, w * 0.6), u(d / 2 + 0.6, h - d / 2 - 0.6)
        boxes = [
            wall_line(x - 0.1, 0, x + 0.1, y - d / 2),
            wall_line(x - 0.1, y + d / 2, x + 0.1, h),
        ]
        return _ends(name, kind, w, h, rng, boxes)
    if kind == "lturn":  # a room, a corridor along the bottom, up the right side, a room
        w, h, c = u(10, 14), u(8, 12), u(1.2, 3.0)
        boxes = [
            wall_line(3.5, c + 0.4, w - c - 0.4, h),  # solid inside the L
            wall_line(3.5, 0, w - 3.5, 0.4),  # the corridor's lower wall, below it
            wall_line(w - 0.4, 0, w, h - 3.5),  # the right-hand wall of the way up
        ]
        return _scenario(name, kind, w, h, (1.5, u(1.0, h - 2.0), 0.0), (w - 2.0, h - 1.5), boxes)
    if kind == "deadend":  # a corridor with a branch that ends in a wall
        w, h, c = u(10, 15), u(8, 11), u(1.4, 3.0)
        y = h / 2
        boxes = [
            wall_line(2.5, 0, w - 2.5, y - c / 2),  # below the corridor
            wall_line(2.5, y + c / 2, w * 0.5 - c / 2, h),  # above it, left of the branch
            wall_line(w * 0.5 + c / 2, y + c / 2, w - 2.5, h),  # above it, right of the branch
            wall_line(w * 0.5 - c / 2, h - 1.0, w * 0.5 + c / 2, h),  # the branch's end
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


# --- the run -------------------------------------------------------------------------------


STALL_LIMIT_S = 10.0  # an episode standing still longer than this, in all, is a stall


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
    infer: bool = False,
    traces: str = "npz",
) -> dict[str, Any]:
    """Generate the layouts (and the buildings: ``layouts // 10`` of each generated kind),
    run them with every volunteer into ``out`` (``infer``: with the inference of unpressed
    intentions on), and write ``stress.json``, ``metrics.csv``, ``causes.csv`` and
    ``failures.html``; ``traces``: each episode's trace files (``--traces``). Returns the
    summary."""
    from cocarry.experiments.batches.protocol import run_specs
    from cocarry.experiments.batches.specs import VOLUNTEERS, EpisodeSpec
    from cocarry.experiments.reports.summary import metrics_csv

    claim_folder(out, STRESS_FILES)
    paths = generate(layouts, seed, out / "layouts")
    if buildings:
        paths += draw_buildings(out / "buildings")
        paths += generate_buildings(max(1, layouts // 10), seed, out / "buildings")
    specs = [
        EpisodeSpec(str(p), human, 0, label=f"episodes/{p.stem}/{human}", infer=infer)
        for p in paths
        for human in VOLUNTEERS
    ]
    metrics = run_specs(specs, out, jobs=jobs, progress=progress, pictures="failed", traces=traces)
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
        "signed": signed_effect(rows, inferred=infer),
        "causes": dict(causes.most_common()),
        "stalled_over_10_s": [  # stood still away from the goal over 10 s in all
            {key: r.get(key) for key in ("layout", "human", "time_stuck_s", "folder")}
            for r in rows
            if (r.get("time_stuck_s") or 0.0) > STALL_LIMIT_S
        ],
        "failures": [
            {
                key: r.get(key)
                for key in ("layout", "human", "cause", "end_reason", "failure", "folder")
            }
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


def _mean(values: list[Any]) -> float | None:
    known = [float(v) for v in values if v is not None]
    return sum(known) / len(known) if known else None


def _share(rows: list[dict[str, Any]], key: str, roles: tuple[str, ...]) -> float | None:
    """The mean share of ``roles`` in each row's role fractions ``key``."""
    return _mean([sum(r[key][k] for k in roles) if r.get(key) else None for r in rows])


def signed_effect(rows: list[dict[str, Any]], inferred: bool = False) -> dict[str, Any]:
    """The paper's effect (Figs. 4 and 5) on each signed kind, without buttons and with:
    success, the time and effort from the sign to the replan, the time the bar's midpoint
    spent in the closed region after the sign, the person's roles before the replan and
    after it; and the paper's two claims on them: the buttons cut the effort, and without
    them the person reads adversarial until the replan, collaborative after. ``inferred``
    (the rows ran with the inference on): the robot adopts the refusal before the person
    has to fight, so only "collaborative after the replan" is judged of the second."""
    effect: dict[str, Any] = {}
    for kind in sorted({r["kind"].removesuffix("+buttons") for r in rows if r["kind"]}):
        groups = {}
        for label, name in (("without buttons", kind), ("with buttons", f"{kind}+buttons")):
            group = [r for r in rows if r["kind"] == name]
            seen = [r for r in group if r.get("sign_seen_s") is not None]
            if not seen:
                continue
            groups[label] = {
                "episodes": len(group),
                "succeeded": sum(not r["cause"] for r in group),
                "sign_to_replan_s": _mean([r.get("sign_to_replan_s") for r in seen]),
                "effort_sign_to_replan_Ns": _mean([r["effort_sign_to_replan_Ns"] for r in seen]),
                "time_in_forbidden_after_sign_s": sum(
                    r["time_in_forbidden_after_sign_s"] for r in seen
                ),
                "adversarial_to_replan": _share(seen, "roles_sign_to_replan", ("adversarial",)),
                "collaborative_after_replan": _share(
                    seen, "roles_after_replan", ("collaborative", "master")
                ),
            }
        if not groups:
            continue
        claims = {}
        plain, pressed = groups.get("without buttons"), groups.get("with buttons")
        if plain and pressed:
            claims["buttons cut the effort"] = (
                pressed["effort_sign_to_replan_Ns"] < plain["effort_sign_to_replan_Ns"]
            )
        if plain and plain["adversarial_to_replan"] is not None:
            after = plain["collaborative_after_replan"]
            collaborative = after is not None and after > 0.5
            if inferred:
                claims["collaborative after the replan (inferred)"] = collaborative
            else:
                claims["adversarial until the replan, collaborative after"] = (
                    plain["adversarial_to_replan"] > 0.5 and collaborative
                )
        effect[kind] = {**groups, "claims": claims}
    return effect


def signed_lines(effect: dict[str, Any]) -> list[str]:
    """The signed kinds' effect (:func:`signed_effect`) as the terminal shows it."""
    lines = ["the person knows what the robot does not (signed kinds):"] if effect else []
    for kind, groups in effect.items():
        for label in ("without buttons", "with buttons"):
            g = groups.get(label)
            if g is None:
                continue
            to_replan = g["sign_to_replan_s"]
            when = "never replanned" if to_replan is None else f"replan {to_replan:.1f} s"
            lines.append(
                f"  {kind:14s} {label:15s} {g['succeeded']}/{g['episodes']} arrived; sign → "
                f"{when}, {g['effort_sign_to_replan_Ns']:.0f} N·s; in the closed region "
                f"{g['time_in_forbidden_after_sign_s']:.1f} s"
            )
        for claim, holds in groups["claims"].items():
            lines.append(f"  {kind:14s} [{'agrees' if holds else 'does not hold'}] {claim}")
    return lines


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
