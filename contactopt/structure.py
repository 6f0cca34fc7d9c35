"""Counting: rank of H, force indeterminacy, mechanisms, rattlers, coordination.

Definitions (used everywhere in contactopt)
-------------------------------------------
* ``rank(H)``: numerical rank. Small problems (``n_dof * n_c*m <=
  DENSE_LIMIT``, or up to ``DENSE_FALLBACK_LIMIT`` when SuiteSparseQR is not
  installed): dense SVD, rank = #{s_k > tol}, ``tol = max(shape) * eps *
  s_max``. Larger: SuiteSparseQR's rank-revealing sparse QR (the ``sparseqr``
  binding) of ``A = H^T``, with its default tolerance ``20 (m + n) eps
  max_j ||A_:j||``. SuiteSparseQR detects rank by Heath's dead-column test,
  which is not guaranteed; on the wide H it missed a rank deficiency in about
  a fifth of the frictional test networks, on ``H^T`` (one column per DOF) it
  agreed with the SVD on every one.
* Degree of force indeterminacy ``h = n_c*m - rank(H)`` (dimension of the
  self-stress space, an upper bound on the dimension of the admissible force
  set); mechanisms ``k = n_dof - rank(H)``.
* A contact is *force-carrying* when ``r_n > FORCE_FLOOR * <N>``, ``<N>`` the
  mean normal force over contacts with ``r_n > 0``.
* A *rattler* is a particle left with fewer than ``z_min`` force-carrying
  contacts when such particles are removed repeatedly (removing one removes its
  contacts), ``z_min = d + 1`` frictionless (fewer central forces cannot balance
  a generic configuration) and ``z_min = 2`` frictional (two opposite forces are
  the least that balance); a particle with an external load balanced by a
  single contact (a disk resting on a floor) is kept. Before forces are known
  the same rule runs on the geometric contacts, those with
  ``gap <= GAP_TOL * <R>`` (listed near-contacts with a positive gap do not count).
* Coordination ``z = 2 n_pp / n_p'`` over particle--particle contacts, with
  ``n_p'`` all particles or non-rattlers; wall contacts are counted
  separately.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from numpy.typing import NDArray

from .assembly import dof_map, equilibrium_matrix
from .network import ContactNetwork

__all__ = [
    "Structure",
    "structure",
    "numerical_rank",
    "self_stress_basis",
    "force_carrying",
    "rattlers",
    "coordination",
    "FORCE_FLOOR",
    "DENSE_LIMIT",
    "GAP_TOL",
    "geometric_contacts",
]

FORCE_FLOOR = 1e-9
GAP_TOL = 1e-9
DENSE_LIMIT = 1_000_000
"""Largest ``n_dof * n_c*m`` ranked by dense SVD under ``method='auto'``."""
DENSE_FALLBACK_LIMIT = 25_000_000
"""Largest size ranked by dense SVD when SuiteSparseQR is not installed."""


@contextlib.contextmanager
def _quiet_fd(fd: int = 1) -> Iterator[None]:
    """Silence a C library writing to stdout."""
    saved = os.dup(fd)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), fd)
        try:
            yield
        finally:
            os.dup2(saved, fd)
            os.close(saved)


def numerical_rank(H: sp.spmatrix | NDArray[np.float64], method: str = "auto") -> tuple[int, str, float]:
    """Numerical rank of ``H`` with the method and tolerance used.

    Parameters
    ----------
    H : sparse or dense matrix
    method : {"auto", "svd", "spqr"}

    Returns
    -------
    rank, method, tol
    """
    shape = H.shape
    if method == "auto":
        method = "svd" if shape[0] * shape[1] <= DENSE_LIMIT else "spqr"
        if method == "spqr" and shape[0] * shape[1] <= DENSE_FALLBACK_LIMIT:
            try:
                import sparseqr  # noqa: F401
            except ImportError:
                method = "svd"
    if method not in ("svd", "spqr"):
        raise ValueError(f"numerical_rank: unknown method {method!r}; expected 'auto', 'svd' or 'spqr'")
    if min(shape) == 0:
        return 0, "dense SVD" if method == "svd" else "SuiteSparseQR", 0.0
    if method == "svd":
        A = H.toarray() if sp.issparse(H) else np.asarray(H)  # type: ignore[union-attr]
        s = sla.svdvals(A)
        tol = max(shape) * np.finfo(float).eps * (s[0] if s.size else 0.0)
        return int(np.sum(s > tol)), "dense SVD", float(tol)
    try:
        import sparseqr
    except ImportError as exc:  # pragma: no cover - depends on the machine
        raise ImportError(
            "the rank of a large H needs SuiteSparseQR: apt-get install libsuitesparse-dev && "
            "pip install 'contactopt[sparse]' (or pass method='svd' for a dense SVD)"
        ) from exc
    A = sp.coo_matrix(H).T  # see the module docstring: factor H^T
    colnorm = np.sqrt(np.asarray(A.multiply(A).sum(axis=0)).ravel())
    tol = 20.0 * (shape[0] + shape[1]) * np.finfo(float).eps * float(colnorm.max())
    B = np.zeros((shape[1], 1))
    with _quiet_fd():
        _, _, _, rank = sparseqr.rz(A, B, tolerance=tol)
    return int(rank), "SuiteSparseQR", tol


def self_stress_basis(H: sp.spmatrix | NDArray[np.float64]) -> NDArray[np.float64]:
    """Orthonormal basis (n_c*m, h) of the null space of H (dense SVD; small problems)."""
    A = H.toarray() if sp.issparse(H) else np.asarray(H)  # type: ignore[union-attr]
    return sla.null_space(A)


def force_carrying(
    network: ContactNetwork, r: NDArray[np.float64] | None = None, floor: float = FORCE_FLOOR
) -> NDArray[np.bool_]:
    """Mask of force-carrying contacts: ``r_n > floor * <N>`` (see module docstring).

    ``floor`` defaults to :data:`FORCE_FLOOR`; statistics that let the user
    raise the numerical floor pass it here so that the definition stays one.
    """
    rn = (network.normal_forces if r is None else np.asarray(r, dtype=float).reshape(network.n_contacts, -1)[:, 0])
    pos = rn[rn > 0]
    if pos.size == 0:
        return np.zeros(network.n_contacts, dtype=bool)
    return rn > floor * float(pos.mean())


def geometric_contacts(network: ContactNetwork) -> NDArray[np.bool_]:
    """Mask of touching contacts: ``gap <= GAP_TOL * <R>``."""
    return network.gaps <= GAP_TOL * float(np.mean(network.radii))


def rattlers(
    network: ContactNetwork,
    active: NDArray[np.bool_] | None = None,
    friction: bool | None = None,
) -> NDArray[np.int64]:
    """Indices of rattler particles (module docstring).

    Parameters
    ----------
    active : (n_c,) bool, optional
        Contacts that count; default force-carrying ones when the network has
        forces, else :func:`geometric_contacts`.
    friction : bool, optional
        Selects ``z_min``; default: True when any contact has ``mu > 0``.
    """
    if active is None:
        active = force_carrying(network) if network.forces is not None else geometric_contacts(network)
    fr = bool(np.any(network.mu > 0)) if friction is None else friction
    z_min = 2 if fr else network.dim + 1
    n_p = network.n_particles
    loaded = np.linalg.norm(network.loads, axis=1) > 0
    alive = np.ones(n_p, dtype=bool)
    act = active.copy()
    i, j = network.pairs[:, 0], network.pairs[:, 1]
    pp = i < n_p
    while True:
        z = np.bincount(j[act], minlength=n_p) + np.bincount(i[act & pp], minlength=n_p)
        drop = alive & (z < z_min) & ~(loaded & (z >= 1))
        if not drop.any():
            break
        alive &= ~drop
        act &= alive[j] & np.where(pp, alive[np.where(pp, i, 0)], True)
    return np.flatnonzero(~alive)


def coordination(
    network: ContactNetwork, active: NDArray[np.bool_] | None = None, friction: bool | None = None
) -> dict[str, float]:
    """Coordination numbers over particle--particle contacts (module docstring).

    ``friction`` selects the rattler rule as in :func:`rattlers`. Returns keys ``z`` (all particles), ``z_nonrattler`` (rattlers excluded),
    ``n_contacts_pp``, ``n_contacts_wall``, ``n_rattlers``.
    """
    act = geometric_contacts(network) if active is None else active
    pp = ~network.is_wall_contact
    n_pp = int(np.sum(act & pp))
    rat = rattlers(network, act, friction)
    n_live = network.n_particles - rat.size
    # contacts between two non-rattlers
    alive = np.ones(network.n_particles, dtype=bool)
    alive[rat] = False
    i, j = network.pairs[:, 0], network.pairs[:, 1]
    live_pp = act & pp & alive[j] & alive[np.where(pp, i, 0)]
    return {
        "z": 2.0 * n_pp / max(network.n_particles, 1),
        "z_nonrattler": 2.0 * int(live_pp.sum()) / max(n_live, 1),
        "n_contacts_pp": float(n_pp),
        "n_contacts_wall": float(np.sum(act & ~pp)),
        "n_rattlers": float(rat.size),
    }


@dataclass
class Structure:
    """Counting report of a contact network (see the module docstring).

    Attributes
    ----------
    n_dof, n_contacts, m, n_unknowns, rank, h, k : int
    rank_method : str
    rank_tol : float
    rank_seconds : float
    rattlers : ndarray of int
    coordination : dict
        Geometric contacts (:func:`geometric_contacts`).
    coordination_force : dict or None
        Force-carrying contacts, when the network carries forces.
    """

    n_dof: int
    n_contacts: int
    m: int
    rank: int
    rank_method: str
    rank_tol: float
    rank_seconds: float
    rattlers: NDArray[np.int64]
    coordination: dict[str, float]
    coordination_force: dict[str, float] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def n_unknowns(self) -> int:
        return self.n_contacts * self.m

    @property
    def h(self) -> int:
        """Degree of force indeterminacy n_c*m - rank(H)."""
        return self.n_unknowns - self.rank

    @property
    def k(self) -> int:
        """Number of mechanisms n_dof - rank(H)."""
        return self.n_dof - self.rank

    def as_dict(self) -> dict[str, Any]:
        return {
            "n_dof": self.n_dof, "n_contacts": self.n_contacts, "m": self.m,
            "n_unknowns": self.n_unknowns, "rank": self.rank, "h": self.h, "k": self.k,
            "rank_method": self.rank_method, "rank_tol": self.rank_tol,
            "rank_seconds": self.rank_seconds, "n_rattlers": int(self.rattlers.size),
            "coordination": self.coordination, "coordination_force": self.coordination_force,
        }

    def __str__(self) -> str:
        lines = [
            f"DOFs n_dof = {self.n_dof}, contacts n_c = {self.n_contacts} (m = {self.m}, "
            f"{self.n_unknowns} unknowns)",
            f"rank(H) = {self.rank} ({self.rank_method}, tol {self.rank_tol:.3g}, {self.rank_seconds:.2f} s)",
            f"force indeterminacy h = {self.h}, mechanisms k = {self.k}",
            f"rattlers: {self.rattlers.size}; z = {self.coordination['z']:.3f} "
            f"(non-rattlers {self.coordination['z_nonrattler']:.3f})",
        ]
        if self.coordination_force is not None:
            lines.append(
                f"force-carrying z = {self.coordination_force['z']:.3f} "
                f"(non-rattlers {self.coordination_force['z_nonrattler']:.3f})"
            )
        return "\n".join(lines)


def structure(network: ContactNetwork, friction: bool = False, rank_method: str = "auto") -> Structure:
    """Counting report: n_dof, rank(H), h, k, rattlers, coordination numbers.

    Parameters
    ----------
    network : ContactNetwork
    friction : bool
        Frictionless (m = 1, translations) or frictional (m = d, rotations) H.
    rank_method : {"auto", "svd", "spqr"}
        See :func:`numerical_rank`.

    Examples
    --------
    >>> from contactopt.library import disk_in_corner
    >>> s = structure(disk_in_corner())
    >>> (s.h, s.k)
    (0, 0)
    """
    H = equilibrium_matrix(network, friction)
    t0 = time.perf_counter()
    rank, method, tol = numerical_rank(H, rank_method)
    dt = time.perf_counter() - t0
    coord_force = None
    if network.forces is not None:
        coord_force = coordination(network, force_carrying(network), friction)
    return Structure(
        n_dof=dof_map(network, friction).n_dof,
        n_contacts=network.n_contacts,
        m=network.dim if friction else 1,
        rank=rank,
        rank_method=method,
        rank_tol=tol,
        rank_seconds=dt,
        rattlers=rattlers(network, friction=friction),
        coordination=coordination(network, friction=friction),
        coordination_force=coord_force,
    )
