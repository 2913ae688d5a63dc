"""Foxglove output: a 3D scene of the episode and plot-friendly channels.

The same :class:`FoxgloveScene` feeds an MCAP file (``foxglove.open_mcap``) or a live
WebSocket server (``foxglove.start_server``, bound to 127.0.0.1 unless asked otherwise).

Channels: ``/scene`` (foxglove.SceneUpdate: walls and obstacles, robot, bar, person, the
arrows of F_E, f_h and F_Des, the route, virtual obstacles) and ``/pia/plot`` (JSON: time,
the forces' components, i_im, v, omega, roles) for Foxglove's plot panel.
"""

from __future__ import annotations

import json
import math
import time
from typing import Any

from cocarry.errors import InvalidInputError
from cocarry.model.intention import rotate_xy


def _foxglove():
    try:
        import foxglove
        from foxglove import channels, messages
    except ImportError:
        raise InvalidInputError(
            "Foxglove output needs the foxglove extra: pip install 'cocarry[foxglove]'"
        ) from None
    return foxglove, channels, messages


class FoxgloveScene:
    """Logs each tick to ``context`` (a ``foxglove.Context``); ``realtime`` paces the episode."""

    def __init__(self, context: Any, realtime: bool = False) -> None:
        _fg, channels, messages = _foxglove()
        self.m = messages
        self.context = context
        self.scene = channels.SceneUpdateChannel("/scene", context=context)
        self.plot = _fg.Channel("/pia/plot", message_encoding="json", context=context)
        # the robot's events (its announcements: formation switches, replans, safe stops)
        # for Foxglove's Log panel
        self.events = channels.LogChannel("/pia/events", context=context)
        self.realtime = realtime
        self._wall_clock: float | None = None
        self._static: list[Any] = []

    def _ts(self, t: float):
        ns = round(t * 1e9)
        return self.m.Timestamp(sec=ns // 1_000_000_000, nsec=ns % 1_000_000_000)

    def _pose(self, x: float, y: float, yaw: float = 0.0, z: float = 0.0):
        m = self.m
        return m.Pose(
            position=m.Vector3(x=x, y=y, z=z),
            orientation=m.Quaternion(x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)),
        )

    def _color(self, r: float, g: float, b: float, a: float = 1.0):
        return self.m.Color(r=r, g=g, b=b, a=a)

    def start(self, loaded: Any) -> None:
        m = self.m
        cubes = []
        for poly in loaded.obstacles.polygons:
            x0, y0, x1, y1 = poly.bounds
            cubes.append(
                m.CubePrimitive(
                    pose=self._pose((x0 + x1) / 2, (y0 + y1) / 2, z=0.4),
                    size=m.Vector3(x=x1 - x0, y=y1 - y0, z=0.8),
                    color=self._color(0.35, 0.35, 0.35),
                )
            )
        bx0, by0, bx1, by1 = loaded.obstacles.bounds
        outline = [
            m.Point3(x=x, y=y, z=0.0)
            for x, y in ((bx0, by0), (bx1, by0), (bx1, by1), (bx0, by1), (bx0, by0))
        ]
        walls = m.LinePrimitive(
            type=m.LinePrimitiveLineType.LineStrip,
            thickness=0.05,
            points=outline,
            color=self._color(0, 0, 0),
        )
        self._static = [m.SceneEntity(frame_id="map", id="map", cubes=cubes, lines=[walls])]
        self.geometry = loaded.cycle_params.geometry
        self.f_max = loaded.cycle_params.force.f_max_N

    def tick(self, p: Any, command: Any, info: Any, geometry: Any) -> None:
        m = self.m
        t = p.t
        ts = self._ts(t)
        g = geometry
        r = p.robot
        gx, gy = rotate_xy(g.grasp_x_m, g.grasp_y_m, r.theta)
        grasp = (r.x + gx, r.y + gy)
        handle = p.handle if p.handle is not None else (p.human.x, p.human.y)
        pair = m.SceneEntity(
            timestamp=ts,
            frame_id="map",
            id="pair",
            cylinders=[
                m.CylinderPrimitive(
                    pose=self._pose(r.x, r.y, r.theta, 0.5),
                    size=m.Vector3(x=2 * g.robot_radius_m, y=2 * g.robot_radius_m, z=1.0),
                    bottom_scale=1.0,
                    top_scale=1.0,
                    color=self._color(0.7, 0.7, 0.7),
                ),
                m.CylinderPrimitive(
                    pose=self._pose(p.human.x, p.human.y, 0.0, 0.85),
                    size=m.Vector3(x=2 * g.human_radius_m, y=2 * g.human_radius_m, z=1.7),
                    bottom_scale=1.0,
                    top_scale=1.0,
                    color=self._color(0.96, 0.78, 0.6),
                ),
            ],
            lines=[
                m.LinePrimitive(
                    type=m.LinePrimitiveLineType.LineStrip,
                    thickness=0.04,
                    points=[
                        m.Point3(x=grasp[0], y=grasp[1], z=0.9),
                        m.Point3(x=handle[0], y=handle[1], z=0.9),
                    ],
                    color=self._color(0.25, 0.25, 0.25),
                )
            ],
        )
        arrows = []
        c, s = math.cos(r.theta), math.sin(r.theta)
        for name, rgb in (
            ("f_env", (0.1, 0.45, 0.7)),
            ("f_h", (0.9, 0.1, 0.1)),
            ("f_des", (0.2, 0.63, 0.17)),
        ):
            fx, fy = getattr(info, name)
            wx, wy = c * fx - s * fy, s * fx + c * fy
            length = math.hypot(wx, wy) / self.f_max
            if length > 1e-3:
                arrows.append(
                    m.ArrowPrimitive(
                        pose=self._pose(
                            info.c_origin[0], info.c_origin[1], math.atan2(wy, wx), 1.0
                        ),
                        shaft_length=length * 0.8,
                        shaft_diameter=0.03,
                        head_length=length * 0.2 + 0.05,
                        head_diameter=0.08,
                        color=self._color(*rgb),
                    )
                )
        forces = m.SceneEntity(timestamp=ts, frame_id="map", id="forces", arrows=arrows)
        entities = [pair, forces, *self._static]
        if info.route is not None:
            entities.append(
                m.SceneEntity(
                    timestamp=ts,
                    frame_id="map",
                    id="route",
                    lines=[
                        m.LinePrimitive(
                            type=m.LinePrimitiveLineType.LineStrip,
                            thickness=0.03,
                            points=[
                                m.Point3(x=float(x), y=float(y), z=0.02)
                                for x, y in info.route.points
                            ],
                            color=self._color(0.12, 0.47, 0.71),
                        )
                    ],
                )
            )
        discs = [i.disc for i in info.intentions if i.disc is not None]
        entities.append(
            m.SceneEntity(
                timestamp=ts,
                frame_id="map",
                id="virtual_obstacles",
                cylinders=[
                    m.CylinderPrimitive(
                        pose=self._pose(x, y, 0.0, 0.3),
                        size=m.Vector3(x=2 * rad, y=2 * rad, z=0.6),
                        bottom_scale=1.0,
                        top_scale=1.0,
                        color=self._color(1.0, 0.5, 0.0, 0.5),
                    )
                    for x, y, rad in discs
                ],
            )
        )
        ns = round(t * 1e9)
        self.scene.log(m.SceneUpdate(entities=entities), log_time=ns)
        for e in info.events:
            level = m.LogLevel.Warning if e.kind == "safe_stop" else m.LogLevel.Info
            self.events.log(
                m.Log(timestamp=ts, level=level, message=e.text, name=str(e.kind)),
                log_time=ns,
            )
        self.plot.log(
            json.dumps(
                {
                    "t": t,
                    "f_env_x": info.f_env[0],
                    "f_env_y": info.f_env[1],
                    "f_h_x": info.f_h[0],
                    "f_h_y": info.f_h[1],
                    "f_des_x": info.f_des[0],
                    "f_des_y": info.f_des[1],
                    "i_im": info.i_im,
                    "v": command.v,
                    "omega": command.omega,
                    "role_human": info.roles.human.value,
                    "role_robot": info.roles.robot.value,
                }
            ).encode("utf-8"),
            log_time=ns,
        )
        if self.realtime:
            now = time.monotonic()
            if self._wall_clock is None:
                self._wall_clock = now - t
            delay = self._wall_clock + t - now
            if delay > 0:
                time.sleep(delay)


class Recorders:
    """Several recorders fed as one (a bag and a Foxglove scene, say)."""

    def __init__(self, *recorders: Any) -> None:
        self.recorders = [r for r in recorders if r is not None]

    def start(self, loaded: Any) -> None:
        for r in self.recorders:
            r.start(loaded)

    def tick(self, *args: Any) -> None:
        for r in self.recorders:
            r.tick(*args)
