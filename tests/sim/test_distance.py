"""The exact clearance's loops against GEOS (shapely), bit for bit, and by hand."""

import math

import numpy as np
import pytest
import shapely
from shapely import affinity
from shapely.geometry import LinearRing, Point, Polygon, box

from cocarry import jit
from cocarry.params import PairGeometry
from cocarry.planning import ObstacleMap, rasterise
from cocarry.sim import ArmParams, SimParams, World
from cocarry.sim.distance import Radii, edge_edge, edges, exact_clearance, inside, point_edge
from cocarry.types import Formation, Pose2D

RADII = (0.3, 0.25, 0.02)


def _geos(walls, union, robot, person, near, far, radii=RADII):
    """What the world measured with GEOS before the loops: each body's distance to each
    target (the union prepared, as the world's is), less its radius."""
    targets = [walls] if union is None else [walls, union]
    bodies = [Point(robot), Point(person), shapely.LineString([near, far])]
    return min(
        float(shapely.distance(t, b)) - r
        for t in targets
        for b, r in zip(bodies, radii, strict=True)
    )


def _scene():
    walls = LinearRing([(7.8, 0), (7.8, 5.7), (0, 5.7), (0, 0)])
    slanted = affinity.rotate(box(4.0, 3.0, 5.1, 3.8), 23.0)  # edges off the axes
    ring = Polygon(
        [(1.0, 1.0), (3.0, 1.0), (3.0, 2.6), (1.0, 2.6)], [[(1.6, 1.5), (2.4, 1.5), (2.2, 2.1)]]
    )  # a hole
    disc = Point(6.2, 1.3).buffer(0.45)  # 64 short edges
    union = shapely.union_all([slanted, ring, disc])
    shapely.prepare(union)
    return walls, union


def test_point_and_edge_by_hand():
    assert point_edge(1.0, 2.0, 0.0, 0.0, 4.0, 0.0) == 2.0  # foot inside: the perpendicular
    assert point_edge(-3.0, 4.0, 0.0, 0.0, 4.0, 0.0) == 5.0  # before the start: to a
    assert point_edge(7.0, -4.0, 0.0, 0.0, 4.0, 0.0) == 5.0  # past the end: to b
    assert point_edge(1.0, 1.0, 2.0, 2.0, 2.0, 2.0) == math.sqrt(2.0)  # an edge of no length
    # a slanted edge, on the line x + y = 2: the foot from the origin is its middle (1, 1)
    assert point_edge(0.0, 0.0, 2.0, 0.0, 0.0, 2.0) == pytest.approx(math.sqrt(2.0), abs=1e-15)


def test_edges_by_hand():
    assert edge_edge(0.0, 0.0, 2.0, 2.0, 0.0, 2.0, 2.0, 0.0) == 0.0  # crossing
    assert edge_edge(0.0, 0.0, 4.0, 0.0, 1.0, 3.0, 2.0, 1.0) == 1.0  # d is nearest
    assert edge_edge(0.0, 0.0, 4.0, 0.0, 5.0, 0.0, 9.0, 0.0) == 1.0  # in line, apart
    assert edge_edge(0.0, 0.0, 4.0, 0.0, 0.0, 1.0, 4.0, 1.0) == 1.0  # parallel


def test_inside_counts_rings_and_holes():
    walls, union = _scene()
    rows = edges(walls, union)
    assert rows[0, 0] == 4  # the walls' four edges come first
    assert len(rows) == 1 + sum(len(r.coords) - 1 for r in [walls, *_rings(union)])
    assert inside(rows, 1.2, 1.2)  # in the ring-shaped polygon
    assert not inside(rows, 2.0, 1.7)  # in its hole
    assert inside(rows, 6.2, 1.3)  # the disc's centre
    assert not inside(rows, 0.5, 5.0)
    # the walls are a ring, not an area: nothing is inside them
    assert not inside(edges(walls, None), 3.0, 3.0)


def _rings(geometry):
    for polygon in shapely.get_parts(geometry):
        yield polygon.exterior
        yield from polygon.interiors


def _poses(rng, n, union):
    """Bodies anywhere, near edges and vertices, and bars across edges."""
    corners = shapely.get_coordinates(union)
    for k in range(n):
        kind = k % 4
        if kind == 0:  # anywhere in the arena and a little outside it
            robot, person, near = rng.uniform([-0.3, -0.3], [8.1, 6.0], (3, 2))
        else:  # about a vertex, at every distance down to contact
            centre = corners[rng.integers(len(corners))]
            scale = 10.0 ** rng.uniform(-14, 0)
            robot, person, near = centre + rng.normal(0.0, scale, (3, 2))
        yaw = rng.uniform(0.0, 2 * math.pi)
        length = rng.choice([1.0, rng.uniform(0.0, 2.0)])
        far = near + length * np.array([math.cos(yaw), math.sin(yaw)])
        if kind == 3:  # a bar of no length
            far = near.copy()
        yield tuple(robot), tuple(person), tuple(near), tuple(far)


@pytest.mark.parametrize("with_obstacles", [True, False])
def test_the_loops_give_geos_distances_bit_for_bit(with_obstacles):
    walls, union = _scene()
    union = union if with_obstacles else None
    rows = edges(walls, union)
    compiled = jit.compile_family([exact_clearance])
    rng = np.random.default_rng(20261216)
    checked = ambiguous = 0
    for robot, person, near, far in _poses(rng, 15000, union if union is not None else walls):
        want = _geos(walls, union, robot, person, near, far)
        xy = [tuple(float(v) for v in p) for p in (robot, person, near, far)]
        args = (rows, *xy, Radii(*(float(r) for r in RADII)))
        got = exact_clearance(*args)
        if math.isnan(got):  # a rounding error from an obstacle's edge: GEOS decides
            assert with_obstacles and _at_an_edge(union, robot, person, near, far)
            ambiguous += 1
        else:
            assert got == want, (robot, person, near, far)
        if compiled is not None:
            assert compiled.exact_clearance(*args) == got or math.isnan(got)
        checked += 1
    assert checked - ambiguous > 6000  # (poses near vertices go down to 1e-14 m)


def _at_an_edge(union, *bodies):
    edge = union.boundary
    return (
        min(
            shapely.distance(edge, shapely.LineString([bodies[2], bodies[3]])),
            *(shapely.distance(edge, Point(b)) for b in bodies[:2]),
        )
        < 1e-8
    )


def test_the_world_measures_with_the_loops():
    # the world's own exact clearance is these loops (compiled) or GEOS (plain): the same
    obstacles = ObstacleMap((0, 0, 8, 6), [box(4.0, 3.0, 5.0, 3.8), Point(2.0, 4.5).buffer(0.4)])
    world = World(
        obstacles, rasterise(obstacles, 0.05), PairGeometry(), SimParams(),
        Pose2D(2.0, 1.0, 0.0), Formation.SIDE_BY_SIDE, ArmParams(400.0, 40.0, 200.0),
    )  # fmt: skip
    radii = tuple(world._radii.tolist())
    rng = np.random.default_rng(4)
    for robot, person, near, far in _poses(rng, 400, obstacles.union):
        want = _geos(obstacles.arena.exterior, obstacles.union, robot, person, near, far, radii)
        assert world._exact_clearance(robot, person, near, far) == want
    # at an obstacle's edge the loops give NaN, and the world asks GEOS: inside is 0
    for robot in [(4.0, 3.0), (4.5, 3.0), (4.5, 3.0 + 1e-15)]:
        got = world._exact_clearance(robot, (1.0, 1.0), (1.0, 2.0), (1.0, 3.0))
        assert got == _geos(
            obstacles.arena.exterior, obstacles.union, robot, (1.0, 1.0), (1.0, 2.0),
            (1.0, 3.0), radii,
        ) == -radii[0]  # fmt: skip


def test_a_maps_edges_are_kept_read_only():
    from cocarry.sim.distance import map_edges

    obstacles = ObstacleMap((0, 0, 8, 6), [box(4.0, 3.0, 5.0, 3.8)])
    rows = map_edges(obstacles)
    assert map_edges(obstacles) is rows  # kept
    np.testing.assert_array_equal(rows, edges(obstacles.arena.exterior, obstacles.union))
    assert rows[0, 0] == 4 and len(rows) == 9
    with pytest.raises(ValueError):
        rows[1, 0] = 0.0
    empty = ObstacleMap((0, 0, 8, 6))
    assert len(map_edges(empty)) == 5  # the walls alone
