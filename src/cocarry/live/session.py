"""What ``cocarry live`` puts together: configuration, scenario (or the /map), transport,
and the bridge's own record of what it sent."""

from __future__ import annotations

import csv
import io
import json
import tempfile
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from cocarry.files import write_atomic
from cocarry.live.config import LiveConfig, load_live_config, scenario_source
from cocarry.scenarios.loader import LoadedScenario, load_scenario, parse_scenario, with_inference


def scenario_with_grid(loaded: LoadedScenario, grid: Any) -> LoadedScenario:
    """``loaded`` with its obstacles from an OccupancyGrid message (unknown cells blocked),
    through the same map_server path as a scenario's ``map:`` (validated the same way)."""
    info = grid.info
    rows, cols = info.height, info.width
    data = np.asarray(grid.data, dtype=np.int16).reshape(rows, cols)
    image = np.full((rows, cols), 254, dtype=np.uint8)
    image[data >= 65] = 0
    image[data < 0] = 0
    folder = Path(tempfile.mkdtemp(prefix="cocarry-map-"))
    with (folder / "map.pgm").open("wb") as f:
        f.write(f"P5\n{cols} {rows}\n255\n".encode())
        f.write(image[::-1].tobytes())  # map_server: the first row is the top
    o = info.origin.position
    (folder / "map.yaml").write_text(
        yaml.safe_dump(
            {
                "image": "map.pgm",
                "resolution": float(info.resolution),
                "origin": [float(o.x), float(o.y), 0.0],
                "negate": 0,
                "occupied_thresh": 0.65,
                "free_thresh": 0.196,
                "mode": "trinary",
            }
        )
    )
    data_ = yaml.safe_load(loaded.text)
    data_["map"] = "map.yaml"
    data_.pop("obstacles", None)
    return parse_scenario(yaml.safe_dump(data_), f"{loaded.origin} with /map", base_dir=folder)


@dataclass
class LiveSession:
    config: LiveConfig
    loaded: LoadedScenario
    transport: Any
    rows: list[tuple[float, float, float, str, str]] = field(default_factory=list)

    def record(self, command, info) -> None:
        self.rows.append((info.t, command.v, command.omega, info.fault, command.reason))

    def write(self, out: Path, stats: dict[str, Any], counts: dict[str, int]) -> None:
        buffer = io.StringIO()
        writer = csv.writer(buffer, lineterminator="\n")
        writer.writerow(["t", "v", "omega", "fault", "reason"])
        writer.writerows(self.rows)
        write_atomic(out / "live_trace.csv", buffer.getvalue().encode())
        data = {
            "ros": self.config.ros,
            "stats": stats,
            "messages": counts,
            "scenario": self.loaded.origin,
        }
        write_atomic(out / "live.json", (json.dumps(data, indent=2) + "\n").encode())


def transport_for(config: LiveConfig) -> Any:
    """The bridge's transport for the configuration's ROS: a ROS 2 node, or a ROS 1 node
    talking to its master."""
    if config.ros == 2:
        from cocarry.live.ros2 import Ros2Transport

        return Ros2Transport(config)
    from cocarry.live.ros1 import Ros1Transport

    return Ros1Transport(config.topics, config.frames, config.master_uri, config.host)


def live_session(config_path: Path, infer: bool = False) -> LiveSession:
    """Read the configuration, load the scenario, start the node (ROS 2, or ROS 1 through
    its master)."""
    config = load_live_config(config_path)
    loaded = load_scenario(scenario_source(config, config_path))
    transport = transport_for(config)
    if config.use_map_topic:
        loaded = scenario_with_grid(loaded, transport.wait_map())
    if infer:
        loaded = with_inference(loaded)
    return LiveSession(config, loaded, transport)
