"""Files a user hands in beyond scenarios (map_server maps, topic mappings, live
configurations), and the YAML of scenarios themselves: each bad one exits 2 within a time
bound, with one line naming the file, and writes nothing (``cocarry.yamlfiles``)."""

import os
import subprocess
import sys
import time

import numpy as np
import pytest
from PIL import Image

from cocarry.io.rosmap import MapError, load_ros_map
from cocarry.scenarios import ScenarioError, load_scenario

SCENARIO = """name: withmap
map: map.yaml
start: {robot: [1.0, 1.0, 0.0]}
goal: [3.0, 1.0]
"""


def cocarry(*args, cwd, timeout=60):
    """``cocarry ARGS`` as a fresh process: (exit code, stderr lines, seconds)."""
    start = time.monotonic()
    r = subprocess.run(
        [sys.executable, "-m", "cocarry", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )
    return r.returncode, r.stderr.strip().splitlines(), time.monotonic() - start


def refused(tmp_path, args, *needles):
    code, lines, seconds = cocarry(*args, cwd=tmp_path)
    assert code == 2, lines
    assert len(lines) == 1, lines
    for needle in needles:
        assert needle in lines[0], (needle, lines[0])
    assert "Traceback" not in lines[0]
    assert seconds < 30
    assert not (tmp_path / "out").exists()


def write_map(folder, pixels=None, image="map.pgm", **meta):
    pixels = np.full((40, 80), 254, dtype=np.uint8) if pixels is None else pixels
    if image == "map.pgm":
        Image.fromarray(pixels).save(folder / image)
    fields = {"image": image, "resolution": 0.05, "origin": [0.0, 0.0, 0.0], **meta}
    (folder / "map.yaml").write_text("".join(f"{k}: {v}\n" for k, v in fields.items()))
    return folder / "map.yaml"


def simulate(tmp_path, scenario_text=SCENARIO):
    (tmp_path / "s.yaml").write_text(scenario_text)
    return ["simulate", "s.yaml", "--out", "out"]


def given_as(tmp_path, where: str, data: bytes) -> tuple[list[str], str]:
    """``data`` as the map YAML (of a scenario using it), the ``--topics`` file of a replay
    or a live configuration; the command that reads it, and the file's name."""
    if where == "map":
        write_map(tmp_path)
        (tmp_path / "map.yaml").write_bytes(data)
        return simulate(tmp_path), "map.yaml"
    name = f"{where}.yaml"
    (tmp_path / name).write_bytes(data)
    if where == "topics":
        return ["replay", "x.mcap", "--topics", name, "--out", "out"], name
    return ["live", "--config", name, "--dry-run"], name


# --- hangs: what is not a regular file is never read --------------------------------------


def test_a_fifo_as_the_map_yaml_is_refused_at_once(tmp_path):
    os.mkfifo(tmp_path / "map.yaml")
    refused(tmp_path, simulate(tmp_path), "map.yaml", "not a regular file")


def test_a_fifo_as_the_map_image_is_refused_at_once(tmp_path):
    write_map(tmp_path, image="fifo.pgm")
    os.mkfifo(tmp_path / "fifo.pgm")
    refused(tmp_path, simulate(tmp_path), "fifo.pgm", "not a regular file")


def test_a_fifo_as_the_topic_mapping_is_refused_at_once(tmp_path):
    os.mkfifo(tmp_path / "topics.yaml")
    refused(tmp_path, ["replay", "x.mcap", "--topics", "topics.yaml", "--out", "out"],
            "topics.yaml", "not a regular file")  # fmt: skip


def test_a_folder_as_the_live_configuration_is_refused(tmp_path):
    (tmp_path / "live.yaml").mkdir()
    refused(tmp_path, ["live", "--config", "live.yaml", "--dry-run"], "live.yaml", "a folder")


# --- anchors and aliases, duplicate keys ---------------------------------------------------


@pytest.mark.parametrize("where", ["map", "topics", "live"])
def test_anchors_and_aliases_are_refused_in_every_file(tmp_path, where):
    if where == "map":
        write_map(tmp_path)
        (tmp_path / "map.yaml").write_text(
            "image: map.pgm\nresolution: &r 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: *r\n"
        )
        args = simulate(tmp_path)
    elif where == "topics":
        (tmp_path / "topics.yaml").write_text("wrench: &w /a\nodom: *w\n")
        args = ["replay", "x.mcap", "--topics", "topics.yaml", "--out", "out"]
    else:
        (tmp_path / "live.yaml").write_text("scenario: &s paper1\nmaster_uri: *s\n")
        args = ["live", "--config", "live.yaml", "--dry-run"]
    refused(tmp_path, args, "anchors and aliases are not allowed", "line ")


@pytest.mark.parametrize(
    ("where", "text"),
    [
        ("scenario", "name: twice\nrobot_mode: pia\nrobot_mode: teacher\n"),
        ("map", "image: map.pgm\nresolution: 0.05\nresolution: 0.1\norigin: [0, 0, 0]\n"),
        ("topics", "wrench: /a\nwrench: /b\n"),
        ("live", "scenario: paper1\nrate_hz: 100\nrate_hz: 50\n"),
    ],
)
def test_a_key_given_twice_is_refused(tmp_path, where, text):
    if where == "scenario":
        args = simulate(tmp_path, "arena: {width: 6, height: 5}\nstart: {robot: [1, 1.5, 0]}\n"
                        "goal: [4, 1.5]\n" + text)  # fmt: skip
    else:
        args, _ = given_as(tmp_path, where, text.encode())
    refused(tmp_path, args, "is given twice")


# --- binary, non-UTF-8, one-line syntax errors ---------------------------------------------


@pytest.mark.parametrize("where", ["map", "topics", "live"])
def test_binary_files_are_refused_as_not_text(tmp_path, where):
    args, _ = given_as(tmp_path, where, bytes(range(256)) * 4)
    refused(tmp_path, args, "not a text file")


@pytest.mark.parametrize("where", ["map", "topics", "live"])
def test_a_yaml_syntax_error_is_one_line_with_line_and_column(tmp_path, where):
    text = "a: [1, 2\nb: 3\n"
    args, name = given_as(tmp_path, where, text.encode())
    refused(tmp_path, args, name, "line 2, column")


# --- numbers as people write them, and yes/no where a number belongs ----------------------


def test_yes_where_a_number_belongs_is_refused_and_6e1_is_a_number(tmp_path):
    base = "name: n\narena: {width: 6, height: 5}\nstart: {robot: [1, 1.5, 0]}\ngoal: [4, 1.5]\n"
    (tmp_path / "yes.yaml").write_text(base + "time_limit_s: yes\n")
    with pytest.raises(ScenarioError, match=r"time_limit_s.*yes/no"):
        load_scenario(tmp_path / "yes.yaml")
    (tmp_path / "sixty.yaml").write_text(base + "time_limit_s: 6e1\n")
    assert load_scenario(tmp_path / "sixty.yaml").scenario.time_limit_s == 60.0


# --- maps read right -----------------------------------------------------------------------


def test_a_16_bit_pgm_reads_its_unknown_cells_as_blocked(tmp_path):
    # 16-bit grey: free 254·257, unknown 205·257, occupied 0 (map_server scales by 257)
    pixels = np.full((4, 6), 254 * 257, dtype=np.uint16)
    pixels[1, 2] = 205 * 257  # unknown: between the thresholds
    pixels[2, 4] = 0
    Image.fromarray(pixels).save(tmp_path / "wide.pgm")
    (tmp_path / "map.yaml").write_text("image: wide.pgm\nresolution: 0.5\norigin: [0, 0, 0]\n")
    m = load_ros_map(tmp_path / "map.yaml")
    blocked = m.blocked[::-1]  # back to image rows
    assert blocked[1, 2] and blocked[2, 4]
    assert blocked.sum() == 2


def test_an_arena_larger_than_the_map_is_blocked_where_the_map_does_not_reach(tmp_path):
    write_map(tmp_path, np.full((80, 80), 254, dtype=np.uint8))  # 4 × 4 m of free floor
    text = (
        "name: big\nmap: map.yaml\narena: {width: 8, height: 4}\n"
        "start: {robot: [1, 1.2, 0]}\ngoal: [2.5, 2.0]\n"
    )
    (tmp_path / "s.yaml").write_text(text)
    loaded = load_scenario(tmp_path / "s.yaml")
    grid = loaded.grid
    assert not grid.occupied[grid.cell_of(2.0, 2.0)]  # on the map: free
    assert grid.occupied[grid.cell_of(6.0, 2.0)]  # beyond the image: unknown, blocked


def test_a_map_error_names_the_image_too_large_for_the_image_library(tmp_path, monkeypatch):
    from PIL import Image as PILImage

    write_map(tmp_path)
    monkeypatch.setattr(PILImage, "MAX_IMAGE_PIXELS", 100)  # a bomb, as Pillow sees one
    with pytest.raises(MapError, match="too large"):
        load_ros_map(tmp_path / "map.yaml")


# --- every size and time bounded before the work starts -----------------------------------

BOUNDED = "name: n\narena: {width: 6, height: 5}\nstart: {robot: [1, 1.5, 0]}\ngoal: [4, 1.5]\n"


@pytest.mark.parametrize(
    ("extra", "needle"),
    [
        ("time_limit_s: 1.0e9\n", "beyond the limit of 3600 s"),
        ("time_limit_s: 1.0e307\n", "beyond the limit of 3600 s"),
        ("sim: {control_hz: 1.0e6}\n", "outside the limits of 1 to 1000 Hz"),
        ("time_limit_s: 3000\nsim: {control_hz: 1000}\n", "beyond the limit of 1,000,000"),
        ("params: {planner: {resolution_m: 0.001}}\n", "planner cells"),
    ],
)
def test_time_rate_and_cells_are_bounded_at_load(tmp_path, extra, needle):
    (tmp_path / "s.yaml").write_text(BOUNDED + extra)
    start = time.monotonic()
    with pytest.raises(ScenarioError, match=needle):
        load_scenario(tmp_path / "s.yaml")
    assert time.monotonic() - start < 10


def test_too_many_obstacles_and_a_huge_map_resolution_are_refused(tmp_path):
    rows = "".join(
        f"  - {{type: circle, center: [{1 + (i % 90) * 2}, {1 + (i // 90) * 2}], radius: 0.1}}\n"
        for i in range(5001)
    )
    (tmp_path / "many.yaml").write_text(
        "name: many\narena: {width: 200, height: 200}\nstart: {robot: [0.5, 197, 0]}\n"
        "goal: [190, 197]\nparams: {planner: {resolution_m: 0.1}}\nobstacles:\n" + rows
    )
    with pytest.raises(ScenarioError, match="too many"):
        load_scenario(tmp_path / "many.yaml")
    write_map(tmp_path, resolution=1e9)
    (tmp_path / "s.yaml").write_text(SCENARIO)
    with pytest.raises(ScenarioError, match="beyond the limit of 10 m"):
        load_scenario(tmp_path / "s.yaml")


def test_the_cycles_own_numbers_can_be_set_in_params_and_bad_passages_are_refused(tmp_path):
    (tmp_path / "p.yaml").write_text(
        BOUNDED + "params: {stale_timeout_s: 0.2, safety_force_N: 150}\n"
    )
    params = load_scenario(tmp_path / "p.yaml").cycle_params
    assert (params.stale_timeout_s, params.safety_force_N) == (0.2, 150.0)
    (tmp_path / "typo.yaml").write_text(BOUNDED + "params: {stale_timeout: 0.2}\n")
    with pytest.raises(ScenarioError, match="did you mean 'stale_timeout_s'"):
        load_scenario(tmp_path / "typo.yaml")
    bow_tie = "passages:\n  - region: {type: polygon, points: [[1, 1], [2, 2], [2, 1], [1, 2]]}\n"
    (tmp_path / "bow.yaml").write_text(BOUNDED + bow_tie)
    with pytest.raises(ScenarioError, match=r"passages\[0\]\.region.*not a valid polygon"):
        load_scenario(tmp_path / "bow.yaml")


# --- export: a bad episode is skipped with a word, a cut trace exported without its stub ---


@pytest.fixture(scope="module")
def two_episodes(tmp_path_factory):
    from typer.testing import CliRunner

    from cocarry.cli import app

    root = tmp_path_factory.mktemp("runs")
    for name in ("a", "b"):
        result = CliRunner().invoke(app, ["simulate", "paper1", "--out", str(root / name)])
        assert result.exit_code == 0, result.output
    return root


@pytest.mark.parametrize("bad", ["[1, 2]", '{"seed": "x"}', "{not json"])
def test_one_bad_episode_json_is_skipped_with_a_warning(two_episodes, tmp_path, bad):
    import shutil

    root = tmp_path / "runs"
    shutil.copytree(two_episodes, root)
    (root / "b" / "episode.json").write_text(bad)
    code, lines, _ = cocarry("export", "runs", "--format", "csv", "--out", "t.csv", cwd=tmp_path)
    assert code == 0, lines
    skipped = [line for line in lines if "skipped" in line and "episode.json" in line]
    # each is skipped by name (a seed that is not an integer too: it was exported as -1)
    assert len(skipped) == 1, lines
    assert any("exported 1 of 2 episodes; 1 skipped" in line for line in lines), lines
    assert (tmp_path / "t.csv").exists()


def test_a_truncated_trace_is_exported_without_its_cut_row_and_says_so(two_episodes, tmp_path):
    import shutil

    root = tmp_path / "runs"
    shutil.copytree(two_episodes, root)
    trace = root / "a" / "trace.csv"
    data = trace.read_bytes()
    trace.write_bytes(data[: len(data) - 200])  # cut inside the last row
    code, lines, _ = cocarry("export", "runs", "--format", "csv", "--out", "t.csv", cwd=tmp_path)
    assert code == 0
    assert any("cut short" in line for line in lines), lines
