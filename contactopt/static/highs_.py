"""HiGHS backend (``scipy.optimize.linprog(method="highs")``): feasibility as an LP.

Build
-----
Unknowns the scaled reactions ``r``; equality rows ``H r = -F``; bounds
``r_n >= 0`` (tangential components free); for 2D Coulomb cones the
inequality rows ``-(mu r_n - r_t) <= 0`` and ``-(mu r_n + r_t) <= 0`` (the
non-``r_n`` rows of :func:`contactopt.static.cones.linear_rows`). Objective
(option ``objective``):

* ``"sum_normal"`` (default): ``min sum_a r_a,n``, the admissible forces of
  least total normal force. The optimum is a vertex of the admissible set,
  with at most ``rank(H)`` non-zero components -- an isostatic sub-network
  carrying the load -- and its value is a number that other methods (cvxpy
  with the same objective) can be checked against; it is bounded below by 0
  even when the admissible set is unbounded (fixed walls on opposite sides).
* ``"zero"``: ``min 0``, any feasible point (whatever vertex HiGHS stops at).

Which admissible forces: an LP vertex, not a typical member of the set. With
the default objective most of the indeterminate contacts carry exactly zero
force: on ``library.fig8_network(nx=60, ny=40)`` (6461 contacts,
frictionless) 60.9 % of the normal forces are <= 1e-6 <N>, against 6.3 % for
Clarabel feasibility (docs/static.md, "Measured alternatives"). Force
statistics such as P(N) of a vertex are those of the LP, not of the packing:
use a named selection (``min_norm``, ``min_compliance``) for them.

Only ``feasibility`` is an LP: the NNLS and the selections (minimum norm,
minimum compliance, nearest) are quadratic programs -- use ``clarabel`` or
``osqp``. 3D Coulomb cones are second-order cones: use ``clarabel`` or
``cvxpy``. :func:`unsupported` says so.

Tolerance
---------
HiGHS ``primal_feasibility_tolerance = dual_feasibility_tolerance =
min(1e-7, tol / 10)`` (option ``eps`` overrides): a per-row violation bound
in scaled force units, so the per-body residual stays below ``tol`` for
``<N> ~ 1``. ``max_iter`` is the simplex iteration cap.

Presolve
--------
HiGHS's presolve declared feasible problems infeasible when H has dependent
equilibrium rows (e.g. ``library.random_network(n=64, seed=9)``, 129 rows of
rank 112, feasible by construction: "The problem is infeasible" with
presolve, optimal without). An infeasible verdict is therefore re-checked by a
solve without presolve (``info["resolved_without_presolve"]``); option
``presolve=False`` skips presolve from the start.

Recover
-------
``res.x`` are the reactions. linprog's statuses: 0 optimal -> solved, 1
iteration limit -> max_iter, 2 infeasible -> infeasible, 3 unbounded and 4
numerical difficulties -> numerical_error (neither objective can be unbounded
below on the cone). scipy does not expose HiGHS's Farkas ray; on
infeasibility contactopt computes the exact certificate itself
(:func:`contactopt.static.certify.lp_certificate`).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..errors import OptionError
from .cones import is_polyhedral, linear_rows
from .problem import StaticProblem
from .result import RawSolution, Status

__all__ = ["OPTIONS", "OBJECTIVES", "unsupported", "solve", "lp_data", "objective"]

OPTIONS = {
    "objective": "LP objective: 'sum_normal' (default, least total normal force) or 'zero'",
    "eps": "HiGHS primal/dual feasibility tolerance (default min(1e-7, tol / 10))",
    "presolve": "HiGHS presolve (default True)",
}

OBJECTIVES = ("sum_normal", "zero")

_STATUS = {
    0: Status.SOLVED,
    1: Status.MAX_ITER,
    2: Status.INFEASIBLE,
    3: Status.NUMERICAL_ERROR,
    4: Status.NUMERICAL_ERROR,
}


def unsupported(problem: StaticProblem, formulation: str, method: str) -> str | None:
    """Reason HiGHS cannot solve this problem, or None."""
    if formulation != "feasibility":
        return (f"{formulation!r} is a quadratic program and HiGHS here solves the feasibility LP only "
                "(use 'clarabel' or 'osqp')")
    if not is_polyhedral(problem):
        return "3D Coulomb cones are second-order cones, not an LP (use 'clarabel' or 'cvxpy')"
    return None


def lp_data(
    problem: StaticProblem,
) -> tuple[sp.csr_matrix | None, NDArray[np.float64] | None, list[tuple[float | None, float | None]]]:
    """The feasibility LP's ``A_ub``, ``b_ub`` (``A_ub r <= b_ub``) and variable bounds.

    Equality rows are ``problem.H r = -problem.F``. Frictionless: no ``A_ub``;
    2D Coulomb: the two friction rows per contact (module docstring).
    """
    n_c, m = problem.n_contacts, problem.m
    bounds: list[tuple[float | None, float | None]] = [(0.0, None), *[(None, None)] * (m - 1)] * n_c
    if m == 1:
        return None, None, bounds
    G = linear_rows(problem)[n_c:]
    return (-G).tocsr(), np.zeros(G.shape[0]), bounds


def objective(problem: StaticProblem, name: str) -> NDArray[np.float64]:
    """Cost vector of the LP objective ``name`` (one of :data:`OBJECTIVES`)."""
    if name not in OBJECTIVES:
        raise OptionError(f"highs: option objective={name!r}; expected one of {', '.join(OBJECTIVES)}")
    c = np.zeros(problem.n_contacts * problem.m)
    if name == "sum_normal":
        c[:: problem.m] = 1.0
    return c


def solve(
    problem: StaticProblem,
    formulation: str,
    method: str,
    tol: float,
    max_iter: int | None,
    callback: Callable[[dict[str, Any]], None] | None,
    options: dict[str, Any],
) -> RawSolution:
    """Build, solve with linprog/HiGHS, recover the reactions (module docstring)."""
    from scipy.optimize import linprog

    name = str(options.get("objective", "sum_normal"))
    c = objective(problem, name)
    A_ub, b_ub, bounds = lp_data(problem)
    eps = float(options.get("eps", min(1e-7, tol / 10.0)))
    opts: dict[str, Any] = {
        "primal_feasibility_tolerance": eps, "dual_feasibility_tolerance": eps,
        "presolve": bool(options.get("presolve", True)),
    }
    if max_iter is not None:
        opts["maxiter"] = int(max_iter)
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=problem.H, b_eq=-problem.F, bounds=bounds,
                  method="highs", options=opts)
    confirmed = False
    if int(res.status) == 2 and opts["presolve"]:  # presolve's verdict is re-checked (module docstring)
        opts["presolve"] = False
        res = linprog(c, A_ub=A_ub, b_ub=b_ub, A_eq=problem.H, b_eq=-problem.F, bounds=bounds,
                      method="highs", options=opts)
        confirmed = True
    status = _STATUS.get(int(res.status), Status.NUMERICAL_ERROR)
    n = problem.n_contacts * problem.m
    x = None if res.x is None else np.asarray(res.x, dtype=float)
    r = x if x is not None and x.size == n and np.all(np.isfinite(x)) else np.zeros(n)
    iters = int(getattr(res, "nit", 0) or 0)
    info: dict[str, Any] = {"backend_status": int(res.status), "objective_used": name, "eps": eps,
                            "resolved_without_presolve": confirmed}
    if res.fun is not None and status is Status.SOLVED:
        info["objective"] = float(res.fun)
    return RawSolution(r, status, f"HiGHS: {res.message}", iters, info)
