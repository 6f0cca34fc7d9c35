"""The per-step frictional contact problem of contact dynamics (docs/design.md section 4).

Formulation
-----------
A Moreau--Jean step of length ``h`` eliminates the velocities of

.. math::

    M v^+ = H r + f, \\qquad u = H^T v^+ + w

(``r`` the contact impulses over the step, ``f = M v^- + h F`` the free
momentum, ``w`` the imposed velocities of driven bodies and the restitution
term ``E u^-``) into the **local form**

.. math::  u = W r + q, \\qquad W = H^T M^{-1} H, \\quad q = H^T M^{-1} f + w,

one block of ``m`` rows per contact, normal first (``m = 1`` frictionless,
``m = 2`` 2D Coulomb, ``m = 3`` 3D Coulomb), the same H, cones and contact
order as :func:`contactopt.solve_static`. W is PSD and singular when the
network is hyperstatic, so ``r`` need not be unique; ``u`` is.

Contact law, per contact ``a`` with ``K_mu = {||r_t|| <= mu r_n}`` and its dual
``K_mu* = {mu ||u_t|| <= u_n}``:

* frictionless: ``0 <= r  perp  u >= 0`` (an LCP);
* Coulomb (De Saxce): ``r in K_mu``, ``u~ = u + mu ||u_t|| e_n in K_mu*``,
  ``r . u~ = 0``.

Error measures (always recomputed from ``r``): the natural map
``F_a = r_a - P_K(r_a - u~_a)`` is zero exactly at a solution;
``error(r, "siconos") = ||F|| / max(||q||, ||r||, ||u||)`` (Siconos's
fc3d_compute_error scaling: the one tolerances refer to) and
``error(r, "fclib") = ||F|| / (1 + ||q||)`` (the FCLIB papers').
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import ArrayLike, NDArray

from ..assembly import equilibrium_matrix, load_vector, mass_vector, relative_velocity, velocity_vector
from ..errors import NetworkError, OptionError
from ..network import ContactNetwork
from ..static._kernels import project_cones

__all__ = ["ContactProblem", "ERROR_SCALINGS"]

ERROR_SCALINGS = ("siconos", "fclib")


def _vector(value: ArrayLike, n: int, name: str) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=float).ravel()
    if arr.shape != (n,):
        raise NetworkError(f"ContactProblem: {name} has {arr.size} entries, expected {n}")
    bad = np.flatnonzero(~np.isfinite(arr))
    if bad.size:
        raise NetworkError(f"ContactProblem: {name}[{int(bad[0])}] is {arr[bad[0]]}; values must be finite")
    return arr


@dataclass
class ContactProblem:
    """One frictional contact problem ``u = W r + q`` (module docstring), with its global form when known.

    Attributes
    ----------
    W : (n, n) sparse matrix, ``n = n_contacts * m``
        Delassus operator (CSR).
    q : (n,) array
    mu : (n_contacts,) array
        Friction coefficients (ignored when ``m = 1``).
    m : {1, 2, 3}
        Unknowns per contact: 1 frictionless, 2 or 3 Coulomb (FCLIB's ``spacedim``).
    M, H, f, w : optional
        Global form ``M v = H r + f``, ``u = H^T v + w`` (M sparse SPD, H sparse
        n_dof x n); None for a problem given in local form only.
    info : dict
        Free-form description: source file, title, step, units.
    """

    W: sp.csr_matrix
    q: NDArray[np.float64]
    mu: NDArray[np.float64]
    m: int
    M: sp.csr_matrix | None = None
    H: sp.csr_matrix | None = None
    f: NDArray[np.float64] | None = None
    w: NDArray[np.float64] | None = None
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.m not in (1, 2, 3):
            raise NetworkError(f"ContactProblem: m (unknowns per contact) must be 1, 2 or 3, got {self.m}")
        W = sp.csr_matrix(self.W, dtype=float)
        n = W.shape[0]
        if W.shape != (n, n) or n % self.m:
            raise NetworkError(f"ContactProblem: W must be square with a multiple of m = {self.m} rows, got {W.shape}")
        if not np.all(np.isfinite(W.data)):
            raise NetworkError("ContactProblem: W has non-finite entries")
        self.W = W
        self.q = _vector(self.q, n, "q")
        mu = np.broadcast_to(np.asarray(self.mu, dtype=float), (n // self.m,)).copy()
        bad = np.flatnonzero(~np.isfinite(mu) | (mu < 0))
        if bad.size:
            raise NetworkError(f"ContactProblem: mu[{int(bad[0])}] is {mu[bad[0]]}; must be finite and >= 0")
        self.mu = mu

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_global(
        cls, M: sp.spmatrix, H: sp.spmatrix, f: ArrayLike, w: ArrayLike, mu: ArrayLike, m: int,
        info: dict[str, Any] | None = None,
    ) -> ContactProblem:
        """Local form of the global problem: ``W = H^T M^-1 H``, ``q = H^T M^-1 f + w``.

        M is factored once (a diagonal M is inverted directly).
        """
        diagonal = sp.issparse(M) and M.format == "dia" and np.array_equal(M.offsets, [0])
        Ms, Hs = sp.csc_matrix(M, dtype=float), sp.csr_matrix(H, dtype=float)
        n_dof, n = Hs.shape
        if Ms.shape != (n_dof, n_dof):
            raise NetworkError(f"ContactProblem.from_global: M is {Ms.shape}, H has {n_dof} rows")
        fv, wv = _vector(f, n_dof, "f"), _vector(w, n, "w")
        if not diagonal:
            asym = abs(Ms - Ms.T).max() if Ms.nnz else 0.0
            if asym > 1e-12 * max(abs(Ms).max(), 1e-300):
                raise NetworkError(f"ContactProblem.from_global: M is not symmetric (max |M - M^T| = {asym:.3g})")
            off = Ms - sp.diags(Ms.diagonal())
            diagonal = off.nnz == 0 or not np.any(off.data)
        if diagonal:
            d = Ms.diagonal()
            if np.any(d <= 0):
                raise NetworkError(f"ContactProblem.from_global: M[{int(np.flatnonzero(d <= 0)[0])}, same] <= 0")
            MinvH, Minvf = sp.diags(1.0 / d) @ Hs, fv / d
        else:
            lu = spla.splu(Ms)
            MinvH, Minvf = sp.csr_matrix(lu.solve(Hs.toarray())), lu.solve(fv)
        W = (Hs.T @ MinvH).tocsr()
        W = ((W + W.T) * 0.5).tocsr()  # symmetric up to the round-off of the products
        return cls(W=W, q=Hs.T @ Minvf + wv, mu=np.asarray(mu, dtype=float), m=m, M=sp.csr_matrix(Ms), H=Hs,
                   f=fv, w=wv, info=dict(info or {}))

    @classmethod
    def from_network(
        cls, network: ContactNetwork, dt: float, friction: bool | None = None, e_n: float = 0.0, e_t: float = 0.0,
    ) -> ContactProblem:
        """The Moreau--Jean step problem of ``network`` over a time step ``dt`` (module docstring).

        The network's contacts are the active ones; its ``velocities``,
        ``spins`` and the boundaries' ``velocity`` are ``v^-`` (a loaded
        boundary DOF's velocity is its current one, a driven DOF's the imposed
        one, a fixed DOF's zero); its loads (gravity included) are ``F``.
        ``f = M v^- + dt F``; ``w`` holds the driven boundaries' contribution
        to ``u`` plus Newton's restitution ``E u^-`` on the closing contacts
        (``u^-_n < 0``), ``E = diag(e_n, e_t, ...)``, so that the law holds on
        ``u~ = u^+ + E u^-`` (paper Sec. II).

        Parameters
        ----------
        network : ContactNetwork
        dt : float
            Time step (> 0).
        friction : bool or None
            None: as the network says (:meth:`ContactNetwork.resolve_friction`).
        e_n, e_t : float
            Normal and tangential restitution coefficients, in [0, 1].

        Raises
        ------
        NetworkError
            A stress-controlled periodic cell (no inertia), bad ``dt`` or restitution.
        """
        return cls._from_network(network, dt, network.resolve_friction(friction, "ContactProblem.from_network"),
                                 e_n, e_t)

    @classmethod
    def _from_network(cls, network: ContactNetwork, dt: float, fr: bool, e_n: float, e_t: float) -> ContactProblem:
        """:meth:`from_network` with the friction switch already decided (``cd_step`` gives its mu explicitly)."""
        if not (np.isfinite(dt) and dt > 0):
            raise OptionError(f"ContactProblem.from_network: dt must be a positive number, got {dt}")
        for name, e in (("e_n", e_n), ("e_t", e_t)):
            if not (0.0 <= e <= 1.0):
                raise OptionError(f"ContactProblem.from_network: {name} must be in [0, 1], got {e}")
        m = network.dim if fr else 1
        H = equilibrium_matrix(network, fr)
        M = mass_vector(network, fr)
        v = velocity_vector(network, fr)
        driven = np.array([[b.velocity[ax] if kind == "driven" else 0.0 for ax, kind in enumerate(b.dofs)]
                           for b in network.boundaries]).reshape(network.n_boundaries, network.dim)
        w = relative_velocity(network, np.zeros((network.n_particles, network.dim)),
                              boundary_velocities=driven)[:, :m].ravel()
        u_minus = (H.T @ v + w).reshape(-1, m)
        closing = u_minus[:, 0] < 0
        E = np.r_[e_n, np.full(m - 1, e_t)]
        w_total = w + (u_minus * E * closing[:, None]).ravel()
        f = M * v + dt * load_vector(network, fr)
        return cls.from_global(sp.diags(M), H, f, w_total, network.mu, m, info={
            "source": network.meta.get("source", "network"), "dt": dt, "e_n": e_n, "e_t": e_t, "friction": fr,
            "friction_source": network.friction_source if fr else None, "n_closing": int(closing.sum()),
            "force_unit": network.force_unit})

    # ------------------------------------------------------------------ sizes
    @property
    def n(self) -> int:
        """Number of unknowns ``n_contacts * m``."""
        return int(self.q.size)

    @property
    def n_contacts(self) -> int:
        return self.n // self.m

    # ------------------------------------------------------------------ residuals
    def velocity(self, r: ArrayLike) -> NDArray[np.float64]:
        """``u = W r + q``."""
        return np.asarray(self.W @ _vector(r, self.n, "r") + self.q)

    def modified_velocity(self, u: ArrayLike) -> NDArray[np.float64]:
        """De Saxce's ``u~ = u + mu ||u_t|| e_n`` (``u`` itself when frictionless)."""
        U = np.asarray(u, dtype=float).reshape(self.n_contacts, self.m).copy()
        if self.m > 1:
            U[:, 0] += self.mu * np.linalg.norm(U[:, 1:], axis=1)
        return U.ravel()

    def natural_map(self, r: ArrayLike, u: ArrayLike | None = None) -> NDArray[np.float64]:
        """``F_a = r_a - P_K(r_a - u~_a)`` per contact (n_contacts, m); zero exactly at a solution."""
        rv = _vector(r, self.n, "r")
        uu = self.velocity(rv) if u is None else _vector(u, self.n, "u")
        R = rv.reshape(self.n_contacts, self.m)
        Ut = self.modified_velocity(uu).reshape(self.n_contacts, self.m)
        return np.asarray(R - project_cones(R - Ut, self.mu))

    def error(self, r: ArrayLike, scaling: str = "siconos", u: ArrayLike | None = None) -> float:
        """Natural-map error of ``r`` (module docstring); ``scaling`` is ``"siconos"`` or ``"fclib"``."""
        if scaling not in ERROR_SCALINGS:
            raise ValueError(f"ContactProblem.error: unknown scaling {scaling!r}; expected one of {ERROR_SCALINGS}")
        rv = _vector(r, self.n, "r")
        uu = self.velocity(rv) if u is None else _vector(u, self.n, "u")
        nf = float(np.linalg.norm(self.natural_map(rv, uu)))
        if scaling == "fclib":
            return nf / (1.0 + float(np.linalg.norm(self.q)))
        den = max(float(np.linalg.norm(self.q)), float(np.linalg.norm(rv)), float(np.linalg.norm(uu)))
        return nf / den if den > 0 else nf

    def cone_violation(self, r: ArrayLike) -> float:
        """Largest ``max(0, ||r_t|| - mu r_n, -r_n)`` over the contacts."""
        R = _vector(r, self.n, "r").reshape(self.n_contacts, self.m)
        viol = np.maximum(0.0, -R[:, 0])
        if self.m > 1:
            viol = np.maximum(viol, np.linalg.norm(R[:, 1:], axis=1) - self.mu * R[:, 0])
        return float(viol.max(initial=0.0))

    def __repr__(self) -> str:
        form = "global + local" if self.H is not None else "local"
        return (f"ContactProblem(n_contacts={self.n_contacts}, m={self.m}, {form}, nnz(W)={self.W.nnz}, "
                f"mu in [{float(self.mu.min()) if self.mu.size else 0.0:g}, "
                f"{float(self.mu.max()) if self.mu.size else 0.0:g}])")
