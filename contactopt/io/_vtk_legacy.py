"""Legacy ASCII VTK files (``# vtk DataFile Version x.y``): a small parser.

Reads the ``POLYDATA`` and ``UNSTRUCTURED_GRID`` datasets that simple
writers produce (YADE's ``export.VTKExporter``, contactopt's own
:func:`contactopt.io.vtk.write_vtk`, ParaView's "Save Data" as ASCII):

.. code-block:: text

    # vtk DataFile Version 3.0
    a title line
    ASCII
    DATASET POLYDATA                      (or UNSTRUCTURED_GRID)
    POINTS n type                         3 n values
    VERTICES | LINES | POLYGONS | TRIANGLE_STRIPS  n size
                                          n rows "k p_1 .. p_k", size = sum (k + 1)
    CELLS n size                          (UNSTRUCTURED_GRID) same rows
    CELL_TYPES n                          n integers
    POINT_DATA n | CELL_DATA n            then attribute arrays of n tuples:
      SCALARS name type [n_comp]          optional "LOOKUP_TABLE name" line, n n_comp values
      VECTORS | NORMALS name type         3 n values
      TENSORS name type                   9 n values (row by row)
      COLOR_SCALARS name n_comp           n n_comp values
      TEXTURE_COORDINATES name dim type   n dim values
      FIELD name n_arrays                 per array "name n_comp n_tuples type", then the values
      LOOKUP_TABLE name size              4 size values (a colour table, not per tuple)

Values are free format (any line breaks, blank lines ignored); a keyword
starts a new line and is case-insensitive. VTK 5.x cell blocks (``LINES
n_offsets n_conn`` followed by ``OFFSETS type`` and ``CONNECTIVITY type``
arrays) and ``METADATA`` blocks (skipped to the next blank line) are read too.

Errors are :class:`~contactopt.errors.FormatError` naming the file, the line
and what was expected: a ``BINARY`` file (only ASCII legacy files are read),
a truncated array (fewer values than its header declares before the next
keyword or the end of the file), counts that do not match (``POINT_DATA``
against ``POINTS``, ``CELL_DATA`` against the cells, a cell block's size
against its rows, ``CELL_TYPES`` against ``CELLS``), point indices out of
range, non-numbers and non-finite values (NaN, inf).

Every array keeps, per tuple, the line of its first value, so that readers
built on this module can name the line of any bad item.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from ..errors import FormatError
from ._files import PathLike

__all__ = ["DataArray", "Cells", "LegacyVTK", "read_legacy_vtk", "legacy_header", "keyword_lines"]

CELL_KEYWORDS = ("VERTICES", "LINES", "POLYGONS", "TRIANGLE_STRIPS", "CELLS")
ATTRIBUTE_KEYWORDS = ("SCALARS", "VECTORS", "NORMALS", "TENSORS", "FIELD", "COLOR_SCALARS", "TEXTURE_COORDINATES",
                      "LOOKUP_TABLE")
KEYWORDS = frozenset(("DATASET", "POINTS", "CELL_TYPES", "POINT_DATA", "CELL_DATA", "METADATA", "OFFSETS",
                      "CONNECTIVITY") + CELL_KEYWORDS + ATTRIBUTE_KEYWORDS)
DATASETS = ("POLYDATA", "UNSTRUCTURED_GRID")

_HEADER = re.compile(r"#\s*vtk\s+DataFile\s+Version\s+(\S+)", re.IGNORECASE)
_KEYWORD_LINE = re.compile(rb"^[ \t]*(" + b"|".join(k.encode() for k in sorted(KEYWORDS)) + rb")\b[^\n]*",
                           re.IGNORECASE | re.MULTILINE)


@dataclass(frozen=True)
class DataArray:
    """One attribute array of a ``POINT_DATA`` or ``CELL_DATA`` section.

    Attributes
    ----------
    name : str
    kind : str
        ``SCALARS``, ``VECTORS``, ``NORMALS``, ``TENSORS``, ``COLOR_SCALARS``,
        ``TEXTURE_COORDINATES`` or ``FIELD`` (an array of a field).
    dtype : str
        The VTK data type named in the header (``double``, ``int``, ...).
    values : (n, n_comp) float
        Tensors have 9 components, row by row.
    lines : (n,) int
        Line of each tuple's first value.
    line : int
        Line of the array's header.
    """

    name: str
    kind: str
    dtype: str
    values: NDArray[np.float64]
    lines: NDArray[np.int64]
    line: int

    @property
    def n_components(self) -> int:
        return int(self.values.shape[1])

    def ints(self, path: PathLike) -> NDArray[np.int64]:
        """The first component as integers (ids, flags); a non-integer value is
        an error naming ``path`` and its line."""
        vals = self.values[:, 0]
        out = vals.astype(np.int64)
        bad = np.flatnonzero(out != vals)
        if bad.size:
            raise FormatError(f"{path}: line {int(self.lines[bad[0]])}, array {self.name!r}: {float(vals[bad[0]])!r} "
                              "is not an integer")
        return out


@dataclass(frozen=True)
class Cells:
    """A cell block: cell ``k`` joins points ``connectivity[offsets[k]:offsets[k+1]]``.

    Attributes
    ----------
    keyword : str
        ``VERTICES``, ``LINES``, ``POLYGONS``, ``TRIANGLE_STRIPS`` or ``CELLS``.
    offsets : (n + 1,) int
    connectivity : (offsets[-1],) int
    lines : (n,) int
        Line of each cell's row.
    line : int
        Line of the block's header.
    """

    keyword: str
    offsets: NDArray[np.int64]
    connectivity: NDArray[np.int64]
    lines: NDArray[np.int64]
    line: int

    def __len__(self) -> int:
        return int(self.offsets.shape[0] - 1)

    @property
    def sizes(self) -> NDArray[np.int64]:
        """Number of points of each cell."""
        return np.diff(self.offsets)


@dataclass(frozen=True)
class LegacyVTK:
    """A parsed legacy ASCII VTK file (module docstring).

    Attributes
    ----------
    path : Path
    version : str
        From the first line (``3.0`` or YADE's ``3.0.``).
    title : str
        The second line.
    dataset : str
        ``POLYDATA`` or ``UNSTRUCTURED_GRID``.
    points : (n_points, 3) float
    point_lines : (n_points,) int
        Line of each point.
    points_line : int
        Line of the ``POINTS`` header.
    cells : dict of str to Cells
        The cell blocks by keyword, in file order.
    cell_types : (n_cells,) int or None
        ``CELL_TYPES`` of an unstructured grid.
    point_data, cell_data : dict of str to DataArray
        The attribute arrays by name, in file order (arrays of ``FIELD``
        sections included).
    lookup_tables : dict of str to (size, 4) float
        Colour tables of ``LOOKUP_TABLE name size`` sections.
    """

    path: Path
    version: str
    title: str
    dataset: str
    points: NDArray[np.float64]
    point_lines: NDArray[np.int64]
    points_line: int
    cells: dict[str, Cells] = field(default_factory=dict)
    cell_types: NDArray[np.int64] | None = None
    point_data: dict[str, DataArray] = field(default_factory=dict)
    cell_data: dict[str, DataArray] = field(default_factory=dict)
    lookup_tables: dict[str, NDArray[np.float64]] = field(default_factory=dict)

    @property
    def n_points(self) -> int:
        return int(self.points.shape[0])

    @property
    def n_cells(self) -> int:
        return sum(len(c) for c in self.cells.values())


def legacy_header(head: str) -> tuple[str, str, str, str] | None:
    """``(version, title, ASCII|BINARY, dataset)`` from the start of a file, or
    None when it is not a legacy VTK file. Blank lines before ``DATASET`` are
    allowed (YADE writes one)."""
    lines = head.split("\n")
    if len(lines) < 3:
        return None
    m = _HEADER.match(lines[0].strip())
    if m is None:
        return None
    mode = lines[2].strip().upper()
    dataset = ""
    for line in lines[3:]:
        toks = line.split()
        if toks:
            if toks[0].upper() == "DATASET" and len(toks) > 1:
                dataset = toks[1].upper()
            break
    return m.group(1), lines[1].strip(), mode, dataset


def keyword_lines(path: PathLike) -> list[list[str]]:
    """The tokens of every keyword line of the file (``POINTS 200 double``,
    ``SCALARS radius double 1``, ...), found without parsing the values; for
    recognising a file by its arrays' names."""
    with open(path, "rb") as fh:
        data = fh.read()
    return [m.group(0).decode("utf-8", errors="replace").split() for m in _KEYWORD_LINE.finditer(data)]


class _Reader:
    """Lines of the file with a cursor; values are read across line breaks."""

    def __init__(self, path: Path, text: str) -> None:
        self.path = path
        self.lines = text.splitlines()
        self.k = 0  # index of the next line to read

    def fail(self, line: int, msg: str) -> FormatError:
        return FormatError(f"{self.path}: line {line}: {msg}")

    def peek(self) -> tuple[int, list[str]] | None:
        """Next non-blank line (1-based number, tokens), without consuming it."""
        k = self.k
        while k < len(self.lines):
            toks = self.lines[k].split()
            if toks:
                return k + 1, toks
            k += 1
        return None

    def keyword(self) -> tuple[int, list[str]] | None:
        """Consume and return the next non-blank line."""
        nxt = self.peek()
        if nxt is not None:
            self.k = nxt[0]
        return nxt

    def values(self, count: int, what: str, header: int) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
        """``count`` numbers and the line of each, for the array ``what`` declared on line ``header``."""
        tokens: list[str] = []
        numbers: list[int] = []
        per_line: list[int] = []
        while len(tokens) < count:
            if self.k >= len(self.lines):
                raise self.fail(header, f"{what}: expected {count} values, the file ends after {len(tokens)} "
                                        "(truncated file?)")
            toks = self.lines[self.k].split()
            if toks and toks[0].upper() in KEYWORDS:
                raise self.fail(header, f"{what}: expected {count} values, found only {len(tokens)} before "
                                        f"{toks[0]} on line {self.k + 1} (truncated array or wrong count?)")
            self.k += 1
            if not toks:
                continue
            if len(tokens) + len(toks) > count:
                raise self.fail(self.k, f"{what}: more values than the {count} declared on line {header}")
            tokens.extend(toks)
            numbers.append(self.k)
            per_line.append(len(toks))
        value_lines = np.repeat(np.asarray(numbers, dtype=np.int64), per_line)
        try:
            vals = np.array(tokens, dtype=float)
        except ValueError:
            for tok, ln in zip(tokens, value_lines):
                try:
                    float(tok)
                except ValueError:
                    raise self.fail(int(ln), f"{what}: {tok!r} is not a number") from None
            raise
        bad = np.flatnonzero(~np.isfinite(vals))
        if bad.size:
            raise self.fail(int(value_lines[bad[0]]), f"{what}: non-finite value {tokens[bad[0]]!r}; expected finite "
                                                      f"numbers ({bad.size} non-finite value(s) in the array)")
        return vals, value_lines

    def integers(self, count: int, what: str, header: int) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
        vals, lines = self.values(count, what, header)
        ints = vals.astype(np.int64)
        bad = np.flatnonzero(ints != vals)
        if bad.size:
            raise self.fail(int(lines[bad[0]]), f"{what}: {vals[bad[0]]!r} is not an integer")
        return ints, lines


def _count(r: _Reader, line: int, toks: list[str], n_tokens: int, form: str) -> list[int]:
    if len(toks) < n_tokens:
        raise r.fail(line, f"expected '{form}', got {' '.join(toks)!r}")
    try:
        out = [int(t) for t in toks[1:n_tokens]]
    except ValueError:
        raise r.fail(line, f"expected '{form}' with integer counts, got {' '.join(toks)!r}") from None
    if any(v < 0 for v in out):
        raise r.fail(line, f"negative count in {' '.join(toks)!r}")
    return out


def _cells(r: _Reader, line: int, toks: list[str], n_points: int) -> Cells:
    key = toks[0].upper()
    n, size = _count(r, line, toks, 3, f"{key} n size")
    nxt = r.peek()
    if nxt is not None and nxt[1][0].upper() == "OFFSETS":  # VTK 5.x: n offsets (n - 1 cells), size entries
        r.keyword()
        offsets, _ = r.integers(n, f"{key} OFFSETS", nxt[0])
        conn_head = r.keyword()
        if conn_head is None or conn_head[1][0].upper() != "CONNECTIVITY":
            raise r.fail(r.k, f"{key}: expected CONNECTIVITY after the OFFSETS of line {nxt[0]}")
        conn, conn_lines = r.integers(size, f"{key} CONNECTIVITY", conn_head[0])
        if n == 0 or offsets[0] != 0 or np.any(np.diff(offsets) < 0) or offsets[-1] != size:
            raise r.fail(nxt[0], f"{key}: OFFSETS must rise from 0 to the {size} connectivity entries, got "
                                 f"{offsets[:1].tolist()}..{offsets[-1:].tolist()}")
        starts = np.minimum(offsets[:-1], max(size - 1, 0))
        cells = Cells(key, offsets, conn, conn_lines[starts] if size else np.full(n - 1, conn_head[0]), line)
    else:
        flat, flat_lines = r.integers(size, key, line)
        starts = np.empty(n, dtype=np.int64)
        pos = 0
        for c in range(n):
            if pos >= size:
                raise r.fail(line, f"{key}: {n} cells declared, but the {size} values hold only {c}")
            starts[c] = pos
            k = int(flat[pos])
            if k < 0 or pos + 1 + k > size:
                raise r.fail(int(flat_lines[pos]), f"{key}: cell {c} lists {k} points but the block declared on "
                                                   f"line {line} holds {size - pos - 1} more values")
            pos += 1 + k
        if pos != size:
            raise r.fail(line, f"{key}: the {n} cells hold {pos} values, but the header declares size {size}")
        sizes = flat[starts] if n else np.zeros(0, dtype=np.int64)
        offsets = np.concatenate([[0], np.cumsum(sizes)]).astype(np.int64)
        keep = np.ones(size, dtype=bool)
        keep[starts] = False
        cells = Cells(key, offsets, flat[keep], flat_lines[starts], line)
    bad = np.flatnonzero((cells.connectivity < 0) | (cells.connectivity >= n_points))
    if bad.size:
        owner = int(np.searchsorted(cells.offsets, bad[0], side="right") - 1)
        raise r.fail(int(cells.lines[owner]), f"{key}: cell {owner} refers to point {int(cells.connectivity[bad[0]])}; "
                                              f"expected 0..{n_points - 1} ({n_points} points)")
    return cells


def _attribute(r: _Reader, line: int, toks: list[str], n: int, section: str,
               store: dict[str, DataArray], tables: dict[str, NDArray[np.float64]]) -> None:
    key = toks[0].upper()

    def add(name: str, kind: str, dtype: str, n_comp: int, header: int) -> None:
        what = f"{section} {kind} {name!r}"
        vals, lines = r.values(n * n_comp, what, header)
        if name in store:
            raise r.fail(header, f"{what}: a second array of that name (the first is on line {store[name].line})")
        store[name] = DataArray(name, kind, dtype, vals.reshape(n, n_comp), lines[::n_comp] if n_comp else lines,
                                header)

    if key == "SCALARS":
        if len(toks) < 3:
            raise r.fail(line, f"expected 'SCALARS name type [n_components]', got {' '.join(toks)!r}")
        n_comp = _count(r, line, toks[2:], 2, "SCALARS name type n_components")[0] if len(toks) > 3 else 1
        nxt = r.peek()
        if nxt is not None and nxt[1][0].upper() == "LOOKUP_TABLE":
            if len(nxt[1]) != 2:
                raise r.fail(nxt[0], f"expected 'LOOKUP_TABLE name' after SCALARS {toks[1]}, got {' '.join(nxt[1])!r}")
            r.keyword()
        add(toks[1], key, toks[2], n_comp, line)
    elif key in ("VECTORS", "NORMALS", "TENSORS"):
        if len(toks) != 3:
            raise r.fail(line, f"expected '{key} name type', got {' '.join(toks)!r}")
        add(toks[1], key, toks[2], 9 if key == "TENSORS" else 3, line)
    elif key == "COLOR_SCALARS":
        if len(toks) != 3:
            raise r.fail(line, f"expected 'COLOR_SCALARS name n_values', got {' '.join(toks)!r}")
        add(toks[1], key, "float", _count(r, line, toks[1:], 2, "COLOR_SCALARS name n_values")[0], line)
    elif key == "TEXTURE_COORDINATES":
        if len(toks) != 4:
            raise r.fail(line, f"expected 'TEXTURE_COORDINATES name dim type', got {' '.join(toks)!r}")
        add(toks[1], key, toks[3], _count(r, line, toks[1:], 2, "TEXTURE_COORDINATES name dim type")[0], line)
    elif key == "LOOKUP_TABLE":
        if len(toks) != 3:
            raise r.fail(line, f"expected 'LOOKUP_TABLE name size', got {' '.join(toks)!r}")
        size = _count(r, line, toks[1:], 2, "LOOKUP_TABLE name size")[0]
        vals, _ = r.values(4 * size, f"{section} LOOKUP_TABLE {toks[1]!r}", line)
        tables[toks[1]] = vals.reshape(size, 4)
    else:  # FIELD
        if len(toks) != 3:
            raise r.fail(line, f"expected 'FIELD name n_arrays', got {' '.join(toks)!r}")
        n_arrays = _count(r, line, toks[1:], 2, "FIELD name n_arrays")[0]
        for _ in range(n_arrays):
            head = r.keyword()
            if head is None:
                raise r.fail(line, f"FIELD {toks[1]}: expected {n_arrays} arrays, the file ends")
            ln, at = head
            if len(at) != 4:
                raise r.fail(ln, f"FIELD {toks[1]}: expected 'name n_components n_tuples type', got {' '.join(at)!r}")
            n_comp, n_tuples = _count(r, ln, at, 3, "name n_components n_tuples type")
            if at[3].lower() == "string":
                raise r.fail(ln, f"FIELD {toks[1]}: array {at[0]!r} holds strings; only numeric arrays are read")
            if n_tuples != n:
                raise r.fail(ln, f"FIELD {toks[1]}: array {at[0]!r} has {n_tuples} tuples; {section} declares {n}")
            add(at[0], "FIELD", at[3], n_comp, ln)


def read_legacy_vtk(path: PathLike) -> LegacyVTK:
    """Parse a legacy ASCII VTK file (module docstring).

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    LegacyVTK

    Raises
    ------
    FormatError
        For a file that is not legacy ASCII VTK, or is malformed (the message
        names the file, the line and what was expected).
    """
    p = Path(path)
    try:
        text = p.read_bytes().decode("utf-8")
    except UnicodeDecodeError:
        info = legacy_header(p.read_bytes()[:256].decode("latin-1"))
        if info is not None and info[2] == "BINARY":
            raise FormatError(f"{p}: line 3: BINARY legacy VTK file; only ASCII legacy files are read "
                              "(re-save it as ASCII, e.g. ParaView's Save Data with File Type ASCII)") from None
        raise FormatError(f"{p}: not a text file; expected a legacy ASCII VTK file") from None
    r = _Reader(p, text)
    info = legacy_header("\n".join(r.lines[:64]))
    if info is None:
        first = r.lines[0][:60] if r.lines else ""
        raise FormatError(f"{p}: line 1: expected '# vtk DataFile Version x.y' (a legacy VTK file), got {first!r}")
    version, title, mode, dataset = info
    if mode == "BINARY":
        raise FormatError(f"{p}: line 3: BINARY legacy VTK file; only ASCII legacy files are read "
                          "(re-save it as ASCII, e.g. ParaView's Save Data with File Type ASCII)")
    if mode != "ASCII":
        raise FormatError(f"{p}: line 3: expected ASCII or BINARY, got {r.lines[2].strip()!r}")
    r.k = 3
    head = r.keyword()
    if head is None or head[1][0].upper() != "DATASET" or len(head[1]) != 2:
        raise FormatError(f"{p}: line {head[0] if head else r.k}: expected 'DATASET type' after the header")
    if dataset not in DATASETS:
        raise FormatError(f"{p}: line {head[0]}: DATASET {head[1][1]} is not read; expected one of {list(DATASETS)}")
    points: NDArray[np.float64] | None = None
    point_lines = np.zeros(0, dtype=np.int64)
    points_line = 0
    cells: dict[str, Cells] = {}
    cell_types: NDArray[np.int64] | None = None
    types_line = 0
    point_data: dict[str, DataArray] = {}
    cell_data: dict[str, DataArray] = {}
    tables: dict[str, NDArray[np.float64]] = {}
    section: tuple[str, int, dict[str, DataArray]] | None = None
    while (item := r.keyword()) is not None:
        line, toks = item
        key = toks[0].upper()
        if key not in KEYWORDS:
            raise r.fail(line, f"unexpected {toks[0]!r}; expected a keyword ({', '.join(sorted(KEYWORDS))})")
        if key == "METADATA":
            while r.k < len(r.lines) and r.lines[r.k].strip():
                r.k += 1
            continue
        if key == "POINTS":
            if points is not None:
                raise r.fail(line, f"a second POINTS section (the first is on line {points_line})")
            (n,) = _count(r, line, toks, 2, "POINTS n type")
            vals, lines = r.values(3 * n, "POINTS", line)
            points, point_lines, points_line = vals.reshape(n, 3), lines[::3], line
            continue
        if points is None:
            raise r.fail(line, f"{key} before POINTS; expected POINTS n type first")
        if key in CELL_KEYWORDS:
            if (key == "CELLS") != (dataset == "UNSTRUCTURED_GRID"):
                raise r.fail(line, f"{key} in a {dataset} dataset")
            if key in cells:
                raise r.fail(line, f"a second {key} section (the first is on line {cells[key].line})")
            cells[key] = _cells(r, line, toks, points.shape[0])
        elif key == "CELL_TYPES":
            (n,) = _count(r, line, toks, 2, "CELL_TYPES n")
            cell_types, _ = r.integers(n, "CELL_TYPES", line)
            types_line = line
        elif key in ("POINT_DATA", "CELL_DATA"):
            (n,) = _count(r, line, toks, 2, f"{key} n")
            if key == "POINT_DATA" and n != points.shape[0]:
                raise r.fail(line, f"POINT_DATA {n}, but POINTS (line {points_line}) declares {points.shape[0]} points")
            n_cells = sum(len(c) for c in cells.values())
            if key == "CELL_DATA" and n != n_cells:
                blocks = ", ".join(f"{k} {len(c)} on line {c.line}" for k, c in cells.items()) or "no cell block"
                raise r.fail(line, f"CELL_DATA {n}, but the file has {n_cells} cells ({blocks})")
            section = (key, n, point_data if key == "POINT_DATA" else cell_data)
        elif key in ATTRIBUTE_KEYWORDS:
            if section is None:
                raise r.fail(line, f"{key} outside a POINT_DATA or CELL_DATA section")
            _attribute(r, line, toks, section[1], section[0], section[2], tables)
        else:  # DATASET, OFFSETS, CONNECTIVITY out of place
            raise r.fail(line, f"unexpected {key} here")
    if points is None:
        raise FormatError(f"{p}: no POINTS section; expected 'POINTS n type' after DATASET")
    if "CELLS" in cells and (cell_types is None or cell_types.shape[0] != len(cells["CELLS"])):
        got = "none" if cell_types is None else f"{cell_types.shape[0]} on line {types_line}"
        raise FormatError(f"{p}: line {cells['CELLS'].line}: CELLS declares {len(cells['CELLS'])} cells, "
                          f"CELL_TYPES gives {got}")
    return LegacyVTK(p, version, title, dataset, points, point_lines, points_line, cells, cell_types, point_data,
                     cell_data, tables)
