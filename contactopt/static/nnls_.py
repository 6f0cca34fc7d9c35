"""scipy's ``nnls`` backend: the frictionless NNLS on the dense H (small problems).

Build
-----
``scipy.optimize.nnls(A, b)`` solves ``min ||A x - b||_2, x >= 0`` by the
Lawson--Hanson active-set method. With ``A = H`` (scaled, dense), ``b = -F``
and ``x = r`` this is exactly the frictionless NNLS ``min 1/2 ||H r + F||^2,
r >= 0`` (docs/design.md section 3). It is exact to round-off (an active-set method
terminates at the optimum), so it is a reference for the iterative methods on
small problems. Only the frictionless NNLS fits this form: the Coulomb cones
are not a sign constraint, and the constrained formulations are not least
squares.

Which admissible forces: the active-set method's limit from ``r = 0``, a
sparse minimiser (a face of the admissible set it reaches first), not a named
selection.

Size limit
----------
The dense ``H`` has ``n_dof * n_c`` entries and each active-set step
factorises a dense least-squares problem, so the work grows like ``n_c^3``.
Problems with more than :data:`MAX_ENTRIES` entries in H or more than
:data:`MAX_CONTACTS` contacts are refused by :func:`unsupported`, which points
to ``transfer`` (sparse, iterative) and ``clarabel`` (sparse interior point).

Check and fallback
------------------
scipy's re-implemented ``nnls`` (1.12 and later) can return a point that is
not the NNLS minimiser, with a wrong ``rnorm`` and no warning (scipy issues
#21140, #25389). It did here on ``library.hole_in_load_path()``, an
infeasible, rank-deficient problem: residual 1.3799 against the optimum
1.3765, KKT gradient component -0.068. So the backend checks the optimality
conditions of the answer itself, ``g = H^T (H r + F) >= -KKT_TOL * s`` on every
component and ``|r . g| <= KKT_TOL * s * ||r||_1`` (``s = max(1,
||H^T F||_inf)``), and when they fail re-solves with
``scipy.optimize.lsq_linear(method="bvls")`` (bounded-variable least squares,
also an exact active-set method, about 50 times slower); ``info["fallback"]``
records it. The objective is recomputed from ``r``, never taken from
``rnorm``.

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
from numpy.typing import NDArray

from .problem import StaticProblem
from .result import RawSolution, Status

__all__ = ["OPTIONS", "MAX_ENTRIES", "MAX_CONTACTS", "KKT_TOL", "unsupported", "solve", "kkt_ok"]

OPTIONS: dict[str, str] = {}

MAX_ENTRIES = 4_000_000
"""Largest ``n_dof * n_c`` accepted (32 MB of dense float64)."""

MAX_CONTACTS = 2_000
"""Largest number of contacts accepted (the active-set cost grows like n_c^3)."""

KKT_TOL = 1e-9
"""Relative tolerance of the optimality check (module docstring)."""


def kkt_ok(A: NDArray[np.float64], b: NDArray[np.float64], x: NDArray[np.float64]) -> bool:
    """Whether ``x`` satisfies the NNLS optimality conditions of ``min ||A x - b||, x >= 0``."""
    g = A.T @ (A @ x - b)
    s = max(1.0, float(np.abs(A.T @ b).max(initial=0.0)))
    return bool(np.all(x >= 0) and g.min(initial=0.0) >= -KKT_TOL * s
                and abs(float(x @ g)) <= KKT_TOL * s * max(1.0, float(np.abs(x).sum())))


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
    from scipy.optimize import lsq_linear, nnls

    A = problem.H.toarray()
    n = problem.n_contacts
    if A.shape[0] == 0:
        return RawSolution(np.zeros(n), Status.SOLVED, "scipy nnls: no equilibrium rows", 0, {})
    try:
        x, _ = nnls(A, -problem.F, maxiter=max_iter)
    except RuntimeError as exc:
        return RawSolution(np.zeros(n), Status.MAX_ITER, f"scipy nnls: {exc}", int(max_iter or 0), {})
    r = np.asarray(x, dtype=float)
    info: dict[str, Any] = {"fallback": False}
    if not kkt_ok(A, -problem.F, r):
        res = lsq_linear(A, -problem.F, bounds=(0.0, np.inf), method="bvls", tol=1e-12)
        r = np.maximum(np.asarray(res.x, dtype=float), 0.0)
        info["fallback"] = True
    info["objective"] = 0.5 * float(np.sum(problem.residual(r) ** 2))
    name = "lsq_linear(bvls) after nnls failed its optimality check" if info["fallback"] else "nnls"
    return RawSolution(r, Status.SOLVED, f"scipy {name}: optimal", 1, info)
