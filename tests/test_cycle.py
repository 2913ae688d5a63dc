"""The PIA cycle end to end, on a kinematic pair."""

import dataclasses
import functools
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cocarry import CycleParams, Mode, Perception, PIACycle, Pose2D, Role, Twist2D, Wrench2D
from cocarry.control.limits import within_limits
from cocarry.control.monitor import clear_on_grid
from cocarry.errors import GoalBlockedError
from cocarry.model import desired_force
from cocarry.params import AwarenessParams, IntentionParams
from cocarry.planning import ObstacleMap, box
from cocarry.types import Formation, IntentionKind, Roles
from tests.kinematic import KinematicPair

OPEN = ObstacleMap((0, 0, 20, 10), [])
TWO_ROUTES = ObstacleMap((0, 0, 7.8, 5.7), [box(3.9, 2.85, 1.6, 1.0)])
# a wall across the arena: a 1.1 m gap on the straight line, a 2.4 m gap at the top
PASSAGE = ObstacleMap((0, 0, 7.8, 5.7), [box(3.9, 0.725, 0.2, 1.45), box(3.9, 2.925, 0.2, 0.75)])


# intentions that expire quickly, so the tests can watch them go
SHORT_VALIDITY = CycleParams(
    intention=IntentionParams(
        validity_s=(
            (IntentionKind.TAKE_CONTROL, 2.0),
            (IntentionKind.NARROW_PASSAGE, 3.0),
            (IntentionKind.ROUTE_NOT_ALLOWED, 4.0),
        )
    )
)


def pair_on_open_floor(mode: Mode = Mode.PIA) -> KinematicPair:
    cycle = PIACycle(OPEN, goal=(18.0, 5.75), params=CycleParams(mode=mode))
    return KinematicPair(cycle, x=2.0, y=5.0)


def constant(fx: float, fy: float):
    return lambda t, pair: (fx, fy)


def said(info) -> list[str]:
    """The texts of a tick's events, as the trace shows them."""
    return [e.text for e in info.events]


def at_angle(deg: float, magnitude: float):
    a = math.radians(deg)
    return constant(magnitude * math.cos(a), magnitude * math.sin(a))


# --- direction of response --------------------------------------------------------------


def test_in_slave_mode_the_robot_waits_for_the_human():
    pair = pair_on_open_floor(Mode.SLAVE)
    pair.run(1.0)
    assert abs(pair.v) < 1e-9 and abs(pair.omega) < 1e-9


def test_pushing_the_bar_forward_makes_the_robot_go_forward():
    pair = pair_on_open_floor(Mode.SLAVE)
    pair.run(1.5, constant(20.0, 0.0))
    assert pair.v > 0.2
    assert abs(pair.omega) < 1e-6


def test_pulling_left_turns_the_robot_left():
    pair = pair_on_open_floor(Mode.SLAVE)
    pair.run(1.0, constant(0.0, 20.0))
    assert pair.omega > 0.2
    right = pair_on_open_floor(Mode.SLAVE)
    right.run(1.0, constant(0.0, -20.0))
    assert right.omega < -0.2


@settings(max_examples=15, deadline=None)
@given(st.floats(8.0, 60.0), st.floats(-40.0, 40.0))
def test_any_forward_push_carries_the_bar_forward_and_any_left_pull_turns_left(magnitude, deg):
    # the push acts on the bar: the bar's midpoint (frame C) goes forward, however the
    # base itself moves to turn the pair about it
    forward = pair_on_open_floor(Mode.SLAVE)
    forward.run(1.0, at_angle(deg, magnitude))
    start = forward.infos[0].c_origin
    end = forward.infos[-1].c_origin
    assert end[0] - start[0] > 0.02
    left = pair_on_open_floor(Mode.SLAVE)
    left.run(0.5, at_angle(90 + deg, magnitude))
    assert left.omega > 0.05


def test_a_helping_push_speeds_the_robot_up():
    alone, pushed = pair_on_open_floor(), pair_on_open_floor()
    alone.run(2.0)
    pushed.run(2.0, constant(20.0, 0.0))
    assert pushed.v > alone.v + 0.1


def test_the_robot_discounts_its_own_acceleration():
    pair = pair_on_open_floor()
    pair.run(1.0)  # accelerating from rest, nobody pulls: the sensor reads only inertia
    accel = (
        max(abs(b.v - a.v) for a, b in zip(pair.commands, pair.commands[1:], strict=False))
        / pair.dt
    )
    assert accel > 0.5
    assert max(math.hypot(*i.f_h) for i in pair.infos[2:]) < 1e-6


# --- roles in the paper's situations (Fig. 3) --------------------------------------------


def test_situation_b_helping_force_is_collaborative_and_potentiated():
    pair = pair_on_open_floor()
    info = pair.run(1.0, at_angle(30, 20.0))
    assert info.roles == Roles(Role.COLLABORATIVE, Role.COLLABORATIVE)
    assert info.i_im == pytest.approx(info.cos_phi) and info.i_im >= 0.5
    assert info.f_des == pytest.approx(
        tuple(desired_force(info.f_env, info.f_h, info.i_im, 1.0, 1.0))
    )


def test_situation_d_opposing_force_is_adversarial_and_not_potentiated():
    params = CycleParams(awareness=AwarenessParams(adversarial_w_e_gain=1.25))
    pair = KinematicPair(PIACycle(OPEN, goal=(18.0, 5.75), params=params), x=2.0, y=5.0)
    info = pair.run(1.0, at_angle(160, 30.0))
    assert info.roles == Roles(Role.ADVERSARIAL, Role.MASTER)
    assert info.i_im == 0.0
    assert info.w_e == pytest.approx(1.25)  # w_E favoured
    expected = desired_force(info.f_env, info.f_h, 0.0, 1.25, 1.0)
    assert info.f_des == pytest.approx(tuple(expected))


def test_situation_c_accepted_narrow_passage_is_collaborative():
    pair = KinematicPair(PIACycle(PASSAGE, goal=(6.6, 2.0)), x=0.95, y=1.25)
    pair.run(0.3)
    info = pair.press(2)
    assert any(e.startswith("accepted narrow_passage") for e in said(info))
    info = pair.run(0.5, at_angle(100, 15.0))  # pulling sideways to get behind the robot
    assert info.roles == Roles(Role.COLLABORATIVE, Role.COLLABORATIVE)


def test_weak_force_is_neutral():
    info = pair_on_open_floor().run(1.0, at_angle(0, 2.0))
    assert info.roles.human is Role.NEUTRAL


def test_teacher_mode_ignores_the_human():
    alone = pair_on_open_floor(Mode.TEACHER)
    pushed = pair_on_open_floor(Mode.TEACHER)
    alone.run(1.5)
    info = pushed.run(1.5, constant(0.0, 30.0))
    assert pushed.omega == pytest.approx(alone.omega, abs=1e-9)
    assert info.roles.robot is Role.MASTER


# --- explicit intentions --------------------------------------------------------------


def _mean_side(points: np.ndarray) -> float:
    return float(np.sign(np.mean(points[:, 1]) - 2.85))


def test_route_not_allowed_puts_a_virtual_obstacle_ahead_and_replans():
    pair = KinematicPair(PIACycle(TWO_ROUTES, goal=(6.6, 2.85)), x=0.7, y=2.1)
    info = pair.run(1.0)
    side = _mean_side(info.route.points)
    info = pair.press(3)
    accepted = [e for e in said(info) if e.startswith("accepted route_not_allowed")]
    assert accepted and "replanned" in said(info)
    (intention,) = info.intentions
    vx, vy, radius = intention.disc
    assert _mean_side(info.route.points) == -side  # the other way round the block
    assert min(math.hypot(x - vx, y - vy) for x, y in info.route.points) > radius + 0.9
    final = pair.run(40.0, until_goal=True)
    assert final.goal_reached
    assert final.replans == 1
    passing = np.array([y for x, y, _ in pair.poses if 3.1 < x < 4.7])
    assert passing.size and np.all(np.sign(passing - 2.85) == -side)


def test_explicit_intentions_expire_on_time():
    params = SHORT_VALIDITY
    pair = KinematicPair(PIACycle(TWO_ROUTES, goal=(6.6, 2.85), params=params), x=0.7, y=2.1)
    pair.run(0.5)
    pressed_at = pair.t
    pair.press(3)
    pair.run(4.0 - 2 * pair.dt)
    assert pair.infos[-1].intentions
    info = pair.run(2 * pair.dt)
    events = [e for i in pair.infos[-2:] for e in said(i)]
    assert "expired route_not_allowed" in events
    assert not info.intentions
    expiry_tick = next(i for i in pair.infos if "expired route_not_allowed" in said(i))
    assert expiry_tick.t == pytest.approx(pressed_at + 4.0, abs=1e-6)
    assert "replanned" in said(expiry_tick)


def test_take_control_hands_the_lead_to_the_human_until_it_expires():
    params = SHORT_VALIDITY
    pair = KinematicPair(PIACycle(OPEN, goal=(18.0, 5.75), params=params), x=2.0, y=5.0)
    pair.run(0.5)
    info = pair.press(1)
    assert info.roles == Roles(Role.MASTER, Role.SLAVE)
    # in free space the environment force is now zero: the goal no longer pulls
    assert info.f_env == pytest.approx((0.0, 0.0), abs=1e-9)
    assert math.hypot(*info.f_goal) > 1.0
    pair.run(1.5, constant(0.0, 15.0))
    assert pair.omega > 0.2  # the human steers
    info = pair.run(0.5)
    assert not info.intentions and info.roles.human is not Role.MASTER
    assert info.f_env[0] > 1.0


def test_narrow_passage_goes_through_the_gap_in_line():
    pair = KinematicPair(PIACycle(PASSAGE, goal=(6.6, 2.0)), x=0.95, y=1.25)
    info = pair.run(0.3)
    assert info.route.points[:, 1].max() > 3.3  # side by side, only the wide gap fits
    info = pair.press(2)
    (intention,) = info.intentions
    assert intention.subgoal[0] > 4.0  # past the far end of the gap
    assert info.formation is Formation.IN_LINE
    through = info.route.points[np.abs(info.route.points[:, 0] - 3.9) < 0.05]
    assert np.all(np.abs(through[:, 1] - 2.0) < 0.55)
    info = pair.run(25.0, until_goal=True)
    events = [e for i in pair.infos for e in said(i)]
    assert "completed narrow_passage" in events
    assert info.goal_reached and info.formation is Formation.SIDE_BY_SIDE
    xs = np.array([p[0] for p in pair.poses])
    ys = np.array([p[1] for p in pair.poses])
    crossing = np.abs(xs - 3.9) < 0.1
    assert crossing.any() and np.all(
        ys[crossing] < 2.6
    )  # the robot itself went through the narrow gap


def test_a_narrow_passage_press_with_no_passage_is_rejected():
    pair = pair_on_open_floor()
    info = pair.press(2)
    assert any(e.startswith("rejected narrow_passage") for e in said(info))
    assert not info.intentions


def test_unassigned_buttons_are_ignored_and_logged():
    pair = pair_on_open_floor()
    info = pair.press(4)
    assert "button 4 is unassigned: ignored" in said(info)
    assert not info.intentions and info.button_presses == 1


# --- reaching the goal, safety, bad input --------------------------------------------


def test_the_pair_goes_round_the_block_to_the_goal_and_stops():
    pair = KinematicPair(PIACycle(TWO_ROUTES, goal=(6.6, 2.85)), x=0.7, y=2.1)
    info = pair.run(40.0, until_goal=True)
    assert info.goal_reached
    assert pair.commands[-1].v == 0.0 and pair.commands[-1].omega == 0.0
    block = TWO_ROUTES.polygons[0]
    import shapely

    assert min(shapely.distance(block, shapely.Point(x, y)) for x, y, _ in pair.poses) > 0.28


def test_same_inputs_give_same_commands():
    runs = []
    for _ in range(2):
        pair = KinematicPair(PIACycle(TWO_ROUTES, goal=(6.6, 2.85)), x=0.7, y=2.1)
        pair.run(3.0, at_angle(20, 8.0))
        runs.append([(c.v, c.omega) for c in pair.commands])
    assert runs[0] == runs[1]


def _perception(t, wrench=None, stamp=None):
    wrench = wrench or Wrench2D(0.0, 0.0, 0.0)
    return Perception(
        t=t,
        robot=Pose2D(2.0, 5.0, 0.0),
        human=Pose2D(2.25, 6.35, 0.0),
        wrench=wrench,
        robot_twist=Twist2D(0.0, 0.0),
        sensor_yaw=math.pi / 2,
        wrench_stamp=stamp if stamp is not None else t,
        pose_stamp=t,
    )


def test_stale_wrench_stops_the_robot_within_limits_and_it_resumes():
    cycle = PIACycle(OPEN, goal=(18.0, 5.75))
    t, v = 0.0, 0.0
    for _ in range(200):
        cmd, _ = cycle.step(_perception(t))
        v, t = cmd.v, t + 0.01
    assert v > 0.5
    last_fresh = t - 0.01
    speeds = []
    for _ in range(200):
        cmd, info = cycle.step(_perception(t, stamp=last_fresh))
        speeds.append(cmd.v)
        t += 0.01
    assert info.fault == "wrench is stale" and cmd.stopping
    assert speeds[-1] == 0.0
    # decelerates no faster than the limit, and only once the reading is 0.1 s old
    steps = np.diff([v, *speeds])
    assert np.all(steps >= -cycle.params.limits.accel_max_mps2 * 0.01 - 1e-12)
    assert speeds[8] > 0.5
    cmd, info = cycle.step(_perception(t))
    assert not cmd.stopping and info.fault == ""


def test_nan_wrench_is_a_safe_stop_not_a_nan_command():
    cycle = PIACycle(OPEN, goal=(18.0, 5.75))
    cycle.step(_perception(0.0))
    cmd, info = cycle.step(_perception(0.01, Wrench2D(math.nan, 0.0, 0.0)))
    assert cmd.stopping and "not finite" in info.fault
    assert math.isfinite(cmd.v) and math.isfinite(cmd.omega)


def test_goal_inside_an_obstacle_is_refused_at_construction():
    with pytest.raises(GoalBlockedError, match="inside an obstacle"):
        PIACycle(TWO_ROUTES, goal=(3.9, 2.85))


def test_unreachable_goal_gives_a_safe_stop_with_the_reason():
    walled = ObstacleMap((0, 0, 7.8, 5.7), [box(3.9, 2.85, 0.2, 5.7)])
    cycle = PIACycle(walled, goal=(6.6, 2.85))
    cmd, info = cycle.step(_perception(0.0))
    assert cmd.stopping and cmd.v == 0.0
    assert info.fault.startswith("no route") and "no collision-free route" in info.fault


def test_projections_cover_each_option_over_the_horizon():
    pair = KinematicPair(PIACycle(TWO_ROUTES, goal=(6.6, 2.85)), x=0.7, y=2.1)
    pair.run(1.0)
    info = pair.press(3)
    info = pair.run(0.3)
    options = {p.option: p for p in info.projections}
    assert set(options) == {"none", "route_not_allowed"}
    for proj in options.values():
        assert len(proj.path) == 20 and proj.dt_s == pytest.approx(0.1)
    start = np.array(info.c_origin)
    assert all(np.hypot(*(np.array(p.end[:2]) - start)) > 0.3 for p in options.values())
    ends = [np.array(p.end[:2]) for p in options.values()]
    assert np.hypot(*(ends[0] - ends[1])) > 0.05  # the options lead to different places


def test_projections_read_late_equal_projections_read_at_their_tick():
    # the projections roll out when first read: reading them at the end of a run (after
    # presses, replans and expiries changed the cycle's state) gives what reading them at
    # their own tick gave, and reading them or not changes no command
    def run(read_each_tick):
        pair = KinematicPair(
            PIACycle(TWO_ROUTES, goal=(6.6, 2.85), params=SHORT_VALIDITY), 0.7, 2.1
        )
        seen = []
        for k in range(12):
            info = pair.press(3) if k == 2 else pair.run(0.5, at_angle(100.0, 12.0))
            if read_each_tick:
                seen.append(tuple(info.projections))
        return pair, seen

    eager, seen = run(True)
    lazy, _ = run(False)
    assert lazy.commands == eager.commands
    assert len({p for proj in seen for p in proj}) > 10  # many distinct projections
    options = {p.option for proj in seen for p in proj}
    assert options == {"none", "route_not_allowed"}
    late = [tuple(info.projections) for info in lazy.infos]
    assert late == [tuple(info.projections) for info in eager.infos]


anything = st.floats(allow_nan=True, allow_infinity=True, width=32)
sane = st.floats(-100.0, 100.0)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.tuples(sane, sane, anything, st.floats(0.001, 0.3), st.booleans(), st.floats(-0.3, 0.3)),
        min_size=1,
        max_size=30,
    )
)
def test_any_input_gives_commands_within_limits_and_bounded_forces(ticks):
    cycle = PIACycle(TWO_ROUTES, goal=(6.6, 2.85))
    limits = cycle.params.limits
    f_max = cycle.params.force.f_max_N
    t, v, w = 0.0, 0.0, 0.0
    x, y, th = 1.2, 1.2, 0.3
    for fx, fy, junk, dt, use_junk, dth in ticks:
        wrench = Wrench2D(junk if use_junk else fx, fy, 0.0)
        p = Perception(
            t=t,
            robot=Pose2D(x, y, th),
            human=Pose2D(x, y + 1.3, th),
            wrench=wrench,
            robot_twist=Twist2D(v, w),
            sensor_yaw=math.pi / 2 + dth,
            buttons=(use_junk, False, dth > 0.25),
            wrench_stamp=t,
            pose_stamp=t,
        )
        cmd, info = cycle.step(p)
        assert math.isfinite(cmd.v) and math.isfinite(cmd.omega)
        assert within_limits(cmd.v, cmd.omega, v, w, info.dt, limits)
        assert math.hypot(*info.f_env) <= f_max + 1e-9
        assert math.hypot(*info.f_des) <= 1.5 * f_max * (1.25 + 2) / (1.25 + 1) + 1e-9
        assert all(math.isfinite(c) for c in (*info.f_des, *info.f_h, info.i_im))
        v, w = cmd.v, cmd.omega
        x += v * dt * math.cos(th)
        y += v * dt * math.sin(th)
        th += w * dt
        t += dt


def _push_into_the_wall(slow_zone_m: float) -> KinematicPair:
    params = CycleParams(mode=Mode.SLAVE, slow_zone_m=slow_zone_m)
    # facing the east wall (x = 20) from 0.72 m away, pushed forward hard
    pair = KinematicPair(PIACycle(OPEN, goal=(15.0, 5.75), params=params), x=19.0, y=4.0)
    pair.run(4.0, constant(50.0, 0.0))
    return pair


def _closest_to_the_wall(pair: KinematicPair) -> float:
    # the person stands at the bar's end, 0.25 m ahead of the robot's centre, and is the
    # first to reach the wall; the robot's own front is 0.28 m ahead
    return min(20.0 - x - max(0.28, 0.25 + 0.25) for x, _, _ in pair.poses)


def test_the_collision_monitor_stops_the_robot_before_the_wall():
    pair = _push_into_the_wall(0.08)
    closest = _closest_to_the_wall(pair)
    assert 0.0 < closest <= 0.08  # it came close, and stopped short of contact
    events = [e for i in pair.infos for e in said(i)]
    assert "collision monitor: slow" in events and "collision monitor: stop" in events
    assert pair.commands[-1].v == pytest.approx(0.0, abs=1e-9)
    # it still lets the robot back away
    pair.run(1.0, constant(-30.0, 0.0))
    assert pair.commands[-1].v < -0.05


def test_without_the_monitor_the_same_push_reaches_the_wall():
    pair = _push_into_the_wall(0.0)
    assert _closest_to_the_wall(pair) < 0.0


# any field of a perception may be junk: NaN, inf, stale or from the future
junk_float = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.floats(-50.0, 50.0))


@settings(max_examples=80, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.fixed_dictionaries(
            {
                "field": st.sampled_from(
                    [
                        "t",
                        "x",
                        "theta",
                        "v",
                        "omega",
                        "yaw",
                        "fx",
                        "human_x",
                        "handle_y",
                        "wrench_stamp",
                        "pose_stamp",
                        "none",
                    ]
                ),
                "value": junk_float,
                "fx": st.floats(-300.0, 300.0),
                "dt": st.floats(-0.05, 0.3),
            }
        ),
        min_size=1,
        max_size=25,
    )
)
def test_no_field_of_a_perception_can_break_the_command(ticks):
    cycle = PIACycle(TWO_ROUTES, goal=(6.6, 2.85))
    limits = cycle.params.limits
    t, v, w = 0.0, 0.0, 0.0
    for tick in ticks:
        base = {
            "t": t,
            "x": 1.2,
            "theta": 0.3,
            "v": v,
            "omega": w,
            "yaw": math.pi / 2,
            "fx": tick["fx"],
            "human_x": 1.2,
            "handle_y": 2.5,
            "wrench_stamp": t,
            "pose_stamp": t,
        }
        if tick["field"] != "none":
            base[tick["field"]] = tick["value"]
        p = Perception(
            t=base["t"],
            robot=Pose2D(base["x"], 1.2, base["theta"]),
            human=Pose2D(base["human_x"], 2.5, 0.0),
            wrench=Wrench2D(base["fx"], 3.0, 0.0),
            robot_twist=Twist2D(base["v"], base["omega"]),
            sensor_yaw=base["yaw"],
            wrench_stamp=base["wrench_stamp"],
            pose_stamp=base["pose_stamp"],
            handle=(1.5, base["handle_y"]),
        )
        cmd, info = cycle.step(p)
        assert math.isfinite(cmd.v) and math.isfinite(cmd.omega)
        assert within_limits(cmd.v, cmd.omega, v, w, info.dt, limits)
        v, w = cmd.v, cmd.omega
        t += max(tick["dt"], 0.0)


_SHORTCUT_MAP = ObstacleMap(
    (0.0, 0.0, 7.83, 5.71),  # not a whole number of 5 cm cells: the wall inside the last one
    [box(3.0, 2.0, 1.0, 0.6), box(5.5, 4.0, 0.4, 1.2, yaw=0.5)],
)


@functools.cache
def _shortcut_cycle():
    return PIACycle(_SHORTCUT_MAP, goal=(1.5, 4.0))


@settings(max_examples=400, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.lists(
        st.tuples(st.floats(-0.5, 8.3), st.floats(-0.5, 6.2), st.sampled_from([0.02, 0.05, 0.3])),
        min_size=1,
        max_size=5,
    ),
    st.floats(0.02, 0.6),
)
def test_the_grid_shortcut_of_the_collision_monitor_never_says_clear_when_it_is_not(points, within):
    cycle = _shortcut_cycle()
    g = cycle.grid
    frame = (float(g.x0), float(g.y0), float(g.resolution_m))
    if clear_on_grid(points, within, (g.clearance_m, *frame)):
        for point in points:  # the exact look-up finds nothing within reach either
            assert cycle.obstacles.border_vectors([point], within, near=point[:2]) == []


# --- the compiled tick ------------------------------------------------------------------


def _wander(enabled: bool, seed: int, mode: Mode, monkeypatch) -> KinematicPair:
    """A pair pushed about at random for 12 s: near the block and the walls, through a
    virtual obstacle and a narrow passage, with the compiled tick or the plain one."""
    from cocarry import jit

    monkeypatch.setattr(jit, "ENABLED", enabled)
    rng = np.random.default_rng(seed)
    pushes = rng.normal(0.0, 25.0, (40, 2))
    pair = KinematicPair(
        PIACycle(TWO_ROUTES, goal=(6.6, 2.85), params=CycleParams(mode=mode)), x=0.7, y=2.1
    )
    for k, push in enumerate(pushes):
        force = (float(push[0]) + 25.0, float(push[1]))
        if k == 8:
            pair.press(3)  # route not allowed: a disc of the environment
        if k == 20:
            pair.press(2)  # narrow passage: the other formation
        pair.run(0.3, constant(*force))
    return pair


@pytest.mark.parametrize("mode", [Mode.PIA, Mode.SLAVE])
def test_the_compiled_tick_gives_the_same_bits_as_the_plain_one(mode, monkeypatch):
    from cocarry.cycle.compiled import tick_functions

    if tick_functions() is None:
        pytest.skip("needs the fast extra (numba)")
    for seed in (0, 1):
        compiled = _wander(True, seed, mode, monkeypatch)
        plain = _wander(False, seed, mode, monkeypatch)
        assert compiled.commands == plain.commands
        for a, b in zip(compiled.infos, plain.infos, strict=True):
            for f in dataclasses.fields(a):
                if f.name not in ("route", "projections", "hypotheses"):
                    assert getattr(a, f.name) == getattr(b, f.name), (a.t, f.name)
            assert np.array_equal(a.route.points, b.route.points), a.t
    events = {e.split(":")[0] for i in plain.infos for e in said(i)}
    assert "collision monitor" in events  # all of it ran
    if mode is Mode.PIA:
        assert "accepted route_not_allowed" in events
        assert any(i.formation is Formation.IN_LINE for i in plain.infos)


def test_a_goal_and_poses_given_as_ints_give_the_plain_ticks_bits(monkeypatch):
    # the compiled tick calls machine code for the argument types of its warm-up, all
    # floats: ints must arrive as the same floats, and no float may be cut to an int
    from cocarry import jit
    from cocarry.cycle.compiled import tick_functions

    if tick_functions() is None:
        pytest.skip("needs the fast extra (numba)")

    def run(enabled):
        monkeypatch.setattr(jit, "ENABLED", enabled)
        cycle = PIACycle(TWO_ROUTES, goal=(6, 3))
        out = []
        for k in range(60):
            perception = Perception(
                t=k / 100,
                robot=Pose2D(1, 2, 0),
                human=Pose2D(1, 3),
                wrench=Wrench2D(0, -12 + k % 7, 0),
                robot_twist=Twist2D(0.25 * (k % 3), -0.125),
                sensor_yaw=2,
                handle=(1, 3),
            )
            out.append(cycle.step(perception))
        return out

    compiled, plain = run(True), run(False)
    assert [c for c, _ in compiled] == [c for c, _ in plain]
    assert [i.f_des for _, i in compiled] == [i.f_des for _, i in plain]
    assert any(c.v != 0.0 for c, _ in plain)


@pytest.mark.parametrize(
    ("robot", "human", "handle", "off"),
    [
        ((1.0, 2.0), (1.0, 3.0), (1.0, 3.0), False),
        ((-0.9, 2.0), (1.0, 3.0), None, False),  # within a metre of the map: a reading
        ((-1.1, 2.0), (1.0, 3.0), None, True),
        ((1.0, 2.0), (1.0, 99.0), (1.0, 3.0), True),
        ((1.0, 2.0), (1.0, 3.0), (1.0, -1.2), True),
    ],
)
def test_a_pose_far_outside_the_map_stops_the_robot(robot, human, handle, off):
    assert TWO_ROUTES.bounds[:2] == (0, 0)  # the cases above are placed for this corner
    cycle = PIACycle(TWO_ROUTES, goal=(6.6, 2.85))
    p = Perception(
        t=0.0, robot=Pose2D(*robot), human=Pose2D(*human), wrench=Wrench2D(), handle=handle
    )
    command, info = cycle.step(p)
    assert (info.fault == "pose is outside the map") is off
    if off:
        assert command.stopping and (command.v, command.omega) == (0.0, 0.0)


def test_the_tick_constants_are_the_parameters_as_floats_whatever_was_given():
    # the compiled tick runs machine code for the warm-up's types: a parameter given as an
    # int must arrive as a float (else numba would compile again mid-run, or cut a float)
    from cocarry.cycle.compiled import CompiledTick
    from cocarry.cycle.pia import PIACycle
    from cocarry.model.explicit import apply_intentions
    from cocarry.params import ControllerParams, LimitParams, PairGeometry

    params = CycleParams(
        geometry=PairGeometry(bar_length_m=1, bar_mass_kg=2),
        controller=ControllerParams(k_p=-2, k_d=0),
        limits=LimitParams(v_max_mps=1, accel_max_mps2=1),
    )
    cycle = PIACycle(TWO_ROUTES, goal=(6, 3), params=params)
    tick: CompiledTick = cycle.tick
    k = tick.constants(apply_intentions((), cycle.goal))

    def leaves(value):
        if isinstance(value, tuple):
            for v in value:
                yield from leaves(v)
        else:
            yield value

    kinds = {type(v) for v in leaves(k)}
    assert kinds <= {float, bool, int}
    assert type(k.roles.mode) is int  # the mode's number, the only int
    assert all(type(v) is float for v in leaves((k.body, k.force.d_max, k.goal_test, k.grid)))
    assert k.body.bar_length == 1.0 and k.body.bar_mass == 2.0
    assert k.drive.controller.k_p == -2.0 and type(k.drive.controller.k_d) is float
    assert k.drive.limits == (-0.5, 1.0, 1.0, 1.0, 1.5, math.inf)
    assert k.goal_test.goal == (6.0, 3.0)
    # frame C's origin side by side: the grasp plus half the bar to the left
    g = params.geometry
    assert (k.body.c_x, k.body.c_y) == pytest.approx((g.grasp_x_m, g.grasp_y_m + 0.5))


@settings(max_examples=60, deadline=None)
@given(st.floats(-50, 50), st.floats(-50, 50), st.floats(-10, 10), st.sampled_from(list(Formation)))
def test_frame_c_alone_is_the_first_body_point_to_the_bit(x, y, th, formation):
    from cocarry.cycle.build import PairBuild

    build = PairBuild(CycleParams())
    assert build.c_origin(x, y, th, formation) == build.points(x, y, th, formation)[0]


def test_one_body_leaving_an_obstacle_does_not_let_another_close_in():
    """The person at a wall and moving away from it, the robot 5 cm from a box ahead:
    the monitor judges each body, so the robot's approach is slowed (before, the closest
    body, the person, leaving its wall let everything through)."""
    from cocarry.control.action import Zones
    from cocarry.control.monitor import GridClearance, monitor_scale
    from cocarry.cycle.build import PairBuild

    ahead = box(5.33 + 0.5, 5.0, 1.0, 0.8)  # its face at x = 5.33, for y in 4.6 .. 5.4
    behind = box(4.98 - 0.5, 6.4, 1.0, 0.8)  # the person's left: its face at x = 4.98
    obstacles = ObstacleMap((0, 0, 10, 10), [ahead, behind])
    build = PairBuild(CycleParams())
    body = build.body(Formation.SIDE_BY_SIDE)
    c, points = build.points(5.0, 5.0, 0.0, Formation.SIDE_BY_SIDE)
    person = points[2]
    assert person[0] - person[2] - 4.98 == pytest.approx(0.02)  # 2 cm from its wall
    grid = GridClearance(np.zeros((100, 100)), 0.0, 0.0, 0.1)  # no shortcut: look exactly
    v = 0.2
    scale = monitor_scale(obstacles, grid, (5.0, 5.0, 0.0), (v, 0.0), points, c, body,
                          Zones(0.02, 0.08), 0.8)  # fmt: skip
    # the robot: 0.05 m from the box, 0.02 m of stop zone and 0.1 s × 0.2 m/s of the base's
    # response: v ≤ √(2 · 0.8 · 0.01) = 0.126
    assert scale == pytest.approx(math.sqrt(2 * 0.8 * 0.01) / v, rel=1e-9)
    # backing away from the box takes the person into its wall, 2 cm off: within the
    # stop zone, so that is held too
    assert monitor_scale(obstacles, grid, (5.0, 5.0, 0.0), (-v, 0.0), points, c, body,
                         Zones(0.02, 0.08), 0.8) == 0.0  # fmt: skip


def test_a_slave_robot_at_a_corner_slides_round_it_instead_of_waiting():
    """paper2 · volunteer3 · seeds 4 and 7 stopped at a box's corner for good: the
    monitor stopped the command, and the force kept pointing into the corner. The robot
    now turns alone where turning is clear, and goes on."""
    from cocarry.experiments.episode.loop import run_episode
    from cocarry.humans import get_profile
    from cocarry.scenarios import load_scenario

    for seed in (4, 7):
        r = run_episode(load_scenario("paper2"), get_profile("volunteer3"), seed)
        assert r.metrics["success"], (seed, r.metrics["failure"])
        slides = [e for e in r.events if e["source"] == "robot" and "slide" in e["text"]]
        assert slides, seed


def test_the_monitor_looks_as_far_ahead_as_the_swinging_bar_needs_to_brake():
    """Turning on the spot (v = 0) with the person 0.30 m from a box on the side the bar
    swings to: the bar's far end moves at ω·L, so braking it takes (ω·L)² / 2a (and the
    base's response, 0.1 s), and the monitor looks that far. (Before, it looked
    v² / 2a + 5 cm ahead — 7 cm in all for a turn — and let the bar swing on into the box.)"""
    from cocarry.control.action import Zones
    from cocarry.control.monitor import GridClearance, monitor_scale
    from cocarry.cycle.build import PairBuild

    build = PairBuild(CycleParams())
    body = build.body(Formation.SIDE_BY_SIDE)
    c, points = build.points(5.0, 5.0, 0.0, Formation.SIDE_BY_SIDE)
    person = points[2]
    assert person == pytest.approx((5.25, 6.35, 0.25))  # the bar's far end, to the left
    face = person[0] - person[2] - 0.30  # 0.30 m on the side a left turn swings it to
    obstacles = ObstacleMap((0, 0, 10, 10), [box(face - 0.5, 6.35, 1.0, 0.7)])
    grid = GridClearance(np.zeros((100, 100)), 0.0, 0.0, 0.1)  # no shortcut: look exactly
    omega, bar, a = 0.8, 1.2, 0.8
    scale = monitor_scale(obstacles, grid, (5.0, 5.0, 0.0), (0.0, omega), points, c, body,
                          Zones(0.02, 0.08), a)  # fmt: skip
    # the far end at 0.96 m/s looks 0.02 + 0.96² / 1.6 + 0.096 + 0.05 = 0.742 m ahead (the
    # 0.1 s of the base's response included); 0.30 m off, it may go
    # √(2 · 0.8 · (0.30 - 0.02 - 0.096)) = 0.543 m/s: a factor of 0.565
    room = 0.30 - 0.02 - omega * bar * 0.1
    assert scale == pytest.approx(math.sqrt(2 * a * room) / (omega * bar), rel=1e-9)
    # turning the other way swings it away: nothing to do
    assert monitor_scale(obstacles, grid, (5.0, 5.0, 0.0), (0.0, -omega), points, c, body,
                         Zones(0.02, 0.08), a) == 1.0  # fmt: skip


def test_a_back_off_is_led_by_the_robot_alone_only_from_a_collaborative_person():
    """While it backs off from a stall, the robot leaves the person's force out of eq 14
    (w_h = 0) when, as the back-off began, the roles read the person as collaborative:
    pushing the way that got stuck. A person read as adversarial or neutral is telling it
    something (paper3's hidden route), and keeps their term. Decided once per back-off."""
    from cocarry.model.roles import RolePair

    recovery = PIACycle(OPEN, goal=(18.0, 5.75), params=CycleParams()).recovery
    together, opposed, robot_leads = RolePair.TOGETHER, RolePair.OPPOSED, RolePair.ROBOT_LEADS
    assert recovery.waypoint is None and not recovery.leads_out(together)  # no back-off on
    recovery.waypoint, recovery.until = (3.0, 5.0), 12.0
    assert recovery.leads_out(together)
    assert recovery.leads_out(opposed)  # the same back-off: decided as it began
    recovery.until = 20.0  # the next back-off, begun with an adversarial person
    assert not recovery.leads_out(opposed) and not recovery.leads_out(together)
    recovery.until = 30.0
    assert not recovery.leads_out(robot_leads)
    recovery.waypoint = None  # over
    assert not recovery.leads_out(together)


def test_a_safe_stop_is_announced_once_however_its_reading_changes():
    """A pull over the safety limit that keeps growing is one stop: one safe-stop event as
    it begins, not one for each new reading of the force (it was one a tick, in the
    stress suite's jams); a stop of another kind is announced again."""
    cycle = PIACycle(OPEN, goal=(18.0, 5.75))
    texts, t = [], 0.0
    for k in range(50):
        pull = Wrench2D(0.0, 150.0 + k, 0.0)  # 150 N and up: over the 140 N limit
        _, info = cycle.step(_perception(t, pull))
        texts += [e.text for e in info.events if e.kind == "safe_stop"]
        t += 0.01
    _, info = cycle.step(_perception(t, Wrench2D(math.nan, 0.0, 0.0)))
    texts += [e.text for e in info.events if e.kind == "safe_stop"]
    assert len(texts) == 2, texts
    assert texts[0] == "safe stop: force 150 N above the safety limit of 140 N"
    assert "not finite" in texts[1]
