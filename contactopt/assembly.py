"""Sparse equilibrium matrix H, load vector F, mass matrix M and Delassus W.

Formulation
-----------
For contact ``a`` between bodies i and j with local basis rows ``e_k``
(``e_0 = n``) and lever arms ``l_i, l_j`` (contact point minus centre),

.. math::

    u_{a,k} = e_k \\cdot (v_j + \\omega_j \\times l_j - v_i - \\omega_i \\times l_i)
              + e_k \\cdot (\\dot E\\, b_a),

the last term only in a periodic cell whose strain is free (``b_a`` the
minimum-image branch vector, ``\\dot E`` the symmetric strain rate). The
generalised velocity ``v`` stacks, in this order, per particle ``d``
translations (then, with friction, 1 (2D) or 3 (3D) rotations), the *loaded*
translational DOFs of the boundary bodies, and the cell strain components
``(alpha, beta)``, alpha <= beta, of the periodic directions. ``u = H^T v``
and, by duality of power, ``H r`` is the generalised contact force: on a
particle, the sum of the contact forces (and torques) it receives; on a cell
strain DOF ``(alpha, beta)``, ``sum_a sym(f_a (x) b_a)_{alpha beta} = V
sym(sigma)_{alpha beta}`` (Love--Weber, compression positive; the stress
is computed by :func:`contactopt.stress.stress_tensor` with ``volume="cell"``). Static
equilibrium on the free DOFs is

.. math::  H r + F = 0,

with ``F`` the external loads: particle forces and torques, boundary loads,
and ``-V sym(sigma_0)`` on the cell DOFs. The off-diagonal strain coordinate is
the engineering shear rate ``2 E_{alpha beta}``, so the cell rows carry
``sym(sigma)_{alpha beta}`` itself.

Frictionless problems (``friction=False``) use the normal column only
(``m = 1``) and no rotation DOFs: normal forces on disks/spheres pass through the
centres. Frictional problems use ``m = d`` columns per contact.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from .bodies import Boundary
from .errors import NetworkError
from .network import ContactNetwork

__all__ = [
    "DofMap",
    "dof_map",
    "equilibrium_matrix",
    "load_vector",
    "mass_vector",
    "delassus",
    "velocity_vector",
    "relative_velocity",
    "body_residuals",
]

KIND_TRANSLATION = 0
KIND_ROTATION = 1
KIND_STRAIN = 2


@dataclass(frozen=True, eq=False)
class DofMap:
    """Map between generalised DOFs and (body, component).

    Attributes
    ----------
    body : (n_dof,) int
        Body index (particles, then boundaries), ``-1`` for cell strain DOFs.
    kind : (n_dof,) int
        0 translation, 1 rotation, 2 cell strain.
    component : (n_dof,) int
        Axis for translations/rotations (2D rotation: 0), index into
        :meth:`contactopt.PeriodicCell.strain_components` for strain DOFs.
    scale : (n_dof,) float
        Length that turns the DOF's generalised force into a force: 1 for
        translations, the particle radius for rotations (torque / R), the cell's
        mean length ``V^(1/d)`` for strain rows (V sigma / L is a force).
    particle_translation : (n_p, d) int
        Row of each particle translation.
    particle_rotation : (n_p, n_rot) int or None
        Row of each particle rotation (friction only).
    friction : bool
        Whether rotations are present.
    """

    body: NDArray[np.int64]
    kind: NDArray[np.int64]
    component: NDArray[np.int64]
    scale: NDArray[np.float64]
    particle_translation: NDArray[np.int64]
    particle_rotation: NDArray[np.int64] | None
    friction: bool

    @property
    def n_dof(self) -> int:
        return int(self.body.shape[0])

    def label(self, k: int) -> str:
        """Readable name of DOF ``k``."""
        kind = ("translation", "rotation", "strain")[int(self.kind[k])]
        if self.body[k] < 0:
            return f"cell strain component {int(self.component[k])}"
        return f"body {int(self.body[k])} {kind} {int(self.component[k])}"


def dof_map(network: ContactNetwork, friction: bool = False) -> DofMap:
    """The DOF ordering of :func:`equilibrium_matrix` (see the module docstring).

    Computed once per network and friction switch (a network is not changed in
    place: :meth:`ContactNetwork.replace` makes a new one).
    """
    cache = network.__dict__.setdefault("_dof_maps", {})
    if friction not in cache:
        cache[friction] = _dof_map(network, friction)
    return cache[friction]


def _dof_map(network: ContactNetwork, friction: bool) -> DofMap:
    n_p, d = network.n_particles, network.dim
    n_rot = (1 if d == 2 else 3) if friction else 0
    per = d + n_rot
    body = [np.repeat(np.arange(n_p), per)]
    kind = [np.tile(np.r_[np.zeros(d, dtype=np.int64), np.ones(n_rot, dtype=np.int64)], n_p)]
    comp = [np.tile(np.r_[np.arange(d), np.arange(n_rot)], n_p)]
    scale = [np.tile(np.r_[np.ones(d), np.ones(n_rot)], n_p)]
    if n_rot:
        scale[0] = scale[0].reshape(n_p, per)
        scale[0][:, d:] = network.radii[:, None]
        scale[0] = scale[0].ravel()
    for k, b in enumerate(network.boundaries):
        ld = b.loaded_dofs
        body.append(np.full(ld.size, n_p + k))
        kind.append(np.zeros(ld.size, dtype=np.int64))
        comp.append(ld)
        scale.append(np.ones(ld.size))
    cell = network.cell
    if cell is not None and cell.stress is not None:
        ncomp = len(cell.strain_components())
        body.append(np.full(ncomp, -1))
        kind.append(np.full(ncomp, KIND_STRAIN))
        comp.append(np.arange(ncomp))
        scale.append(np.full(ncomp, cell.volume ** (1.0 / d)))
    rows = np.arange(n_p * per).reshape(n_p, per)
    return DofMap(
        body=np.concatenate(body).astype(np.int64),
        kind=np.concatenate(kind).astype(np.int64),
        component=np.concatenate(comp).astype(np.int64),
        scale=np.concatenate(scale),
        particle_translation=rows[:, :d].copy(),
        particle_rotation=rows[:, d:].copy() if n_rot else None,
        friction=friction,
    )


def _boundary_rows(network: ContactNetwork, dofs: DofMap) -> dict[tuple[int, int], int]:
    """Row of each loaded boundary DOF, keyed by (body, axis)."""
    sel = (dofs.body >= network.n_particles) & (dofs.kind == KIND_TRANSLATION)
    return {(int(b), int(c)): int(r) for r, b, c in zip(np.flatnonzero(sel), dofs.body[sel], dofs.component[sel])}


def equilibrium_matrix(network: ContactNetwork, friction: bool = False) -> sp.csr_matrix:
    """Sparse equilibrium matrix H (n_dof x n_c*m), static equilibrium H r + F = 0.

    Parameters
    ----------
    network : ContactNetwork
        The contact network.
    friction : bool
        False: one normal column per contact, translations only. True: ``d``
        columns per contact (normal first, then the tangent basis of
        :mod:`contactopt.frames`) and rotation DOFs.

    Returns
    -------
    H : scipy.sparse.csr_matrix
        Rows ordered as :func:`dof_map`; column ``a*m + k`` is component k of
        contact a's local reaction.

    Notes
    -----
    ``H^T v`` is the local relative velocity of every contact (module
    docstring), which :func:`relative_velocity` computes directly; the tests
    hold the two against each other.
    """
    return _columns(network, dof_map(network, friction), friction, slice(None))


def _columns(network: ContactNetwork, dofs: DofMap, friction: bool, part: slice) -> sp.csr_matrix:
    """The columns of H for the contacts ``part`` (a range), as an (n_dof, len * m) matrix."""
    d, n_p = network.dim, network.n_particles
    m = d if friction else 1
    basis = network.basis[part, :m]  # (n_c, m, d)
    n_c = basis.shape[0]
    rows: list[NDArray[np.int64]] = []
    cols: list[NDArray[np.int64]] = []
    vals: list[NDArray[np.float64]] = []
    col = (np.arange(n_c)[:, None] * m + np.arange(m)[None, :])  # (n_c, m)
    i, j = network.pairs[part, 0], network.pairs[part, 1]
    pp = i < n_p
    # translations of j (always a particle)
    for ax in range(d):
        rows.append(np.repeat(dofs.particle_translation[j, ax], m))
        cols.append(col.ravel())
        vals.append(basis[:, :, ax].ravel())
        rows.append(np.repeat(dofs.particle_translation[i[pp], ax], m))
        cols.append(col[pp].ravel())
        vals.append(-basis[pp, :, ax].ravel())
    # loaded boundary DOFs of i
    brow = _boundary_rows(network, dofs)
    for (b, ax), r in brow.items():
        sel = i == b
        rows.append(np.full(int(sel.sum()) * m, r))
        cols.append(col[sel].ravel())
        vals.append(-basis[sel, :, ax].ravel())
    # rotations: e_k . (w x l) = w . (l x e_k)
    if friction and dofs.particle_rotation is not None:
        l_i, l_j = network.lever_arms(part)
        if d == 2:
            lxe_j = l_j[:, None, 0] * basis[:, :, 1] - l_j[:, None, 1] * basis[:, :, 0]
            lxe_i = l_i[:, None, 0] * basis[:, :, 1] - l_i[:, None, 1] * basis[:, :, 0]
            rows.append(np.repeat(dofs.particle_rotation[j, 0], m))
            cols.append(col.ravel())
            vals.append(lxe_j.ravel())
            rows.append(np.repeat(dofs.particle_rotation[i[pp], 0], m))
            cols.append(col[pp].ravel())
            vals.append(-lxe_i[pp].ravel())
        else:
            lxe_j = np.cross(l_j[:, None, :], basis)
            lxe_i = np.cross(l_i[:, None, :], basis)
            for ax in range(3):
                rows.append(np.repeat(dofs.particle_rotation[j, ax], m))
                cols.append(col.ravel())
                vals.append(lxe_j[:, :, ax].ravel())
                rows.append(np.repeat(dofs.particle_rotation[i[pp], ax], m))
                cols.append(col[pp].ravel())
                vals.append(-lxe_i[pp, :, ax].ravel())
    # cell strain: u_k += e_k . (E b), E = sym basis of (alpha, beta)
    cell = network.cell
    if cell is not None and cell.stress is not None and cell.periodic.any():
        bv = network.branch_vectors[part]
        first = int(np.flatnonzero(dofs.kind == KIND_STRAIN)[0])
        for c, (al, be) in enumerate(cell.strain_components()):
            if al == be:
                coef = basis[:, :, al] * bv[:, None, al]
            else:
                coef = 0.5 * (basis[:, :, al] * bv[:, None, be] + basis[:, :, be] * bv[:, None, al])
            rows.append(np.full(n_c * m, first + c))
            cols.append(col.ravel())
            vals.append(coef.ravel())
    H = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(dofs.n_dof, n_c * m),
    ).tocsr()
    H.sum_duplicates()
    H.eliminate_zeros()
    return H


def _on_dofs(network: ContactNetwork, dofs: DofMap, translation: ArrayLike, rotation: ArrayLike,
             boundary: Callable[[Boundary, int], float]) -> NDArray[np.float64]:
    """A vector on the DOFs of ``dofs``: per-particle ``translation`` and ``rotation`` values (the
    rotation rows only with friction) and ``boundary(body, axis)`` on each loaded boundary DOF."""
    out = np.zeros(dofs.n_dof)
    out[dofs.particle_translation.ravel()] = np.ravel(translation)
    if dofs.particle_rotation is not None:
        out[dofs.particle_rotation.ravel()] = np.ravel(rotation)
    for (b, ax), r in _boundary_rows(network, dofs).items():
        out[r] = boundary(network.boundaries[b - network.n_particles], ax)
    return out


def load_vector(network: ContactNetwork, friction: bool = False) -> NDArray[np.float64]:
    """External load F on the DOFs of :func:`dof_map` (H r + F = 0 at equilibrium)."""
    dofs = dof_map(network, friction)
    F = _on_dofs(network, dofs, network.loads, network.torques, lambda b, ax: b.load[ax])
    cell = network.cell
    if cell is not None and cell.stress is not None and cell.periodic.any():
        first = int(np.flatnonzero(dofs.kind == KIND_STRAIN)[0])
        for c, (al, be) in enumerate(cell.strain_components()):
            F[first + c] = -cell.volume * cell.stress[al, be]
    return F


def mass_vector(network: ContactNetwork, friction: bool = False) -> NDArray[np.float64]:
    """Diagonal of the mass matrix M on the DOFs of :func:`dof_map`.

    Particle masses and moments of inertia, boundary masses on loaded DOFs.
    Cell strain DOFs have no inertia: they raise an error here (dynamics in a
    stress-controlled periodic cell is not modelled).
    """
    dofs = dof_map(network, friction)
    if np.any(dofs.kind == KIND_STRAIN):
        raise NetworkError("mass_vector: a stress-controlled periodic cell has no inertia; fix the cell for dynamics")
    n_rot = dofs.particle_rotation.shape[1] if dofs.particle_rotation is not None else 0
    return _on_dofs(network, dofs, np.repeat(network.masses, network.dim), np.repeat(network.inertia, n_rot),
                    lambda b, _ax: b.mass)


def velocity_vector(network: ContactNetwork, friction: bool = False) -> NDArray[np.float64]:
    """Generalised velocity ``v`` on the DOFs of :func:`dof_map` (so that ``H^T v`` is the contacts' relative
    velocity): particle velocities, spins with friction, and the current velocity of each loaded boundary
    DOF. Driven boundary DOFs are not unknowns; their imposed velocity enters ``u`` apart (``w``)."""
    return _on_dofs(network, dof_map(network, friction), network.velocities, network.spins,
                    lambda b, ax: b.velocity[ax])


def delassus(network: ContactNetwork, friction: bool = False, H: sp.spmatrix | None = None) -> sp.csr_matrix:
    """Delassus operator W = H^T M^-1 H (n_c*m square, PSD, singular when hyperstatic)."""
    H = equilibrium_matrix(network, friction) if H is None else H
    Minv = sp.diags(1.0 / mass_vector(network, friction))
    return (H.T @ Minv @ H).tocsr()


def relative_velocity(
    network: ContactNetwork,
    velocities: ArrayLike,
    spins: ArrayLike | None = None,
    boundary_velocities: ArrayLike | None = None,
    strain_rate: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """Local relative velocities (n_c, d) computed directly from body velocities.

    ``u_a = [n, t]^T (v_j + w_j x l_j - v_i - w_i x l_i) + [n, t]^T (E b_a)``.
    This is the reference that ``H^T v`` must reproduce.

    Parameters
    ----------
    velocities : (n_p, d)
    spins : (n_p, 1 | 3), optional
    boundary_velocities : (n_b, d), optional
    strain_rate : (d, d), optional
        Symmetric homogeneous strain rate of the periodic cell.
    """
    n_p, d = network.n_particles, network.dim
    v = np.asarray(velocities, dtype=float).reshape(n_p, d)
    vb = np.zeros((network.n_boundaries, d)) if boundary_velocities is None else np.asarray(boundary_velocities, float)
    vall = np.vstack([v, vb])
    i, j = network.pairs[:, 0], network.pairs[:, 1]
    g = vall[j] - vall[i]
    if spins is not None:
        w = np.asarray(spins, dtype=float).reshape(n_p, -1)
        wall = np.vstack([w, np.zeros((network.n_boundaries, w.shape[1]))])
        l_i, l_j = network.lever_arms()
        if d == 2:
            def wx(wv: NDArray[np.float64], lv: NDArray[np.float64]) -> NDArray[np.float64]:
                return wv[:, :1] * np.stack([-lv[:, 1], lv[:, 0]], axis=1)
        else:
            def wx(wv: NDArray[np.float64], lv: NDArray[np.float64]) -> NDArray[np.float64]:
                return np.cross(wv, lv)
        g = g + wx(wall[j], l_j) - wx(wall[i], l_i)
    if strain_rate is not None:
        E = np.asarray(strain_rate, dtype=float)
        g = g + network.branch_vectors @ E.T
    return np.einsum("akl,al->ak", network.basis, g)


def body_residuals(
    network: ContactNetwork, r: ArrayLike, friction: bool | None = None
) -> NDArray[np.float64]:
    """Per-DOF equilibrium residual ``(H r + F) / scale`` (forces, torque / R).

    ``r`` is (n_c, m) with m = 1 (frictionless) or d; ``friction`` defaults to
    ``m > 1``.
    """
    rr = np.asarray(r, dtype=float)
    rr = rr[:, None] if rr.ndim == 1 else rr
    fr = rr.shape[1] > 1 if friction is None else friction
    m = network.dim if fr else 1
    if rr.shape[1] < m:
        rr = np.hstack([rr, np.zeros((rr.shape[0], m - rr.shape[1]))])
    F = load_vector(network, fr)
    return (_contact_resultants(network, rr[:, :m], fr) + F) / dof_map(network, fr).scale


def _contact_resultants(network: ContactNetwork, r: NDArray[np.float64], friction: bool,
                        chunk: int = 1 << 16) -> NDArray[np.float64]:
    """``H r`` from the columns of H (:func:`equilibrium_matrix`), ``chunk`` contacts at a time.

    Memory stays bounded by one chunk's columns whatever the network's size (H itself holds up to
    36 entries per 3D frictional contact).
    """
    dofs = dof_map(network, friction)
    out = np.zeros(dofs.n_dof)
    for lo in range(0, network.n_contacts, chunk):
        part = slice(lo, min(lo + chunk, network.n_contacts))
        out += _columns(network, dofs, friction, part) @ r[part].ravel()
    return out

