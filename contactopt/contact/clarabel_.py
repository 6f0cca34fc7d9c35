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
alone). A convex solve that ends ``InsufficientProgress`` or ``NumericalError``
is solved once more with equilibration off, then at ``RETRY_EPS`` (on the
Siconos Box_Stacks FCLIB problem the first solve at ``eps = 1e-12`` made no
progress; at 1e-10 it is solved, error 8.1e-7, and the fixed point then
stalls there: ``inaccurate``, not ``numerical_error``).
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

RETRY_EPS = 1e-10
"""Tolerance of the last retry of a convex solve that ended InsufficientProgress or NumericalError."""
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

    def once(qs: NDArray[np.float64], settings: Any) -> tuple[NDArray[np.float64], str, int]:
        sol = clarabel.DefaultSolver(P, qs, A, b, cones, settings).solve()
        return np.asarray(sol.x, dtype=float), str(sol.status).split(".")[-1], int(sol.iterations)

    def convex(qs: NDArray[np.float64]) -> tuple[NDArray[np.float64], Status, str, int]:
        x, name, its = once(qs, st)
        if name in _STATUS:
            return x, _STATUS[name], f"Clarabel {name}", its
        # InsufficientProgress / NumericalError: once more without equilibration, then at RETRY_EPS
        for label, change in (("equilibration off", {"equilibrate_enable": False}),
                              (f"eps {max(eps, RETRY_EPS):g}", {"tol_feas": max(eps, RETRY_EPS),
                                                                "tol_gap_abs": max(eps, RETRY_EPS),
                                                                "tol_gap_rel": max(eps, RETRY_EPS)})):
            retry = clarabel.DefaultSettings()
            for key in ("verbose", "max_threads", "tol_feas", "tol_gap_abs", "tol_gap_rel"):
                setattr(retry, key, getattr(st, key))
            for key, val in change.items():
                setattr(retry, key, val)
            x2, name2, its2 = once(qs, retry)
            its += its2
            if name2 in _STATUS:
                return x2, _STATUS[name2], f"Clarabel {name} at eps {eps:g}, {name2} with {label}", its
        return x, Status.NUMERICAL_ERROR, f"Clarabel {name} (also with equilibration off and at a looser eps)", its

    return fixed_point(problem, convex, tol, max_iter, bool(options.get("fixed_point", True)), "clarabel")
