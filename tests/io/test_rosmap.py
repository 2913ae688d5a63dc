"""ROS map_server maps: conventions, modes, thresholds, and planning on them."""

import math

import numpy as np
import pytest
import shapely
from PIL import Image
from typer.testing import CliRunner

from cocarry.cli import app
from cocarry.io.rosmap import MapError, load_ros_map
from cocarry.planning import GridPlanner, Route
from cocarry.scenarios import ScenarioError, load_scenario


def write_map(folder, pixels, **meta):
    """A map_server map: ``pixels`` as image rows, row 0 the top of the map."""
    Image.fromarray(np.asarray(pixels, dtype=np.uint8), mode="L").save(folder / "map.pgm")
    fields = {
        "image": "map.pgm",
        "resolution": 0.5,
        "origin": [0.0, 0.0, 0.0],
        "negate": 0,
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        **meta,
    }
    (folder / "map.yaml").write_text("".join(f"{k}: {v}\n" for k, v in fields.items()))
    return folder / "map.yaml"


# 4 columns × 3 rows; black (0) = occupied in trinary mode; the black pixel is the
# top-left one, so in the map frame it is the cell at x in [0, 0.5], y in [1.0, 1.5]
TOP_LEFT = [[0, 254, 254, 254], [254, 254, 254, 254], [254, 254, 254, 254]]


def test_image_row_zero_is_the_top_and_the_origin_the_lower_left_pixel(tmp_path):
    m = load_ros_map(write_map(tmp_path, TOP_LEFT))
    assert m.blocked.shape == (3, 4)
    assert m.blocked[2, 0] and m.blocked.sum() == 1  # row 2 counted from the bottom
    (poly,) = m.polygons()
    assert poly.bounds == pytest.approx((0.0, 1.0, 0.5, 1.5))
    assert m.bounds() == pytest.approx((0.0, 0.0, 2.0, 1.5))


def test_a_non_zero_origin_and_yaw_move_and_turn_the_map(tmp_path):
    m = load_ros_map(write_map(tmp_path, TOP_LEFT, origin=[1.0, -2.0, math.pi / 2]))
    # turned 90° about the origin: map (u, v) -> (1 - v, -2 + u); the cell u 0..0.5,
    # v 1.0..1.5 lands at x -0.5..0, y -2..-1.5
    cells = [p for p in m.polygons() if p.area == pytest.approx(0.25)]
    assert len(cells) == 1
    assert cells[0].bounds == pytest.approx((-0.5, -2.0, 0.0, -1.5))
    assert m.cell_centre(2, 0) == pytest.approx((-0.25, -1.75))
    assert m.bounds() == pytest.approx((-0.5, -2.0, 1.0, 0.0))


def test_a_turned_map_blocks_the_arena_outside_the_image(tmp_path):
    m = load_ros_map(write_map(tmp_path, [[254] * 4] * 4, origin=[0.0, 0.0, math.pi / 4]))
    outside = shapely.union_all(m.polygons())
    x0, y0, x1, y1 = m.bounds()
    assert outside.area == pytest.approx((x1 - x0) * (y1 - y0) - m.footprint().area, rel=1e-6)


@pytest.mark.parametrize(
    ("pixel", "negate", "mode", "blocked"),
    [
        (0, 0, "trinary", True),  # p = 1: occupied
        (254, 0, "trinary", False),  # p = 0.004: free
        (128, 0, "trinary", True),  # p = 0.5: unknown, treated as an obstacle
        (128, 0, "scale", False),  # p = 0.5: a probability under occupied_thresh
        (0, 1, "trinary", False),  # negated: p = 0, free
        (254, 1, "trinary", True),  # negated: p = 0.996, occupied
        (70, 0, "raw", True),  # 70 % > 65 %
        (50, 0, "raw", False),
        (200, 0, "raw", True),  # above 100: unknown
    ],
)
def test_modes_and_negate_follow_map_server(tmp_path, pixel, negate, mode, blocked):
    m = load_ros_map(write_map(tmp_path, [[pixel]], negate=negate, mode=mode))
    assert bool(m.blocked[0, 0]) is blocked


def test_the_planner_routes_around_a_map_wall(tmp_path):
    # 20 × 12 cells of 0.25 m; a wall at column 10 from the bottom up to row 8
    pixels = np.full((12, 20), 254)
    pixels[12 - 8 :, 10] = 0
    write_map(tmp_path, pixels, resolution=0.25)
    (tmp_path / "s.yaml").write_text(
        "name: mapped\nmap: map.yaml\nstart: {robot: [1.5, 0.6, 0.0], formation: in_line}\n"
        "goal: [4.0, 1.0]\n"
        "params: {geometry: {side_by_side_inflation_m: 0.4, in_line_inflation_m: 0.3}}\n"
    )
    loaded = load_scenario(tmp_path / "s.yaml")
    assert loaded.scenario.bounds() == pytest.approx((0.0, 0.0, 5.0, 3.0))
    field = GridPlanner(loaded.grid).plan((4.0, 1.0), 0.3)
    route = Route.from_points(field.route_from(1.0, 1.0))
    assert route.points[:, 1].max() > 2.0 + 0.3  # over the top of the wall (it ends at y = 2)
    wall = shapely.box(2.5, 0.0, 2.75, 2.0)
    assert min(wall.distance(shapely.Point(p)) for p in route.points) >= 0.3 - 0.05


@pytest.mark.parametrize(
    ("meta", "message"),
    [
        ({"image": "missing.pgm"}, "image: no such file"),
        ({"occupied_thresh": 0.1}, "free_thresh (0.196) must be below occupied_thresh (0.1)"),
        ({"free_thresh": 1.5}, "free_thresh: must be a number in [0, 1]"),
        ({"mode": "fancy"}, "mode: must be one of"),
        ({"resolution": -1}, "resolution: must be a number > 0"),
        ({"origin": [0, 0]}, "origin: must be [x, y, yaw]"),
    ],
)
def test_bad_maps_are_refused_and_simulate_exits_2(tmp_path, meta, message):
    path = write_map(tmp_path, TOP_LEFT, **meta)
    with pytest.raises(MapError, match=r"map\.yaml: ") as err:
        load_ros_map(path)
    assert message in str(err.value)
    (tmp_path / "s.yaml").write_text(
        "name: m\nmap: map.yaml\nstart: {robot: [1.5, 0.4, 0.0]}\ngoal: [1.5, 1.0]\n"
    )
    with pytest.raises(ScenarioError, match="map"):
        load_scenario(tmp_path / "s.yaml")
    result = CliRunner().invoke(app, ["simulate", str(tmp_path / "s.yaml")])
    assert result.exit_code == 2 and message in result.stderr


def test_a_map_too_large_is_refused_from_its_header_before_it_is_decoded(tmp_path, monkeypatch):
    from cocarry.io import rosmap

    path = write_map(tmp_path, np.full((40, 60), 254), resolution=0.05)
    monkeypatch.setattr(rosmap, "MAX_PIXELS", 2000)
    decoded = []
    monkeypatch.setattr(rosmap.np, "asarray", lambda *a, **k: decoded.append(1))
    with pytest.raises(MapError) as err:
        load_ros_map(path)
    assert "60 × 40 cells is more than the limit of 2,000 (3 × 2 m at 0.05 m a cell)" in str(
        err.value
    )
    assert decoded == []  # refused from the header


def test_a_side_beyond_the_limit_is_refused_before_the_image_is_decoded(tmp_path, monkeypatch):
    from cocarry.io import rosmap

    path = write_map(tmp_path, np.full((40, 60), 254), resolution=20.0)
    monkeypatch.setattr(rosmap, "MAX_RESOLUTION_M", 100.0)
    decoded = []
    monkeypatch.setattr(rosmap.np, "asarray", lambda *a, **k: decoded.append(1))
    with pytest.raises(MapError, match="60 × 40 cells of 20 m make a side of 1200 m"):
        load_ros_map(path)
    assert decoded == []


def test_a_large_map_within_the_limits_loads_without_pillows_bomb_warning(tmp_path, monkeypatch):
    import warnings

    path = write_map(tmp_path, np.full((40, 40), 254))
    monkeypatch.setattr(Image, "MAX_IMAGE_PIXELS", 1000)  # 1600 cells: Pillow would warn
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        loaded = load_ros_map(path)
    assert loaded.blocked.shape == (40, 40)
    assert not [w for w in caught if issubclass(w.category, Image.DecompressionBombWarning)]


def test_a_librarys_warning_reaches_the_terminal_as_one_line_of_cocarrys(capsys):
    import warnings

    from cocarry.cli import _say_warning

    with warnings.catch_warnings():
        warnings.simplefilter("always")
        warnings.showwarning = _say_warning
        warnings.warn_explicit(
            "Mean of empty slice.\n  more", RuntimeWarning, "/x/site-packages/numpy/_core/m.py", 3
        )
    err = capsys.readouterr().err
    assert err == "cocarry: warning (numpy, RuntimeWarning): Mean of empty slice. more\n"


def test_a_map_of_noise_is_refused_as_its_rectangles_are_counted(tmp_path):
    checker = (np.indices((30, 30)).sum(axis=0) % 2) * 254  # every other cell blocked
    loaded = load_ros_map(write_map(tmp_path, checker))
    assert len(loaded.polygons()) == 450
    with pytest.raises(MapError, match=r"more than 40 obstacle rectangles \(by row 3 of 30\)"):
        loaded.polygons(limit=40)


@pytest.mark.parametrize("mode, negate", [("trinary", 0), ("trinary", 1), ("scale", 0), ("raw", 0)])
def test_an_8_bit_map_read_through_its_256_values_blocks_what_each_pixel_would(
    tmp_path, mode, negate
):
    from cocarry.io.rosmap import _blocked

    pixels = np.random.default_rng(3).integers(0, 256, size=(37, 53))
    loaded = load_ros_map(write_map(tmp_path, pixels, mode=mode, negate=negate))
    each = _blocked(pixels.astype(float), None, mode, bool(negate), 0.65, 0.196)
    assert np.array_equal(loaded.blocked, each[::-1])
