"""Self-stresses: the null space of H on the span of the contact cones.

Formulation
-----------
A self-stress is a set of contact forces in equilibrium with no load, ``H d =
0``. Only directions the cones can take count: frictionless, every ``r_n``;
frictional, every component, except the tangential ones of contacts with
``mu = 0`` (their cone ``{|r_t| <= 0}`` spans the normal direction only).
With ``H_S`` the columns of H in that span ``S``,

.. math::  h = \\dim \\ker H_S = |S| - \\operatorname{rank}(H_S),

the degree of force indeterminacy (docs/design.md section 2; equal to
:attr:`contactopt.Structure.h` when no column is dropped). The admissible force
set ``{r in K : H r + F = 0}`` is a polytope/convex set of dimension at most
``h``; contacts forced to zero in every solution lower it (see
:func:`contactopt.static.ensemble.sample_forces`).

The dimension always comes from :func:`contactopt.structure.numerical_rank`
(dense SVD for small H, the scipy sparse route with its gap test for large). The basis is an orthonormal
one from a dense SVD (:func:`contactopt.structure.self_stress_basis`), only
for problems with ``n_dof * |S| <= DENSE_LIMIT`` unless forced.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..assembly import equilibrium_matrix
from ..errors import OptionError
from ..network import ContactNetwork
from ..structure import DENSE_LIMIT, numerical_rank, self_stress_basis

__all__ = ["SelfStress", "self_stress", "cone_span"]

BASIS_CHOICES = ("auto", "dense", "none")


@dataclass(eq=False)
class SelfStress:
    """Self-stress space of a network.

    Attributes
    ----------
    h : int
        Its dimension (degree of force indeterminacy on the cones' span).
    basis : (n_c*m, h) ndarray or None
        Orthonormal basis, contact-major with normal first (zeros on the
        dropped columns); None when not computed.
    m : int
        Components per contact (1 frictionless, d frictional).
    span : (n_c*m,) bool
        Columns of H in the span of the cones.
    rank : int
    rank_method : str
    rank_tol : float
    """

    h: int
    basis: NDArray[np.float64] | None
    m: int
    span: NDArray[np.bool_]
    rank: int
    rank_method: str
    rank_tol: float

    def normal(self) -> NDArray[np.float64] | None:
        """Normal components of the basis, (n_c, h), or None."""
        return None if self.basis is None else self.basis[:: self.m]


def cone_span(network: ContactNetwork, friction: bool = False) -> NDArray[np.bool_]:
    """Columns of H spanned by the cones (module docstring), (n_c*m,) bool."""
    if not friction:
        return np.ones(network.n_contacts, dtype=bool)
    m = network.dim
    span = np.ones((network.n_contacts, m), dtype=bool)
    span[network.mu <= 0, 1:] = False
    return span.ravel()


def self_stress(network: ContactNetwork, friction: bool | None = None, basis: str = "auto") -> SelfStress:
    """Dimension, and for small problems an orthonormal basis, of the self-stress space.

    Parameters
    ----------
    network : ContactNetwork
    friction : bool or None
        Frictionless (normal columns) or frictional (all components,
        rotations). None (default): as the network says, frictional when its
        ``mu > 0`` came from a source (:attr:`ContactNetwork.friction_source`).
        An explicit True is a count, not a solve, and is allowed with ``mu =
        0``: those contacts' cones span only ``r_n`` (:func:`cone_span`).
    basis : {"auto", "dense", "none"}
        ``"auto"``: a dense-SVD basis when ``n_dof * |S| <= DENSE_LIMIT``;
        ``"dense"``: always; ``"none"``: dimension only.

    Returns
    -------
    SelfStress

    Raises
    ------
    OptionError
        Unknown ``basis``.

    Notes
    -----
    .. math::  h = |S| - \\operatorname{rank}(H_S),\\qquad
               \\text{basis: } \\ker H_S \\text{ by SVD}.

    Examples
    --------
    >>> from contactopt.library import disk_four_walls
    >>> s = self_stress(disk_four_walls(), friction=False)
    >>> s.h, s.basis.shape
    (2, (4, 2))
    """
    if basis not in BASIS_CHOICES:
        raise OptionError(f"self_stress: basis={basis!r}; expected one of {', '.join(BASIS_CHOICES)}")
    if friction is None:
        friction = network.friction_source is not None
    H = equilibrium_matrix(network, friction)
    m = network.dim if friction else 1
    span = cone_span(network, friction)
    HS = sp.csc_matrix(H)[:, np.flatnonzero(span)]
    rank, method, tol = numerical_rank(HS)
    h = int(HS.shape[1] - rank)
    B = None
    if basis == "dense" or (basis == "auto" and HS.shape[0] * HS.shape[1] <= DENSE_LIMIT):
        N = self_stress_basis(HS)
        if N.shape[1] != h:  # scipy's null_space uses its own rank tolerance; keep the stated one
            N = _null_space(HS, h)
        B = np.zeros((span.size, h))
        B[span] = N
    return SelfStress(h=h, basis=B, m=m, span=span, rank=rank, rank_method=method, rank_tol=tol)


def _null_space(H: sp.spmatrix, h: int) -> NDArray[np.float64]:
    """The ``h`` right singular vectors of smallest singular value."""
    import scipy.linalg as sla

    A = H.toarray()
    _, _, vt = sla.svd(A, full_matrices=True)
    return np.ascontiguousarray(vt[vt.shape[0] - h:].T) if h else np.zeros((A.shape[1], 0))
