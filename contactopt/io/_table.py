"""Comma-separated tables with a header line (the CSV-based formats).

:func:`read_table` checks the header against the columns a format requires
and allows, then parses every row: a row with the wrong number of fields or a
last line without a line end (a truncated file ends mid-row), a non-number in
a numeric column, or a NaN is a
:class:`~contactopt.errors.FormatError` naming the file, the line and the
column. Lines starting with ``#`` are comments.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import FormatError

__all__ = ["Table", "read_table", "csv_header"]


@dataclass(frozen=True)
class Table:
    """A parsed table: numeric columns as float arrays, text columns as lists."""

    path: Path
    columns: list[str]
    numbers: dict[str, NDArray[np.float64]]
    text: dict[str, list[str]]
    lines: NDArray[np.int64]
    comments: list[str]

    def __len__(self) -> int:
        return int(self.lines.shape[0])

    def has(self, name: str) -> bool:
        return name in self.numbers or name in self.text

    def get(self, name: str) -> NDArray[np.float64]:
        return self.numbers[name]

    def ints(self, name: str) -> NDArray[np.int64]:
        """An integer column (ids); a non-integer value is an error naming its line."""
        vals = self.numbers[name]
        out = vals.astype(np.int64)
        bad = np.flatnonzero(out != vals)
        if bad.size:
            raise FormatError(f"{self.path}: line {int(self.lines[bad[0]])}, column {name!r}: {float(vals[bad[0]])!r} is "
                              "not an integer")
        return out


def csv_header(head: str) -> list[str]:
    """Column names of the first non-comment line of ``head``."""
    for line in head.splitlines():
        if line.strip() and not line.startswith("#"):
            return [c.strip() for c in line.split(",")]
    return []


def read_table(path: Path, required: Iterable[str], optional: Iterable[str] = (),
               text: Iterable[str] = (), what: str = "table") -> Table:
    """Read a CSV table whose header holds ``required`` and maybe ``optional`` columns.

    Parameters
    ----------
    path : Path
    required, optional : iterables of str
        Columns that must / may appear; any other column is an error.
    text : iterable of str
        Columns kept as strings (all others must be numbers).
    what : str
        What the table is, for messages ("particle table"...).
    """
    req, opt, txt = list(required), set(optional), set(text)
    try:
        whole = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FormatError(f"{path}: no such file") from None
    except UnicodeDecodeError:
        raise FormatError(f"{path}: not a text file; expected a CSV {what}") from None
    raw = whole.splitlines()
    if whole and not whole.endswith("\n"):
        raise FormatError(f"{path}: line {len(raw)}: the last line has no line end, so the file is truncated "
                          "(tables are written line by line; add a final newline if the file is complete)")
    comments: list[str] = []
    k = 0
    while k < len(raw) and (not raw[k].strip() or raw[k].startswith("#")):
        if raw[k].startswith("#"):
            comments.append(raw[k][1:].strip())
        k += 1
    if k == len(raw):
        raise FormatError(f"{path}: empty file; expected a CSV {what} with header {','.join(req)}")
    columns = [c.strip() for c in raw[k].split(",")]
    header_line = k + 1
    missing = [c for c in req if c not in columns]
    if missing:
        raise FormatError(f"{path}: line {header_line}: missing column(s) {missing} in the {what}; expected "
                          f"{','.join(req)} (optional: {','.join(sorted(opt)) or 'none'}), got {','.join(columns)}")
    unknown = [c for c in columns if c not in req and c not in opt]
    if unknown:
        raise FormatError(f"{path}: line {header_line}: unknown column {unknown[0]!r} in the {what}; expected "
                          f"{','.join(req)} and optionally {','.join(sorted(opt)) or 'nothing else'}")
    if len(set(columns)) != len(columns):
        dup = next(c for c in columns if columns.count(c) > 1)
        raise FormatError(f"{path}: line {header_line}: column {dup!r} appears twice")
    rows: list[list[str]] = []
    lines: list[int] = []
    for n, line in enumerate(raw[k + 1:], start=k + 2):
        if not line.strip() or line.startswith("#"):
            continue
        fields = [f.strip() for f in line.split(",")]
        if len(fields) != len(columns):
            raise FormatError(f"{path}: line {n}: {len(fields)} fields, expected {len(columns)} ({','.join(columns)})"
                              f"{'; the file is truncated' if n == len(raw) else ''}")
        rows.append(fields)
        lines.append(n)
    numbers: dict[str, NDArray[np.float64]] = {}
    strings: dict[str, list[str]] = {}
    for c, name in enumerate(columns):
        col = [r[c] for r in rows]
        if name in txt:
            strings[name] = col
            continue
        try:
            arr = np.array(col, dtype=float)
        except ValueError:
            for r, v in enumerate(col):
                try:
                    float(v)
                except ValueError:
                    raise FormatError(f"{path}: line {lines[r]}, column {name!r}: {v!r} is not a number") from None
            raise
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise FormatError(f"{path}: line {lines[bad[0]]}, column {name!r}: value {col[bad[0]]!r}; expected a "
                              f"finite number ({bad.size} non-finite value(s) in this column)")
        numbers[name] = arr
    return Table(path, columns, numbers, strings, np.array(lines, dtype=np.int64), comments)
