"""Simulated people with knowledge the robot lacks."""

from cocarry import lazy_exports

_WHERE = {
    "Passage": "cocarry.humans.knowledge",
    "Sign": "cocarry.humans.knowledge",
    "SimulatedPerson": "cocarry.humans.person",
    "Task": "cocarry.humans.person",
    "PROFILES": "cocarry.humans.profiles",
    "HumanProfile": "cocarry.humans.profiles",
    "get_profile": "cocarry.humans.profiles",
}
__all__ = sorted(_WHERE)
__getattr__ = lazy_exports(__name__, _WHERE)
