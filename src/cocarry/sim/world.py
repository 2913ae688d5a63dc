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
from cocarry.sim.arm import ArmParams, arm_torque, hand_force, wrap, wrist_force
from cocarry.sim.freeflight import (
    ClearanceFrame,
    FlightInputs,
    FlightState,
    FlightView,
    body_clearance,
    compiled_twins,
    flight_constants,
    free_tick,
)
from cocarry.sim.params import SimParams
from cocarry.sim.state import (
    Contact,
    HumanAction,
    WorldState,
    move_geometries,
    round_ns,
    standing_slot,
)
from cocarry.types import Command, Formation, Pose2D, Twist2D, Wrench2D

__all__ = [  # what the world takes and gives, from cocarry.sim.state
    "ArmParams", "Contact", "HumanAction", "World", "WorldState", "move_geometries",
    "round_ns", "standing_slot",
]  # fmt: skip

XY = tuple[float, float]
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


@functools.lru_cache(maxsize=256)
def _triangles(wkb: bytes) -> tuple[tuple[tuple[float, float], ...], ...]:
    """The corners of a polygon's constrained Delaunay triangles (the polygon as WKB): the
    same for the same polygon, so each episode's world takes them from the first's."""
    poly = shapely.from_wkb(wkb)
    return tuple(
        tuple(tri.exterior.coords)[:-1]
        for tri in shapely.constrained_delaunay_triangles(poly).geoms
    )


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
        self._radii_tuple = distance.Radii(*self._radii.tolist())
        self._bodies = np.empty(3, dtype=object)  # robot, person and bar, for GEOS
        self._bodies[:2] = shapely.points([(0.0, 0.0), (0.0, 0.0)])
        self._bodies[2] = shapely.linestrings([(0.0, 0.0), (1.0, 0.0)])
        self._body_coords = np.zeros((4, 2))
        self._edges = distance.map_edges(obstacles)  # the same, for the loops
        self._flight = flight_constants(params, g, arm, self._bar.mass, self._bar.moment)
        # the grid's origin and cell, and the radii of robot, person and bar
        self._clearance_constants = ClearanceFrame(
            *(float(v) for v in (grid.x0, grid.y0, grid.resolution_m, g.robot_radius_m,
              g.human_radius_m, params.bar_radius_m))
        )  # fmt: skip
        # free flight's state (freeflight's layout) while pymunk is stale, and its tick:
        # compiled (loaded or compiled now, not in the first free tick) or plain
        self._free: FlightState | None = None
        self._pymunk_stale = False
        compiled = compiled_twins()
        self._free_tick = free_tick if compiled is None else compiled.free_tick_row
        # the constants as the tick takes them: compiled, a one-row record (cheaper to cross)
        self._flight_arg = self._flight if compiled is None else jit.one_row(self._flight)
        self._body_clearance = body_clearance if compiled is None else compiled.body_clearance
        self._loops = None  # the exact clearance's compiled loops (plain ones are slow)
        if compiled is not None:
            z = (0.0, 0.0)
            example = (self._edges, z, z, z, z, self._radii_tuple)
            compiled.exact_clearance(*example)
            self._loops = jit.fixed(compiled.exact_clearance, example)
        if compiled is not None and free_flight:  # numba compiles on the first call: now
            z = (0.0, 0.0)
            inputs = FlightInputs(0.0, 0.0, 0.0, z, z, z, z)
            example = (
                FlightState(*(0.0,) * 19), self._flight_arg, inputs, params.substeps, True,
                False, grid.clearance_m, self._clearance_constants, 0.0,
            )  # fmt: skip
            self._free_tick(*example)
            self._free_tick = jit.fixed(compiled.free_tick_row, example)
        self._state = self._make_state()
        self._bar_yaws = {f: float(geometry.bar_yaw(f)) for f in Formation}
        fast = _FREE_FLIGHT_TRAVEL_M / params.dt  # m/s: the fastest a body may move in free flight
        self._free_speed = (fast, fast * fast)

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
        if self._pymunk_stale:  # back from free flight: its bodies, drive and forces
            st = self._free
            assert st is not None
            freeflight.write(st, self._robot, self._bar, self._human)
            self._v, self._omega, self._arm_yaw_cmd = st.v, st.omega, st.arm_cmd
            self._grip_force, self._arm_torque = (st.grip_fx, st.grip_fy), st.arm_torque
            self._pymunk_stale = False
        return self._step_pymunk(command, action)

    def _far_from_everything(self, action: HumanAction) -> bool:
        state = self._state
        if state.clearance_m <= _FREE_FLIGHT_MARGIN_M:
            return False
        # nothing may move further than _FREE_FLIGHT_TRAVEL_M within the tick: each speed
        # against that limit, squared where it is a vector's (no square root: the test
        # only chooses between two steppings that give the same bits where both may run)
        fast, fast2 = self._free_speed
        (hx, hy), twist = state.handle_velocity, state.robot_twist
        wx, wy = action.walk_velocity
        ax, ay = action.hand_velocity or (0.0, 0.0)
        return (
            abs(twist.v) + abs(twist.omega) * self.geometry.bar_length_m < fast
            and hx * hx + hy * hy < fast2
            and wx * wx + wy * wy < fast2
            and ax * ax + ay * ay < fast2
        )

    def _step_free(self, command: Command, action: HumanAction) -> WorldState:
        tick = self._free_tick
        if not self._pymunk_stale:
            drive = (self._v, self._omega, self._arm_yaw_cmd)
            self._free = freeflight.read(self._robot, self._bar, self._human, drive)
            self._pymunk_stale = True
            # nothing touches in free flight (that is its condition)
            for touching in self._touching.values():
                touching.shapes.clear()
        self._v_cmd, self._omega_cmd = command.v, command.omega
        walk = action.walk_velocity
        hand_v = action.hand_velocity if action.hand_velocity is not None else walk
        fx, fy = action.force if action.force is not None else (0.0, 0.0)
        st = self._free
        assert st is not None
        hand = (st.person_x + action.hand_offset[0], st.person_y + action.hand_offset[1])
        yaw = self._bar_yaws[command.formation]
        # (tuple.__new__: the named tuple without its Python-level __new__, per tick)
        inputs = _new(FlightInputs, (command.v, command.omega, yaw, hand, hand_v, walk, (fx, fy)))
        state, view = tick(
            st, self._flight_arg, inputs, self.params.substeps, action.grip,
            action.force is not None, self.grid.clearance_m, self._clearance_constants, self.t,
        )  # fmt: skip
        self._free = st = _new(FlightState, state)  # named again (see cocarry.jit.as_tuple)
        view = _new(FlightView, view)
        wrench = view.wrench
        # (the drive and the wrist's force stay in st until pymunk takes over again)
        self._human_force = (st.person_fx, st.person_fy)
        self.t = round_ns(view.t)
        body = (st.person_x, st.person_y)
        clearance = view.clearance
        if clearance < 0.15:  # the grid is good to a cell; measure exactly when it matters
            robot = (st.robot_x, st.robot_y)
            clearance = self._exact_clearance(robot, body, view.near, view.far)
        self._state = WorldState(  # positional, in its fields' order
            self.t,  # t
            Pose2D(st.robot_x, st.robot_y, st.robot_angle),  # robot
            Twist2D(st.v, st.omega),  # robot_twist
            Pose2D(body[0], body[1], view.heading),  # human
            (walk[0], walk[1]),  # human_velocity
            st.bar_angle,  # bar_angle
            view.near,  # grasp
            view.far,  # handle
            view.far_velocity,  # handle_velocity
            self._human_force,  # human_force
            Wrench2D(wrench[0], wrench[1], wrench[2]),  # wrench
            view.arm_yaw,  # arm_yaw
            clearance,  # clearance_m
            len(self.contacts),  # contacts
        )
        return self._state

    def _step_pymunk(self, command: Command, action: HumanAction) -> WorldState:
        k = self._flight  # the constants the free flight uses too
        h, lag, step_yaw, half, arm = k.h, k.lag, k.step_yaw, k.half, k.arm
        self._v_cmd, self._omega_cmd = command.v, command.omega
        target_yaw = self.geometry.bar_yaw(command.formation)
        self._human.velocity = action.walk_velocity
        bx0, by0 = self._human.position
        hand_x, hand_y = bx0 + action.hand_offset[0], by0 + action.hand_offset[1]
        hand_v = action.hand_velocity if action.hand_velocity is not None else action.walk_velocity
        for _ in range(self.params.substeps):
            self._v += (self._v_cmd - self._v) * lag
            self._omega += (self._omega_cmd - self._omega) * lag
            th = self._robot.angle
            self._robot.velocity = (self._v * math.cos(th), self._v * math.sin(th))
            self._robot.angular_velocity = self._omega
            self._arm_yaw_cmd += max(-step_yaw, min(step_yaw, wrap(target_yaw - self._arm_yaw_cmd)))

            bar = self._bar
            # the wrist: a stiff spring-damper from the gripper to the bar's near end
            gx, gy = self._grasp_point()
            gv = self._robot.velocity_at_world_point((gx, gy))
            near = bar.local_to_world((-half, 0.0))
            near_v = bar.velocity_at_world_point(near)
            fgx, fgy = wrist_force(arm, (gx, gy), gv, near, near_v)
            bar.apply_force_at_world_point((fgx, fgy), near)
            # the arm's impedance about the commanded grasp yaw
            torque = arm_torque(
                arm, self._arm_yaw_cmd, bar.angle, th, self._omega, bar.angular_velocity
            )
            bar.torque += torque
            # the person's arm on the far end, from the hand within its reach of the body
            far = bar.local_to_world((half, 0.0))
            far_v = bar.velocity_at_world_point(far)
            body = self._human.position
            fhx, fhy = hand_force(arm, (hand_x, hand_y), body, far, far_v, hand_v)
            hand_x += hand_v[0] * h
            hand_y += hand_v[1] * h
            if not action.grip:
                fhx = fhy = 0.0
            elif action.force is not None:
                fhx, fhy = action.force
            bar.apply_force_at_world_point((fhx, fhy), far)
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
            d = self._loops(self._edges, robot, human, near, far, self._radii_tuple)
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
        clearance = self._body_clearance(
            self.grid.clearance_m, self._clearance_constants, (rx, ry), (bx, by), (nx, ny), (hx, hy)
        )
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
            arm_yaw=wrap(bar_angle - th),
            clearance_m=clearance,
            contacts=len(self.contacts),
        )


_new = tuple.__new__
