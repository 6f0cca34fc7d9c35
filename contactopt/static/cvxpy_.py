"""cvxpy backend: every static formulation written as readable model code.

This backend is the cross-check of the hand-built ones (:mod:`.clarabel_`,
:mod:`.osqp_`, :mod:`.highs_`): the same problems, stated the way a reader
would write them on paper, handed to any installed conic solver (option
``solver``: ``"CLARABEL"`` (default), ``"SCS"``; ``"OSQP"`` and ``"HIGHS"``
for polyhedral cones only).

Model
-----
``r`` is the (n_c*m,) vector of scaled reactions, contact-major (``r[0::m]``
normal components). Constraints:

* equilibrium: ``H r + F == 0`` (every formulation except NNLS);
* frictionless: ``r_n >= 0``;
* 2D Coulomb: ``r_n >= 0``, ``|r_t| <= mu r_n``;
* 3D Coulomb: ``r_n >= 0``, ``(mu r_n, r_t1, r_t2)`` in the second-order cone
  (``cp.SOC``, one per contact).

Objectives: ``nnls`` ``1/2 ||H r + F||^2``; ``feasibility`` ``sum r_n``
(option ``objective="sum_normal"``, the default, matching :mod:`.highs_`) or
``0`` (``"zero"``); ``min_norm`` ``1/2 ||r||^2``; ``min_compliance`` ``1/2
sum_a C_a ||r_a||^2``; ``nearest`` ``1/2 ||r - r_ref||^2``.

Which admissible forces: ``feasibility`` with ``"sum_normal"`` an optimum of
the LP (a vertex when the solver is a simplex, e.g. HiGHS; with an interior
point such as Clarabel, a point of the optimal face); with ``"zero"`` a
solver-dependent point; ``nnls`` a solver-dependent minimiser; the
selections their unique minimiser.

Tolerance
---------
Per solver (option ``eps`` overrides the value): Clarabel ``tol_feas =
tol_gap_abs = tol_gap_rel = min(1e-8, tol / 100)``; SCS ``eps_abs = eps_rel =
min(1e-6, tol / 10)`` (first order, low accuracy); OSQP ``eps_abs = eps_rel =
tol / 100`` with polishing (see :mod:`.osqp_` for the factor); HiGHS ``primal/dual_feasibility_tolerance =
min(1e-7, tol / 10)``.

Recover
-------
``r.value``. cvxpy's statuses map onto :class:`Status` (``optimal`` solved,
``optimal_inaccurate`` inaccurate, ``infeasible[_inaccurate]`` infeasible,
``user_limit`` max_iter, anything else numerical_error). On infeasibility the
dual value ``v`` of the equilibrium constraint is cvxpy's Farkas ray, with
``H^T v in K*`` and ``F . v > 0``: it goes to ``info["certificate"]``.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import OptionError
from .problem import StaticProblem
from .result import RawSolution, Status

__all__ = ["OPTIONS", "SOLVERS", "unsupported", "solve", "build"]

OPTIONS = {
    "solver": "cvxpy solver name: CLARABEL (default), SCS, OSQP, HIGHS",
    "objective": "feasibility objective: 'sum_normal' (default) or 'zero'",
    "eps": "the solver's accuracy setting (module docstring)",
    "verbose": "print the solver's log",
}

SOLVERS = ("CLARABEL", "SCS", "OSQP", "HIGHS")
"""Solvers this backend knows how to set up; SOC-capable ones first."""

_SOC_SOLVERS = ("CLARABEL", "SCS")

_STATUS = {
    "optimal": Status.SOLVED,
    "optimal_inaccurate": Status.INACCURATE,
    "infeasible": Status.INFEASIBLE,
    "infeasible_inaccurate": Status.INFEASIBLE,
    "unbounded": Status.NUMERICAL_ERROR,
    "unbounded_inaccurate": Status.NUMERICAL_ERROR,
    "user_limit": Status.MAX_ITER,
    "solver_error": Status.NUMERICAL_ERROR,
}


def unsupported(problem: StaticProblem, formulation: str, method: str) -> str | None:
    """Reason cvxpy cannot model this problem, or None (the solver is checked in :func:`solve`)."""
    try:
        import cvxpy
    except ImportError:  # pragma: no cover - cvxpy is a dependency
        return "cvxpy is not installed (pip install cvxpy)"
    if not set(SOLVERS) & set(cvxpy.installed_solvers()):
        return f"none of the solvers {', '.join(SOLVERS)} is installed for cvxpy"
    return None


def _solver_kwargs(solver: str, tol: float, max_iter: int | None, options: dict[str, Any]) -> dict[str, Any]:
    eps = options.get("eps")
    kw: dict[str, Any] = {"verbose": bool(options.get("verbose", False))}
    if solver == "CLARABEL":
        e = float(eps if eps is not None else min(1e-8, tol / 100.0))
        kw.update(tol_feas=e, tol_gap_abs=e, tol_gap_rel=e)
        if max_iter is not None:
            kw["max_iter"] = int(max_iter)
    elif solver == "SCS":
        e = float(eps if eps is not None else min(1e-6, tol / 10.0))
        kw.update(eps_abs=e, eps_rel=e)
        if max_iter is not None:
            kw["max_iters"] = int(max_iter)
    elif solver == "OSQP":
        e = float(eps if eps is not None else tol / 100.0)
        kw.update(eps_abs=e, eps_rel=e, polishing=True)
        kw["max_iter"] = int(max_iter) if max_iter is not None else 50_000
    else:  # HIGHS
        e = float(eps if eps is not None else min(1e-7, tol / 10.0))
        kw.update(primal_feasibility_tolerance=e, dual_feasibility_tolerance=e)
    return kw


def build(problem: StaticProblem, formulation: str, options: dict[str, Any]) -> tuple[Any, Any, Any]:
    """The cvxpy model of ``formulation``: ``(cp.Problem, r, equilibrium constraint or None)``.

    See the module docstring for the model.
    """
    import cvxpy as cp

    n_c, m = problem.n_contacts, problem.m
    H, F = problem.H, problem.F
    r = cp.Variable(n_c * m, name="r")
    rn = r[0::m]
    cones: list[Any] = [rn >= 0]
    if m == 2:
        cones.append(cp.abs(r[1::2]) <= cp.multiply(problem.mu, rn))
    elif m == 3:
        cones.append(cp.SOC(cp.multiply(problem.mu, rn), cp.vstack([r[1::3], r[2::3]]), axis=0))
    equilibrium = H @ r + F == 0
    if formulation == "nnls":
        return cp.Problem(cp.Minimize(0.5 * cp.sum_squares(H @ r + F)), cones), r, None
    if formulation == "feasibility":
        name = str(options.get("objective", "sum_normal"))
        if name not in ("sum_normal", "zero"):
            raise OptionError(f"cvxpy: option objective={name!r}; expected 'sum_normal' or 'zero'")
        objective = cp.Minimize(cp.sum(rn) if name == "sum_normal" else 0)
    elif formulation == "min_norm":
        objective = cp.Minimize(0.5 * cp.sum_squares(r))
    elif formulation == "min_compliance":
        assert problem.compliance is not None
        objective = cp.Minimize(0.5 * cp.sum(cp.multiply(problem.compliance, cp.square(r))))
    elif formulation == "nearest":
        objective = cp.Minimize(0.5 * cp.sum_squares(r - np.asarray(options["reference"], dtype=float)))
    else:  # pragma: no cover - solve_static validates formulations
        raise ValueError(formulation)
    return cp.Problem(objective, [equilibrium, *cones]), r, equilibrium


def solve(
    problem: StaticProblem,
    formulation: str,
    method: str,
    tol: float,
    max_iter: int | None,
    callback: Callable[[dict[str, Any]], None] | None,
    options: dict[str, Any],
) -> RawSolution:
    """Build the cvxpy model, solve it, recover the reactions (module docstring).

    Raises
    ------
    OptionError
        Unknown or uninstalled ``solver``, or a solver that cannot take the
        problem's cones (OSQP and HiGHS with 3D Coulomb cones).
    """
    import cvxpy as cp

    solver = str(options.get("solver", "CLARABEL")).upper()
    installed = [s for s in SOLVERS if s in cp.installed_solvers()]
    if solver not in installed:
        raise OptionError(f"cvxpy: option solver={solver!r} is not available; installed: {', '.join(installed)}")
    if problem.m == 3 and solver not in _SOC_SOLVERS:
        raise OptionError(f"cvxpy: solver {solver} cannot take 3D Coulomb (second-order) cones; use "
                          f"{' or '.join(_SOC_SOLVERS)}")
    prob, r_var, equilibrium = build(problem, formulation, options)
    n = problem.n_contacts * problem.m
    try:
        with warnings.catch_warnings():  # "solution may be inaccurate": the status says so already
            warnings.simplefilter("ignore", UserWarning)
            prob.solve(solver=solver, **_solver_kwargs(solver, tol, max_iter, options))
        name = str(prob.status)
    except cp.error.SolverError as exc:
        name = f"solver_error ({exc})"
    status = _STATUS.get(name, Status.NUMERICAL_ERROR)
    value: NDArray[np.float64] | None = r_var.value
    r = np.asarray(value, dtype=float) if value is not None and np.all(np.isfinite(value)) else np.zeros(n)
    stats = prob.solver_stats if name in _STATUS else None
    iters = int(stats.num_iters) if stats is not None and stats.num_iters is not None else 0
    info: dict[str, Any] = {"backend_status": name, "solver": solver}
    if status in (Status.SOLVED, Status.INACCURATE) and prob.value is not None:
        info["objective"] = float(prob.value)
    if status is Status.INFEASIBLE and equilibrium is not None and equilibrium.dual_value is not None:
        cert = np.asarray(equilibrium.dual_value, dtype=float).ravel()
        if cert.size == problem.n_dof and np.all(np.isfinite(cert)):
            info["certificate"] = cert
    return RawSolution(r, status, f"cvxpy/{solver}: {name}", iters, info)
