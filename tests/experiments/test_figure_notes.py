"""Every figure says what it shows: its legend and axis names are read back from the saved
PNG (the notes each figure writes into it), and every mark drawn has its legend entry
and every axis with a scale its unit."""

import json
import re

import numpy as np
import pytest
from PIL import Image

from cocarry.experiments.reports.drawing import NOTES_KEY
from tests.experiments.test_run_figures import episode, shares, write_trace

UNIT = re.compile(r"\((?:%|[^()]*[A-Za-zµ·/][^()]*)\)$")  # "(m)", "(N·s)", "(%)"


def notes_of(path) -> dict:
    with Image.open(path) as image:
        return json.loads(image.text[NOTES_KEY])


def check(notes: dict, y_only: bool = False) -> None:
    """Every mark in the legend; every named axis with its unit; a title."""
    assert notes["title"], notes
    missing = [m for m in notes["marks"] if m not in notes["legend"]]
    assert missing == [], f"drawn without a legend entry: {missing}"
    for axes in notes["axes"]:
        for which in ("y",) if y_only else ("x", "y"):
            name = axes[which]
            if axes.get(f"{which}_categories") or axes.get(f"{which}_shared"):
                continue  # named by its ticks, or by its neighbour's axis
            assert UNIT.search(name), f"{which} axis {name!r} has no unit"


@pytest.fixture(scope="module")
def paper_episodes():
    from cocarry.experiments.episode.loop import run_episode
    from cocarry.humans import get_profile
    from cocarry.scenarios import load_scenario

    return {
        name: (run_episode(load_scenario(name), get_profile("volunteer1"), 0), load_scenario(name))
        for name in ("paper3", "paper5")
    }


@pytest.mark.parametrize("name", ["paper3", "paper5"])
def test_the_episode_picture_explains_every_mark(paper_episodes, name, tmp_path):
    from cocarry.experiments.reports.picture import trajectory_picture

    result, loaded = paper_episodes[name]
    path = tmp_path / "trajectory.png"
    trajectory_picture(result, loaded, path)
    notes = notes_of(path)
    check(notes)
    expected = {"goal", "robot", "person", "the pair every 2 s", "route", "obstacle"}
    if name == "paper3":
        expected |= {"sign (only the person reads it)", "the region it closes",
                     "where it can be read"}  # fmt: skip
    else:
        expected |= {"narrow passage"}
    assert expected <= set(notes["marks"])
    assert notes["axes"] == [{"x": "x (m)", "y": "y (m)"}]


def test_a_contact_has_its_legend_entry(paper_episodes, tmp_path):
    from cocarry.experiments.reports.picture import trajectory_picture

    result, loaded = paper_episodes["paper3"]
    result.contacts = [{"t": 3.0, "body": "bar", "x": 3.0, "y": 3.0}]
    path = tmp_path / "trajectory.png"
    try:
        trajectory_picture(result, loaded, path)
    finally:
        result.contacts = []
    assert "contact" in notes_of(path)["marks"] and "contact" in notes_of(path)["legend"]


@pytest.fixture
def run_traces(tmp_path):
    t = np.arange(0, 5, 0.01)
    episodes, traces = [], {}
    for scenario in ("paper1", "paper3", "paper4", "paper5"):
        for human in ("volunteer1", "volunteer2"):
            roles = ["collaborative"] * 250 + ["adversarial"] * 250
            folder = write_trace(tmp_path / scenario / human, t, roles)
            sign = {"sign_seen_s": 1.0} if scenario in ("paper3", "paper4") else {}
            episodes.append(
                episode(scenario, human, shares(collaborative=0.5, adversarial=0.5), **sign)
            )
            traces[(scenario, human, 0)] = folder
    return episodes, traces


def test_every_figure_of_the_run_explains_every_mark(run_traces, tmp_path):
    from cocarry.experiments.reports.run_figures import FIGURES

    episodes, traces = run_traces
    for name, draw in FIGURES.items():
        path = tmp_path / name
        draw(episodes, traces, path)
        notes = notes_of(path)
        check(notes)
        assert notes["legend"], name
    force = notes_of(tmp_path / "force_map3_vs_map4.png")
    assert all(a["y"] == "the person's force on the bar (N)" for a in force["axes"])
    assert any(m.startswith("sign seen") for m in force["marks"])
    timelines = notes_of(tmp_path / "role_timelines.png")
    assert "seed 0" in timelines["title"]  # it says which seed it shows
    maps = notes_of(tmp_path / "trajectories.png")
    assert {"goal", "sign (only the person reads it)", "narrow passage"} <= set(maps["legend"])


def test_the_sweep_figure_names_its_metrics_with_units(tmp_path):
    from cocarry.experiments.batches.sweep import LABELS, PLOTTED, _plot

    rows = [
        {"awareness.w_h": w, "success": True, "time_s": 10.0 + w, "mean_human_force_N": 5.0,
         "human_effort_Ns": 50.0, "seed": 0}
        for w in (0.5, 1.0, 2.0)
    ]  # fmt: skip
    path = tmp_path / "sweep.png"
    _plot(rows, ["awareness.w_h"], path, "paper2")
    notes = notes_of(path)
    check(notes, y_only=True)  # x: the parameter's own path
    assert [a["y"] for a in notes["axes"]] == [LABELS[m][1] for m in PLOTTED]
    assert not any(m in a["y"] for a in notes["axes"] for m in PLOTTED)  # no raw field names


def test_the_inference_figure_explains_its_bars_and_dots(tmp_path):
    from cocarry.experiments.reports.figures import inference_figure

    conditions = ("map3_paper", "map3_inferred", "map4_buttons")
    cell = {"effort_sign_to_replan_Ns": 100.0, "sign_to_replan_s": 5.0}
    section = {
        "per_volunteer": {h: dict.fromkeys(conditions, cell) for h in ("volunteer1",)},
        "rows": [{"human": "volunteer1", "seed": 0, **dict.fromkeys(conditions, cell)}],
    }
    path = tmp_path / "inference.png"
    inference_figure(section, path)
    notes = notes_of(path)
    check(notes, y_only=True)  # x: the volunteers
    assert "one seed" in notes["legend"] and len(notes["legend"]) == 4


def test_the_matplotlib_and_pillow_figures_share_one_font():
    import matplotlib.pyplot as plt
    from matplotlib import font_manager

    from cocarry.experiments.reports import figures  # noqa: F401 (sets the style)
    from cocarry.experiments.reports.drawing import FONT_FILE

    used = font_manager.findfont(plt.rcParams["font.family"][0])
    assert FONT_FILE is not None and used.endswith("DejaVuSans.ttf")
    assert FONT_FILE.endswith("DejaVuSans.ttf")


def test_the_animation_and_the_layout_explain_their_marks(paper_episodes, tmp_path):
    import gc
    import warnings

    import matplotlib.pyplot as plt

    from cocarry.experiments.reports.figures import animation_figure, figure_notes, layout_figure

    result, loaded = paper_episodes["paper3"]
    with warnings.catch_warnings():  # the animation is looked at, not rendered
        warnings.simplefilter("ignore", UserWarning)
        fig, anim = animation_figure(result, loaded)
        notes = figure_notes(fig)
        plt.close(fig)
        del anim
        gc.collect()
    notes["title"] = "animated"  # its title is each frame's time
    check(notes)
    assert {"F_E (environment)", "f_h (person)", "F_Des (desired)", "goal", "robot",
            "sign (only the person reads it)"} <= set(notes["legend"])  # fmt: skip
    path = tmp_path / "layout.png"
    layout_figure(loaded, path)
    check(notes_of(path))
    assert "the region it closes" in notes_of(path)["legend"]
