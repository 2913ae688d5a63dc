"""The simulated person's geometry shortcuts answer as GEOS does."""

import numpy as np
import shapely

from cocarry.humans.person import _nearer_than


def test_a_region_nearer_than_a_limit_as_geos_says_with_or_without_its_box():
    rng = np.random.default_rng(3)
    regions = [
        shapely.box(2.0, 1.0, 2.6, 3.0),
        shapely.Polygon([(4.0, 4.0), (6.0, 4.5), (5.0, 5.5)]),  # its box is far bigger
    ]
    limit = 1.5
    checked = {True: 0, False: 0}
    for region in regions:
        bounds = tuple(region.bounds)
        vertices = tuple(map(tuple, shapely.get_coordinates(region).tolist()))
        # random points, and points just either side of the limit from the region
        points = [tuple(p) for p in rng.uniform(-1.0, 8.0, (400, 2))]
        boundary = region.buffer(limit, quad_segs=64).exterior
        for f in rng.uniform(0.0, 1.0, 200):
            q = boundary.interpolate(f, normalized=True)
            points += [(q.x + 1e-7, q.y), (q.x - 1e-7, q.y)]
        for p in points:
            geos = bool(region.distance(shapely.Point(p)) < limit)
            assert _nearer_than(region, bounds, vertices, p, limit) is geos, p
            checked[geos] += 1
    assert min(checked.values()) > 100
    # the triangle's box is near where the triangle is not, and no vertex is near where
    # its edge is: GEOS decides there
    triangle = regions[1]
    bounds, vertices = tuple(triangle.bounds), tuple(triangle.exterior.coords)
    assert not _nearer_than(triangle, bounds, vertices, (4.2, 5.6), 0.3)
    assert _nearer_than(triangle, bounds, vertices, (5.0, 4.0), 0.3)  # 0.24 m off an edge
