"""The physical world: a differential-drive robot, a bar and a person on a plane (pymunk).

Top-down, no gravity. The robot base is a kinematic body following the commanded twist
through its wheel controller's first-order lag. The bar is a dynamic rod. The gripper
holds the bar's near end through a stiff spring-damper (the wrist's compliance: the wrist
sensor reads the force in it, as a vector in the sensor frame) and the arm turns the bar
towards the commanded grasp yaw through a rotational spring-damper. The person is a
kinematic body that walks as their model decides; their arm is a spring-damper from their
hand to the bar's far end whose force saturates at their personal maximum. Walls and
obstacles are static shapes; contacts of bar, robot and person with them are counted.

The sensor frame rotates with the gripper: its x axis runs along the bar, from the
gripper towards the person, so its yaw in the base frame is the bar's yaw relative to the
robot (+π/2 side by side, π in line).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field

import numpy as np
import pymunk
import shapely

from cocarry import jit
from cocarry.params import PairGeometry
from cocarry.planning.grid import OccupancyGrid
from cocarry.planning.obstacles import ObstacleMap
from cocarry.sim import distance, freeflight
from cocarry.sim.freeflight import flight
from cocarry.sim.params import SimParams
from cocarry.types import Command, Formation, Pose2D, Twist2D, Wrench2D, record

_WALL, _ROBOT, _BAR, _HUMAN = 1, 2, 3, 4
_PAIR_GROUP = 1
# Free flight only when every body is this far from any wall or obstacle (m) and nothing
# moves more than _FREE_FLIGHT_TRAVEL_M within the tick at the speeds it starts with:
# contacts stay pymunk's. What the tick's accelerations add to the travel is a few
# millimetres (the person's strength, even a 300 N over-force fault, on the bar's 2.5 kg:
# half of 120 m/s² over 10 ms squared is 6 mm; the robot's base lags its command), so
# the 2 cm left is slack. Below 0.15 m the clearance is the exact one (GEOS), not the
# grid's, which is good to a cell.
_FREE_FLIGHT_MARGIN_M = 0.05
_FREE_FLIGHT_TRAVEL_M = 0.03


def move_geometries(geometries: np.ndarray, coords: np.ndarray) -> np.ndarray:
    """``shapely.set_coordinates(geometries, coords)`` for an object array of geometries
    and a C-contiguous float64 array of all their coordinates, in place: shapely's own
    function, less the checks and copies of its Python wrapper (a few microseconds a
    call), where its C function is there to call."""
    if _SET_COORDINATES is None:  # pragma: no cover - a shapely without the C function
        return shapely.set_coordinates(geometries, coords)
    _SET_COORDINATES(geometries, coords)
    return geometries


_SET_COORDINATES = getattr(getattr(shapely, "lib", None), "set_coordinates", None)


def round_ns(t: float) -> float:
    """``round(t, 9)``, quicker: the nearest integer ``n`` to ``t·10⁹`` and then ``n / 10⁹``,
    which is the double nearest to ``n`` nanoseconds (one correctly rounded division of
    exact numbers), as ``round`` gives it. That ``n`` is ``round``'s own unless ``t·10⁹``
    lies near a half (then ``round`` itself decides, as it does for huge or non-finite
    times). Python's ``round`` with digits goes through decimal digits: a microsecond a
    tick."""
    y = t * 1e9
    if abs(y) < 4e15:  # within 2**52: n and n / 10**9 are exact and correctly rounded
        n = round(y)
        if abs(y - n) < 0.25:  # far from a half: the product's rounding cannot matter
            return n / 1e9 if n else 0.0 * t  # (a zero keeps t's sign, as round's does)
    return round(t, 9)


@functools.lru_cache(maxsize=256)
def _triangles(wkb: bytes) -> tuple[tuple[tuple[float, float], ...], ...]:
    """The corners of a polygon's constrained Delaunay triangles (the polygon as WKB): the
    same for the same polygon, so each episode's world takes them from the first's."""
    poly = shapely.from_wkb(wkb)
    return tuple(
        tuple(tri.exterior.coords)[:-1]
        for tri in shapely.constrained_delaunay_triangles(poly).geoms
    )


def _wrap(angle: float) -> float:
    return (angle + math.pi) % (2 * math.pi) - math.pi


def standing_slot(hand: tuple[float, float], bar_yaw: float, heading: float) -> tuple[float, float]:
    """Where a person holding the bar's end at ``hand`` stands: 0.1 m past it, 0.15 m back."""
    return (
        hand[0] + 0.1 * math.cos(bar_yaw) - 0.15 * math.cos(heading),
        hand[1] + 0.1 * math.sin(bar_yaw) - 0.15 * math.sin(heading),
    )


@dataclass(frozen=True)
class ArmParams:
    """A person's arm: stiffness (N/m), damping (N·s/m), and the force it can give (N)."""

    stiffness_N_per_m: float = 400.0
    damping_N_s_per_m: float = 40.0
    max_force_N: float = 60.0
    reach_m: float = 0.8


@record
class HumanAction:
    """What the person does this tick: walk, hold their hand, press buttons.

    ``walk_velocity`` is the body's velocity (m/s, map frame); ``hand_offset`` is where
    they hold their hand relative to their body at the start of the tick (m, map frame),
    and ``hand_velocity`` how it moves during the tick. The arm, a spring-damper, pulls the
    bar's end towards the hand; the hand stays within the arm's reach of the body.
    """

    walk_velocity: tuple[float, float] = (0.0, 0.0)
    hand_offset: tuple[float, float] = (0.0, 0.0)
    buttons: tuple[bool, ...] = (False,) * 5
    hand_velocity: tuple[float, float] | None = None  # None: the hand moves with the body
    grip: bool = True  # False: the person has let go of the bar
    force: tuple[float, float] | None = None  # a force applied as is (a fault), not by the arm


@record
class Contact:
    """A contact that began: when, which body (``bar``, ``robot``, ``human``), where."""

    t: float
    body: str
    x: float
    y: float


@record
class WorldState:
    """The true state of the world after a tick (map frame, SI)."""

    t: float
    robot: Pose2D
    robot_twist: Twist2D
    human: Pose2D
    human_velocity: tuple[float, float]
    bar_angle: float
    grasp: tuple[float, float]  # the bar's near end, in the gripper
    handle: tuple[float, float]  # the bar's far end, in the person's hand
    handle_velocity: tuple[float, float]
    human_force: tuple[float, float]  # the person's arm force on the bar
    wrench: Wrench2D  # true force the bar exerts on the robot, sensor frame
    arm_yaw: float  # bar yaw relative to the robot heading (the arm's joint reading)
    clearance_m: float  # smallest clearance of robot, bar and person this tick
    contacts: int


@dataclass
class _Touching:
    shapes: set[pymunk.Shape] = field(default_factory=set)


class World:
    """The physical world of one episode."""

    def __init__(
        self,
        obstacles: ObstacleMap,
        grid: OccupancyGrid,
        geometry: PairGeometry,
        params: SimParams,
        start: Pose2D,
        formation: Formation,
        arm: ArmParams,
        free_flight: bool = True,
    ) -> None:
        """``free_flight=False`` steps pymunk on every tick (the reference the free flight
        is tested against; results are the same bit for bit)."""
        self.params = params
        self.free_flight = free_flight
        self.geometry = geometry
        self.grid = grid
        self.arm = arm
        self.t = 0.0
        self.contacts: list[Contact] = []
        self._walls = obstacles.arena.exterior
        self._union = obstacles.union if obstacles.polygons else None
        # what the exact clearance measures from: walls and obstacles, one per row
        self._targets = np.array(
            [self._walls] if self._union is None else [self._walls, self._union], dtype=object
        )[:, None]
        self._space = space = pymunk.Space()
        space.gravity = (0.0, 0.0)
        self._add_static(obstacles)

        g = geometry
        self._robot = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self._robot.position = (start.x, start.y)
        self._robot.angle = start.theta
        robot_shape = pymunk.Circle(self._robot, g.robot_radius_m)
        robot_shape.collision_type = _ROBOT
        robot_shape.filter = pymunk.ShapeFilter(group=_PAIR_GROUP)
        self._robot_shape = robot_shape

        self._arm_yaw_cmd = g.bar_yaw(formation)
        yaw = start.theta + self._arm_yaw_cmd
        length = g.bar_length_m
        gx, gy = self._grasp_point()
        bar_moment = pymunk.moment_for_segment(
            params.bar_mass_kg, (-length / 2, 0), (length / 2, 0), params.bar_radius_m
        )
        self._bar = pymunk.Body(params.bar_mass_kg, bar_moment)
        self._bar.position = (gx + length / 2 * math.cos(yaw), gy + length / 2 * math.sin(yaw))
        self._bar.angle = yaw
        bar_shape = pymunk.Segment(
            self._bar, (-length / 2, 0), (length / 2, 0), params.bar_radius_m
        )
        bar_shape.collision_type = _BAR
        bar_shape.filter = pymunk.ShapeFilter(group=_PAIR_GROUP)
        bar_shape.friction = 0.3

        hx, hy = self._bar.local_to_world((length / 2, 0))
        bx, by = standing_slot((hx, hy), yaw, start.theta)
        self._human = pymunk.Body(body_type=pymunk.Body.KINEMATIC)
        self._human.position = (bx, by)
        human_shape = pymunk.Circle(self._human, g.human_radius_m)
        human_shape.collision_type = _HUMAN
        human_shape.filter = pymunk.ShapeFilter(group=_PAIR_GROUP)
        self._human_shape = human_shape
        space.add(self._robot, robot_shape, self._bar, bar_shape, self._human, human_shape)

        self._v = 0.0
        self._omega = 0.0
        self._v_cmd = 0.0
        self._omega_cmd = 0.0
        self._grip_force = (0.0, 0.0)
        self._arm_torque = 0.0
        self._human_force = (0.0, 0.0)
        self._touching = {name: _Touching() for name in ("robot", "human", "bar")}
        space.on_collision(_BAR, _WALL, begin=self._bar_begin, separate=self._bar_separate)
        self._radii = np.array([g.robot_radius_m, g.human_radius_m, params.bar_radius_m])
        self._radii_tuple = tuple(self._radii.tolist())
        self._bodies = np.empty(3, dtype=object)  # robot, person and bar, for GEOS
        self._bodies[:2] = shapely.points([(0.0, 0.0), (0.0, 0.0)])
        self._bodies[2] = shapely.linestrings([(0.0, 0.0), (1.0, 0.0)])
        self._body_coords = np.zeros((4, 2))
        self._edges = distance.map_edges(obstacles)  # the same, for the loops
        h = params.dt / params.substeps
        inertia_end = params.bar_mass_kg * g.bar_length_m**2 / 3  # about the gripper
        self._flight = freeflight.Constants(
            h=h,
            substeps=params.substeps,
            lag=min(1.0, h / params.wheel_lag_s),
            step_yaw=params.arm_turn_rate_radps * h,
            grasp_x=g.grasp_x_m,
            grasp_y=g.grasp_y_m,
            half=g.bar_length_m / 2,
            k_grip=params.grip_stiffness_N_per_m,
            c_grip=2
            * params.grip_damping_ratio
            * math.sqrt(params.grip_stiffness_N_per_m * params.bar_mass_kg),
            k_arm=params.arm_stiffness_Nm_per_rad,
            c_arm=2
            * params.arm_damping_ratio
            * math.sqrt(params.arm_stiffness_Nm_per_rad * inertia_end),
            m_inv=1.0 / self._bar.mass,
            i_inv=1.0 / self._bar.moment,
            reach=arm.reach_m,
            k_hand=arm.stiffness_N_per_m,
            c_hand=arm.damping_N_s_per_m,
            max_force=arm.max_force_N,
        )
        self._flight_array = self._flight.array()
        # the grid's origin and cell, and the radii of robot, person and bar
        self._clearance_constants = (
            grid.x0, grid.y0, grid.resolution_m,
            g.robot_radius_m, g.human_radius_m, params.bar_radius_m,
        )  # fmt: skip
        # free flight's state (freeflight's layout) while pymunk is stale, and its tick:
        # compiled (loaded or compiled now, not in the first free tick) or plain
        self._free: list[float] | np.ndarray | None = None
        self._pymunk_stale = False
        compiled = _compiled()
        self._free_tick = free_tick if compiled is None else compiled.free_tick
        self._body_clearance = body_clearance if compiled is None else compiled.body_clearance
        self._loops = None  # the exact clearance's compiled loops (plain ones are slow)
        if compiled is not None:
            example = (self._edges, *(0.0,) * 8, *self._radii.tolist())
            compiled.exact_clearance(*example)
            self._loops = jit.fixed(compiled.exact_clearance, example)
        if compiled is not None and free_flight:  # numba compiles on the first call: now
            example = (
                np.zeros(19), self._flight_array, (0.0,) * 11, params.substeps, True, False,
                grid.clearance_m, self._clearance_constants, 0.0,
            )  # fmt: skip
            self._free_tick(*example)
            self._free_tick = jit.fixed(compiled.free_tick, example)
        self._state = self._make_state()
        self._bar_yaws = {f: float(geometry.bar_yaw(f)) for f in Formation}

    # --- construction ---------------------------------------------------------------------

    def _add_static(self, obstacles: ObstacleMap) -> None:
        space = self._space
        xmin, ymin, xmax, ymax = obstacles.bounds
        r = 0.05  # walls are 10 cm thick, centred just outside the arena
        corners = [
            (xmin - r, ymin - r),
            (xmax + r, ymin - r),
            (xmax + r, ymax + r),
            (xmin - r, ymax + r),
        ]
        shapes: list[pymunk.Shape] = []
        for a, b in zip(corners, corners[1:] + corners[:1], strict=True):
            shapes.append(pymunk.Segment(space.static_body, a, b, r))
        for poly in obstacles.polygons:
            for pts in _triangles(poly.wkb):
                shapes.append(pymunk.Poly(space.static_body, pts))
        for shape in shapes:
            shape.collision_type = _WALL
            shape.friction = 0.5
        space.add(*shapes)

    def _grasp_point(self) -> tuple[float, float]:
        g = self.geometry
        x, y = self._robot.position
        c, s = math.cos(self._robot.angle), math.sin(self._robot.angle)
        return x + c * g.grasp_x_m - s * g.grasp_y_m, y + s * g.grasp_x_m + c * g.grasp_y_m

    # --- contacts -----------------------------------------------------------------------

    def _bar_begin(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        wall = arbiter.shapes[1]
        touching = self._touching["bar"].shapes
        if wall not in touching:
            touching.add(wall)
            point = (
                arbiter.contact_point_set.points[0].point_a
                if arbiter.contact_point_set.points
                else self._bar.position
            )
            self.contacts.append(Contact(self.t, "bar", float(point[0]), float(point[1])))

    def _bar_separate(self, arbiter: pymunk.Arbiter, space: pymunk.Space, data: object) -> None:
        self._touching["bar"].shapes.discard(arbiter.shapes[1])

    def _query_contacts(self, name: str, shape: pymunk.Shape) -> None:
        now = {
            info.shape
            for info in self._space.shape_query(shape)
            if info.shape is not None and info.shape.collision_type == _WALL
        }
        touching = self._touching[name].shapes
        x, y = shape.body.position
        self.contacts.extend(Contact(self.t, name, float(x), float(y)) for _ in now - touching)
        self._touching[name].shapes = now

    # --- stepping -------------------------------------------------------------------------

    def step(self, command: Command, action: HumanAction) -> WorldState:
        """Advance one control period under the robot's command and the person's action.

        Away from walls and obstacles (nothing can touch within the tick) the bodies move
        in free flight (:mod:`cocarry.sim.freeflight`, the same arithmetic as pymunk's
        integrator, bit for bit); near them pymunk steps, with its contacts.
        """
        if self.free_flight and self._far_from_everything(action):
            return self._step_free(command, action)
        if self._pymunk_stale:
            assert self._free is not None
            freeflight.write(self._free, self._robot, self._bar, self._human)
            self._pymunk_stale = False
        return self._step_pymunk(command, action)

    def _far_from_everything(self, action: HumanAction) -> bool:
        state = self._state
        if state.clearance_m <= _FREE_FLIGHT_MARGIN_M:
            return False
        handle, twist = state.handle_velocity, state.robot_twist
        walk, hand = action.walk_velocity, action.hand_velocity or (0.0, 0.0)
        fastest = max(
            math.hypot(handle[0], handle[1]),
            abs(twist.v) + abs(twist.omega) * self.geometry.bar_length_m,
            math.hypot(walk[0], walk[1]),
            math.hypot(hand[0], hand[1]),
        )
        return fastest * self.params.dt < _FREE_FLIGHT_TRAVEL_M

    def _step_free(self, command: Command, action: HumanAction) -> WorldState:
        k = self._flight
        tick = self._free_tick
        if not self._pymunk_stale:
            st = freeflight.read(
                self._robot, self._bar, self._human, (self._v, self._omega, self._arm_yaw_cmd)
            )
            self._free = st if tick is free_tick else np.array(st)
            self._pymunk_stale = True
            # nothing touches in free flight (that is its condition)
            for touching in self._touching.values():
                touching.shapes.clear()
        self._v_cmd, self._omega_cmd = command.v, command.omega
        walk = action.walk_velocity
        hand_v = action.hand_velocity if action.hand_velocity is not None else walk
        fx, fy = action.force if action.force is not None else (0.0, 0.0)
        st = self._free
        inputs = (  # numbers: the compiled tick takes them as eleven floats
            command.v,
            command.omega,
            self._bar_yaws[command.formation],
            st[9] + action.hand_offset[0],  # the hand, from the body at the tick's start
            st[10] + action.hand_offset[1],
            hand_v[0],
            hand_v[1],
            walk[0],
            walk[1],
            fx,
            fy,
        )
        (
            self._v, self._omega, self._arm_yaw_cmd,
            gfx, gfy, self._arm_torque, hfx, hfy,
            rx, ry, th, bx, by, heading, bar_angle,
            nx, ny, hx, hy, evx, evy, wfx, wfy, wtz, arm_yaw, clearance, t,
        ) = tick(
            st,
            self._flight_array,
            inputs,
            k.substeps,
            action.grip,
            action.force is not None,
            self.grid.clearance_m,
            self._clearance_constants,
            self.t,
        )  # fmt: skip
        self._grip_force, self._human_force = (gfx, gfy), (hfx, hfy)
        self.t = round_ns(float(t))  # (float: the plain tick adds the array's numbers)
        if clearance < 0.15:  # the grid is good to a cell; measure exactly when it matters
            clearance = self._exact_clearance((rx, ry), (bx, by), (nx, ny), (hx, hy))
        self._state = WorldState(  # positional, in its fields' order
            self.t,  # t
            Pose2D(rx, ry, th),  # robot
            Twist2D(self._v, self._omega),  # robot_twist
            Pose2D(bx, by, heading),  # human
            (walk[0], walk[1]),  # human_velocity
            bar_angle,  # bar_angle
            (nx, ny),  # grasp
            (hx, hy),  # handle
            (evx, evy),  # handle_velocity
            self._human_force,  # human_force
            Wrench2D(wfx, wfy, wtz),  # wrench
            arm_yaw,  # arm_yaw
            clearance,  # clearance_m
            len(self.contacts),  # contacts
        )
        return self._state

    def _step_pymunk(self, command: Command, action: HumanAction) -> WorldState:
        k = self._flight  # the constants the free flight uses too
        h, lag, step_yaw, half = k.h, k.lag, k.step_yaw, k.half
        k_grip, c_grip, k_arm, c_arm = k.k_grip, k.c_grip, k.k_arm, k.c_arm
        self._v_cmd, self._omega_cmd = command.v, command.omega
        target_yaw = self.geometry.bar_yaw(command.formation)
        self._human.velocity = action.walk_velocity
        bx0, by0 = self._human.position
        hand_x, hand_y = bx0 + action.hand_offset[0], by0 + action.hand_offset[1]
        hand_v = action.hand_velocity if action.hand_velocity is not None else action.walk_velocity
        for _ in range(k.substeps):
            self._v += (self._v_cmd - self._v) * lag
            self._omega += (self._omega_cmd - self._omega) * lag
            th = self._robot.angle
            self._robot.velocity = (self._v * math.cos(th), self._v * math.sin(th))
            self._robot.angular_velocity = self._omega
            self._arm_yaw_cmd += max(
                -step_yaw, min(step_yaw, _wrap(target_yaw - self._arm_yaw_cmd))
            )

            bar = self._bar
            # the wrist: a stiff spring-damper from the gripper to the bar's near end
            gx, gy = self._grasp_point()
            gv = self._robot.velocity_at_world_point((gx, gy))
            rx, ry = bar.local_to_world((-half, 0.0))
            rv = bar.velocity_at_world_point((rx, ry))
            fgx = k_grip * (gx - rx) + c_grip * (gv[0] - rv[0])
            fgy = k_grip * (gy - ry) + c_grip * (gv[1] - rv[1])
            bar.apply_force_at_world_point((fgx, fgy), (rx, ry))
            # the arm's impedance about the commanded grasp yaw
            yaw_rel = _wrap(bar.angle - th)
            torque = k_arm * _wrap(self._arm_yaw_cmd - yaw_rel) + c_arm * (
                self._omega - bar.angular_velocity
            )
            bar.torque += torque
            # the person's arm on the far end, saturated at their strength
            ex, ey = bar.local_to_world((half, 0.0))
            ev = bar.velocity_at_world_point((ex, ey))
            bx, by = self._human.position
            # the hand, within the arm's reach of the body
            ax, ay = hand_x - bx, hand_y - by
            reach = math.hypot(ax, ay)
            if reach > self.arm.reach_m:
                ax, ay = ax * self.arm.reach_m / reach, ay * self.arm.reach_m / reach
            k_h, c_h = self.arm.stiffness_N_per_m, self.arm.damping_N_s_per_m
            fhx = k_h * (bx + ax - ex) + c_h * (hand_v[0] - ev[0])
            fhy = k_h * (by + ay - ey) + c_h * (hand_v[1] - ev[1])
            hand_x += hand_v[0] * h
            hand_y += hand_v[1] * h
            norm = math.hypot(fhx, fhy)
            if norm > self.arm.max_force_N:
                fhx, fhy = fhx * self.arm.max_force_N / norm, fhy * self.arm.max_force_N / norm
            if not action.grip:
                fhx = fhy = 0.0
            elif action.force is not None:
                fhx, fhy = action.force
            bar.apply_force_at_world_point((fhx, fhy), (ex, ey))
            self._space.step(h)
            self._grip_force = (fgx, fgy)
            self._arm_torque = torque
            self._human_force = (fhx, fhy)
            self.t += h
        self.t = round_ns(self.t)
        self._query_contacts("robot", self._robot_shape)
        self._query_contacts("human", self._human_shape)
        self._state = self._make_state()
        return self._state

    def state(self) -> WorldState:
        return self._state

    def _exact_clearance(
        self,
        robot: tuple[float, float],
        human: tuple[float, float],
        near: tuple[float, float],
        far: tuple[float, float],
    ) -> float:
        """Smallest distance (m) from robot, person and bar to any obstacle or wall:
        GEOS's (``shapely.distance``), or the same doubles from compiled loops over the
        edges (:mod:`cocarry.sim.distance`) where they are sure to match."""
        if self._loops is not None:
            r = self._radii_tuple
            d = self._loops(self._edges, *robot, *human, *near, *far, r[0], r[1], r[2])
            if d == d:  # else NaN: a body at an obstacle's edge, where GEOS decides
                return d
        # the bodies' geometries are the world's own, moved to this tick's coordinates
        # (in place: making new ones costs twice as much); the same geometries as new ones
        coords = self._body_coords
        coords[:] = (robot, human, near, far)
        bodies = move_geometries(self._bodies, coords)
        # one GEOS call for every target and body; each distance less the body's radius
        return min((shapely.distance(self._targets, bodies) - self._radii).ravel().tolist())

    def _make_state(self) -> WorldState:
        """The state from pymunk's bodies (free flight's :func:`free_tick` has its own)."""
        g = self.geometry
        half = g.bar_length_m / 2
        assert not self._pymunk_stale
        rx, ry = self._robot.position
        th = self._robot.angle
        bar = self._bar
        bar_angle = bar.angle
        hx, hy = bar.local_to_world((half, 0.0))
        nx, ny = bar.local_to_world((-half, 0.0))
        ev = bar.velocity_at_world_point((hx, hy))
        bx, by = self._human.position
        hv = self._human.velocity
        heading = math.atan2(hv[1], hv[0]) if math.hypot(*hv) > 0.05 else th
        # the bar pushes the robot with minus the force the wrist applies to it
        fx, fy = -self._grip_force[0], -self._grip_force[1]
        c, s = math.cos(bar_angle), math.sin(bar_angle)
        wrench = Wrench2D(c * fx + s * fy, -s * fx + c * fy, -self._arm_torque)
        x0, y0, res, robot_r, human_r, bar_r = self._clearance_constants
        clearance = self._body_clearance(
            self.grid.clearance_m, x0, y0, res, rx, ry, bx, by, nx, ny, hx, hy,
            robot_r, human_r, bar_r,
        )  # fmt: skip
        if clearance < 0.15:  # the grid is good to a cell; measure exactly when it matters
            clearance = self._exact_clearance((rx, ry), (bx, by), (nx, ny), (hx, hy))
        return WorldState(
            t=self.t,
            robot=Pose2D(rx, ry, th),
            robot_twist=Twist2D(self._v, self._omega),
            human=Pose2D(bx, by, heading),
            human_velocity=(hv[0], hv[1]),
            bar_angle=bar_angle,
            grasp=(nx, ny),
            handle=(hx, hy),
            handle_velocity=(ev[0], ev[1]),
            human_force=self._human_force,
            wrench=wrench,
            arm_yaw=_wrap(bar_angle - th),
            clearance_m=clearance,
            contacts=len(self.contacts),
        )


def body_clearance(clearance, x0, y0, res, rx, ry, bx, by, nx, ny, hx, hy, robot_r, human_r, bar_r):
    """The grid's clearance (m) of the robot at ``(rx, ry)``, the person at ``(bx, by)``
    and five points along the bar from its near end ``(nx, ny)`` to its far end ``(hx,
    hy)``, less each one's radius: the smallest. A point's cell is clipped to the grid, as
    :meth:`OccupancyGrid.cell_of` does. Plain numbers, compiled with the extra ``fast``."""
    rows, cols = clearance.shape
    best = math.inf
    for k in range(7):
        if k == 0:
            x, y, r = rx, ry, robot_r
        elif k == 1:
            x, y, r = bx, by, human_r
        elif k == 2:
            x, y, r = nx, ny, bar_r
        else:
            f = (k - 2) / 4
            x, y, r = nx + f * (hx - nx), ny + f * (hy - ny), bar_r
        col = min(max(math.floor((x - x0) / res), 0), cols - 1)
        row = min(max(math.floor((y - y0) / res), 0), rows - 1)
        d = float(clearance[row, col]) - r
        if d < best:
            best = d
    return best


def free_tick(st, kc, u, n, grip, has_force, clearance, cc, t):
    """``n`` substeps of free flight on ``st`` in place (:func:`~cocarry.sim.freeflight.flight`,
    its layouts), then the world's state from it, and the clock ``t`` moved on by each
    substep in turn.

    Returns the world's ``(v, ω, arm yaw command)``, what the last substep applied (grip
    force x, y, arm torque, person's force x, y), and the state: robot x, y, θ; person x,
    y, heading; bar angle; its near end x, y and far end x, y; the far end's velocity x,
    y; the wrench on the robot in the sensor frame (fx, fy, τ); the arm's yaw; the grid's
    clearance (:func:`body_clearance`, ``cc`` its constants). The arithmetic of
    :meth:`World._make_state`, in its order, on free flight's bodies. Plain numbers,
    compiled with the extra ``fast``.
    """
    flight(st, kc, u, n, grip, has_force)
    half = kc[5]
    rx, ry, th, px, py, bar_angle, pvx, pvy, pw = (
        st[0], st[1], st[2], st[3], st[4], st[5], st[6], st[7], st[8],
    )  # fmt: skip
    bx, by = st[9], st[10]
    c, s = math.cos(bar_angle), math.sin(bar_angle)
    hx, hy = c * half + -s * 0.0 + px, s * half + c * 0.0 + py
    nx, ny = c * -half + -s * 0.0 + px, s * -half + c * 0.0 + py
    evx, evy = pvx + -(hy - py) * pw, pvy + (hx - px) * pw
    wx, wy = u[7], u[8]  # the person walks at their walking velocity
    heading = math.atan2(wy, wx) if math.hypot(wx, wy) > 0.05 else th
    # the bar pushes the robot with minus the force the wrist applies to it
    fx, fy = -st[14], -st[15]
    wfx, wfy, wtz = c * fx + s * fy, -s * fx + c * fy, -st[16]
    arm_yaw = (bar_angle - th + math.pi) % (2 * math.pi) - math.pi
    near = body_clearance(
        clearance, cc[0], cc[1], cc[2], rx, ry, bx, by, nx, ny, hx, hy, cc[3], cc[4], cc[5]
    )
    h = kc[0]
    for _ in range(n):
        t += h
    return (
        st[11], st[12], st[13], st[14], st[15], st[16], st[17], st[18],
        rx, ry, th, bx, by, heading, bar_angle,
        nx, ny, hx, hy, evx, evy, wfx, wfy, wtz, arm_yaw, near, t,
    )  # fmt: skip


_twins: list = []


def _compiled():
    """The compiled :func:`free_tick`, :func:`body_clearance` and
    :func:`~cocarry.sim.distance.exact_clearance`, or None (no numba, or compiled code
    off)."""
    if not jit.ENABLED:
        return None
    if not _twins:
        _twins.append(jit.compile_family([free_tick, body_clearance, distance.exact_clearance]))
    return _twins[0]
