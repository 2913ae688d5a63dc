"""The project's speed budgets, judged on what each figure would be on the reference host.

Each budget names the stage of the bench whose calibration judges it
(:mod:`cocarry.bench.calibration`) and how the host's speed enters it: a time is divided
by the host's factor, a rate multiplied by it, and a size (memory) or a ratio of two
figures of one stage is judged as measured. The figures judged are the uncontended ones
(the quietest block, the fastest ticks of repeated runs, the fastest whole process), so
that a busy hour and a quiet one give the same verdict on the same code.
"""

from __future__ import annotations

from typing import Any, NamedTuple

from cocarry.bench.calibration import REFERENCE_US, host_factor


class Budget(NamedTuple):
    """One budget: its key, its limit (on the reference host), whether the figure must
    stay at most (``max``) or at least (``min``) the limit, the bench's stage that timed
    it, and how the host's speed scales it (``time``, ``rate`` or ``none``)."""

    key: str
    limit: float
    sense: str
    stage: str
    scales: str


BUDGETS: tuple[Budget, ...] = (
    Budget("cycle_median_us", 25.0, "max", "cycle", "time"),
    Budget("cycle_p99_us", 150.0, "max", "cycle", "time"),
    Budget("cycle_median_ratio_1000_to_10", 1.5, "max", "cycle", "none"),
    Budget("planner_arena_ms", 5.0, "max", "planner", "time"),
    Budget("planner_1000x1000_ms", 100.0, "max", "planner", "time"),
    Budget("planner_4000x4000_ms", 1500.0, "max", "planner", "time"),
    Budget("planner_4000x4000_mib", 1024.0, "max", "planner", "none"),
    Budget("simulation_min_realtime_factor", 200.0, "min", "simulation", "rate"),
    Budget("run_s", 8.0, "max", "run", "time"),
    Budget("import_s", 0.5, "max", "user", "time"),
    Budget("simulate_s", 1.5, "max", "user", "time"),
    Budget("simulate_peak_mib", 150.0, "max", "user", "none"),
    Budget("scenarios_s", 0.5, "max", "user", "time"),
)


def measured_values(result: dict[str, Any]) -> dict[str, float | None]:
    """Each budget's figure as this host measured it (None where not measured)."""
    cycle = {c["obstacles"]: c for c in result.get("cycle", [])}
    planner = {p["grid"]: p for p in result.get("planner", [])}
    user = result.get("user", {})
    sims = result.get("simulation", [])
    values: dict[str, float | None] = {
        "cycle_median_us": cycle[1000]["median_us"] if 1000 in cycle else None,
        "cycle_p99_us": cycle[1000]["p99_us"] if 1000 in cycle else None,
        "cycle_median_ratio_1000_to_10": (
            cycle[1000]["median_us"] / cycle[10]["median_us"]
            if 1000 in cycle and 10 in cycle
            else None
        ),
        "simulation_min_realtime_factor": min(
            (m.get("uncontended_realtime_factor", m["realtime_factor"]) for m in sims),
            default=None,
        ),
        "run_s": result.get("run_fastest_s", result.get("run_s")),
        "import_s": result.get("import_s"),
        "simulate_s": user.get("simulate_fastest_s", user.get("simulate_s")),
        "simulate_peak_mib": user.get("simulate_peak_mib"),
        "scenarios_s": user.get("scenarios_fastest_s", user.get("scenarios_s")),
    }
    for name in ("arena", "1000x1000", "4000x4000"):
        values[f"planner_{name}_ms"] = planner[name]["query_ms"] if name in planner else None
    values["planner_4000x4000_mib"] = (
        planner["4000x4000"]["peak_mib"] if "4000x4000" in planner else None
    )
    return values


def stage_factor(result: dict[str, Any], stage: str) -> float | None:
    """How many times slower than the reference host the host was during ``stage``: its
    fastest calibration over :data:`REFERENCE_US` (None when it was not calibrated)."""
    stages = result.get("host", {}).get("stages", {})
    calibrations = stages.get(stage, {}).get("calibrations_us")
    if not calibrations:
        return None
    reference = result["host"].get("reference_us", REFERENCE_US)
    return host_factor(min(calibrations), reference)


def budgets(result: dict[str, Any]) -> dict[str, dict[str, Any]]:
    """Each budget with its ``limit``, this host's ``value`` (or None), the
    ``host_factor`` of its stage, the value ``on_reference`` that the verdict reads, and
    whether it is ``met``. A result without calibrations is judged as measured."""
    values = measured_values(result)
    out = {}
    for budget in BUDGETS:
        value = values[budget.key]
        factor = stage_factor(result, budget.stage) if budget.scales != "none" else None
        on_reference = value
        if value is not None and factor is not None:
            on_reference = value / factor if budget.scales == "time" else value * factor
        met = None
        if on_reference is not None:
            below = on_reference <= budget.limit
            met = below if budget.sense == "max" else on_reference >= budget.limit
        out[budget.key] = {
            "limit": budget.limit,
            "value": value,
            "host_factor": factor,
            "on_reference": on_reference,
            "met": met,
        }
    return out
