"""The run's figures, drawn with Pillow from episode metrics and traces on disk: what
they show is read back from their pixels."""

import csv

import numpy as np
from PIL import Image

from cocarry.experiments.reports.drawing import rgba
from cocarry.experiments.reports.picture import ROLE_COLOURS
from cocarry.experiments.reports.run_figures import (
    VOLUNTEER_COLOURS,
    force_figure,
    role_timelines,
    roles_figure,
    trajectories_figure,
)
from cocarry.experiments.reports.summary import ROLES


def shares(**given):
    return {r: given.get(r, 0.0) for r in ROLES}


def episode(scenario, human, roles, seed=0, **extra):
    return {"scenario": scenario, "human": human, "seed": seed, "roles": roles, **extra}


def write_trace(folder, t, roles, force=None, xy=None):
    folder.mkdir(parents=True)
    force = np.full(len(t), 5.0) if force is None else force
    xy = np.column_stack([np.linspace(1, 6, len(t)), np.full(len(t), 2.0)]) if xy is None else xy
    with (folder / "trace.csv").open("w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["t", "c_x", "c_y", "human_force_N", "role_human"])
        out.writerows(zip(t, xy[:, 0], xy[:, 1], force, roles, strict=True))
    return folder


def pixels(path, colour):
    image = np.asarray(Image.open(path).convert("RGB"))
    return int(np.all(image == np.array(rgba(colour)[:3]), axis=2).sum())


def test_the_bars_are_as_tall_as_the_shares(tmp_path):
    episodes = [
        episode("paper3", "volunteer1", shares(adversarial=0.75, collaborative=0.25)),
        episode("paper4", "volunteer1", shares(collaborative=1.0)),
    ]
    path = tmp_path / "roles.png"
    roles_figure(episodes, path)
    red, green = (
        pixels(path, ROLE_COLOURS["adversarial"]),
        pixels(path, ROLE_COLOURS["collaborative"]),
    )
    assert abs(red / green - 0.75 / 1.25) < 0.05  # 75 % of one bar against 125 %
    assert pixels(path, ROLE_COLOURS["master"]) < 0.02 * red  # its legend's swatch only


def test_a_timeline_is_coloured_by_the_role_at_each_time(tmp_path):
    t = np.round(np.arange(0, 10, 0.01), 2)
    roles = np.where(t < 2.5, "master", "slave")  # a quarter master, then slave
    folder = write_trace(tmp_path / "e", t, roles)
    path = tmp_path / "timeline.png"
    role_timelines(
        [episode("paper1", "volunteer1", {})], {("paper1", "volunteer1", 0): folder}, path
    )
    master, slave = pixels(path, ROLE_COLOURS["master"]), pixels(path, ROLE_COLOURS["slave"])
    assert abs(master / slave - 1 / 3) < 0.05
    assert pixels(path, ROLE_COLOURS["adversarial"]) < 0.05 * master  # its swatch only


def test_each_volunteer_is_drawn_in_its_colour_on_every_map(tmp_path):
    t = np.round(np.arange(0, 5, 0.01), 2)
    episodes, traces = [], {}
    for human, seed in (("volunteer1", 0), ("volunteer2", 1)):
        for scenario in ("paper3", "paper4"):
            xy = np.column_stack([np.linspace(1, 6, len(t)), np.full(len(t), 1.0 + 3 * seed)])
            folder = write_trace(tmp_path / f"{scenario}-{human}", t, ["neutral"] * len(t),
                                 force=10 + 5 * np.sin(t + seed), xy=xy)  # fmt: skip
            episodes.append(episode(scenario, human, shares(neutral=1.0), seed, sign_seen_s=1.0))
            traces[(scenario, human, seed)] = folder
    for draw, name in ((force_figure, "force.png"), (trajectories_figure, "paths.png")):
        draw(episodes, traces, tmp_path / name)
        drawn = [pixels(tmp_path / name, c) for c in VOLUNTEER_COLOURS]
        assert drawn[0] > 50 and drawn[1] > 50, name  # two volunteers' lines …
        assert drawn[2] == 0, name  # … and no third
