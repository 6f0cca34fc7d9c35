"""Text dumps of LAMMPS and LIGGGHTS (``dump custom`` atoms, ``dump local`` entries).

A dump file is a sequence of snapshots::

    ITEM: TIMESTEP
    <step>
    ITEM: NUMBER OF ATOMS          (or: NUMBER OF ENTRIES)
    <n>
    ITEM: BOX BOUNDS pp pp pp      (boundary flags per direction)
    <xlo> <xhi>
    <ylo> <yhi>
    <zlo> <zhi>
    ITEM: ATOMS id x y ...         (or: ENTRIES c_a[1] c_b ...)
    <n rows>

Column names come from the last header line, never from positions.
:func:`read_dump` indexes the snapshots and parses the rows of the one asked
for (the last by default), checking the row count, the number of fields per
row, that every field is a number, and that none is NaN -- each failure names
the file and the line.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import FormatError

__all__ = ["DumpSnapshot", "read_dump", "dump_kind", "expand_columns"]


@dataclass(frozen=True)
class DumpSnapshot:
    """One snapshot of a dump file.

    Attributes
    ----------
    path : Path
    timestep : int
    kind : str
        ``"ATOMS"`` or ``"ENTRIES"``.
    lo, hi : (3,) arrays
        Box bounds.
    boundary : tuple of str
        LAMMPS boundary flags per direction (``"pp"`` periodic, ``"ff"``,
        ``"ss"``, ``"mm"``, or mixed such as ``"fs"``).
    columns : list of str
        Column names of the header.
    data : (n, n_columns) float array
    first_line : int
        1-based line number of the first row (for messages).
    timesteps : list of int
        Every timestep in the file.
    """

    path: Path
    timestep: int
    kind: str
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    boundary: tuple[str, ...]
    columns: list[str]
    data: NDArray[np.float64]
    first_line: int
    timesteps: list[int]

    @property
    def periodic(self) -> NDArray[np.bool_]:
        return np.array([b == "pp" for b in self.boundary])

    def column(self, name: str) -> NDArray[np.float64]:
        return self.data[:, self.columns.index(name)]

    def line_of(self, row: int) -> int:
        """1-based line number of data row ``row``."""
        return self.first_line + row


def dump_kind(head: str) -> str | None:
    """``"ATOMS"`` / ``"ENTRIES"`` if ``head`` (start of a file) is a dump, else None."""
    if not head.startswith("ITEM: TIMESTEP"):
        return None
    for line in head.splitlines():
        if line.startswith("ITEM: ATOMS"):
            return "ATOMS"
        if line.startswith("ITEM: ENTRIES"):
            return "ENTRIES"
    return "ATOMS" if "NUMBER OF ATOMS" in head else ("ENTRIES" if "NUMBER OF ENTRIES" in head else None)


def _expect(lines: list[str], k: int, prefix: str, path: Path) -> str:
    if k >= len(lines):
        raise FormatError(f"{path}: line {k + 1}: file ends where '{prefix}' was expected (truncated file?)")
    if not lines[k].startswith(prefix):
        raise FormatError(f"{path}: line {k + 1}: expected '{prefix}', got {lines[k][:60]!r}")
    return lines[k]


def _int(lines: list[str], k: int, what: str, path: Path) -> int:
    if k >= len(lines):
        raise FormatError(f"{path}: line {k + 1}: file ends where {what} was expected (truncated file?)")
    try:
        return int(lines[k].split()[0])
    except (ValueError, IndexError):
        raise FormatError(f"{path}: line {k + 1}: expected {what} (an integer), got {lines[k][:60]!r}") from None


def read_dump(path: Path, timestep: int | None = None) -> DumpSnapshot:
    """Parse the snapshot ``timestep`` (default: the last) of a dump file.

    Raises
    ------
    FormatError
        Not a dump, truncated, a missing or malformed header item, a row with
        the wrong number of fields, a non-number or a NaN; triclinic boxes
        (not supported); ``timestep`` absent from the file.
    """
    try:
        lines = path.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise FormatError(f"{path}: no such file") from None
    except UnicodeDecodeError:
        raise FormatError(f"{path}: not a text file; expected a LAMMPS/LIGGGHTS dump") from None
    starts = [k for k, line in enumerate(lines) if line.startswith("ITEM: TIMESTEP")]
    if not starts or starts[0] != 0:
        raise FormatError(f"{path}: line 1: expected 'ITEM: TIMESTEP'; not a LAMMPS/LIGGGHTS text dump")
    steps = [_int(lines, k + 1, "the timestep", path) for k in starts]
    if timestep is None:
        pick = len(starts) - 1
    elif timestep in steps:
        pick = steps.index(timestep)
    else:
        raise FormatError(f"{path}: timestep {timestep} is not in the file; it holds timesteps {steps}")
    k = starts[pick]
    count_line = _expect(lines, k + 2, "ITEM: NUMBER OF", path)
    n = _int(lines, k + 3, "the number of rows", path)
    box = _expect(lines, k + 4, "ITEM: BOX BOUNDS", path)
    flags = box.split()[3:]
    if flags[:3] == ["xy", "xz", "yz"] or len(flags) not in (0, 3):
        raise FormatError(f"{path}: line {k + 5}: triclinic or malformed box {box!r}; "
                          "expected 'ITEM: BOX BOUNDS' with three boundary flags (orthogonal box)")
    bounds = np.zeros((3, 2))
    for a in range(3):
        row = k + 5 + a
        if row >= len(lines):
            raise FormatError(f"{path}: line {row + 1}: file ends inside the box bounds (truncated file?)")
        try:
            vals = [float(v) for v in lines[row].split()]
        except ValueError:
            vals = []
        if len(vals) != 2:
            raise FormatError(f"{path}: line {row + 1}: expected two box bounds (lo hi), got {lines[row]!r}")
        bounds[a] = vals
    head = _expect(lines, k + 8, "ITEM: ATOMS" if "ATOMS" in count_line else "ITEM: ENTRIES", path)
    kind = head.split()[1]
    columns = head.split()[2:]
    if not columns:
        raise FormatError(f"{path}: line {k + 9}: the '{head.strip()}' header names no columns")
    if len(set(columns)) != len(columns):
        dup = next(c for c in columns if columns.count(c) > 1)
        raise FormatError(f"{path}: line {k + 9}: column {dup!r} appears twice in the header")
    first = k + 9
    end = starts[pick + 1] if pick + 1 < len(starts) else len(lines)
    rows = lines[first:end]
    while rows and not rows[-1].strip():
        rows.pop()
    if len(rows) != n:
        where = "ends" if pick + 1 == len(starts) else "has the next snapshot"
        raise FormatError(
            f"{path}: timestep {steps[pick]} declares {n} rows (line {k + 4}) but the file {where} after "
            f"{len(rows)} rows (line {first + len(rows)}); truncated file?"
        )
    fields = [r.split() for r in rows]
    for r, f in enumerate(fields):
        if len(f) != len(columns):
            raise FormatError(f"{path}: line {first + r + 1}: {len(f)} fields, expected {len(columns)} "
                              f"(columns {' '.join(columns)})")
    try:
        data = np.array(fields, dtype=float).reshape(n, len(columns))
    except ValueError:
        for r, f in enumerate(fields):
            for c, v in enumerate(f):
                try:
                    float(v)
                except ValueError:
                    raise FormatError(f"{path}: line {first + r + 1}, column {columns[c]!r}: {v!r} is not a "
                                      "number") from None
        raise
    bad = np.argwhere(~np.isfinite(data))
    if bad.size:
        r, c = (int(v) for v in bad[0])
        raise FormatError(f"{path}: line {first + r + 1}, column {columns[c]!r}: value {fields[r][c]!r}; "
                          f"expected a finite number ({len(bad)} non-finite value(s) in the snapshot)")
    return DumpSnapshot(path, steps[pick], kind, bounds[:, 0], bounds[:, 1],
                        tuple(flags) if flags else ("pp", "pp", "pp"), columns, data, first + 1, steps)


def expand_columns(columns: list[str], computes: dict[str, str], direct: set[str], path: Path,
                   line: int, ignore: tuple[str, ...] = ()) -> dict[str, int]:
    """Map quantity names to column indices of a local dump.

    A column ``c_ID[k]`` is the k-th value of compute ``ID`` (``c_ID`` its
    only value); ``computes[ID]`` lists the compute's keywords, each expanded
    to its values (e.g. ``"pos"`` -> ``x1 y1 z1 x2 y2 z2``) by the caller
    beforehand. Columns whose name is itself a known quantity (``direct``) map
    to themselves. Anything else is an error unless listed in ``ignore``.
    """
    out: dict[str, int] = {}
    for c, name in enumerate(columns):
        if name in ignore:
            continue
        quantity: str | None = None
        if name in direct:
            quantity = name
        elif name.startswith("c_"):
            cid, _, rest = name[2:].partition("[")
            if cid in computes:
                values = computes[cid].split()
                idx = int(rest.rstrip("]")) if rest else 1
                if not 1 <= idx <= len(values):
                    raise FormatError(f"{path}: line {line}: column {name!r} is value {idx} of compute {cid!r}, "
                                      f"which has {len(values)} values ({computes[cid]!r})")
                quantity = values[idx - 1]
        if quantity is None:
            raise FormatError(
                f"{path}: line {line}: unknown column {name!r}; expected one of {sorted(direct)} or c_ID[k] of "
                f"a compute described by computes= (known: {computes}); pass ignore_columns=({name!r},) to skip it"
            )
        if quantity in out:
            raise FormatError(f"{path}: line {line}: quantity {quantity!r} is given by two columns")
        out[quantity] = c
    return out
