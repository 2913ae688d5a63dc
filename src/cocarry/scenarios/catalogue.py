"""The built-in scenarios by name, read without the loader (listing them costs no geometry)."""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources

BUILTIN = ("paper1", "paper2", "paper3", "paper4", "paper5")
# the held-out maps of the inference's evaluation (`cocarry run --infer`), loadable by id
HELDOUT = ("heldout/cluttered", "heldout/fine-route")


def builtin_text(name: str) -> str:
    """The YAML of the built-in scenario ``name`` (a paper id, or ``heldout/NAME``)."""
    folder, _, stem = name.rpartition("/") if name in HELDOUT else ("builtin", "", name)
    return resources.files("cocarry.scenarios").joinpath(folder, f"{stem}.yaml").read_text("utf-8")


@dataclass(frozen=True)
class Entry:
    """What ``cocarry scenarios`` prints of a built-in: its name, mode, buttons, summary."""

    name: str
    robot_mode: str
    buttons_enabled: bool
    summary: str  # the description up to its first colon


def entries() -> list[Entry]:
    """The built-ins' list entries, from their YAML alone (each sets ``robot_mode`` and
    ``buttons_enabled``; a test holds them to what the loader reads)."""
    import yaml

    found = []
    for name in BUILTIN:
        data = yaml.safe_load(builtin_text(name))
        found.append(
            Entry(
                name,
                data["robot_mode"],
                bool(data["buttons_enabled"]),
                data["description"].split(":")[0].strip(),
            )
        )
    return found
