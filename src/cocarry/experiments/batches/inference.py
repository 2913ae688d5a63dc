"""``cocarry run --infer``: does inferring the unpressed intention help, and does it misfire?

The comparison, per volunteer and seed:

- **map 3, paper** — no buttons, no inference (the paper's condition, from the protocol);
- **map 3, inferred** — no buttons, inference on;
- **map 4, buttons** — the paper's condition with the button (from the protocol);

by the person's effort from the moment they see the sign to the robot's replan
(``effort_sign_to_replan_Ns``), that time (``sign_to_replan_s``), the peak force, the
whole episode's effort and success. False triggers are inferred intentions where none is
wanted: maps 1, 2, 4 and 5 with inference on, and the held-out maps (``fine-route``: the
layout of map 1 in PIA mode; ``cluttered``: a winding allowed route), each with the
volunteers, a ``leader`` who pushes hard along the fine route and an ``adversary``.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from cocarry.experiments.batches.specs import VOLUNTEERS, EpisodeSpec
from cocarry.scenarios.loader import BUILTIN

HELDOUT = ("fine-route", "cluttered")
HELDOUT_PEOPLE = (*VOLUNTEERS, "leader", "adversary")
CONDITIONS = ("map3_paper", "map3_inferred", "map4_buttons")
MEASURES = (
    "effort_sign_to_replan_Ns",
    "sign_to_replan_s",
    "peak_human_force_N",
    "human_effort_Ns",
    "success",
)


def inference_specs(seeds: int) -> list[EpisodeSpec]:
    """Every paper experiment and every held-out map, with inference on."""
    specs = [
        EpisodeSpec(s, h, k, infer=True, label=f"inference/episodes/{s}/{h}/seed{k}")
        for s in BUILTIN
        for h in VOLUNTEERS
        for k in range(seeds)
    ]
    specs += [
        EpisodeSpec(f"heldout/{m}", h, k, infer=True, label=f"inference/heldout/{m}/{h}/seed{k}")
        for m in HELDOUT
        for h in HELDOUT_PEOPLE
        for k in range(seeds)
    ]
    return specs


def _name(scenario: str) -> str:
    """A map's short name: ``paper3``, ``cluttered`` (held out: ``heldout/cluttered``)."""
    if scenario.endswith((".yaml", ".yml")):
        return Path(scenario).stem
    return scenario.removeprefix("heldout/")


def _mean(values: Sequence[Any]) -> float | None:
    a = [float(v) for v in values if v is not None]
    return float(np.mean(a)) if a else None


def evaluate(
    paper: Sequence[dict[str, Any]],
    inferred: Sequence[dict[str, Any]],
    specs: Sequence[EpisodeSpec] | None = None,
) -> dict[str, Any]:
    """The comparison and the false triggers (module doc) from the episodes' metrics."""
    by_key: dict[tuple[str, str, str, int], dict[str, Any]] = {}
    for e in paper:
        by_key[("paper", _name(e["scenario"]), e["human"], e["seed"])] = e
    for e in inferred:
        by_key[("infer", _name(e["scenario"]), e["human"], e["seed"])] = e
    source = {
        "map3_paper": ("paper", "paper3"),
        "map3_inferred": ("infer", "paper3"),
        "map4_buttons": ("paper", "paper4"),
    }
    seeds = sorted({e["seed"] for e in paper})
    rows = []
    for human in VOLUNTEERS:
        for seed in seeds:
            row: dict[str, Any] = {"human": human, "seed": seed}
            for cond, (arm, scenario) in source.items():
                e = by_key.get((arm, scenario, human, seed))
                row[cond] = None if e is None else {m: e.get(m) for m in MEASURES}
            rows.append(row)

    def cond_mean(cond: str, measure: str, human: str | None = None) -> float | None:
        return _mean(
            [
                r[cond][measure]
                for r in rows
                if r[cond] is not None and (human is None or r["human"] == human)
            ]
        )

    means = {c: {m: cond_mean(c, m) for m in MEASURES} for c in CONDITIONS}
    per_volunteer = {
        h: {c: {m: cond_mean(c, m, h) for m in MEASURES} for c in CONDITIONS} for h in VOLUNTEERS
    }
    triggers = []
    for e in inferred:
        name = _name(e["scenario"])
        if name != "paper3":
            triggers.append(
                {
                    "scenario": name,
                    "human": e["human"],
                    "seed": e["seed"],
                    "intentions_inferred": e.get("intentions_inferred", 0),
                    "success": e["success"],
                }
            )
    by_scenario: dict[str, dict[str, int]] = {}
    for t in triggers:
        entry = by_scenario.setdefault(t["scenario"], {"episodes": 0, "inferred": 0})
        entry["episodes"] += 1
        entry["inferred"] += t["intentions_inferred"]
    paper_effort = means["map3_paper"]["effort_sign_to_replan_Ns"]
    infer_effort = means["map3_inferred"]["effort_sign_to_replan_Ns"]
    ratio = infer_effort / paper_effort if paper_effort and infer_effort is not None else None
    paper_time = means["map3_paper"]["sign_to_replan_s"]
    infer_time = means["map3_inferred"]["sign_to_replan_s"]
    adversary = [t for t in triggers if t["human"] == "adversary"]
    checks = [
        {
            "claim": "map 3 effort from the sign to the replan falls by at least half",
            "measured": f"{paper_effort:.0f} → {infer_effort:.0f} N·s ({ratio:.0%})"
            if ratio is not None
            else "not measured",
            "holds": ratio is not None and ratio <= 0.5,
        },
        {
            "claim": "map 3 time from the sign to the replan falls",
            "measured": f"{paper_time:.1f} → {infer_time:.1f} s"
            if paper_time is not None and infer_time is not None
            else "not measured",
            "holds": paper_time is not None and infer_time is not None and infer_time < paper_time,
        },
        {
            "claim": "no inferred intention in maps 1, 2, 4 and 5",
            "measured": ", ".join(
                f"{s}: {by_scenario[s]['inferred']}" for s in BUILTIN if s in by_scenario
            ),
            "holds": all(
                by_scenario.get(s, {"inferred": 0})["inferred"] == 0
                for s in BUILTIN
                if s != "paper3"
            ),
        },
        {
            "claim": "no inferred intention on the held-out maps (adversary and leader included)",
            "measured": ", ".join(
                f"{m}: {by_scenario[m]['inferred']}" for m in HELDOUT if m in by_scenario
            )
            + f"; adversary: {sum(t['intentions_inferred'] for t in adversary)}",
            "holds": all(by_scenario.get(m, {"inferred": 0})["inferred"] == 0 for m in HELDOUT),
        },
    ]
    return {
        "rows": rows,
        "means": means,
        "per_volunteer": per_volunteer,
        "false_triggers": by_scenario,
        "checks": checks,
        "episodes": len(inferred),
        "succeeded": sum(bool(e["success"]) for e in inferred),
        "failed": failed_episodes(inferred, [s.folder for s in specs] if specs else None),
    }


def failed_episodes(
    episodes: Sequence[dict[str, Any]], folders: Sequence[str] | None = None
) -> list[dict[str, Any]]:
    """The episodes that did not succeed: what ran, why it failed and (with ``folders``,
    one for each episode) where its files are."""
    out = []
    for k, e in enumerate(episodes):
        if not e["success"]:
            entry = {key: e[key] for key in ("scenario", "human", "seed", "failure")}
            if folders is not None:
                entry["folder"] = folders[k]
            out.append(entry)
    return out
