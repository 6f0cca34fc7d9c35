"""The static problem record: scaled H, F, cones, and the residual measures.

Formulation
-----------
Static equilibrium on the free DOFs of a contact network,

.. math::  H r + F = 0, \\qquad r_a \\in K_a,

with ``K_a = {r_n >= 0}`` (frictionless, ``m = 1``) or the Coulomb cone
``K_a = {||r_t|| <= mu_a r_n}`` (frictional, ``m = d``).

Scaling (docs/design.md section 2): the solvers see ``Ht = D H`` and ``Ft = D F /
f_ref``, unknowns ``rt = r / f_ref``, where ``D`` divides every row by its
:attr:`DofMap.scale` (1 for translations, the particle radius for rotations, the
cell length for strain rows) and ``f_ref`` is a reference force: the load per
contact touching the loaded DOFs, ``sum_k |F_k| / sum_k nnz(H_k)`` over the
DOFs with ``F_k != 0``. Then ``Ht rt + Ft = D (H r + F) / f_ref`` is a force
residual in units of ``f_ref``.

Residual measure (the same for every backend): per body, the larger of the
Euclidean norm of its force residual and of its torque residual divided by R
(cell strain rows together as one "body"), divided by ``<N>``, the mean normal
force over contacts with ``r_n > 0`` (the load unit ``f_ref`` when all
forces vanish).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from ..assembly import DofMap, dof_map, equilibrium_matrix, load_vector
from ..errors import NetworkError, OptionError
from ..network import ContactNetwork

__all__ = ["StaticProblem", "static_problem"]


def _stiffness(value: ArrayLike, n_c: int, name: str, symbol: str) -> NDArray[np.float64]:
    k = np.broadcast_to(np.asarray(value, dtype=float), (n_c,))
    if np.any(~np.isfinite(k)) or np.any(k <= 0):
        bad = int(np.flatnonzero(~np.isfinite(k) | (k <= 0))[0])
        raise NetworkError(f"{name}: contact {bad} has {symbol} = {k[bad]}; expected a positive finite value")
    return k


@dataclass(eq=False)
class StaticProblem:
    """Algebra of one static problem, in scaled units (module docstring).

    Attributes
    ----------
    H : scipy.sparse.csr_matrix (n_dof, n_c*m)
        Scaled equilibrium matrix ``D H``.
    F : (n_dof,) ndarray
        Scaled load ``D F / f_ref``.
    m : int
        Components per contact (1 or d).
    mu : (n_c,) ndarray
        Friction coefficients (used when ``m > 1``).
    f_ref : float
        Force unit of the scaled problem (N).
    dofs : DofMap
        DOF map of the unscaled H.
    group : (n_dof,) ndarray of int
        Residual group of each row: 2 * body (+1 for rotation rows); the cell
        strain rows form group ``-1``.
    compliance : (n_c * m,) ndarray or None
        Compliance of each unknown, 1/k_n for normal and 1/k_t for tangential
        components (minimum-compliance selection), in scaled units, normalised
        to a mean normal compliance of 1 (only the ratios select).
    network : ContactNetwork or None
        The network the problem was built from.
    friction_source : str or None
        Where the friction coefficients of a frictional problem came from
        (:attr:`ContactNetwork.friction_source`: a file, a parameter file,
        ``"argument"``); None for a frictionless problem.
    """

    H: sp.csr_matrix
    F: NDArray[np.float64]
    m: int
    mu: NDArray[np.float64]
    f_ref: float
    dofs: DofMap
    group: NDArray[np.int64]
    compliance: NDArray[np.float64] | None = None
    network: ContactNetwork | None = None
    friction_source: str | None = None
    _col_norm2: NDArray[np.float64] | None = field(default=None, repr=False)
    _groups: tuple[int, NDArray[np.int64]] | None = field(default=None, repr=False)

    @classmethod
    def from_network(
        cls,
        network: ContactNetwork,
        friction: bool = False,
        stiffness: ArrayLike | None = None,
        f_ref: float | None = None,
        tangential_stiffness: ArrayLike | None = None,
    ) -> StaticProblem:
        """Build the scaled static problem of a network.

        Parameters
        ----------
        network : ContactNetwork
        friction : bool
            Frictionless (m = 1) or Coulomb (m = d) problem.
        stiffness : float or (n_c,) array_like, optional
            Normal contact stiffness k_n (N/m), for the minimum-compliance
            selection (compliance 1/k_n).
        f_ref : float, optional
            Force unit; default as in the module docstring.
        tangential_stiffness : float or (n_c,) array_like, optional
            Tangential stiffness k_t (N/m) of the frictional components
            (compliance 1/k_t); default k_n. Needs ``stiffness``.
        """
        dofs = dof_map(network, friction)
        H = equilibrium_matrix(network, friction)
        F = load_vector(network, friction)
        D = 1.0 / dofs.scale
        Hs = sp.diags(D) @ H
        Fs = D * F
        if f_ref is None:
            loaded = np.flatnonzero(Fs != 0)
            nnz = np.diff(H.indptr)[loaded]
            f_ref = float(np.abs(Fs[loaded]).sum() / max(int(nnz.sum()), 1)) if loaded.size else 1.0
            if not f_ref > 0:
                f_ref = 1.0
        group = np.where(dofs.body < 0, -1, 2 * dofs.body + (dofs.kind == 1)).astype(np.int64)
        m = network.dim if friction else 1
        comp = None
        if stiffness is None and tangential_stiffness is not None:
            raise NetworkError("tangential_stiffness: given without stiffness (k_n)")
        if stiffness is not None:
            k = _stiffness(stiffness, network.n_contacts, "stiffness", "k_n")
            kt = k if tangential_stiffness is None else _stiffness(tangential_stiffness, network.n_contacts,
                                                                   "tangential_stiffness", "k_t")
            per = np.column_stack([k] + [kt] * (m - 1))
            comp = (f_ref / per).ravel()  # compliance in (length / f_ref)
            comp = comp / float(np.mean(f_ref / k))  # only the ratios matter for the selection
        source = (network.friction_source or str(network.meta.get("mu_source", "argument"))) if friction else None
        return cls(
            H=Hs.tocsr(), F=Fs / f_ref, m=m, mu=network.mu.copy(),
            f_ref=f_ref, dofs=dofs, group=group, compliance=comp, network=network, friction_source=source,
        )

    # ------------------------------------------------------------------ sizes
    @property
    def n_contacts(self) -> int:
        return self.H.shape[1] // self.m

    @property
    def n_dof(self) -> int:
        return int(self.H.shape[0])

    @property
    def friction(self) -> bool:
        return self.m > 1

    @property
    def col_norm2(self) -> NDArray[np.float64]:
        """Squared column norms of the scaled H (the paper's ||H_a||^2 = 2 for two free disks)."""
        if self._col_norm2 is None:
            self._col_norm2 = np.asarray(self.H.multiply(self.H).sum(axis=0)).ravel()
        return self._col_norm2

    # -------------------------------------------------------------- measures
    def residual(self, r: NDArray[np.float64]) -> NDArray[np.float64]:
        """Scaled residual ``Ht rt + Ft`` for scaled reactions ``rt`` (n_c*m,)."""
        return self.H @ np.asarray(r, dtype=float).ravel() + self.F

    def mean_normal(self, r: NDArray[np.float64]) -> float:
        """``<N>`` in scaled units: mean of r_n over contacts with r_n > 0.

        When the forces vanish (``<N> < 1e-6 f_ref``, e.g. the best effort of
        an infeasible problem) the load unit ``f_ref`` (1 in scaled units) is
        used instead, so that relative residuals stay meaningful.
        """
        rn = np.asarray(r, dtype=float).reshape(-1, self.m)[:, 0]
        pos = rn[rn > 0]
        mean = float(pos.mean()) if pos.size else 0.0
        return mean if mean > 1e-6 else 1.0

    def body_residuals(self, r: NDArray[np.float64]) -> NDArray[np.float64]:
        """Per residual group, the norm of its scaled residual rows (force units)."""
        res = self.residual(r)
        if self._groups is None:  # computed once: iterative backends call this every iteration
            uniq, inv = np.unique(self.group, return_inverse=True)
            self._groups = (int(uniq.size), inv.ravel())
        n, inv = self._groups
        return np.sqrt(np.bincount(inv, weights=res**2, minlength=n))

    def equilibrium_residual(self, r: NDArray[np.float64], relative: bool = True) -> float:
        """Max over bodies of ``max(|f|, |tau|/R)``, divided by <N> if ``relative``.

        Returned in scaled force units when ``relative=False`` (multiply by
        :attr:`f_ref` for newtons).
        """
        if self.n_dof == 0:
            return 0.0
        worst = float(self.body_residuals(r).max(initial=0.0))
        return worst / self.mean_normal(r) if relative else worst

    def cone_violation(self, r: NDArray[np.float64]) -> float:
        """Max over contacts of max(0, -r_n, ||r_t|| - mu r_n), relative to <N>."""
        R = np.asarray(r, dtype=float).reshape(-1, self.m)
        viol = np.maximum(0.0, -R[:, 0])
        if self.m > 1:
            viol = np.maximum(viol, np.linalg.norm(R[:, 1:], axis=1) - self.mu * R[:, 0])
        return float(viol.max(initial=0.0)) / self.mean_normal(r)

    def project_cone(self, r: NDArray[np.float64]) -> NDArray[np.float64]:
        """Euclidean projection of every contact's reaction on its cone.

        Frictionless: ``max(r_n, 0)``; frictional: the transfer kernels' own
        projection (:func:`contactopt.static._kernels.project_cones`), so that
        the relaxation and its callers project the same way.
        """
        R = np.asarray(r, dtype=float).reshape(-1, self.m)
        if self.m == 1:
            return np.maximum(R, 0.0).ravel()
        from ._kernels import project_cones

        return project_cones(R, self.mu).ravel()

    def dual_cone_violation(self, u: NDArray[np.float64]) -> NDArray[np.float64]:
        """Per contact, how far ``u`` is outside the dual cone K* = {mu ||u_t|| <= u_n}."""
        U = np.asarray(u, dtype=float).reshape(-1, self.m)
        if self.m == 1:
            return np.maximum(0.0, -U[:, 0])
        return np.maximum(0.0, self.mu * np.linalg.norm(U[:, 1:], axis=1) - U[:, 0])


def static_problem(
    network: ContactNetwork | StaticProblem,
    friction: bool | None,
    caller: str,
    stiffness: ArrayLike | None = None,
    f_ref: float | None = None,
    tangential_stiffness: ArrayLike | None = None,
) -> StaticProblem:
    """The problem a public entry point solves, with the friction it resolves.

    Parameters
    ----------
    network : ContactNetwork or StaticProblem
        A network, or a prebuilt problem (which fixes the friction).
    friction : bool or None
        None: as the network says (:meth:`ContactNetwork.resolve_friction`:
        Coulomb cones when its ``mu > 0`` came from a source, frictionless
        otherwise). True on a network without a source of ``mu`` raises.
    caller : str
        Name of the entry point, for messages.
    stiffness, f_ref, tangential_stiffness
        As in :meth:`StaticProblem.from_network` (ignored for a prebuilt problem).

    Raises
    ------
    OptionError
        ``friction=True`` on a network with no friction coefficient (the
        message names the reader's ``mu=`` option), or a ``friction`` that
        contradicts a prebuilt problem.
    """
    if isinstance(network, StaticProblem):
        if friction is not None and bool(friction) != network.friction:
            have = "frictional" if network.friction else "frictionless"
            raise OptionError(f"{caller}: friction={friction} but the prebuilt StaticProblem is {have}; pass "
                              "friction=None (the problem fixes it) or build the problem with the friction wanted")
        return network
    use = network.resolve_friction(friction, caller)
    return StaticProblem.from_network(network, use, stiffness=stiffness, f_ref=f_ref,
                                      tangential_stiffness=tangential_stiffness)
