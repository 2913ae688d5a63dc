"""Every parameter a scenario (``params:``, ``sim:``) or ``--set`` can change, with its
default: what ``cocarry params`` prints."""

from __future__ import annotations

import dataclasses
import enum
import json
from typing import Any, NamedTuple


class Parameter(NamedTuple):
    """One parameter: its path (``awareness.w_h``), default, and what its group is for."""

    path: str
    default: Any
    group_doc: str
    where: str = ""  # what a scenario file calls it, where that is not its path


def _first_line(obj: object) -> str:
    return (type(obj).__doc__ or "").strip().split("\n")[0].rstrip(".")


def _shown(value: Any) -> Any:
    """A default as a scenario file writes it: an enum as its name, a tuple as a list."""
    if isinstance(value, enum.Enum):
        return value.value
    if isinstance(value, tuple):
        return [_shown(v) for v in value]
    return value


def parameters() -> list[Parameter]:
    """The cycle's parameter groups, its own numbers, then the simulation's."""
    from cocarry.params import CycleParams
    from cocarry.sim.params import SimParams

    cycle, sim = CycleParams(), SimParams()
    found: list[Parameter] = []
    own = []
    for f in dataclasses.fields(cycle):
        group = getattr(cycle, f.name)
        if dataclasses.is_dataclass(group):
            doc = _first_line(group)
            for g in dataclasses.fields(group):
                found.append(Parameter(f"{f.name}.{g.name}", _shown(getattr(group, g.name)), doc))
        else:
            where = "robot_mode" if f.name == "mode" else ""  # a scenario's top-level key
            own.append(Parameter(f"params.{f.name}", _shown(group), _first_line(cycle), where))
    sim_doc = _first_line(sim)
    for f in dataclasses.fields(sim):
        value = getattr(sim, f.name)
        if not dataclasses.is_dataclass(value):
            found.append(Parameter(f"sim.{f.name}", _shown(value), sim_doc))
    return found + own


def plain_text(doc: str) -> str:
    """A docstring's line as a terminal shows it: ``code`` and *emphasis* without their
    reStructuredText marks."""
    return doc.replace("``", "").replace("*", "") if doc else doc


def listing(prefix: str = "") -> list[str]:
    """``cocarry params``'s lines: each group's purpose, then ``path = default``."""
    lines, last = [], None
    for p in parameters():
        if not p.path.startswith(prefix):
            continue
        group = p.path.rsplit(".", 1)[0]
        if group != last:
            doc = plain_text(p.group_doc)
            lines.append(f"{group}: {doc}" if doc else f"{group}:")
            last = group
        value = json.dumps(p.default)
        where = f"  (a scenario file's {p.where})" if p.where else ""
        lines.append(f"  {p.path} = {value}{where}")
    return lines
