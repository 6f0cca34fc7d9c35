"""Non-smooth Gauss--Seidel (NSGS) over contacts: the LMGC90 / Siconos method.

Each sweep visits the contacts in turn; contact ``a``, the others fixed,
gets the exact Coulomb solution of its one-contact problem ``u_a = W_aa r_a +
q_a'``, ``q_a' = q_a + sum_{b != a} W_ab r_b`` (:mod:`._kernels`: closed form
for m = 1, 2; for m = 3 the sticking test in closed form, else a semismooth
Newton on the Alart--Curnier function, the angle search only as its
fallback; local error <= 1e-14), and ``u = W r + q`` is updated at once, so the next contact sees the
new impulse. Without friction this is projected Gauss--Seidel on the LCP.

Stopping: contactopt's Siconos-scaled error (:meth:`ContactProblem.error`'s
formula, evaluated by the compiled :func:`._kernels._error`) is evaluated
every ``check_every`` sweeps; a value <= ``tol``, and the value after the last
sweep, is re-evaluated with ``u = W r + q`` recomputed (free of the round-off
of the incremental updates), and that value decides: ``solved`` when it is <=
``tol``, else ``max_iter``.

With the natural or reversed order the whole solve is one kernel call
(:func:`._kernels._solve_csr`), so that a small problem is not dominated by
Python calls: the error of the start (a start within ``tol`` returns without
set-up); W's CSC arrays from its CSR arrays (:func:`._kernels._csr_to_csc`),
the diagonal blocks and, for m = 3, their preparation once
(:func:`._kernels._prepare_all3`: each block, its inverse, the Alart--Curnier
parameters); then sweeps, the error checked on the incrementally updated
``u`` and confirmed on ``u = W r + q`` recomputed (:func:`._kernels._nsgs`).
The random order reshuffles in Python between sweeps.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import OptionError
from ..static.result import RawSolution, Status
from ._kernels import kernels
from .problem import ContactProblem

__all__ = ["OPTIONS", "ORDERS", "MAX_ITER", "diagonal_blocks", "unsupported", "solve"]

ORDERS = ("natural", "reversed", "random")
MAX_ITER = 10_000
"""Default sweep cap."""

OPTIONS = {
    "order": f"contact order of each sweep: one of {', '.join(ORDERS)} (default natural; random reshuffles every sweep)",
    "seed": "seed of the random order (default 0)",
    "omega": "over-relaxation factor in (0, 2) (default 1)",
    "check_every": "sweeps between error evaluations (default 5)",
    "backend": "kernel path: auto, numba or python (default auto)",
}


def diagonal_blocks(problem: ContactProblem) -> NDArray[np.float64]:
    """The contacts' diagonal blocks ``W_aa``, shape (n_contacts, m, m)."""
    m = problem.m
    C = problem.W.tocoo()
    keep = C.row // m == C.col // m
    Wd = np.zeros((problem.n_contacts, m, m))
    np.add.at(Wd, (C.row[keep] // m, C.row[keep] % m, C.col[keep] % m), C.data[keep])
    return Wd


def unsupported(problem: ContactProblem) -> str | None:
    return None


def solve(problem: ContactProblem, tol: float, max_iter: int | None, warm_start: NDArray[np.float64] | None,
          options: dict[str, Any]) -> RawSolution:
    """Sweep to ``tol`` (module docstring)."""
    order_name = options.get("order", "natural")
    if order_name not in ORDERS:
        raise OptionError(f"solve_contact: nsgs order {order_name!r} unknown; valid: {', '.join(ORDERS)}")
    omega = float(options.get("omega", 1.0))
    if not 0.0 < omega < 2.0:
        raise OptionError(f"solve_contact: nsgs omega must be in (0, 2), got {omega}")
    check = int(options.get("check_every", 5))
    if check < 1:
        raise OptionError(f"solve_contact: nsgs check_every must be >= 1, got {check}")
    k = kernels(str(options.get("backend", "auto")))
    cap = MAX_ITER if max_iter is None else int(max_iter)
    m, nc = problem.m, problem.n_contacts
    W = problem.W
    w_indptr, w_indices, w_data = W.indptr, W.indices, np.asarray(W.data, dtype=float)
    if w_indptr.dtype != np.int32 or w_indices.dtype != np.int32:  # the kernels are compiled for int32, int64
        w_indptr, w_indices = w_indptr.astype(np.int64), w_indices.astype(np.int64)
    r = np.zeros(problem.n) if warm_start is None else np.array(warm_start, dtype=float)
    q = np.ascontiguousarray(problem.q, dtype=float)
    mu = np.ascontiguousarray(problem.mu, dtype=float)
    if order_name != "random":
        sweeps, err, dmax = k.solve_csr(w_indptr, w_indices, w_data, q, mu, m, r, order_name == "reversed", omega,
                                        float(tol), cap, check)
        sweeps, err, dmax = int(sweeps), float(err), float(dmax)
    else:
        indptr, indices, data = k.csr_to_csc(w_indptr, w_indices, w_data, problem.n)
        Wd = k.diagonal_blocks(indptr, indices, data, m)
        q_norm = float(np.linalg.norm(q))
        rng = np.random.default_rng(int(options.get("seed", 0)))
        u = np.asarray(W @ r + q)
        err = k.error(r, u, mu, m, q_norm)
        sweeps, dmax = 0, 0.0
        while err > tol and sweeps < cap:
            n = min(check - sweeps % check, cap - sweeps)  # sweeps up to the next error evaluation
            for _ in range(n):
                order = rng.permutation(nc).astype(np.int64)
                dmax = float(k.sweep(indptr, indices, data, Wd, mu, r, u, order, omega))
            sweeps += n
            u = np.asarray(W @ r + q)  # drop the round-off of the incremental updates
            err = k.error(r, u, mu, m, q_norm)
    status = Status.SOLVED if err <= tol else Status.MAX_ITER
    msg = (f"NSGS: error {err:.2e} after {sweeps} sweeps" if status is Status.SOLVED
           else f"NSGS: error {err:.2e} > tol {tol:g} after {sweeps} sweeps (max_iter)")
    return RawSolution(r, status, msg, sweeps,
                       {"formulation": "lcp" if m == 1 else "coulomb", "last_step": dmax, "compiled": k.compiled})
