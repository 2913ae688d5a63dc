"""The report a person reads: ``report.md`` and a self-contained ``report.html``."""

from __future__ import annotations

import base64
import html
from pathlib import Path
from typing import Any

from cocarry.experiments.reports.verdicts import (
    Verdicts,
    failure_line,
    failures_headline,
    headline,
    plural,
    verdict_word,
    verdicts,
)
from cocarry.files import write_atomic

_INTRO = (
    "This report reproduces the validation of Section VII of *Perception-Intention-Action "
    "Cycle in Human-Robot Collaborative Tasks* in simulation: the five experiments in the "
    "7.8 × 5.7 m arena, carried out by three simulated volunteers who, like the paper's, can "
    "read a forbidden-route sign the robot cannot see. It puts the paper's claims beside what "
    "was measured and says where they agree."
)

_CAVEATS = [
    "The people are simulated (see docs/simulation.md): their behaviour follows from what "
    "they see and want, but it is a model, not the paper's three volunteers.",
    "The paper does not give its maps; the layouts here follow its description (a hidden "
    "sign on the shortest route, a narrow passage on the shortest route).",
    "The paper reports its volunteers' questionnaires too; nothing here measures how easy "
    "the buttons felt.",
]


_MEANS = (
    "Means over every episode of an experiment, failed ones included (the success column "
    "says how many succeeded); ± is one standard deviation across those episodes."
)


def _failure_lines(v: Verdicts) -> list[str]:
    """The failures, each group under its own heading (Markdown)."""
    lines = [failures_headline(v)]
    for group, title in _GROUPS.items():
        failed = [f for f in v.failures if f.group == group]
        if failed:
            lines += ["", f"{title}:", ""] + [f"- {failure_line(f)}" for f in failed]
    return lines


_GROUPS = {"protocol": "The paper's protocol", "inference": "With the inference on"}


def _inline_html(text: str) -> str:
    """``text`` escaped, with its ``*emphasis*`` (as in the Markdown) in italics."""
    parts = html.escape(text).split("*")
    return "".join(f"<em>{p}</em>" if i % 2 else p for i, p in enumerate(parts))


def _rows(summary: dict[str, Any]) -> list[list[str]]:
    rows = []
    for name, s in summary["by_scenario"].items():
        roles = s["roles"]
        rows.append(
            [
                name,
                f"{s['success_rate']:.0%}",
                f"{s['time_s']['mean']:.1f} ± {s['time_s']['std']:.1f}",
                f"{s['mean_human_force_N']['mean']:.1f}",
                f"{s['peak_human_force_N']['mean']:.0f}",
                f"{s['human_effort_Ns']['mean']:.0f}",
                " / ".join(
                    f"{roles[r]['mean']:.0%}"
                    for r in ("collaborative", "master", "slave", "neutral", "adversarial")
                ),
                f"{s['button_presses']['mean']:.1f}",
            ]
        )
    return rows


_HEAD = [
    "experiment",
    "success",
    "time (s)",
    "mean force (N)",
    "peak force (N)",
    "effort (N·s)",
    "roles coll / master / slave / neutral / adv",
    "presses",
]

_CAPTIONS = {
    "roles_map3_vs_map4.png": "Roles of the person, map 3 beside map 4 (the paper's Fig. 4).",
    "force_map3_vs_map4.png": "The person's force over time, map 3 and map 4, each on its own "
    "scale; a dashed line in a volunteer's colour marks when they saw the sign (the paper's "
    "Fig. 5).",
    "trajectories.png": "Paths of the bar's midpoint in each experiment (each volunteer's first "
    "seed), with the map's marks in the legend.",
    "role_timelines.png": "The person's role over time in each experiment (each volunteer's "
    "first seed).",
    "inference_map3.png": "Inferring the unpressed intention: effort and time from the sign "
    "to the replan, map 3 without buttons (paper), map 3 with inference, map 4 with buttons.",
}

_COND = {
    "map3_paper": "map 3, paper (no buttons)",
    "map3_inferred": "map 3, inference on",
    "map4_buttons": "map 4, buttons",
}


def _fmt(value: Any, unit: str = "", digits: int = 1) -> str:
    if value is None:
        return "—"
    return f"{value:.{digits}f}{unit}"


def _inference_tables(
    section: dict[str, Any],
) -> tuple[list[str], list[list[str]], list[list[str]]]:
    """Head, mean rows per condition, and per volunteer-and-seed rows."""
    head = ["condition", "effort sign→replan", "sign→replan", "peak force", "effort", "success"]
    means = []
    for cond, label in _COND.items():
        m = section["means"][cond]
        means.append(
            [
                label,
                _fmt(m["effort_sign_to_replan_Ns"], " N·s", 0),
                _fmt(m["sign_to_replan_s"], " s"),
                _fmt(m["peak_human_force_N"], " N", 0),
                _fmt(m["human_effort_Ns"], " N·s", 0),
                _fmt(m["success"] * 100 if m["success"] is not None else None, " %", 0),
            ]
        )
    rows = []
    for r in section["rows"]:
        cells = [r["human"], str(r["seed"])]
        for cond in _COND:
            c = r[cond]
            cells.append(
                "—"
                if c is None
                else f"{_fmt(c['effort_sign_to_replan_Ns'], '', 0)} N·s / "
                f"{_fmt(c['sign_to_replan_s'])} s / {_fmt(c['peak_human_force_N'], '', 0)} N"
                + ("" if c["success"] else " (failed)")
            )
        rows.append(cells)
    return head, means, rows


def _inference_markdown(section: dict[str, Any], v: Verdicts) -> list[str]:
    head, means, rows = _inference_tables(section)
    lines = [
        "## Beyond the paper: inferring the intention the person does not press",
        "",
        "With `--infer` the robot scores, every 0.2 s, what the person's pull says they want "
        "(none, route not allowed, narrow passage, take control) and adopts a hypothesis it "
        "is sure of as if its button had been pressed (see docs/inference.md).",
        "",
        "| claim | measured | verdict |",
        "|---|---|---|",
    ]
    for c in (c for c in v.claims if c.group == "inference"):
        verdict = verdict_word(c) if c.holds else f"**{verdict_word(c)}**"
        lines.append(f"| {c.claim} | {c.measured} | {verdict} |")
    lines += ["", "| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    lines += ["| " + " | ".join(r) + " |" for r in means]
    lines += [
        "",
        "Per volunteer and seed (effort from the sign to the replan / that time / peak force):",
        "",
        "| volunteer | seed | " + " | ".join(_COND.values()) + " |",
        "|---|---|---|---|---|",
    ]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    lines += ["", "False triggers (inferred intentions where none is wanted):", ""]
    for name, entry in section["false_triggers"].items():
        lines.append(f"- {name}: {entry['inferred']} in {entry['episodes']} episodes")
    return [*lines, ""]


def _inference_html(section: dict[str, Any], v: Verdicts) -> list[str]:
    e = html.escape
    head, means, rows = _inference_tables(section)
    parts = [
        "<h2>Beyond the paper: inferring the intention the person does not press</h2><table>",
        "<tr><th>claim</th><th>measured</th><th>verdict</th></tr>",
    ]
    for c in (c for c in v.claims if c.group == "inference"):
        verdict = verdict_word(c) if c.holds else f"<span class='no'>{verdict_word(c)}</span>"
        parts.append(f"<tr><td>{e(c.claim)}</td><td>{e(c.measured)}</td><td>{verdict}</td></tr>")
    parts.append("</table><table><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr>")
    parts += ["<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>" for r in means]
    parts.append(
        "</table><table><tr><th>volunteer</th><th>seed</th>"
        + "".join(f"<th>{e(c)}</th>" for c in _COND.values())
        + "</tr>"
    )
    parts += ["<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>" for r in rows]
    parts.append("</table><ul>")
    for name, entry in section["false_triggers"].items():
        parts.append(f"<li>{e(name)}: {entry['inferred']} in {entry['episodes']} episodes</li>")
    parts.append("</ul>")
    return parts


def _markdown(summary: dict[str, Any], figures: list[str]) -> str:
    p = summary["protocol"]
    v = verdicts(summary)
    lines = [
        "# cocarry: the paper's experiments in simulation",
        "",
        _INTRO,
        "",
        f"cocarry {summary['cocarry_version']} · {len(summary['episodes'])} episodes: "
        f"{', '.join(p['scenarios'])} × {', '.join(p['volunteers'])} × "
        f"{plural(p['seeds'], 'seed', 'seeds')}.",
        "",
        headline(v),
        "",
        failures_headline(v),
        "",
        "## The paper's claims and what was measured",
        "",
        "| claim (Section VII-B) | measured | verdict |",
        "|---|---|---|",
    ]
    for c in (c for c in v.claims if c.group == "paper"):
        verdict = verdict_word(c) if c.holds else f"**{verdict_word(c)}**"
        lines.append(f"| {c.claim} | {c.measured} | {verdict} |")
    lines += [
        "",
        "## Per experiment (mean over volunteers and seeds)",
        "",
        _MEANS,
        "",
        "| " + " | ".join(_HEAD) + " |",
        "|" + "---|" * len(_HEAD),
    ]
    lines += ["| " + " | ".join(row) + " |" for row in _rows(summary)]
    lines += ["", "## Episodes that failed", ""]
    lines += _failure_lines(v)
    lines += ["", "## Figures", ""]
    for name in figures:
        lines += [
            f"![{_CAPTIONS.get(name, name)}]({name})",
            "",
            f"*{_CAPTIONS.get(name, name)}*",
            "",
        ]
    if "inference" in summary:
        lines += _inference_markdown(summary["inference"], v)
    lines += ["## What differs from the paper", ""] + [f"- {c}" for c in _CAVEATS]
    lines += [
        "",
        "Every episode's files are under `episodes/`; `summary.json` and `metrics.csv` "
        "hold all the numbers.",
        "",
    ]
    return "\n".join(lines)


def _html(summary: dict[str, Any], figures: list[str], out: Path) -> str:
    e = html.escape
    p = summary["protocol"]
    v = verdicts(summary)
    parts = [
        "<!doctype html><html><head><meta charset='utf-8'>",
        "<title>cocarry: the paper's experiments in simulation</title><style>",
        "body{font-family:sans-serif;max-width:1100px;margin:2em auto;line-height:1.4}",
        "table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #ccc;"
        "padding:4px 8px;text-align:left}th{background:#f3f3f3}.no{color:#b00;font-weight:bold}",
        "img{max-width:100%}</style></head><body>",
        "<h1>cocarry: the paper's experiments in simulation</h1>",
        f"<p>{_inline_html(_INTRO)}</p>",
        f"<p>cocarry {e(summary['cocarry_version'])} · {len(summary['episodes'])} episodes: "
        f"{e(', '.join(p['scenarios']))} × {e(', '.join(p['volunteers']))} × "
        f"{plural(p['seeds'], 'seed', 'seeds')}.</p>",
        f"<p><strong>{e(headline(v))}</strong> {e(failures_headline(v))}</p>",
        "<h2>The paper's claims and what was measured</h2><table>",
        "<tr><th>claim (Section VII-B)</th><th>measured</th><th>verdict</th></tr>",
    ]
    for c in (c for c in v.claims if c.group == "paper"):
        verdict = verdict_word(c) if c.holds else f"<span class='no'>{verdict_word(c)}</span>"
        parts.append(f"<tr><td>{e(c.claim)}</td><td>{e(c.measured)}</td><td>{verdict}</td></tr>")
    parts += [
        "</table>",
        "<h2>Per experiment (mean over volunteers and seeds)</h2>",
        f"<p>{e(_MEANS)}</p><table><tr>",
        "".join(f"<th>{e(h)}</th>" for h in _HEAD),
        "</tr>",
    ]
    for row in _rows(summary):
        parts.append("<tr>" + "".join(f"<td>{e(c)}</td>" for c in row) + "</tr>")
    parts.append(f"</table><h2>Episodes that failed</h2><p>{e(failures_headline(v))}</p>")
    for group, title in _GROUPS.items():
        failed = [f for f in v.failures if f.group == group]
        if failed:
            parts.append(f"<p>{e(title)}:</p><ul>")
            parts += [f"<li>{e(failure_line(f))}</li>" for f in failed]
            parts.append("</ul>")
    parts.append("<h2>Figures</h2>")
    for name in figures:
        data = base64.b64encode((out / name).read_bytes()).decode("ascii")
        caption = e(_CAPTIONS.get(name, name))
        parts.append(
            f"<figure><img alt='{caption}' src='data:image/png;base64,{data}'>"
            f"<figcaption>{caption}</figcaption></figure>"
        )
    if "inference" in summary:
        parts += _inference_html(summary["inference"], v)
    parts.append("<h2>What differs from the paper</h2><ul>")
    parts += [f"<li>{e(c)}</li>" for c in _CAVEATS]
    parts.append("</ul></body></html>\n")
    return "\n".join(parts)


def write_report(out: Path, summary: dict[str, Any], figures: list[str]) -> None:
    write_atomic(out / "report.md", _markdown(summary, figures).encode("utf-8"))
    write_atomic(out / "report.html", _html(summary, figures, out).encode("utf-8"))
