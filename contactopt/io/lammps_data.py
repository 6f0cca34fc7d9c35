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
(``meta`` in the header comment says which). Boundary bodies and contacts are
not part of a data file; they are listed as a comment count only.
"""

from __future__ import annotations

from pathlib import Path
from typing import IO, Any

import numpy as np

from ..network import ContactNetwork
from ._files import PathLike, atomic_write
from .lammps import _box, _xyz

__all__ = ["write_lammps_data"]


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
    ids = network.ids if np.all(network.ids > 0) else np.arange(1, network.n_particles + 1)
    id_note = "network ids" if np.all(network.ids > 0) else "ids 1..n in particle order (network ids include <= 0)"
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
