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

from enum import IntEnum
from typing import NamedTuple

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
        ModeId[mode.name].value,
        IntentionKind.TAKE_CONTROL in explicit,
        IntentionKind.NARROW_PASSAGE in explicit,
        force_N,
        cos_phi,
        (params.weak_force_N, params.collaborative_cos, params.adversarial_cos),
    )
    return PAIRS[number], immediate


class RolePair(IntEnum):
    """The pairs of roles there are (human's, robot's), by number: the compiled tick
    takes numbers, and reads them by these names (``RolePair.OPPOSED.value``)."""

    HUMAN_LEADS = 0  # master, slave: "take control", or the robot as slave
    ROBOT_TEACHES = 1  # slave, master: the robot as teacher
    TOGETHER = 2  # collaborative, collaborative (situations B and C)
    ROBOT_LEADS = 3  # neutral, master
    OPPOSED = 4  # adversarial, master (situation D)


class ModeId(IntEnum):
    """:class:`~cocarry.types.Mode` by number, as the compiled tick takes it."""

    PIA = 0
    TEACHER = 1
    SLAVE = 2


# the pairs themselves, in RolePair's order (immutable, so each tick can hand out the same)
PAIRS = (
    Roles(Role.MASTER, Role.SLAVE),
    Roles(Role.SLAVE, Role.MASTER),
    Roles(Role.COLLABORATIVE, Role.COLLABORATIVE),
    Roles(Role.NEUTRAL, Role.MASTER),
    Roles(Role.ADVERSARIAL, Role.MASTER),
)
_START = PAIRS[RolePair.ROBOT_LEADS]


def classify_numbers(
    mode: int,
    take_control: bool,
    narrow_passage: bool,
    force_N: float,
    cos_phi: float,
    params: tuple[float, float, float],
) -> tuple[int, bool]:
    """:func:`classify_roles` on numbers: the mode's :class:`ModeId`, whether take
    control and narrow passage are active, ``params`` as ``(weak_force_N,
    collaborative_cos, adversarial_cos)``; the suggested pair's :class:`RolePair`."""
    weak_force_N, collaborative_cos, adversarial_cos = params
    strong = force_N >= weak_force_N
    opposing = strong and cos_phi <= adversarial_cos
    if mode == ModeId.SLAVE:
        return RolePair.HUMAN_LEADS.value, True
    if mode == ModeId.TEACHER:
        if opposing:
            return RolePair.OPPOSED.value, False
        return RolePair.ROBOT_TEACHES.value, True
    if take_control:
        return RolePair.HUMAN_LEADS.value, True
    if narrow_passage:
        return RolePair.TOGETHER.value, True
    if not strong:
        return RolePair.ROBOT_LEADS.value, False
    if cos_phi >= collaborative_cos:
        return RolePair.TOGETHER.value, False
    if opposing:
        return RolePair.OPPOSED.value, False
    return RolePair.ROBOT_LEADS.value, False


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


class RoleNumbers(NamedTuple):
    """A :class:`RoleState` with its pairs' :class:`RolePair` numbers."""

    current: int
    candidate: int
    candidate_since_s: float
    switches: int
    from_command: bool


def role_numbers(state: RoleState) -> RoleNumbers:
    """``state`` with its pairs' numbers in :data:`PAIRS` (it holds none but those)."""
    return RoleNumbers(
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
        return RoleNumbers(current, suggested, t, switches, immediate)
    if immediate or from_command:
        return RoleNumbers(suggested, suggested, t, switches + 1, immediate)
    if suggested != candidate:
        return RoleNumbers(current, suggested, t, switches, False)
    if t - since >= min_dwell_s:
        return RoleNumbers(suggested, suggested, t, switches + 1, False)
    return state
