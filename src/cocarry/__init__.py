"""cocarry: a robot and a person carry an object together with the PIA cycle."""

from importlib.metadata import PackageNotFoundError, version

from cocarry.cycle import PIACycle
from cocarry.params import CycleParams
from cocarry.types import (
    Command,
    Formation,
    IntentionKind,
    Mode,
    Perception,
    Pose2D,
    Role,
    Twist2D,
    Wrench2D,
)

try:
    __version__ = version("cocarry")
except PackageNotFoundError:  # running from a source tree
    __version__ = "0.0.0+unknown"

__all__ = [
    "Command",
    "CycleParams",
    "Formation",
    "IntentionKind",
    "Mode",
    "PIACycle",
    "Perception",
    "Pose2D",
    "Role",
    "Twist2D",
    "Wrench2D",
    "__version__",
]
