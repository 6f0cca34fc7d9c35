"""The convex (Anitescu) relaxation and the fixed point that turns it into Coulomb's law.

Relaxation with shift ``s`` (``s_a = (s_a, 0, ...)`` on the normal entries):

.. math::  \\min_{r \\in K} \\tfrac12 r^T W r + (q + s)^T r,

whose optimality conditions are ``r in K``, ``W r + q + s in K*``, ``r .
(W r + q + s) = 0``. With ``s = 0`` it is the associated law: a sliding
contact separates, ``u_n = mu ||u_t||`` (formulation ``"anitescu"``). The
fixed point ``s_a = mu_a ||u_t,a||`` of the previous solution makes ``W r + q
+ s = u~`` (De Saxce's modified velocity) at convergence: the true Coulomb
law (formulation ``"coulomb"``). Convergence is not guaranteed; the loop
stops when contactopt's Siconos-scaled Coulomb error is <= ``tol`` (status
``solved``), when a convex solve fails, when the error stalls (status
``inaccurate``: :data:`STALL`), or after ``max_iter`` solves (status
``max_iter``); the last two return the iterate of least error. An interior
point's natural-map error behaves like the square root of its gap tolerance
on contacts that are both closed and unloaded (no strict complementarity):
on ``library.random_network(n=400, dim=2, seed=1, mu=0.3, load="gravity")``
with a gravity step the Clarabel fixed point levelled off at 1.1e-5 with
``eps = 1e-10`` and at 1.1e-6 with ``1e-12``, where OSQP (polished: the
active set solved exactly) reached 8.6e-9 in 63 solves. Without friction the two coincide (``"lcp"``).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from ..static.result import RawSolution, Status
from .problem import ContactProblem
from .result import relaxation_error

__all__ = ["MAX_SOLVES", "STALL", "STALL_FACTOR", "fixed_point"]

MAX_SOLVES = 100
"""Default cap on the convex solves of the fixed point."""
STALL = 8
STALL_FACTOR = 0.9
"""The fixed point stops as stalled (status ``inaccurate``) when the best error of the last
:data:`STALL` solves is above ``STALL_FACTOR`` times the best before them."""

ConvexSolve = Callable[[NDArray[np.float64]], tuple[NDArray[np.float64], Status, str, int]]
"""``shifted q -> (r, status, backend message, inner iterations)``."""


def fixed_point(problem: ContactProblem, convex: ConvexSolve, tol: float, max_iter: int | None,
                use_fixed_point: bool, name: str) -> RawSolution:
    """Solve the relaxation once, or iterate the shift to Coulomb (module docstring)."""
    m = problem.m
    frictional = m > 1 and bool(np.any(problem.mu > 0))
    formulation = "lcp" if m == 1 else ("coulomb" if use_fixed_point else "anitescu")
    cap = (MAX_SOLVES if max_iter is None else int(max_iter)) if (use_fixed_point and frictional) else 1
    q = problem.q.copy()
    history: list[float] = []
    inner = 0
    r = best = np.zeros(problem.n)
    status, msg = Status.MAX_ITER, ""
    stalled = False
    for k in range(cap):
        r, status, msg, it = convex(q)
        inner += it
        if status not in (Status.SOLVED, Status.INACCURATE) or not np.all(np.isfinite(r)):
            break
        u = problem.velocity(r)
        err = relaxation_error(problem, r, u) if formulation == "anitescu" else problem.error(r, "siconos", u)
        if not history or err < min(history):
            best = r
        history.append(err)
        if err <= tol or cap == 1:
            break
        if len(history) > STALL and min(history[-STALL:]) > STALL_FACTOR * min(history[:-STALL]):
            status, stalled, r = Status.INACCURATE, True, best
            break
        if k == cap - 1:
            status, r = Status.MAX_ITER, best
            break
        U = u.reshape(problem.n_contacts, m)
        q = problem.q.copy()
        q[::m] += problem.mu * np.linalg.norm(U[:, 1:], axis=1)
    solves = max(len(history), 1)
    info = {"formulation": formulation, "inner_iterations": inner, "backend_message": msg,
            "fixed_point_errors": history}
    if stalled:
        msg = (f"{name}: fixed point stalled at error {min(history):.2e} after {solves} solves, the accuracy "
               f"floor of the convex solves (last {msg}); best iterate returned")
    elif status is Status.MAX_ITER and history:
        msg = f"{name}: fixed point on s = mu ||u_t|| not converged after {solves} solves (best error {min(history):.2e}, returned)"
    elif history:
        msg = f"{name}: {solves} convex solve(s), last {msg}, error {history[-1]:.2e}"
    else:
        msg = f"{name}: convex solve failed ({msg})"
    return RawSolution(r, status, msg, solves, info)
