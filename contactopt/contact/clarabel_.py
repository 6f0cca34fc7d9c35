"""Clarabel (interior point) on the convex relaxation of the contact problem, and its Coulomb fixed point.

Build: ``min 1/2 r^T W r + (q + s)^T r`` subject to ``r in K``
(:mod:`.anitescu`), Clarabel's form ``A r + z = b``, ``z in cone``, ``b = 0``:

* every contact: ``r_n >= 0`` (nonnegative cone, ``A = -e_n``);
* 2D friction: ``mu r_n - r_t >= 0`` and ``mu r_n + r_t >= 0`` (exact: the 2D
  cone is polyhedral);
* 3D friction: ``(mu r_n, r_t1, r_t2) in SOC(3)``.

``P = W`` (upper triangle): W is PSD and may be singular, which a QP allows.
Tolerances ``tol_feas = tol_gap_abs = tol_gap_rel = min(1e-12, 1e-4 tol)``
(option ``eps``): the interior point's natural-map error is far above its own
tolerances on contacts that are both closed and unloaded (``r = 0``, ``u_n =
0``, no strict complementarity); on a 60-contact random 3D problem the fixed
point stalled at 3.1e-8 with ``eps = 1e-10`` and reached 7.1e-9 with
``1e-12`` (Clarabel then often ends ``AlmostSolved``, which the fixed point
accepts and contactopt judges by its own error, never by Clarabel's status
alone).
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..static.result import RawSolution, Status
from .anitescu import fixed_point
from .problem import ContactProblem

__all__ = ["OPTIONS", "unsupported", "solve", "cone_rows"]

OPTIONS = {
    "fixed_point": "iterate s = mu ||u_t|| to the Coulomb law (default True); False: the Anitescu relaxation once",
    "eps": "Clarabel tol_feas / tol_gap_abs / tol_gap_rel (default min(1e-12, 1e-4 tol))",
    "max_threads": "Clarabel worker threads (default 1)",
    "verbose": "print Clarabel's iteration log",
}

_STATUS = {"Solved": Status.SOLVED, "AlmostSolved": Status.INACCURATE, "MaxIterations": Status.MAX_ITER,
           "MaxTime": Status.MAX_ITER}


def unsupported(problem: ContactProblem) -> str | None:
    return None


def cone_rows(problem: ContactProblem) -> tuple[sp.csr_matrix, sp.csr_matrix | None]:
    """Linear rows ``G`` (``G r >= 0``: normal, and 2D faces) and 3D SOC rows ``S`` (3 per contact, or None)."""
    m, nc = problem.m, problem.n_contacts
    base = np.arange(nc) * m
    rows, cols, vals = [np.arange(nc)], [base], [np.ones(nc)]
    if m == 2:
        for k, sign in enumerate((-1.0, 1.0)):
            ridx = nc * (k + 1) + np.arange(nc)
            rows += [ridx, ridx]
            cols += [base, base + 1]
            vals += [problem.mu, np.full(nc, sign)]
    n_rows = nc if m != 2 else 3 * nc
    G = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(n_rows, problem.n))
    if m != 3:
        return G, None
    S = sp.csr_matrix((np.concatenate([problem.mu, np.ones(2 * nc)]),
                       (np.concatenate([3 * np.arange(nc), 3 * np.arange(nc) + 1, 3 * np.arange(nc) + 2]),
                        np.concatenate([base, base + 1, base + 2]))), shape=(problem.n, problem.n))
    return G, S


def solve(problem: ContactProblem, tol: float, max_iter: int | None, warm_start: NDArray[np.float64] | None,
          options: dict[str, Any]) -> RawSolution:
    """Relaxation or fixed point (``warm_start`` unused: interior points start from their own centre)."""
    import clarabel

    G, S = cone_rows(problem)
    blocks, cones = [-G], [clarabel.NonnegativeConeT(G.shape[0])]
    if S is not None:
        blocks.append(-S)
        cones.extend(clarabel.SecondOrderConeT(3) for _ in range(problem.n_contacts))
    A = sp.vstack(blocks, format="csc")
    b = np.zeros(A.shape[0])
    P = sp.triu(problem.W, format="csc")
    st = clarabel.DefaultSettings()
    st.verbose = bool(options.get("verbose", False))
    st.max_threads = int(options.get("max_threads", 1))
    eps = float(options.get("eps", min(1e-12, tol * 1e-4)))
    st.tol_feas = st.tol_gap_abs = st.tol_gap_rel = eps

    def convex(qs: NDArray[np.float64]) -> tuple[NDArray[np.float64], Status, str, int]:
        sol = clarabel.DefaultSolver(P, qs, A, b, cones, st).solve()
        name = str(sol.status).split(".")[-1]
        x = np.asarray(sol.x, dtype=float)
        return x, _STATUS.get(name, Status.NUMERICAL_ERROR), f"Clarabel {name}", int(sol.iterations)

    return fixed_point(problem, convex, tol, max_iter, bool(options.get("fixed_point", True)), "clarabel")
