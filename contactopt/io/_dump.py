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

Streaming
---------
The file is never held as Python strings. It is read in blocks of whole lines
(about :data:`BLOCK` bytes; lines end with ``\n`` or ``\r\n``): one pass
indexes the snapshots (byte offset and line number of every ``ITEM:
TIMESTEP``) and checks that the file is UTF-8 text; then only the picked
snapshot's nine header lines are decoded, and its rows are parsed block by
block into a preallocated ``(n, n_columns)`` float array. Per block the fields
of every line are counted with numpy on the bytes (runs of non-whitespace
after whitespace, per line) and the block is parsed by
``numpy.fromstring(block, sep=" ")``. A block that is not ASCII, fails to
parse, or parses to a NaN is parsed again line by line with Python's
``float``, which is what the error messages (and the exact set of accepted
spellings) come from. Memory: the data array (8 bytes per value, about half
the file size for 17-digit values) plus a few blocks. Measured on 972 972 rows
of 7 values (103 MiB): ``fromstring`` per block 2.4-2.8 s; ``numpy.loadtxt``
of the open binary file 9 s, and per block 8.8 s; the field count per block
adds 0.5 s (``benchmarks/read_dump.py`` times the whole reader).
"""

from __future__ import annotations

import warnings
from bisect import bisect_right
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import IO

import numpy as np
from numpy.typing import NDArray

from ..errors import FormatError

__all__ = ["DumpSnapshot", "read_dump", "dump_kind", "expand_columns"]

BLOCK = 1 << 20
"""Bytes read at a time (rounded to whole lines)."""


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


_PATTERN = b"ITEM: TIMESTEP"
_WHITESPACE = b" \t\n\r\x0b\x0c\x1c\x1d\x1e\x1f"
"""The ASCII characters ``str.split()`` splits on."""
_IS_WHITESPACE = np.zeros(256, dtype=bool)
_IS_WHITESPACE[list(_WHITESPACE)] = True


def _blocks(fh: IO[bytes], start: int, stop: int) -> Iterator[tuple[int, bytes]]:
    """Consecutive blocks of whole lines of ``fh`` from byte ``start`` (a line
    start) to ``stop``, each with its byte offset; only the last may end
    without a newline."""
    fh.seek(start)
    pos, carry = start, b""
    while pos < stop:
        data = fh.read(min(BLOCK, stop - pos))
        if not data:
            break
        pos += len(data)
        buf = carry + data if carry else data
        cut = len(buf) if pos >= stop else buf.rfind(b"\n") + 1
        carry = buf[cut:]
        if cut:
            yield pos - len(buf), buf[:cut]
    if carry:
        yield pos - len(carry), carry


def _index(fh: IO[bytes], size: int, path: Path) -> tuple[list[int], list[int], int]:
    """Byte offsets and 0-based line indices of the ``ITEM: TIMESTEP`` lines,
    and the number of newlines in the file; raises if the file is not UTF-8."""
    starts: list[int] = []
    lines: list[int] = []
    before = 0
    for off, block in _blocks(fh, 0, size):
        if not block.isascii():
            try:
                block.decode("utf-8")
            except UnicodeDecodeError:
                raise FormatError(f"{path}: not a text file; expected a LAMMPS/LIGGGHTS dump") from None
        hits = [0] if block.startswith(_PATTERN) else []
        k = block.find(b"\n" + _PATTERN)
        while k >= 0:
            hits.append(k + 1)
            k = block.find(b"\n" + _PATTERN, k + 1)
        last = 0
        for h in hits:
            before += block.count(b"\n", last, h)
            last = h
            starts.append(off + h)
            lines.append(before)
        before += block.count(b"\n", last)
    return starts, lines, before


def _lines_at(fh: IO[bytes], offset: int, count: int) -> tuple[list[str], int]:
    """Up to ``count`` lines from byte ``offset`` (decoded, without their line
    ends; fewer at the end of the file), and the byte offset after them."""
    fh.seek(offset)
    out = []
    for _ in range(count):
        raw = fh.readline()
        if not raw:
            break
        raw = raw[:-1] if raw.endswith(b"\n") else raw
        out.append((raw[:-1] if raw.endswith(b"\r") else raw).decode("utf-8"))
    return out, fh.tell()


def _rstrip(fh: IO[bytes], lo: int, hi: int) -> int:
    """Byte offset just after the last non-whitespace character in ``[lo, hi)``
    (``lo`` if none): where ``str.strip`` would leave the text's last line.
    Trailing lines of non-ASCII whitespace (e.g. no-break spaces) are whitespace too."""
    p = hi
    while p > lo:
        w = min(1 << 16, p - lo)
        fh.seek(p - w)
        window = fh.read(w)
        kept = len(window.rstrip(_WHITESPACE))
        if not kept:
            p -= w
            continue
        line = window[window.rfind(b"\n", 0, kept) + 1:kept]
        if line.isascii() or line.decode("utf-8", errors="replace").strip():
            return p - w + kept
        p = p - w + kept - len(line)
    return lo


def _count_newlines(fh: IO[bytes], lo: int, hi: int) -> int:
    fh.seek(lo)
    n, p = 0, lo
    while p < hi:
        chunk = fh.read(min(BLOCK, hi - p))
        if not chunk:
            break
        n += chunk.count(b"\n")
        p += len(chunk)
    return n


def _field_counts(block: bytes) -> NDArray[np.int64]:
    """Whitespace-separated fields of each line of an ASCII block (numpy on the bytes)."""
    b = np.frombuffer(block, dtype=np.uint8)
    sep = _IS_WHITESPACE[b]
    after_sep = np.empty(b.size, dtype=bool)
    after_sep[0] = True
    after_sep[1:] = sep[:-1]
    field_starts = np.flatnonzero(after_sep & ~sep)
    ends = np.flatnonzero(b == 10)
    if b[-1] != 10:
        ends = np.append(ends, b.size)
    return np.diff(np.searchsorted(field_starts, ends), prepend=0)


def _text_lines(block: bytes) -> list[str]:
    lines = block.decode("utf-8").split("\n")
    if block.endswith(b"\n"):
        lines.pop()
    return lines


def _parse_fast(block: bytes, m: int, n_columns: int) -> NDArray[np.float64] | None:
    """The block's values by ``numpy.fromstring``, or None where that parse
    cannot be trusted to equal Python's ``float`` (a failure, a count off, a NaN)."""
    with warnings.catch_warnings():
        # numpy warns (DeprecationWarning) and returns a partial array on unparsable text: treat as failure
        warnings.simplefilter("error", DeprecationWarning)
        try:
            vals = np.fromstring(block, sep=" ")
        except (ValueError, DeprecationWarning):
            return None
    if vals.size != m * n_columns or np.isnan(vals).any():
        return None
    return vals.reshape(m, n_columns)


def _parse_lines(block: bytes, n_columns: int) -> tuple[NDArray[np.float64], tuple[int, int, str] | None]:
    """The block's values by Python's ``float``, and the first field that is not
    a number as (row in the block, column, field), or None."""
    lines = _text_lines(block)
    vals = np.empty((len(lines), n_columns))
    for r, line in enumerate(lines):
        for c, v in enumerate(line.split()):
            try:
                vals[r, c] = float(v)
            except ValueError:
                return vals, (r, c, v)
    return vals, None


def _expect(head: list[str], i: int, k: int, prefix: str, path: Path) -> str:
    """Header line ``i`` of the snapshot starting at 0-based file line ``k``, which must start with ``prefix``."""
    if i >= len(head):
        raise FormatError(f"{path}: line {k + i + 1}: file ends where '{prefix}' was expected (truncated file?)")
    if not head[i].startswith(prefix):
        raise FormatError(f"{path}: line {k + i + 1}: expected '{prefix}', got {head[i][:60]!r}")
    return head[i]


def _int(head: list[str], i: int, k: int, what: str, path: Path) -> int:
    if i >= len(head):
        raise FormatError(f"{path}: line {k + i + 1}: file ends where {what} was expected (truncated file?)")
    try:
        return int(head[i].split()[0])
    except (ValueError, IndexError):
        raise FormatError(f"{path}: line {k + i + 1}: expected {what} (an integer), got {head[i][:60]!r}") from None


def read_dump(path: Path, timestep: int | None = None) -> DumpSnapshot:
    """Parse the snapshot ``timestep`` (default: the last) of a dump file.

    The file is streamed (module docstring): the memory is the returned
    array plus a few blocks of :data:`BLOCK` bytes, whatever the file size.

    Raises
    ------
    FormatError
        Not a dump, truncated, a missing or malformed header item, a row with
        the wrong number of fields, a non-number or a NaN; triclinic boxes
        (not supported); ``timestep`` absent from the file.
    """
    try:
        fh = open(path, "rb")
    except FileNotFoundError:
        raise FormatError(f"{path}: no such file") from None
    with fh:
        return _read(fh, path, timestep)


def _read(fh: IO[bytes], path: Path, timestep: int | None) -> DumpSnapshot:
    """:func:`read_dump` on the open file."""
    size = fh.seek(0, 2)
    starts, start_lines, n_newlines = _index(fh, size, path)
    if not starts or starts[0] != 0:
        raise FormatError(f"{path}: line 1: expected 'ITEM: TIMESTEP'; not a LAMMPS/LIGGGHTS text dump")
    steps = [_int(_lines_at(fh, off, 2)[0], 1, k, "the timestep", path) for off, k in zip(starts, start_lines)]
    if timestep is None:
        pick = len(starts) - 1
    elif timestep in steps:
        pick = steps.index(timestep)
    else:
        raise FormatError(f"{path}: timestep {timestep} is not in the file; it holds timesteps {steps}")
    k = start_lines[pick]
    head, row_start = _lines_at(fh, starts[pick], 9)
    count_line = _expect(head, 2, k, "ITEM: NUMBER OF", path)
    n = _int(head, 3, k, "the number of rows", path)
    box = _expect(head, 4, k, "ITEM: BOX BOUNDS", path)
    flags = box.split()[3:]
    if flags[:3] == ["xy", "xz", "yz"] or len(flags) not in (0, 3):
        raise FormatError(f"{path}: line {k + 5}: triclinic or malformed box {box!r}; "
                          "expected 'ITEM: BOX BOUNDS' with three boundary flags (orthogonal box)")
    bounds = np.zeros((3, 2))
    for a in range(3):
        if 5 + a >= len(head):
            raise FormatError(f"{path}: line {k + 6 + a}: file ends inside the box bounds (truncated file?)")
        try:
            vals = [float(v) for v in head[5 + a].split()]
        except ValueError:
            vals = []
        if len(vals) != 2:
            raise FormatError(f"{path}: line {k + 6 + a}: expected two box bounds (lo hi), got {head[5 + a]!r}")
        bounds[a] = vals
    header = _expect(head, 8, k, "ITEM: ATOMS" if "ATOMS" in count_line else "ITEM: ENTRIES", path)
    kind = header.split()[1]
    columns = header.split()[2:]
    if not columns:
        raise FormatError(f"{path}: line {k + 9}: the '{header.strip()}' header names no columns")
    if len(set(columns)) != len(columns):
        dup = next(c for c in columns if columns.count(c) > 1)
        raise FormatError(f"{path}: line {k + 9}: column {dup!r} appears twice in the header")
    first = k + 9  # 0-based file line of the first row
    last = pick + 1 == len(starts)
    end, end_line = (size, n_newlines) if last else (starts[pick + 1], start_lines[pick + 1])
    data_end = _rstrip(fh, row_start, end)  # trailing blank lines are not rows
    n_rows = end_line - _count_newlines(fh, data_end, end) - first + 1 if data_end > row_start else 0
    if n_rows != n:
        where = "ends" if last else "has the next snapshot"
        raise FormatError(
            f"{path}: timestep {steps[pick]} declares {n} rows (line {k + 4}) but the file {where} after "
            f"{n_rows} rows (line {first + n_rows}); truncated file?"
        )
    data, offsets, block_rows = _rows(fh, path, row_start, data_end, n, columns, first)
    bad = ~np.isfinite(data)
    n_bad = int(np.count_nonzero(bad))
    if n_bad:
        r, c = divmod(int(np.argmax(bad)), len(columns))
        b = bisect_right(block_rows, r) - 1
        stop = offsets[b + 1] if b + 1 < len(offsets) else data_end
        fh.seek(offsets[b])
        field = _text_lines(fh.read(stop - offsets[b]))[r - block_rows[b]].split()[c]
        raise FormatError(f"{path}: line {first + r + 1}, column {columns[c]!r}: value {field!r}; "
                          f"expected a finite number ({n_bad} non-finite value(s) in the snapshot)")
    return DumpSnapshot(path, steps[pick], kind, bounds[:, 0], bounds[:, 1],
                        tuple(flags) if flags else ("pp", "pp", "pp"), columns, data, first + 1, steps)


def _rows(fh: IO[bytes], path: Path, start: int, stop: int, n: int, columns: list[str],
          first: int) -> tuple[NDArray[np.float64], list[int], list[int]]:
    """The ``(n, n_columns)`` values of the rows in bytes ``[start, stop)``, the
    byte offset of each block and its first row.

    Every row is checked for its number of fields before the first non-number
    is reported, as a whole-file parse would.
    """
    n_columns = len(columns)
    data = np.empty((n, n_columns))
    offsets: list[int] = []
    block_rows: list[int] = []
    r0 = 0
    not_number: tuple[int, int, str] | None = None
    for off, block in _blocks(fh, start, stop):
        offsets.append(off)
        block_rows.append(r0)
        m = block.count(b"\n") + (not block.endswith(b"\n"))
        ascii_ = block.isascii()
        counts = _field_counts(block) if ascii_ else np.array([len(t.split()) for t in _text_lines(block)])
        wrong = np.flatnonzero(counts != n_columns)
        if wrong.size:
            r = int(wrong[0])
            raise FormatError(f"{path}: line {first + r0 + r + 1}: {int(counts[r])} fields, expected {n_columns} "
                              f"(columns {' '.join(columns)})")
        if not_number is None:
            vals = _parse_fast(block, m, n_columns) if ascii_ else None
            if vals is None:
                vals, bad = _parse_lines(block, n_columns)
                if bad is not None:
                    not_number = (r0 + bad[0], bad[1], bad[2])
            data[r0:r0 + m] = vals
        r0 += m
    if not_number is not None:
        r, c, v = not_number
        raise FormatError(f"{path}: line {first + r + 1}, column {columns[c]!r}: {v!r} is not a number")
    return data, offsets, block_rows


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
