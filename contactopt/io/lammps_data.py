"""LAMMPS ``read_data`` files of the particles (``atom_style sphere``).

So that a contactopt packing can be continued in LAMMPS::

    atom_style sphere
    dimension  3            # or 2
    boundary   p p p        # as written in the file's header comment
    read_data  packing.data

Layout written by :func:`write_lammps_data`::

    LAMMPS data file (contactopt): <n> spheres, <d>D, boundary <flags>

    <n> atoms
    1 atom types

    <xlo> <xhi> xlo xhi
    <ylo> <yhi> ylo yhi
    <zlo> <zhi> zlo zhi

    Atoms # sphere

    <id> 1 <diameter> <density> <x> <y> <z> 0 0 0
    ...

    Velocities

    <id> <vx> <vy> <vz> <wx> <wy> <wz>
    ...

LAMMPS sets ``mass = density * 4/3 pi R^3`` for ``atom_style sphere`` (in 2D
too), so the density written is ``m / (4/3 pi R^3)``: LAMMPS gets the
network's masses back. Box: the periodic cell if there is one (non-periodic
directions become ``f``), else the particles' bounding box (``f f f``); in 2D
``z`` is 0 and the box's z-extent is +/- the largest radius, as LAMMPS wants
for ``dimension 2``. Atom ids must be positive in LAMMPS: the network's ids
are written as they are when they all are, else as ``1..n`` in particle order
(the header comment says which). Boundary bodies and contacts are not part of
a data file; they are listed as a comment count only.

Reading
-------
:func:`read_lammps_data` reads ``atom_style sphere`` data files (this layout,
or any LAMMPS one with ``Atoms # sphere`` rows ``id type diameter density x y
z [ix iy iz]`` and an optional ``Velocities`` section): particles only, no
contacts (``meta["contacts"]`` says so; :func:`contactopt.detect_contacts`
finds them). Masses are ``density * 4/3 pi R^3``, inertia ``2/5 m R^2``. The
box becomes a periodic cell in the directions given by ``boundary=`` (e.g.
``"p p p"``), else by the ``boundary`` of this writer's header comment; without
either, the packing is read as non-periodic. The dimension is 2 when every
``z`` and ``vz`` is zero, or as ``dim=`` says.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from ..errors import FormatError
from ..network import ContactNetwork, PeriodicCell
from ._files import PathLike, atomic_write
from .lammps import _box, _xyz, lammps_ids

__all__ = ["write_lammps_data", "read_lammps_data", "sniff"]


def write_lammps_data(network: ContactNetwork, path: PathLike) -> Path:
    """Write the particles of ``network`` as a LAMMPS ``read_data`` file (module docstring).

    Parameters
    ----------
    network : ContactNetwork
    path : str or os.PathLike
        Destination (conventionally ``*.data``).

    Returns
    -------
    Path
    """
    lo, hi, flags = _box(network)
    ids, id_note = lammps_ids(network)
    x, v = _xyz(network.positions), _xyz(network.velocities)
    w = network.spins if network.dim == 3 else np.column_stack([np.zeros((network.n_particles, 2)), network.spins])
    density = network.masses / (4.0 / 3.0 * np.pi * network.radii**3)
    boundary = " ".join(f[0] for f in flags)

    def write(fh: IO[Any]) -> None:
        fh.write(f"LAMMPS data file (contactopt): {network.n_particles} spheres, {network.dim}D, boundary {boundary}, "
                 f"{id_note}; {network.n_boundaries} boundary bodies and {network.n_contacts} contacts not included\n\n")
        fh.write(f"{network.n_particles} atoms\n1 atom types\n\n")
        for a, ax in enumerate("xyz"):
            fh.write(f"{float(lo[a])!r} {float(hi[a])!r} {ax}lo {ax}hi\n")
        fh.write("\nAtoms # sphere\n\n")
        for p in range(network.n_particles):
            fh.write(f"{int(ids[p])} 1 {2.0 * float(network.radii[p])!r} {float(density[p])!r} "
                     + " ".join(repr(float(c)) for c in x[p]) + " 0 0 0\n")
        fh.write("\nVelocities\n\n")
        for p in range(network.n_particles):
            fh.write(f"{int(ids[p])} " + " ".join(repr(float(c)) for c in (*v[p], *w[p])) + "\n")

    return atomic_write(path, write)


_COUNT = re.compile(r"^\s*(\d+)\s+atoms\s*$", re.MULTILINE)
_SECTIONS = ("Atoms", "Velocities", "Masses", "Bonds", "Angles", "Dihedrals", "Impropers", "Ellipsoids", "Lines",
             "Triangles", "Bodies", "Pair Coeffs", "PairIJ Coeffs")


def sniff(path: Path, head: str) -> str | None:
    """``"lammps-data"`` for a ``*.data`` / ``*.lmp`` file with an ``N atoms`` header line."""
    if path.suffix.lower() in (".data", ".lmp") and _COUNT.search(head):
        return "lammps-data"
    return None


def _section(lines: list[str], name: str, n: int, width: tuple[int, ...], path: Path) -> NDArray[np.float64] | None:
    starts = [k for k, ln in enumerate(lines) if ln.split("#")[0].strip() == name]
    if not starts:
        return None
    k = starts[0] + 1
    while k < len(lines) and not lines[k].strip():
        k += 1
    rows = []
    for r in range(n):
        if k + r >= len(lines) or not lines[k + r].strip():
            raise FormatError(f"{path}: line {k + r + 1}: section {name!r} ends after {r} of {n} rows "
                              "(truncated file?)")
        fields = lines[k + r].split("#")[0].split()
        if len(fields) not in width:
            raise FormatError(f"{path}: line {k + r + 1}: {len(fields)} fields in section {name!r}, expected "
                              f"{' or '.join(str(w) for w in width)} (atom_style sphere)")
        try:
            vals = [float(v) for v in fields[: min(width)]]
        except ValueError:
            raise FormatError(f"{path}: line {k + r + 1}: non-numeric field in section {name!r}: "
                              f"{lines[k + r]!r}") from None
        if not all(np.isfinite(vals)):
            raise FormatError(f"{path}: line {k + r + 1}: NaN or inf in section {name!r}; expected finite numbers")
        rows.append(vals)
    return np.array(rows, dtype=float).reshape(n, min(width))


def read_lammps_data(path: PathLike, *, boundary: str | None = None, dim: int | None = None) -> ContactNetwork:
    """Read the particles of a LAMMPS ``atom_style sphere`` data file (module docstring).

    Parameters
    ----------
    path : path
    boundary : str, optional
        LAMMPS boundary flags, e.g. ``"p p p"``; default from this writer's
        header comment, else non-periodic.
    dim : {2, 3}, optional
        Force the dimension (inferred from ``z`` when omitted).

    Returns
    -------
    ContactNetwork
        Particles only (no contacts).
    """
    p = Path(path)
    try:
        lines = p.read_text(encoding="utf-8").splitlines()
    except FileNotFoundError:
        raise FormatError(f"{p}: no such file") from None
    text = "\n".join(lines[:50])
    m = _COUNT.search(text)
    if m is None:
        raise FormatError(f"{p}: no 'N atoms' line in the header; not a LAMMPS data file")
    n = int(m.group(1))
    lo, hi = np.zeros(3), np.ones(3)
    for a, ax in enumerate("xyz"):
        box = [ln for ln in lines[:50] if ln.split("#")[0].split()[2:4] == [f"{ax}lo", f"{ax}hi"]]
        if not box:
            raise FormatError(f"{p}: header line '<lo> <hi> {ax}lo {ax}hi' is missing")
        lo[a], hi[a] = (float(v) for v in box[0].split()[:2])
    style = [ln for ln in lines if ln.split("#")[0].strip() == "Atoms"]
    if style and "#" in style[0] and style[0].split("#")[1].strip() not in ("sphere", ""):
        raise FormatError(f"{p}: Atoms section of style {style[0].split('#')[1].strip()!r}; expected 'sphere'")
    atoms = _section(lines, "Atoms", n, (7, 10), p)
    if atoms is None:
        raise FormatError(f"{p}: no 'Atoms' section")
    vel = _section(lines, "Velocities", n, (7,), p)
    ids = atoms[:, 0].astype(np.int64)
    if vel is not None:  # rows in the Atoms order, matched by id
        by_id = np.argsort(vel[:, 0], kind="stable")
        pos = np.searchsorted(vel[by_id, 0], atoms[:, 0])
        pos = np.clip(pos, 0, n - 1)
        if not np.array_equal(vel[by_id[pos], 0], atoms[:, 0]):
            raise FormatError(f"{p}: the Velocities section lists other atom ids than the Atoms section")
        vel = vel[by_id[pos]]
    R = 0.5 * atoms[:, 2]
    mass = atoms[:, 3] * 4.0 / 3.0 * np.pi * R**3
    x = atoms[:, 4:7]
    v = np.zeros((n, 3)) if vel is None else vel[:, 1:4]
    w = np.zeros((n, 3)) if vel is None else vel[:, 4:7]
    if dim is None:
        dim = 2 if not np.any(x[:, 2]) and not np.any(v[:, 2]) else 3
    if dim == 2 and (np.any(x[:, 2]) or np.any(v[:, 2])):
        raise FormatError(f"{p}: nonzero z or vz in a 2D read; a 2D data file has z = 0 (a 3D file read as 2D?)")
    if boundary is None:
        found = re.search(r"boundary ([pfsm]) ([pfsm]) ([pfsm])", lines[0] if lines else "")
        boundary = " ".join(found.groups()) if found else "f f f"
    flags = boundary.split()
    if len(flags) != 3 or any(f[0] not in "pfsm" for f in flags):
        raise FormatError(f"boundary: expected three LAMMPS flags such as 'p p p', got {boundary!r}")
    periodic = np.array([f[0] == "p" for f in flags])[:dim]
    cell = PeriodicCell(lo[:dim], hi[:dim], periodic) if np.any(periodic) else None
    try:
        return ContactNetwork(
            x[:, :dim], R, masses=mass, inertia=0.4 * mass * R**2, velocities=v[:, :dim],
            spins=w[:, 2:] if dim == 2 else w, ids=ids, cell=cell,
            meta={"format": "lammps-data", "files": [str(p)], "boundary": boundary,
                  "contacts": "none: a data file holds particles only"},
        )
    except ValueError as exc:
        raise FormatError(f"{p}: the Atoms section does not describe valid particles: {exc}") from exc
