"""Explicit intentions as time-limited changes of the environment, eq 12 of the paper.

A button press becomes an :class:`ActiveIntention` valid from ``t_start`` to ``t_end``:
"route not allowed" carries a virtual obstacle (a disc) that repels and that the planner
avoids, "narrow passage" a sub-goal that replaces the task's goal and the in-line
formation, "take control" drops the goal's attraction so the human's force leads.
"""

from __future__ import annotations

from collections.abc import Sequence

from cocarry.types import Formation, IntentionKind, record

Disc = tuple[float, float, float]


@record
class ActiveIntention:
    """An accepted explicit intention and the change of environment it makes."""

    kind: IntentionKind
    t_start: float
    t_end: float
    disc: Disc | None = None
    subgoal: tuple[float, float] | None = None
    inferred: bool = False

    def remaining_s(self, t: float) -> float:
        return max(0.0, self.t_end - t)


@record
class Environment:
    """What the robot's task looks like once the active intentions are applied."""

    goal: tuple[float, float]
    formation: Formation
    discs: tuple[Disc, ...]
    attraction: bool
    kinds: frozenset[IntentionKind]
    repulsion: bool = True  # False while the robot works the bar out of a tangle


def rising_edges(previous: Sequence[bool], now: Sequence[bool]) -> list[int]:
    """Indices of buttons pressed since the previous reading."""
    return [
        i for i, pressed in enumerate(now) if pressed and not (i < len(previous) and previous[i])
    ]


def split_expired(
    intentions: Sequence[ActiveIntention], t: float
) -> tuple[tuple[ActiveIntention, ...], tuple[ActiveIntention, ...]]:
    """``(still valid, expired)`` at time ``t``: an intention lasts until its ``t_end``."""
    kept = tuple(i for i in intentions if t < i.t_end)
    gone = tuple(i for i in intentions if t >= i.t_end)
    return kept, gone


def apply_intentions(
    intentions: Sequence[ActiveIntention], task_goal: tuple[float, float]
) -> Environment:
    """The environment the robot acts in under ``intentions``."""
    goal = task_goal
    formation = Formation.SIDE_BY_SIDE
    discs: list[Disc] = []
    attraction = True
    for intention in intentions:
        if intention.kind is IntentionKind.ROUTE_NOT_ALLOWED and intention.disc is not None:
            discs.append(intention.disc)
        elif intention.kind is IntentionKind.NARROW_PASSAGE and intention.subgoal is not None:
            goal = intention.subgoal
            formation = Formation.IN_LINE
        elif intention.kind is IntentionKind.TAKE_CONTROL:
            attraction = False
    return Environment(
        goal, formation, tuple(discs), attraction, frozenset(i.kind for i in intentions)
    )
