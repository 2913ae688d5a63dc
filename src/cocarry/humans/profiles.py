"""Simulated people: the built-in volunteers and archetypes.

The three volunteers stand in for the paper's three; they differ in strength, arm
stiffness, reaction time, patience and noise. The archetypes are extremes for testing a
strategy: a ``follower`` who never pushes, a ``leader`` who always pushes their own way,
an ``adversary`` who works against wherever the robot goes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from cocarry.errors import ParameterError


@dataclass(frozen=True)
class HumanProfile:
    """One simulated person. Forces in N, times in s, speeds in m/s."""

    name: str
    max_force_N: float = 60.0  # strength: the arm force saturates here
    arm_stiffness_N_per_m: float = 400.0
    arm_damping_N_s_per_m: float = 40.0
    walk_speed_mps: float = 1.3
    walk_accel_mps2: float = 2.0
    reaction_s: float = 0.7  # from noticing something to pressing a button
    patience_s: float = 3.0  # how long a disagreement takes to reach full force
    push_N: float = 7.0  # the gentle push along their own way while agreeing
    lead_N: float = 18.0  # the push while leading (robot as slave)
    dissent_fraction: float = 0.95  # share of their strength they use when they disagree
    noise_N: float = 1.0  # force noise (an Ornstein-Uhlenbeck process)
    noise_tau_s: float = 0.5
    takes_control: bool = False  # presses "take control" if the robot ignores their button
    archetype: str = "volunteer"  # volunteer, follower, leader, adversary

    def __post_init__(self) -> None:
        for f in fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not (math.isfinite(value) and value >= 0):
                raise ParameterError(f"HumanProfile.{f.name} must be finite and >= 0, got {value}")
        for name in (
            "max_force_N",
            "arm_stiffness_N_per_m",
            "walk_speed_mps",
            "walk_accel_mps2",
            "patience_s",
            "noise_tau_s",
        ):
            if getattr(self, name) <= 0:
                raise ParameterError(f"HumanProfile.{name} must be > 0")
        if self.archetype not in ("volunteer", "follower", "leader", "adversary"):
            raise ParameterError(f"unknown archetype {self.archetype!r}")


def _registry() -> dict[str, HumanProfile]:
    profiles = [
        HumanProfile(
            "volunteer1",
            max_force_N=65.0,
            arm_stiffness_N_per_m=400.0,
            arm_damping_N_s_per_m=40.0,
            reaction_s=0.7,
            patience_s=3.0,
            push_N=7.5,
            noise_N=1.0,
        ),
        HumanProfile(
            "volunteer2",
            max_force_N=80.0,
            arm_stiffness_N_per_m=550.0,
            arm_damping_N_s_per_m=55.0,
            reaction_s=1.0,
            patience_s=4.5,
            push_N=9.0,
            lead_N=22.0,
            noise_N=1.5,
        ),
        HumanProfile(
            "volunteer3",
            max_force_N=58.0,
            arm_stiffness_N_per_m=320.0,
            arm_damping_N_s_per_m=30.0,
            reaction_s=0.5,
            patience_s=2.0,
            push_N=6.5,
            lead_N=15.0,
            noise_N=2.0,
            takes_control=True,
        ),
        HumanProfile(
            "follower", push_N=0.0, dissent_fraction=0.0, noise_N=0.5, archetype="follower"
        ),
        HumanProfile("leader", push_N=16.0, lead_N=22.0, archetype="leader"),
        HumanProfile("adversary", push_N=0.0, dissent_fraction=0.5, archetype="adversary"),
    ]
    registry: dict[str, HumanProfile] = {}
    for profile in profiles:
        if profile.name in registry:
            raise ParameterError(f"duplicate human profile {profile.name!r}")
        registry[profile.name] = profile
    return registry


PROFILES: dict[str, HumanProfile] = _registry()


def get_profile(name: str) -> HumanProfile:
    """The built-in profile ``name``; the error lists the ones there are."""
    try:
        return PROFILES[name]
    except KeyError:
        raise ParameterError(
            f"unknown human profile {name!r}; built-in: {', '.join(PROFILES)}"
        ) from None
