"""cocarry: a robot and a person carry an object together with the PIA cycle.

The names below are imported on first use (``cocarry.PIACycle`` loads the cycle, and with
it numba's kernels): a command that only lists scenarios never pays for them.
"""

__version__ = "0.1.0"  # the package's one version: pyproject.toml reads it from here

_LAZY = {
    "simulate": "cocarry.api",
    "write": "cocarry.api",
    "run": "cocarry.api",
    "PIACycle": "cocarry.cycle",
    "CycleParams": "cocarry.params",
    **{
        name: "cocarry.types"
        for name in (
            "Command",
            "Formation",
            "IntentionKind",
            "Mode",
            "Perception",
            "Pose2D",
            "Role",
            "Twist2D",
            "Wrench2D",
        )
    },
}

__all__ = [*sorted(_LAZY), "__version__"]


def lazy_exports(package: str, names: dict[str, str]):
    """A module ``__getattr__`` for ``package`` that imports each of ``names`` (name ->
    module) on first use and keeps it (PEP 562)."""
    import importlib
    import sys

    def __getattr__(name: str):
        module = names.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(module), name)
        setattr(sys.modules[package], name, value)
        return value

    return __getattr__


__getattr__ = lazy_exports(__name__, _LAZY)
