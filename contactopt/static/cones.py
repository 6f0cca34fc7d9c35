"""The contact cones in the forms the backends take.

* Frictionless (m = 1): ``r_n >= 0``.
* 2D Coulomb (m = 2): polyhedral, ``r_n >= 0``, ``mu r_n - r_t >= 0``,
  ``mu r_n + r_t >= 0`` (``r_n >= 0`` is kept so that ``mu = 0`` still forbids
  tension).
* 3D Coulomb (m = 3): ``(mu r_n, r_t1, r_t2)`` in the second-order cone of
  dimension 3, plus ``r_n >= 0``.

:func:`linear_rows` returns ``G`` with ``G r >= 0`` for the polyhedral cases
(and the ``r_n >= 0`` rows in 3D); :func:`soc_rows` returns ``S`` whose 3-row
blocks must lie in the second-order cone (3D only).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .problem import StaticProblem

__all__ = ["is_polyhedral", "linear_rows", "soc_rows"]


def is_polyhedral(problem: StaticProblem) -> bool:
    """True for frictionless and 2D frictional problems."""
    return problem.m <= 2


def linear_rows(problem: StaticProblem) -> sp.csr_matrix:
    """``G`` (rows, n_c*m) with ``G r >= 0``: every polyhedral cone constraint."""
    n_c, m = problem.n_contacts, problem.m
    base = np.arange(n_c) * m
    if m == 1:
        return sp.identity(n_c, format="csr")
    rows = [np.arange(n_c)]
    cols = [base]
    vals = [np.ones(n_c)]
    if m == 2:
        mu = problem.mu
        for k, sign in ((1, -1.0), (2, 1.0)):
            r = k * n_c + np.arange(n_c)
            rows += [r, r]
            cols += [base, base + 1]
            vals += [mu, np.full(n_c, sign)]
        n_rows = 3 * n_c
    else:
        n_rows = n_c
    return sp.csr_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n_rows, n_c * m)
    )


def soc_rows(problem: StaticProblem) -> sp.csr_matrix:
    """``S`` (3 n_c, 3 n_c): block a maps r_a to ``(mu_a r_n, r_t1, r_t2)``."""
    if problem.m != 3:
        raise ValueError("soc_rows: second-order cones are for 3D frictional problems")
    n_c = problem.n_contacts
    diag = np.ones(3 * n_c)
    diag[0::3] = problem.mu
    return sp.diags(diag, format="csr")
