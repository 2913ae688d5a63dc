"""What happened, as data: an event's kind and the text it shows.

The cycle, the simulated person and the replay report events; code that reacts to one
asks for its :class:`EventKind` (``event.kind is EventKind.REPLANNED``), never for its
text. The text (``str(event)``) is what the trace's ``events`` column, ``episode.json``
and the terminal show; :func:`parse` turns such a text back into an event where one comes
from outside (a trace file, the live bridge's JSON).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class EventKind(StrEnum):
    """Each kind of event, by the name ``episode.json`` gives it."""

    # the robot's (the cycle's)
    REPLANNED = "replanned"
    ROUTE_SWITCHED = "route_switched"
    ACCEPTED = "accepted"
    INFERRED = "inferred"
    REJECTED = "rejected"
    EXPIRED = "expired"
    COMPLETED = "completed"
    FORMATION_SWITCH = "formation_switch"
    SWITCH_AHEAD = "formation_switch_ahead"
    RECOVERY = "recovery"
    GAVE_WAY = "gave_way"
    BUTTON_UNASSIGNED = "button_unassigned"
    BUTTON_IGNORED = "button_ignored"
    GOAL_REACHED = "goal_reached"
    MONITOR = "collision_monitor"
    SAFE_STOP = "safe_stop"
    RESUMED = "resumed"
    # the person's
    SAW_SIGN = "saw_sign"
    PRESSED = "pressed_button"
    BUTTONS_OFF = "buttons_off"
    # a replay's
    REPLAY_WARNING = "replay_warning"

    @property
    def template(self) -> str:
        """The display text, with ``{}`` for the details."""
        return _TEMPLATES[self]


_TEMPLATES = {
    EventKind.REPLANNED: "replanned",
    EventKind.ROUTE_SWITCHED: "route switched",
    EventKind.ACCEPTED: "accepted {}",
    EventKind.INFERRED: "inferred {}",
    EventKind.REJECTED: "rejected {}",
    EventKind.EXPIRED: "expired {}",
    EventKind.COMPLETED: "completed {}",
    EventKind.FORMATION_SWITCH: "formation switch: {}",
    EventKind.SWITCH_AHEAD: "formation switch: in line ahead, at {}",
    EventKind.RECOVERY: "recovery: {}",
    EventKind.GAVE_WAY: "gave way: {}",
    EventKind.BUTTON_UNASSIGNED: "button {} is unassigned: ignored",
    EventKind.BUTTON_IGNORED: "button {} ({}) ignored in mode {}",
    EventKind.GOAL_REACHED: "goal reached",
    EventKind.MONITOR: "collision monitor: {}",
    EventKind.SAFE_STOP: "safe stop: {}",
    EventKind.RESUMED: "resumed: input is good again",
    EventKind.SAW_SIGN: "saw sign {}",
    EventKind.PRESSED: "pressed button {} ({})",
    EventKind.BUTTONS_OFF: "button {} ({}): buttons are off here",
    EventKind.REPLAY_WARNING: "{}",
}


@dataclass(frozen=True, slots=True)
class Event:
    """One event: its kind and its text."""

    kind: EventKind
    text: str

    def __str__(self) -> str:
        return self.text


def event(kind: EventKind, *details: object) -> Event:
    """The event of ``kind`` with ``details`` in its text."""
    return Event(kind, kind.template.format(*details))


# the fixed texts, made once (most ticks that report anything report one of these)
REPLANNED = event(EventKind.REPLANNED)
ROUTE_SWITCHED = event(EventKind.ROUTE_SWITCHED)
GOAL_REACHED = event(EventKind.GOAL_REACHED)
RESUMED = event(EventKind.RESUMED)


def _prefix(kind: EventKind) -> str:
    return kind.template.split("{")[0]


# longest prefix first, so that "button 1 (x) ignored" is not taken for a shorter one
_BY_PREFIX = sorted(
    ((_prefix(k), k) for k in EventKind if k is not EventKind.REPLAY_WARNING),
    key=lambda pk: -len(pk[0]),
)


def parse(text: str) -> Event:
    """The event whose text is ``text`` (as a trace or the live bridge gives it back)."""
    for _, kind in _BY_PREFIX:
        if "{" not in kind.template and text == kind.template:
            return Event(kind, text)
    for prefix, kind in _BY_PREFIX:
        if "{" in kind.template and text.startswith(prefix) and _fits(kind, text):
            return Event(kind, text)
    return Event(EventKind.REPLAY_WARNING, text)


def _fits(kind: EventKind, text: str) -> bool:
    """Whether ``text`` has the fixed parts of ``kind``'s template, in order."""
    position = 0
    for part in kind.template.split("{}"):
        found = text.find(part, position)
        if found < 0 or (position == 0 and found != 0):
            return False
        position = found + len(part)
    return text.endswith(kind.template.split("{}")[-1])


def parse_all(column: str) -> list[Event]:
    """The events of a trace's ``events`` cell (texts joined by ``" | "``)."""
    return [parse(text) for text in column.split(" | ")] if column else []


def logged(t: float, source: str, e: Event) -> dict[str, object]:
    """``e`` as an episode's events list has it (``episode.json``): time, source (robot,
    person, replay), kind and text."""
    return {"t": t, "source": source, "kind": e.kind, "text": e.text}


def any_of(events, *kinds: EventKind) -> bool:
    """Whether any of ``events`` is of one of ``kinds``."""
    return any(e.kind in kinds for e in events)


def texts(events) -> str:
    """The trace's ``events`` cell: the events' texts joined by ``" | "``."""
    return " | ".join([e.text for e in events]) if events else ""
