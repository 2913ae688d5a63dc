"""A minimal kinematic pair for testing the cycle without the physics simulator.

The robot follows each command exactly; the person's hand stays where the formation puts
it; the wrist sensor reads the person's force minus the bar's inertia (eq 8), in the
sensor frame. Forces come from a function of time and state, in the robot frame.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

from cocarry import Perception, PIACycle, Pose2D, Twist2D, Wrench2D
from cocarry.info import CycleInfo
from cocarry.model.intention import point_acceleration_xy, rotate_xy
from cocarry.types import Command, Formation

Force = Callable[[float, "KinematicPair"], tuple[float, float]]


def no_force(t: float, pair: KinematicPair) -> tuple[float, float]:
    return 0.0, 0.0


@dataclass
class KinematicPair:
    cycle: PIACycle
    x: float
    y: float
    theta: float = 0.0
    v: float = 0.0
    omega: float = 0.0
    t: float = 0.0
    dt: float = 0.01
    formation: Formation = Formation.SIDE_BY_SIDE
    buttons: tuple[bool, ...] = (False,) * 5
    infos: list[CycleInfo] = field(default_factory=list)
    commands: list[Command] = field(default_factory=list)
    poses: list[tuple[float, float, float]] = field(default_factory=list)

    def perception(self, force: tuple[float, float], accel: tuple[float, float]) -> Perception:
        g = self.cycle.params.geometry
        yaw = g.bar_yaw(self.formation)
        hx, hy = rotate_xy(
            g.grasp_x_m + g.bar_length_m * math.cos(yaw),
            g.grasp_y_m + g.bar_length_m * math.sin(yaw),
            self.theta,
        )
        ox, oy = (
            g.grasp_x_m + g.bar_length_m / 2 * math.cos(yaw),
            g.grasp_y_m + g.bar_length_m / 2 * math.sin(yaw),
        )
        ax, ay = point_acceleration_xy(self.v, self.omega, accel[0], accel[1], ox, oy)
        # the sensor feels f_human - m·a (eq 8), in its own frame
        fx, fy = force[0] - g.bar_mass_kg * ax, force[1] - g.bar_mass_kg * ay
        sx, sy = rotate_xy(fx, fy, -yaw)
        return Perception(
            t=self.t,
            robot=Pose2D(self.x, self.y, self.theta),
            human=Pose2D(self.x + hx, self.y + hy, self.theta),
            wrench=Wrench2D(sx, sy, 0.0),
            robot_twist=Twist2D(self.v, self.omega),
            sensor_yaw=yaw,
            buttons=self.buttons,
            wrench_stamp=self.t,
            pose_stamp=self.t,
            handle=(self.x + hx, self.y + hy),
        )

    def run(self, seconds: float, force: Force = no_force, until_goal: bool = False) -> CycleInfo:
        accel = (0.0, 0.0)
        info = None
        for _ in range(round(seconds / self.dt)):
            cmd, info = self.cycle.step(self.perception(force(self.t, self), accel))
            accel = ((cmd.v - self.v) / self.dt, (cmd.omega - self.omega) / self.dt)
            self.v, self.omega = cmd.v, cmd.omega
            self.formation = cmd.formation
            self.x += self.v * self.dt * math.cos(self.theta)
            self.y += self.v * self.dt * math.sin(self.theta)
            self.theta += self.omega * self.dt
            self.t = round(self.t + self.dt, 9)
            self.infos.append(info)
            self.commands.append(cmd)
            self.poses.append((self.x, self.y, self.theta))
            if until_goal and info.goal_reached and cmd.v == 0.0 and cmd.omega == 0.0:
                break
        assert info is not None
        return info

    def press(self, button: int) -> CycleInfo:
        """Hold button ``button`` (1-based) down for one tick, then release it."""
        self.buttons = tuple(i == button - 1 for i in range(5))
        info = self.run(self.dt)
        self.buttons = (False,) * 5
        return info
