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
The random order reshuffles in Python between sweeps, and sweeps plain: its
map changes every sweep, which leaves the mixing below nothing to model.
``info["history"]`` holds the error at the start, after the compiled plain
phase and at every check after it.

Anderson acceleration (option ``acceleration``, default ``"anderson"``)
-----------------------------------------------------------------------
On a dense packing NSGS converges like Gauss--Seidel on a Laplacian: the
slow modes are the long force chains, and the sweeps grow with the square of
the packing's width (a 5391-contact step of the 4000-disk biaxial test
needed 11 870 sweeps to 1e-4). Once the contact states settle the sweep
``r -> G(r)`` is nearly linear, and Anderson mixing of its last ``memory``
steps (a Krylov method on the sweep's fixed point) removes most of them.
After ``PLAIN_SWEEPS`` plain sweeps (the easy steps of a time-stepping run
end there), each sweep is followed by the Anderson point, in one compiled
call too (:func:`._kernels._anderson`): with ``g_k = G(r_k)``,
``f_k = g_k - r_k`` and the differences ``dG``, ``dF`` of the last
``memory + 1`` of them,

    gamma = argmin ||f_k - dF gamma||,    r_{k+1} = P_K(g_k - dG gamma),

``P_K`` the projection on the friction cones (the static relaxation's
``_project``; ``r >= 0`` without friction) and ``u = W r + q`` recomputed;
``gamma`` from the normal equations of the Gram matrix ``dF dF^T`` (kept
current, shifted by 1e-12 of its trace). The memory is
dropped whenever a sweep's step ``||f_k||`` is larger than the one before it
(a contact changed state, and the linear model with it): without that
safeguard a 1351-contact 2D step stagnated above 1e-4 for 50 000 sweeps,
with it 390 sweeps (plain NSGS: 3280). The error is measured, and the
answer returned, on a sweep's output ``g_k``, never on an extrapolated
point, so the impulses satisfy the cones exactly. docs/contact.md has the
measurements that made it the default.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import OptionError
from ..static.result import RawSolution, Status
from ._kernels import kernels
from .problem import ContactProblem

__all__ = ["OPTIONS", "ORDERS", "ACCELERATIONS", "MAX_ITER", "PLAIN_SWEEPS", "MEMORY", "diagonal_blocks", "unsupported",
           "solve"]

ORDERS = ("natural", "reversed", "random")
MAX_ITER = 10_000
"""Default sweep cap."""

ACCELERATIONS = ("anderson", "none")
PLAIN_SWEEPS = 25
"""Plain sweeps before Anderson acceleration starts (module docstring)."""
MEMORY = 5
"""Default Anderson memory (module docstring)."""

OPTIONS = {
    "order": f"contact order of each sweep: one of {', '.join(ORDERS)} (default natural; random reshuffles every sweep)",
    "seed": "seed of the random order (default 0)",
    "omega": "over-relaxation factor in (0, 2) (default 1)",
    "check_every": "sweeps between error evaluations (default 5)",
    "backend": "kernel path: auto, numba or python (default auto)",
    "acceleration": f"one of {', '.join(ACCELERATIONS)}: Anderson mixing of the sweeps after the first "
                    f"{PLAIN_SWEEPS} (default anderson; module docstring)",
    "memory": f"Anderson memory, sweeps mixed (default {MEMORY})",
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


def _settings(options: dict[str, Any]) -> tuple[str, float, int, str, int]:
    """(order, omega, check_every, acceleration, memory) from ``options``, checked."""
    order = str(options.get("order", "natural"))
    if order not in ORDERS:
        raise OptionError(f"solve_contact: nsgs order {order!r} unknown; valid: {', '.join(ORDERS)}")
    omega = float(options.get("omega", 1.0))
    if not 0.0 < omega < 2.0:
        raise OptionError(f"solve_contact: nsgs omega must be in (0, 2), got {omega}")
    check = int(options.get("check_every", 5))
    if check < 1:
        raise OptionError(f"solve_contact: nsgs check_every must be >= 1, got {check}")
    acceleration = str(options.get("acceleration", "anderson"))
    if acceleration not in ACCELERATIONS:
        raise OptionError(f"solve_contact: nsgs acceleration {acceleration!r} unknown; valid: "
                          f"{', '.join(ACCELERATIONS)}")
    memory = int(options.get("memory", MEMORY))
    if memory < 1:
        raise OptionError(f"solve_contact: nsgs memory must be >= 1, got {memory}")
    return order, omega, check, acceleration, memory


def solve(problem: ContactProblem, tol: float, max_iter: int | None, warm_start: NDArray[np.float64] | None,
          options: dict[str, Any]) -> RawSolution:
    """Sweep to ``tol`` (module docstring)."""
    order_name, omega, check, acceleration, memory = _settings(options)
    if order_name == "random":
        acceleration = "none"  # a new map every sweep: nothing for the mixing to model (module docstring)
    k = kernels(str(options.get("backend", "auto")))
    cap = MAX_ITER if max_iter is None else int(max_iter)
    m = problem.m
    W = problem.W
    w_indptr, w_indices, w_data = W.indptr, W.indices, np.asarray(W.data, dtype=float)
    if w_indptr.dtype != np.int32 or w_indices.dtype != np.int32:  # the kernels are compiled for int32, int64
        w_indptr, w_indices = w_indptr.astype(np.int64), w_indices.astype(np.int64)
    r = np.zeros(problem.n) if warm_start is None else np.array(warm_start, dtype=float)
    q = np.ascontiguousarray(problem.q, dtype=float)
    mu = np.ascontiguousarray(problem.mu, dtype=float)
    q_norm = float(np.linalg.norm(q))
    history: dict[str, list[Any]] = {"iteration": [0], "residual": [_exact_error(problem, r, k, q_norm)]}
    restarts = 0
    if order_name == "random":
        sweeps, err, dmax = _random(problem, r, tol, cap, check, omega, int(options.get("seed", 0)), k, q_norm,
                                    history)
    else:
        plain = cap if acceleration == "none" else min(cap, PLAIN_SWEEPS)
        sweeps, err, dmax = k.solve_csr(w_indptr, w_indices, w_data, q, mu, m, r, order_name == "reversed", omega,
                                        float(tol), plain, check)
        sweeps, err, dmax = int(sweeps), float(err), float(dmax)
        if sweeps:
            history["iteration"].append(sweeps)
            history["residual"].append(err)
        if err > tol and sweeps < cap:
            indptr, indices, data, Wd, P = k.setup_csr(w_indptr, w_indices, w_data, m)
            order = np.arange(problem.n_contacts, dtype=np.int64)[::-1 if order_name == "reversed" else 1].copy()
            n_checks = (cap - sweeps) // check + 2
            its, errs = np.zeros(n_checks, dtype=np.int64), np.zeros(n_checks)
            sweeps, err, dmax, restarts, n_hist = k.anderson(indptr, indices, data, Wd, P, q, mu, r, np.empty_like(r),
                                                             order, omega, float(tol), cap, check, q_norm, memory,
                                                             sweeps, its, errs)
            sweeps, err, dmax, restarts = int(sweeps), float(err), float(dmax), int(restarts)
            history["iteration"] += its[:n_hist].tolist()
            history["residual"] += errs[:n_hist].tolist()
    status = Status.SOLVED if err <= tol else Status.MAX_ITER
    msg = (f"NSGS: error {err:.2e} after {sweeps} sweeps" if status is Status.SOLVED
           else f"NSGS: error {err:.2e} > tol {tol:g} after {sweeps} sweeps (max_iter)")
    return RawSolution(r, status, msg, sweeps,
                       {"formulation": "lcp" if m == 1 else "coulomb", "last_step": dmax, "compiled": k.compiled,
                        "acceleration": acceleration, "anderson_restarts": restarts, "history": history})


def _exact_error(problem: ContactProblem, r: NDArray[np.float64], k: Any, q_norm: float) -> float:
    """The error of ``r`` with ``u = W r + q`` recomputed (free of the increments' round-off)."""
    return float(k.error(r, np.asarray(problem.W @ r + problem.q), problem.mu, problem.m, q_norm))


def _random(problem: ContactProblem, r: NDArray[np.float64], tol: float, cap: int, check: int, omega: float,
            seed: int, k: Any, q_norm: float, history: dict[str, list[Any]]) -> tuple[int, float, float]:
    """Plain sweeps in an order reshuffled every sweep, in place on ``r``; the error evaluated (and appended to
    ``history``) every ``check`` sweeps on ``u = W r + q`` recomputed."""
    m, nc = problem.m, problem.n_contacts
    indptr, indices, data = k.csr_to_csc(problem.W.indptr.astype(np.int64), problem.W.indices.astype(np.int64),
                                         np.asarray(problem.W.data, dtype=float), problem.n)
    Wd = k.diagonal_blocks(indptr, indices, data, m)
    rng = np.random.default_rng(seed)
    err = history["residual"][-1]
    sweeps, dmax = 0, 0.0
    while err > tol and sweeps < cap:
        u = np.asarray(problem.W @ r + problem.q)
        n = min(check - sweeps % check, cap - sweeps)  # sweeps up to the next error evaluation
        for _ in range(n):
            order = rng.permutation(nc).astype(np.int64)
            dmax = float(k.sweep(indptr, indices, data, Wd, problem.mu, r, u, order, omega))
        sweeps += n
        err = _exact_error(problem, r, k, q_norm)
        history["iteration"].append(sweeps)
        history["residual"].append(err)
    return sweeps, err, dmax
