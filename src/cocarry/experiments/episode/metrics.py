"""Episode metrics, computed from the trace alone (one row per control tick)."""

from __future__ import annotations

import collections
import itertools
import math
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np

from cocarry import __version__
from cocarry.events import EventKind, any_of, parse_all
from cocarry.types import Role

if TYPE_CHECKING:
    from cocarry.experiments.episode.result import EpisodeResult
    from cocarry.scenarios.loader import LoadedScenario


def role_fractions(roles: Sequence[str]) -> dict[str, float]:
    """Fraction of ticks in each role (sums to 1 when there are ticks)."""
    n = len(roles)
    counts = collections.Counter(roles)
    return {r.value: (counts[r.value] / n if n else 0.0) for r in Role}


def role_segments(roles: Sequence[str], dt: float) -> tuple[int, float]:
    """``(switches, mean dwell in s)`` of a role sequence sampled every ``dt``."""
    if not roles:
        return 0, 0.0
    switches = sum(1 for a, b in itertools.pairwise(roles) if a != b)
    return switches, len(roles) * dt / (switches + 1)


def effort(force_N: np.ndarray, dt: float) -> float:
    """Human effort ``∫|f_h| dt`` (N·s) by the rectangle rule over ticks."""
    return float(np.sum(force_N) * dt)


def work(
    fx: np.ndarray, fy: np.ndarray, vx: np.ndarray, vy: np.ndarray, dt: float
) -> tuple[float, float]:
    """``(positive, negative)`` work ``∫ f·v dt`` (J) of a force on a moving point."""
    power = fx * vx + fy * vy
    return float(np.sum(np.maximum(power, 0.0)) * dt), float(np.sum(np.minimum(power, 0.0)) * dt)


def rms_jerk(v: np.ndarray, dt: float) -> float:
    """Root-mean-square of the second derivative of a velocity signal (m/s³ or rad/s³)."""
    if len(v) < 3:
        return 0.0
    jerk = np.diff(v, n=2) / dt**2
    return float(np.sqrt(np.mean(jerk**2)))


def along_bar(fx: np.ndarray, fy: np.ndarray, bar_angle: np.ndarray) -> np.ndarray:
    """The component of a force along the bar (N): + pulls the bar away from the robot."""
    return fx * np.cos(bar_angle) + fy * np.sin(bar_angle)


def press_latencies(buttons: Sequence[str], events: Sequence[str], t: np.ndarray) -> list[float]:
    """Seconds from each button press (a rising edge) to the robot's next replan."""
    out = []
    previous = "0" * len(buttons[0]) if buttons else ""
    pending: list[float] = []
    for now, evs, time in zip(buttons, events, t, strict=True):
        if now != previous and any(
            b == "1" and (i >= len(previous) or previous[i] == "0") for i, b in enumerate(now)
        ):
            pending.append(float(time))
        if pending and any_of(parse_all(evs), EventKind.REPLANNED):
            out += [float(time) - p for p in pending]
            pending = []
        previous = now
    return out


def _stops(faults: Sequence[str]) -> int:
    """How many times a guard stopped the robot (a fault starting after a tick without)."""
    count, before = 0, ""
    for fault in faults:
        if fault and not before:
            count += 1
        before = fault
    return count


NUMBERS = (
    "t", "human_force_N", "robot_x", "robot_y", "human_fx", "human_fy", "handle_vx",
    "handle_vy", "bar_angle", "clearance_m", "v", "omega", "c_x", "c_y",
)  # fmt: skip
"""The number columns the metrics read (an episode's trace keeps them as doubles too)."""
_TEXTS = ("role_human", "role_robot", "buttons", "events", "fault", "monitor")


def episode_metrics(result: EpisodeResult, loaded: LoadedScenario, dt: float) -> dict[str, Any]:
    """The fields of ``episode.json`` (docs/results.md), the contract's and the rest."""
    trace = result.trace
    # the columns used, in one pass over the rows
    values = dict(zip(_TEXTS, trace.columns_of(*_TEXTS), strict=True))
    columns = dict(zip(NUMBERS, trace.numbers(*NUMBERS), strict=True))
    col = columns.__getitem__
    t = col("t")
    force = col("human_force_N")
    x, y = col("robot_x"), col("robot_y")
    steps = np.hypot(np.diff(x), np.diff(y))
    # over the finite poses only: a recording can hold a NaN pose (the cycle stops on it)
    path = (
        float(np.sum(steps) if np.isfinite(steps).all() else np.nansum(steps))
        if len(x) > 1
        else 0.0
    )
    last = trace[-1]
    collisions = len(result.contacts)
    reached = result.end_reason == "goal reached"
    time_s = float(t[-1]) if len(t) else 0.0
    fx, fy = col("human_fx"), col("human_fy")
    positive, negative = work(fx, fy, col("handle_vx"), col("handle_vy"), dt)
    axial = along_bar(fx, fy, col("bar_angle"))
    human_roles = values["role_human"]
    switches, dwell = role_segments(human_roles, dt)
    latencies = press_latencies(values["buttons"], values["events"], t)
    sign_seen = [
        e["t"] for e in result.events if e["source"] == "person" and e["kind"] == EventKind.SAW_SIGN
    ]
    seen = sign_seen[0] if sign_seen else None
    replan_after = (
        next(
            (
                e["t"]
                for e in result.events
                if e["source"] == "robot"
                and e["t"] >= seen
                and e["kind"] in (EventKind.REPLANNED, EventKind.ROUTE_SWITCHED)
            ),
            None,
        )
        if seen is not None
        else None
    )
    if seen is not None:
        until = replan_after if replan_after is not None else math.inf
        window = (t >= seen) & (t < until)
        effort_to_replan = effort(force[window], dt)
        after = t >= seen
        closed = forbidden_ticks(loaded.signs, col("c_x")[after], col("c_y")[after])
        before_replan = role_fractions([r for r, w in zip(human_roles, window, strict=True) if w])
        later = [r for r, ti in zip(human_roles, t, strict=True) if ti >= until]
    else:
        effort_to_replan, closed, before_replan, later = None, None, None, []
    return {
        "scenario": result.scenario,
        "human": result.human,
        "seed": result.seed,
        "success": bool(reached and collisions == 0 and time_s <= loaded.scenario.time_limit_s),
        "end_reason": result.end_reason,
        "failure": failure(result, reached, collisions, last),
        "time_stuck_s": round(float(getattr(result, "time_stuck_s", 0.0)), 6),
        "formation_switches": sum(  # the switches (their announcements are *_ahead)
            1 for e in result.events if e["source"] == "robot" and e["kind"] == "formation_switch"
        ),
        "recoveries": sum(
            1 for e in result.events if e["source"] == "robot" and e["kind"] == "recovery"
        ),
        "time_s": round(time_s, 6),
        "path_length_m": path,
        "collisions": collisions,
        "collisions_by_body": {
            b: sum(1 for c in result.contacts if c["body"] == b) for b in ("robot", "bar", "human")
        },
        "min_clearance_m": float(np.min(col("clearance_m"))),
        "human_effort_Ns": effort(force, dt),
        "mean_human_force_N": float(np.mean(force)),
        "peak_human_force_N": float(np.max(force)),
        "human_positive_work_J": positive,
        "human_negative_work_J": negative,
        "mean_bar_force_N": float(np.mean(np.abs(axial))),
        "peak_bar_force_N": float(np.max(np.abs(axial))),
        "rms_jerk_mps3": rms_jerk(col("v"), dt),
        "rms_angular_jerk_radps3": rms_jerk(col("omega"), dt),
        "roles": role_fractions(human_roles),
        "robot_roles": role_fractions(values["role_robot"]),
        "role_switches": switches,
        "mean_role_dwell_s": dwell,
        "button_presses": int(last["button_presses"]),
        "press_to_replan_s": float(np.mean(latencies)) if latencies else None,
        "replans": int(last["replans"]),
        "route_switches": int(last["route_switches"]),
        "intentions_accepted": sum(
            1 for e in result.events if e["source"] == "robot" and e["kind"] == EventKind.ACCEPTED
        ),
        "safety_stops": _stops(values["fault"]),
        "time_stopped_s": sum(dt for fault in values["fault"] if fault),
        "time_monitor_stopped_s": round(dt * values["monitor"].count("stop"), 6),
        "time_monitor_slowed_s": round(
            dt * (len(values["monitor"]) - values["monitor"].count("")), 6
        ),
        "sign_seen_s": sign_seen[0] if sign_seen else None,
        "sign_to_replan_s": None if replan_after is None else round(replan_after - seen, 6),
        "effort_sign_to_replan_Ns": effort_to_replan,
        # the person knows: where they have seen the sign, the bar's midpoint stays out
        "time_in_forbidden_after_sign_s": None if closed is None else round(closed * dt, 6),
        "roles_sign_to_replan": before_replan,
        "roles_after_replan": role_fractions(later) if later else None,
        "inference": bool(loaded.cycle_params.inference.enabled),
        "intentions_inferred": sum(
            1 for e in result.events if e["source"] == "robot" and e["kind"] == EventKind.INFERRED
        ),
        "robot_mode": loaded.scenario.robot_mode,
        "buttons_enabled": loaded.scenario.buttons_enabled,
        "cocarry_version": __version__,
    }


def forbidden_ticks(signs: Sequence[Any], x: np.ndarray, y: np.ndarray) -> int:
    """How many of the points ``(x, y)`` lie inside a region a sign closes."""
    import shapely

    inside = np.zeros(len(x), bool)
    for sign in signs:
        inside |= shapely.contains_xy(sign.forbidden, x, y)
    return int(np.count_nonzero(inside))


def touched(contacts: Sequence[dict[str, Any]]) -> str:
    """An arrival with contacts, told as such: which body touched first, where and when
    (``arrived, but the bar touched an obstacle at (11.20, 4.00) at 27.6 s``)."""
    first = contacts[0]
    text = (
        f"arrived, but the {first['body']} touched an obstacle at "
        f"({first['x']:.2f}, {first['y']:.2f}) at {first['t']:.1f} s"
    )
    if len(contacts) > 1:
        text += f" (the first of {len(contacts)} contacts)"
    return text


def outcome(metrics: dict[str, Any]) -> str:
    """How an episode ended, in a few words, as the terminal and the pictures say it:
    ``success (goal reached)``, or why it failed."""
    if metrics.get("success"):
        return f"success ({metrics.get('end_reason', '')})"
    return metrics.get("failure") or f"no success ({metrics.get('end_reason', '')})"


def count(n: int, one: str, many: str | None = None) -> str:
    """``1 collision``, ``2 collisions``."""
    return f"{n} {one if n == 1 else (many or one + 's')}"


def failure(result, reached: bool, collisions: int, last: dict[str, Any]) -> str:
    """Why an episode did not succeed, in one line (``""`` when it did): how it ended, and
    what held the robot at the end (its safe stop's reason)."""
    if reached and collisions == 0:
        return ""
    if reached:
        return touched(result.contacts)
    why = getattr(result, "end_detail", "") or str(last.get("fault", "") or "")
    if why.startswith(result.end_reason):
        return why
    return f"{result.end_reason}: {why}" if why else result.end_reason
