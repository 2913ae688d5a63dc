"""Scenario files: the schema, the strict loader and the built-in paper scenarios."""

from cocarry import lazy_exports

_WHERE = {
    "BUILTIN": "cocarry.scenarios.catalogue",
    "LoadedScenario": "cocarry.scenarios.loader",
    "ScenarioError": "cocarry.scenarios.strict",
    "load_scenario": "cocarry.scenarios.loader",
    "parse_scenario": "cocarry.scenarios.loader",
    "Scenario": "cocarry.scenarios.schema",
}
__all__ = sorted(_WHERE)
__getattr__ = lazy_exports(__name__, _WHERE)
