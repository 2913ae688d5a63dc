"""Timed input for ``cocarry play --script``: what a person at the keyboard would do.

A script is a YAML file with one list, ``events``, each a mapping with a time ``t`` (s of
simulated time) and one action::

    events:
      - {t: 0.0, pull: [0.25, 0.0]}   # hold the hand 0.25 m from the bar's end (map frame)
      - {t: 3.0, mouse: [4.1, 2.0]}   # drag the hand to this map point (m)
      - {t: 5.0, release: true}       # let the mouse go: the hand just holds the bar
      - {t: 5.2, key: "3"}            # tap a key (held 0.2 s) ...
      - {t: 6.0, key: w, hold: 1.5}   # ... or hold it for 1.5 s
      - {t: 30.0, key: escape}        # quit

Keys are those of the live game: ``1``–``5`` (the handle's buttons), ``w a s d`` or
``up down left right`` (walk), ``space`` (pause), ``r`` (restart), ``h`` (help),
``escape`` (quit). Events run in time order; ties in file order.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import yaml

from cocarry.errors import CocarryError

KEYS = (
    "1", "2", "3", "4", "5", "w", "a", "s", "d", "up", "down", "left", "right",
    "space", "r", "h", "escape",
)  # fmt: skip
TAP_S = 0.2
_ACTIONS = ("pull", "mouse", "release", "key")
_MAX_BYTES = 1_000_000


class ScriptError(CocarryError, ValueError):
    """A play script is unreadable or malformed."""


@dataclass(frozen=True)
class ScriptEvent:
    """One timed input: ``kind`` is ``pull``, ``mouse``, ``release``, ``key_down`` or ``key_up``."""

    t: float
    kind: str
    point: tuple[float, float] | None = None
    key: str = ""


def _point(value: object, where: str) -> tuple[float, float]:
    if not (
        isinstance(value, list)
        and len(value) == 2
        and all(isinstance(v, int | float) and not isinstance(v, bool) for v in value)
        and all(math.isfinite(v) for v in value)
    ):
        raise ScriptError(f"{where}: must be two finite numbers [x, y] (m), got {value!r}")
    return float(value[0]), float(value[1])


def parse_script(text: str, origin: str = "<script>") -> list[ScriptEvent]:
    """The events of a script, in time order, with key taps split into down and up."""
    if len(text) > _MAX_BYTES:
        raise ScriptError(f"{origin}: larger than {_MAX_BYTES} bytes")
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader)
        data = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        line = f" (line {mark.line + 1})" if mark is not None else ""
        raise ScriptError(f"{origin}{line}: not valid YAML: {err}") from None
    lines: dict[int, int] = {}
    if isinstance(node, yaml.MappingNode):
        for key, value in node.value:
            if key.value == "events" and isinstance(value, yaml.SequenceNode):
                lines = {i: item.start_mark.line + 1 for i, item in enumerate(value.value)}
    if not isinstance(data, dict) or set(data) != {"events"}:
        raise ScriptError(f"{origin}: a script is a mapping with one key, events (a list)")
    if not isinstance(data["events"], list):
        raise ScriptError(f"{origin}: events must be a list")
    out: list[tuple[float, int, ScriptEvent]] = []
    for i, item in enumerate(data["events"]):
        where = f"{origin}: events[{i}]" + (f" (line {lines[i]})" if i in lines else "")
        if not isinstance(item, dict):
            raise ScriptError(f"{where}: each event is a mapping like {{t: 1.0, key: '3'}}")
        unknown = set(item) - {"t", "hold", *_ACTIONS}
        if unknown:
            raise ScriptError(
                f"{where}: unknown key {sorted(unknown)[0]!r} (known: t, hold, "
                + ", ".join(_ACTIONS)
                + ")"
            )
        t = item.get("t")
        if not (isinstance(t, int | float) and not isinstance(t, bool) and math.isfinite(t)):
            raise ScriptError(f"{where}: t must be a finite number of seconds, got {t!r}")
        if t < 0:
            raise ScriptError(f"{where}: t must be >= 0, got {t}")
        actions = [a for a in _ACTIONS if a in item]
        if len(actions) != 1:
            raise ScriptError(f"{where}: needs exactly one of {', '.join(_ACTIONS)}")
        action = actions[0]
        if "hold" in item and action != "key":
            raise ScriptError(f"{where}: hold goes with key only")
        t = float(t)
        if action in ("pull", "mouse"):
            out.append((t, i, ScriptEvent(t, action, point=_point(item[action], where))))
        elif action == "release":
            if item["release"] is not True:
                raise ScriptError(f"{where}: release must be true")
            out.append((t, i, ScriptEvent(t, "release")))
        else:
            key = str(item["key"]).lower()
            if key not in KEYS:
                raise ScriptError(
                    f"{where}: unknown key {item['key']!r} (known: {', '.join(KEYS)})"
                )
            hold = item.get("hold", TAP_S)
            if (
                not (
                    isinstance(hold, int | float)
                    and not isinstance(hold, bool)
                    and math.isfinite(hold)
                )
                or hold <= 0
            ):
                raise ScriptError(f"{where}: hold must be a positive number of seconds")
            out.append((t, i, ScriptEvent(t, "key_down", key=key)))
            out.append((t + float(hold), i, ScriptEvent(t + float(hold), "key_up", key=key)))
    out.sort(key=lambda e: (e[0], e[1]))
    return [e for _, _, e in out]


def load_script(path: Path) -> list[ScriptEvent]:
    """Read and check a script file (see the module's docs for the format)."""
    try:
        raw = path.read_bytes()
    except OSError as err:
        raise ScriptError(f"{path}: cannot read: {err.strerror}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        raise ScriptError(f"{path}: not a text file (UTF-8)") from None
    return parse_script(text, str(path))
