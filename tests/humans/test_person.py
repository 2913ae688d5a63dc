"""The simulated person: the force they mean and their hand and feet, by hand and
compiled; their geometry shortcuts answer as GEOS does."""

import math

import numpy as np
import pytest
import shapely

from cocarry.humans import motion
from cocarry.humans.motion import (
    Grip,
    Judgement,
    PersonBody,
    PersonConstants,
    Stride,
    Temper,
    _style,
    hold_and_walk,
    intent,
    move,
)
from cocarry.humans.person import _nearer_than
from cocarry.planning import ObstacleMap, box, rasterise
from cocarry.sim.world import standing_slot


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


def _constants(grid, noise_gain=0.4):
    # tick, noise rate, noise gain, strength, walking speed and acceleration, arm
    # stiffness, the clearance they need, the grid's origin and cell
    return PersonBody(0.01, 0.01 / 0.5, noise_gain, 60.0, 1.2, 3.0, 400.0, 0.33, grid.x0,
                      grid.y0, grid.resolution_m)  # fmt: skip


def _walking(handle, bar_angle, heading, handle_v, body, walk, noise, c=(0.0, 0.0), arm_yaw=0.0):
    """A tick's grip and stride, as hold_and_walk and move take them."""
    return Grip(handle, bar_angle, heading, handle_v, body, c, arm_yaw), Stride(noise, walk)


def test_hold_and_walk_by_hand_in_the_open():
    grid = rasterise(ObstacleMap((0.0, 0.0, 8.0, 6.0), []), 0.05)
    k = _constants(grid, noise_gain=0.0)
    # no tremor, a 20 N pull: the hand 5 cm ahead of the bar's end (20 N / 400 N/m)
    handle, body = (4.0, 3.0), (4.1, 3.2)
    grip, stride = _walking(handle, 0.0, 0.0, (0.0, 0.0), body, (0.0, 0.0), (0.0, 0.0))
    out = hold_and_walk((20.0, 0.0), k, grip, stride, (1.0, -1.0), grid.clearance_m)
    (n0, n1), (walk_x, walk_y), (hand_x, hand_y) = out
    assert (n0, n1) == (0.0, 0.0)
    assert (hand_x, hand_y) == pytest.approx((4.05 - 4.1, 3.0 - 3.2))
    # the slot is 0.1 m past the hand along the bar, 0.15 m back: (3.95, 3.0); they want
    # 4 × (slot - body) = (-0.6, -0.8) m/s, 1 m/s within 1.2, and get there at 3 m/s²
    assert math.hypot(walk_x, walk_y) == pytest.approx(0.03)
    assert walk_x / walk_y == pytest.approx(0.75)


def test_they_slide_along_a_wall_rather_than_walk_into_it():
    """0.30 m from the arena's left wall (x = 0), they need 0.33 m: of a walk towards the
    wall and along it, only the part along it is left; walking away, or in the open, they
    walk as they meant to. So too their push on the bar's end, near the wall."""
    grid = rasterise(ObstacleMap((0.0, 0.0, 4.0, 3.0), []), 0.05)
    k = _constants(grid)
    near_wall, in_the_open = (0.30, 1.5), (2.0, 1.5)
    c = grid.clearance_m
    assert motion._not_into(-0.5, 0.2, near_wall, 0.33, k, c) == (0.0, 0.2)
    assert motion._not_into(0.5, 0.2, near_wall, 0.33, k, c) == (0.5, 0.2)
    assert motion._not_into(-0.5, 0.2, in_the_open, 0.33, k, c) == (-0.5, 0.2)
    # a walk 0.15 s ahead, from 0.40 m off at 0.5 m/s towards it: to x = 0.325, too near
    grip, stride = _walking((1.0, 1.5), 0.0, 0.0, (-0.5, 0.0), (0.40, 1.5), (-0.5, 0.0), (0, 0))
    _, walk, _ = hold_and_walk((0.0, 0.0), _constants(grid, 0.0), grip, stride, (0, 0), c)
    assert walk[0] == 0.0
    # the bar's end 0.10 m from the wall: their 30 N push into it is dropped, along it kept
    grip, stride = _walking((0.10, 1.5), 0.0, 0.0, (0, 0), (0.40, 1.5), (0, 0), (0, 0))
    *_, hand = hold_and_walk((-30.0, 10.0), _constants(grid, 0.0), grip, stride, (0, 0), c)
    assert (hand[0] + 0.40, hand[1] + 1.5) == pytest.approx((0.10, 1.5 + 10.0 / 400.0))


def _compiled_by_a_block(function):
    """A walled grid with a block in it, and ``function``'s compiled twin (the test is
    skipped without numba)."""
    from cocarry import jit

    grid = rasterise(ObstacleMap((0.0, 0.0, 4.0, 3.0), [box(2.0, 1.5, 0.6, 0.4)]), 0.05)
    compiled = jit.compile_family([function])
    if compiled is None:
        pytest.skip("needs the fast extra (numba)")
    return grid, getattr(compiled, function.__name__)


def test_hold_and_walk_compiled_and_plain_near_walls_and_a_block():
    grid, twin = _compiled_by_a_block(hold_and_walk)
    rng = np.random.default_rng(4)
    k = _constants(grid)
    stepped = 0
    for _ in range(2000):
        v = rng.uniform(-1.0, 1.0, 14).tolist()
        handle = (2.0 + 2.2 * v[0], 1.5 + 1.7 * v[1])  # also past the walls
        body = (handle[0] + 0.2 * v[12], handle[1] + 0.2 * v[13])
        grip, stride = _walking(handle, 3 * v[8], 3 * v[9], (v[10], v[11]), body,
                                (v[12], v[13]), (v[4], v[5]))  # fmt: skip
        args = ((80 * v[2], 80 * v[3]), k, grip, stride, (v[6], v[7]), grid.clearance_m)
        plain = hold_and_walk(*args)
        assert twin(*args) == plain
        slot = standing_slot(handle, grip.bar_angle, grip.heading)
        stepped += float(grid.clearance_m[grid.cell_of(*slot)]) < k.clearance
    assert stepped > 200  # many slots were stepped out of walls and the block


_ADVERSARY, _STILL, _LEADS, _VOLUNTEER = (
    motion._ADVERSARY, motion._STILL, motion._LEADS, motion._VOLUNTEER,
)  # fmt: skip
STRENGTH = (22.0, 8.0, 30.0, 2.0)  # lead (N), push (N), dissent force (N), patience (s)


def _temper(style):
    return Temper(style, *STRENGTH)


def _intent(style, plan, pair_dir, agree, taper, moving, impatience, pair_velocity, stalled=0.0):
    seen = Judgement(plan, pair_dir, agree, moving, impatience, pair_velocity, stalled)
    return intent(_temper(style), seen, agree, taper)


@pytest.mark.parametrize(
    ("style", "agree", "moving", "want"),
    [
        (_ADVERSARY, False, True, (-30.0 * 0.6, -30.0 * 0.8)),  # against the pair's way
        (_ADVERSARY, True, False, (0.0, 0.0)),  # not while it stands
        (_STILL, False, True, (0.0, 0.0)),
        (_LEADS, False, True, (22.0 * 0.5, 0.0)),  # their way, tapered to half
        (_VOLUNTEER, True, True, (8.0 * 0.5, 0.0)),  # agreeing: a gentle push
    ],
)
def test_the_force_they_mean_by_hand(style, agree, moving, want):
    plan, pair_dir = (1.0, 0.0), (0.6, 0.8)
    got = _intent(style, plan, pair_dir, agree, 0.5, moving, 0.0, (0.3, 0.4))
    assert got == pytest.approx(want)


def test_the_force_they_mean_when_they_disagree_by_hand():
    # they want 0.5 m/s along +x; the pair goes 0.4 m/s along +y: the error (0.5, -0.4)
    # is 0.64 m/s, more than the wanted speed (miss 1); impatient 1 s of 2 (level 0.5):
    # the push 8 N along +x plus (30 - 8) x 0.5 = 11 N along the error
    fx, fy = _intent(_VOLUNTEER, (1.0, 0.0), (0.0, 1.0), False, 1.0, True, 1.0, (0.0, 0.4))
    n = math.hypot(0.5, -0.4)
    assert (fx, fy) == pytest.approx((8.0 + 11.0 * 0.5 / n, 11.0 * -0.4 / n))
    # a pair going their way at their pace: no error, only the push
    assert _intent(_VOLUNTEER, (0.0, 1.0), (0.0, 1.0), False, 1.0, True, 1.0,
                   (0.0, 0.5)) == pytest.approx((0.0, 8.0))  # fmt: skip


@pytest.mark.parametrize(
    ("stalled", "want"),
    [
        (0.5, 8.0),  # within the 1 s grace: the gentle push
        (2.0, 8.0 + 22.0 * 0.5),  # 1 s of their 2 s patience: half the firm push added
        (4.0, 30.0),  # held at the firm push (30 N) for as long again
        (6.0, 8.0 + 22.0 * 0.5),  # easing off: the bar does not give
        (8.5, 8.0),  # resting
        (10.0, 8.0 + 22.0 * 0.5),  # and again
    ],
)
def test_a_volunteer_pushes_harder_on_a_pair_that_gets_no_further_their_way(stalled, want):
    """Agreeing with the pair's way, but it has got no further along it for ``stalled``
    seconds: a firmer push, up to the force they disagree with (30 N), then easing off."""
    fx, fy = _intent(_VOLUNTEER, (1.0, 0.0), (1.0, 0.0), True, 1.0, False, 0.0, (0.0, 0.0),
                     stalled)  # fmt: skip
    assert (fx, fy) == pytest.approx((want, 0.0))


def test_the_style_of_each_archetype_and_mode():
    from cocarry.humans import get_profile
    from cocarry.types import Mode

    assert _style(get_profile("adversary"), Mode.SLAVE) == _ADVERSARY
    assert _style(get_profile("follower"), Mode.PIA) == _STILL
    assert _style(get_profile("leader"), Mode.TEACHER) == _STILL
    assert _style(get_profile("leader"), Mode.PIA) == _LEADS
    assert _style(get_profile("volunteer1"), Mode.SLAVE) == _LEADS
    assert _style(get_profile("volunteer1"), Mode.PIA) == _VOLUNTEER


def test_the_tick_compiled_and_plain():
    # the force (every style, tapered near the goal, agreeing once the bar is in line)
    # and the hand and feet from it, in one call: the compiled twin gives the same bits
    grid, twin = _compiled_by_a_block(move)
    rng = np.random.default_rng(5)
    body = _constants(grid)
    for i in range(2000):
        v = rng.uniform(-1.0, 1.0, 20).tolist()
        handle = (2.0 + 2.2 * v[0], 1.5 + 1.7 * v[1])
        plan = (math.cos(3 * v[2]), math.sin(3 * v[2])) if i % 5 else (0.0, 0.0)
        k = PersonConstants(_temper(i % 4), body, (2.0, 1.5))
        seen = Judgement(plan, (math.cos(3 * v[3]), math.sin(3 * v[3])), v[4] > 0, v[5] > -0.5,
                         2.0 + 2.0 * v[6], (0.6 * v[7], 0.6 * v[8]), 5.0 + 5.0 * v[9])  # fmt: skip
        grip, stride = _walking(
            handle, 3 * v[16], 3 * v[17], (v[18], v[19]),
            (handle[0] + 0.2 * v[12], handle[1] + 0.2 * v[13]), (v[14], v[15]),
            (v[12], v[13]), c=(2.0 + v[9], 1.5 + v[10]), arm_yaw=3.2 * v[11],
        )  # fmt: skip
        args = (k, seen, grip, stride, (v[14], v[15]), grid.clearance_m)
        assert twin(*args) == move(*args)
    # by hand: in line and near the goal, a volunteer who disagreed pushes gently along
    k = PersonConstants(_temper(_VOLUNTEER), _constants(grid, 0.0), (2.4, 1.5))
    seen = Judgement((1.0, 0.0), (0.0, 1.0), False, True, 1.0, (0.0, 0.4), 0.0)
    grip, stride = _walking((1.0, 1.0), 0.0, 0.0, (0.0, 0.0), (1.0, 1.0), (0.0, 0.0),
                            (0.0, 0.0), c=(2.0, 1.5), arm_yaw=2.5)  # fmt: skip
    force = (8.0 * 0.5, 0.0)  # the push, at half: 0.4 m from the goal
    want = hold_and_walk(force, k.body, grip, stride, (0.0, 0.0), grid.clearance_m)
    got = move(k, seen, grip, stride, (0.0, 0.0), grid.clearance_m)
    assert sum(got, ()) == pytest.approx(sum(want, ()))  # noise, walk and hand, flat


@pytest.mark.parametrize(
    ("arm_yaw", "asked", "firmer"),
    [(3.0, False, False), (3.0, True, True), (1.57, False, True)],
)
def test_in_line_by_the_robots_doing_they_push_no_harder_on_a_pair_that_gets_no_further(
    arm_yaw, asked, firmer
):
    """paper4's start, the robot turned to face away from their way, the pair standing
    still for 3 s: it gets no further their way. In line by the robot's doing they pass
    their force no stall (the gentle push, :func:`intent`); in line at their asking
    ("narrow passage" pressed) or side by side, the 3 s stall (a firmer push)."""
    from dataclasses import replace

    from cocarry.experiments.episode.loop import Episode
    from cocarry.humans import get_profile
    from cocarry.scenarios import load_scenario
    from cocarry.types import Pose2D

    episode = Episode(load_scenario("paper4"), get_profile("volunteer1"), 0)
    person, start = episode.person, episode.state
    person._asked_in_line = asked
    seen_stalls = []
    move_ = person._move

    def watched(constants, seen, *rest):
        seen_stalls.append(seen.stalled)
        return move_(constants, seen, *rest)

    person._move = watched
    away = replace(start, robot=Pose2D(start.robot.x, start.robot.y, math.pi), arm_yaw=arm_yaw)
    for i in range(300):
        person.act(replace(away, t=i * 0.01))
    assert person._stalled_s == pytest.approx(3.0)  # their own count, either way
    assert seen_stalls[-1] == (pytest.approx(3.0) if firmer else 0.0)


@pytest.mark.parametrize("arm_yaw, presses", [(1.57, True), (3.0, False)])
def test_in_line_they_press_no_button_against_the_pair_unless_it_heads_for_the_closed_way(
    arm_yaw, presses
):
    # paper4, the sign read: the pair goes back west, away from their way (and from the
    # region the sign closes) for 3 s. Side by side they press "route not allowed"; in
    # line the robot has taken up their way, as their push says: no button
    from dataclasses import replace

    from cocarry.events import EventKind
    from cocarry.experiments.episode.loop import Episode
    from cocarry.humans import get_profile
    from cocarry.scenarios import load_scenario

    episode = Episode(load_scenario("paper4"), get_profile("volunteer1"), 0)
    person, start = episode.person, episode.state
    person._seen.add(0)
    person._planner.forbid(person.task.signs[0].forbidden)
    for i in range(300):
        back = -0.2 * i * 0.01  # 0.2 m/s west
        person.act(replace(
            start, t=i * 0.01, arm_yaw=arm_yaw,
            grasp=(start.grasp[0] + back, start.grasp[1]),
            handle=(start.handle[0] + back, start.handle[1]),
        ))  # fmt: skip
    pressed = [e.text for _, e in person.log if e.kind is EventKind.PRESSED]
    assert any("route_not_allowed" in text for text in pressed) is presses, pressed


def test_heading_into_a_forbidden_region_as_geos_says_of_a_new_line():
    # the person moves their own look-ahead line to each tick's pair and heading
    from cocarry.experiments.episode.loop import Episode
    from cocarry.humans import get_profile
    from cocarry.humans.person import _LOOK_AHEAD_M
    from cocarry.scenarios import load_scenario

    loaded = load_scenario("paper3")
    person = Episode(loaded, get_profile("volunteer1"), 0).person
    person._seen.add(0)  # they have read the sign
    region = loaded.signs[0].forbidden
    rng = np.random.default_rng(2)
    answers = []
    for _ in range(3000):
        c = tuple(float(v) for v in rng.uniform((0.0, 0.0), (7.8, 5.7)))
        a = float(rng.uniform(-math.pi, math.pi))
        d = (math.cos(a), math.sin(a))
        end = (c[0] + _LOOK_AHEAD_M * d[0], c[1] + _LOOK_AHEAD_M * d[1])
        want = bool(shapely.intersects(region, shapely.LineString([c, end])))
        assert person._heading_into_forbidden(c, d) == want
        answers.append(want)
    assert 300 < sum(answers) < 2700
