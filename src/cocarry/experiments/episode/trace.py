"""An episode's trace: one row per control tick, kept as tuples under one set of columns.

Rows read as dicts (``trace[i]``, iterating), as they did when they were stored as
dicts; a column or several are read without making any (:meth:`Trace.column`,
:meth:`Trace.columns`). A tuple of a tick's values is a third of a dict of them, and the
episode makes one a tick.

On disk a trace is ``trace.csv`` (text, every float the shortest that reads back as the
same double) or ``trace.npz`` (:func:`npz_bytes`: numpy's archive of one array per
column, in the trace's order; numbers as doubles, counts as integers, flags as booleans,
text as unicode, deflated; :func:`read_npz` reads it back without pickle). Writing the
archive takes a fifth of the text's time: Python's shortest repr of a double is most of
the text's cost.
"""

from __future__ import annotations

import array
import io
import operator
import zipfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any, overload

import numpy as np

from cocarry.errors import InvalidInputError


class Trace(Sequence[dict[str, Any]]):
    """Rows of the same columns, in order; ``columns`` is None until the first row."""

    __slots__ = ("_index", "_kept", "_kept_names", "_pick", "_rows", "columns")

    def __init__(self, columns: Sequence[str] | None = None, numbers: Sequence[str] = ()) -> None:
        """``numbers``: columns of numbers (floats, or ints and bools read as floats) that
        are also kept as doubles side by side, for :meth:`numbers` to read at once."""
        self.columns: tuple[str, ...] | None = None if columns is None else tuple(columns)
        self._rows: list[tuple[Any, ...]] = []
        self._index: dict[str, int] = {}
        self._kept_names = tuple(numbers)
        self._kept = array.array("d")
        self._pick: Any = None
        if self.columns is not None:
            self._index_columns()
        elif self._kept_names:
            raise ValueError("a trace keeps number columns only when its columns are given")

    def _index_columns(self) -> None:
        assert self.columns is not None
        if len(set(self.columns)) != len(self.columns):
            raise ValueError(f"a trace's columns must differ, got {self.columns}")
        self._index = {name: i for i, name in enumerate(self.columns)}
        if self._kept_names:
            places = [self._position(n) for n in self._kept_names]
            pick = operator.itemgetter(*places)
            self._pick = pick if len(places) > 1 else lambda values: (pick(values),)

    def append(self, row: Mapping[str, Any]) -> None:
        """Add a row given as a mapping with the trace's columns (the first sets them)."""
        if self.columns is None:
            self.columns = tuple(row)
            self._index_columns()
        elif tuple(row) != self.columns:
            raise ValueError(
                f"a row's columns differ from the trace's: {sorted(set(row) ^ set(self.columns))}"
                if set(row) != set(self.columns)
                else "a row's columns are in another order than the trace's"
            )
        self.append_values(tuple(row.values()))

    def append_values(self, values: tuple[Any, ...]) -> None:
        """Add a row given as its values, in the order of ``columns`` (already set)."""
        if self._pick is not None:
            kept = self._kept
            size = len(kept)
            try:
                kept.extend(self._pick(values))
            except TypeError:  # a row that is refused is not added, nor half of it kept
                del kept[size:]
                picked = dict(zip(self._kept_names, self._pick(values), strict=True))
                bad = {n: v for n, v in picked.items() if not isinstance(v, int | float)}
                raise TypeError(f"number columns of a trace row are not numbers: {bad}") from None
        self._rows.append(values)

    def numbers(self, *names: str) -> list[np.ndarray]:
        """Columns as arrays of doubles (``np.array(column, dtype=float)``'s values),
        from the doubles kept side by side where they are."""
        kept = self._kept_names
        if kept and all(n in kept for n in names):
            table = np.frombuffer(self._kept, dtype=np.float64).reshape(-1, len(kept))
            return [table[:, kept.index(n)].copy() for n in names]
        return [np.array(column, dtype=float) for column in self.columns_of(*names)]

    def values(self) -> list[tuple[Any, ...]]:
        """The rows as tuples of values, in the order of ``columns``."""
        return self._rows

    def column(self, name: str) -> list[Any]:
        """One column's values, tick by tick."""
        return list(map(operator.itemgetter(self._position(name)), self._rows))

    def columns_of(self, *names: str) -> list[list[Any]]:
        """Several columns' values (a list each, tick by tick)."""
        rows = self._rows
        return [list(map(operator.itemgetter(self._position(n)), rows)) for n in names]

    def _position(self, name: str) -> int:
        try:
            return self._index[name]
        except KeyError:
            raise KeyError(f"the trace has no column {name!r}") from None

    def _row(self, values: tuple[Any, ...]) -> dict[str, Any]:
        assert self.columns is not None
        return dict(zip(self.columns, values, strict=True))

    def __len__(self) -> int:
        return len(self._rows)

    @overload
    def __getitem__(self, i: int) -> dict[str, Any]: ...
    @overload
    def __getitem__(self, i: slice) -> list[dict[str, Any]]: ...
    def __getitem__(self, i: int | slice) -> dict[str, Any] | list[dict[str, Any]]:
        if isinstance(i, slice):
            return [self._row(v) for v in self._rows[i]]
        return self._row(self._rows[i])

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return map(self._row, self._rows)

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Trace):
            return (not self._rows and not other._rows) or (
                self.columns == other.columns and self._rows == other._rows
            )
        if isinstance(other, Sequence) and not isinstance(other, str | bytes):
            return len(other) == len(self) and all(a == b for a, b in zip(self, other, strict=True))
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"Trace({len(self)} rows of {len(self.columns or ())} columns)"


def column_array(values: Sequence[Any]) -> np.ndarray:
    """One column of a trace as an array: doubles where its values are numbers (integers
    where all are, booleans where all are flags), else text as ``trace.csv`` has it
    (``""`` for None)."""
    kinds = {_kind(t) for t in set(map(type, values))}
    if kinds == {"bool"}:
        return np.array(values, dtype=bool)
    if kinds == {"int"}:
        return np.array(values, dtype=np.int64)
    if kinds and kinds <= {"int", "float"}:
        return np.array(values, dtype=np.float64)
    if kinds == {"str"}:
        return np.array(values, dtype=str)
    return np.array(["" if v is None else str(v) for v in values], dtype=str)


def _kind(t: type) -> str:
    if issubclass(t, bool | np.bool_):
        return "bool"
    if issubclass(t, int | np.integer):
        return "int"
    if issubclass(t, float | np.floating):
        return "float"
    return "str" if issubclass(t, str) else "other"


def npz_bytes(trace: Trace) -> bytes:
    """The trace as ``trace.npz``: one array per column (:func:`column_array`), in the
    trace's order; a trace without rows keeps its columns, empty. numpy's archive as
    :func:`numpy.savez` writes it, except that the text columns are deflated: numpy keeps
    text at the longest value's width, four bytes a character, and an event column of
    empty rows was two thirds of the file (a stress run of 1029 episodes wrote 3.1 GB).
    :func:`numpy.load` reads either."""
    names = trace.columns or ()
    rows = trace.values()
    if rows:
        arrays = {n: column_array(c) for n, c in zip(names, zip(*rows, strict=True), strict=True)}
    else:
        arrays = {n: np.zeros(0) for n in names}
    buffer = io.BytesIO()
    with zipfile.ZipFile(buffer, "w") as archive:
        for name, values in arrays.items():
            array_bytes = io.BytesIO()
            np.lib.format.write_array(array_bytes, values, allow_pickle=False)
            text = values.dtype.kind == "U"  # fixed-width, mostly empty: deflated
            archive.writestr(
                zipfile.ZipInfo(f"{name}.npy", date_time=_ZIP_DATE),
                array_bytes.getvalue(),
                compress_type=zipfile.ZIP_DEFLATED if text else zipfile.ZIP_STORED,
                compresslevel=1 if text else None,
            )
    return buffer.getvalue()


# every member's date (numpy's own archives say when they were written): same trace, same bytes
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def read_npz(path: Path, names: Sequence[str] | None = None) -> dict[str, np.ndarray]:
    """The columns ``names`` (default: all, in the trace's order) of a ``trace.npz``;
    :class:`~cocarry.errors.InvalidInputError` naming the file when it cannot be read
    (cut short, not an archive, a column missing, or one that would need pickle)."""
    unreadable = (OSError, ValueError, EOFError, zipfile.BadZipFile)
    try:
        archive = np.load(path, allow_pickle=False)
    except unreadable as err:
        raise InvalidInputError(f"{path}: not a readable trace.npz ({err})") from None
    if not isinstance(archive, np.lib.npyio.NpzFile):
        raise InvalidInputError(f"{path}: not a trace.npz (one array, not an archive)")
    with archive:
        wanted = archive.files if names is None else list(names)
        lacking = [n for n in wanted if n not in archive.files]
        if lacking:
            raise InvalidInputError(f"{path}: the trace has no column {', '.join(lacking)}")
        try:
            return {n: archive[n] for n in wanted}
        except unreadable as err:
            raise InvalidInputError(f"{path}: not a readable trace.npz ({err})") from None
