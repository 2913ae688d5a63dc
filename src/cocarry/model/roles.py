"""Roles of both agents, Section V of the paper.

The rule, for the robot's mode ``pia`` (the cycle itself):

1. "take control" accepted: the human is master, the robot slave (the human leads).
2. "narrow passage" accepted: both collaborative, as crossing in line needs both.
3. A human force weaker than ``weak_force_N`` neither helps nor opposes: human neutral,
   robot master (it carries the task on its own).
4. Otherwise the angle ``phi`` between the human's force and the goal force decides:
   ``cos(phi) >= collaborative_cos`` helps the task (situation B): both collaborative and
   the human's force is potentiated by ``i_im``; ``cos(phi) <= adversarial_cos`` opposes it
   (situation D): human adversarial, robot master, ``i_im = 0`` and ``w_E`` favoured;
   anything between is sideways: human neutral, robot master.

In mode ``teacher`` the robot is master throughout and the human a slave who follows, or
adversarial when they oppose it; in mode ``slave`` the human is master throughout.
A new role must persist for ``min_dwell_s`` before it is reported; roles that follow from a
mode or an explicit command switch at once, since they are not a noisy reading.
"""

from __future__ import annotations

from cocarry.params import RoleParams
from cocarry.types import IntentionKind, Mode, Role, Roles, record


def classify_roles(
    mode: Mode,
    explicit: frozenset[IntentionKind],
    force_N: float,
    cos_phi: float,
    params: RoleParams,
) -> tuple[Roles, bool]:
    """The roles the current tick suggests, and whether they follow from a command or mode.

    ``force_N`` is the magnitude of the human's force, ``cos_phi`` the cosine of its angle
    to the goal force (0 when either is zero).
    """
    strong = force_N >= params.weak_force_N
    opposing = strong and cos_phi <= params.adversarial_cos
    if mode is Mode.SLAVE:
        return _HUMAN_LEADS, True
    if mode is Mode.TEACHER:
        return (_OPPOSED, False) if opposing else (_ROBOT_TEACHES, True)
    if IntentionKind.TAKE_CONTROL in explicit:
        return _HUMAN_LEADS, True
    if IntentionKind.NARROW_PASSAGE in explicit:
        return _TOGETHER, True
    if not strong:
        return _ROBOT_LEADS, False
    if cos_phi >= params.collaborative_cos:
        return _TOGETHER, False
    if opposing:
        return _OPPOSED, False
    return _ROBOT_LEADS, False


# the pairs of roles there are (immutable, so each tick can hand out the same ones)
_HUMAN_LEADS = Roles(Role.MASTER, Role.SLAVE)
_ROBOT_TEACHES = Roles(Role.SLAVE, Role.MASTER)
_TOGETHER = Roles(Role.COLLABORATIVE, Role.COLLABORATIVE)
_ROBOT_LEADS = Roles(Role.NEUTRAL, Role.MASTER)
_OPPOSED = Roles(Role.ADVERSARIAL, Role.MASTER)
_START = _ROBOT_LEADS


@record
class RoleState:
    """Reported roles, and a candidate waiting out its dwell time."""

    current: Roles = _START
    candidate: Roles = _START
    candidate_since_s: float = 0.0
    switches: int = 0
    from_command: bool = False


def update_roles(
    state: RoleState, suggested: Roles, immediate: bool, t: float, min_dwell_s: float
) -> RoleState:
    """Apply the dwell rule: report ``suggested`` once it has lasted ``min_dwell_s``.

    Roles that a command set (``immediate``) switch at once, and so does the end of one.
    """
    # the pairs are mostly this module's own: ``is`` settles most comparisons at once
    if suggested is state.current or suggested == state.current:
        if (
            state.candidate is suggested or state.candidate == suggested
        ) and state.from_command == immediate:
            return state  # nothing waits out a dwell: when the current roles began is moot
        return RoleState(state.current, suggested, t, state.switches, immediate)
    if immediate or state.from_command:
        return RoleState(suggested, suggested, t, state.switches + 1, immediate)
    if suggested is not state.candidate and suggested != state.candidate:
        return RoleState(state.current, suggested, t, state.switches)
    if t - state.candidate_since_s >= min_dwell_s:
        return RoleState(suggested, suggested, t, state.switches + 1)
    return state
