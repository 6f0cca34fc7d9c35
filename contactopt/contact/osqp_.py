"""OSQP (ADMM) on the frictionless LCP and on the faceted 2D relaxation, with the Coulomb fixed point.

Frictionless: the QP ``min 1/2 r^T W r + q^T r``, ``r >= 0`` (equivalent to
the LCP for PSD W). 2D friction: the same objective with ``q + s`` over the
2D cone written as its two faces ``mu r_n -+ r_t >= 0`` plus ``r_n >= 0``
(exact in 2D), and the fixed point of :mod:`.anitescu`. 3D cones are not
polyhedral: use ``nsgs`` or ``clarabel``. Settings: ``eps_abs = eps_rel =
min(1e-10, tol / 100)`` (option ``eps``), polishing on (it recovers the
active set exactly when the reduced KKT system is regular); the result is
judged by contactopt's own error.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..static.result import RawSolution, Status
from .anitescu import fixed_point
from .clarabel_ import cone_rows
from .problem import ContactProblem

__all__ = ["OPTIONS", "MAX_ITER", "unsupported", "solve"]

MAX_ITER = 50_000
"""Default ADMM iteration cap of each convex solve."""

OPTIONS = {
    "fixed_point": "iterate s = mu ||u_t|| to the Coulomb law (default True); False: the Anitescu relaxation once",
    "eps": "OSQP eps_abs / eps_rel (default min(1e-10, tol/100))",
    "polishing": "OSQP solution polishing (default True)",
    "max_admm_iter": f"ADMM iteration cap of each convex solve (default {MAX_ITER})",
    "verbose": "print OSQP's log",
}


def unsupported(problem: ContactProblem) -> str | None:
    if problem.m == 3:
        return "OSQP takes polyhedral cones only (frictionless or 2D friction), not 3D Coulomb cones"
    return None


def solve(problem: ContactProblem, tol: float, max_iter: int | None, warm_start: NDArray[np.float64] | None,
          options: dict[str, Any]) -> RawSolution:
    """Frictionless QP, or the 2D relaxation / fixed point, warm-started from ``warm_start``."""
    import osqp

    G, _ = cone_rows(problem)
    eps = float(options.get("eps", min(1e-10, tol / 100.0)))
    solver = osqp.OSQP()
    solver.setup(sp.triu(problem.W, format="csc"), problem.q.copy(), sp.csc_matrix(G), np.zeros(G.shape[0]),
                 np.full(G.shape[0], np.inf), eps_abs=eps, eps_rel=eps, polishing=bool(options.get("polishing", True)),
                 verbose=bool(options.get("verbose", False)), max_iter=int(options.get("max_admm_iter", MAX_ITER)))
    if warm_start is not None:
        solver.warm_start(x=np.asarray(warm_start, dtype=float))

    def convex(qs: NDArray[np.float64]) -> tuple[NDArray[np.float64], Status, str, int]:
        solver.update(q=qs)
        res = solver.solve(raise_error=False)
        name = str(res.info.status)
        status = {"solved": Status.SOLVED, "solved inaccurate": Status.INACCURATE,
                  "maximum iterations reached": Status.MAX_ITER}.get(name, Status.NUMERICAL_ERROR)
        x = np.asarray(res.x, dtype=float) if res.x is not None else np.full(problem.n, np.nan)
        return x, status, f"OSQP {name}", int(res.info.iter)

    return fixed_point(problem, convex, tol, max_iter, bool(options.get("fixed_point", True)), "osqp")
