"""What a run concluded, computed once from its summary: every output reads this.

The terminal, ``report.md`` and ``report.html`` all render :func:`verdicts` of the same
summary (the one written to ``summary.json``), so they cannot disagree on a claim, a
failure or a count. The verdicts are a pure function of the summary, so a reader of
``summary.json`` gets the same ones from it.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from cocarry.experiments.episode.folders import episode_folder


class Claim(NamedTuple):
    """One claim checked: the paper's (Section VII-B) or the inference's (``--infer``)."""

    group: str  # "paper" or "inference"
    claim: str
    measured: str
    holds: bool


class Failure(NamedTuple):
    """One episode that did not succeed, and where its files are."""

    group: str  # "protocol" or "inference"
    scenario: str
    human: str
    seed: int
    reason: str
    folder: str


class Count(NamedTuple):
    """How many episodes of a group succeeded."""

    group: str
    label: str
    succeeded: int
    episodes: int


class Verdicts(NamedTuple):
    claims: list[Claim]
    failures: list[Failure]
    counts: list[Count]

    @property
    def not_holding(self) -> list[Claim]:
        return [c for c in self.claims if not c.holds]


def verdicts(summary: dict[str, Any]) -> Verdicts:
    """The claims, the failed episodes and the counts of a run's summary."""
    checks = summary["paper_checks"]
    claims = [Claim("paper", c["claim"], c["measured"], c["holds"]) for c in checks]
    episodes = summary["episodes"]
    failures = [
        Failure(
            "protocol",
            e["scenario"],
            e["human"],
            e["seed"],
            e.get("failure") or "no success",
            episode_folder(e["scenario"], e["human"], e["seed"]),
        )
        for e in episodes
        if not e["success"]
    ]
    counts = [
        Count(
            "protocol",
            "episodes of the paper's protocol",
            sum(bool(e["success"]) for e in episodes),
            len(episodes),
        )
    ]
    section = summary.get("inference")
    if section is not None:
        claims += [
            Claim("inference", c["claim"], c["measured"], c["holds"]) for c in section["checks"]
        ]
        failures += [
            Failure(
                "inference",
                f["scenario"],
                f["human"],
                f["seed"],
                f.get("failure") or "no success",
                f.get("folder", ""),
            )
            for f in section["failed"]
        ]
        counts.append(
            Count(
                "inference",
                "episodes with the inference on (the paper's maps and the held-out ones)",
                section["succeeded"],
                section["episodes"],
            )
        )
    return Verdicts(claims, failures, counts)


def plural(n: int, one: str, many: str) -> str:
    return f"{n} {one if n == 1 else many}"


def headline(v: Verdicts) -> str:
    """One sentence on the claims, naming those that do not hold."""
    wrong = v.not_holding
    if not wrong:
        return f"Every claim holds in this run ({plural(len(v.claims), 'claim', 'claims')})."
    return (
        f"{plural(len(wrong), 'claim does not hold', 'claims do not hold')} in this run, "
        f"of {len(v.claims)}: " + "; ".join(c.claim for c in wrong) + "."
    )


def failures_headline(v: Verdicts) -> str:
    """One sentence on the episodes: every one succeeded, or how many failed."""
    if not v.failures:
        total = sum(c.episodes for c in v.counts)
        return f"Every episode succeeded ({plural(total, 'episode', 'episodes')})."
    parts = [
        f"{c.episodes - c.succeeded} of the {c.episodes} {c.label}"
        for c in v.counts
        if c.succeeded < c.episodes
    ]
    return f"{plural(len(v.failures), 'episode', 'episodes')} failed: " + "; ".join(parts) + "."


def failure_line(f: Failure) -> str:
    where = f" ({f.folder})" if f.folder else ""
    return f"{f.scenario} · {f.human} · seed {f.seed}: {f.reason}{where}"


def verdict_word(c: Claim) -> str:
    """The paper's claims agree (or not) with what was measured; the inference's hold."""
    if c.group == "paper":
        return "agrees" if c.holds else "does not agree"
    return "holds" if c.holds else "does not hold"


def terminal_lines(v: Verdicts, most: int = 10) -> list[str]:
    """What ``cocarry run`` prints at its end."""
    lines = [f"{c.succeeded}/{c.episodes} {c.label} succeeded" for c in v.counts]
    for group in ("protocol", "inference"):
        failed = [f for f in v.failures if f.group == group]
        lines += [f"  failed: {failure_line(f)}" for f in failed[:most]]
        if len(failed) > most:
            lines.append(f"  … and {len(failed) - most} more (all in report.md)")
    for c in v.claims:
        lines.append(f"  [{verdict_word(c)}] {c.claim}: {c.measured}")
    lines.append(headline(v))
    return lines
