"""``cocarry export``: episodes (simulated, played, replayed) as one tidy table.

One row per control tick of every episode found under a folder (any ``episode.json``
with a ``trace.npz`` or a ``trace.csv`` beside it: what ``simulate``, ``run``,
``play``, ``replay`` and the Gymnasium env's ``write`` leave), with the columns of
:data:`COLUMNS` — SI units, map frame unless the description says otherwise. ``human_fx_ahead`` and
``human_fy_ahead`` are the person's force ``horizon_s`` later in the same episode (empty
where the episode has ended), the target of force predictors like the authors' (predict
f_h 1 s ahead). Formats: ``parquet`` (pyarrow, extra ``export``; units in the field
metadata), ``csv`` and ``npz`` (one array per column, loadable with
``allow_pickle=False``); beside each file ``NAME.columns.json`` lists every column with
its unit and meaning. In replayed episodes the person's force is the cycle's estimate
from the wrist sensor (they have no ground truth); ``source`` says which kind each row is.
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from cocarry.errors import CocarryError
from cocarry.files import claim_file, staged, write_atomic

FORMATS = ("parquet", "csv", "npz")

# name, unit, meaning, kind ("str", "float", "int")
COLUMNS: tuple[tuple[str, str, str, str], ...] = (
    ("episode", "", "the episode's folder, relative to the exported folder", "str"),
    ("source", "", "simulated, played (cocarry play) or replayed (cocarry replay)", "str"),
    ("scenario", "", "built-in id or scenario file", "str"),
    ("human", "", "the simulated person's profile, or 'player'", "str"),
    ("seed", "", "the episode's random seed", "int"),
    ("inference", "", "1 when the inference of unpressed intentions was on (--infer)", "int"),
    ("success", "", "1 when the episode succeeded, 0 when not, -1 where it does not say", "int"),
    ("end_reason", "", "how the episode ended (goal reached, stuck, timeout, ...)", "str"),
    ("failure", "", "why the episode failed, in a few words; empty when it succeeded", "str"),
    ("tick", "", "index of the control tick in the episode", "int"),
    ("t", "s", "time since the episode started", "float"),
    ("robot_x", "m", "robot base position", "float"),
    ("robot_y", "m", "robot base position", "float"),
    ("robot_theta", "rad", "robot heading", "float"),
    ("v", "m/s", "measured forward speed of the base", "float"),
    ("omega", "rad/s", "measured turn rate of the base", "float"),
    ("v_cmd", "m/s", "forward speed commanded this tick", "float"),
    ("omega_cmd", "rad/s", "turn rate commanded this tick", "float"),
    ("human_x", "m", "the person's position", "float"),
    ("human_y", "m", "the person's position", "float"),
    ("handle_x", "m", "the bar's end in the person's hand", "float"),
    ("handle_y", "m", "the bar's end in the person's hand", "float"),
    ("handle_vx", "m/s", "velocity of the bar's end in the hand", "float"),
    ("handle_vy", "m/s", "velocity of the bar's end in the hand", "float"),
    ("bar_angle", "rad", "yaw of the bar, from the gripper to the hand", "float"),
    ("arm_yaw", "rad", "the bar's yaw relative to the robot heading (arm joint)", "float"),
    ("human_fx", "N", "the person's force on the bar (map frame; replayed: estimate)", "float"),
    ("human_fy", "N", "the person's force on the bar (map frame; replayed: estimate)", "float"),
    ("human_force_N", "N", "magnitude of the person's force", "float"),
    ("wrench_fx", "N", "wrist force/torque sensor reading, sensor frame", "float"),
    ("wrench_fy", "N", "wrist force/torque sensor reading, sensor frame", "float"),
    ("wrench_tz", "N·m", "wrist torque about the vertical, sensor frame", "float"),
    ("c_x", "m", "origin of the object frame C (the bar's midpoint)", "float"),
    ("c_y", "m", "origin of the object frame C (the bar's midpoint)", "float"),
    ("waypoint_x", "m", "the route's waypoint the goal force pulls to", "float"),
    ("waypoint_y", "m", "the route's waypoint the goal force pulls to", "float"),
    ("f_env_x", "N", "F_E^norm, eq 7, frame C (x forward)", "float"),
    ("f_env_y", "N", "F_E^norm, eq 7, frame C (y left)", "float"),
    ("f_h_x", "N", "the human force of eq 10 as the robot estimates it, frame C", "float"),
    ("f_h_y", "N", "the human force of eq 10 as the robot estimates it, frame C", "float"),
    ("f_des_x", "N", "F_Des^norm, eq 15, frame C", "float"),
    ("f_des_y", "N", "F_Des^norm, eq 15, frame C", "float"),
    ("i_im", "", "implicit intention coefficient, eq 11, in [0, 1]", "float"),
    ("role_human", "", "the person's role (master, slave, collaborative, ...)", "str"),
    ("role_robot", "", "the robot's role", "str"),
    ("buttons", "", "the five handle buttons as pressed, e.g. 00100", "str"),
    ("intentions", "", "active explicit intentions, '+'-joined", "str"),
    ("fault", "", "why the robot is in a safe stop this tick, empty if not", "str"),
    ("monitor", "", "what the collision monitor did: slow, slide, stop, or empty", "str"),
    ("clearance_m", "m", "smallest clearance of robot, bar and person to obstacles", "float"),
    ("human_fx_ahead", "N", "human_fx at t + horizon, same episode (empty past its end)", "float"),
    ("human_fy_ahead", "N", "human_fy at t + horizon, same episode (empty past its end)", "float"),
)  # fmt: skip


class ExportError(CocarryError, ValueError):
    """Nothing to export, or an output that cannot be written."""


def _source(metrics: dict) -> str:
    if "replay_warnings" in metrics:
        return "replayed"
    return "played" if metrics.get("human") == "player" else "simulated"


def _float(value: str) -> float:
    if value == "" or value is None:
        return math.nan
    if value in ("True", "False"):
        return 1.0 if value == "True" else 0.0
    return float(value)


# what every episode's trace holds (simulated, played and replayed alike): a trace
# without one of them is some other table, not an episode's, and is not exported
CORE_COLUMNS = ("t", "robot_x", "robot_y", "robot_theta", "human_fx", "human_fy")


def _seed(metrics: dict, where: Path) -> int:
    """The episode's seed, an integer; anything else is a broken episode."""
    seed = metrics.get("seed")
    if isinstance(seed, bool) or not isinstance(seed, int):
        shown = "missing" if seed is None else f"{seed!r}"
        raise ExportError(f"{where}: seed is {shown}, not an integer")
    return seed


def _identity(metrics: dict, where: Path) -> None:
    """Refuse an episode.json that does not say which scenario and person it ran."""
    for key in ("scenario", "human"):
        value = metrics.get(key)
        if not isinstance(value, str) or not value:
            shown = "missing" if value is None else f"{value!r}"
            raise ExportError(f"{where}: {key} is {shown}, not a name")


TRACE_FILES = ("trace.npz", "trace.csv")  # an episode's trace, the archive read first


def find_episodes(root: Path) -> list[Path]:
    """Episode folders under ``root`` (each with an ``episode.json`` and a trace:
    ``trace.npz`` or ``trace.csv``)."""
    return sorted(
        p.parent
        for p in root.rglob("episode.json")
        if any((p.parent / name).is_file() for name in TRACE_FILES)
    )


def _trace_rows(
    folder: Path, warn: Callable[[str], None] | None
) -> tuple[Path, list[dict[str, str]], list[str]]:
    """An episode's trace file, its rows (each value as ``trace.csv`` has it: an archive's
    doubles as their shortest text, which reads back as the same double) and its columns.
    A last row of ``trace.csv`` cut short is left out, and ``warn`` told."""
    archive = folder / "trace.npz"
    if archive.is_file():
        from cocarry.experiments.episode.trace import read_npz

        try:
            columns = read_npz(archive)
        except CocarryError as err:
            raise ExportError(str(err)) from None
        names = list(columns)
        if len({len(v) for v in columns.values()}) > 1:
            raise ExportError(f"{archive}: columns of different lengths")
        texts = [list(map(str, v.tolist())) for v in columns.values()]
        rows = [dict(zip(names, row, strict=True)) for row in zip(*texts, strict=True)]
        return archive, rows, names
    path = folder / "trace.csv"
    try:
        with path.open(newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            rows = list(reader)
            names = list(reader.fieldnames or [])
    except (OSError, csv.Error, UnicodeDecodeError) as err:
        raise ExportError(f"{path}: unreadable: {err}") from None
    if rows and (None in rows[-1] or any(v is None for v in rows[-1].values())):
        rows.pop()  # the last row cut short: the rest are whole
        if warn is not None:
            warn(f"{path}: the last row is cut short (truncated file); left out")
    if any(None in r or any(v is None for v in r.values()) for r in rows):
        raise ExportError(f"{path}: rows of the wrong length ({len(names)} columns)")
    return path, rows, names


def read_episode(
    folder: Path, root: Path, horizon_s: float, warn: Callable[[str], None] | None = None
) -> dict[str, list]:
    """One episode's rows as columns; raises :class:`ExportError` naming what is wrong.
    A last row cut short (a run stopped mid-write) is left out, and ``warn`` told."""
    try:
        metrics = json.loads((folder / "episode.json").read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise ExportError(f"{folder / 'episode.json'}: unreadable: {err}") from None
    if not isinstance(metrics, dict):
        raise ExportError(f"{folder / 'episode.json'}: not an episode (a JSON object)")
    _identity(metrics, folder / "episode.json")
    seed = _seed(metrics, folder / "episode.json")
    where, rows, names_read = _trace_rows(folder, warn)
    lacking = [name for name in CORE_COLUMNS if name not in names_read]
    if lacking:
        raise ExportError(f"{where}: not an episode's trace: no {', '.join(lacking)}")
    if not rows:
        raise ExportError(f"{where}: no ticks")
    names = [c[0] for c in COLUMNS]
    out: dict[str, list] = {n: [] for n in names}
    relative = folder.relative_to(root).as_posix() if folder != root else "."
    try:
        t = [float(r["t"]) for r in rows]
        fx = [_float(r.get("human_fx", "")) for r in rows]
        fy = [_float(r.get("human_fy", "")) for r in rows]
    except (KeyError, ValueError) as err:
        raise ExportError(f"{where}: a tick lacks a time or force ({err})") from None
    dt = (t[-1] - t[0]) / (len(t) - 1) if len(t) > 1 else 0.01
    ahead = max(1, round(horizon_s / dt)) if dt > 0 else 1
    for k, r in enumerate(rows):
        for name, _, _, kind in COLUMNS:
            if name == "episode":
                value: object = relative
            elif name == "source":
                value = _source(metrics)
            elif name in ("scenario", "human"):
                value = str(metrics.get(name, ""))
            elif name == "seed":
                value = seed
            elif name == "tick":
                value = k
            elif name == "inference":
                value = int(bool(metrics.get("inference", False)))
            elif name == "success":
                value = int(bool(metrics["success"])) if "success" in metrics else -1
            elif name in ("end_reason", "failure"):
                value = str(metrics.get(name) or "")
            elif name == "human_fx_ahead":
                value = fx[k + ahead] if k + ahead < len(rows) else math.nan
            elif name == "human_fy_ahead":
                value = fy[k + ahead] if k + ahead < len(rows) else math.nan
            elif kind == "float":
                try:
                    value = _float(r.get(name, ""))
                except ValueError:
                    raise ExportError(
                        f"{where}: tick {k}: {name} is not a number: {r.get(name)!r}"
                    ) from None
            else:
                value = r.get(name, "") or ""
            out[name].append(value)
    return out


MAX_HORIZON_S = 86_400.0  # a day ahead: more than any episode; a row count beyond overflows


def export_runs(
    root: Path,
    fmt: str,
    out: Path | None = None,
    horizon_s: float = 1.0,
    warn: Callable[[str], None] | None = None,
    say: Callable[[str], None] | None = None,
) -> tuple[Path, int, int]:
    """Export every episode under ``root`` to ``out``; return (file, episodes, rows).
    ``say`` hears what is being done (the number of episodes found, and how many were
    skipped).

    An episode that cannot be read (or is not an episode's: no integer seed, no
    scenario, a trace without the robot's pose or the person's force) is skipped with a
    warning naming it; when none can be, :class:`ExportError`. Nothing is written until
    the table is complete, and the file appears whole or not at all.
    """
    if fmt not in FORMATS:
        raise ExportError(f"--format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    if not (math.isfinite(horizon_s) and 0 < horizon_s <= MAX_HORIZON_S):
        raise ExportError(
            f"--horizon must be more than 0 and at most {MAX_HORIZON_S:g} seconds, got {horizon_s}"
        )
    if not root.is_dir():
        raise ExportError(f"{root}: not a folder")
    out = out or root / f"dataset.{fmt}"
    claim_file(out)  # before the work: never over what cocarry did not write
    claim_file(out.with_name(out.name + ".columns.json"))
    folders = find_episodes(root)
    if not folders:
        raise ExportError(
            f"{root}: no episodes (folders with episode.json and trace.npz or trace.csv)"
        )
    if say is not None:
        say(f"reading {len(folders)} episodes under {root}…")
    table: dict[str, list] = {c[0]: [] for c in COLUMNS}
    done = 0
    for folder in folders:
        try:
            part = read_episode(folder, root, horizon_s, warn)
        except ExportError as err:
            if warn is not None:
                warn(f"skipped: {err}")
            continue
        for name in table:
            table[name].extend(part[name])
        done += 1
    if done == 0:
        raise ExportError(f"{root}: none of the {len(folders)} episodes could be read")
    if done < len(folders) and say is not None:
        say(f"exported {done} of {len(folders)} episodes; {len(folders) - done} skipped (above)")
    columns = [{"name": n, "unit": u, "description": d} for n, u, d, _ in COLUMNS]
    arrays = {n: _array(table[n], kind) for n, _, _, kind in COLUMNS}
    if fmt == "csv":
        write_atomic(out, _csv_bytes(table))
    elif fmt == "npz":
        buffer = io.BytesIO()
        np.savez_compressed(buffer, **arrays)
        write_atomic(out, buffer.getvalue())
    else:
        _write_parquet(out, arrays, columns)
    write_atomic(
        out.with_name(out.name + ".columns.json"),
        (json.dumps({"horizon_s": horizon_s, "columns": columns}, indent=1) + "\n").encode(),
    )
    return out, done, len(table["t"])


def _array(values: list, kind: str) -> np.ndarray:
    if kind == "float":
        return np.asarray(values, dtype=np.float64)
    if kind == "int":
        return np.asarray(values, dtype=np.int64)
    return np.asarray([str(v) for v in values], dtype=str)


def _csv_bytes(table: dict[str, list]) -> bytes:
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    names = list(table)
    writer.writerow(names)
    for row in zip(*(table[n] for n in names), strict=True):
        writer.writerow(["" if isinstance(v, float) and math.isnan(v) else v for v in row])
    return buffer.getvalue().encode("utf-8")


def _write_parquet(out: Path, arrays: dict[str, np.ndarray], columns: list[dict]) -> None:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise ExportError(
            "--format parquet needs the export extra: pip install 'cocarry[export]'"
        ) from None
    fields = [
        pa.field(
            c["name"],
            pa.array(arrays[c["name"]]).type,
            metadata={"unit": c["unit"], "description": c["description"]},
        )
        for c in columns
    ]
    table = pa.Table.from_arrays(
        [pa.array(arrays[c["name"]]) for c in columns], schema=pa.schema(fields)
    )
    with staged(out) as tmp:
        pq.write_table(table, tmp)
