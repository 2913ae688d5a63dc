"""``trajectory.png`` drawn with Pillow: the role colours of what occurred, and only those."""

import numpy as np
from PIL import Image

from cocarry.experiments.episode.loop import run_episode
from cocarry.experiments.reports.picture import ROLE_COLOURS, rgba, role_runs, trajectory_picture
from cocarry.humans.profiles import get_profile
from cocarry.scenarios.loader import load_scenario


def test_role_runs_join_at_a_change_and_skip_ticks_without_frame_c():
    roles = ["neutral", "neutral", "collaborative", "collaborative", "neutral", "neutral"]
    running = [True, True, True, True, False, True]
    # 0-1 neutral, 1-2 neutral (tick 1's role), 2-3 collaborative; tick 4 has no frame C
    assert role_runs(roles, running) == [(0, 2), (2, 3)]
    assert role_runs(["slave"] * 3, [True] * 3) == [(0, 2)]
    assert role_runs(["slave"], [True]) == []


def colour_pixels(path, colour: str) -> int:
    image = np.asarray(Image.open(path).convert("RGB"))
    return int(np.all(image == rgba(colour)[:3], axis=-1).sum())


def test_the_picture_shows_the_roles_that_occur_and_no_other(tmp_path):
    loaded = load_scenario("paper4")
    result = run_episode(loaded, get_profile("volunteer1"), 0)
    path = tmp_path / "trajectory.png"
    trajectory_picture(result, loaded, path)
    occurred = set(result.trace.column("role_human"))
    assert "collaborative" in occurred and "master" not in occurred
    for role, colour in ROLE_COLOURS.items():
        if role in occurred:
            assert colour_pixels(path, colour) > 20, role  # its stretch, and its legend row
        elif role != "slave":  # slave's colour is the route's
            assert colour_pixels(path, colour) == 0, role
    width, height = Image.open(path).size
    assert 900 <= width <= 1200 and 500 <= height <= 900


def test_a_title_names_the_scenario_by_its_name():
    from cocarry.experiments.reports.picture import title_name

    assert title_name("paper3", "paper3") == "paper3"
    assert title_name("runs/lab-3.yaml", "corridor test") == "corridor test (lab-3.yaml)"
    assert title_name("/maps/lab-3.yaml", "lab-3") == "lab-3"


def test_simulate_names_its_folder_after_the_scenarios_name(tmp_path, monkeypatch):
    from typer.testing import CliRunner

    from cocarry.cli import app
    from cocarry.scenarios.loader import builtin_text

    monkeypatch.chdir(tmp_path)
    text = builtin_text("paper1").replace("name: paper1", "name: corridor test", 1)
    assert "name: corridor test" in text
    (tmp_path / "lab-3.yaml").write_text(text)
    result = CliRunner().invoke(app, ["simulate", "lab-3.yaml"])
    assert result.exit_code == 0, result.output
    assert (
        tmp_path / "cocarry-episodes" / "corridor_test-volunteer1-s0" / "episode.json"
    ).is_file()
    assert result.output.startswith("corridor test · volunteer1 · seed 0:")
