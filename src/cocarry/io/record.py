"""Recording an episode as a ROS 2 bag (rosbags; MCAP for ``*.mcap``, else sqlite3).

Topics, types and frames are those of :mod:`cocarry.io.topics`; stamps are simulation
time. A bag is built under a temporary name and renamed when the episode ends; an interrupted
episode leaves what was recorded as ``NAME.partial.mcap`` (or ``NAME.partial``), which
``cocarry replay`` reads up to its last complete record. A path that holds anything
cocarry did not write is refused before the episode starts (:mod:`cocarry.files`).
"""

from __future__ import annotations

import json
import math
import shutil
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from cocarry.errors import InvalidInputError
from cocarry.events import EventKind, any_of
from cocarry.files import (
    TEMPORARY,
    OutputRefused,
    claim_file,
    claim_new_folder,
    commit,
    commit_folder,
)
from cocarry.info import CycleInfo
from cocarry.io.topics import MESSAGE_TYPES, Topics
from cocarry.types import Command, Perception


def _rosbags():
    try:
        from rosbags.rosbag2 import StoragePlugin, Writer
        from rosbags.typesys import Stores, get_typestore
    except ImportError:
        raise InvalidInputError(
            "--record needs the ros extra: pip install 'cocarry[ros]'"
        ) from None
    return Writer, StoragePlugin, get_typestore(Stores.ROS2_HUMBLE)


def typestore():
    return _rosbags()[2]


def stamp_ns(t: float) -> int:
    return round(t * 1e9)


class Messages:
    """Builders of the standard messages cocarry writes."""

    def __init__(self, store: Any) -> None:
        self.store = store
        self.T = store.types

    def time(self, t: float):
        ns = stamp_ns(t)
        return self.T["builtin_interfaces/msg/Time"](
            sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000
        )

    def header(self, t: float, frame: str):
        return self.T["std_msgs/msg/Header"](stamp=self.time(t), frame_id=frame)

    def pose(self, x: float, y: float, yaw: float):
        T = self.T
        return T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=float(x), y=float(y), z=0.0),
            orientation=T["geometry_msgs/msg/Quaternion"](
                x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)
            ),
        )

    def pose_stamped(self, t: float, frame: str, x: float, y: float, yaw: float):
        return self.T["geometry_msgs/msg/PoseStamped"](
            header=self.header(t, frame), pose=self.pose(x, y, yaw)
        )

    def vector(self, x: float, y: float, z: float = 0.0):
        return self.T["geometry_msgs/msg/Vector3"](x=float(x), y=float(y), z=float(z))

    def twist(self, v: float, omega: float):
        return self.T["geometry_msgs/msg/Twist"](
            linear=self.vector(v, 0.0), angular=self.vector(0, 0, omega)
        )

    def transform(self, t: float, parent: str, child: str, x: float, y: float, yaw: float):
        T = self.T
        return T["geometry_msgs/msg/TransformStamped"](
            header=self.header(t, parent),
            child_frame_id=child,
            transform=T["geometry_msgs/msg/Transform"](
                translation=self.vector(x, y),
                rotation=T["geometry_msgs/msg/Quaternion"](
                    x=0.0, y=0.0, z=math.sin(yaw / 2), w=math.cos(yaw / 2)
                ),
            ),
        )

    def string(self, text: str):
        return self.T["std_msgs/msg/String"](data=text)

    def arrow(self, t: float, frame: str, i: int, start, vector, rgb, scale: float):
        T = self.T
        p0 = T["geometry_msgs/msg/Point"](x=float(start[0]), y=float(start[1]), z=0.5)
        p1 = T["geometry_msgs/msg/Point"](
            x=float(start[0] + scale * vector[0]), y=float(start[1] + scale * vector[1]), z=0.5
        )
        return T["visualization_msgs/msg/Marker"](
            header=self.header(t, frame),
            ns="pia_forces",
            id=i,
            type=0,
            action=0,
            pose=self.pose(0.0, 0.0, 0.0),
            scale=self.vector(0.03, 0.06, 0.08),
            color=T["std_msgs/msg/ColorRGBA"](r=rgb[0], g=rgb[1], b=rgb[2], a=1.0),
            lifetime=T["builtin_interfaces/msg/Duration"](sec=0, nanosec=200_000_000),
            frame_locked=False,
            points=[p0, p1],
            colors=[],
            texture_resource="",
            texture=T["sensor_msgs/msg/CompressedImage"](
                header=self.header(t, frame), format="", data=np.zeros(0, dtype=np.uint8)
            ),
            uv_coordinates=[],
            text="",
            mesh_resource="",
            mesh_file=T["visualization_msgs/msg/MeshFile"](
                filename="", data=np.zeros(0, dtype=np.uint8)
            ),
            mesh_use_embedded_materials=False,
        )


class BagRecorder:
    """Writes one episode's bag; use as a context manager around the episode."""

    def __init__(self, path: Path, topics: Topics | None = None) -> None:
        self.path = Path(path)
        self.topics = topics or Topics()
        Writer, Storage, store = _rosbags()
        self.msg = Messages(store)
        self._store = store
        self._single = self.path.suffix == ".mcap"
        # before the work: never over what cocarry did not write
        claim_file(self.path) if self._single else claim_new_folder(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        # a folder of our own to build in; rosbags wants the bag's folder not to exist yet
        self._tmp = Path(
            tempfile.mkdtemp(dir=self.path.parent, prefix=f".{self.path.name}.", suffix=TEMPORARY)
        )
        plugin = Storage.MCAP if self._single else Storage.SQLITE3
        self._folder = self._tmp / "bag"
        self._writer = Writer(self._folder, version=9, storage_plugin=plugin)
        self._conns: dict[str, Any] = {}
        self._route_id: int | None = None
        self.ticks = 0

    def __enter__(self) -> BagRecorder:
        self._writer.open()
        for name, msgtype in MESSAGE_TYPES.items():
            self._conns[name] = self._writer.add_connection(
                getattr(self.topics, name), msgtype, typestore=self._store
            )
        return self

    def _write(self, name: str, t: float, msg: Any) -> None:
        data = self._store.serialize_cdr(msg, MESSAGE_TYPES[name])
        self._writer.write(self._conns[name], stamp_ns(t), data)

    def start(self, loaded: Any) -> None:
        """The static topics: the map, the goal, the resolved scenario."""
        T = self.msg.T
        grid = loaded.grid
        rows, cols = grid.shape
        info = T["nav_msgs/msg/MapMetaData"](
            map_load_time=self.msg.time(0.0),
            resolution=float(grid.resolution_m),
            width=cols,
            height=rows,
            origin=self.msg.pose(grid.x0, grid.y0, 0.0),
        )
        data = np.where(grid.occupied, 100, 0).astype(np.int8).ravel()
        self._write(
            "map",
            0.0,
            T["nav_msgs/msg/OccupancyGrid"](
                header=self.msg.header(0.0, self.topics.map_frame), info=info, data=data
            ),
        )
        gx, gy = loaded.scenario.goal
        self._write("goal", 0.0, self.msg.pose_stamped(0.0, self.topics.map_frame, gx, gy, 0.0))
        self._write(
            "scenario",
            0.0,
            self.msg.string(
                json.dumps(
                    {"origin": loaded.origin, "text": loaded.text, "resolved": loaded.resolved()}
                )
            ),
        )

    def tick(self, p: Perception, command: Command, info: CycleInfo, geometry: Any) -> None:
        """Everything of one control tick."""
        m = self.msg
        T = m.T
        top = self.topics
        t = p.t
        w = p.wrench
        stamp = p.wrench_stamp if p.wrench_stamp is not None else t
        self._write(
            "wrench",
            t,
            T["geometry_msgs/msg/WrenchStamped"](
                header=m.header(stamp, top.sensor_frame),
                wrench=T["geometry_msgs/msg/Wrench"](
                    force=m.vector(w.fx, w.fy), torque=m.vector(0, 0, w.tz)
                ),
            ),
        )
        r = p.robot
        cov = np.zeros(36, dtype=np.float64)
        self._write(
            "odom",
            t,
            T["nav_msgs/msg/Odometry"](
                header=m.header(t, top.map_frame),
                child_frame_id=top.base_frame,
                pose=T["geometry_msgs/msg/PoseWithCovariance"](
                    pose=m.pose(r.x, r.y, r.theta), covariance=cov
                ),
                twist=T["geometry_msgs/msg/TwistWithCovariance"](
                    twist=m.twist(p.robot_twist.v, p.robot_twist.omega), covariance=cov
                ),
            ),
        )
        self._write("robot_pose", t, m.pose_stamped(t, top.map_frame, r.x, r.y, r.theta))
        h = p.human
        self._write("human_pose", t, m.pose_stamped(t, top.map_frame, h.x, h.y, h.theta))
        handle = p.handle if p.handle is not None else (h.x, h.y)
        self._write("handle_pose", t, m.pose_stamped(t, top.map_frame, handle[0], handle[1], 0.0))
        self._write(
            "tf",
            t,
            T["tf2_msgs/msg/TFMessage"](
                transforms=[
                    m.transform(t, top.map_frame, top.base_frame, r.x, r.y, r.theta),
                    m.transform(
                        t,
                        top.base_frame,
                        top.sensor_frame,
                        geometry.grasp_x_m,
                        geometry.grasp_y_m,
                        p.sensor_yaw,
                    ),
                    m.transform(t, top.map_frame, top.human_frame, h.x, h.y, h.theta),
                ]
            ),
        )
        self._write("cmd_vel", t, m.twist(command.v, command.omega))
        self._write(
            "buttons",
            t,
            T["sensor_msgs/msg/Joy"](
                header=m.header(t, "handle"),
                axes=np.zeros(0, dtype=np.float32),
                buttons=np.array([1 if b else 0 for b in p.buttons], dtype=np.int32),
            ),
        )
        if (
            info.route is not None
            and id(info.route) != self._route_id
            and (
                self._route_id is None
                or any_of(info.events, EventKind.REPLANNED, EventKind.ROUTE_SWITCHED)
            )
        ):
            self._write(
                "plan",
                t,
                T["nav_msgs/msg/Path"](
                    header=m.header(t, top.map_frame),
                    poses=[
                        m.pose_stamped(t, top.map_frame, x, y, 0.0) for x, y in info.route.points
                    ],
                ),
            )
        if info.route is not None:
            self._route_id = id(info.route)
        th = r.theta
        c, s = math.cos(th), math.sin(th)
        arrows = []
        for i, (name, rgb) in enumerate(
            (("f_env", (0.1, 0.45, 0.7)), ("f_h", (0.9, 0.1, 0.1)), ("f_des", (0.2, 0.63, 0.17)))
        ):
            fx, fy = getattr(info, name)
            arrows.append(
                m.arrow(
                    t,
                    top.map_frame,
                    i,
                    info.c_origin,
                    (c * fx - s * fy, s * fx + c * fy),
                    rgb,
                    1.0 / 60.0,
                )
            )
        self._write("forces", t, T["visualization_msgs/msg/MarkerArray"](markers=arrows))
        self._write(
            "state",
            t,
            m.string(
                json.dumps(
                    {
                        "t": t,
                        "role_human": info.roles.human.value,
                        "role_robot": info.roles.robot.value,
                        "i_im": info.i_im,
                        "intentions": [i.kind.value for i in info.intentions],
                        "events": [e.text for e in info.events],
                        "fault": info.fault,
                    }
                )
            ),
        )
        self.ticks += 1

    def __exit__(self, exc_type, exc, tb) -> None:
        self._writer.close()
        target = self.path
        if exc_type is not None:
            # an interrupted episode keeps what was recorded, under a name that says so
            target = target.with_name(f"{target.stem}.partial{target.suffix}")
        try:
            if self._single:
                # a ROS 2 bag is a folder; for *.mcap put the single file where asked
                commit(sorted(self._folder.glob("*.mcap"))[0], target)
            else:
                commit_folder(self._folder, target)
        except OutputRefused:
            if exc_type is None:
                raise
            return  # keep the partial bag where it was built rather than replace anything
        shutil.rmtree(self._tmp, ignore_errors=True)
