"""scipy's ``nnls`` backend: the frictionless NNLS on the dense H (small problems).

Build
-----
``scipy.optimize.nnls(A, b)`` solves ``min ||A x - b||_2, x >= 0`` by the
Lawson--Hanson active-set method. With ``A = H`` (scaled, dense), ``b = -F``
and ``x = r`` this is exactly the frictionless NNLS ``min 1/2 ||H r + F||^2,
r >= 0`` (DESIGN.md section 3). It is exact to round-off (an active-set method
terminates at the optimum), so it is a reference for the iterative methods on
small problems. Only the frictionless NNLS fits this form: the Coulomb cones
are not a sign constraint, and the constrained formulations are not least
squares.

Size limit
----------
The dense ``H`` has ``n_dof * n_c`` entries and each active-set step
factorises a dense least-squares problem, so the work grows like ``n_c^3``.
Problems with more than :data:`MAX_ENTRIES` entries in H or more than
:data:`MAX_CONTACTS` contacts are refused by :func:`unsupported`, which points
to ``transfer`` (sparse, iterative) and ``clarabel`` (sparse interior point).

Recover
-------
``x`` are the reactions. scipy raises ``RuntimeError`` when the iteration cap
(``max_iter``, default scipy's ``3 n_c``) is reached: status max_iter with the
zero vector as forces (scipy returns no iterate).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from .problem import StaticProblem
from .result import RawSolution, Status

__all__ = ["OPTIONS", "MAX_ENTRIES", "MAX_CONTACTS", "unsupported", "solve"]

OPTIONS: dict[str, str] = {}

MAX_ENTRIES = 4_000_000
"""Largest ``n_dof * n_c`` accepted (32 MB of dense float64)."""

MAX_CONTACTS = 2_000
"""Largest number of contacts accepted (the active-set cost grows like n_c^3)."""


def unsupported(problem: StaticProblem, formulation: str, method: str) -> str | None:
    """Reason scipy's nnls cannot solve this problem, or None."""
    if formulation != "nnls":
        return f"scipy's nnls solves the NNLS least-squares problem only, not {formulation!r}"
    if problem.m != 1:
        return "scipy's nnls handles the frictionless (r_n >= 0) NNLS only, not Coulomb cones"
    entries = problem.n_dof * problem.n_contacts
    if entries > MAX_ENTRIES or problem.n_contacts > MAX_CONTACTS:
        return (f"the problem is too large for a dense active-set NNLS ({problem.n_contacts} contacts, "
                f"{problem.n_dof} DOFs; limits {MAX_CONTACTS} contacts and {MAX_ENTRIES} entries of H): "
                "use method 'transfer' or 'clarabel'")
    return None


def solve(
    problem: StaticProblem,
    formulation: str,
    method: str,
    tol: float,
    max_iter: int | None,
    callback: Callable[[dict[str, Any]], None] | None,
    options: dict[str, Any],
) -> RawSolution:
    """Solve the frictionless NNLS with ``scipy.optimize.nnls`` (module docstring)."""
    from scipy.optimize import nnls

    A = problem.H.toarray()
    n = problem.n_contacts
    if A.shape[0] == 0:
        return RawSolution(np.zeros(n), Status.SOLVED, "scipy nnls: no equilibrium rows", 0, {})
    try:
        x, rnorm = nnls(A, -problem.F, maxiter=max_iter)
    except RuntimeError as exc:
        return RawSolution(np.zeros(n), Status.MAX_ITER, f"scipy nnls: {exc}", int(max_iter or 0), {})
    r = np.asarray(x, dtype=float)
    info: dict[str, Any] = {"objective": 0.5 * float(rnorm) ** 2}
    if callback is not None:
        try:
            callback({"iteration": 1, "residual": problem.equilibrium_residual(r), "r": r})
        except StopIteration:
            return RawSolution(r, Status.STOPPED, "stopped by callback", 1, info)
    return RawSolution(r, Status.SOLVED, "scipy nnls: optimal", 1, info)
