"""Kernels of the non-smooth Gauss--Seidel sweep (NSGS), compiled by numba when it is installed.

As in :mod:`contactopt.static._kernels`, every kernel is written once as plain
Python over numpy arrays and compiled with ``numba.njit`` (disk-cached);
:func:`kernels` returns the compiled or the plain set, and the tests run both
and compare. The cone projection is the static side's single implementation
(:func:`contactopt.static._kernels._project`), and so is the small dense solve
(`_solve_small`), both compiled into this namespace.

One-contact Coulomb problem
---------------------------
With the other contacts fixed, contact ``a`` sees ``u = W r + q`` with its
diagonal block ``W = W_aa`` (m x m, SPD in practice) and ``q = q_a + sum_{b !=
a} W_ab r_b``. Its exact Coulomb solution (not the associated cone QP of the
static transfer relaxation) is one of

* separation: ``r = 0``, valid when ``q_n >= 0``;
* sticking: ``r = -W^{-1} q`` inside the cone (``u = 0``);
* sliding: ``r = rho (1, mu e)``, ``||e|| = 1``, with ``u_n = 0`` and ``u_t =
  -lambda e``, ``lambda >= 0``.

``m = 1``: ``r = max(0, -q / W)``. ``m = 2``: closed form, ``e = +-1`` and
``rho = -q_n / (W_nn + mu e W_nt)``; the sign is the one for which ``e u_t <=
0``. ``m = 3``: ``e = (cos t, sin t)``; ``u_n = 0`` gives ``rho(t) = -q_n /
(W d)_n`` with ``d = (1, mu e)``, and the sliding condition is the root of
``g(t) = u_t(t) x e(t)`` (cross product) with ``u_t . e < 0``. A contact
that was sliding is first tried in the bracket of half-width
:data:`WARM_ANGLE` about its previous angle; otherwise, or if that fails,
``g`` is sampled at :data:`N_ANGLES` angles. Every sign change is refined by
Illinois false position to the last bit of ``t``, and the root of smallest
local error is kept. Should no
candidate reach :data:`LOCAL_TOL` (a root pair closer than the sampling), the
scan is repeated at :data:`N_ANGLES_FINE` angles; the answer is always the
candidate (separation, projected sticking guess, previous reaction, sliding
roots) of least local natural-map error, so it is never worse than the
reaction the sweep started from. The local error is the natural map
``||r - P_K(r - u~)||`` over ``max(||q||, ||r||, ||u||)`` (the Siconos
scaling of the one contact).

Sweep
-----
``u = W r + q`` is kept up to date in place: a change ``dr`` of contact ``a``
adds ``W[:, a] dr`` (CSC columns of W). Over-relaxation ``omega`` replaces
the local answer ``x`` by ``P_K((1 - omega) r_a + omega x)``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..errors import OptionError
from ..static._kernels import _project, _solve_small, compile_namespace, use_compiled

__all__ = ["Kernels", "kernels", "local_solve", "LOCAL_TOL", "N_ANGLES", "N_ANGLES_FINE", "WARM_ANGLE"]


LOCAL_TOL = 1e-14
"""Local error at which a 3D candidate is accepted without further search."""
N_ANGLES = 48
"""Sampled sliding angles of the 3D local solver."""
N_ANGLES_FINE = 1024
"""Sampled sliding angles of its second, finer scan."""
WARM_ANGLE = 0.05
"""Half-width (radians) of the first bracket, about the angle of a contact that was sliding."""


class Kernels(NamedTuple):
    """The kernel set of one path (compiled or plain)."""

    sweep: Callable[..., float]
    local_solve: Callable[..., np.ndarray]
    compiled: bool


def _matvec(W: np.ndarray, x: np.ndarray, q: np.ndarray) -> np.ndarray:
    """``W x + q`` for one small block."""
    m = x.shape[0]
    out = q.copy()
    for i in range(m):
        for j in range(m):
            out[i] += W[i, j] * x[j]
    return out


def _local_error(W: np.ndarray, q: np.ndarray, mu: float, r: np.ndarray) -> float:
    """Siconos-scaled natural-map error of ``r`` for one contact (module docstring)."""
    m = r.shape[0]
    u = _matvec(W, r, q)
    ut = u.copy()
    if m > 1:
        nt = 0.0
        for k in range(1, m):
            nt += u[k] * u[k]
        ut[0] += mu * np.sqrt(nt)
    f = r - _project(r - ut, mu)
    den = max(np.sqrt(np.sum(q * q)), np.sqrt(np.sum(r * r)), np.sqrt(np.sum(u * u)))
    nf = np.sqrt(np.sum(f * f))
    return nf / den if den > 0.0 else nf


def _slide3(W: np.ndarray, q: np.ndarray, mu: float, t: float) -> tuple[np.ndarray, float, float, bool]:
    """Sliding candidate at angle ``t``: ``r``, ``g = u_t x e``, ``h = u_t . e``, and whether ``rho > 0``."""
    c, s = np.cos(t), np.sin(t)
    wd0 = W[0, 0] + mu * (W[0, 1] * c + W[0, 2] * s)
    r = np.zeros(3)
    if wd0 <= 0.0:
        return r, 0.0, 0.0, False
    rho = -q[0] / wd0
    r[0] = rho
    r[1] = rho * mu * c
    r[2] = rho * mu * s
    u1 = W[1, 0] * r[0] + W[1, 1] * r[1] + W[1, 2] * r[2] + q[1]
    u2 = W[2, 0] * r[0] + W[2, 1] * r[1] + W[2, 2] * r[2] + q[2]
    return r, u1 * s - u2 * c, u1 * c + u2 * s, rho > 0.0


def _refine3(W: np.ndarray, q: np.ndarray, mu: float, lo: float, hi: float, glo: float, ghi: float) -> float:
    """Root of the sliding function in ``[lo, hi]`` (``glo``, ``ghi`` of opposite signs): Illinois false
    position, to the last bit of the angle."""
    side = 0
    t = lo
    for _ in range(200):
        t = (lo * ghi - hi * glo) / (ghi - glo)
        if not lo < t < hi:
            t = 0.5 * (lo + hi)
            if not lo < t < hi:
                break
        _, gt, _, ok = _slide3(W, q, mu, t)
        if not ok or gt == 0.0:
            break
        if (gt < 0.0) == (glo < 0.0):
            lo, glo = t, gt
            if side == -1:
                ghi *= 0.5
            side = -1
        else:
            hi, ghi = t, gt
            if side == 1:
                glo *= 0.5
            side = 1
    return t


def _bracket3(W: np.ndarray, q: np.ndarray, mu: float, t0: float, t1: float, best: np.ndarray,
              best_err: float) -> float:
    """Refine a sign change of the sliding function on ``[t0, t1]``, if any; keep the best candidate in ``best``."""
    _, g0, h0, ok0 = _slide3(W, q, mu, t0)
    _, g1, h1, ok1 = _slide3(W, q, mu, t1)
    if not (ok0 and ok1 and (h0 < 0.0 or h1 < 0.0) and g0 * g1 <= 0.0):
        return best_err
    t = t0 if g0 == 0.0 else (t1 if g1 == 0.0 else _refine3(W, q, mu, t0, t1, g0, g1))
    r, _, h, ok = _slide3(W, q, mu, t)
    if ok and h <= 0.0:
        e = _local_error(W, q, mu, r)
        if e < best_err:
            best[:] = r
            return e
    return best_err


def _scan3(W: np.ndarray, q: np.ndarray, mu: float, n_angles: int, best: np.ndarray, best_err: float) -> float:
    """Refine every sign change of the sliding function over ``n_angles`` samples; keep the best in ``best``."""
    step = 2.0 * np.pi / n_angles
    for k in range(n_angles):
        best_err = _bracket3(W, q, mu, k * step, (k + 1) * step, best, best_err)
    return best_err


def _local_solve(W: np.ndarray, q: np.ndarray, mu: float, r0: np.ndarray) -> np.ndarray:
    """Exact Coulomb solution of one contact ``u = W r + q`` (module docstring); ``r0`` the previous reaction."""
    m = q.shape[0]
    if m == 1:
        out = np.zeros(1)
        if q[0] < 0.0 and W[0, 0] > 0.0:
            out[0] = -q[0] / W[0, 0]
        return out
    if q[0] >= 0.0:
        return np.zeros(m)
    x, ok = _solve_small(W, -q)  # sticking: u = 0
    if ok:
        nt = 0.0
        for k in range(1, m):
            nt += x[k] * x[k]
        if x[0] >= 0.0 and np.sqrt(nt) <= mu * x[0]:
            return x
    if m == 2:
        best = r0.copy()
        best_err = _local_error(W, q, mu, best)
        for e in (1.0, -1.0):
            den = W[0, 0] + mu * e * W[0, 1]
            if den > 0.0:
                cand = np.zeros(2)
                cand[0] = -q[0] / den
                cand[1] = mu * e * cand[0]
                ut = W[1, 0] * cand[0] + W[1, 1] * cand[1] + q[1]
                if e * ut <= 0.0:
                    return cand
                err = _local_error(W, q, mu, cand)
                if err < best_err:
                    best_err, best = err, cand
        if ok:
            cand = _project(x, mu)
            if _local_error(W, q, mu, cand) < best_err:
                best = cand
        return best
    best = r0.copy()
    best_err = _local_error(W, q, mu, best)
    if ok:
        cand = _project(x, mu)
        err = _local_error(W, q, mu, cand)
        if err < best_err:
            best_err, best = err, cand
    if mu == 0.0:
        cand = np.zeros(3)
        if W[0, 0] > 0.0:
            cand[0] = -q[0] / W[0, 0]
        err = _local_error(W, q, mu, cand)
        if err < best_err:
            best_err, best = err, cand
        return best
    nt0 = np.sqrt(r0[1] * r0[1] + r0[2] * r0[2])
    if r0[0] > 0.0 and nt0 >= (1.0 - 1e-6) * mu * r0[0]:  # previously sliding: search near its angle first
        t0 = np.arctan2(r0[2], r0[1])
        best_err = _bracket3(W, q, mu, t0 - WARM_ANGLE, t0 + WARM_ANGLE, best, best_err)
    if best_err > LOCAL_TOL:
        best_err = _scan3(W, q, mu, N_ANGLES, best, best_err)
    if best_err > LOCAL_TOL:
        best_err = _scan3(W, q, mu, N_ANGLES_FINE, best, best_err)
    return best


def _sweep(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, Wd: np.ndarray, mu: np.ndarray,
           r: np.ndarray, u: np.ndarray, order: np.ndarray, omega: float) -> float:
    """One Gauss--Seidel sweep over ``order``, in place on ``r`` and ``u``; returns max |dr| (module docstring)."""
    m = Wd.shape[1]
    dmax = 0.0
    for a in order:
        base = a * m
        ra = r[base:base + m].copy()
        qa = u[base:base + m] - _matvec(Wd[a], ra, np.zeros(m))
        x = _local_solve(Wd[a], qa, mu[a], ra)
        if omega != 1.0:
            x = _project((1.0 - omega) * ra + omega * x, mu[a])
        for k in range(m):
            dk = x[k] - ra[k]
            if dk != 0.0:
                col = base + k
                for p in range(indptr[col], indptr[col + 1]):
                    u[indices[p]] += data[p] * dk
                r[col] = x[k]
                dmax = max(dmax, abs(dk))
    return dmax


_KERNEL_NAMES = ("_project", "_matvec", "_local_error", "_solve_small", "_slide3", "_refine3", "_bracket3", "_scan3", "_local_solve", "_sweep")
_PLAIN = Kernels(_sweep, _local_solve, False)
_COMPILED: list[Kernels] = []


def _compile() -> Kernels:
    ns = compile_namespace(globals(), _KERNEL_NAMES)
    return Kernels(ns["_sweep"], ns["_local_solve"], True)


def kernels(backend: str = "auto") -> Kernels:
    """The NSGS kernels: ``"numba"`` (compiled), ``"python"`` (plain) or ``"auto"`` (compiled when available;
    :func:`contactopt.static._kernels.use_compiled`)."""
    if not use_compiled(backend):
        return _PLAIN
    if not _COMPILED:
        k = _compile()
        _warm_up(k)
        _COMPILED.append(k)
    return _COMPILED[0]


def _warm_up(k: Kernels) -> None:
    """Run the compiled sweep once on a one-contact 3D problem, so that compilation (or loading the
    disk cache) happens here and not inside the first timed solve."""
    Wd = np.eye(3).reshape(1, 3, 3)
    indptr = np.arange(4, dtype=np.int64)
    indices = np.arange(3, dtype=np.int64)
    k.sweep(indptr, indices, np.ones(3), Wd, np.full(1, 0.5), np.zeros(3), np.array([-1.0, 1.0, 0.0]),
            np.zeros(1, dtype=np.int64), 1.0)


def local_solve(W: np.ndarray, q: np.ndarray, mu: float, r0: np.ndarray | None = None,
                backend: str = "auto") -> np.ndarray:
    """Exact Coulomb solution of the one-contact problem ``u = W r + q`` (module docstring).

    Parameters
    ----------
    W : (m, m) array_like
        The contact's diagonal Delassus block (m = 1, 2 or 3).
    q : (m,) array_like
        Its free velocity (the other contacts' impulses included).
    mu : float
        Friction coefficient.
    r0 : (m,) array_like, optional
        Previous reaction, a fallback candidate (default zero).
    backend : str
        Kernel path (:func:`kernels`).

    Returns
    -------
    (m,) ndarray
    """
    Wa = np.ascontiguousarray(W, dtype=float)
    qa = np.ascontiguousarray(q, dtype=float).ravel()
    if Wa.shape != (qa.size, qa.size) or qa.size not in (1, 2, 3):
        raise OptionError(f"local_solve: W must be m x m and q of size m in 1..3, got {Wa.shape} and {qa.size}")
    x0 = np.zeros(qa.size) if r0 is None else np.ascontiguousarray(r0, dtype=float).ravel()
    return np.asarray(kernels(backend).local_solve(Wa, qa, float(mu), x0))
