"""The loop-back rig: the simulator's world, person and sensor over ROS topics, in real time.

It stands where a robot would: each control period it lets the simulated person act,
publishes what the robot's sensors read (wrench, poses, odometry, the arm's yaw, the
handle's buttons) stamped with the ROS clock, and moves the world under the last
``cmd_vel`` (and grasp) the bridge sent — nothing if none has come. The bridge's state
messages carry its cycle's per-tick record; the rig joins them to its own physical
record, so the episode it writes (``episode.json``, ``trace.csv``, ``trajectory.png``)
has the same fields as ``cocarry simulate``'s, and ``cmd_vel.csv`` holds every command
as received. ``kill_wrench_at`` stops the wrench publisher at that simulated time, as
if its driver died.
"""

from __future__ import annotations

import csv
import io
import json
import math
import threading
import time
from pathlib import Path
from typing import Any

from cocarry.events import parse
from cocarry.experiments.episode import Episode, EpisodeResult
from cocarry.experiments.outputs import write_episode
from cocarry.files import write_atomic
from cocarry.humans.profiles import HumanProfile
from cocarry.live.config import LiveConfig
from cocarry.live.ros1 import init_node
from cocarry.scenarios.loader import LoadedScenario
from cocarry.types import Command, Formation


class _BridgeRow:
    """The bridge's record of one tick, standing in for a ``CycleInfo`` in the episode."""

    route = None  # the bridge keeps its route to itself

    def __init__(self, row: dict[str, Any], events: list[str]) -> None:
        self._row = row
        self.events = tuple(parse(text) for text in events)  # the bridge sends their texts
        self.goal_reached = row.get("goal_reached") in (True, "True")

    def row(self) -> dict[str, Any]:
        return dict(self._row)


def _quaternion(yaw: float) -> tuple[float, float, float, float]:
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


class Rig:
    """One episode of the simulated world, served over ROS 1 (module doc)."""

    def __init__(
        self,
        loaded: LoadedScenario,
        profile: HumanProfile,
        seed: int,
        config: LiveConfig,
        kill_wrench_at: float | None = None,
    ) -> None:
        self.loaded = loaded
        self.config = config
        self.kill_wrench_at = kill_wrench_at
        self.episode = Episode(loaded, profile, seed)
        self.m = init_node("cocarry_rig", config.master_uri, host=config.host)
        rospy = self.m["rospy"]
        self.rospy = rospy
        t = config.topics
        m = self.m
        self._pubs = {
            "wrench": rospy.Publisher(t.wrench, m["WrenchStamped"], queue_size=10),
            "robot_pose": rospy.Publisher(t.robot_pose, m["PoseStamped"], queue_size=10),
            "odom": rospy.Publisher(t.odom, m["Odometry"], queue_size=10),
            "human_pose": rospy.Publisher(t.human_pose, m["PoseStamped"], queue_size=10),
            "handle_pose": rospy.Publisher(t.handle_pose, m["PoseStamped"], queue_size=10),
            "arm_yaw": rospy.Publisher(t.arm_yaw, m["Float64"], queue_size=10),
            "joy": rospy.Publisher(t.joy, m["Joy"], queue_size=10),
        }
        self._map = rospy.Publisher(t.map, m["OccupancyGrid"], queue_size=1, latch=True)
        self._lock = threading.Lock()
        self._command = Command(0.0, 0.0, loaded.formation)
        self._formation = loaded.formation
        self._bridge_row: dict[str, Any] | None = None
        self._bridge_events: list[str] = []
        self.received: list[tuple[float, float, float, float]] = []  # wall, sim t, v, omega
        self._subs = [
            rospy.Subscriber(t.cmd_vel, m["Twist"], self._on_cmd, queue_size=50),
            rospy.Subscriber(t.formation, m["String"], self._on_formation, queue_size=10),
            rospy.Subscriber(t.state, m["String"], self._on_state, queue_size=50),
        ]

    # --- from the bridge ------------------------------------------------------------------

    def _on_cmd(self, msg) -> None:
        with self._lock:
            self._command = Command(msg.linear.x, msg.angular.z, self._formation)
            self.received.append((time.time(), self.episode.state.t, msg.linear.x, msg.angular.z))

    def _on_formation(self, msg) -> None:
        try:
            formation = Formation(msg.data)
        except ValueError:
            return
        with self._lock:
            self._formation = formation
            self._command = Command(self._command.v, self._command.omega, formation)

    def _on_state(self, msg) -> None:
        try:
            data = json.loads(msg.data)
        except ValueError:
            return
        row = data.get("row")
        with self._lock:
            if isinstance(row, dict):
                self._bridge_row = row
            self._bridge_events.extend(data.get("events", []))

    # --- to the bridge --------------------------------------------------------------------

    def _header(self, msg, stamp, frame: str) -> None:
        msg.header.stamp = stamp
        msg.header.frame_id = frame

    def _publish_inputs(self, p, state) -> None:
        m, rospy = self.m, self.rospy
        stamp = rospy.Time.now()
        frames = self.config.frames
        if self.kill_wrench_at is None or state.t < self.kill_wrench_at:
            w = m["WrenchStamped"]()
            self._header(w, stamp, "wrist_ft_link")
            w.wrench.force.x, w.wrench.force.y, w.wrench.torque.z = (
                p.wrench.fx,
                p.wrench.fy,
                p.wrench.tz,
            )
            self._pubs["wrench"].publish(w)
        elif "wrench" in self._pubs:
            self._pubs.pop("wrench").unregister()  # the wrench driver dies
        for name, (x, y, yaw) in (
            ("robot_pose", (p.robot.x, p.robot.y, p.robot.theta)),
            ("human_pose", (p.human.x, p.human.y, 0.0)),
            ("handle_pose", (state.handle[0], state.handle[1], 0.0)),
        ):
            pose = m["PoseStamped"]()
            self._header(pose, stamp, frames.map)
            pose.pose.position.x, pose.pose.position.y = x, y
            q = _quaternion(yaw)
            o = pose.pose.orientation
            o.x, o.y, o.z, o.w = q
            self._pubs[name].publish(pose)
        odom = m["Odometry"]()
        self._header(odom, stamp, frames.map)
        odom.child_frame_id = frames.base
        odom.twist.twist.linear.x = p.robot_twist.v
        odom.twist.twist.angular.z = p.robot_twist.omega
        self._pubs["odom"].publish(odom)
        self._pubs["arm_yaw"].publish(m["Float64"](data=p.sensor_yaw))
        joy = m["Joy"]()
        self._header(joy, stamp, frames.base)
        joy.buttons = [1 if b else 0 for b in p.buttons]
        self._pubs["joy"].publish(joy)

    def _publish_map(self) -> None:
        grid = self.loaded.grid
        msg = self.m["OccupancyGrid"]()
        self._header(msg, self.rospy.Time.now(), self.config.frames.map)
        rows, cols = grid.shape
        msg.info.resolution = grid.resolution_m
        msg.info.width, msg.info.height = cols, rows
        msg.info.origin.position.x, msg.info.origin.position.y = grid.x0, grid.y0
        msg.info.origin.orientation.w = 1.0
        msg.data = [100 if v else 0 for v in grid.occupied.ravel().tolist()]
        self._map.publish(msg)

    # --- the episode ----------------------------------------------------------------------

    def wait_for_bridge(self, timeout_s: float = 20.0) -> None:
        """Publish inputs until the bridge answers with a state (it needs them to start)."""
        ep = self.episode
        deadline = time.monotonic() + timeout_s
        p = self._first = ep.perceive()  # the world holds still until the bridge is there
        while self._bridge_row is None or self._bridge_row.get("fault"):
            if time.monotonic() > deadline:
                raise TimeoutError("the bridge did not answer within the time allowed")
            self._publish_inputs(p, ep.state)
            time.sleep(0.01)
        with self._lock:
            self._bridge_events.clear()

    def run(self, progress=None) -> EpisodeResult:
        """The episode in real time, the bridge deciding; the result as ``simulate``'s."""
        ep = self.episode
        s = self.loaded.scenario
        dt = self.loaded.sim_params.dt
        self._publish_map()
        self.wait_for_bridge()
        start = time.monotonic()
        while True:
            state = ep.state
            p = self._first if ep.tick == 0 else ep.perceive()
            self._publish_inputs(p, state)
            with self._lock:
                command = self._command
                row = dict(self._bridge_row or {})
                events, self._bridge_events = self._bridge_events, []
            row["t"] = state.t
            row["events"] = " | ".join(events)  # every event since the last tick
            if ep.advance(command, info=_BridgeRow(row, events)):
                break
            if progress is not None and ep.tick % 50 == 0:
                progress(ep.state.t, s.time_limit_s)
            # real time: the next tick when the wall clock gets there
            time.sleep(max(0.0, start + ep.tick * dt - time.monotonic()))
        result = ep.finish()
        result.metrics["live"] = True
        return result

    def write(self, result: EpisodeResult, out: Path) -> None:
        write_episode(result, self.loaded, out)
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(["wall_s", "t", "v", "omega"])
        writer.writerows(self.received)
        write_atomic(out / "cmd_vel.csv", buffer.getvalue().encode())

    def close(self) -> None:
        for sub in self._subs:
            sub.unregister()
        self.rospy.signal_shutdown("rig done")
