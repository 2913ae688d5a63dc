"""The pair's build in each formation: frame C's origin, the steering point and the body
points, as the cycle's parts take them (robot frame, metres)."""

from __future__ import annotations

import math

from cocarry.model.pair import Body, Steering, body_points, env_forces
from cocarry.params import CycleParams
from cocarry.planning.obstacles import ObstacleMap
from cocarry.types import Formation, Mode


class PairBuild:
    """The robot, bar and person for one set of parameters; fixed once made."""

    def __init__(self, params: CycleParams) -> None:
        self.params = params
        g = params.geometry
        half = g.bar_length_m / 2
        self._c_offsets = {  # frame C's origin for each formation
            f: (
                g.grasp_x_m + half * math.cos(g.bar_yaw(f)),
                g.grasp_y_m + half * math.sin(g.bar_yaw(f)),
            )
            for f in Formation
        }
        # as floats: a parameter given as an int would make numba compile again, mid-run
        self._bodies = {
            f: Body(*(float(v) for v in (*self._c_offsets[f], g.grasp_x_m, g.grasp_y_m,
                    g.robot_radius_m, g.human_radius_m, g.bar_length_m, g.bar_mass_kg)))
            for f in Formation
        }  # fmt: skip
        self.grasp = (g.grasp_x_m, g.grasp_y_m)  # as given: the arithmetic is rotate_xy's

    def body(self, formation: Formation) -> Body:
        return self._bodies[formation]

    def c_offset(self, formation: Formation) -> tuple[float, float]:
        """Frame C's origin (the bar's midpoint) in the robot frame, for a formation."""
        return self._c_offsets[formation]

    def control_offset(self, formation: Formation) -> tuple[float, float]:
        """The point (robot frame) the goal pulls and the controller steers.

        Side by side it is frame C's origin, the bar's midpoint beside the robot; the
        controller turns the pair about it. In line the bar's midpoint trails behind the
        base, and steering a point behind the wheels is unstable (like reversing a
        trailer), so the gripper, just ahead of them, leads instead.
        """
        if formation is Formation.IN_LINE:
            g = self.params.geometry
            return g.grasp_x_m, g.grasp_y_m
        return self._c_offsets[formation]

    def c_origin(self, x: float, y: float, th: float, formation: Formation) -> tuple[float, float]:
        """Frame C's origin (map frame) for a robot pose: :meth:`points`' first, computed
        alone (rotate_xy of the offset, written out: the same bits)."""
        ox, oy = self._c_offsets[formation]
        ct, st = math.cos(th), math.sin(th)
        return x + (ct * ox - st * oy), y + (st * ox + ct * oy)

    def points(
        self, x: float, y: float, th: float, formation: Formation
    ) -> tuple[tuple[float, float], list[tuple[float, float, float]]]:
        """Frame C's origin and the pair's body points (x, y, radius) for a robot pose."""
        return body_points(x, y, th, self._bodies[formation])

    def env_forces(
        self,
        obstacles: ObstacleMap,
        pose: tuple[float, float, float],
        target: tuple[float, float],
        env,
    ) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """``(repulsion, goal force, F_E^norm)`` in frame C for the robot at ``pose`` in
        ``env``, pulling the steering point to ``target``
        (:func:`~cocarry.model.pair.env_forces`)."""
        x, y, th = pose
        c, points = self.points(x, y, th, env.formation)
        attract = env.attraction and self.params.mode is not Mode.SLAVE
        steering = Steering(self.control_offset(env.formation), attract)
        force = self.params.force.as_tuple
        return env_forces(obstacles, points, c, th, target, env.discs, steering, force)
