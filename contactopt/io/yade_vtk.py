"""YADE ``export.VTKExporter`` files: spheres and interactions (and the periodic cell), legacy ASCII VTK.

Expected files
--------------
``<base>-spheres-NNNNNNNN.vtk`` (``exportSpheres``)
    ``POLYDATA``, points = sphere centres (YADE wraps them into the periodic
    cell), point data ``radius`` (always written) and the ``what=`` entries:
    ``id`` (``b.id``; without it the ids are the point numbers 0..n-1, which
    are the YADE ids when every body is a sphere), ``mass`` (``b.state.mass``;
    without it ``density`` times the sphere volume), ``vel``
    (``b.state.vel``) and ``angVel`` (``b.state.angVel``), all optional.
``<base>-intrs-NNNNNNNN.vtk`` (``exportInteractions``)
    ``POLYDATA``, two points per interaction (the centre of ``id1``, not
    wrapped, and the centre of ``id2`` plus ``hSize * cellDist``), lines ``2
    2k 2k+1``, cell data from ``what=``:

    * ``id1``, ``id2`` (``i.id1``, ``i.id2``), optional, both or neither.
      Without them each end point is matched to the sphere whose centre is
      within ``tol`` times its radius (modulo the periodic cell), and the
      second end point gives the periodic image; ``meta["ids"]`` says so.
    * the normal force, one of: ``fn`` = ``i.phys.normalForce.dot(i.geom.normal)``
      (signed, > 0 repulsive; preferred), ``normalForce`` = ``i.phys.normalForce``
      (the vector; projected on the normal from the centres), or ``forceN`` =
      ``i.phys.normalForce.norm()`` (the magnitude found in YADE's ParaView
      recipes; taken as repulsive, the sign of an attractive force is lost).
    * the tangential force, optional, one of: ``ft`` = ``-i.phys.shearForce``
      (the tangential force on id1, as in :mod:`contactopt.io.yade`'s tables)
      or ``shearForce`` = ``i.phys.shearForce``. Without it the tangential
      forces are zero (``meta["tangential_field"]`` is None).
    * ``cp`` = ``i.geom.contactPoint``, optional.
    * ``mu`` = ``i.phys.tangensOfFrictionAngle``, optional per-contact friction.
``<base>-periCell-NNNNNNNN.vtk`` (``exportPeriodicCell``, optional)
    ``UNSTRUCTURED_GRID``, the 8 corners of ``O.cell.hSize``: the periodic
    cell ``[0, L]`` (a diagonal ``hSize``; a sheared cell is an error).
``params.json`` (optional)
    ``mu`` and ``rho``, as for the other DEM readers.

Other arrays are ignored (listed in ``meta["unused_fields"]``), and so are
other files (a ``-cps-`` contact-point file, ...; ``meta["ignored_files"]``).

Snapshots
---------
A ``PyRunner`` that calls the exporter repeatedly leaves a series
``<base>-spheres-00000000.vtk``, ``-00000001``, ... in one folder. The reader
pairs the spheres and interactions files by that number, ``snapshot=N``
(default: the last number with both), and ignores the others. YADE numbers
``exportPeriodicCell`` with the interactions' counter, which
``exportInteractions`` has already advanced when the cell is exported after
it (as in the recipe below): of several periodic-cell files, the one numbered
``N + 1`` is taken, else ``N``. ``meta["snapshot"]`` is the number read.

The lines of YADE Python that write them (at the end of a periodic run, only
spheres in ``O.bodies``)::

    from yade import export
    vtk = export.VTKExporter("packing")
    vtk.exportSpheres(what=dict(id="b.id", mass="b.state.mass", vel="b.state.vel", angVel="b.state.angVel"))
    vtk.exportInteractions(what=dict(id1="i.id1", id2="i.id2", fn="i.phys.normalForce.dot(i.geom.normal)",
                                     ft="-i.phys.shearForce", cp="i.geom.contactPoint",
                                     mu="i.phys.tangensOfFrictionAngle"))
    vtk.exportPeriodicCell()

With walls or facets in the scene, export only the sphere--sphere
interactions: ``exportInteractions(ids=[(i.id1, i.id2) for i in O.interactions
if isinstance(O.bodies[i.id1].shape, Sphere) and isinstance(O.bodies[i.id2].shape,
Sphere)], what=...)``.

Conventions
-----------
As :mod:`contactopt.io.yade`: YADE applies ``-(normalForce + shearForce)`` to
id1 and the opposite to id2, so the force on id2 is ``fn n + shearForce = fn n
- ft`` with ``n`` from id1 to id2. contactopt keeps ``r_n = fn`` and projects
the tangential force on id2 on its tangent basis (:mod:`contactopt.io._dem`
swaps the pair to ``i < j`` and flips it). Normals and gaps come from the
centres (minimum image in the cell); the file's image of id2 (its second end
point) must be that minimum image. A contact point ``cp`` is moved by the
cell period that brings it next to the wrapped centre of the pair's first
body.

Precision
---------
VTKExporter writes every number with ``%g``: 6 significant digits, a relative
rounding of up to 5e-6 of each value (positions, radii, masses, forces, the
cell size). Gaps rebuilt from rounded centres and radii are therefore only
good to about ``5e-6 * max|x|``; the forces are the file's. Ids are exact up to
999999 (``%g`` rounds larger integers; they are an error: export without ids
and let the reader match by position). ``meta["precision"]`` says so.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from ..errors import FormatError
from ..network import ContactNetwork, PeriodicCell
from ._dem import build_network, check_pairs, index_ids
from ._vtk_legacy import DataArray, LegacyVTK, keyword_lines, legacy_header, read_legacy_vtk
from .lammps import _sidecar

__all__ = ["read_yade_vtk", "sniff", "SPHERE_FIELDS", "INTERACTION_FIELDS"]

SPHERE_FIELDS = {"radius": 1, "id": 1, "mass": 1, "vel": 3, "angVel": 3}
"""Point arrays of the spheres file the reader uses, with their number of components."""
INTERACTION_FIELDS = {"id1": 1, "id2": 1, "fn": 1, "normalForce": 3, "forceN": 1, "ft": 3, "shearForce": 3,
                      "cp": 3, "mu": 1}
"""Cell arrays of the interactions file the reader uses, with their number of components."""
NORMAL_FIELDS = ("fn", "normalForce", "forceN")
TANGENTIAL_FIELDS = ("ft", "shearForce")
MAX_EXACT_ID = 999999  # the largest integer %g prints exactly
_SNAPSHOT = re.compile(r"-(?:spheres|intrs|periCell)-(\d+)\.vtk$")
PRECISION = ("VTKExporter writes %g (6 significant digits): positions, radii, masses, forces and the cell are rounded "
             "to a relative 5e-6; gaps rebuilt from them are good to ~5e-6 max|x|")
CONVENTIONS = ("fn = normalForce . normal (id1 -> id2), ft = -shearForce on id1: force on id2 = fn n - ft "
               "(= fn n + shearForce)")


def _kind(path: Path, keys: list[list[str]], dataset: str) -> str | None:
    """``spheres``, ``intrs``, ``periCell``, ``cps`` or None, from the keyword lines."""
    first = [k[0].upper() for k in keys]
    cell_blocks = [k for k in keys if k[0].upper() in ("VERTICES", "LINES", "POLYGONS", "TRIANGLE_STRIPS", "CELLS")]
    names = {k[1] for k in keys if k[0].upper() in ("SCALARS", "VECTORS") and len(k) > 1}
    if dataset == "UNSTRUCTURED_GRID":
        if (["POINTS", "8"] in [k[:2] for k in keys] and ["CELLS", "1", "9"] in [k[:3] for k in keys]
                and ["CELL_TYPES", "1"] in [k[:2] for k in keys]):
            return "periCell"
        return None
    if dataset != "POLYDATA":
        return None
    if not cell_blocks and "POINT_DATA" in first:
        after = keys[first.index("POINT_DATA") + 1:]
        if after and after[0][:2] == ["SCALARS", "radius"]:
            return "spheres"
        return "cps" if "-cps-" in path.name else None
    if not cell_blocks and "-cps-" in path.name:
        return "cps"
    if (len(cell_blocks) == 1 and cell_blocks[0][0].upper() == "LINES" and len(cell_blocks[0]) >= 2
            and "POINT_DATA" not in first and names & set(NORMAL_FIELDS)):
        points = [k for k in keys if k[0].upper() == "POINTS"]
        if points and len(points[0]) > 1 and cell_blocks[0][1].isdigit() and points[0][1] == str(2 * int(cell_blocks[0][1])):
            return "intrs"
    return None


def sniff(path: Path, head: str) -> str | None:
    """``"yade-vtk"`` for a VTKExporter spheres, interactions or periodic-cell
    file, recognised by content (legacy ASCII header, dataset, and the arrays
    the reader needs: ``radius`` first for spheres; two points per line and a
    normal-force array for interactions; 8 points and one hexahedron for the
    cell); ``"aux"`` for a ``-cps-`` contact-point file."""
    info = legacy_header(head)
    if info is None or info[2] != "ASCII" or info[1].startswith("contactopt network"):
        return None
    kind = _kind(path, keyword_lines(path), info[3])
    if kind == "cps":
        return "aux"
    return None if kind is None else "yade-vtk"


def _roles(paths: Sequence[Path]) -> tuple[dict[str, list[Path]], list[str]]:
    """The candidate spheres, interactions and periodic-cell files (by content), and the ignored files."""
    found: dict[str, list[Path]] = {"spheres": [], "intrs": [], "periCell": []}
    ignored: list[str] = []
    for p in paths:
        if p.name == "params.json":
            continue
        with open(p, "rb") as fh:
            info = legacy_header(fh.read(4096).decode("utf-8", errors="replace"))
        if info is None:
            ignored.append(str(p))
            continue
        if info[2] != "ASCII":
            read_legacy_vtk(p)  # raises the error that names the mode (BINARY: only ASCII files are read)
        kind = _kind(p, keyword_lines(p), info[3])
        if kind is None and "-spheres-" in p.name and info[3] == "POLYDATA":
            vtk = read_legacy_vtk(p)
            if not vtk.cells:
                where = f"POINT_DATA arrays {list(vtk.point_data)}" if vtk.point_data else "no POINT_DATA"
                raise FormatError(f"{p}: line {vtk.points_line}: a spheres file without a 'radius' array ({where}); "
                                  "expected POINT_DATA with SCALARS radius first, as exportSpheres writes it")
        if kind in found:
            found[kind].append(p)
        else:
            ignored.append(str(p))
    if not found["spheres"] or not found["intrs"]:
        got = ", ".join(f"{len(v)} {k}" for k, v in found.items())
        raise FormatError(
            f"yade-vtk: expected a spheres file (POLYDATA, point data 'radius' first) and an interactions file "
            f"(POLYDATA, two points per line, a normal force array {'/'.join(NORMAL_FIELDS)}), got {got} among "
            f"{[str(p) for p in paths]}"
        )
    return found, ignored


def _number(path: Path) -> int | None:
    m = _SNAPSHOT.search(path.name)
    return None if m is None else int(m.group(1))


def _snapshot(found: dict[str, list[Path]], snapshot: int | None) -> tuple[dict[str, Path], int | None]:
    """The files of one snapshot (module docstring, "Snapshots")."""
    if snapshot is None and len(found["spheres"]) == 1 and len(found["intrs"]) == 1 and len(found["periCell"]) <= 1:
        return {k: v[0] for k, v in found.items() if v}, _number(found["intrs"][0])
    by_number: dict[str, dict[int, Path]] = {}
    for kind, files in found.items():
        numbered: dict[int, Path] = {}
        for p in files:
            n = _number(p)
            if n is None:
                raise FormatError(f"yade-vtk: {p} has no snapshot number (<base>-{kind}-NNNNNNNN.vtk), so it cannot be "
                                  f"paired among {len(files)} {kind} files; pass the files of one snapshot")
            if n in numbered:
                raise FormatError(f"yade-vtk: two {kind} files numbered {n}: {numbered[n]} and {p}; pass the files of "
                                  "one export")
            numbered[n] = p
        by_number[kind] = numbered
    common = sorted(set(by_number["spheres"]) & set(by_number["intrs"]))
    if not common:
        raise FormatError(f"yade-vtk: no spheres and interactions files with the same snapshot number (spheres "
                          f"{sorted(by_number['spheres'])}, interactions {sorted(by_number['intrs'])})")
    number = common[-1] if snapshot is None else int(snapshot)
    if number not in common:
        raise FormatError(f"snapshot: no spheres and interactions files numbered {number}; available: {common}")
    out = {"spheres": by_number["spheres"][number], "intrs": by_number["intrs"][number]}
    cells = by_number["periCell"]
    if len(cells) == 1:
        out["periCell"] = next(iter(cells.values()))
    elif cells:
        pick = number + 1 if number + 1 in cells else number
        if pick not in cells:
            raise FormatError(f"yade-vtk: no periodic-cell file numbered {number + 1} or {number} for snapshot {number} "
                              f"(periCell numbers {sorted(cells)}); pass the files, or cell=")
        out["periCell"] = cells[pick]
    return out, number


def _field(vtk: LegacyVTK, data: dict[str, DataArray], name: str, n_comp: int) -> DataArray | None:
    arr = data.get(name)
    if arr is not None and arr.n_components != n_comp:
        want = "a scalar (SCALARS)" if n_comp == 1 else "a vector (VECTORS, 3 components)"
        raise FormatError(f"{vtk.path}: line {arr.line}: array {name!r} has {arr.n_components} component(s); the "
                          f"reader expects {want} (module docstring)")
    return arr


def _ids(vtk: LegacyVTK, arr: DataArray, what: str) -> NDArray[np.int64]:
    ints = arr.ints(vtk.path)
    big = np.flatnonzero(np.abs(ints) > MAX_EXACT_ID)
    if big.size:
        raise FormatError(f"{vtk.path}: line {int(arr.lines[big[0]])}, array {what!r}: id {int(ints[big[0]])} is above "
                          f"{MAX_EXACT_ID}, which VTKExporter's %g rounds; export without ids and let the reader match "
                          "the spheres by position")
    return ints


def _cell(peri: LegacyVTK | None, cell: ArrayLike | None) -> tuple[NDArray[np.float64] | None, str]:
    """Cell lengths (or None) and where they came from: ``cell=``, checked
    against the periCell file, or the file (a diagonal hSize)."""
    from_file = None
    if peri is not None:
        x = peri.points
        h = np.column_stack([x[7], x[5], x[0]])  # hSize * (1,0,0), (0,1,0), (0,0,1)
        diag = np.diag(h)
        off = np.abs(h - np.diag(diag))
        if np.any(diag <= 0) or off.max() > 1e-5 * diag.max():
            raise FormatError(f"{peri.path}: line {peri.points_line}: the cell's hSize {h.tolist()} is not a positive "
                              "diagonal matrix; only rectangular periodic cells are read")
        corners = np.array([[0, 0, 1], [0, 1, 1], [1, 1, 1], [1, 0, 1], [0, 0, 0], [0, 1, 0], [1, 1, 0], [1, 0, 0]])
        bad = np.flatnonzero(np.abs(corners * diag - x).max(axis=1) > 1e-5 * diag.max())
        if bad.size:
            raise FormatError(f"{peri.path}: line {int(peri.point_lines[bad[0]])}: corner {int(bad[0])} is "
                              f"{x[bad[0]].tolist()}, expected {(corners[bad[0]] * diag).tolist()} (exportPeriodicCell "
                              "writes the 8 corners of hSize)")
        from_file = diag
    if cell is None:
        return (None, "none (not periodic)") if from_file is None else (from_file, str(peri.path if peri else ""))
    size = np.asarray(cell, dtype=float)
    if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
        raise FormatError(f"cell: expected three positive lengths [Lx, Ly, Lz], got {cell!r}")
    if from_file is not None and np.any(np.abs(size - from_file) > 1e-5 * from_file):
        raise FormatError(f"cell: {size.tolist()} disagrees with the periodic-cell file {peri.path if peri else ''} "
                          f"({from_file.tolist()}, 6 significant digits)")
    return size, "argument"


def _match(spheres_x: NDArray[np.float64], radii: NDArray[np.float64], ends: NDArray[np.float64],
           L: NDArray[np.float64] | None, tol: float, path: Path, lines: NDArray[np.int64],
           which: str) -> NDArray[np.int64]:
    """Sphere index of each end point (within ``tol * radius`` of its centre,
    modulo the cell); unmatched and ambiguous points are errors naming the line."""
    if L is not None:
        xs = np.mod(spheres_x, L)
        xs[xs >= L] = 0.0
        q = np.mod(ends, L)
        q[q >= L] = 0.0
        tree = cKDTree(xs, boxsize=L)
    else:
        q = ends
        tree = cKDTree(spheres_x)
    k = min(2, spheres_x.shape[0])
    dist, idx = tree.query(q, k=k)
    dist, idx = dist.reshape(len(q), k), idx.reshape(len(q), k)
    near = dist[:, 0] <= tol * radii[idx[:, 0]]
    if not np.all(near):
        e = int(np.flatnonzero(~near)[0])
        hint = "" if L is not None else "; a periodic packing needs the periCell file or cell="
        raise FormatError(
            f"{path}: line {int(lines[e])}: {which} end point {ends[e].tolist()} matches no sphere: the nearest centre "
            f"is {float(dist[e, 0]):.3g} away, more than tol={tol:g} times its radius{hint} "
            f"({int((~near).sum())} unmatched end point(s))"
        )
    if k == 2:
        amb = dist[:, 1] <= tol * radii[idx[:, 1]]
        if np.any(amb):
            e = int(np.flatnonzero(amb)[0])
            raise FormatError(f"{path}: line {int(lines[e])}: {which} end point {ends[e].tolist()} is within tol={tol:g} "
                              f"radii of two spheres (points {int(idx[e, 0])} and {int(idx[e, 1])}); lower tol or "
                              "export the ids (id1, id2)")
    return idx[:, 0].astype(np.int64)


def _images(x: NDArray[np.float64], radii: NDArray[np.float64], ends: NDArray[np.float64], k: NDArray[np.int64],
            L: NDArray[np.float64] | None, tol: float, path: Path, lines: NDArray[np.int64], which: str,
            ids: NDArray[np.int64]) -> NDArray[np.int64]:
    """Periodic image of each end point relative to its sphere; the end point
    must lie within ``tol * radius`` of that image of the centre."""
    d = ends - x[k]
    img = np.zeros_like(d, dtype=np.int64) if L is None else np.round(d / L).astype(np.int64)
    off = np.linalg.norm(d - (0.0 if L is None else img * L), axis=1)
    bad = np.flatnonzero(off > tol * radii[k])
    if bad.size:
        e = int(bad[0])
        hint = " (or the cell is not theirs)" if L is not None else "; a periodic packing needs the periCell file or cell="
        raise FormatError(f"{path}: line {int(lines[e])}: {which} end point {ends[e].tolist()} is {float(off[e]):.3g} "
                          f"from the centre of sphere id {int(ids[k[e]])} (more than tol={tol:g} times its radius): "
                          f"the spheres and interactions files are not of the same state{hint}")
    return img


def read_yade_vtk(paths: Sequence[Path], *, mu: float | None = None, density: float | None = None,
                  cell: ArrayLike | None = None, tol: float = 1e-3, snapshot: int | None = None) -> ContactNetwork:
    r"""Read YADE VTKExporter files into a network with the file's forces (module docstring).

    Parameters
    ----------
    paths : sequence of Path
        The spheres and interactions files, optionally the periodic-cell file
        and ``params.json``; other files are ignored (``meta["ignored_files"]``).
    mu : float, optional
        Friction coefficient (default: the interactions' ``mu`` array, else
        ``params.json``'s ``mu``, else 0).
    density : float, optional
        For spheres without a ``mass`` array (default ``params.json``'s
        ``rho``, else 2600 kg/m^3).
    cell : (3,) array_like, optional
        Periodic cell size ``[Lx, Ly, Lz]`` (cell ``[0, L]``); checked against
        the periodic-cell file when both are given (6 significant digits).
        Without either the packing is not periodic.
    tol : float
        An end point of an interaction belongs to a sphere when it lies within
        ``tol * radius`` of the sphere's centre (modulo the cell):
        ``|e - x - k L| <= tol R``. The ``%g`` rounding is at most ``5e-6 |x|``.
    snapshot : int, optional
        Which export to read when ``paths`` hold several (the ``NNNNNNNN`` of
        the file names); default the last one with both a spheres and an
        interactions file (module docstring, "Snapshots").

    Returns
    -------
    ContactNetwork
        With ``forces``, the default load of :mod:`contactopt.io._dem` and
        ``meta["static_imbalance"]``.

    Raises
    ------
    FormatError
        Missing or malformed files (see :mod:`contactopt.io._vtk_legacy`),
        missing arrays, ids not in the spheres file, end points that match no
        sphere or two, a periodic image that is not the minimum image.

    Notes
    -----
    For interaction ``k`` with end points ``e_1, e_2`` matched to spheres
    ``a, b`` (wrapped centres ``x_a, x_b``) at images ``e_1 = x_a + k_1 L``,
    ``e_2 = x_b + k_2 L``, the branch vector, normal and force on ``b`` are

    .. math::

        \mathbf b = \mathbf x_b + (\mathbf k_2 - \mathbf k_1) \odot \mathbf L - \mathbf x_a, \qquad
        \mathbf n = \mathbf b / |\mathbf b|, \qquad
        \mathbf f_b = f_n \mathbf n + \mathbf F_s = f_n \mathbf n - \mathbf f_t ,

    with ``F_s`` YADE's ``shearForce``; contactopt keeps ``r_n = f_n`` and
    ``r_t = T^T f_b`` (``T`` the tangent basis of :mod:`contactopt.frames`),
    with the signs flipped when the pair is stored as ``(b, a)``. With a
    ``normalForce`` vector ``F_n``, ``f_n = F_n . n``.
    """
    if not tol > 0:
        raise FormatError(f"tol: expected a positive number, got {tol!r}")
    params = _sidecar(list(paths))
    found, ignored = _roles(paths)
    chosen, number = _snapshot(found, snapshot)
    ignored += [str(p) for files in found.values() for p in files if p not in chosen.values()]
    sph, itr = read_legacy_vtk(chosen["spheres"]), read_legacy_vtk(chosen["intrs"])
    peri = read_legacy_vtk(chosen["periCell"]) if "periCell" in chosen else None
    radius = _field(sph, sph.point_data, "radius", 1)
    assert radius is not None  # _roles checked it
    x = sph.points
    radii = radius.values[:, 0]
    bad = np.flatnonzero(radii <= 0)
    if bad.size:
        raise FormatError(f"{sph.path}: line {int(radius.lines[bad[0]])}, array 'radius': {float(radii[bad[0]])!r}; "
                          "expected > 0")
    id_arr = _field(sph, sph.point_data, "id", 1)
    ids = np.arange(sph.n_points, dtype=np.int64) if id_arr is None else _ids(sph, id_arr, "id")
    if id_arr is not None:
        vals, first, counts = np.unique(ids, return_index=True, return_counts=True)
        if np.any(counts > 1):
            dup = int(vals[counts > 1][0])
            where = np.flatnonzero(ids == dup)
            raise FormatError(f"{sph.path}: lines {int(id_arr.lines[where[0]])} and {int(id_arr.lines[where[1]])}: "
                              f"sphere id {dup} appears twice")
    mass_arr = _field(sph, sph.point_data, "mass", 1)
    rho = density if density is not None else float(params.get("rho", 2600.0))
    masses = rho * 4.0 / 3.0 * np.pi * radii**3 if mass_arr is None else mass_arr.values[:, 0]
    vel = _field(sph, sph.point_data, "vel", 3)
    spin = _field(sph, sph.point_data, "angVel", 3)
    L, cell_src = _cell(peri, cell)

    # interactions: lines 2k -> 2k+1
    lines_blk = itr.cells["LINES"]
    n_c = len(lines_blk)
    conn = lines_blk.connectivity
    layout = lines_blk.sizes == 2
    if np.all(layout):
        layout = np.all(conn.reshape(-1, 2) == np.arange(2 * n_c).reshape(-1, 2), axis=1)
    if not np.all(layout):
        c = int(np.flatnonzero(~layout)[0])
        got = conn[lines_blk.offsets[c]:lines_blk.offsets[c + 1]].tolist()
        raise FormatError(f"{itr.path}: line {int(lines_blk.lines[c])}: interaction {c} is the line {got}; expected "
                          f"[{2 * c}, {2 * c + 1}] (VTKExporter writes two points per interaction)")
    e1, e2 = itr.points[0::2], itr.points[1::2]
    l1, l2 = itr.point_lines[0::2], itr.point_lines[1::2]
    id1_arr, id2_arr = _field(itr, itr.cell_data, "id1", 1), _field(itr, itr.cell_data, "id2", 1)
    if (id1_arr is None) != (id2_arr is None):
        have = id1_arr if id1_arr is not None else id2_arr
        assert have is not None
        raise FormatError(f"{itr.path}: line {have.line}: array {have.name!r} without its partner; export both id1 and "
                          "id2, or neither (then the spheres are matched by position)")
    if id1_arr is not None and id2_arr is not None:
        a = index_ids(ids, _ids(itr, id1_arr, "id1"), str(itr.path), id1_arr.lines, "id1", str(sph.path))
        b = index_ids(ids, _ids(itr, id2_arr, "id2"), str(itr.path), id2_arr.lines, "id2", str(sph.path))
        id_note = "from the interactions' id1, id2 arrays (end points checked against the sphere centres)"
    else:
        a = _match(x, radii, e1, L, tol, itr.path, l1, "first")
        b = _match(x, radii, e2, L, tol, itr.path, l2, "second")
        id_note = (f"matched by position: each end point within tol={tol:g} times the radius of a sphere centre"
                   + (", modulo the periodic cell" if L is not None else ""))
    k1 = _images(x, radii, e1, a, L, tol, itr.path, l1, "first", ids)
    k2 = _images(x, radii, e2, b, L, tol, itr.path, l2, "second", ids)
    shift = k2 - k1  # image of b seen from a, as the file draws it
    if L is not None:
        minimum = -np.round((x[b] - x[a]) / L).astype(np.int64)
        wrong = np.flatnonzero(np.any(shift != minimum, axis=1))
        if wrong.size:
            c = int(wrong[0])
            raise FormatError(f"{itr.path}: line {int(l2[c])}: interaction {c} (sphere ids {int(ids[a[c]])}, "
                              f"{int(ids[b[c]])}) reaches image {shift[c].tolist()} of its second sphere, but the "
                              f"minimum image is {minimum[c].tolist()}; contactopt needs a cell larger than twice the "
                              "longest contact (or the cell size is wrong)")
    pairs = np.column_stack([a, b])
    check_pairs(pairs, None, str(itr.path), l1)
    branch = x[b] - x[a] + (0.0 if L is None else shift * L)
    dist = np.linalg.norm(branch, axis=1)
    zero = np.flatnonzero(dist == 0)
    if zero.size:
        raise FormatError(f"{itr.path}: line {int(l1[zero[0]])}: interaction {int(zero[0])} joins two spheres with the "
                          "same centre")
    normal = branch / dist[:, None]

    fields = {name: _field(itr, itr.cell_data, name, n) for name, n in INTERACTION_FIELDS.items()}
    n_name = next(name for name in NORMAL_FIELDS if fields[name] is not None)
    n_arr = fields[n_name]
    assert n_arr is not None
    fn = np.einsum("ak,ak->a", n_arr.values, normal) if n_name == "normalForce" else n_arr.values[:, 0]
    t_name = next((name for name in TANGENTIAL_FIELDS if fields[name] is not None), None)
    tangential = None
    if t_name is not None:
        t_arr = fields[t_name]
        assert t_arr is not None
        tangential = -t_arr.values if t_name == "ft" else t_arr.values.copy()  # force on id2
    points = None
    cp = fields["cp"]
    if cp is not None:
        points = cp.values - (0.0 if L is None else k1 * L)  # next to the wrapped centre of a
        swap = a > b  # _dem orders particle pairs i < j: then the point must sit next to b
        if L is not None:
            points[swap] -= shift[swap] * L
    mu_arr = fields["mu"]
    if mu is not None:
        mu_val: float | NDArray[np.float64] = float(mu)
        mu_src = "argument"
    elif mu_arr is not None:
        mu_val, mu_src = mu_arr.values[:, 0].copy(), f"{itr.path} array 'mu'"
    elif "mu" in params:
        mu_val, mu_src = float(params["mu"]), "params.json"
    else:
        mu_val, mu_src = 0.0, "default (no mu given)"

    unused = sorted(set(sph.point_data) - set(SPHERE_FIELDS)) + sorted(
        set(itr.cell_data) - set(INTERACTION_FIELDS)) + sorted(
        n for n in NORMAL_FIELDS + TANGENTIAL_FIELDS if fields[n] is not None and n not in (n_name, t_name))
    meta: dict[str, Any] = {
        "format": "yade-vtk",
        "files": [str(sph.path), str(itr.path)] + ([str(peri.path)] if peri is not None else []),
        "ids": id_note,
        "normal_force_field": n_name,
        "tangential_field": t_name,
        "conventions": CONVENTIONS + ("; forceN is |normalForce|, taken as repulsive" if n_name == "forceN" else ""),
        "precision": PRECISION,
        "cell_source": cell_src,
        "mu_source": mu_src,
        "unused_fields": unused,
        "ignored_files": ignored,
        "snapshot": number,
    }
    if params:
        meta["params"] = params
    pcell = None if L is None else PeriodicCell(np.zeros(3), L, np.ones(3, dtype=bool))
    return build_network(
        f"{sph.path} + {itr.path}", positions=x, radii=radii, ids=ids, pairs=pairs, lines=l1, normal_force=fn,
        tangential=tangential, masses=masses, velocities=None if vel is None else vel.values,
        spins=None if spin is None else spin.values, points=points, cell=pcell, mu=mu_val, meta=meta,
    )
