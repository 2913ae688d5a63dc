"""The one strict loader from scenario YAML to a ready-to-run scenario.

Every error is a :class:`ScenarioError` whose one-line message names the file, the field
path and, where the YAML parser knows it, the line: ``paper3.yaml: obstacles[1].size
(line 14): Input should be greater than 0``. Unknown keys suggest the near miss. YAML is
read with safe loading only. Geometry that cannot work — a start inside an obstacle, a
goal outside the arena, no route at all — is refused here, before anything runs.
"""

from __future__ import annotations

import dataclasses
import difflib
import enum
import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import shapely
import yaml
from pydantic import ValidationError

from cocarry.humans.knowledge import Passage, Sign
from cocarry.params import CycleParams
from cocarry.planning.formations import arrival_formation
from cocarry.planning.grid import OccupancyGrid
from cocarry.planning.obstacles import ObstacleMap
from cocarry.scenarios.catalogue import BUILTIN, HELDOUT, builtin_text
from cocarry.scenarios.geometry import LARGE_M, check_geometry
from cocarry.scenarios.schema import Arena, Scenario
from cocarry.scenarios.strict import (
    ScenarioError,
    _check_keys,
    _lines,
    _Locator,
    _override,
    _pydantic_path,
)
from cocarry.sim.params import SensorParams, SimParams
from cocarry.types import Formation, Mode, Pose2D
from cocarry.yamlfiles import StrictLoader


@dataclass(frozen=True)
class LoadedScenario:
    """A validated scenario with everything derived from it, ready to run."""

    scenario: Scenario
    origin: str  # built-in id or file path
    text: str  # the YAML it came from
    cycle_params: CycleParams
    sim_params: SimParams
    obstacles: ObstacleMap
    grid: OccupancyGrid
    signs: tuple[Sign, ...]
    passages: tuple[Passage, ...]
    base_dir: Path = Path(".")

    @property
    def start(self) -> Pose2D:
        x, y, th = self.scenario.start.robot
        return Pose2D(x, y, th)

    @property
    def formation(self) -> Formation:
        return Formation(self.scenario.start.formation)

    @property
    def arrival(self) -> Formation:
        """The formation the pair arrives at the goal in: side by side where that fits
        there, else in line (a goal with less room than that is refused at load)."""
        arrival = arrival_formation(self.grid, self.scenario.goal, self.cycle_params.geometry)
        assert arrival is not None, "checked at load"
        return arrival

    def resolved(self) -> dict[str, Any]:
        """The scenario with every default filled in, plus the resolved parameters."""
        data = self.scenario.model_dump(mode="json")
        data["resolved_params"] = _jsonable(dataclasses.asdict(self.cycle_params))
        data["resolved_sim"] = _jsonable(dataclasses.asdict(self.sim_params))
        return data


def _jsonable(value: Any) -> Any:
    if isinstance(value, dict):
        return {str(k): _jsonable(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_jsonable(v) for v in value]
    if isinstance(value, enum.Enum):
        return value.value
    return value


# --- locating errors in the YAML ------------------------------------------------------------


def _cycle_params(s: Scenario, loc: _Locator) -> CycleParams:
    base = CycleParams(mode=Mode(s.robot_mode))
    fields = dataclasses.fields(base)
    groups = [f.name for f in fields if dataclasses.is_dataclass(getattr(base, f.name))]
    # the cycle's own numbers (stale_timeout_s, safety_force_N, ...); the mode is robot_mode
    numbers = [f.name for f in fields if f.name not in groups and f.name != "mode"]
    for key, value in s.params.items():
        if key in groups:
            if not isinstance(value, dict):
                raise loc.error(("params", key), f"a parameter group: a mapping, got {value!r}")
        elif key == "mode":
            raise loc.error(
                ("params", key), "the robot's mode is a scenario's robot_mode, not params.mode"
            )
        elif key not in numbers:
            known = groups + numbers
            close = difflib.get_close_matches(key, known, n=1, cutoff=0.6)
            hint = (
                f"; did you mean {close[0]!r}?"
                if close
                else f"; expected one of: {', '.join(known)}"
            )
            what = "parameter group" if isinstance(value, dict) else "parameter"
            raise loc.error(("params", key), f"unknown {what} {key!r}{hint}")
    return _override(base, dict(s.params), ("params",), loc)


def _sim_params(s: Scenario, loc: _Locator) -> SimParams:
    sensor = SensorParams(
        noise_N=s.sensor.noise_N,
        bias_N=tuple(s.sensor.bias_N),
        saturation_N=s.sensor.saturation_N,
        rate_hz=s.sensor.rate_hz,
    )
    return _override(SimParams(sensor=sensor), dict(s.sim), ("sim",), loc)


# --- entry points ------------------------------------------------------------------------


def load_scenario(source: str | Path) -> LoadedScenario:
    """Load a built-in scenario by id (``paper1`` … ``paper5``) or a scenario YAML file."""
    name = str(source)
    if name in BUILTIN or name in HELDOUT:
        return parse_scenario(builtin_text(name), name)
    path = Path(name)
    if not path.exists():
        hint = f" (built-in: {', '.join(BUILTIN)})" if path.suffix == "" else ""
        raise ScenarioError(f"{name}: no such scenario file{hint}")
    if not path.is_file():
        raise ScenarioError(f"{name}: not a file")
    size = path.stat().st_size
    if size > MAX_BYTES:
        raise ScenarioError(
            f"{name}: {size:,} bytes is too large for a scenario file (at most {MAX_BYTES:,})"
        )
    try:
        text = path.read_text("utf-8")
    except UnicodeDecodeError:
        raise ScenarioError(f"{name}: not a text file (cannot decode as UTF-8)") from None
    except OSError as err:
        raise ScenarioError(f"{name}: cannot read: {err.strerror}") from None
    return parse_scenario(text, name, base_dir=path.parent)


def _with_map(scenario: Scenario, base_dir: Path, loc: _Locator) -> tuple[Scenario, list[Any], str]:
    """The scenario's arena (when left out), extra obstacles from its map_server map, and
    what the map is as a refusal of the geometry says it (its size in metres: a slip in
    its resolution, 0.5 for 0.05, shows there), empty without a map."""
    from cocarry.io.rosmap import MapError, load_ros_map

    if scenario.map is None:
        if scenario.arena is None:
            raise loc.error(("arena",), "required unless a map gives it")
        return scenario, [], ""
    try:
        ros_map = load_ros_map(base_dir / scenario.map)
        polygons = ros_map.polygons(limit=MAX_MAP_POLYGONS)
    except MapError as err:
        raise loc.error(("map",), str(err)) from None
    if scenario.arena is None:
        x0, y0, x1, y1 = ros_map.bounds()
        arena = {"width": x1 - x0, "height": y1 - y0, "origin": (x0, y0)}
        scenario = scenario.model_copy(update={"arena": Arena(**arena)})
    else:  # what of a larger arena the map does not show is unknown: blocked, as a planner must
        a = scenario.arena
        box = shapely.box(a.origin[0], a.origin[1], a.origin[0] + a.width, a.origin[1] + a.height)
        outside = box.difference(ros_map.footprint())
        polygons += [g for g in getattr(outside, "geoms", [outside]) if g.area > 1e-9]
    (width, height), (rows, cols) = ros_map.size_m, ros_map.blocked.shape
    note = (
        f"the map {scenario.map} is {width:g} × {height:g} m ({cols} × {rows} cells of "
        f"{ros_map.resolution_m:g} m)"
    )
    return scenario, polygons, note


# What one episode may ask for, so that nothing grows without bound before it starts
# (docs/safety.md gives the reasons): simulated time, the control rate, the ticks they make,
# the arena's side, the planner's cells and the obstacles.
MAX_TIME_S = 3600.0
MAX_CONTROL_HZ = 1000.0
MIN_CONTROL_HZ = 1.0
MAX_BAR_MASS_KG = 1000.0
MAX_STEP_STIFFNESS = 0.5  # ω·h (with the damping's share) a physics step integrates stably
MAX_TICKS = 1_000_000
MAX_ARENA_M = 1000.0
MAX_CELLS = 16_000_000  # 4000 × 4000: planned in under a second, in under 1 GiB
MAX_OBSTACLES = 5000
MAX_MAP_POLYGONS = 200_000


def _check_stiffness(params: CycleParams, sim: SimParams, loc: _Locator) -> None:
    """Refuse springs the physics step cannot integrate: the wrist's on the bar's mass and
    the arm's on its inertia about the gripper must have ``ω·h·max(1, 2ζ)`` at most
    :data:`MAX_STEP_STIFFNESS` (``ω = √(k/m)``, ``h`` the physics step, ``ζ`` the damping
    ratio); beyond, the bar's motion grows without bound within a few steps."""
    if sim.bar_mass_kg > MAX_BAR_MASS_KG:
        raise loc.error(
            ("sim", "bar_mass_kg"),
            f"{sim.bar_mass_kg:g} kg is beyond the limit of {MAX_BAR_MASS_KG:g} kg",
        )
    g = params.geometry
    if g.bar_length_m < g.robot_radius_m + g.human_radius_m:
        raise loc.error(
            ("params", "geometry", "bar_length_m"),
            f"a bar of {g.bar_length_m:g} m is too short to carry: the person at its end would "
            f"stand inside the robot (at least robot_radius_m + human_radius_m = "
            f"{g.robot_radius_m + g.human_radius_m:g} m)",
        )
    h = sim.dt / sim.substeps
    inertia = sim.bar_mass_kg * g.bar_length_m**2 / 3
    springs = (
        ("grip_stiffness_N_per_m", sim.grip_stiffness_N_per_m, sim.bar_mass_kg,
         sim.grip_damping_ratio),
        ("arm_stiffness_Nm_per_rad", sim.arm_stiffness_Nm_per_rad, inertia,
         sim.arm_damping_ratio),
    )  # fmt: skip
    for name, k, m, zeta in springs:
        step = math.sqrt(k / m) * h * max(1.0, 2.0 * zeta) if m > 0 else math.inf
        if not step <= MAX_STEP_STIFFNESS:
            raise loc.error(
                ("sim", name),
                f"{k:g} with a bar of {sim.bar_mass_kg:g} kg and {g.bar_length_m:g} m is too "
                "stiff to simulate in "
                f"steps of {h * 1e3:g} ms (ω·h = {step:.3g}, at most {MAX_STEP_STIFFNESS}); "
                "lower it, or raise sim.substeps or the bar's mass",
            )


def _check_limits(
    s: Scenario, params: CycleParams, sim: SimParams, loc: _Locator, map_polygons: int
) -> None:
    """Refuse, naming the limit, what would grow without bound (see the limits above)."""
    if s.time_limit_s > MAX_TIME_S:
        raise loc.error(
            ("time_limit_s",), f"{s.time_limit_s:g} s is beyond the limit of {MAX_TIME_S:g} s"
        )
    if not MIN_CONTROL_HZ <= sim.control_hz <= MAX_CONTROL_HZ:
        raise loc.error(
            ("sim", "control_hz"),
            f"{sim.control_hz:g} Hz is outside the limits of {MIN_CONTROL_HZ:g} to "
            f"{MAX_CONTROL_HZ:g} Hz",
        )
    _check_stiffness(params, sim, loc)
    ticks = s.time_limit_s * sim.control_hz
    if ticks > MAX_TICKS:
        raise loc.error(
            ("time_limit_s",),
            f"{s.time_limit_s:g} s at {sim.control_hz:g} Hz is {ticks:,.0f} ticks, beyond the "
            f"limit of {MAX_TICKS:,}",
        )
    x0, y0, x1, y1 = s.bounds()
    size = f"this arena is {x1 - x0:g} × {y1 - y0:g} m"
    metres = f"{size}: are its numbers in metres? " if max(x1 - x0, y1 - y0) > LARGE_M else ""
    if max(x1 - x0, y1 - y0) > MAX_ARENA_M:
        raise loc.error(
            ("arena",),
            f"{metres or size + ': '}a side is at most {MAX_ARENA_M:g} m",
        )
    res = params.planner.resolution_m
    cells = ((x1 - x0) / res) * ((y1 - y0) / res)
    if cells > MAX_CELLS:
        power = min(math.log10(cells), 308)
        count = f"{cells:,.0f}" if cells < 1e15 else f"more than 10^{power:.0f}"
        raise loc.error(
            ("arena",),
            f"{metres}{count} planner cells of {res:g} m is too many (at most "
            f"{MAX_CELLS:,}); use a coarser planner.resolution_m or a smaller arena",
        )
    if len(s.obstacles) > MAX_OBSTACLES:
        raise loc.error(
            ("obstacles",), f"{len(s.obstacles)} obstacles is too many (at most {MAX_OBSTACLES})"
        )
    if map_polygons > MAX_MAP_POLYGONS:
        raise loc.error(
            ("map",),
            f"the map makes {map_polygons:,} obstacle rectangles (at most {MAX_MAP_POLYGONS:,})",
        )


MAX_BYTES = 2_000_000  # a scenario is a page of YAML; this is generous
MAX_DEPTH = 20


_ITEM_STARTS = (yaml.ScalarEvent, yaml.CollectionStartEvent)  # what begins a list's item


def _check_yaml_shape(text: str, origin: str) -> None:
    """Refuse what no scenario needs and what could blow up a loader: huge files, deep
    nesting, and anchors/aliases (which let a few lines expand to gigabytes)."""
    if len(text) > MAX_BYTES:
        raise ScenarioError(
            f"{origin}: {len(text):,} bytes is too large for a scenario file "
            f"(at most {MAX_BYTES:,})"
        )
    depth = 0
    last_key, key_line = None, 0  # the last scalar of the top mapping, and its line
    obstacles, counted = None, 0  # the obstacles' list (its line), and its items so far
    # libyaml's parser where there is one: a large file is refused in well under a second
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    try:
        for event in yaml.parse(text, Loader=loader):
            if isinstance(event, yaml.AliasEvent) or getattr(event, "anchor", None):
                line = event.start_mark.line + 1
                raise ScenarioError(
                    f"{origin}: line {line}: YAML anchors and aliases are not "
                    "allowed in scenario files"
                )
            if obstacles is not None and depth == 2 and isinstance(event, _ITEM_STARTS):
                counted += 1
                if counted > MAX_OBSTACLES:  # before the whole file is read
                    raise ScenarioError(
                        f"{origin}: obstacles (line {obstacles}): more than {MAX_OBSTACLES} "
                        f"obstacles is too many (at most {MAX_OBSTACLES})"
                    )
            if isinstance(event, yaml.CollectionStartEvent):
                if (
                    depth == 1
                    and last_key == "obstacles"
                    and isinstance(event, yaml.SequenceStartEvent)
                ):
                    obstacles = key_line
                depth += 1
                if depth > MAX_DEPTH:
                    line = event.start_mark.line + 1
                    raise ScenarioError(
                        f"{origin}: line {line}: nested more than {MAX_DEPTH} levels deep"
                    )
            elif isinstance(event, yaml.CollectionEndEvent):
                depth -= 1
                if depth == 1:
                    obstacles = None
            if depth == 1:
                last_key = event.value if isinstance(event, yaml.ScalarEvent) else None
                key_line = event.start_mark.line + 1
    except yaml.YAMLError:
        return  # parse_scenario reports it with its line


def parse_scenario(
    text: str, origin: str, base_dir: Path | None = None, trusted: bool = True
) -> LoadedScenario:
    """Validate scenario YAML ``text``; ``origin`` names it in error messages; a ``map`` is
    found relative to ``base_dir`` (default: the working folder). An untrusted text (one a
    recording carries) may not name files to read: its ``map`` is refused."""
    _check_yaml_shape(text, origin)
    try:
        node = yaml.compose(text, Loader=StrictLoader)
        raw = yaml.load(text, Loader=StrictLoader)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        where = f" (line {mark.line + 1})" if mark is not None else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        raise ScenarioError(f"{origin}: not valid YAML{where}: {problem}") from None
    except RecursionError:
        raise ScenarioError(f"{origin}: nested too deeply to be a scenario") from None
    loc = _Locator(origin, _lines(node))
    if raw is None:
        raise ScenarioError(f"{origin}: the file is empty")
    if not isinstance(raw, dict):
        raise ScenarioError(
            f"{origin}: the top level must be a mapping of keys, got {type(raw).__name__}"
        )
    _check_keys(Scenario, raw, (), loc)
    try:
        scenario = Scenario.model_validate(raw)
    except ValidationError as err:
        first = err.errors()[0]
        path = _pydantic_path(raw, tuple(first["loc"]))
        message = first["msg"]
        if "input" in first and first["type"] != "missing":
            message += f", got {first['input']!r}"
        raise loc.error(path, message) from None
    if not trusted and scenario.map is not None:
        raise loc.error(
            ("map",),
            f"{scenario.map!r}: a recording's scenario may not read local files; "
            "give the scenario with --scenario FILE",
        )
    scenario, map_polygons, map_note = _with_map(scenario, base_dir or Path.cwd(), loc)
    params = _cycle_params(scenario, loc)
    sim = _sim_params(scenario, loc)
    _check_limits(scenario, params, sim, loc, len(map_polygons))
    try:
        obstacles, grid = check_geometry(scenario, params, loc, map_polygons)
    except ScenarioError as err:
        if not map_note:
            raise
        raise ScenarioError(f"{err}; {map_note}") from None
    signs = tuple(
        Sign(tuple(s.position), s.sight_range, s.forbidden.polygon()) for s in scenario.signs
    )
    passages = tuple(Passage(p.region.polygon()) for p in scenario.passages)
    return LoadedScenario(
        scenario,
        origin,
        text,
        params,
        sim,
        obstacles,
        grid,
        signs,
        passages,
        base_dir or Path.cwd(),
    )


def with_overrides(loaded: LoadedScenario, overrides: Sequence[tuple[str, Any]]) -> LoadedScenario:
    """``loaded`` with parameters changed by dotted paths: ``awareness.w_h``, ``sim.substeps``,
    and the cycle's own numbers as ``cocarry params`` lists them: ``params.stale_timeout_s``.

    Each path and value is validated like the same key in a scenario file; a bad one is a
    :class:`ScenarioError` such as ``--set: awareness.w_hh: unknown parameter 'w_hh'; did
    you mean 'w_h'?``.
    """
    loc = _Locator("--set", {})
    data = loaded.scenario.model_dump(mode="json")
    groups = [
        f.name
        for f in dataclasses.fields(loaded.cycle_params)
        if dataclasses.is_dataclass(getattr(loaded.cycle_params, f.name))
    ]
    for path, value in overrides:
        parts = path.split(".")
        if len(parts) != 2 or not all(parts):
            raise ScenarioError(
                f"--set: {path}: a parameter path is GROUP.NAME, e.g. awareness.w_h"
            )
        group, name = parts
        if group == "sim":
            _override(loaded.sim_params, {name: value}, ("sim",), loc)
            data["sim"][name] = value
            continue
        if group == "params" and name == "mode":  # a scenario file's robot_mode
            modes = [m.value for m in Mode]
            if value not in modes:
                raise ScenarioError(f"--set: {path} must be one of {modes}, got {value!r}")
            data["robot_mode"] = value
            continue
        if group == "params" and name not in groups:  # the cycle's own: params.NAME
            _override(loaded.cycle_params, {name: value}, ("params",), loc)
            data["params"][name] = value
            continue
        if group not in groups:
            close = difflib.get_close_matches(group, [*groups, "sim", "params"], n=1, cutoff=0.6)
            hint = (
                f"; did you mean {close[0]!r}?"
                if close
                else f"; expected one of: {', '.join(groups)}, sim, params"
            )
            raise ScenarioError(f"--set: {path}: unknown parameter group {group!r}{hint}")
        _override(loaded.cycle_params, {group: {name: value}}, (), loc)
        data["params"].setdefault(group, {})[name] = value
    try:
        return parse_scenario(
            yaml.safe_dump(data, sort_keys=False),
            f"{loaded.origin} with --set",
            base_dir=loaded.base_dir,
        )
    except ScenarioError as err:  # its lines are of a text the user never saw: left out
        raise ScenarioError(re.sub(r" \(line \d+\)", "", str(err), count=1)) from None


def with_inference(loaded: LoadedScenario, enabled: bool = True) -> LoadedScenario:
    """``loaded`` with the inference of unpressed intentions on (``--infer``) or off."""
    params = loaded.cycle_params
    inference = dataclasses.replace(params.inference, enabled=enabled)
    return dataclasses.replace(
        loaded, cycle_params=dataclasses.replace(params, inference=inference)
    )
