"""Topic names and frames of cocarry's ROS 2 bags, and the mapping file for other bags.

Topics (defaults), their types, frames and content:

| topic | type | frame | what |
|---|---|---|---|
| `/wrist_ft` | geometry_msgs/msg/WrenchStamped | `wrist_ft_link` | the wrist reading |
| `/odom` | nav_msgs/msg/Odometry | `map` → `base_link` | the base's pose and measured twist |
| `/robot_pose` | geometry_msgs/msg/PoseStamped | `map` | the base's pose (motion capture) |
| `/human_pose` | geometry_msgs/msg/PoseStamped | `map` | the person's pose (motion capture) |
| `/handle_pose` | geometry_msgs/msg/PoseStamped | `map` | the person's grasp point on the bar |
| `/tf` | tf2_msgs/msg/TFMessage | | `map`→`base_link`, `base_link`→`wrist_ft_link` |
| `/cmd_vel` | geometry_msgs/msg/Twist | `base_link` | the command the cycle sent |
| `/handle_buttons` | sensor_msgs/msg/Joy | `handle` | the handle's five buttons, 1 pressed |
| `/plan` | nav_msgs/msg/Path | `map` | the global route, on every new plan or route switch |
| `/map` | nav_msgs/msg/OccupancyGrid | `map` | the occupancy grid, once at the start |
| `/goal_pose` | geometry_msgs/msg/PoseStamped | `map` | the task's goal, once at the start |
| `/pia/forces` | visualization_msgs/msg/MarkerArray | `map` | arrows of F_E, f_h, F_Des |
| `/pia/state` | std_msgs/msg/String | | JSON: roles, i_im, active intentions, events of the tick |
| `/pia/scenario` | std_msgs/msg/String | | JSON: the resolved scenario, once |

The wrist reading is the force the bar exerts on the robot; the transform
`base_link`→`wrist_ft_link` carries the arm's yaw; `/pia/scenario` lets a replay rebuild the
map and parameters exactly.

Stamps are simulation time. A mapping file (YAML) renames topics for a bag recorded
elsewhere: ``{wrench: /my_robot/ft_sensor, robot_pose: /vicon/tiago/pose, ...}``, and may
name the sensor frame and the base frame used in ``/tf``.
"""

from __future__ import annotations

import dataclasses
import difflib
from dataclasses import dataclass
from pathlib import Path

from cocarry import yamlfiles
from cocarry.errors import InvalidInputError

MESSAGE_TYPES = {  # each topic's message type, by its name in Topics
    "wrench": "geometry_msgs/msg/WrenchStamped",
    "odom": "nav_msgs/msg/Odometry",
    "robot_pose": "geometry_msgs/msg/PoseStamped",
    "human_pose": "geometry_msgs/msg/PoseStamped",
    "handle_pose": "geometry_msgs/msg/PoseStamped",
    "tf": "tf2_msgs/msg/TFMessage",
    "cmd_vel": "geometry_msgs/msg/Twist",
    "buttons": "sensor_msgs/msg/Joy",
    "plan": "nav_msgs/msg/Path",
    "map": "nav_msgs/msg/OccupancyGrid",
    "goal": "geometry_msgs/msg/PoseStamped",
    "forces": "visualization_msgs/msg/MarkerArray",
    "state": "std_msgs/msg/String",
    "scenario": "std_msgs/msg/String",
}


@dataclass(frozen=True)
class Topics:
    wrench: str = "/wrist_ft"
    odom: str = "/odom"
    robot_pose: str = "/robot_pose"
    human_pose: str = "/human_pose"
    handle_pose: str = "/handle_pose"
    tf: str = "/tf"
    cmd_vel: str = "/cmd_vel"
    buttons: str = "/handle_buttons"
    plan: str = "/plan"
    map: str = "/map"
    goal: str = "/goal_pose"
    forces: str = "/pia/forces"
    state: str = "/pia/state"
    scenario: str = "/pia/scenario"
    map_frame: str = "map"
    base_frame: str = "base_link"
    sensor_frame: str = "wrist_ft_link"
    human_frame: str = "human"


def load_topics(path: Path) -> Topics:
    """A :class:`Topics` from a YAML mapping file; unknown keys are errors with a suggestion."""
    data = yamlfiles.load(Path(path), "topic mapping")
    if data is None:
        return Topics()
    if not isinstance(data, dict):
        raise InvalidInputError(f"{path}: the topic mapping must be a mapping of names to topics")
    names = [f.name for f in dataclasses.fields(Topics)]
    for key, value in data.items():
        if key not in names:
            close = difflib.get_close_matches(str(key), names, n=1)
            hint = (
                f"; did you mean {close[0]!r}?"
                if close
                else f"; expected one of: {', '.join(names)}"
            )
            raise InvalidInputError(f"{path}: {key}: unknown topic name{hint}")
        if not isinstance(value, str) or not value:
            raise InvalidInputError(f"{path}: {key}: must be a topic or frame name, got {value!r}")
    return Topics(**data)


def same_type(a: str, b: str) -> bool:
    """Whether two ROS message type names name one type (``pkg/msg/Name`` or ``pkg/Name``)."""
    return a.replace("/msg/", "/") == b.replace("/msg/", "/")
