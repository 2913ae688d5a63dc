"""The report names what failed and why, says what its numbers are, and reads as prose."""

from cocarry.experiments.report import _html, _markdown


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
    assert "1 claim does not hold in this run" in md and "claim(s)" not in md
    assert "failed ones included" in md and "± is one standard deviation" in md
    page = _html(summary(True, 2), [], tmp_path)
    assert "<li>paper5 · volunteer3 · seed 6: stuck: tried back off</li>" in page
    assert "2 claims do not hold" in page
    assert "<em>Perception-Intention-Action" in page and "*Perception" not in page
    assert "Every episode succeeded." in _markdown(summary(False, 0), [])
