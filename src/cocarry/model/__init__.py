"""The paper's equations as pure functions (eqs 2-15) and the role rule (Section V)."""

from cocarry.model.awareness import desired_force, human_contribution_xy
from cocarry.model.environment import (
    attractive_force,
    environment_force,
    force_maxima,
    obstacle_weights,
    repulsive_forces,
)
from cocarry.model.intention import implicit_intention
from cocarry.model.roles import classify_roles, update_roles

__all__ = [
    "attractive_force",
    "classify_roles",
    "desired_force",
    "environment_force",
    "force_maxima",
    "human_contribution_xy",
    "implicit_intention",
    "obstacle_weights",
    "repulsive_forces",
    "update_roles",
]
