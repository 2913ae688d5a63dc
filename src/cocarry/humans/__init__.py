"""Simulated people with knowledge the robot lacks."""

from cocarry.humans.knowledge import Passage, Sign
from cocarry.humans.person import SimulatedPerson, Task
from cocarry.humans.profiles import PROFILES, HumanProfile, get_profile

__all__ = ["PROFILES", "HumanProfile", "Passage", "Sign", "SimulatedPerson", "Task", "get_profile"]
