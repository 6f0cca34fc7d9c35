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
"""

from __future__ import annotations

from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from ..network import ContactNetwork
from ._files import PathLike, atomic_write

__all__ = ["write_vtk", "write_vtp", "polydata"]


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
                 f"{network.dim}D\nASCII\nDATASET POLYDATA\n")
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
