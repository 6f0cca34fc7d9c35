"""Semismooth Newton on the Alart--Curnier function of all contacts, inside a proximal-point loop.

Formulation
-----------
For the problem ``u = W r + q`` and one contact ``a`` (``m`` entries, normal
first), with per-contact scalings ``rho_n, rho_t > 0``, the Alart--Curnier
function is

.. math::

    F_{a,n} = r_n - \\max(0, d_n), \\qquad d_n = r_n - \\rho_n u_n,

    F_{a,t} = r_t - P_{D(\\mu \\max(0, d_n))}(r_t - \\rho_t u_t),

``D(b)`` the disk (2D: interval) of radius ``b`` and ``P`` the projection on
it. ``F(r) = 0`` exactly when ``r`` satisfies Coulomb's law (frictionless,
``m = 1``: the LCP), so the solver looks for a zero of ``F`` and judges it by
contactopt's own Siconos-scaled error (:meth:`ContactProblem.error`), never by
``F``. ``F`` is piecewise smooth; on the active piece of each contact
(normal open ``d_n <= 0`` or closed; tangent free ``b = 0``, sticking
``|z| <= b`` or sliding, ``z = r_t - rho_t u_t``) it is ``F_a = A_a r_a + B_a
u_a`` to first order, and a generalised Jacobian is ``J = A + B W`` with
block-diagonal ``A, B``: closed normal ``B_nn = rho_n``, open ``A_nn = 1``;
free tangent ``A_tt = I``, sticking ``B_tt = rho_t I``, sliding (``e = z /
|z|``, ``G = (b / |z|)(I - e e^T)``) ``A_tn = -mu e``, ``A_tt = I - G``,
``B_tn = mu rho_n e``, ``B_tt = rho_t G``. The Newton step solves ``J d = -F``
by sparse LU (:func:`scipy.sparse.linalg.splu`) and is damped by a
backtracking (Armijo) line search on the merit ``1/2 ||F||^2``.

W is singular on hyperstatic networks (and then so may be ``J``), so each
Newton solve is done on a proximal problem: outer iterate ``r_k``, the
problem ``u = (W + sigma I) r + (q - sigma r_k)``, whose solution ``r_{k+1}``
is unique and whose fixed point ``r_{k+1} = r_k`` solves the original
problem. Its Jacobian ``A + B (W + sigma I)`` is regular for ``sigma > 0``
in practice. ``sigma`` starts at :data:`SIGMA0` times the largest diagonal
entry of W and adapts: divided by :data:`NU` after an outer step whose inner
Newton converged (a smaller ``sigma`` is a longer proximal step), multiplied
by it after one that did not (the next subproblem is then centred on the
iterate of least error). The inner Newton stops when the proximal
``||F||`` is below :data:`INNER_RTOL` times the scale of ``r``, after
:data:`INNER_STEPS` steps, or when the line search fails; the whole solve stops
as soon as contactopt's error of the original problem is <= ``tol`` (checked
after every Newton step), after ``max_iter`` Newton steps (status ``max_iter``),
or when ``sigma`` exceeds :data:`SIGMA_MAX` times the largest diagonal entry
(status ``inaccurate``, stalled). The iterate of least error is returned.

``rho_n = RHO / (W + sigma I)_nn`` and ``rho_t = RHO / mean((W + sigma I)_tt)``
of each contact's diagonal block, :data:`RHO` = 10 (option ``rho``). The zeros
of ``F`` do not depend on ``rho``, its Newton path does: on the FCLIB file
spheres-in-a-box-98-i10000-256-10 (256 contacts, W of rank 566 for 768
unknowns) the Newton stalled at error 1.8e-6 (1000 steps) with ``rho = 1``
(line searches cutting the step to ~1e-3 as contacts near the stick-slip
boundary switch piece), and reached 3.6e-12 in 31 Newton steps with ``rho =
10`` and ``SIGMA0 = 1e-8``; with ``SIGMA0 = 1e-4`` it needed 229 steps (short
proximal steps), with :data:`INNER_STEPS` = 25 instead of 10, 52. Every file of
the FCLIB set reaches 1e-8 with these defaults (docs/contact.md).

References
----------
P. Alart, A. Curnier, A mixed formulation for frictional contact problems prone
to Newton like solution methods, Comput. Methods Appl. Mech. Eng. 92, 353
(1991), doi:10.1016/0045-7825(91)90022-X.
V. Acary, M. Brémond, O. Huber, On solving contact problems with Coulomb
friction: formulations and numerical comparisons, in Advanced Topics in
Nonsmooth Dynamics (Springer, 2018), doi:10.1007/978-3-319-75972-2_10.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from ..errors import OptionError
from ..static.result import RawSolution, Status
from ._kernels import Kernels, kernels
from .problem import ContactProblem

__all__ = ["OPTIONS", "MAX_ITER", "unsupported", "solve", "alart_curnier"]

MAX_ITER = 1000
"""Default cap on the Newton steps (linear solves), over all proximal iterations."""
SIGMA0 = 1e-8
"""Initial proximal weight, times the largest diagonal entry of W."""
SIGMA_MIN = 1e-14
SIGMA_MAX = 1e4
"""Bounds of the proximal weight, times the largest diagonal entry of W."""
NU = 10.0
"""Factor by which the proximal weight changes."""
INNER_STEPS = 10
"""Most Newton steps of one proximal subproblem."""
INNER_RTOL = 1e-12
"""The inner Newton stops when the proximal ||F|| is below this times max(||r||, ||rho q||)."""
LINE_SEARCH_STEPS = 20
"""Most step halvings of the line search before the subproblem is given up."""
RHO = 10.0
"""Alart--Curnier scalings: ``rho_n = RHO / (W + sigma I)_nn``, ``rho_t = RHO / mean((W + sigma I)_tt)``."""

OPTIONS = {
    "sigma": f"initial proximal weight, times max diag W (default {SIGMA0:g}; 0 starts without one)",
    "inner_steps": f"most Newton steps per proximal subproblem (default {INNER_STEPS})",
    "rho": f"Alart--Curnier scaling factor, rho_n = rho / W_nn (default {RHO:g})",
    "backend": "kernel path of the Alart--Curnier function and the error: auto, numba or python (default auto)",
}


def unsupported(problem: ContactProblem) -> str | None:
    return None


def alart_curnier(R: NDArray[np.float64], U: NDArray[np.float64], mu: NDArray[np.float64],
                  rho_n: NDArray[np.float64], rho_t: NDArray[np.float64], jacobian: bool = True
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None, NDArray[np.float64] | None]:
    """Alart--Curnier function of every contact and its blocks ``A``, ``B`` (module docstring).

    Parameters
    ----------
    R, U : (n_contacts, m) arrays
        Impulses and velocities ``u = W r + q`` (normal first).
    mu, rho_n, rho_t : (n_contacts,) arrays
        Friction coefficients and the normal and tangential scalings.
    jacobian : bool
        Whether to build ``A`` and ``B``.

    Returns
    -------
    F : (n_contacts, m) ndarray
    A, B : (n_contacts, m, m) ndarrays or None
        ``dF_a = A_a dr_a + B_a du_a`` on the active piece.

    Examples
    --------
    A sticking contact (``r`` inside the cone, ``u = 0``) is a zero:

    >>> F, A, B = alart_curnier(np.array([[1.0, 0.2, 0.0]]), np.zeros((1, 3)), np.array([0.5]), np.ones(1),
    ...                         np.ones(1))
    >>> F.tolist()
    [[0.0, 0.0, 0.0]]
    """
    nc, m = R.shape
    dn = R[:, 0] - rho_n * U[:, 0]
    closed = dn > 0.0
    F = np.empty_like(R)
    F[:, 0] = np.where(closed, rho_n * U[:, 0], R[:, 0])
    A = B = None
    if jacobian:
        A = np.zeros((nc, m, m))
        B = np.zeros((nc, m, m))
        A[:, 0, 0] = np.where(closed, 0.0, 1.0)
        B[:, 0, 0] = np.where(closed, rho_n, 0.0)
    if m == 1:
        return F, A, B
    b = mu * np.maximum(dn, 0.0)
    Z = R[:, 1:] - rho_t[:, None] * U[:, 1:]
    nz = np.linalg.norm(Z, axis=1)
    free = b <= 0.0
    stick = ~free & (nz <= b)
    slide = ~free & ~stick
    E = np.zeros_like(Z)
    E[slide] = Z[slide] / nz[slide, None]
    F[:, 1:] = np.where(free[:, None], R[:, 1:],
                        np.where(stick[:, None], rho_t[:, None] * U[:, 1:], R[:, 1:] - b[:, None] * E))
    if jacobian:
        assert A is not None and B is not None
        eye = np.eye(m - 1)
        g = np.where(slide, b / np.where(slide, nz, 1.0), 0.0)
        G = g[:, None, None] * (eye[None] - E[:, :, None] * E[:, None, :])
        A[:, 1:, 1:] = np.where(free[:, None, None], eye[None], np.where(slide[:, None, None], eye[None] - G, 0.0))
        B[:, 1:, 1:] = np.where(stick[:, None, None], rho_t[:, None, None] * eye[None],
                                np.where(slide[:, None, None], rho_t[:, None, None] * G, 0.0))
        A[:, 1:, 0] = -mu[:, None] * E  # E is zero off the sliding contacts
        B[:, 1:, 0] = (mu * rho_n)[:, None] * E
    return F, A, B


class _Prox:
    """The proximal problem ``u = (W + sigma I) r + (q - sigma r_k)`` in block-sparse form."""

    def __init__(self, problem: ContactProblem, sigma: float, r_k: NDArray[np.float64], rho: float,
                 kernels: Kernels) -> None:
        m, nc = problem.m, problem.n_contacts
        self.kernels = kernels  # the compiled (or plain) twin of alart_curnier, into these buffers:
        self._F, self._A, self._B = np.empty((nc, m)), np.empty((nc, m, m)), np.empty((nc, m, m))
        self.m, self.sigma = m, sigma
        Ws = (problem.W + sigma * sp.identity(problem.n, format="csr")).tocsr()
        self.W = Ws
        self.q = problem.q - sigma * r_k
        Wb = sp.bsr_matrix(Ws, blocksize=(m, m))
        Wb.sort_indices()
        self.indptr, self.indices, self.blocks = Wb.indptr, Wb.indices, Wb.data
        self.block_row = np.repeat(np.arange(nc), np.diff(self.indptr))
        diag = np.flatnonzero(self.indices == self.block_row)
        if diag.size != nc:  # a contact whose diagonal block is empty (W_aa = 0, sigma = 0)
            raise np.linalg.LinAlgError("a diagonal block of W + sigma I is empty")
        self.diag = diag
        Wd = self.blocks[diag]
        self.rho_n = rho / np.maximum(Wd[:, 0, 0], 1e-300)
        if m > 1:
            tt = np.mean(np.diagonal(Wd, axis1=1, axis2=2)[:, 1:], axis=1)
            self.rho_t = np.where(tt > 0.0, rho / np.maximum(tt, 1e-300), self.rho_n)
        else:
            self.rho_t = self.rho_n
        self.shape = Ws.shape

    def residual(self, r: NDArray[np.float64], mu: NDArray[np.float64], jacobian: bool
                 ) -> tuple[NDArray[np.float64], sp.csc_matrix | None]:
        """Alart--Curnier ``F`` of the proximal problem at ``r`` (flat) and, if asked, ``J = A + B (W + sigma I)``."""
        m = self.m
        R = r.reshape(-1, m)
        U = (self.W @ r + self.q).reshape(-1, m)
        F, A, B = self._F, self._A, self._B
        self.kernels.alart_curnier(R, U, mu, self.rho_n, self.rho_t, F, A, B, jacobian)
        if not jacobian:
            return F.ravel().copy(), None
        data = B[self.block_row] @ self.blocks
        data[self.diag] += A
        J = sp.bsr_matrix((data, self.indices, self.indptr), shape=self.shape).tocsc()
        return F.ravel().copy(), J


def solve(problem: ContactProblem, tol: float, max_iter: int | None, warm_start: NDArray[np.float64] | None,
          options: dict[str, Any]) -> RawSolution:
    """Proximal semismooth Newton to ``tol`` (module docstring)."""
    wmax = float(problem.W.diagonal().max(initial=0.0)) or 1.0
    sigma = float(options.get("sigma", SIGMA0)) * wmax
    if not (np.isfinite(sigma) and sigma >= 0.0):
        raise OptionError(f"solve_contact: newton sigma must be a number >= 0, got {options.get('sigma')}")
    rho = float(options.get("rho", RHO))
    if not (np.isfinite(rho) and rho > 0.0):
        raise OptionError(f"solve_contact: newton rho must be a positive number, got {options.get('rho')}")
    inner_steps = int(options.get("inner_steps", INNER_STEPS))
    if inner_steps < 1:
        raise OptionError(f"solve_contact: newton inner_steps must be >= 1, got {inner_steps}")
    k = kernels(str(options.get("backend", "auto")))
    cap = MAX_ITER if max_iter is None else int(max_iter)
    m, mu = problem.m, problem.mu
    q_norm = float(np.linalg.norm(problem.q))

    def error(x: NDArray[np.float64]) -> float:
        return float(k.error(x, np.asarray(problem.W @ x + problem.q), mu, m, q_norm))

    r = np.zeros(problem.n) if warm_start is None else np.array(warm_start, dtype=float)
    err = error(r)
    best, best_err = r.copy(), err
    steps = outer = 0
    stalled = False
    history: list[float] = [err]
    center = r
    while best_err > tol and steps < cap:
        outer += 1
        r_k = center.copy()
        try:
            prox = _Prox(problem, sigma, r_k, rho, k)
        except np.linalg.LinAlgError:
            sigma = max(sigma * NU, SIGMA_MIN * wmax)
            continue
        x = r_k.copy()
        q_scale = float(np.linalg.norm(prox.rho_n.repeat(m) * prox.q))
        F, J = prox.residual(x, mu, True)
        th = 0.5 * float(F @ F)
        converged = False
        for _ in range(inner_steps):
            if steps >= cap:
                break
            scale = max(float(np.linalg.norm(x)), q_scale)
            if np.sqrt(2.0 * th) <= INNER_RTOL * scale:
                converged = True
                break
            assert J is not None
            steps += 1
            try:
                d = spla.splu(J, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.1).solve(-F)
            except RuntimeError:  # exactly singular
                break
            if not np.all(np.isfinite(d)):
                break
            t, accepted = 1.0, False
            for _ls in range(LINE_SEARCH_STEPS):
                Ft, _ = prox.residual(x + t * d, mu, False)
                tht = 0.5 * float(Ft @ Ft)
                if tht <= (1.0 - 1e-4 * t) * th:
                    accepted = True
                    break
                t *= 0.5
            if not accepted:
                break
            x = x + t * d
            e = error(x)
            if e < best_err:
                best, best_err = x.copy(), e
            if e <= tol:
                converged = True
                break
            F, J = prox.residual(x, mu, True)
            th = 0.5 * float(F @ F)
        history.append(best_err)
        if best_err <= tol:
            break
        if converged:  # the proximal step is done: its solution is the next centre
            center = x
            sigma = max(sigma / NU, SIGMA_MIN * wmax)
        else:  # restart from the best iterate with a stronger proximal term
            center = best
            sigma = max(sigma * NU, SIGMA_MIN * wmax)
            if sigma > SIGMA_MAX * wmax:
                stalled = True
                break
    if best_err <= tol:
        status = Status.SOLVED
        msg = f"newton: error {best_err:.2e} after {steps} Newton steps in {outer} proximal iterations"
    elif stalled:
        status = Status.INACCURATE
        msg = (f"newton: stalled at error {best_err:.2e} > tol {tol:g} after {steps} Newton steps in {outer} "
               f"proximal iterations (proximal weight above {SIGMA_MAX:g} max diag W); best iterate returned")
    else:
        status = Status.MAX_ITER
        msg = (f"newton: error {best_err:.2e} > tol {tol:g} after {steps} Newton steps in {outer} proximal "
               f"iterations (max_iter); best iterate returned")
    return RawSolution(best, status, msg, steps,
                       {"formulation": "lcp" if m == 1 else "coulomb", "proximal_iterations": outer,
                        "sigma": sigma, "compiled": k.compiled, "errors": history})
