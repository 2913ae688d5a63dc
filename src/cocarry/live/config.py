"""The live bridge's configuration file (YAML, safe loading, strict keys)::

scenario: paper1              # map, goal and parameters: a built-in id or a scenario file
rate_hz: 100                  # the control loop's rate
ros: 2                        # 2: a ROS 2 node (rclpy, the ros2 extra); 1 (the default): ROS 1
ros2:                         # ROS 2 only
  domain_id: 0                # the DDS domain: this one, whatever $ROS_DOMAIN_ID says
  network: localhost          # localhost: DDS on 127.0.0.1 and shared memory only;
                              # lan: every interface (the robot's network, trusted only)
  use_sim_time: false         # true: the node's clock is /clock (a simulator, a bag)
  cmd_vel_stamped: false      # true: cmd_vel as geometry_msgs/TwistStamped
master_uri: http://127.0.0.1:11311   # ROS 1 master (default: $ROS_MASTER_URI or this)
host: 127.0.0.1               # ROS 1: the node's address: its servers listen on loopback only,
                              # whatever ROS_HOSTNAME / ROS_IP say; another address makes rospy
                              # listen on every interface (only say so on a trusted network)
topics:                       # every key optional; these are the defaults
  wrench: /wrist_ft           # geometry_msgs/WrenchStamped, in the sensor frame
  robot_pose: /robot_pose     # geometry_msgs/PoseStamped, map frame
  odom: /odom                 # nav_msgs/Odometry (the base's measured twist)
  human_pose: /human_pose     # geometry_msgs/PoseStamped, map frame
  handle_pose: /handle_pose   # geometry_msgs/PoseStamped: the bar's end in the hand (optional)
  arm_yaw: /arm_yaw           # std_msgs/Float64: the sensor frame's yaw to base_link (rad)
  joy: /joy                   # sensor_msgs/Joy: the handle's buttons
  goal: /goal_pose            # geometry_msgs/PoseStamped, map frame: a new task goal (RViz's
                              # "2D Goal Pose"), taken while the robot is at rest
  map: /map                   # nav_msgs/OccupancyGrid (used with use_map_topic)
  cmd_vel: /cmd_vel           # geometry_msgs/Twist, published
  formation: /cocarry/formation   # std_msgs/String: side_by_side | in_line, published
  state: /cocarry/state       # std_msgs/String (JSON: roles, intentions, i_im, fault)
  markers: /cocarry/markers   # visualization_msgs/MarkerArray: F_E, f_h, F_Des arrows
  diagnostics: /diagnostics   # diagnostic_msgs/DiagnosticArray at 1 Hz (ROS 2)
frames: {map: map, base: base_link}
use_map_topic: false          # true: obstacles from the first /map message
"""

from __future__ import annotations

import difflib
from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from cocarry import yamlfiles
from cocarry.errors import CocarryError


class LiveConfigError(CocarryError, ValueError):
    """The live configuration file is unreadable or malformed."""


class RosUnavailableError(CocarryError):
    """ROS (1 or 2) or its message packages cannot be imported, or cannot start or reach
    its peers (the ROS 1 master, the /clock, the map)."""


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)


class LiveTopics(_Strict):
    wrench: str = "/wrist_ft"
    robot_pose: str = "/robot_pose"
    odom: str = "/odom"
    human_pose: str = "/human_pose"
    handle_pose: str = "/handle_pose"
    arm_yaw: str = "/arm_yaw"
    joy: str = "/joy"
    goal: str = "/goal_pose"
    map: str = "/map"
    cmd_vel: str = "/cmd_vel"
    formation: str = "/cocarry/formation"
    state: str = "/cocarry/state"
    markers: str = "/cocarry/markers"
    diagnostics: str = "/diagnostics"


class Ros2Settings(_Strict):
    domain_id: int = Field(0, ge=0, le=232)
    network: Literal["localhost", "lan"] = "localhost"
    use_sim_time: bool = False
    cmd_vel_stamped: bool = False


class LiveFrames(_Strict):
    map: str = "map"
    base: str = "base_link"


class LiveConfig(_Strict):
    scenario: str = "paper1"
    rate_hz: float = Field(100.0, gt=0, le=1000)
    ros: Literal[1, 2] = 1
    ros2: Ros2Settings = Ros2Settings()
    master_uri: str | None = None
    host: str = Field("127.0.0.1", min_length=1, pattern=r"^[A-Za-z0-9.\-:]+$")
    topics: LiveTopics = LiveTopics()
    frames: LiveFrames = LiveFrames()
    use_map_topic: bool = False

    @field_validator("master_uri")
    @classmethod
    def _uri(cls, value: str | None) -> str | None:
        problem = None if value is None else master_uri_problem(value)
        if problem:
            raise ValueError(problem)
        return value


def master_uri_problem(uri: str) -> str | None:
    """What is wrong with a ROS 1 master URI (``http://HOST:PORT``), or None."""
    from urllib.parse import urlsplit

    example = "a URI like http://127.0.0.1:11311"
    try:
        parts = urlsplit(uri)
        port = parts.port
    except ValueError:
        return f"{uri!r} is not {example} (its port is not a number from 0 to 65535)"
    if parts.scheme not in ("http", "https") or not parts.hostname or port is None:
        return f"{uri!r} is not {example}"
    return None


def load_live_config(path: Path) -> LiveConfig:
    """Read and check a live configuration file; errors name the file and the key."""
    data = yamlfiles.load(Path(path), "live configuration", LiveConfigError)
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise LiveConfigError(f"{path}: the configuration must be a mapping")
    try:
        return LiveConfig.model_validate(data)
    except ValidationError as err:
        first = err.errors()[0]
        where = ".".join(str(p) for p in first["loc"])
        message = first["msg"].removeprefix("Value error, ")
        if message == "Keys should be strings":  # YAML's `1: 2`: a number as a key
            message = f"the key {first['loc'][-1]!r} is a number: keys are names (scenario, …)"
        if first["type"] == "extra_forbidden":
            message = "unknown key"
            known = _keys_at(first["loc"][:-1])
            if known:  # name the closest key at that level
                close = difflib.get_close_matches(str(first["loc"][-1]), known, n=1)
                message += (
                    f"; did you mean {close[0]!r}?" if close else f"; one of: {', '.join(known)}"
                )
        raise LiveConfigError(f"{path}: {where}: {message}") from None


def _keys_at(path: tuple) -> list[str]:
    """The keys the configuration knows under ``path`` (``()``: the top level)."""
    model: type[BaseModel] = LiveConfig
    for name in path:
        field = model.model_fields.get(str(name))
        annotation = field.annotation if field is not None else None
        if not (isinstance(annotation, type) and issubclass(annotation, BaseModel)):
            return []
        model = annotation
    return list(model.model_fields)


def scenario_source(config: LiveConfig, config_path: Path) -> str:
    """The scenario to load: a built-in id, or a file relative to the configuration's folder."""
    source = config.scenario
    if source.endswith((".yaml", ".yml")) and not Path(source).is_absolute():
        return str(config_path.parent / source)
    return source
