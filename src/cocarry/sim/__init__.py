"""The physical world: robot base, bar, person, walls, wrist sensor, contacts."""

from cocarry.sim.params import SensorParams, SimParams
from cocarry.sim.sensor import ForceSensor
from cocarry.sim.world import ArmParams, Contact, HumanAction, World, WorldState

__all__ = [
    "ArmParams",
    "Contact",
    "ForceSensor",
    "HumanAction",
    "SensorParams",
    "SimParams",
    "World",
    "WorldState",
]
