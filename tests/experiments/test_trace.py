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


def test_the_archive_keeps_each_column_by_its_kind_and_in_order(tmp_path):
    import numpy as np

    from cocarry.experiments.episode.trace import npz_bytes, read_npz

    trace = Trace(("t", "contacts", "stopping", "role", "mixed", "fault"))
    rows = [
        (0.1 * k, k // 2, k % 2 == 1, "master" if k else "neutral", k if k % 2 else 0.5, None)
        for k in range(6)
    ]
    for row in rows:
        trace.append_values(row)
    path = tmp_path / "trace.npz"
    path.write_bytes(npz_bytes(trace))
    columns = read_npz(path)
    assert list(columns) == list(trace.columns)  # the trace's order
    assert columns["t"].dtype == np.float64 and columns["t"].tolist() == [r[0] for r in rows]
    assert columns["contacts"].dtype == np.int64 and columns["contacts"].tolist() == [
        0, 0, 1, 1, 2, 2
    ]  # fmt: skip
    assert columns["stopping"].dtype == bool
    assert columns["role"].tolist() == ["neutral"] + ["master"] * 5
    assert columns["mixed"].dtype == np.float64  # ints among doubles: doubles
    assert columns["fault"].tolist() == [""] * 6  # None as trace.csv has it: empty
    assert list(read_npz(path, ["role", "t"])) == ["role", "t"]
    empty = Trace(("t", "v"))
    path.write_bytes(npz_bytes(empty))
    assert {n: len(v) for n, v in read_npz(path).items()} == {"t": 0, "v": 0}


def test_an_archive_cut_short_or_not_a_traces_is_named(tmp_path):
    import numpy as np

    from cocarry.errors import InvalidInputError
    from cocarry.experiments.episode.trace import npz_bytes, read_npz

    trace = Trace(("t", "v"))
    for k in range(200):
        trace.append_values((0.01 * k, float(k)))
    data = npz_bytes(trace)
    cut = tmp_path / "cut" / "trace.npz"
    cut.parent.mkdir()
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(InvalidInputError, match=r"cut/trace\.npz: not a readable trace\.npz"):
        read_npz(cut)
    with pytest.raises(InvalidInputError, match="no column speed"):
        (tmp_path / "whole.npz").write_bytes(data)
        read_npz(tmp_path / "whole.npz", ["t", "speed"])
    pickled = tmp_path / "pickled.npz"
    np.savez(pickled, t=np.array([{"a": 1}], dtype=object))
    with pytest.raises(InvalidInputError, match=r"pickled\.npz: not a readable"):
        read_npz(pickled)  # an object column would need pickle: never loaded
    single = tmp_path / "single.npz"
    with single.open("wb") as f:
        np.save(f, np.zeros(3))
    with pytest.raises(InvalidInputError, match="one array, not an archive"):
        read_npz(single)


def test_an_episodes_archive_holds_its_csvs_values_to_the_bit(tmp_path):
    from cocarry.experiments.episode.loop import run_episode
    from cocarry.experiments.episode.trace import read_npz
    from cocarry.experiments.reports.outputs import write_episode
    from cocarry.experiments.reports.summary import _read_trace

    loaded = load_scenario("paper4")
    result = run_episode(loaded, get_profile("volunteer2"), 1)
    paths = write_episode(result, loaded, tmp_path / "e", figure=False, traces="both")
    assert {p.name for p in paths} >= {"trace.csv", "trace.npz"}
    columns = read_npz(tmp_path / "e" / "trace.npz")
    with (tmp_path / "e" / "trace.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert list(columns) == list(rows[0]) and len(columns["t"]) == len(rows)
    for name, values in columns.items():  # each value's text is the csv's, double for double
        assert list(map(str, values.tolist())) == [r[name] for r in rows], name
    assert any(r["events"] for r in rows) and any(r["intentions"] for r in rows)
    from_archive = _read_trace(str(tmp_path / "e"))
    (tmp_path / "e" / "trace.npz").unlink()
    from_text = _read_trace(str(tmp_path / "e"))
    for name, values in from_text.items():  # the figures read the same either way
        assert from_archive[name].dtype == values.dtype
        assert from_archive[name].tolist() == values.tolist(), name


def test_an_episode_written_again_keeps_only_the_trace_asked_for(tmp_path):
    from cocarry.experiments.episode.loop import run_episode
    from cocarry.experiments.reports.outputs import write_episode

    loaded = load_scenario("paper1")
    result = run_episode(loaded, get_profile("volunteer1"), 0)
    folder = tmp_path / "e"
    write_episode(result, loaded, folder, figure=False, traces="both")
    write_episode(result, loaded, folder, figure=False, traces="npz")
    assert (folder / "trace.npz").is_file() and not (folder / "trace.csv").exists()
    with pytest.raises(ValueError, match="traces must be one of csv, npz, both"):
        write_episode(result, loaded, folder, figure=False, traces="parquet")


def test_the_archive_deflates_its_text_and_is_the_same_bytes_each_time():
    """numpy keeps text at its longest value's width, four bytes a character: an event
    column of one long event and empty rows is deflated; numbers are stored as they are
    (quick to write and to read). numpy.load reads the archive as numpy's own, and the
    same trace gives the same bytes (no clock in it)."""
    import io
    import time
    import zipfile

    import numpy as np

    from cocarry.experiments.episode.trace import npz_bytes

    trace = Trace(("t", "events"))
    for k in range(500):
        trace.append_values((0.01 * k, "replanned: " + "x" * 90 if k == 7 else ""))
    data = npz_bytes(trace)
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        assert archive.getinfo("events.npy").compress_type == zipfile.ZIP_DEFLATED
        assert archive.getinfo("t.npy").compress_type == zipfile.ZIP_STORED
    assert len(data) < 500 * 101 * 4 / 10  # the text column alone: 202 kB at full width
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        assert z.files == ["t", "events"]
        assert z["events"].tolist() == [row["events"] for row in trace]
        assert z["t"].tolist() == [0.01 * k for k in range(500)]
    time.sleep(2.1)  # a zip's clock counts in 2 s
    assert npz_bytes(trace) == data
