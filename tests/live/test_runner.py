"""The live runner and its configuration, with a fake transport (no middleware)."""

import itertools
import math

import pytest

from cocarry.live import InputBuffer, LiveRunner, load_live_config
from cocarry.live.config import LiveConfigError
from cocarry.scenarios import load_scenario


class FakeTransport:
    """A clock that advances by the sleeps, inputs from a function of time, outputs kept."""

    def __init__(self, feed, late_every=0, late_s=0.0):
        self.t = 1000.0
        self.feed = feed
        self.commands = []
        self.states = []
        self.health = []
        self.closed = False
        self.late_every = late_every
        self.late_s = late_s
        self._ticks = 0

    def start(self, buffer):
        self.buffer = buffer

    def now(self):
        return self.t

    def sleep(self, seconds):
        self._ticks += 1
        extra = self.late_s if self.late_every and self._ticks % self.late_every == 0 else 0.0
        self.t += seconds + extra
        self.feed(self.buffer, self.t)

    def publish_command(self, command):
        self.commands.append((self.t, command))

    def publish_state(self, command, info, wrench_stamp):
        self.states.append((self.t, info))

    def publish_health(self, health):
        self.health.append((self.t, health))

    def ok(self):
        return True

    def close(self):
        self.closed = True


@pytest.fixture(scope="module")
def paper1():
    return load_scenario("paper1")


def _fresh(loaded, wrench_until=math.inf):
    start = loaded.start

    def feed(buffer, t):
        if t - 1000.0 < wrench_until:
            buffer.set_wrench(t, 0.0, 0.0, 0.0)
        buffer.set_robot_pose(t, start.x, start.y, start.theta)
        buffer.set_human_pose(t, start.x - 0.2, start.y + 1.3)
        buffer.set_arm_yaw(math.pi / 2)
        buffer.set_twist(0.0, 0.0)

    return feed


def _runner(loaded, transport, **kw):
    return LiveRunner(loaded, transport, rate_hz=100.0, sleep=transport.sleep, **kw)


def test_the_loop_keeps_its_rate_and_reports_its_lateness(paper1):
    transport = FakeTransport(_fresh(paper1), late_every=10, late_s=0.003)
    runner = _runner(paper1, transport)
    runner.buffer.set_wrench(1000.0, 0.0, 0.0, 0.0)
    stats = runner.run(duration_s=1.0).summary()
    assert stats["ticks"] == pytest.approx(100, abs=2)
    # every tenth tick starts 3 ms late, the others on time
    assert stats["jitter_median_ms"] == pytest.approx(0.0, abs=1e-6)
    assert stats["jitter_max_ms"] == pytest.approx(3.0, abs=1e-6)
    assert transport.closed


def test_nothing_received_means_a_safe_stop_and_nothing_moves(paper1):
    transport = FakeTransport(lambda buffer, t: None)
    stats = _runner(paper1, transport).run(duration_s=0.5).summary()
    assert stats["safe_stop_ticks"] == stats["ticks"]
    assert all(c.v == 0.0 and c.omega == 0.0 for _, c in transport.commands)
    assert transport.states[0][1].fault


def test_a_wrench_that_stops_coming_brakes_within_the_acceleration_limit(paper1):
    transport = FakeTransport(_fresh(paper1, wrench_until=2.0))
    runner = _runner(paper1, transport)
    runner.run(duration_s=4.0)
    limits = paper1.cycle_params.limits
    times = [t - 1000.0 for t, _ in transport.commands]
    v = [c.v for _, c in transport.commands]
    moving = max(v[: times.index(next(t for t in times if t > 1.9))])
    assert moving > 0.2  # the robot was leading (teacher mode) before the wrench stopped
    stale = [i for i, (t, info) in enumerate(transport.states) if info.fault == "wrench is stale"]
    assert stale and 2.0 < transport.states[stale[0]][0] - 1000.0 <= 2.0 + 0.1 + 0.02
    after = v[stale[0] - 1 :]
    for a, b in itertools.pairwise(after):
        assert b <= a + 1e-12  # only slower
        assert a - b <= limits.accel_max_mps2 * 0.01 + 1e-9  # never harder than the limit
    assert after[-1] == 0.0


def test_dry_run_publishes_no_command_but_still_its_state(paper1):
    transport = FakeTransport(_fresh(paper1))
    _runner(paper1, transport, dry_run=True).run(duration_s=0.3)
    assert transport.commands == [] and len(transport.states) >= 29


def test_the_buffer_reports_missing_inputs_as_non_finite_and_stamps_the_older_pose():
    buffer = InputBuffer()
    p = buffer.perception(5.0)
    assert not p.wrench.is_finite() and not p.robot.is_finite()
    buffer.set_robot_pose(4.0, 1.0, 2.0, 0.5)
    buffer.set_human_pose(4.5, 1.0, 3.0)
    buffer.set_buttons((0, 1, 0))
    p = buffer.perception(5.0)
    assert p.pose_stamp == 4.0 and p.buttons == (False, True, False)


def test_config_files_are_strict(tmp_path):
    good = tmp_path / "live.yaml"
    good.write_text("scenario: paper4\nrate_hz: 50\ntopics: {cmd_vel: /base/cmd_vel}\n")
    config = load_live_config(good)
    assert config.rate_hz == 50 and config.topics.cmd_vel == "/base/cmd_vel"
    assert config.topics.wrench == "/wrist_ft"
    assert config.ros == 1 and config.ros2.network == "localhost"  # ROS 1 as before; on loopback
    for text, message in (
        ("rate_hz: 0\n", "rate_hz"),
        ("topics: {cmd_vell: /x}\n", "topics.cmd_vell: unknown key; did you mean 'cmd_vel'?"),
        ("ros2: {domian_id: 3}\n", "ros2.domian_id: unknown key; did you mean 'domain_id'?"),
        ("ros2: {network: wan}\n", "ros2.network: Input should be 'localhost' or 'lan'"),
        ("ros2: {domain_id: 300}\n", "ros2.domain_id: Input should be less than or equal to 232"),
        ("ros: 3\n", "ros: Input should be 1 or 2"),
        ("rosy: 2\n", "rosy: unknown key; did you mean 'ros'?"),
        ("scenario: [1\n", "not valid YAML"),
        ("- 1\n", "must be a mapping"),
        ("rate_hz: .nan\n", "rate_hz"),
    ):
        bad = tmp_path / "bad.yaml"
        bad.write_text(text)
        with pytest.raises(LiveConfigError, match=message.replace("[", r"\[")):
            load_live_config(bad)


def test_leaving_the_loop_brakes_to_rest_within_the_limits(paper1):
    transport = FakeTransport(_fresh(paper1))
    runner = _runner(paper1, transport)
    runner.run(duration_s=2.5)  # teacher mode: the robot is leading when the loop ends
    limits = paper1.cycle_params.limits
    braking = [c for _, c in transport.commands if c.reason.startswith("bridge")]
    assert braking and braking[-1].v == 0.0 and braking[-1].reason == "bridge stopped"
    before = [c for _, c in transport.commands if not c.reason.startswith("bridge")][-1]
    speeds = [before.v] + [c.v for c in braking]
    assert before.v > 0.2
    for a, b in itertools.pairwise(speeds):
        assert 0.0 <= a - b <= limits.accel_max_mps2 * 0.01 + 1e-9


@pytest.mark.parametrize("uri", ["nope", "http://:11311", "http://host:port", "ftp://h:1"])
def test_a_malformed_master_uri_from_the_environment_is_named_before_rospy_sees_it(
    uri, monkeypatch
):
    from cocarry.live.ros1 import RosUnavailableError, init_node

    monkeypatch.setenv("ROS_MASTER_URI", uri)
    with pytest.raises(RosUnavailableError, match=r"ROS_MASTER_URI: .* is not a URI like http://"):
        init_node("cocarry_test", None, timeout_s=0.1)


def _at_rest_then(paper1, goal, moving=False):
    """A runner that ticked (at rest, or leading for 2 s), then got ``goal`` on the goal
    topic and ticked once more: the cycle's goal and what it said."""
    said = []
    transport = FakeTransport(_fresh(paper1))
    runner = _runner(paper1, transport, say=said.append)
    runner.run(duration_s=2.0 if moving else 0.0)
    runner.buffer.set_goal(*goal)
    runner.tick(transport.t)
    return runner.cycle.goal, said


def test_a_goal_from_the_goal_topic_is_taken_at_rest(paper1):
    goal, said = _at_rest_then(paper1, (2.0, 2.9, "map"))
    assert goal == (2.0, 2.9) and said == ["new goal (2.00, 2.90)"]


@pytest.mark.parametrize(
    ("goal", "moving", "why"),
    [
        ((2.0, 2.9, "map"), True, "ignored: the robot is moving"),
        ((2.0, 2.9, "odom"), False, "in frame 'odom' ignored: goals are in 'map'"),
        ((50.0, 3.0, "map"), False, "ignored: outside the map (x 0 to 7.8 m, y 0 to 5.7 m)"),
        ((math.nan, 3.0, ""), False, "ignored: outside the map"),
        ((0.05, 0.05, "map"), False, "refused, the goal stays (6.6, 4.1): goal (0.05, 0.05) is"),
    ],
)
def test_a_goal_the_robot_cannot_take_now_is_named_and_the_old_one_kept(paper1, goal, moving, why):
    kept, said = _at_rest_then(paper1, goal, moving)
    assert kept == (6.6, 4.1)
    assert len(said) == 1 and why in said[0]


def test_the_loop_settles_the_garbage_collector_before_its_first_tick(paper1, monkeypatch):
    """A full collection walks numba's and the set-up's objects, some 100 ms: inside the
    loop that is ten ticks late and a stale wrench. The loop settles first (jit.settle)."""
    from cocarry import jit

    transport = FakeTransport(_fresh(paper1))
    settled = []
    monkeypatch.setattr(jit, "settle", lambda: settled.append(len(transport.commands)))
    _runner(paper1, transport).run(duration_s=0.2)
    assert settled == [0]  # once, before any command went out
    assert len(transport.commands) > 10
