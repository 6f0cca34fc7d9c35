"""OSQP backend (ADMM, quadratic programs): polyhedral cones only.

Build
-----
OSQP solves ``min 1/2 x^T P x + q^T x`` subject to ``l <= A x <= u``. With
scaled reactions ``r`` and the polyhedral cone rows ``G`` of
:func:`contactopt.static.cones.linear_rows` (``G r >= 0``: frictionless
``r_n >= 0``; 2D Coulomb also ``mu r_n -+ r_t >= 0``):

* equilibrium ``H r + F = 0``: rows ``H`` with ``l = u = -F``;
* cone: rows ``G`` with ``l = 0``, ``u = +inf``.

``nnls`` is lifted as in :mod:`contactopt.static.clarabel_`: ``x = (r, y)``,
``y = H r + F`` (rows ``[H, -I]``, ``l = u = -F``), ``P = blkdiag(0, I)``, so
the matrices stay as sparse as H instead of forming ``H^T H``.
``min_norm``: ``P = I``; ``min_compliance``: ``P = diag(C)``; ``nearest``:
``P = I``, ``q = -r_ref``.

``feasibility`` (``P = 0``, an LP) is solved as the minimum-norm QP: every
minimiser of the QP is a feasible point, and ADMM converges on a strongly
convex objective in a few hundred iterations where the LP form needs tens of
thousands and returns an arbitrary point of the set. The objective actually
minimised is recorded in ``info["objective_used"]``. For an exact vertex use
``method="highs"``; for an interior point ``method="clarabel"``.

Which admissible forces: ``min_norm``/``min_compliance``/``nearest`` (and
``feasibility``, solved as ``min_norm``) the unique selection; ``nnls`` the
limit of ADMM from its zero start, a solver-dependent member of the set.

3D Coulomb cones are second-order cones, which OSQP does not take:
:func:`unsupported` says so (use ``clarabel`` or ``cvxpy``).

Tolerance
---------
``eps_abs = eps_rel = eps_prim_inf = tol / 100`` (option ``eps`` overrides).
OSQP bounds the largest component of ``A x - z`` by ``eps_abs + eps_rel *
max(||A x||_inf, ||z||_inf)`` and the dual residual likewise; a body has at
most ``d`` (frictionless) or ``d + 1`` (2D frictional) residual rows in scaled
force units. A factor 10 would do for the constrained formulations, but the
lifted NNLS reaches ``H r + F = 0`` only through its dual residual, and on a
20 x 20 Fig. 8 lattice (1069 contacts) the per-body residual came out at about
50 ``eps`` (``eps = 1e-7``: 5e-6 <N>, 2775 iterations; ``1e-8``: 5e-7 <N>,
6425 iterations), and the cone violation of the minimum-norm QP at ``eps =
1e-7`` exceeded 1e-6 <N>; hence ``tol / 100``. Polishing is on (it recovers the
active set exactly when the reduced KKT system is regular; on hyperstatic NNLS
it usually is not, and the ADMM iterate stands). ``eps_prim_inf`` is the same
``eps``, so a returned certificate violates the dual cone by no more than
that. Default ``max_iter`` 50 000 (OSQP's own is 4 000).

Recover
-------
``x[:n_c*m]`` are the reactions. On primal infeasibility OSQP returns
``y = prim_inf_cert`` with ``A^T y = 0`` and ``u^T y_+ + l^T y_- < 0``. Split
``y = (y_eq, y_G)``: the cone rows have ``u = +inf`` so ``y_G <= 0``, and
``A^T y = 0`` reads ``H^T y_eq = G^T (-y_G)``, an element of ``K* = {G^T
lambda : lambda >= 0}``; the equality rows give ``-F . y_eq < 0``. So ``v =
y_eq`` satisfies ``H^T v in K*`` and ``F . v > 0``: it is passed on as
``info["certificate"]`` (contactopt verifies it; an inexact one falls back
to the exact LP certificate of :mod:`contactopt.static.certify`).

References
----------
Stellato, Banjac, Goulart, Bemporad & Boyd, OSQP: an operator splitting solver
for quadratic programs, Math. Prog. Comp. 12, 637 (2020),
doi:10.1007/s12532-020-00179-2.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .cones import is_polyhedral, linear_rows
from .problem import StaticProblem
from .result import RawSolution, Status

__all__ = ["OPTIONS", "unsupported", "solve"]

OPTIONS = {
    "eps": "OSQP eps_abs = eps_rel = eps_prim_inf (default tol / 100)",
    "polishing": "OSQP solution polishing (default True)",
    "verbose": "print OSQP's iteration log",
    "rho": "initial ADMM step rho (default OSQP's 0.1)",
}

MAX_ITER = 50_000

_STATUS = {
    "OSQP_SOLVED": Status.SOLVED,
    "OSQP_SOLVED_INACCURATE": Status.INACCURATE,
    "OSQP_PRIMAL_INFEASIBLE": Status.INFEASIBLE,
    "OSQP_PRIMAL_INFEASIBLE_INACCURATE": Status.INFEASIBLE,
    "OSQP_DUAL_INFEASIBLE": Status.NUMERICAL_ERROR,
    "OSQP_DUAL_INFEASIBLE_INACCURATE": Status.NUMERICAL_ERROR,
    "OSQP_MAX_ITER_REACHED": Status.MAX_ITER,
    "OSQP_TIME_LIMIT_REACHED": Status.MAX_ITER,
    "OSQP_NON_CVX": Status.NUMERICAL_ERROR,
    "OSQP_SIGINT": Status.STOPPED,
    "OSQP_UNSOLVED": Status.NUMERICAL_ERROR,
}


def unsupported(problem: StaticProblem, formulation: str, method: str) -> str | None:
    """Reason OSQP cannot solve this problem, or None."""
    if not is_polyhedral(problem):
        return "OSQP takes polyhedral cones only (frictionless or 2D friction), not 3D Coulomb cones"
    return None


def _status(val: int) -> tuple[Status, str]:
    import osqp

    try:
        name = osqp.SolverStatus(int(val)).name
    except ValueError:
        return Status.NUMERICAL_ERROR, f"unknown OSQP status {val}"
    return _STATUS.get(name, Status.NUMERICAL_ERROR), name


def _assemble(
    problem: StaticProblem, formulation: str, options: dict[str, Any]
) -> tuple[sp.csc_matrix, NDArray[np.float64], sp.csc_matrix, NDArray[np.float64], NDArray[np.float64], str]:
    """``P, q, A, l, u`` and the objective actually minimised (module docstring)."""
    n = problem.n_contacts * problem.m
    H, F = problem.H, problem.F
    n_dof = H.shape[0]
    G = linear_rows(problem)
    used = formulation
    if formulation == "nnls":
        P = sp.block_diag([sp.csc_matrix((n, n)), sp.identity(n_dof)], format="csc")
        q = np.zeros(n + n_dof)
        A = sp.vstack([sp.hstack([H, -sp.identity(n_dof)]), sp.hstack([G, sp.csr_matrix((G.shape[0], n_dof))])])
    else:
        q = np.zeros(n)
        if formulation in ("feasibility", "min_norm"):
            P = sp.identity(n, format="csc")
            used = "min_norm"
        elif formulation == "min_compliance":
            assert problem.compliance is not None
            P = sp.diags(problem.compliance, format="csc")
        elif formulation == "nearest":
            P = sp.identity(n, format="csc")
            q = -np.asarray(options["reference"], dtype=float)
        else:  # pragma: no cover - solve_static validates formulations
            raise ValueError(formulation)
        A = sp.vstack([H, G])
    lo = np.concatenate([-F, np.zeros(G.shape[0])])
    hi = np.concatenate([-F, np.full(G.shape[0], np.inf)])
    return sp.triu(P, format="csc"), q, sp.csc_matrix(A), lo, hi, used


def solve(
    problem: StaticProblem,
    formulation: str,
    method: str,
    tol: float,
    max_iter: int | None,
    callback: Callable[[dict[str, Any]], None] | None,
    options: dict[str, Any],
) -> RawSolution:
    """Build, solve with OSQP, recover the reactions (module docstring)."""
    import osqp

    P, q, A, lo, hi, used = _assemble(problem, formulation, options)
    eps = float(options.get("eps", tol / 100.0))
    settings: dict[str, Any] = {
        "eps_abs": eps, "eps_rel": eps, "eps_prim_inf": eps, "polishing": bool(options.get("polishing", True)),
        "verbose": bool(options.get("verbose", False)),
        "max_iter": int(max_iter) if max_iter is not None else MAX_ITER,
    }
    if "rho" in options:
        settings["rho"] = float(options["rho"])
    solver = osqp.OSQP()
    solver.setup(P, q, A, lo, hi, **settings)
    res = solver.solve(raise_error=False)
    status, name = _status(res.info.status_val)
    n = problem.n_contacts * problem.m
    n_dof = problem.n_dof
    x = np.asarray(res.x, dtype=float) if res.x is not None else np.full(n, np.nan)
    r = x[:n] if x.size >= n and np.all(np.isfinite(x[:n])) else np.zeros(n)
    info: dict[str, Any] = {
        "backend_status": name, "objective": float(res.info.obj_val), "objective_used": used,
        "polish_status": int(res.info.status_polish), "eps": eps,
    }
    if status is Status.INFEASIBLE and formulation != "nnls" and res.prim_inf_cert is not None:
        cert = np.asarray(res.prim_inf_cert, dtype=float)
        if np.all(np.isfinite(cert[:n_dof])):
            info["certificate"] = cert[:n_dof].copy()
    iters = int(res.info.iter)
    return RawSolution(r, status, f"OSQP: {res.info.status}", iters, info)
