"""Lemke's complementary pivoting for small frictionless LCPs, an exact reference.

Problem: find ``r >= 0`` with ``u = W r + q >= 0`` and ``r . u = 0``. Lemke's
scheme works on ``I u - W r - e z0 = q`` (covering vector ``e = 1``): ``z0``
enters, the row of the most negative ``q_i`` leaves, and from then on the
complement of the leaving variable enters, until ``z0`` leaves (a solution)
or the entering column has no positive entry (ray termination). For PSD W
(copositive-plus) a ray proves that the LCP has no solution, which is
reported as status ``infeasible``.

Anti-cycling: the ratio test is lexicographic on the rows of
``[B^{-1} q, B^{-1}]`` divided by the entering column, which makes every
basis lexico-feasible and excludes cycling on degenerate problems (singular
W, ties in ``q``), with ties decided at a relative tolerance
:data:`TIE_TOL`. The tableau is dense: ``n <=`` :data:`MAX_N` unknowns.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..static.result import RawSolution, Status
from .problem import ContactProblem

__all__ = ["OPTIONS", "MAX_N", "TIE_TOL", "unsupported", "solve", "lemke"]

MAX_N = 500
"""Largest LCP (unknowns) the dense tableau takes."""
TIE_TOL = 1e-12
"""Relative tolerance at which two ratios count as tied (and on pivot entries)."""

OPTIONS: dict[str, str] = {}


def unsupported(problem: ContactProblem) -> str | None:
    if problem.m != 1:
        return f"lemke solves frictionless LCPs (m = 1), not Coulomb friction (m = {problem.m})"
    if problem.n > MAX_N:
        return f"lemke uses a dense tableau, limited to n <= {MAX_N} unknowns (this problem has {problem.n})"
    return None


def _leaving(T: NDArray[np.float64], col: NDArray[np.float64], n: int) -> int:
    """Lexicographic ratio test on rows with a positive entry of ``col``; -1 when none (a ray)."""
    scale = max(float(np.abs(col).max(initial=0.0)), 1.0)
    cand = np.flatnonzero(col > TIE_TOL * scale)
    if cand.size == 0:
        return -1
    # lexicographic keys: first B^{-1} q, then the columns of B^{-1} (the u-columns of the tableau)
    keys = [T[:, -1]] + [T[:, j] for j in range(n)]
    for key in keys:
        ratio = key[cand] / col[cand]
        best = ratio.min()
        tie = TIE_TOL * max(abs(best), 1.0)
        cand = cand[ratio <= best + tie]
        if cand.size == 1:
            break
    return int(cand[0])


def lemke(W: NDArray[np.float64], q: NDArray[np.float64], max_pivots: int) -> tuple[NDArray[np.float64], str, int]:
    """Lemke's algorithm on ``0 <= r perp W r + q >= 0`` (module docstring).

    Returns
    -------
    r : (n,) ndarray
    outcome : {"solved", "ray", "max_iter"}
    pivots : int
    """
    n = q.size
    if np.all(q >= 0):
        return np.zeros(n), "solved", 0
    # columns: u (0..n-1), r (n..2n-1), z0 (2n), rhs (2n+1)
    T = np.hstack([np.eye(n), -W, -np.ones((n, 1)), q[:, None]])
    basis = np.arange(n)
    # first pivot: z0 enters, the lexicographically smallest row of [q, I] leaves (largest index among ties)
    qmin = q.min()
    ties = np.flatnonzero(q <= qmin + TIE_TOL * max(abs(qmin), 1.0))
    row = int(ties.max())
    entering = 2 * n
    pivots = 0
    while pivots < max_pivots:
        T[row] /= T[row, entering]
        others = np.arange(n) != row
        T[others] -= np.outer(T[others, entering], T[row])
        leaving = int(basis[row])
        basis[row] = entering
        pivots += 1
        if leaving == 2 * n:
            break
        entering = leaving + n if leaving < n else leaving - n
        row = _leaving(T, T[:, entering], n)
        if row < 0:
            return _basic_r(T, basis, n), "ray", pivots
    else:
        return _basic_r(T, basis, n), "max_iter", pivots
    return _basic_r(T, basis, n), "solved", pivots


def _basic_r(T: NDArray[np.float64], basis: NDArray[np.int64], n: int) -> NDArray[np.float64]:
    r = np.zeros(n)
    sel = (basis >= n) & (basis < 2 * n)
    r[basis[sel] - n] = np.maximum(T[sel, -1], 0.0)
    return r


def solve(problem: ContactProblem, tol: float, max_iter: int | None, warm_start: NDArray[np.float64] | None,
          options: dict[str, Any]) -> RawSolution:
    """Lemke on the dense W (``warm_start`` is not used: pivoting starts from its own basis)."""
    cap = 50 * problem.n + 100 if max_iter is None else int(max_iter)
    r, outcome, pivots = lemke(problem.W.toarray(), problem.q, cap)
    info = {"formulation": "lcp", "outcome": outcome}
    if outcome == "ray":
        return RawSolution(r, Status.INFEASIBLE, f"Lemke: ray termination after {pivots} pivots: "
                           "W is PSD (copositive-plus), so the LCP has no solution", pivots, info)
    if outcome == "max_iter":
        return RawSolution(r, Status.MAX_ITER, f"Lemke: no solution after {pivots} pivots (max_iter)", pivots, info)
    return RawSolution(r, Status.SOLVED, f"Lemke: complementary basis after {pivots} pivots", pivots, info)
