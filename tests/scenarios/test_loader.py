"""The strict scenario loader and the CLI's answer to bad scenario files."""

import math

import pytest
import yaml
from typer.testing import CliRunner

from cocarry.cli import app
from cocarry.scenarios import BUILTIN, ScenarioError, load_scenario, parse_scenario
from cocarry.scenarios.loader import builtin_text
from cocarry.types import Mode

GOOD = """\
name: tiny
arena: {width: 5.0, height: 4.0}
obstacles:
  - {type: rectangle, center: [2.5, 2.0], size: [0.4, 0.4]}
start: {robot: [0.6, 0.6, 0.0]}
goal: [3.8, 2.8]
"""


def test_every_builtin_scenario_loads_with_its_mode():
    modes = {name: load_scenario(name).cycle_params.mode for name in BUILTIN}
    assert modes == {
        "paper1": Mode.TEACHER,
        "paper2": Mode.SLAVE,
        "paper3": Mode.PIA,
        "paper4": Mode.PIA,
        "paper5": Mode.PIA,
    }
    assert not load_scenario("paper3").scenario.buttons_enabled
    assert load_scenario("paper4").scenario.buttons_enabled
    assert load_scenario("paper3").signs and load_scenario("paper5").passages


def test_paper_maps_are_the_arena_of_the_paper():
    for name in BUILTIN:
        arena = load_scenario(name).scenario.arena
        assert (arena.width, arena.height) == (7.8, 5.7)


def test_a_good_file_loads_and_overrides_apply(tmp_path):
    text = (
        GOOD + "params:\n  force: {f_max_N: 50}\n  roles: {min_dwell_s: 0.2}\nsim: {substeps: 4}\n"
    )
    loaded = parse_scenario(text, "tiny.yaml")
    assert loaded.cycle_params.force.f_max_N == 50.0
    assert loaded.cycle_params.roles.min_dwell_s == 0.2
    assert loaded.sim_params.substeps == 4


def _replace(text: str, old: str, new: str) -> str:
    assert old in text
    return text.replace(old, new)


BAD = [
    ("not yaml", "name: [unclosed\n", "not valid YAML"),
    ("empty", "", "the file is empty"),
    ("a list", "- 1\n- 2\n", "top level must be a mapping"),
    (
        "unknown key",
        GOOD + "buttons_enable: true\n",
        "unknown key 'buttons_enable'; did you mean 'buttons_enabled'?",
    ),
    (
        "nested unknown key",
        _replace(GOOD, "size: [0.4, 0.4]", "size: [0.4, 0.4], yaww: 1"),
        "obstacles[0].yaww",
    ),
    ("wrong type", _replace(GOOD, "width: 5.0", "width: wide"), "arena.width"),
    ("NaN", _replace(GOOD, "goal: [3.8, 2.8]", "goal: [.nan, 2.8]"), "goal[0]"),
    (
        "negative size",
        _replace(GOOD, "size: [0.4, 0.4]", "size: [-0.4, 0.4]"),
        "obstacles[0].size[0]",
    ),
    ("unknown shape", _replace(GOOD, "type: rectangle", "type: hexagon"), "obstacles[0]"),
    ("missing goal", GOOD.replace("goal: [3.8, 2.8]\n", ""), "goal"),
    (
        "start inside an obstacle",
        _replace(GOOD, "robot: [0.6, 0.6, 0.0]", "robot: [2.5, 2.0, 0.0]"),
        "start.robot",
    ),
    (
        "the person's place, behind the bar's end, inside an obstacle",
        _replace(
            GOOD,
            "obstacles:\n",
            "obstacles:\n  - {type: rectangle, center: [0.35, 2.1], size: [0.3, 0.2]}\n",
        ),
        "the person's place (0.70, 2.05) overlaps obstacles[0] (the 1st obstacle)",
    ),
    (
        "the bar across an obstacle",
        _replace(
            GOOD,
            "obstacles:\n",
            "obstacles:\n  - {type: rectangle, center: [0.85, 1.3], size: [0.3, 0.1]}\n",
        ),
        "the bar overlaps obstacles[0] (the 1st obstacle)",
    ),
    ("goal outside the arena", _replace(GOOD, "goal: [3.8, 2.8]", "goal: [7.0, 2.8]"), "outside"),
    (
        "goal inside an obstacle",
        _replace(GOOD, "goal: [3.8, 2.8]", "goal: [2.5, 2.0]"),
        "inside obstacles[0] (the 1st obstacle)",
    ),
    (
        "unreachable goal",
        _replace(
            GOOD,
            "{type: rectangle, center: [2.5, 2.0], size: [0.4, 0.4]}",
            "{type: rectangle, center: [2.5, 2.0], size: [0.2, 4.0]}",
        ),
        "no route at all",
    ),
    ("unknown parameter", GOOD + "params:\n  force: {f_maxN: 3}\n", "did you mean 'f_max_N'?"),
    ("bad parameter value", GOOD + "params:\n  force: {f_max_N: -3}\n", "f_max_N"),
]


@pytest.mark.parametrize(("case", "text", "expected"), BAD, ids=[b[0] for b in BAD])
def test_bad_scenarios_name_the_file_and_the_field(case, text, expected):
    with pytest.raises(ScenarioError) as err:
        parse_scenario(text, "bad.yaml")
    message = str(err.value)
    assert message.startswith("bad.yaml: ")
    assert expected in message
    assert "\n" not in message


def test_errors_give_the_line_where_the_parser_knows_it():
    text = _replace(GOOD, "size: [0.4, 0.4]", "size: [-0.4, 0.4]")
    with pytest.raises(ScenarioError, match=r"obstacles\[0\]\.size\[0\] \(line 4\)"):
        parse_scenario(text, "bad.yaml")


@pytest.mark.parametrize(("case", "text", "expected"), BAD, ids=[b[0] for b in BAD])
def test_simulate_exits_2_with_one_line_for_bad_files(tmp_path, case, text, expected):
    path = tmp_path / "bad.yaml"
    path.write_text(text)
    result = CliRunner().invoke(app, ["simulate", str(path), "--out", str(tmp_path / "out")])
    assert result.exit_code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and expected in lines[0]
    assert "Traceback" not in result.output
    assert not (tmp_path / "out").exists()


def test_simulate_refuses_a_missing_file_and_an_unknown_person(tmp_path):
    result = CliRunner().invoke(app, ["simulate", str(tmp_path / "none.yaml")])
    assert result.exit_code == 2 and "no such scenario file" in result.stderr
    result = CliRunner().invoke(app, ["simulate", "paper1", "--human", "volunteer9"])
    assert result.exit_code == 2 and "unknown human profile 'volunteer9'" in result.stderr


def test_scenarios_lists_and_shows_builtins():
    result = CliRunner().invoke(app, ["scenarios"])
    assert result.exit_code == 0
    lines = result.stdout.strip().splitlines()
    assert [line.split()[0] for line in lines] == list(BUILTIN)
    shown = CliRunner().invoke(app, ["scenarios", "--show", "paper3"])
    assert shown.exit_code == 0 and yaml.safe_load(shown.stdout) == yaml.safe_load(
        builtin_text("paper3")
    )
    bad = CliRunner().invoke(app, ["scenarios", "--show", "paper9"])
    assert bad.exit_code == 2


def test_the_list_read_without_the_loader_says_what_the_loader_reads():
    from cocarry.scenarios.catalogue import entries

    for entry in entries():
        s = load_scenario(entry.name).scenario
        assert (entry.robot_mode, entry.buttons_enabled) == (s.robot_mode, s.buttons_enabled)
        assert s.description.startswith(entry.summary)


def test_ones_own_scenario_is_shown_resolved_checked_and_previewed(tmp_path):
    path = tmp_path / "lab.yaml"
    path.write_text(
        "name: lab\narena: {width: 7, height: 5}\n"
        "obstacles:\n  - {type: rectangle, center: [3.5, 1], size: [0.6, 2]}\n"
        "start: {robot: [1.5, 2.5, 0]}\ngoal: [5.5, 2.5]\n"
    )
    shown = CliRunner().invoke(app, ["scenarios", "--show", str(path)])
    assert shown.exit_code == 0, shown.output
    data = yaml.safe_load(shown.stdout)
    assert data["robot_mode"] == "pia" and data["time_limit_s"] > 0  # defaults filled in
    png = tmp_path / "lab.png"
    checked = CliRunner().invoke(app, ["scenarios", "--check", str(path), "--preview", str(png)])
    assert checked.exit_code == 0, checked.output
    assert "7 × 5 m arena, 1 obstacles" in checked.stdout
    side, inline = [line for line in checked.stdout.splitlines() if "route" in line]
    assert "in line" in inline
    assert "side by side" in side and float(side.split(": ")[1].split()[0]) >= 4.0
    assert "arrives side by side" in checked.stdout
    assert png.read_bytes()[:4] == b"\x89PNG"
    path.write_text("name: lab\narena: {width: 6, height: 4}\nstart: {robot: [9, 2, 0]}\n")
    bad = CliRunner().invoke(app, ["scenarios", "--check", str(path)])
    assert bad.exit_code == 2 and "lab.yaml" in bad.stderr


def test_yaml_tags_are_refused():
    with pytest.raises(ScenarioError, match="not valid YAML"):
        parse_scenario("name: !!python/object/apply:os.system ['true']\n", "evil.yaml")


def test_nan_is_refused_in_nested_numbers():
    assert math.isnan(
        yaml.safe_load("x: .nan")["x"]
    )  # YAML can say NaN; the loader must not accept it
    with pytest.raises(ScenarioError, match=r"start\.robot\[2\]"):
        parse_scenario(
            _replace(GOOD, "robot: [0.6, 0.6, 0.0]", "robot: [0.6, 0.6, .inf]"), "x.yaml"
        )


def test_a_goal_only_the_in_line_pair_fits_is_accepted_and_check_says_so(tmp_path):
    path = tmp_path / "office.yaml"
    walls = "  - {type: rectangle, center: [8, 2.25], size: [4, 0.3]}\n"
    walls += "  - {type: rectangle, center: [8, 3.75], size: [4, 0.3]}\n"
    path.write_text(
        "name: office\narena: {width: 10, height: 6}\nobstacles:\n" + walls
        + "start: {robot: [1.5, 3, 0]}\ngoal: [9, 3]\n"
    )  # fmt: skip
    checked = CliRunner().invoke(app, ["scenarios", "--check", str(path)])
    assert checked.exit_code == 0, checked.output
    assert (
        "arrives in line: the goal has 0.57 m of clearance, the side-by-side pair needs "
        "1.10 m, the pair in line 0.45 m" in checked.stdout
    )
    # closer than the in-line pair's clearance: refused, naming both
    path.write_text(path.read_text().replace("goal: [9, 3]", "goal: [9.8, 3]"))
    bad = CliRunner().invoke(app, ["scenarios", "--check", str(path)])
    assert bad.exit_code == 2
    assert "goal (9.80, 3.00) is 0.17 m from the nearest obstacle or wall" in bad.stderr
    assert "needs 0.45 m of clearance in line (1.10 m side by side)" in bad.stderr


def test_too_many_obstacles_are_refused_by_the_first_look_naming_the_line():
    head = "name: big\narena: {width: 60, height: 60}\nstart: {robot: [1, 1, 0]}\ngoal: [55, 55]\n"
    item = "  - {type: rectangle, center: [%.1f, %.1f], size: [0.1, 0.1]}\n"
    many = "".join(item % (5 + (i % 100) * 0.4, 5 + (i // 100) * 0.4) for i in range(5001))
    with pytest.raises(ScenarioError, match=r"obstacles \(line 5\): more than 5000 obstacles"):
        parse_scenario(head + "obstacles:\n" + many, "big.yaml")
    # a scalar "obstacles" that is a value, and a nested list of that name, count for nothing
    nested = head + "description: obstacles\nsim:\n  obstacles:\n" + many.replace("  -", "    -")
    with pytest.raises(ScenarioError) as err:
        parse_scenario(nested, "nested.yaml")
    assert "more than 5000" not in str(err.value)


def test_an_angle_beyond_a_full_turn_is_named_with_its_radians():
    from cocarry.yamlfiles import beyond_a_turn

    assert beyond_a_turn("the yaw", 6.2831) is None and beyond_a_turn("the yaw", -3.0) is None
    assert beyond_a_turn("the yaw", 45) == (
        "the yaw 45 is more than a full turn: angles are in radians (45° would be 0.7854)"
    )
    assert beyond_a_turn("the heading", -7, "headings").endswith(
        "headings are in radians (-7° would be -0.1222)"
    )
    assert "would be" not in beyond_a_turn("the yaw", 1e308)  # no degrees to speak of


def test_merge_keys_work_as_yaml_says_and_the_own_key_wins():
    text = (
        "name: merged\narena: {width: 5.0, height: 4.0}\nobstacles:\n"
        "  - <<: {type: rectangle, size: [0.4, 0.6]}\n    center: [2.5, 2.0]\n"
        "start: {robot: [0.6, 0.6, 0.0]}\ngoal: [3.8, 2.8]\n"
        "params:\n  force:\n    <<: [{f_max_N: 50.0}, {d_max_m: 1.5}]\n    f_max_N: 40.0\n"
    )
    loaded = parse_scenario(text, "merged.yaml")
    assert loaded.cycle_params.force.f_max_N == 40.0  # the own key over the merged one
    assert loaded.cycle_params.force.d_max_m == 1.5
    assert loaded.scenario.obstacles[0].size == (0.4, 0.6)


def test_an_unknown_key_inside_a_merge_is_named_at_its_own_line():
    text = (
        GOOD
        + "params:\n  force:\n    d_max_m: 1.2\n    <<:\n      f_max_N: 50.0\n      f_maks_N: 3\n"
    )
    with pytest.raises(ScenarioError) as err:
        parse_scenario(text, "merged.yaml")
    assert "params.force.f_maks_N (line 12): unknown parameter 'f_maks_N'" in str(err.value)


def test_an_own_key_given_twice_beside_a_merge_is_still_refused():
    text = (
        GOOD + "params:\n  force:\n    <<: {f_max_N: 50.0}\n    f_max_N: 40.0\n    f_max_N: 30.0\n"
    )
    with pytest.raises(ScenarioError, match="'f_max_N' is given twice"):
        parse_scenario(text, "merged.yaml")


def test_the_preview_shades_where_a_formation_without_a_route_has_no_room(tmp_path):
    from tests.experiments.test_figure_notes import check, notes_of

    path = tmp_path / "gap.yaml"  # a 1.2 m gap: the in-line pair passes, side by side not
    path.write_text(
        "name: gap\narena: {width: 7, height: 5}\nobstacles:\n"
        "  - {type: rectangle, center: [3.5, 1.2], size: [0.6, 2.2]}\n"
        "  - {type: rectangle, center: [3.5, 4.2], size: [0.6, 1.6]}\n"
        "start: {robot: [1.5, 2.5, 0]}\ngoal: [5.5, 2.5]\n"
    )
    png = tmp_path / "gap.png"
    checked = CliRunner().invoke(app, ["scenarios", "--check", str(path), "--preview", str(png)])
    assert checked.exit_code == 0, checked.output
    assert "route side by side (1.10 m clearance): none; shaded in the preview" in checked.output
    notes = notes_of(png)
    check(notes)
    assert "under 1.10 m from an obstacle: no room" in notes["legend"]
