"""Parameters of the PIA cycle, with the paper's defaults.

Every group is a frozen dataclass; units are in the field names or the docs. Values the
paper gives (Section VII) are marked *paper*; the rest are documented choices for a
TIAGo++-like base carrying a ~1.2 m bar with a person.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from functools import cached_property

from cocarry.errors import ParameterError
from cocarry.numbers import ControllerNumbers, ForceNumbers, LimitNumbers
from cocarry.types import Formation, IntentionKind, Mode

# The groups the compiled tick reads, as named tuples of plain numbers (numba reads a
# named tuple's fields by name, at a plain tuple's cost; a text would be slow there).


def _positive(obj: object, *names: str, zero_ok: bool = False) -> None:
    for name in names:
        value = getattr(obj, name)
        ok = isinstance(value, int | float) and math.isfinite(value)
        if not (ok and (value >= 0 if zero_ok else value > 0)):
            bound = ">= 0" if zero_ok else "> 0"
            name = f"{type(obj).__name__}.{name}"
            raise ParameterError(f"{name} must be a finite number {bound}, got {value!r}")


def _finite(obj: object) -> None:
    for f in fields(obj):  # type: ignore[arg-type]
        value = getattr(obj, f.name)
        if isinstance(value, float) and not math.isfinite(value):
            raise ParameterError(f"{type(obj).__name__}.{f.name} must be finite, got {value!r}")


@dataclass(frozen=True)
class ForceParams:
    """Environment forces, eqs 3-7.

    ``w_rep`` and ``w_att`` are the weights of eq 5 (*paper*: 0.99 and 1.01).
    ``w_rep_norm`` and ``w_att_norm`` are the normalising weights of eq 6 that give each
    raw force its maximum from the single ``f_max_N``: ``f_rep_max = f_max / w_rep_norm``.
    With both at 1 the raw maxima equal ``f_max`` and, because ``w_rep < w_att``, the
    attraction always outweighs the repulsion (the paper's condition against oscillation),
    while ``|F_E^norm| <= f_max`` (eq 7). ``f_max_N`` is the person's maximum force.
    ``obstacle_weighting`` chooses the ``w_obs`` of eq 5, see
    :func:`cocarry.model.environment.obstacle_weights`.
    """

    f_max_N: float = 60.0
    w_rep: float = 0.99
    w_att: float = 1.01
    w_rep_norm: float = 1.0
    w_att_norm: float = 1.0
    d_max_m: float = 1.3
    d_goal_m: float = 1.0
    obstacle_weighting: str = "magnitude"

    def __post_init__(self) -> None:
        _positive(
            self, "f_max_N", "w_rep", "w_att", "w_rep_norm", "w_att_norm", "d_max_m", "d_goal_m"
        )
        if self.obstacle_weighting not in ("magnitude", "equal"):
            raise ParameterError(
                "ForceParams.obstacle_weighting must be 'magnitude' or 'equal', "
                f"got {self.obstacle_weighting!r}"
            )

    @property
    def f_rep_max_N(self) -> float:
        """Maximum repulsive force of one obstacle, eq 6."""
        return self.f_max_N / self.w_rep_norm

    @property
    def f_att_max_N(self) -> float:
        """Maximum attractive force of the goal, eq 6."""
        return self.f_max_N / self.w_att_norm

    @cached_property
    def as_tuple(self) -> ForceNumbers:
        """The numbers :func:`cocarry.model.pair.sense` takes (a text would be slow in
        compiled code: the weighting is a bool)."""
        return ForceNumbers(
            float(self.d_max_m),
            float(self.f_rep_max_N),
            self.obstacle_weighting == "magnitude",
            float(self.f_att_max_N),
            float(self.d_goal_m),
            float(self.w_rep),
            float(self.w_att),
            float(self.f_max_N),
        )


@dataclass(frozen=True)
class PairGeometry:
    """The robot, the bar and the person as the cycle sees them (robot frame, metres).

    The gripper holds the bar at ``grasp_x_m, grasp_y_m``; the bar points at
    ``+90°`` (to the robot's left, person beside it) side by side and at ``180°``
    (backwards, person behind) in line. ``inflation_*`` are the radii the planner grows
    obstacles by for each formation: about half the pair's width across its direction of
    travel, plus a margin.
    """

    bar_length_m: float = 1.2
    bar_mass_kg: float = 2.5
    grasp_x_m: float = 0.25
    grasp_y_m: float = 0.15
    robot_radius_m: float = 0.28
    human_radius_m: float = 0.25
    side_by_side_inflation_m: float = 1.1
    in_line_inflation_m: float = 0.45

    def __post_init__(self) -> None:
        _positive(
            self,
            "bar_length_m",
            "bar_mass_kg",
            "robot_radius_m",
            "human_radius_m",
            "side_by_side_inflation_m",
            "in_line_inflation_m",
        )
        _finite(self)

    def bar_yaw(self, formation: Formation) -> float:
        """Commanded yaw of the bar relative to the robot heading (rad)."""
        return math.pi / 2 if formation is Formation.SIDE_BY_SIDE else math.pi

    @property
    def turn_room_m(self) -> float:
        """The clearance (m) about the bar's midpoint to change formation in: a quarter
        turn about the gripper takes the far end (and the person) ``sqrt(1.25)·L`` away."""
        swing = math.sqrt(1.25) * self.bar_length_m + self.human_radius_m
        return max(swing, self.side_by_side_inflation_m)

    def inflation_m(self, formation: Formation) -> float:
        if formation is Formation.SIDE_BY_SIDE:
            return self.side_by_side_inflation_m
        return self.in_line_inflation_m


@dataclass(frozen=True)
class IntentionParams:
    """Implicit (eqs 8-11) and explicit (eq 12) intention.

    ``buttons`` maps the handle's buttons, in order, to explicit intentions (*paper*:
    1 take control, 2 narrow passage, 3 route not allowed, 4 and 5 unassigned; ``None``
    marks an unassigned button, whose presses are ignored and logged). ``validity_s``
    is how long each accepted intention lasts before it expires by itself (eq 12).
    A "route not allowed" places a virtual obstacle of ``virtual_obstacle_radius_m`` on
    the route ``virtual_obstacle_ahead_m`` ahead of the pair; a "narrow passage" looks for
    a passage within ``passage_search_m`` along the route and puts the sub-goal
    ``subgoal_beyond_m`` past its far end. A press of the same button within
    ``debounce_s`` of the last is a bouncing contact and ignored.
    """

    buttons: tuple[IntentionKind | None, ...] = (
        IntentionKind.TAKE_CONTROL,
        IntentionKind.NARROW_PASSAGE,
        IntentionKind.ROUTE_NOT_ALLOWED,
        None,
        None,
    )
    validity_s: tuple[tuple[IntentionKind, float], ...] = (
        (IntentionKind.TAKE_CONTROL, 8.0),
        (IntentionKind.NARROW_PASSAGE, 25.0),
        (IntentionKind.ROUTE_NOT_ALLOWED, 60.0),
    )
    virtual_obstacle_radius_m: float = 0.3
    virtual_obstacle_ahead_m: float = 2.0
    debounce_s: float = 0.3
    passage_search_m: float = 6.0
    subgoal_beyond_m: float = 0.9

    def __post_init__(self) -> None:
        _positive(
            self,
            "virtual_obstacle_radius_m",
            "virtual_obstacle_ahead_m",
            "passage_search_m",
            "subgoal_beyond_m",
        )
        _positive(self, "debounce_s", zero_ok=True)
        kinds = {kind for kind, _ in self.validity_s}
        for kind in IntentionKind:
            if kind not in kinds:
                raise ParameterError(f"IntentionParams.validity_s has no entry for {kind.value!r}")
        for kind, seconds in self.validity_s:
            if not (math.isfinite(seconds) and seconds > 0):
                raise ParameterError(f"IntentionParams.validity_s[{kind.value}] must be > 0")

    def validity(self, kind: IntentionKind) -> float:
        return dict(self.validity_s)[kind]


@dataclass(frozen=True)
class AwarenessParams:
    """Situation awareness, eqs 13-15, and projections.

    ``w_e`` and ``w_h`` are eq 14's weights (*paper*: 1.0 and 1.0). When the person is
    adversarial the robot stops taking their intention into account (``i_im = 0``), which
    is how the paper potentiates ``w_E`` (Section V, situation D); ``adversarial_w_e_gain``
    multiplies ``w_e`` on top of that (1.0, the paper's strategy, by default).
    Projections roll each option ``horizon_s`` ahead in steps of ``projection_dt_s`` and
    are refreshed every
    ``projection_period_s`` (``projections_enabled=False`` turns them off).
    """

    w_e: float = 1.0
    w_h: float = 1.0
    adversarial_w_e_gain: float = 1.0
    horizon_s: float = 2.0
    projection_dt_s: float = 0.1
    projection_period_s: float = 0.2
    projections_enabled: bool = True

    def __post_init__(self) -> None:
        _positive(
            self,
            "w_e",
            "w_h",
            "adversarial_w_e_gain",
            "horizon_s",
            "projection_dt_s",
            "projection_period_s",
        )


@dataclass(frozen=True)
class RoleParams:
    """Thresholds of the role rule (see ``docs/roles.md``).

    A human force weaker than ``weak_force_N`` neither helps nor opposes (neutral).
    Otherwise the cosine of the angle between the force and the task's goal force decides:
    at or above ``collaborative_cos`` (60° by default) collaborative, at or below
    ``adversarial_cos`` (120°) adversarial, neutral between. A new role must persist for
    ``min_dwell_s`` before it is reported, so roles do not chatter.
    """

    weak_force_N: float = 5.0
    collaborative_cos: float = 0.5
    adversarial_cos: float = -0.5
    min_dwell_s: float = 0.4

    def __post_init__(self) -> None:
        _positive(self, "weak_force_N")
        _finite(self)
        if not -1.0 <= self.adversarial_cos < self.collaborative_cos <= 1.0:
            raise ParameterError("RoleParams needs -1 <= adversarial_cos < collaborative_cos <= 1")
        _positive(self, "min_dwell_s", zero_ok=True)


@dataclass(frozen=True)
class ControllerParams:
    """PD task controller of Section VI (*paper*: ``k_p = -2.0``, ``k_d = -0.35``).

    The set-point is 0 and the desired force the perturbation, so the control effort is
    ``u = k_p·(0 - F) + k_d·d(0 - F)/dt`` (N). It becomes base velocity by
    ``v = linear_gain_mps · u_x / f_max`` and ``omega = angular_gain_radps · u_y / f_max``:
    a control effort equal to the person's maximum force asks for ``linear_gain_mps``.
    ``derivative_tau_s`` low-passes the derivative so sensor noise is not amplified.
    ``pivot_compensation`` makes the pair turn about frame C (the bar) rather than about
    the robot's centre (see :func:`cocarry.control.pd.effort_to_twist`).
    """

    k_p: float = -2.0
    k_d: float = -0.35
    linear_gain_mps: float = 1.0
    angular_gain_radps: float = 2.0
    derivative_tau_s: float = 0.1
    pivot_compensation: bool = True

    def __post_init__(self) -> None:
        _finite(self)
        _positive(self, "linear_gain_mps", "angular_gain_radps", "derivative_tau_s")

    @cached_property
    def as_tuple(self) -> ControllerNumbers:
        """The numbers the compiled tick takes."""
        return ControllerNumbers(
            float(self.k_p),
            float(self.k_d),
            float(self.derivative_tau_s),
            float(self.linear_gain_mps),
            float(self.angular_gain_radps),
            bool(self.pivot_compensation),
        )


@dataclass(frozen=True)
class LimitParams:
    """Velocity and acceleration limits of a TIAGo++-like base; no command exceeds them.

    The base applies each command for its own control period, ``base_period_s``: a
    command differs from the last by at most the acceleration limit times that period,
    however late the cycle's tick runs (a tick whose measured period exceeds the base's
    is limited as one of the base's). ``None``: the cycle's measured period; the
    simulation then uses its own base's period (``1 / control_hz``) and the live runner
    its tick's.
    """

    v_max_mps: float = 1.0
    v_min_mps: float = -0.5
    omega_max_radps: float = 1.0
    accel_max_mps2: float = 0.8
    alpha_max_radps2: float = 1.5
    base_period_s: float | None = None

    def __post_init__(self) -> None:
        _positive(self, "v_max_mps", "omega_max_radps", "accel_max_mps2", "alpha_max_radps2")
        if not (math.isfinite(self.v_min_mps) and self.v_min_mps <= 0):
            raise ParameterError("LimitParams.v_min_mps must be finite and <= 0")
        if self.base_period_s is not None:
            _positive(self, "base_period_s")

    def on_base_clock(self, period_s: float) -> LimitParams:
        """These limits on a base whose control period is ``period_s``, unless one is set."""
        if self.base_period_s is not None:
            return self
        return replace(self, base_period_s=float(period_s))

    @cached_property
    def as_tuple(self) -> LimitNumbers:
        """The numbers the compiled limits take."""
        return LimitNumbers(
            float(self.v_min_mps),
            float(self.v_max_mps),
            float(self.omega_max_radps),
            float(self.accel_max_mps2),
            float(self.alpha_max_radps2),
            math.inf if self.base_period_s is None else float(self.base_period_s),
        )


@dataclass(frozen=True)
class PlannerParams:
    """Global planner on an occupancy grid.

    Cells closer than the formation's inflation radius to an obstacle are blocked; past it
    the cost of a cell grows by up to ``clearance_weight`` over the next ``clearance_band_m``
    (:meth:`keep_off`), so routes keep their distance where they can. The waypoint is the
    farthest route point with free line of sight, at most ``waypoint_max_ahead_m`` along
    the route, refreshed every ``update_period_s``; line of sight asks for
    ``sight_margin_m`` more clearance than the inflation, because the pair's bodies swing
    about the robot's centre when it turns. The goal counts as reached within
    ``goal_tolerance_m``, or when the pair has rested (desired force under
    ``settle_force_N`` for ``settle_s``) within ``settle_radius_m`` of it. A new route
    whose point ``route_switch_m`` ahead lies farther than that from the old route counts
    as a route switch.
    """

    resolution_m: float = 0.05
    clearance_weight: float = 2.0
    clearance_band_m: float = 0.5
    waypoint_max_ahead_m: float = 1.5
    sight_margin_m: float = 0.0
    update_period_s: float = 0.1
    goal_tolerance_m: float = 0.25
    settle_radius_m: float = 0.5
    settle_force_N: float = 5.0
    settle_s: float = 1.0
    route_switch_m: float = 0.75
    # the robot's own switch into line (docs/stress.md): "when_needed", "when_shorter"
    # (in-line metres count 1 / shorter_factor times in the search over both) or "never"
    formation_policy: str = "when_needed"
    shorter_factor: float = 0.8
    switch_cost_m: float = 2.0  # m: what turning the bar into line and back counts for
    own_in_line_clearance_weight: float = 4.0  # and band: its own in-line routes keep off more
    own_in_line_clearance_band_m: float = 1.0

    def __post_init__(self) -> None:
        if self.formation_policy not in FORMATION_POLICIES:
            raise ParameterError(
                f"PlannerParams.formation_policy must be one of {', '.join(FORMATION_POLICIES)}, "
                f"got {self.formation_policy!r}"
            )
        _positive(
            self, "resolution_m", "clearance_band_m", "waypoint_max_ahead_m", "update_period_s",
            "goal_tolerance_m", "route_switch_m", "shorter_factor", "switch_cost_m",
            "own_in_line_clearance_band_m",
        )  # fmt: skip
        _positive(
            self, "sight_margin_m", "clearance_weight", "own_in_line_clearance_weight", zero_ok=True
        )

    def keep_off(self, own_in_line: bool = False) -> tuple[float, float]:
        """The clearance cost (weight, band_m): the robot's own in-line routes', or others'."""
        if own_in_line:
            return self.own_in_line_clearance_weight, self.own_in_line_clearance_band_m
        return self.clearance_weight, self.clearance_band_m


FORMATION_POLICIES = ("when_needed", "when_shorter", "never")
HYPOTHESES = ("none", "route_not_allowed", "narrow_passage", "take_control")


@dataclass(frozen=True)
class InferenceParams:
    """Inference of unpressed intentions (``cocarry.model.inference``); off unless ``enabled``.

    Every ``period_s`` the mean human force updates a belief over the hypotheses (none,
    route not allowed, narrow passage, take control): each predicts a pull direction, and
    the force's direction is von Mises about it with concentration ``kappa`` once its
    strength is past ``force_floor_N`` (full at ``force_full_N``); ``wanted_speed_mps`` is
    the speed the person model wants. The belief is a Bayes filter whose transition keeps
    a hypothesis with probability ``stay``, starting from ``prior_none`` on none. A
    hypothesis in ``adopt`` at or above ``threshold`` for ``dwell_s`` is adopted as if its
    button were pressed; then nothing is adopted for ``refractory_s``.
    """

    enabled: bool = False
    period_s: float = 0.2
    kappa: float = 3.0
    force_floor_N: float = 8.0
    force_full_N: float = 30.0
    wanted_speed_mps: float = 0.3
    stay: float = 0.97
    prior_none: float = 0.97
    threshold: float = 0.9
    dwell_s: float = 0.6
    refractory_s: float = 3.0
    adopt: tuple[str, ...] = ("route_not_allowed", "narrow_passage")

    def __post_init__(self) -> None:
        for name in ("period_s", "kappa", "force_full_N", "wanted_speed_mps"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0):
                raise ParameterError(f"InferenceParams.{name} must be > 0, got {v}")
        _positive(self, "force_floor_N", "dwell_s", "refractory_s", zero_ok=True)
        if not self.force_full_N > self.force_floor_N:
            raise ParameterError("InferenceParams.force_full_N must exceed force_floor_N")
        for name in ("stay", "prior_none", "threshold"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0 < v < 1):
                raise ParameterError(f"InferenceParams.{name} must be in (0, 1), got {v}")
        unknown = [h for h in self.adopt if h not in HYPOTHESES or h == "none"]
        if unknown:
            raise ParameterError(
                f"InferenceParams.adopt: unknown hypothesis {unknown[0]!r} "
                f"(one of {', '.join(HYPOTHESES[1:])})"
            )


@dataclass(frozen=True)
class CycleParams:
    """Everything the PIA cycle needs.

    ``stale_timeout_s`` is the input watchdog's limit: older wrench or poses stop the robot.
    ``safety_force_N`` is the force-limiting guard: a human force above it (ISO/TS 15066
    suggests about 140 N transient for hand and arm) stops the robot until it falls.
    The collision monitor slows the robot when the robot, the bar or the person is within
    ``slow_zone_m`` of an obstacle and the command would bring it closer, and stops it
    within ``stop_zone_m`` (``slow_zone_m = 0`` turns it off).
    """

    mode: Mode = Mode.PIA
    force: ForceParams = field(default_factory=ForceParams)
    geometry: PairGeometry = field(default_factory=PairGeometry)
    intention: IntentionParams = field(default_factory=IntentionParams)
    awareness: AwarenessParams = field(default_factory=AwarenessParams)
    roles: RoleParams = field(default_factory=RoleParams)
    controller: ControllerParams = field(default_factory=ControllerParams)
    limits: LimitParams = field(default_factory=LimitParams)
    planner: PlannerParams = field(default_factory=PlannerParams)
    inference: InferenceParams = field(default_factory=InferenceParams)
    stale_timeout_s: float = 0.1
    safety_force_N: float = 140.0
    # give up, not wait: after this long with no route, or the bar's midpoint within
    # stuck_radius_m away from the goal. Stalled recovery_after_s, the robot tries its
    # recoveries (cocarry.cycle.recovery; 0: off) and gives up after recovery_give_up_s;
    # opposed give_way_after_s, it gives way (cocarry.cycle.negotiation; 0: never)
    no_route_give_up_s: float = 10.0
    stuck_give_up_s: float = 20.0
    stuck_radius_m: float = 0.3
    recovery_after_s: float = 4.0
    recovery_give_up_s: float = 9.0
    give_way_after_s: float = 20.0
    slow_zone_m: float = 0.08
    stop_zone_m: float = 0.02

    def __post_init__(self) -> None:
        _positive(
            self, "stale_timeout_s", "safety_force_N", "no_route_give_up_s", "stuck_give_up_s",
            "stuck_radius_m", "recovery_give_up_s",
        )  # fmt: skip
        _positive(self, "recovery_after_s", "give_way_after_s", zero_ok=True)  # (0: off)
        if not isinstance(self.mode, Mode):
            raise ParameterError(f"CycleParams.mode must be a Mode, got {self.mode!r}")

    def on_base_clock(self, period_s: float) -> CycleParams:
        """These parameters for a base whose control period is ``period_s`` (see
        :class:`LimitParams`), unless the limits name one."""
        limits = self.limits.on_base_clock(period_s)
        return self if limits is self.limits else replace(self, limits=limits)
