"""Scenario files: the schema, the strict loader and the built-in paper scenarios."""

from cocarry.scenarios.loader import (
    BUILTIN,
    LoadedScenario,
    ScenarioError,
    load_scenario,
    parse_scenario,
)
from cocarry.scenarios.schema import Scenario

__all__ = [
    "BUILTIN",
    "LoadedScenario",
    "Scenario",
    "ScenarioError",
    "load_scenario",
    "parse_scenario",
]
