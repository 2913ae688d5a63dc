"""The episode's trace: rows kept as tuples, read as dicts."""

import csv
import io

import pytest

from cocarry.experiments.episode.loop import TRACE_COLUMNS, Episode, _row, _row_values
from cocarry.experiments.episode.trace import Trace
from cocarry.experiments.reports.outputs import trace_csv
from cocarry.humans import get_profile
from cocarry.scenarios import load_scenario


def test_rows_read_back_as_the_dicts_they_were():
    trace = Trace()
    rows = [{"t": 0.01 * k, "role": "neutral" if k % 2 else "master", "n": k} for k in range(5)]
    for row in rows:
        trace.append(row)
    assert trace.columns == ("t", "role", "n")
    assert len(trace) == 5 and bool(trace)
    assert trace[0] == rows[0] and trace[-1] == rows[-1]
    assert list(trace) == rows and trace == rows
    assert trace[1:4:2] == [rows[1], rows[3]]
    assert trace.column("role") == [r["role"] for r in rows]
    assert trace.columns_of("n", "t") == [list(range(5)), [0.01 * k for k in range(5)]]
    assert trace.columns_of("n") == [list(range(5))] and trace.columns_of() == []
    other = Trace(("t", "role", "n"))
    for row in rows:
        other.append_values(tuple(row.values()))
    assert other == trace and trace != rows[:4]
    assert not Trace() and Trace() == Trace(("x",)) == []


def test_a_row_of_other_columns_is_refused_by_name():
    trace = Trace()
    trace.append({"t": 0.0, "v": 1.0})
    with pytest.raises(ValueError, match=r"differ from the trace's: \['w'\]"):
        trace.append({"t": 0.0, "v": 1.0, "w": 2.0})
    with pytest.raises(ValueError, match="another order"):
        trace.append({"v": 1.0, "t": 0.0})
    with pytest.raises(KeyError, match="no column 'speed'"):
        trace.column("speed")
    assert len(trace) == 1  # nothing half-added
    with pytest.raises(ValueError, match="must differ"):
        Trace(("t", "t"))


def test_the_episodes_row_values_are_its_row_and_the_file_is_dictwriters():
    episode = Episode(load_scenario("paper4"), get_profile("volunteer1"), 0)
    rows = []
    for _ in range(400):  # into the buttons: intentions, events
        episode.perceive()
        episode.decide()
        rows.append(_row(episode.state, episode.info, episode.command, episode.action))
        values = _row_values(episode.state, episode.info, episode.command, episode.action)
        assert dict(zip(TRACE_COLUMNS, values, strict=True)) == rows[-1]
        assert tuple(rows[-1]) == TRACE_COLUMNS
        episode.advance()
    assert any(r["events"] for r in rows) and any(r["buttons"] != "00000" for r in rows)
    assert episode.result.trace == rows
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=list(rows[0]), lineterminator="\n")
    writer.writeheader()
    writer.writerows(rows)
    assert trace_csv(episode.result) == buffer.getvalue().encode("utf-8")


def test_number_columns_are_kept_as_doubles_and_read_as_numpy_reads_them():
    import numpy as np

    trace = Trace(("t", "v", "role"), numbers=("v", "t"))
    rows = [(0.01 * k, k % 3 if k % 2 else 0.1 * k, "master") for k in range(50)]  # ints too
    for row in rows:
        trace.append_values(row)
    t, v = trace.numbers("t", "v")
    assert np.array_equal(t, np.array([r[0] for r in rows], dtype=float))
    assert np.array_equal(v, np.array([r[1] for r in rows], dtype=float))
    assert t.dtype == np.float64 and t.flags.writeable
    (role,) = trace.columns_of("role")
    assert role == ["master"] * 50
    with pytest.raises(TypeError, match=r"not numbers: \{'v': 'fast'\}"):
        trace.append_values((0.5, "fast", "master"))
    assert len(trace) == 50 and np.array_equal(trace.numbers("v")[0], v)  # nothing half-kept
    plain = Trace(("t", "v", "role"))  # no doubles kept: the same numbers from the rows
    for row in rows:
        plain.append_values(row)
    assert all(np.array_equal(a, b) for a, b in zip(plain.numbers("t", "v"), (t, v), strict=True))
    with pytest.raises(ValueError, match="only when its columns are given"):
        Trace(numbers=("t",))
