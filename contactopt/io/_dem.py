"""Shared last step of the DEM readers: contacts in contactopt's conventions,
measured forces in the local frames, and the default load.

Every reader turns its file's rows into particle arrays and, per contact, the
two bodies as the file lists them, the normal force, and the tangential force
on the *second* listed body (global vector, or local component in 2D). This
module then

* orders each pair as docs/design.md section 2 asks (particles ``i < j``, a
  boundary body first); swapping a pair reverses the force on j, so a global
  tangential vector changes sign and a 2D local component does not (``n`` and
  ``t`` both flip);
* builds the contact geometry (normals from the centres, minimum-image shifts
  in a periodic cell) and projects the tangential force on the tangent basis
  of :mod:`contactopt.frames`; the normal force is kept as the file gives it;
* sets the default load that makes the packing a static problem: a periodic
  cell gets the symmetric mean stress of the file's forces
  (:func:`contactopt.stress.stress_tensor`, ``volume="cell"``) and particles zero loads, or
  their weight ``m g`` when the reader knows the gravity; a boundary body
  with loaded DOFs gets, on those DOFs, the file's total reaction on it (the
  sum of the forces it exerts on its particles);
* records in ``meta`` the source files, the conventions used and the file
  forces' static imbalance (:func:`contactopt.io.quality.static_imbalance`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from ..bodies import Boundary, Cylinder, Wall
from ..errors import FormatError, NetworkError
from ..network import ContactNetwork, PeriodicCell
from ..stress import stress_tensor
from .quality import static_imbalance

__all__ = ["build_network", "check_pairs", "index_ids"]


def index_ids(ids: NDArray[np.int64], contact_ids: NDArray[np.int64], source: str, lines: NDArray[np.int64],
              column: str, table: str) -> NDArray[np.int64]:
    """Particle index of each id in ``contact_ids``; an unknown id is an error
    naming the contact file's line and column."""
    order = np.argsort(ids, kind="stable")
    pos = np.searchsorted(ids[order], contact_ids)
    pos = np.clip(pos, 0, len(ids) - 1)
    found = ids[order][pos] == contact_ids
    if not np.all(found):
        k = int(np.flatnonzero(~found)[0])
        raise FormatError(
            f"{source}: line {int(lines[k])}, column {column!r}: id {int(contact_ids[k])} is not in the particle "
            f"table {table} ({int((~found).sum())} contact(s) refer to missing ids)"
        )
    return order[pos].astype(np.int64)


def check_pairs(pairs: NDArray[np.int64], shifts: NDArray[np.int64] | None, source: str,
                lines: NDArray[np.int64]) -> None:
    """Self-contacts and repeated pairs (same image) are errors naming the lines."""
    self_c = np.flatnonzero(pairs[:, 0] == pairs[:, 1])
    if self_c.size:
        k = int(self_c[0])
        raise FormatError(f"{source}: line {int(lines[k])}: contact joins body {int(pairs[k, 0])} to itself")
    key = np.sort(pairs, axis=1)
    rows = key if shifts is None else np.hstack([key, np.abs(shifts)])
    if shifts is None:  # one integer per pair (lexicographic) so that numpy sorts a 1-D array
        flat = key[:, 0] * (int(key.max(initial=0)) + 1) + key[:, 1]
        _, first, counts = np.unique(flat, return_index=True, return_counts=True)
    else:
        _, first, counts = np.unique(rows, axis=0, return_index=True, return_counts=True)
    if np.any(counts > 1):
        dup = rows[first[counts > 1][0]]
        same = np.flatnonzero(np.all(rows == dup, axis=1))
        raise FormatError(f"{source}: lines {int(lines[same[0]])} and {int(lines[same[1]])} list the same contact "
                          f"(bodies {int(pairs[same[0], 0])}, {int(pairs[same[0], 1])}); each contact appears once")


def _with_load(b: Boundary, load: NDArray[np.float64]) -> Boundary:
    full = np.where([k == "loaded" for k in b.dofs], load, 0.0)
    if isinstance(b, Wall):
        return Wall(b.point, b.normal, b.dofs, full, b.velocity, b.mass, b.name)
    return Cylinder(b.point, b.axis, b.radius, b.dofs, full, b.velocity, b.mass, b.name)


def build_network(
    source: str,
    *,
    positions: NDArray[np.float64],
    radii: NDArray[np.float64],
    ids: NDArray[np.int64],
    pairs: NDArray[np.int64],
    lines: NDArray[np.int64],
    normal_force: NDArray[np.float64],
    tangential: NDArray[np.float64] | None,
    tangential_frame: Literal["global", "local"] = "global",
    masses: NDArray[np.float64] | None = None,
    inertia: NDArray[np.float64] | None = None,
    velocities: NDArray[np.float64] | None = None,
    spins: NDArray[np.float64] | None = None,
    boundaries: Sequence[Boundary] = (),
    gaps: NDArray[np.float64] | None = None,
    points: NDArray[np.float64] | None = None,
    cell: PeriodicCell | None = None,
    mu: float | NDArray[np.float64] = 0.0,
    density: float = 2600.0,
    gravity: NDArray[np.float64] | None = None,
    meta: dict[str, Any] | None = None,
) -> ContactNetwork:
    """A network from a DEM file's rows (see the module docstring).

    Parameters
    ----------
    source : str
        File name(s) for messages.
    pairs : (n_c, 2) int
        Body indices as the file lists them (particles ``0..n_p-1``, then
        boundary bodies).
    lines : (n_c,) int
        Line of each contact in its file (for messages).
    normal_force : (n_c,) float
        Normal force, repulsive positive.
    tangential : (n_c, d) global vectors or (n_c, d-1) local components, or None
        Tangential force on the second listed body; local components must be
        in contactopt's tangent basis of the *listed* order (2D only).
    gaps, points : optional
        The file's own gaps / contact points (kept as given).
    gravity : (d,) float, optional
        Particle loads ``m g``; default zero loads.
    """
    n_c, d = pairs.shape[0], positions.shape[1]
    pr = pairs.astype(np.int64).copy()
    n_p = positions.shape[0]
    swap = ((pr[:, 0] < n_p) & (pr[:, 1] < n_p) & (pr[:, 0] > pr[:, 1])) | ((pr[:, 1] >= n_p) & (pr[:, 0] < n_p))
    pr[swap] = pr[swap][:, ::-1]
    tan = None if tangential is None else np.array(tangential, dtype=float).reshape(n_c, -1)
    if tan is not None and tangential_frame == "global":
        tan[swap] *= -1.0
    elif tan is not None and d == 3:
        raise FormatError(f"{source}: local tangential components are only taken in 2D")
    free_cell = None if cell is None else PeriodicCell(cell.lo, cell.hi, cell.periodic)
    try:
        geo = ContactNetwork(positions, radii, pr, masses=masses, density=density, inertia=inertia,
                             velocities=velocities, spins=spins, ids=ids, boundaries=boundaries,
                             gaps=gaps, points=points, cell=free_cell, mu=mu)
    except NetworkError as exc:
        raise FormatError(f"{source}: the file does not describe a valid packing: {exc}") from exc
    r = np.zeros((n_c, d))
    r[:, 0] = normal_force
    if tan is not None:
        if tangential_frame == "global":
            r[:, 1:] = np.einsum("akl,al->ak", geo.basis[:, 1:], tan)
        else:
            r[:, 1:] = tan
    stress = None
    if free_cell is not None and np.any(free_cell.periodic):
        stress = stress_tensor(geo, r, volume="cell")
    bnd = []
    for k, b in enumerate(geo.boundaries):
        if len(b.loaded_dofs):
            sel = pr[:, 0] == n_p + k
            b = _with_load(b, np.einsum("akl,ak->al", geo.basis[sel], r[sel]).sum(axis=0))  # its forces on j
        bnd.append(b)
    info = dict(meta or {})
    info["source"] = source
    loads = None if gravity is None else geo.masses[:, None] * np.asarray(gravity, dtype=float)[None, :]
    try:
        full_cell = None if free_cell is None else PeriodicCell(free_cell.lo, free_cell.hi, free_cell.periodic, stress)
        if np.all(np.isfinite(r)) and (loads is None or np.all(np.isfinite(loads))):
            # geo holds the validated geometry; finite forces and loads keep every invariant, so the
            # arrays are shared instead of copied and checked again (linear memory at 10^6 contacts)
            extra = {} if loads is None else {"loads": loads}
            net = geo._derived(boundaries=bnd, normals=geo.normals, forces=r, cell=full_cell, meta=info, **extra)
        else:  # the constructor names the non-finite value
            net = ContactNetwork(
                geo.positions, geo.radii, geo.pairs, masses=geo.masses, inertia=geo.inertia,
                velocities=geo.velocities, spins=geo.spins, ids=geo.ids, boundaries=bnd, normals=geo.normals,
                points=geo.points, gaps=geo.gaps, mu=geo.mu, forces=r, shifts=geo.shifts, loads=loads,
                cell=full_cell, meta=info,
            )
    except NetworkError as exc:
        raise FormatError(f"{source}: the file does not describe a valid packing: {exc}") from exc
    del geo, r, tan, pr  # copied or shared by net: free their frames and copies before the imbalance's
    imb = static_imbalance(net, friction=True)
    net.meta["static_imbalance"] = imb.as_dict()
    return net
