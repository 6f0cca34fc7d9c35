"""Local contact frames.

For a contact with unit normal ``n`` (from body i to body j), the local basis is

* 2D: ``t = (-n_y, n_x)`` (``n`` turned by +90 degrees);
* 3D: ``t1 = unit(n x e)`` with ``e`` the coordinate axis least aligned with
  ``n``, and ``t2 = n x t1``.

:func:`local_basis` returns, for ``n_c`` contacts, an array ``(n_c, d, d)`` whose
row ``k`` of contact ``a`` is the k-th basis vector (k = 0: normal). Local
components of a vector ``g`` are ``basis @ g``; a local reaction
``r = (r_n, r_t...)`` is the global force ``basis.T @ r`` on body j.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

__all__ = ["local_basis", "to_local", "to_global", "cross2"]


def local_basis(normals: NDArray[np.float64]) -> NDArray[np.float64]:
    """Orthonormal local frames (n_c, d, d), row 0 the normal."""
    n = np.asarray(normals, dtype=float)
    n_c, d = n.shape
    basis = np.empty((n_c, d, d))
    basis[:, 0] = n
    if d == 2:
        basis[:, 1, 0] = -n[:, 1]
        basis[:, 1, 1] = n[:, 0]
        return basis
    axis = np.argmin(np.abs(n), axis=1)
    e = np.zeros_like(n)
    e[np.arange(n_c), axis] = 1.0
    t1 = np.cross(n, e)
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    basis[:, 1] = t1
    basis[:, 2] = np.cross(n, t1)
    return basis


def to_local(basis: NDArray[np.float64], g: NDArray[np.float64]) -> NDArray[np.float64]:
    """Local components (n_c, d) of global vectors ``g`` (n_c, d)."""
    return np.einsum("akl,al->ak", basis, g)


def to_global(basis: NDArray[np.float64], r: NDArray[np.float64]) -> NDArray[np.float64]:
    """Global vectors (n_c, d) from local components ``r`` (n_c, m), m <= d."""
    m = r.shape[1]
    return np.einsum("akl,ak->al", basis[:, :m], r)


def cross2(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """Scalar 2D cross product ``a_x b_y - a_y b_x`` row by row."""
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
