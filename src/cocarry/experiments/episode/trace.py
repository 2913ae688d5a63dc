"""An episode's trace: one row per control tick, kept as tuples under one set of columns.

Rows read as dicts (``trace[i]``, iterating), as they did when they were stored as
dicts; a column or several are read without making any (:meth:`Trace.column`,
:meth:`Trace.columns`). A tuple of a tick's values is a third of a dict of them, and the
episode makes one a tick.
"""

from __future__ import annotations

import array
import operator
from collections.abc import Iterator, Mapping, Sequence
from typing import Any, overload

import numpy as np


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
