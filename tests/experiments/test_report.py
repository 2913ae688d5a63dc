"""The report names what failed and why, says what its numbers are, and reads as prose."""

from cocarry.experiments.reports.report import _html, _markdown


def summary(failed: bool, disagree: int) -> dict:
    ok = {"scenario": "paper1", "human": "volunteer1", "seed": 0, "success": True, "failure": ""}
    bad = {
        "scenario": "paper5",
        "human": "volunteer3",
        "seed": 6,
        "success": False,
        "failure": "stuck: tried back off",
    }
    return {
        "cocarry_version": "0",
        "protocol": {"scenarios": ["paper1", "paper5"], "volunteers": ["volunteer1"], "seeds": 1},
        "episodes": [ok, bad] if failed else [ok],
        "by_scenario": {},
        "paper_checks": [
            {"claim": f"claim {i}", "measured": "x", "holds": i >= disagree} for i in range(3)
        ],
    }


def test_the_failed_episodes_are_named_with_their_reason(tmp_path):
    md = _markdown(summary(True, 1), [])
    assert "- paper5 · volunteer3 · seed 6: stuck: tried back off" in md
    assert "(episodes/paper5/volunteer3/seed6)" in md  # where its files are
    assert "1 claim does not hold in this run, of 3: claim 0." in md and "claim(s)" not in md
    assert "failed ones included" in md and "± is one standard deviation" in md
    assert "× 1 seed." in md and "1 seeds" not in md
    page = _html(summary(True, 2), [], tmp_path)
    assert "<li>paper5 · volunteer3 · seed 6: stuck: tried back off" in page
    assert "2 claims do not hold" in page
    assert "<em>Perception-Intention-Action" in page and "*Perception" not in page
    assert "Every episode succeeded (1 episode)." in _markdown(summary(False, 0), [])


def _with_inference(base: dict) -> dict:
    """A run with --infer whose held-out adversary failed twice and one of whose
    inference claims does not hold, while every paper claim agrees."""
    conditions = ("map3_paper", "map3_inferred", "map4_buttons")
    failed = [{"scenario": "heldout/adversary", "human": "volunteer2", "seed": s} for s in (0, 1)]
    for f in failed:
        f["failure"] = "stuck: tried back off"
        f["folder"] = f"inference/heldout/adversary/volunteer2/seed{f['seed']}"
    base["inference"] = {
        "checks": [
            {"claim": "inference cuts the effort", "measured": "0.4 of map 3's", "holds": True},
            {"claim": "no false inference", "measured": "held-out: 2", "holds": False},
        ],
        "episodes": 4,
        "succeeded": 2,
        "failed": failed,
        "rows": [],
        "means": {c: dict.fromkeys(_MEASURES) for c in conditions},
        "false_triggers": {},
    }
    return base


_MEASURES = (
    "effort_sign_to_replan_Ns", "sign_to_replan_s", "peak_human_force_N", "human_effort_Ns",
    "success",
)  # fmt: skip


def test_terminal_report_and_summary_say_the_same_on_every_claim_and_failure(tmp_path):
    import json

    from cocarry.experiments.reports.verdicts import terminal_lines, verdicts

    run = _with_inference(summary(True, 0))
    # the summary as summary.json holds it: the verdicts come from it alone
    v = verdicts(json.loads(json.dumps(run)))
    assert [c.holds for c in v.claims] == [True, True, True, True, False]
    assert len(v.failures) == 3  # one of the protocol, two with the inference on
    terminal = "\n".join(terminal_lines(v))
    md = _markdown(run, [])
    page = _html(run, [], tmp_path)
    outputs = {"terminal": terminal, "report.md": md, "report.html": page}
    for name, text in outputs.items():
        # none of them says everything held or succeeded
        assert "Every claim holds" not in text, name
        assert "Every episode succeeded" not in text, name
        assert "1 claim does not hold in this run, of 5: no false inference." in text, name
        for f in v.failures:
            assert f"{f.scenario} · {f.human} · seed {f.seed}: {f.reason} ({f.folder})" in text, (
                name
            )
        for c in v.claims:
            assert c.claim in text, name
    assert "[does not hold] no false inference: held-out: 2" in terminal
    assert "| no false inference | held-out: 2 | **does not hold** |" in md
    assert "<span class='no'>does not hold</span>" in page
    assert "1/2 episodes of the paper's protocol succeeded" in terminal
    assert "2/4 episodes with the inference on" in terminal
    assert "3 episodes failed: 1 of the 2 episodes of the paper's protocol; 2 of the 4" in md


def test_a_clean_run_says_so_everywhere(tmp_path):
    from cocarry.experiments.reports.verdicts import terminal_lines, verdicts

    run = summary(False, 0)
    terminal = "\n".join(terminal_lines(verdicts(run)))
    for text in (terminal, _markdown(run, []), _html(run, [], tmp_path)):
        assert "Every claim holds in this run (3 claims)." in text
    assert "does not" not in terminal
