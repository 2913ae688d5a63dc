"""What one tick of the PIA cycle computed: every intermediate quantity, for logs and figures.

Forces are in the object frame C (origin at the bar's midpoint, axes of the robot base:
x forward, y left), in newtons. Positions are in the map frame, in metres.
"""

from __future__ import annotations

from collections.abc import Sequence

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
    events: tuple[str, ...]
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
        """A flat record of the scalar quantities, for a trace file (an enum's ``_value_``
        is its ``value``, without the property's cost)."""
        c, w, rep, goal, env, h, des = (
            self.c_origin, self.waypoint, self.f_rep, self.f_goal, self.f_env, self.f_h,
            self.f_des,
        )  # fmt: skip
        roles, intentions = self.roles, self.intentions
        return {
            "t": self.t,
            "dt": self.dt,
            "fault": self.fault,
            "goal_reached": self.goal_reached,
            "formation": self.formation._value_,
            "c_x": c[0],
            "c_y": c[1],
            "waypoint_x": w[0],
            "waypoint_y": w[1],
            "f_rep_x": rep[0],
            "f_rep_y": rep[1],
            "f_goal_x": goal[0],
            "f_goal_y": goal[1],
            "f_env_x": env[0],
            "f_env_y": env[1],
            "f_h_x": h[0],
            "f_h_y": h[1],
            "i_im": self.i_im,
            "cos_phi": self.cos_phi,
            "f_des_x": des[0],
            "f_des_y": des[1],
            "w_e": self.w_e,
            "role_human": roles.human._value_,
            "role_robot": roles.robot._value_,
            "intentions": _kinds(intentions, inferred_only=False),
            "events": " | ".join(self.events),
            "replans": self.replans,
            "route_switches": self.route_switches,
            "button_presses": self.button_presses,
            "inferred": _kinds(intentions, inferred_only=True),
            **(dict(zip(_BELIEF_KEYS, self.belief, strict=True)) if self.belief else _NO_BELIEF),
        }


_BELIEF_KEYS = tuple(f"belief_{name}" for name in HYPOTHESES)
_NO_BELIEF = dict.fromkeys(_BELIEF_KEYS, "")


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
