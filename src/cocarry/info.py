"""What one tick of the PIA cycle computed: every intermediate quantity, for logs and figures.

Forces are in the object frame C (origin at the bar's midpoint, axes of the robot base:
x forward, y left), in newtons. Positions are in the map frame, in metres.
"""

from __future__ import annotations

from collections.abc import Sequence

from cocarry.events import Event, texts
from cocarry.model.explicit import ActiveIntention
from cocarry.params import HYPOTHESES
from cocarry.planning.route import Route
from cocarry.types import Formation, Mode, Projection, Roles, record

XY = tuple[float, float]


@record
class CycleInfo:
    """One tick's intermediate quantities (see the module doc for frames and units)."""

    t: float
    dt: float
    mode: Mode
    fault: str
    goal_reached: bool
    formation: Formation
    c_origin: XY
    waypoint: XY
    f_rep: XY  # weighted repulsion, the bracket of eq 5
    f_goal: XY  # attraction of eq 4 (even when an intention drops it from F_E)
    f_env: XY  # F_E^norm, eq 7, of the environment the robot acts in
    f_h: XY  # the human's force in C, eq 10, saturated at f_max
    i_im: float
    cos_phi: float
    f_human_contribution: XY  # F_H, eq 13
    f_des: XY  # F_Des^norm, eq 15
    w_e: float
    w_h: float
    effort: XY  # PD output (N)
    roles: Roles
    suggested_roles: Roles
    intentions: tuple[ActiveIntention, ...]
    events: tuple[Event, ...]
    route: Route | None
    replans: int
    route_switches: int
    button_presses: int
    role_switches: int
    projections: Sequence[Projection]  # a tuple, or rolled out when first read
    # inference of unpressed intentions (empty when it is off): the belief over
    # ``cocarry.params.HYPOTHESES`` and the projection of each hypothesis formed
    belief: tuple[float, ...] = ()
    hypotheses: tuple[Projection, ...] = ()

    def row(self) -> dict[str, float | int | str | bool]:
        """A flat record of the scalar quantities, for a trace file: :data:`ROW_KEYS` and
        :meth:`row_values`."""
        return dict(zip(ROW_KEYS, self.row_values(), strict=True))

    def row_values(self) -> tuple[float | int | str | bool, ...]:
        """The values of :meth:`row`, in the order of :data:`ROW_KEYS` (an enum's
        ``_value_`` is its ``value``, without the property's cost)."""
        c, w, rep, goal, env, h, des = (
            self.c_origin, self.waypoint, self.f_rep, self.f_goal, self.f_env, self.f_h,
            self.f_des,
        )  # fmt: skip
        roles, intentions = self.roles, self.intentions
        return (
            self.t, self.dt, self.fault, self.goal_reached, self.formation._value_,
            c[0], c[1], w[0], w[1], rep[0], rep[1], goal[0], goal[1], env[0], env[1],
            h[0], h[1], self.i_im, self.cos_phi, des[0], des[1], self.w_e,
            roles.human._value_, roles.robot._value_,
            _kinds(intentions, inferred_only=False), texts(self.events),
            self.replans, self.route_switches, self.button_presses,
            _kinds(intentions, inferred_only=True),
            *(self.belief or _NO_BELIEF),
        )  # fmt: skip


_BELIEF_KEYS = tuple(f"belief_{name}" for name in HYPOTHESES)
_NO_BELIEF = ("",) * len(_BELIEF_KEYS)
ROW_KEYS = (
    "t", "dt", "fault", "goal_reached", "formation", "c_x", "c_y", "waypoint_x",
    "waypoint_y", "f_rep_x", "f_rep_y", "f_goal_x", "f_goal_y", "f_env_x", "f_env_y",
    "f_h_x", "f_h_y", "i_im", "cos_phi", "f_des_x", "f_des_y", "w_e", "role_human",
    "role_robot", "intentions", "events", "replans", "route_switches", "button_presses",
    "inferred", *_BELIEF_KEYS,
)  # fmt: skip
"""The columns of :meth:`CycleInfo.row`, in order (``t`` first)."""


def _kinds(intentions: tuple[ActiveIntention, ...], inferred_only: bool) -> str:
    """The intentions' kinds (of the inferred ones only, if asked), sorted, joined by +."""
    if not intentions:
        return ""
    global _last_kinds
    last = _last_kinds  # one tuple, read and replaced whole (safe across threads)
    if last[0] is not intentions:  # the cycle keeps its tuple while the intentions stay
        last = _last_kinds = (intentions, _joined(intentions, False), _joined(intentions, True))
    return last[2] if inferred_only else last[1]


def _joined(intentions: tuple[ActiveIntention, ...], inferred_only: bool) -> str:
    return "+".join(sorted(i.kind.value for i in intentions if i.inferred or not inferred_only))


_last_kinds: tuple = (None, "", "")  # the last intentions _kinds saw, and their texts
