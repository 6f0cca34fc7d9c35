"""Clarabel backend (interior point, conic): every static formulation, 2D and 3D cones.

Build
-----
Clarabel solves ``min 1/2 x^T P x + q^T x`` s.t. ``A x + s = b``, ``s in K``.
With ``x = r`` (scaled reactions):

* equilibrium ``H r + F = 0``: rows ``A = H``, ``b = -F``, zero cone;
* polyhedral cone rows ``G r >= 0``: ``A = -G``, ``b = 0``, nonnegative cone;
* 3D Coulomb cones ``S_a r in SOC(3)``: ``A = -S``, ``b = 0``, one SOC per contact.

NNLS is solved as the equivalent second-order cone program ``min t`` s.t.
``y = H r + F``, ``||y|| <= t``, ``x = (r, y, t)``: the same minimiser, but the
interior-point tolerance then controls ``||H r + F||`` itself rather than its
square (the lifted QP ``min 1/2 ||y||^2`` stalls at residuals ~ sqrt(eps);
docs/static.md, "Measured alternatives"). ``feasibility`` has ``P = 0``;
``min_norm`` ``P = I``; ``min_compliance`` ``P = diag(C)``; ``nearest`` ``P = I,
q = -r_ref``.

Which admissible forces
-----------------------
``feasibility`` and ``nnls`` (objective zero on the admissible set): a
solver-dependent interior point, the first point of the interior-point path
that meets the tolerances (close to the analytic centre; few forces exactly
zero: 6.3 % of the normal forces <= 1e-6 <N> on ``fig8_network(nx=60,
ny=40)``, against 60.9 % for the HiGHS vertex). ``min_norm``,
``min_compliance`` and ``nearest``: the unique minimiser of a strictly convex
objective, the same for every method; use these for force statistics.

Retry
-----
With ``P = 0`` (feasibility) the interior point can end on a degraded last
step (measured case in docs/static.md, "Measured alternatives"). When a solve
ends ``AlmostSolved``, ``InsufficientProgress`` or ``NumericalError`` and
contactopt's check rejects it, it is solved once more with Ruiz equilibration
off; ``info["retry"]`` says so.

Recover
-------
``x[:n_c*m]`` are the reactions. On primal infeasibility of a constrained
formulation, the dual ray's equilibrium block ``z_eq`` satisfies ``H^T z_eq in
K*`` and ``F . z_eq > 0``: it is returned as ``info["certificate"]`` for
contactopt to verify. For ``nnls`` the multiplier ``z_eq`` of ``y = H r + F``
is the polished form of the residual direction: dual feasibility of the
``r`` block reads ``H^T z_eq = G^T z_G + S^T z_S``, in ``K*`` to Clarabel's
dual tolerance, and strong duality gives ``F . z_eq = ||H r* + F|| > 0`` when
no static solution exists. The residual ``y`` itself, built from the primal
``r``, is in ``K*`` only to the primal accuracy of ``r`` times ``||H||``
(1.06e-6 relative on ``library.random_network(n=27, dim=3, seed=3, mu=0.3,
load="gravity")``, above :data:`~contactopt.static.certify.CERT_TOL`, where
``z_eq`` violates it by 5.8e-9), so ``z_eq`` is returned as
``info["certificate"]`` too.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .cones import linear_rows, soc_rows
from .problem import StaticProblem
from .result import RawSolution, Status

__all__ = ["OPTIONS", "unsupported", "solve", "solve_nnls_exact"]

OPTIONS = {
    "max_threads": "Clarabel worker threads (default 1)",
    "verbose": "print Clarabel's iteration log",
    "eps": "Clarabel tol_feas / tol_gap_abs / tol_gap_rel (default min(1e-8, tol/100))",
}

_STATUS = {
    "Solved": Status.SOLVED,
    "AlmostSolved": Status.INACCURATE,
    "PrimalInfeasible": Status.INFEASIBLE,
    "AlmostPrimalInfeasible": Status.INFEASIBLE,
    "DualInfeasible": Status.NUMERICAL_ERROR,
    "AlmostDualInfeasible": Status.NUMERICAL_ERROR,
    "MaxIterations": Status.MAX_ITER,
    "MaxTime": Status.MAX_ITER,
    "NumericalError": Status.NUMERICAL_ERROR,
    "InsufficientProgress": Status.NUMERICAL_ERROR,
}


_RETRY = ("AlmostSolved", "InsufficientProgress", "NumericalError")
"""Statuses after which an unbalanced solution is solved once more with
equilibration off (see the module docstring)."""


def unsupported(problem: StaticProblem, formulation: str, method: str) -> str | None:
    return None


def _admissible(problem: StaticProblem, r: NDArray[np.float64], tol: float) -> bool:
    return bool(r.size == problem.n_contacts * problem.m and np.all(np.isfinite(r))
                and problem.equilibrium_residual(r) <= tol and problem.cone_violation(r) <= tol)


def _cone_blocks(problem: StaticProblem, n_x: int) -> tuple[list[sp.spmatrix], list[NDArray[np.float64]], list[Any]]:
    import clarabel

    n = problem.n_contacts * problem.m
    pad = n_x - n
    G = linear_rows(problem)
    blocks: list[sp.spmatrix] = [sp.hstack([-G, sp.csr_matrix((G.shape[0], pad))]) if pad else -G]
    rhs = [np.zeros(G.shape[0])]
    cones: list[Any] = [clarabel.NonnegativeConeT(G.shape[0])]
    if problem.m == 3:
        S = soc_rows(problem)
        blocks.append(sp.hstack([-S, sp.csr_matrix((S.shape[0], pad))]) if pad else -S)
        rhs.append(np.zeros(S.shape[0]))
        cones.extend(clarabel.SecondOrderConeT(3) for _ in range(problem.n_contacts))
    return blocks, rhs, cones


def _settings(tol: float, max_iter: int | None, options: dict[str, Any]) -> Any:
    import clarabel

    st = clarabel.DefaultSettings()
    st.verbose = bool(options.get("verbose", False))
    st.max_threads = int(options.get("max_threads", 1))
    eps = float(options.get("eps", min(1e-8, tol / 100.0)))
    st.tol_feas = st.tol_gap_abs = st.tol_gap_rel = eps
    st.tol_infeas_abs = st.tol_infeas_rel = min(st.tol_infeas_abs, eps)
    if max_iter is not None:
        st.max_iter = int(max_iter)
    return st


def _assemble(
    problem: StaticProblem, formulation: str, options: dict[str, Any]
) -> tuple[sp.csc_matrix, NDArray[np.float64], sp.csc_matrix, NDArray[np.float64], list[Any], int]:
    import clarabel

    n = problem.n_contacts * problem.m
    H, F = problem.H, problem.F
    n_dof = H.shape[0]
    if formulation == "nnls":
        # min t  s.t.  y = H r + F,  ||y|| <= t: the same minimiser as 1/2 ||y||^2, but
        # the interior-point tolerance then bounds ||y|| itself, not its square
        n_x = n + n_dof + 1
        P = sp.csc_matrix((n_x, n_x))
        q = np.zeros(n_x)
        q[-1] = 1.0
        A_eq = sp.hstack([H, -sp.identity(n_dof), sp.csr_matrix((n_dof, 1))])
        b_eq = -F
        lift = sp.identity(n_x, format="csr")[n:]
        A_soc = -sp.vstack([lift[-1:], lift[:-1]])
    else:
        n_x = n
        q = np.zeros(n)
        if formulation == "feasibility":
            P = sp.csc_matrix((n, n))
        elif formulation == "min_norm":
            P = sp.identity(n, format="csc")
        elif formulation == "min_compliance":
            assert problem.compliance is not None
            P = sp.diags(problem.compliance, format="csc")
        elif formulation == "nearest":
            P = sp.identity(n, format="csc")
            q = -np.asarray(options["reference"], dtype=float)
        else:  # pragma: no cover - solve_static validates formulations
            raise ValueError(formulation)
        A_eq = H
        b_eq = -F
        A_soc = None
    blocks, rhs, cones = _cone_blocks(problem, n_x)
    if A_soc is not None:
        blocks.append(A_soc)
        rhs.append(np.zeros(A_soc.shape[0]))
        cones.append(clarabel.SecondOrderConeT(A_soc.shape[0]))
    if n_dof:
        blocks.insert(0, A_eq)
        rhs.insert(0, b_eq)
        cones.insert(0, clarabel.ZeroConeT(n_dof))
    A = sp.vstack(blocks, format="csc")
    b = np.concatenate(rhs)
    return sp.triu(P, format="csc"), q, A, b, cones, n_dof


def solve(
    problem: StaticProblem,
    formulation: str,
    method: str,
    tol: float,
    max_iter: int | None,
    callback: Callable[[dict[str, Any]], None] | None,
    options: dict[str, Any],
) -> RawSolution:
    """Build, solve with Clarabel, recover the reactions (module docstring)."""
    import clarabel

    P, q, A, b, cones, n_dof = _assemble(problem, formulation, options)
    n = problem.n_contacts * problem.m
    settings = _settings(tol, max_iter, options)
    sol = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
    name = str(sol.status).split(".")[-1]
    info: dict[str, Any] = {}
    if name in _RETRY and not _admissible(problem, np.asarray(sol.x, dtype=float)[:n], tol):
        settings.equilibrate_enable = False
        again = clarabel.DefaultSolver(P, q, A, b, cones, settings).solve()
        info["retry"] = f"first solve {name}; solved again without equilibration"
        sol, name = again, str(again.status).split(".")[-1]
    status = _STATUS.get(name, Status.NUMERICAL_ERROR)
    x = np.asarray(sol.x, dtype=float)
    info.update(backend_status=name, objective=float(sol.obj_val))
    z = np.asarray(sol.z, dtype=float)
    if (status is Status.INFEASIBLE and formulation != "nnls") or (formulation == "nnls" and n_dof
                                                                    and np.all(np.isfinite(z[:n_dof]))):
        info["certificate"] = z[:n_dof]
    r = x[:n] if x.size >= n and np.all(np.isfinite(x[:n])) else np.zeros(n)
    return RawSolution(r, status, f"Clarabel: {name}", int(sol.iterations), info)


def solve_nnls_exact(problem: StaticProblem) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Scaled NNLS minimiser by Clarabel at tight tolerance, and the dual candidate ray ``z_eq``
    (module docstring, "Recover"), for certificates."""
    raw = solve(problem, "nnls", "clarabel", 1e-10, 200, None, {"eps": 1e-10})
    return raw.r, raw.info.get("certificate")
