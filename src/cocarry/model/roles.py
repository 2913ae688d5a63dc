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
    number, immediate = classify_numbers(
        MODES.index(mode),
        IntentionKind.TAKE_CONTROL in explicit,
        IntentionKind.NARROW_PASSAGE in explicit,
        force_N,
        cos_phi,
        (params.weak_force_N, params.collaborative_cos, params.adversarial_cos),
    )
    return PAIRS[number], immediate


# the pairs of roles there are (immutable, so each tick can hand out the same ones), and
# their numbers in PAIRS, for the code that takes numbers only (the cycle's compiled tick)
_HUMAN_LEADS = Roles(Role.MASTER, Role.SLAVE)
_ROBOT_TEACHES = Roles(Role.SLAVE, Role.MASTER)
_TOGETHER = Roles(Role.COLLABORATIVE, Role.COLLABORATIVE)
_ROBOT_LEADS = Roles(Role.NEUTRAL, Role.MASTER)
_OPPOSED = Roles(Role.ADVERSARIAL, Role.MASTER)
_START = _ROBOT_LEADS
PAIRS = (_HUMAN_LEADS, _ROBOT_TEACHES, _TOGETHER, _ROBOT_LEADS, _OPPOSED)
HUMAN_LEADS, ROBOT_TEACHES, TOGETHER, ROBOT_LEADS, OPPOSED = range(5)  # OPPOSED: adversarial
MODES = (Mode.PIA, Mode.TEACHER, Mode.SLAVE)  # a mode's number is its place here


def classify_numbers(
    mode: int,
    take_control: bool,
    narrow_passage: bool,
    force_N: float,
    cos_phi: float,
    params: tuple[float, float, float],
) -> tuple[int, bool]:
    """:func:`classify_roles` on numbers: the mode's number in :data:`MODES`, whether take
    control and narrow passage are active, ``params`` as ``(weak_force_N,
    collaborative_cos, adversarial_cos)``; the suggested pair's number in :data:`PAIRS`."""
    weak_force_N, collaborative_cos, adversarial_cos = params
    strong = force_N >= weak_force_N
    opposing = strong and cos_phi <= adversarial_cos
    if mode == 2:  # slave
        return HUMAN_LEADS, True
    if mode == 1:  # teacher
        return (OPPOSED, False) if opposing else (ROBOT_TEACHES, True)
    if take_control:
        return HUMAN_LEADS, True
    if narrow_passage:
        return TOGETHER, True
    if not strong:
        return ROBOT_LEADS, False
    if cos_phi >= collaborative_cos:
        return TOGETHER, False
    if opposing:
        return OPPOSED, False
    return ROBOT_LEADS, False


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
    (:func:`update_numbers` is the same rule on the pairs' numbers.)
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


RoleNumbers = tuple[int, int, float, int, bool]  # a RoleState with its pairs' numbers


def role_numbers(state: RoleState) -> RoleNumbers:
    """``state`` with its pairs' numbers in :data:`PAIRS` (it holds none but those)."""
    return (
        PAIRS.index(state.current), PAIRS.index(state.candidate), state.candidate_since_s,
        state.switches, state.from_command,
    )  # fmt: skip


def role_state(numbers: RoleNumbers) -> RoleState:
    """The :class:`RoleState` of :func:`role_numbers`."""
    current, candidate, since, switches, from_command = numbers
    return RoleState(PAIRS[current], PAIRS[candidate], since, switches, from_command)


def update_numbers(
    state: RoleNumbers, suggested: int, immediate: bool, t: float, min_dwell_s: float
) -> RoleNumbers:
    """:func:`update_roles` on :func:`role_numbers` (pairs by number), for compiled code."""
    current, candidate, since, switches, from_command = state
    if suggested == current:
        if candidate == suggested and from_command == immediate:
            return state
        return current, suggested, t, switches, immediate
    if immediate or from_command:
        return suggested, suggested, t, switches + 1, immediate
    if suggested != candidate:
        return current, suggested, t, switches, False
    if t - since >= min_dwell_s:
        return suggested, suggested, t, switches + 1, False
    return state
