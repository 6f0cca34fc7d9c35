"""VTK poly-data of a contact network, for ParaView: legacy ASCII ``.vtk`` or XML ``.vtp``.

Points and lines
----------------
* Points ``0 .. n_p-1`` are the particle centres (``z = 0`` in 2D).
* Each contact is a line (a VTK cell) from the centre of body i to the centre
  of body j. Two kinds of contacts need an extra point, appended after the
  particles: a particle--boundary contact ends at its contact point (on the
  wall), and a contact across a periodic boundary ends at the periodic image
  of j (``x_j + shifts * L``), so that no line crosses the cell.

Point data
    ``radius`` (0 for the extra points: use ParaView's Glyph filter, scale by
    ``radius``, scale factor 2 for spheres of the right size), ``id`` (user id,
    -1 for extra points), ``particle`` (1 for particles, 0 for extra points),
    ``velocity``.
Cell data (per contact)
    ``normal_force`` (``r_n``), ``force`` (the global force on j, ``r_n n + r_t
    t``), ``normal``, ``gap``, ``mu``, ``i`` and ``j`` (body indices),
    ``wall`` (1 for particle--boundary contacts). Without forces the force
    arrays are omitted.

Both writers produce the same content; the ``.vtk`` legacy format is the
simplest to parse, the ``.vtp`` XML format what ParaView's reader for
``vtkPolyData`` expects by default.

Reading
-------
:func:`read_vtk` reads a legacy ``.vtk`` file of :func:`write_vtk` back
(parsed by :mod:`contactopt.io._vtk_legacy`): positions, radii, ids and
velocities of the particles, and per contact the pair, normal, gap, ``mu``
and forces (``r_n = normal_force``, ``r_t`` the projection of ``force`` on
the tangent basis), exactly as written (floats are written with ``repr``).
The title line holds the force unit (``meta["force_unit"]``; a file without
it is read in N). The file does not hold the rest, which takes its defaults: masses (density
2600), spins, loads, the cell's stress, and the boundary bodies' geometry and
DOF kinds. A boundary body is rebuilt as a *fixed* planar wall through its
contacts (the plane ``x_j - (R_j + gap) n`` with the contacts' common normal;
contacts with different normals, i.e. a cylinder, are an error), and a
periodic cell must be passed as ``cell=`` (the file only holds the images of
the contacts that cross it, from which the shifts are recovered). Boundary
bodies without contacts are not in the file.
``meta["not_in_file"]`` lists what was defaulted.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from ..bodies import Wall
from ..errors import FormatError, NetworkError
from ..network import ContactNetwork, PeriodicCell
from ._files import PathLike, atomic_write
from ._vtk_legacy import DataArray, LegacyVTK, legacy_header, read_legacy_vtk

__all__ = ["write_vtk", "write_vtp", "polydata", "read_vtk", "sniff"]

TITLE = "contactopt network:"
"""Start of the title line of :func:`write_vtk`'s files (what :func:`sniff` recognises)."""


def polydata(network: ContactNetwork) -> tuple[NDArray[np.float64], NDArray[np.int64],
                                               dict[str, NDArray[Any]], dict[str, NDArray[Any]]]:
    """Points (n, 3), lines (n_c, 2), point data and cell data of the network."""
    n_p, d = network.n_particles, network.dim
    pts = [network.positions]
    ends = network.pairs.copy()
    extra: list[NDArray[np.float64]] = []
    k = n_p
    wall = network.is_wall_contact
    shifted = np.any(network.shifts != 0, axis=1) & ~wall
    for a in np.flatnonzero(wall | shifted):
        if wall[a]:
            extra.append(network.points[a])
            ends[a, 0] = k
        else:
            assert network.cell is not None
            extra.append(network.positions[network.pairs[a, 1]] + network.shifts[a] * network.cell.lengths)
            ends[a, 1] = k
        k += 1
    if extra:
        pts.append(np.array(extra).reshape(-1, d))
    x = np.vstack(pts)
    if d == 2:
        x = np.column_stack([x, np.zeros(x.shape[0])])
    n_extra = x.shape[0] - n_p

    def pad(values: NDArray[Any], fill: float) -> NDArray[Any]:
        tail = np.full((n_extra,) + values.shape[1:], fill, dtype=values.dtype)
        return np.concatenate([values, tail])

    vel = network.velocities if d == 3 else np.column_stack([network.velocities, np.zeros(n_p)])
    point_data = {
        "radius": pad(network.radii, 0.0),
        "id": pad(network.ids.astype(np.int64), -1),
        "particle": pad(np.ones(n_p, dtype=np.int64), 0),
        "velocity": pad(vel, 0.0),
    }

    def xyz(v: NDArray[np.float64]) -> NDArray[np.float64]:
        return v if d == 3 else np.column_stack([v, np.zeros(v.shape[0])])

    cell_data: dict[str, NDArray[Any]] = {
        "normal": xyz(network.normals), "gap": network.gaps, "mu": network.mu,
        "i": network.pairs[:, 0].astype(np.int64), "j": network.pairs[:, 1].astype(np.int64),
        "wall": wall.astype(np.int64),
    }
    if network.forces is not None:
        cell_data["normal_force"] = network.forces[:, 0]
        cell_data["force"] = xyz(np.einsum("akl,ak->al", network.basis, network.forces))
    return x, ends, point_data, cell_data


def _legacy_arrays(fh: IO[Any], data: dict[str, NDArray[Any]]) -> None:
    for name, arr in data.items():
        kind = "int" if arr.dtype.kind == "i" else "double"
        if arr.ndim == 2:
            fh.write(f"VECTORS {name} {kind}\n")
            for row in arr:
                fh.write(" ".join(repr(v.item()) for v in row) + "\n")
        else:
            fh.write(f"SCALARS {name} {kind} 1\nLOOKUP_TABLE default\n")
            fh.write("\n".join(repr(v.item()) for v in arr) + ("\n" if arr.size else ""))


def write_vtk(network: ContactNetwork, path: PathLike) -> Path:
    """Write a legacy ASCII VTK poly-data file (module docstring), atomically."""
    x, lines, pdata, cdata = polydata(network)

    def write(fh: IO[Any]) -> None:
        fh.write("# vtk DataFile Version 3.0\n")
        fh.write(f"contactopt network: {network.n_particles} particles, {network.n_contacts} contacts, "
                 f"forces in {network.force_unit}, {network.dim}D\nASCII\nDATASET POLYDATA\n")
        fh.write(f"POINTS {x.shape[0]} double\n")
        for row in x:
            fh.write(" ".join(repr(float(v)) for v in row) + "\n")
        fh.write(f"LINES {lines.shape[0]} {3 * lines.shape[0]}\n")
        for i, j in lines:
            fh.write(f"2 {int(i)} {int(j)}\n")
        fh.write(f"POINT_DATA {x.shape[0]}\n")
        _legacy_arrays(fh, pdata)
        fh.write(f"CELL_DATA {lines.shape[0]}\n")
        _legacy_arrays(fh, cdata)

    return atomic_write(path, write)


def _xml_array(name: str, arr: NDArray[Any]) -> str:
    kind = "Int64" if arr.dtype.kind == "i" else "Float64"
    comps = f' NumberOfComponents="{arr.shape[1]}"' if arr.ndim == 2 else ""
    values = " ".join(repr(v.item()) for v in arr.ravel())
    return f'<DataArray type="{kind}" Name="{name}"{comps} format="ascii">{values}</DataArray>\n'


def write_vtp(network: ContactNetwork, path: PathLike) -> Path:
    """Write a VTK XML PolyData file (``.vtp``, ASCII data arrays), atomically."""
    x, lines, pdata, cdata = polydata(network)

    def write(fh: IO[Any]) -> None:
        fh.write('<?xml version="1.0"?>\n<VTKFile type="PolyData" version="1.0" byte_order="LittleEndian" '
                 'header_type="UInt64">\n<PolyData>\n')
        fh.write(f'<Piece NumberOfPoints="{x.shape[0]}" NumberOfVerts="0" NumberOfLines="{lines.shape[0]}" '
                 'NumberOfStrips="0" NumberOfPolys="0">\n')
        fh.write("<Points>\n" + _xml_array("Points", x) + "</Points>\n")
        fh.write("<Lines>\n" + _xml_array("connectivity", lines.astype(np.int64))
                 + _xml_array("offsets", 2 * np.arange(1, lines.shape[0] + 1, dtype=np.int64)) + "</Lines>\n")
        fh.write('<PointData Scalars="radius">\n' + "".join(_xml_array(k, v) for k, v in pdata.items())
                 + "</PointData>\n")
        fh.write("<CellData>\n" + "".join(_xml_array(k, v) for k, v in cdata.items()) + "</CellData>\n")
        fh.write("</Piece>\n</PolyData>\n</VTKFile>\n")

    return atomic_write(path, write)


def sniff(path: Path, head: str) -> str | None:
    """``"vtk"`` for a legacy ASCII file written by :func:`write_vtk` (its title line)."""
    info = legacy_header(head)
    return "vtk" if info is not None and info[2] == "ASCII" and info[1].startswith(TITLE) else None


def _array(vtk: LegacyVTK, data: dict[str, DataArray], name: str, section: str) -> DataArray:
    if name not in data:
        raise FormatError(f"{vtk.path}: no {section} array {name!r} (found {sorted(data)}); expected a file written by "
                          "contactopt's write_vtk")
    return data[name]


def read_vtk(path: PathLike, *, cell: PeriodicCell | None = None) -> ContactNetwork:
    """Read a legacy ``.vtk`` file written by :func:`write_vtk` (module docstring).

    Parameters
    ----------
    path : str or os.PathLike
    cell : PeriodicCell, optional
        The periodic cell, which the file does not hold; needed when contacts
        cross it (their lines end at an image of j).

    Returns
    -------
    ContactNetwork
        With the file's forces when it has them; ``meta["not_in_file"]``
        lists the fields that took their defaults.

    Raises
    ------
    FormatError
        For a file that is not one of :func:`write_vtk`'s (missing arrays,
        inconsistent ends), a cylinder boundary, or contacts across a
        periodic boundary without ``cell=``.
    """
    vtk = read_legacy_vtk(path)
    m = re.search(r"(\d)D\s*$", vtk.title)
    if not vtk.title.startswith(TITLE) or m is None or m.group(1) not in "23":
        raise FormatError(f"{vtk.path}: line 2: title {vtk.title!r}; expected '{TITLE} ... particles, ... contacts, 2D|3D' "
                          "(a file written by contactopt's write_vtk)")
    d = int(m.group(1))
    pd, cd = vtk.point_data, vtk.cell_data
    particle = _array(vtk, pd, "particle", "POINT_DATA").ints(vtk.path)
    n_p = int(particle.sum())
    if not (np.all(particle[:n_p] == 1) and np.all(particle[n_p:] == 0)):
        raise FormatError(f"{vtk.path}: array 'particle' must be 1 for the first points (the particles) and 0 for the "
                          "extra points after them")
    lines = vtk.cells.get("LINES")
    n_c = 0 if lines is None else len(lines)
    if lines is not None and np.any(lines.sizes != 2):
        raise FormatError(f"{vtk.path}: line {int(lines.lines[np.flatnonzero(lines.sizes != 2)[0]])}: a contact line "
                          "must join two points")
    ends = np.zeros((0, 2), dtype=np.int64) if lines is None else lines.connectivity.reshape(-1, 2)
    x = vtk.points[:n_p, :d]
    radii = _array(vtk, pd, "radius", "POINT_DATA").values[:n_p, 0]
    ids = _array(vtk, pd, "id", "POINT_DATA").ints(vtk.path)[:n_p]
    vel = _array(vtk, pd, "velocity", "POINT_DATA").values[:n_p, :d]
    if n_c:
        pairs = np.column_stack([_array(vtk, cd, "i", "CELL_DATA").ints(vtk.path),
                                 _array(vtk, cd, "j", "CELL_DATA").ints(vtk.path)])
        normals = _array(vtk, cd, "normal", "CELL_DATA").values[:, :d]
        gaps = _array(vtk, cd, "gap", "CELL_DATA").values[:, 0]
        mu = _array(vtk, cd, "mu", "CELL_DATA").values[:, 0]
        wall = _array(vtk, cd, "wall", "CELL_DATA").ints(vtk.path) == 1
    else:
        pairs, normals, gaps = np.zeros((0, 2), dtype=np.int64), np.zeros((0, d)), np.zeros(0)
        mu, wall = np.zeros(0), np.zeros(0, dtype=bool)
    line_of = np.zeros(0, dtype=np.int64) if lines is None else lines.lines
    boundaries = []
    for k in range(n_p, int(pairs[:, 0].max(initial=n_p - 1)) + 1):
        mine = np.flatnonzero(pairs[:, 0] == k)
        if not mine.size:
            raise FormatError(f"{vtk.path}: boundary body {k} has no contact in the file, so its geometry is unknown")
        nrm = normals[mine]
        if np.abs(nrm - nrm[0]).max() > 1e-9:
            a = int(mine[np.flatnonzero(np.abs(nrm - nrm[0]).max(axis=1) > 1e-9)[0]])
            raise FormatError(f"{vtk.path}: line {int(line_of[a])}: boundary body {k}'s contacts have different "
                              "normals (a cylinder?); the VTK file holds no boundary geometry, read the .npz or .json")
        a0 = int(mine[0])
        j0 = int(pairs[a0, 1])
        plane = x[j0] - (radii[j0] + gaps[a0]) * nrm[0]
        boundaries.append(Wall(plane, nrm[0] / np.linalg.norm(nrm[0]), "fixed", name=f"wall {k - n_p}"))
    shifts = np.zeros((n_c, d), dtype=np.int64)
    image = ~wall & (ends[:, 1] >= n_p) if n_c else np.zeros(0, dtype=bool)
    if np.any(image):
        a = int(np.flatnonzero(image)[0])
        if cell is None:
            raise FormatError(f"{vtk.path}: line {int(line_of[a])}: contact {a} ends at a periodic image of body "
                              f"{int(pairs[a, 1])}; the VTK file holds no cell: pass cell=PeriodicCell(lo, hi, periodic)")
        delta = vtk.points[ends[image, 1], :d] - x[pairs[image, 1]]
        shifts[image] = np.round(delta / cell.lengths).astype(np.int64)
        off = np.abs(delta - shifts[image] * cell.lengths).max(axis=1)
        if off.max() > 1e-9 * cell.lengths.max():
            a = int(np.flatnonzero(image)[int(np.argmax(off))])
            raise FormatError(f"{vtk.path}: line {int(line_of[a])}: contact {a} ends {float(off.max()):.3g} away from "
                              f"every image of body {int(pairs[a, 1])} in the cell {cell.lengths.tolist()}")
    points = None
    if np.any(wall):
        image_j = x[pairs[:, 1]] + (0.0 if cell is None else shifts * cell.lengths)
        points = image_j - (radii[pairs[:, 1]] + 0.5 * gaps)[:, None] * normals  # the network's default
        points[wall] = vtk.points[ends[wall, 0], :d]
    missing = ["masses", "inertia", "spins", "loads", "torques", "boundary DOF kinds, loads and masses",
               "boundary bodies without contacts"]
    if cell is not None:
        missing.append("cell (given as cell=)")
    meta: dict[str, Any] = {"format": "vtk", "source": str(vtk.path), "not_in_file": missing}
    unit = re.search(r"forces in (\S+),", vtk.title)
    if unit is not None:
        meta["force_unit"] = unit.group(1)
    else:  # written before the title held the unit
        missing.append("force unit (N assumed)")
    try:
        net = ContactNetwork(x, radii, pairs, velocities=vel, ids=ids, boundaries=boundaries, normals=normals,
                             points=points, gaps=gaps, mu=mu, shifts=shifts, cell=cell, meta=meta)
    except NetworkError as exc:
        raise FormatError(f"{vtk.path}: the file does not describe a valid network: {exc}") from exc
    if "normal_force" not in cd or "force" not in cd:
        return net
    r = np.zeros((n_c, d))
    r[:, 0] = cd["normal_force"].values[:, 0]
    r[:, 1:] = np.einsum("akl,al->ak", net.basis[:, 1:], cd["force"].values[:, :d])
    return net.replace(forces=r)
