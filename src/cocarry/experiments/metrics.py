"""Episode metrics, computed from the trace alone."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from cocarry import __version__
from cocarry.types import Role

if TYPE_CHECKING:
    from cocarry.experiments.episode import EpisodeResult
    from cocarry.scenarios.loader import LoadedScenario


def role_fractions(roles: list[str]) -> dict[str, float]:
    """Fraction of ticks in each role (sums to 1 when there are ticks)."""
    n = len(roles)
    return {r.value: (sum(1 for x in roles if x == r.value) / n if n else 0.0) for r in Role}


def episode_metrics(result: EpisodeResult, loaded: LoadedScenario, dt: float) -> dict[str, Any]:
    """The contract fields of ``episode.json`` (DESIGN.md) and a few more."""
    trace = result.trace
    t = result.column("t")
    force = result.column("human_force_N")
    x, y = result.column("robot_x"), result.column("robot_y")
    path = float(np.sum(np.hypot(np.diff(x), np.diff(y)))) if len(x) > 1 else 0.0
    last = trace[-1]
    collisions = len(result.contacts)
    reached = result.end_reason == "goal reached"
    time_s = float(t[-1]) if len(t) else 0.0
    return {
        "scenario": result.scenario,
        "human": result.human,
        "seed": result.seed,
        "success": bool(reached and collisions == 0 and time_s <= loaded.scenario.time_limit_s),
        "end_reason": result.end_reason,
        "time_s": round(time_s, 6),
        "path_length_m": path,
        "collisions": collisions,
        "collisions_by_body": {
            b: sum(1 for c in result.contacts if c["body"] == b) for b in ("robot", "bar", "human")
        },
        "min_clearance_m": float(np.min(result.column("clearance_m"))),
        "human_effort_Ns": float(np.sum(force) * dt),
        "mean_human_force_N": float(np.mean(force)),
        "peak_human_force_N": float(np.max(force)),
        "roles": role_fractions([row["role_human"] for row in trace]),
        "robot_roles": role_fractions([row["role_robot"] for row in trace]),
        "button_presses": int(last["button_presses"]),
        "replans": int(last["replans"]),
        "route_switches": int(last["route_switches"]),
        "intentions_accepted": sum(
            1 for e in result.events if e["source"] == "robot" and e["text"].startswith("accepted")
        ),
        "safety_stops": sum(1 for e in result.events if e["text"].startswith("safe stop")),
        "robot_mode": loaded.scenario.robot_mode,
        "buttons_enabled": loaded.scenario.buttons_enabled,
        "cocarry_version": __version__,
    }
