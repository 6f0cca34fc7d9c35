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
0``. ``m = 3`` (:func:`_fast3`): separation if ``q_n >= 0``; else the
closed-form sticking test (the 3x3 system ``W r = -q`` by Cramer's rule and
one step of iterative refinement, accepted inside the cone); else a semismooth Newton on the Alart--Curnier
function

.. math::

    F_n = r_n - \\max(0, d_n), \\quad d_n = r_n - \\rho_n u_n, \\qquad
    F_t = r_t - P_{D(\\mu \\max(0, d_n))}(r_t - \\rho_t u_t),

``rho_n = 1 / W_nn``, ``rho_t = 2 / (W_t1t1 + W_t2t2)``, ``D(b)`` the disk of
radius ``b``, whose zeros are exactly the Coulomb solutions; its generalised
Jacobian is ``J = A + B W`` with ``A, B`` read off the active piece (normal
open or closed; tangent free, sticking or sliding, where ``dF_t = dr_t - e db -
G dz``, ``e = z / |z|``, ``G = (b / |z|)(I - e e^T)``). It starts from the
previous reaction when that is loaded, else from the projected sticking guess,
with an Armijo line search on ``1/2 ||F||^2``, and stops at round-off
(:data:`NEWTON_RTOL`) or after :data:`NEWTON_STEPS` steps. Its answer is
accepted when its local error is <= :data:`LOCAL_TOL`. Otherwise (rare: none
on the FCLIB files' sweeps checked) the sliding angle search below runs
(:func:`_search3`): ``e = (cos t, sin t)``; ``u_n = 0`` gives ``rho(t) = -q_n /
(W d)_n`` with ``d = (1, mu e)``, and the sliding condition is the root of
``g(t) = u_t(t) x e(t)`` (cross product) with ``u_t . e < 0``. A contact
that was sliding is first tried in the bracket of half-width
:data:`WARM_ANGLE` about its previous angle; otherwise, or if that fails,
``g`` is sampled at :data:`N_ANGLES` angles. Every sign change is refined by
Illinois false position to the last bit of ``t``, and the root of smallest
local error is kept. Should no
candidate reach :data:`LOCAL_TOL` (a root pair closer than the sampling), the
scan is repeated at :data:`N_ANGLES_FINE` angles; the answer is always the
candidate (separation, projected sticking guess, previous reaction, Newton's
iterate, sliding roots) of least local natural-map error, so it is never worse
than the reaction the sweep started from. The local error is the natural map
``||r - P_K(r - u~)||`` over ``max(||q||, ||r||, ||u||)`` (the Siconos
scaling of the one contact).

Sweep
-----
``u = W r + q`` is kept up to date in place: a change ``dr`` of contact ``a``
adds ``W[:, a] dr`` (CSC columns of W). Over-relaxation ``omega`` replaces
the local answer ``x`` by ``P_K((1 - omega) r_a + omega x)``. :func:`_sweeps` runs
several sweeps in one call and :func:`_error` evaluates the Siconos-scaled
error without temporaries (equal to :meth:`ContactProblem.error`, tested), so
that a small problem's sweeps are not dominated by Python calls;
:func:`_nsgs` runs the whole loop of :func:`contactopt.contact.nsgs.solve`.

The 3D sweep (:func:`_sweep3`) is scalar code over blocks prepared once per
solve (:func:`_prepare_all3`: ``W_aa`` and its inverse, by Cramer's rule
once): a separated contact already at zero costs its ``q_n`` only, the
sticking test is the inverse times ``-q`` with one refinement step
(:func:`_stick3`), and only a sliding contact reaches the block-array code
(:func:`_slide_start3`: Newton; then the angle search). Its local answers are
those of :func:`_fast3` / :func:`_local_solve` (which prepare the one block the
same way).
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
NEWTON_STEPS = 30
"""Most semismooth Newton steps of the 3D local solver before it falls back to the angle search."""
NEWTON_RTOL = 1e-15
"""The local Newton stops when ``||F||`` is below this times the scale of ``r`` (``||r||_1``, ``||q||_1 / W_nn``)."""
NP3 = 22
"""Per-contact numbers of a prepared 3D block (:func:`_prepare3`)."""
LINE_SEARCH_STEPS = 12
"""Most step halvings of its line search."""
"""Half-width (radians) of the first bracket, about the angle of a contact that was sliding."""


class Kernels(NamedTuple):
    """The kernel set of one path (compiled or plain)."""

    sweep: Callable[..., float]
    sweeps: Callable[..., float]
    error: Callable[..., float]
    diagonal_blocks: Callable[..., np.ndarray]
    alart_curnier: Callable[..., float]
    local_solve: Callable[..., np.ndarray]
    prepare3: Callable[..., np.ndarray]
    csr_to_csc: Callable[..., tuple[np.ndarray, np.ndarray, np.ndarray]]
    nsgs: Callable[..., tuple[int, float, float]]
    solve_csr: Callable[..., tuple[int, float, float]]
    sweep3: Callable[..., float]
    setup_csr: Callable[..., tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]]
    anderson: Callable[..., tuple[int, float, float, int, int]]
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


def _ac_point3(P: np.ndarray, a: int, q0: float, q1: float, q2: float, mu: float, r0: float, r1: float,
               r2: float, rho_n: float, rho_t: float) -> tuple[float, float, float, float, float, float, float, float]:
    """What the Alart--Curnier function and its Jacobian of contact ``a`` share at ``r``: ``u = W r + q``,
    ``d_n = r_n - rho_n u_n``, ``z_t = r_t - rho_t u_t``, the friction bound ``b = mu max(d_n, 0)`` and ``||z_t||``."""
    u0 = P[a, 0] * r0 + P[a, 1] * r1 + P[a, 2] * r2 + q0
    u1 = P[a, 3] * r0 + P[a, 4] * r1 + P[a, 5] * r2 + q1
    u2 = P[a, 6] * r0 + P[a, 7] * r1 + P[a, 8] * r2 + q2
    dn = r0 - rho_n * u0
    z1 = r1 - rho_t * u1
    z2 = r2 - rho_t * u2
    b = mu * dn if dn > 0.0 else 0.0
    nz = np.sqrt(z1 * z1 + z2 * z2)
    return u0, u1, u2, dn, z1, z2, b, nz


def _ac_residual3(P: np.ndarray, a: int, q0: float, q1: float, q2: float, mu: float, r0: float, r1: float,
                  r2: float, rho_n: float,
                  rho_t: float) -> tuple[float, float, float]:
    """Alart--Curnier function ``F`` of contact ``a`` (block from the prepared ``P``, :func:`_prepare3`; its
    ``q = (q0, q1, q2)``) at ``r = (r0, r1, r2)`` (module docstring)."""
    u0, u1, u2, dn, z1, z2, b, nz = _ac_point3(P, a, q0, q1, q2, mu, r0, r1, r2, rho_n, rho_t)
    f0 = rho_n * u0 if dn > 0.0 else r0
    if b == 0.0:
        return f0, r1, r2
    if nz <= b:
        return f0, rho_t * u1, rho_t * u2
    return f0, r1 - b * z1 / nz, r2 - b * z2 / nz


def _ac_jacobian3(P: np.ndarray, a: int, q0: float, q1: float, q2: float, mu: float, r0: float, r1: float,
                  r2: float, rho_n: float,
                  rho_t: float, J: np.ndarray) -> None:
    """A generalised Jacobian ``J = A + B W`` of :func:`_ac_residual3` at ``r``, into the 3x3 ``J`` (module
    docstring)."""
    u0, u1, u2, dn, z1, z2, b, nz = _ac_point3(P, a, q0, q1, q2, mu, r0, r1, r2, rho_n, rho_t)
    if dn > 0.0:  # F_n = rho_n u_n
        J[0, 0], J[0, 1], J[0, 2] = rho_n * P[a, 0], rho_n * P[a, 1], rho_n * P[a, 2]
    else:  # F_n = r_n
        J[0, 0], J[0, 1], J[0, 2] = 1.0, 0.0, 0.0
    if b == 0.0:  # F_t = r_t
        J[1, 0], J[1, 1], J[1, 2] = 0.0, 1.0, 0.0
        J[2, 0], J[2, 1], J[2, 2] = 0.0, 0.0, 1.0
    elif nz <= b:  # F_t = rho_t u_t
        J[1, 0], J[1, 1], J[1, 2] = rho_t * P[a, 3], rho_t * P[a, 4], rho_t * P[a, 5]
        J[2, 0], J[2, 1], J[2, 2] = rho_t * P[a, 6], rho_t * P[a, 7], rho_t * P[a, 8]
    else:
        # F_t = r_t - b e, e = z / |z|: dF_t = dr_t - e db - G dz, db = mu (dr_n - rho_n du_n),
        # dz = dr_t - rho_t du_t, G = (b / |z|) (I - e e^T)
        e1 = z1 / nz
        e2 = z2 / nz
        g = b / nz
        G11 = g * (1.0 - e1 * e1)
        G12 = -g * e1 * e2
        G22 = g * (1.0 - e2 * e2)
        db0, db1, db2 = mu * (1.0 - rho_n * P[a, 0]), -mu * rho_n * P[a, 1], -mu * rho_n * P[a, 2]
        za0, za1, za2 = -rho_t * P[a, 3], 1.0 - rho_t * P[a, 4], -rho_t * P[a, 5]
        zb0, zb1, zb2 = -rho_t * P[a, 6], -rho_t * P[a, 7], 1.0 - rho_t * P[a, 8]
        J[1, 0] = -e1 * db0 - G11 * za0 - G12 * zb0
        J[1, 1] = 1.0 - e1 * db1 - G11 * za1 - G12 * zb1
        J[1, 2] = -e1 * db2 - G11 * za2 - G12 * zb2
        J[2, 0] = -e2 * db0 - G12 * za0 - G22 * zb0
        J[2, 1] = -e2 * db1 - G12 * za1 - G22 * zb1
        J[2, 2] = 1.0 - e2 * db2 - G12 * za2 - G22 * zb2


def _solve3(A: np.ndarray, b0: float, b1: float, b2: float) -> tuple[float, float, float, bool]:
    """``A^-1 b`` of a 3x3 system by Cramer's rule, and whether ``|det A|`` is above 1e-13 times the product of
    the row norms (else the system is treated as singular)."""
    c00 = A[1, 1] * A[2, 2] - A[1, 2] * A[2, 1]
    c01 = A[1, 2] * A[2, 0] - A[1, 0] * A[2, 2]
    c02 = A[1, 0] * A[2, 1] - A[1, 1] * A[2, 0]
    det = A[0, 0] * c00 + A[0, 1] * c01 + A[0, 2] * c02
    size2 = 1.0  # the squared product of the row norms (no square roots)
    for i in range(3):
        size2 *= A[i, 0] * A[i, 0] + A[i, 1] * A[i, 1] + A[i, 2] * A[i, 2]
    if not det * det > 1e-26 * size2:
        return 0.0, 0.0, 0.0, False
    x0 = (b0 * c00 + b1 * (A[0, 2] * A[2, 1] - A[0, 1] * A[2, 2]) + b2 * (A[0, 1] * A[1, 2] - A[0, 2] * A[1, 1])) / det
    x1 = (b0 * c01 + b1 * (A[0, 0] * A[2, 2] - A[0, 2] * A[2, 0]) + b2 * (A[0, 2] * A[1, 0] - A[0, 0] * A[1, 2])) / det
    x2 = (b0 * c02 + b1 * (A[0, 1] * A[2, 0] - A[0, 0] * A[2, 1]) + b2 * (A[0, 0] * A[1, 1] - A[0, 1] * A[1, 0])) / det
    return x0, x1, x2, True


def _local_error3(P: np.ndarray, a: int, q0: float, q1: float, q2: float, mu: float, r0: float, r1: float,
                  r2: float) -> float:
    """:func:`_local_error` of the reaction ``(r0, r1, r2)`` of contact ``a`` (block from the prepared ``P``,
    its ``q = (q0, q1, q2)``), without temporaries."""
    u0 = P[a, 0] * r0 + P[a, 1] * r1 + P[a, 2] * r2 + q0
    u1 = P[a, 3] * r0 + P[a, 4] * r1 + P[a, 5] * r2 + q1
    u2 = P[a, 6] * r0 + P[a, 7] * r1 + P[a, 8] * r2 + q2
    x0 = r0 - (u0 + mu * np.sqrt(u1 * u1 + u2 * u2))
    x1 = r1 - u1
    x2 = r2 - u2
    nt = np.sqrt(x1 * x1 + x2 * x2)
    if nt <= mu * x0 and x0 >= 0.0:
        p0, p1, p2 = x0, x1, x2
    elif mu * nt <= -x0:
        p0, p1, p2 = 0.0, 0.0, 0.0
    else:
        p0 = (x0 + mu * nt) / (1.0 + mu * mu)
        p1 = x1 * mu * p0 / nt if nt > 0.0 else 0.0
        p2 = x2 * mu * p0 / nt if nt > 0.0 else 0.0
    f0, f1, f2 = r0 - p0, r1 - p1, r2 - p2
    nf = np.sqrt(f0 * f0 + f1 * f1 + f2 * f2)
    den = max(np.sqrt(q0 * q0 + q1 * q1 + q2 * q2), np.sqrt(r0 * r0 + r1 * r1 + r2 * r2),
              np.sqrt(u0 * u0 + u1 * u1 + u2 * u2))
    return nf / den if den > 0.0 else nf


def _ac_newton3(P: np.ndarray, a: int, q0: float, q1: float, q2: float, mu: float, r: np.ndarray,
                J: np.ndarray) -> None:
    """Semismooth Newton on the Alart--Curnier function of contact ``a`` (block and ``rho_n``, ``rho_t`` from
    the prepared ``P``; its ``q = (q0, q1, q2)``), in place on ``r`` (``J`` a 3x3
    work array), with a backtracking (Armijo) line search on ``1/2 ||F||^2``; stops after
    :data:`NEWTON_STEPS` steps, at round-off (:data:`NEWTON_RTOL`), or when a step is singular or the
    line search fails (module docstring)."""
    rho_n, rho_t = P[a, 19], P[a, 20]
    qs = rho_n * (abs(q0) + abs(q1) + abs(q2))  # the scale of r
    r0, r1, r2 = r[0], r[1], r[2]
    f0, f1, f2 = _ac_residual3(P, a, q0, q1, q2, mu, r0, r1, r2, rho_n, rho_t)
    th = f0 * f0 + f1 * f1 + f2 * f2
    for _ in range(NEWTON_STEPS):
        if th <= (NEWTON_RTOL * max(abs(r0) + abs(r1) + abs(r2), qs)) ** 2:
            break
        _ac_jacobian3(P, a, q0, q1, q2, mu, r0, r1, r2, rho_n, rho_t, J)
        d0, d1, d2, ok = _solve3(J, -f0, -f1, -f2)
        if not ok:
            break
        t = 1.0
        accepted = False
        for _ls in range(LINE_SEARCH_STEPS):
            f0, f1, f2 = _ac_residual3(P, a, q0, q1, q2, mu, r0 + t * d0, r1 + t * d1, r2 + t * d2, rho_n, rho_t)
            tht = f0 * f0 + f1 * f1 + f2 * f2
            if tht <= (1.0 - 1e-4 * t) * th:
                accepted = True
                break
            t *= 0.5
        if not accepted:
            break
        r0, r1, r2, th = r0 + t * d0, r1 + t * d1, r2 + t * d2, tht
    r[0], r[1], r[2] = r0, r1, r2


def _prepare3(W: np.ndarray, P: np.ndarray) -> None:
    """Per-contact data of a 3D block ``W`` into ``P`` (length :data:`NP3`): ``W`` row by row (0..8), its
    inverse (9..17, Cramer's rule once), 1.0 at 18 when ``W`` is invertible (:func:`_solve3`'s test) and
    ``W_nn > 0``, else 0.0; the Alart--Curnier parameters ``rho_n = 1 / W_nn``, ``rho_t = 2 / (W_t1t1 +
    W_t2t2)`` (19, 20); 0.0 at 21 (set to 1.0 by :func:`_mark_patterns3` when the contact's three columns
    of W share one row pattern)."""
    for i in range(3):
        for j in range(3):
            P[3 * i + j] = W[i, j]
    c00 = W[1, 1] * W[2, 2] - W[1, 2] * W[2, 1]
    c01 = W[1, 2] * W[2, 0] - W[1, 0] * W[2, 2]
    c02 = W[1, 0] * W[2, 1] - W[1, 1] * W[2, 0]
    det = W[0, 0] * c00 + W[0, 1] * c01 + W[0, 2] * c02
    size2 = 1.0  # the squared product of the row norms (no square roots)
    for i in range(3):
        size2 *= W[i, 0] * W[i, 0] + W[i, 1] * W[i, 1] + W[i, 2] * W[i, 2]
    rho_n = 1.0 / W[0, 0] if W[0, 0] > 0.0 else 0.0
    wt = 0.5 * (W[1, 1] + W[2, 2])
    P[19] = rho_n
    P[20] = 1.0 / wt if wt > 0.0 else rho_n
    P[21] = 0.0
    if not (det * det > 1e-26 * size2 and W[0, 0] > 0.0):
        for k in range(9, 19):
            P[k] = 0.0
        return
    P[9], P[10], P[11] = c00 / det, (W[0, 2] * W[2, 1] - W[0, 1] * W[2, 2]) / det, \
        (W[0, 1] * W[1, 2] - W[0, 2] * W[1, 1]) / det
    P[12], P[13], P[14] = c01 / det, (W[0, 0] * W[2, 2] - W[0, 2] * W[2, 0]) / det, \
        (W[0, 2] * W[1, 0] - W[0, 0] * W[1, 2]) / det
    P[15], P[16], P[17] = c02 / det, (W[0, 1] * W[2, 0] - W[0, 0] * W[2, 1]) / det, \
        (W[0, 0] * W[1, 1] - W[0, 1] * W[1, 0]) / det
    P[18] = 1.0


def _prepare_all3(Wd: np.ndarray) -> np.ndarray:
    """:func:`_prepare3` of every diagonal block, shape (n_contacts, :data:`NP3`)."""
    P = np.empty((Wd.shape[0], NP3))
    for a in range(Wd.shape[0]):
        _prepare3(Wd[a], P[a])
    return P


def _mark_patterns3(indptr: np.ndarray, indices: np.ndarray, P: np.ndarray) -> None:
    """``P[a, 21] = 1.0`` for every contact whose three CSC columns of W have the same rows (the usual block
    structure), so that :func:`_sweep3` updates ``u`` by the three at once."""
    for a in range(P.shape[0]):
        c = 3 * a
        n = indptr[c + 1] - indptr[c]
        same = indptr[c + 2] - indptr[c + 1] == n and indptr[c + 3] - indptr[c + 2] == n
        if same:
            for k in range(n):
                i = indices[indptr[c] + k]
                if indices[indptr[c + 1] + k] != i or indices[indptr[c + 2] + k] != i:
                    same = False
                    break
        P[a, 21] = 1.0 if same else 0.0


def _stick3(P: np.ndarray, a: int, q0: float, q1: float, q2: float) -> tuple[float, float, float]:
    """Sticking reaction ``-W^-1 q`` of contact ``a`` from its precomputed inverse (``P[a]``,
    :func:`_prepare3`), with one step of iterative refinement (the inverse alone left local errors up to
    1e-14)."""
    x0 = -(P[a, 9] * q0 + P[a, 10] * q1 + P[a, 11] * q2)
    x1 = -(P[a, 12] * q0 + P[a, 13] * q1 + P[a, 14] * q2)
    x2 = -(P[a, 15] * q0 + P[a, 16] * q1 + P[a, 17] * q2)
    e0 = P[a, 0] * x0 + P[a, 1] * x1 + P[a, 2] * x2 + q0
    e1 = P[a, 3] * x0 + P[a, 4] * x1 + P[a, 5] * x2 + q1
    e2 = P[a, 6] * x0 + P[a, 7] * x1 + P[a, 8] * x2 + q2
    return (x0 - (P[a, 9] * e0 + P[a, 10] * e1 + P[a, 11] * e2),
            x1 - (P[a, 12] * e0 + P[a, 13] * e1 + P[a, 14] * e2),
            x2 - (P[a, 15] * e0 + P[a, 16] * e1 + P[a, 17] * e2))


def _slide_start3(P: np.ndarray, a: int, q0: float, q1: float, q2: float, mu: float, r0: float, r1: float,
                  r2: float, out: np.ndarray, J: np.ndarray, x0: float, x1: float, x2: float, ok: bool) -> bool:
    """The sliding part of :func:`_fast3` for contact ``a`` of the prepared blocks ``P``: semismooth Newton
    from the previous reaction ``(r0, r1, r2)`` when it is loaded, else from the projection of the sticking
    guess ``x`` (``ok``: that guess exists), else from the normal-only guess; writes ``out``, returns whether
    its local error is <= :data:`LOCAL_TOL`."""
    nt = np.sqrt(x1 * x1 + x2 * x2)
    if r0 > 0.0:
        out[0], out[1], out[2] = r0, r1, r2
    elif ok and mu * nt > -x0 and nt > 0.0:
        s = (x0 + mu * nt) / (1.0 + mu * mu)
        out[0], out[1], out[2] = s, x1 * mu * s / nt, x2 * mu * s / nt
    else:
        out[0], out[1], out[2] = -q0 * P[a, 19], 0.0, 0.0
    _ac_newton3(P, a, q0, q1, q2, mu, out, J)
    return _local_error3(P, a, q0, q1, q2, mu, out[0], out[1], out[2]) <= LOCAL_TOL


def _fast3(W: np.ndarray, q: np.ndarray, mu: float, r0: np.ndarray, out: np.ndarray, J: np.ndarray) -> bool:
    """The 3D local solve without the angle search: separation, the closed-form sticking test
    (:func:`_prepare3`, :func:`_stick3`), else :func:`_slide_start3`. Writes ``out`` and returns True when
    the answer is exact (Newton's to :data:`LOCAL_TOL`); False leaves it to the search. The sweep
    (:func:`_sweep3`) runs the same steps with the blocks prepared once per solve."""
    if q[0] >= 0.0:
        out[0] = out[1] = out[2] = 0.0
        return True
    if not W[0, 0] > 0.0:
        return False
    P = np.empty((1, NP3))
    _prepare3(W, P[0])
    ok = P[0, 18] != 0.0
    x0, x1, x2 = _stick3(P, 0, q[0], q[1], q[2]) if ok else (0.0, 0.0, 0.0)
    if ok and x0 >= 0.0 and np.sqrt(x1 * x1 + x2 * x2) <= mu * x0:
        out[0], out[1], out[2] = x0, x1, x2
        return True
    return _slide_start3(P, 0, q[0], q[1], q[2], mu, r0[0], r0[1], r0[2], out, J, x0, x1, x2, ok)


def _local_solve(W: np.ndarray, q: np.ndarray, mu: float, r0: np.ndarray) -> np.ndarray:
    """Exact Coulomb solution of one contact ``u = W r + q`` (module docstring); ``r0`` the previous reaction."""
    m = q.shape[0]
    if m == 1:
        out = np.zeros(1)
        if q[0] < 0.0 and W[0, 0] > 0.0:
            out[0] = -q[0] / W[0, 0]
        return out
    if m == 3:
        out = np.zeros(3)
        if _fast3(W, q, mu, r0, out, np.empty((3, 3))):
            return out
        return _search3(W, q, mu, r0, out)
    if q[0] >= 0.0:
        return np.zeros(m)
    x, ok = _solve_small(W, -q)  # sticking: u = 0
    if ok:
        nt = 0.0
        for k in range(1, m):
            nt += x[k] * x[k]
        if x[0] >= 0.0 and np.sqrt(nt) <= mu * x[0]:
            return x
    # m = 2: sliding along e = +-1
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


def _search3(W: np.ndarray, q: np.ndarray, mu: float, r0: np.ndarray, newton: np.ndarray) -> np.ndarray:
    """The 3D local solve by angle search (module docstring), when :func:`_fast3` was not exact; ``newton``
    is Newton's last iterate, one more candidate."""
    x, ok = _solve_small(W, -q)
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
    err = _local_error(W, q, mu, newton)
    if err < best_err:
        best_err, best = err, newton.copy()
    nt0 = np.sqrt(r0[1] * r0[1] + r0[2] * r0[2])
    if r0[0] > 0.0 and nt0 >= (1.0 - 1e-6) * mu * r0[0]:  # previously sliding: search near its angle first
        t0 = np.arctan2(r0[2], r0[1])
        best_err = _bracket3(W, q, mu, t0 - WARM_ANGLE, t0 + WARM_ANGLE, best, best_err)
    if best_err > LOCAL_TOL:
        best_err = _scan3(W, q, mu, N_ANGLES, best, best_err)
    if best_err > LOCAL_TOL:
        best_err = _scan3(W, q, mu, N_ANGLES_FINE, best, best_err)
    return best


def _sweep3(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, Wd: np.ndarray, P: np.ndarray,
            mu: np.ndarray, r: np.ndarray, u: np.ndarray, order: np.ndarray, omega: float) -> float:
    """One 3D sweep (:func:`_sweep`'s, the same local answers) with the blocks prepared once per solve
    (``P``, :func:`_prepare_all3`): scalar code; a separated contact whose reaction is already zero costs
    its normal ``q_n`` only; the sticking test by the precomputed inverse; Newton and the angle search on
    the block ``Wd[a]`` only when the contact slides. Returns max |dr|."""
    dmax = 0.0
    ra = np.empty(3)
    qa = np.empty(3)
    x = np.empty(3)
    J = np.empty((3, 3))
    for a in order:
        base = 3 * a
        r0, r1, r2 = r[base], r[base + 1], r[base + 2]
        q0 = u[base] - (P[a, 0] * r0 + P[a, 1] * r1 + P[a, 2] * r2)
        if q0 >= 0.0:
            if r0 == 0.0 and r1 == 0.0 and r2 == 0.0:
                continue
            x0, x1, x2 = 0.0, 0.0, 0.0
        else:
            q1 = u[base + 1] - (P[a, 3] * r0 + P[a, 4] * r1 + P[a, 5] * r2)
            q2 = u[base + 2] - (P[a, 6] * r0 + P[a, 7] * r1 + P[a, 8] * r2)
            ok = P[a, 18] != 0.0
            stick = False
            s0, s1, s2 = 0.0, 0.0, 0.0
            if ok:
                s0, s1, s2 = _stick3(P, a, q0, q1, q2)
                stick = s0 >= 0.0 and np.sqrt(s1 * s1 + s2 * s2) <= mu[a] * s0
            if stick:
                x0, x1, x2 = s0, s1, s2
            elif ok and _slide_start3(P, a, q0, q1, q2, mu[a], r0, r1, r2, x, J, s0, s1, s2, True):
                x0, x1, x2 = x[0], x[1], x[2]
            else:  # a singular block, or Newton not exact: the full local solve on the block
                ra[0], ra[1], ra[2] = r0, r1, r2
                qa[0], qa[1], qa[2] = q0, q1, q2
                Wa = Wd[a]
                if not ok and _fast3(Wa, qa, mu[a], ra, x, J):
                    x0, x1, x2 = x[0], x[1], x[2]
                else:
                    y = _search3(Wa, qa, mu[a], ra, x)
                    x0, x1, x2 = y[0], y[1], y[2]
        if omega != 1.0:
            ra[0], ra[1], ra[2] = (1.0 - omega) * r0 + omega * x0, (1.0 - omega) * r1 + omega * x1, \
                (1.0 - omega) * r2 + omega * x2
            y = _project(ra, mu[a])
            x0, x1, x2 = y[0], y[1], y[2]
        d0, d1, d2 = x0 - r0, x1 - r1, x2 - r2
        if P[a, 21] != 0.0 and ((d0 != 0.0) + (d1 != 0.0) + (d2 != 0.0)) >= 2:  # one pass over the 3 columns
            p0, p1, p2 = indptr[base], indptr[base + 1], indptr[base + 2]
            for k in range(p1 - p0):
                u[indices[p0 + k]] += data[p0 + k] * d0 + data[p1 + k] * d1 + data[p2 + k] * d2
            r[base], r[base + 1], r[base + 2] = x0, x1, x2
            dmax = max(dmax, abs(d0), abs(d1), abs(d2))
            continue
        d = d0
        if d != 0.0:
            for p in range(indptr[base], indptr[base + 1]):
                u[indices[p]] += data[p] * d
            r[base] = x0
            dmax = max(dmax, abs(d))
        d = x1 - r1
        if d != 0.0:
            for p in range(indptr[base + 1], indptr[base + 2]):
                u[indices[p]] += data[p] * d
            r[base + 1] = x1
            dmax = max(dmax, abs(d))
        d = x2 - r2
        if d != 0.0:
            for p in range(indptr[base + 2], indptr[base + 3]):
                u[indices[p]] += data[p] * d
            r[base + 2] = x2
            dmax = max(dmax, abs(d))
    return dmax


def _project2(x0: float, x1: float, mu: float) -> tuple[float, float]:
    """:func:`_project` of one 2D reaction, on scalars (the same operations)."""
    nt = np.sqrt(x1 * x1)
    if nt <= mu * x0 and x0 >= 0.0:
        return x0, x1
    if mu * nt <= -x0:
        return 0.0, 0.0
    s = (x0 + mu * nt) / (1.0 + mu * mu)
    return s, (x1 * mu * s / nt if nt > 0.0 else 0.0)


def _local_error2(W: np.ndarray, q0: float, q1: float, mu: float, r0: float, r1: float) -> float:
    """:func:`_local_error` of one 2D reaction, on scalars (the same operations)."""
    u0 = q0 + W[0, 0] * r0 + W[0, 1] * r1
    u1 = q1 + W[1, 0] * r0 + W[1, 1] * r1
    p0, p1 = _project2(r0 - (u0 + mu * np.sqrt(u1 * u1)), r1 - u1, mu)
    f0, f1 = r0 - p0, r1 - p1
    den = max(np.sqrt(q0 * q0 + q1 * q1), np.sqrt(r0 * r0 + r1 * r1), np.sqrt(u0 * u0 + u1 * u1))
    nf = np.sqrt(f0 * f0 + f1 * f1)
    return nf / den if den > 0.0 else nf


def _local2(W: np.ndarray, q0: float, q1: float, mu: float, r0: float, r1: float) -> tuple[float, float]:
    """The m = 2 branch of :func:`_local_solve` on scalars, without allocation: separation, the sticking
    solve (:func:`_solve_small`'s pivoting and singularity test), sliding along ``e = +-1``, else the best
    candidate by local error."""
    if q0 >= 0.0:
        return 0.0, 0.0
    a00, a01, a10, a11, b0, b1 = W[0, 0], W[0, 1], W[1, 0], W[1, 1], -q0, -q1
    scale = max(max(abs(a00), abs(a01)), max(abs(a10), abs(a11)))
    ok = scale > 0.0
    if ok and abs(a10) > abs(a00):
        a00, a01, a10, a11, b0, b1 = a10, a11, a00, a01, b1, b0
    if ok and abs(a00) <= 1e-13 * scale:
        ok = False
    x0 = x1 = 0.0
    if ok:
        f = a10 / a00
        a11 -= f * a01
        b1 -= f * b0
        if abs(a11) <= 1e-13 * scale:
            ok = False
        else:
            x1 = b1 / a11
            x0 = (b0 - a01 * x1) / a00
            if x0 >= 0.0 and np.sqrt(0.0 + x1 * x1) <= mu * x0:
                return x0, x1
    best0, best1 = r0, r1
    best_err = _local_error2(W, q0, q1, mu, r0, r1)
    for e in (1.0, -1.0):
        den = W[0, 0] + mu * e * W[0, 1]
        if den > 0.0:
            c0 = -q0 / den
            c1 = mu * e * c0
            ut = W[1, 0] * c0 + W[1, 1] * c1 + q1
            if e * ut <= 0.0:
                return c0, c1
            err = _local_error2(W, q0, q1, mu, c0, c1)
            if err < best_err:
                best_err, best0, best1 = err, c0, c1
    if ok:
        p0, p1 = _project2(x0, x1, mu)
        if _local_error2(W, q0, q1, mu, p0, p1) < best_err:
            best0, best1 = p0, p1
    return best0, best1


def _sweep(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, Wd: np.ndarray, mu: np.ndarray,
           r: np.ndarray, u: np.ndarray, order: np.ndarray, omega: float) -> float:
    """One Gauss--Seidel sweep over ``order``, in place on ``r`` and ``u``; returns max |dr| (module docstring).

    m = 1 and 2 are scalar code (:func:`_local2`, the answers of :func:`_local_solve`); m = 3 is :func:`_sweep3`.
    """
    m = Wd.shape[1]
    if m == 3:
        return _sweep3(indptr, indices, data, Wd, _prepare_all3(Wd), mu, r, u, order, omega)
    dmax = 0.0
    for a in order:
        base = a * m
        Wa = Wd[a]
        r0 = r[base]
        r1 = r[base + 1] if m == 2 else 0.0
        if m == 1:
            q0 = u[base] - Wa[0, 0] * r0
            x0 = -q0 / Wa[0, 0] if q0 < 0.0 and Wa[0, 0] > 0.0 else 0.0
            if omega != 1.0:
                x0 = max((1.0 - omega) * r0 + omega * x0, 0.0)
            x1 = 0.0
        else:
            q0 = u[base] - Wa[0, 0] * r0 - Wa[0, 1] * r1
            q1 = u[base + 1] - Wa[1, 0] * r0 - Wa[1, 1] * r1
            x0, x1 = _local2(Wa, q0, q1, mu[a], r0, r1)
            if omega != 1.0:
                x0, x1 = _project2((1.0 - omega) * r0 + omega * x0, (1.0 - omega) * r1 + omega * x1, mu[a])
        for k in range(m):
            dk = (x0 - r0) if k == 0 else (x1 - r1)
            if dk != 0.0:
                col = base + k
                for p in range(indptr[col], indptr[col + 1]):
                    u[indices[p]] += data[p] * dk
                r[col] = x0 if k == 0 else x1
                dmax = max(dmax, abs(dk))
    return dmax


def _sweeps(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, Wd: np.ndarray, mu: np.ndarray,
            r: np.ndarray, u: np.ndarray, order: np.ndarray, omega: float, n_sweeps: int) -> float:
    """``n_sweeps`` sweeps of :func:`_sweep` in one call; returns the last max |dr|."""
    dmax = 0.0
    for _ in range(n_sweeps):
        dmax = _sweep(indptr, indices, data, Wd, mu, r, u, order, omega)
    return dmax


def _csr_to_csc(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray,
                n_cols: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """CSC arrays of a CSR matrix with ``n_cols`` columns (duplicates kept, rows sorted within a column)."""
    nnz = indptr[indptr.shape[0] - 1]
    cptr = np.zeros(n_cols + 1, dtype=np.int64)
    for p in range(nnz):
        cptr[indices[p] + 1] += 1
    for j in range(n_cols):
        cptr[j + 1] += cptr[j]
    fill = cptr[:n_cols].copy()
    rows = np.empty(nnz, dtype=np.int64)
    vals = np.empty(nnz)
    for i in range(indptr.shape[0] - 1):
        for p in range(indptr[i], indptr[i + 1]):
            j = indices[p]
            rows[fill[j]] = i
            vals[fill[j]] = data[p]
            fill[j] += 1
    return cptr, rows, vals


def _residual_velocity(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, r: np.ndarray, q: np.ndarray,
                       u: np.ndarray) -> None:
    """``u = W r + q`` in place from W's CSC arrays."""
    for i in range(q.shape[0]):
        u[i] = q[i]
    for col in range(r.shape[0]):
        rc = r[col]
        if rc != 0.0:
            for p in range(indptr[col], indptr[col + 1]):
                u[indices[p]] += data[p] * rc


def _nsgs(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, Wd: np.ndarray, P: np.ndarray,
          q: np.ndarray, mu: np.ndarray, r: np.ndarray, u: np.ndarray, order: np.ndarray, omega: float, tol: float,
          cap: int, check: int, q_norm: float) -> tuple[int, float, float]:
    """The NSGS loop of :func:`contactopt.contact.nsgs.solve` (fixed order) in one call: sweeps of
    :func:`_sweep3` (m = 3, ``P`` prepared) or :func:`_sweep`, the error (:func:`_error`) evaluated every
    ``check`` sweeps on the incrementally updated ``u``; when that is <= ``tol``, and after the last sweep,
    ``u = W r + q`` is recomputed (dropping the round-off of the increments) and the error re-evaluated,
    which alone decides. In place on ``r``, ``u`` (``u`` exact on return). Returns (sweeps done, error,
    last max |dr|)."""
    m = Wd.shape[1]
    _residual_velocity(indptr, indices, data, r, q, u)
    err = _error(r, u, mu, m, q_norm)
    sweeps = 0
    dmax = 0.0
    while err > tol and sweeps < cap:
        n = min(check - sweeps % check, cap - sweeps)
        for _ in range(n):
            if m == 3:
                dmax = _sweep3(indptr, indices, data, Wd, P, mu, r, u, order, omega)
            else:
                dmax = _sweep(indptr, indices, data, Wd, mu, r, u, order, omega)
        sweeps += n
        err = _error(r, u, mu, m, q_norm)
        if err <= tol or sweeps >= cap:
            _residual_velocity(indptr, indices, data, r, q, u)
            err = _error(r, u, mu, m, q_norm)
    return sweeps, err, dmax


def _anderson(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, Wd: np.ndarray, P: np.ndarray,
              q: np.ndarray, mu: np.ndarray, r: np.ndarray, u: np.ndarray, order: np.ndarray, omega: float,
              tol: float, cap: int, check: int, q_norm: float, memory: int, sweeps: int, hist_it: np.ndarray,
              hist_err: np.ndarray) -> tuple[int, float, float, int, int]:
    """Anderson-mixed sweeps (:mod:`contactopt.contact.nsgs`) from ``sweeps`` done up to ``cap``, in place on
    ``r`` and ``u`` (W's CSC arrays, the blocks of :func:`_setup_csr`). After each sweep ``g = G(x)``, with
    ``f = g - x``: the memory is dropped when ``||f||`` grew; else the pair (g, f) enters it (differences
    ``dG``, ``dF`` with their Gram matrix ``dF dF^T`` kept current), ``gamma`` solves the normal equations
    (shifted by 1e-12 of the trace; a singular system drops the memory) and ``r = P_K(g - dG gamma)``,
    ``u = W r + q``. The error is that of a sweep's output, checked every ``check`` sweeps as in
    :func:`_nsgs` (written to ``hist_it``, ``hist_err``); on return ``r`` is a sweep's output and ``u = W r + q``
    exact. Returns (sweeps, error, last max |dr|, memory restarts, history entries written)."""
    m = Wd.shape[1]
    n = r.shape[0]
    dG = np.empty((memory, n))
    dF = np.empty((memory, n))
    A = np.zeros((memory, memory))
    x = np.empty(n)
    f = np.empty(n)
    g_prev = np.empty(n)
    f_prev = np.empty(n)
    ra = np.empty(3)
    have_prev = False
    filled = 0
    slot = 0
    restarts = 0
    n_hist = 0
    prev = np.inf
    _residual_velocity(indptr, indices, data, r, q, u)
    while True:
        for i in range(n):
            x[i] = r[i]
        if m == 3:
            dmax = _sweep3(indptr, indices, data, Wd, P, mu, r, u, order, omega)
        else:
            dmax = _sweep(indptr, indices, data, Wd, mu, r, u, order, omega)
        sweeps += 1
        if sweeps % check == 0 or sweeps >= cap:
            err = _error(r, u, mu, m, q_norm)
            if err <= tol or sweeps >= cap:
                _residual_velocity(indptr, indices, data, r, q, u)
                err = _error(r, u, mu, m, q_norm)
            hist_it[n_hist] = sweeps
            hist_err[n_hist] = err
            n_hist += 1
            if err <= tol or sweeps >= cap:
                return sweeps, err, dmax, restarts, n_hist
        step = 0.0
        for i in range(n):
            f[i] = r[i] - x[i]
            step += f[i] * f[i]
        step = np.sqrt(step)
        if step > prev:  # a contact changed state: drop the memory
            filled = 0
            slot = 0
            have_prev = False
            restarts += 1
        prev = step
        if have_prev:
            for i in range(n):
                dG[slot, i] = r[i] - g_prev[i]
                dF[slot, i] = f[i] - f_prev[i]
            filled = min(filled + 1, memory)
            for j in range(filled):
                s = 0.0
                for i in range(n):
                    s += dF[slot, i] * dF[j, i]
                A[slot, j] = s
                A[j, slot] = s
            slot = (slot + 1) % memory
        for i in range(n):
            g_prev[i] = r[i]
            f_prev[i] = f[i]
        have_prev = True
        if filled == 0:
            continue
        trace = 0.0
        for j in range(filled):
            trace += A[j, j]
        if trace == 0.0:
            continue
        Ak = A[:filled, :filled].copy()
        b = np.empty(filled)
        for j in range(filled):
            Ak[j, j] += 1e-12 * trace
            s = 0.0
            for i in range(n):
                s += dF[j, i] * f[i]
            b[j] = s
        gamma, ok = _solve_small(Ak, b)
        if not ok:
            filled = 0
            slot = 0
            have_prev = False
            restarts += 1
            continue
        for i in range(n):
            s = r[i]
            for j in range(filled):
                s -= gamma[j] * dG[j, i]
            x[i] = s
        for a in range(n // m):
            base = a * m
            if m == 1:
                r[base] = max(x[base], 0.0)
            elif m == 2:
                r[base], r[base + 1] = _project2(x[base], x[base + 1], mu[a])
            else:
                ra[0], ra[1], ra[2] = x[base], x[base + 1], x[base + 2]
                y = _project(ra, mu[a])
                r[base], r[base + 1], r[base + 2] = y[0], y[1], y[2]
        _residual_velocity(indptr, indices, data, r, q, u)


def _setup_csr(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray,
               m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """What the sweeps need from W's CSR arrays: its CSC arrays (:func:`_csr_to_csc`), the diagonal blocks
    (:func:`_diagonal_blocks`) and, for m = 3, the prepared blocks (:func:`_prepare_all3`,
    :func:`_mark_patterns3`; an empty (n_contacts, 0) array otherwise)."""
    n = indptr.shape[0] - 1
    cptr, rows, vals = _csr_to_csc(indptr, indices, data, n)
    Wd = _diagonal_blocks(cptr, rows, vals, m)
    if m == 3:
        P = _prepare_all3(Wd)
        _mark_patterns3(cptr, rows, P)
    else:
        P = np.zeros((n // m, 0))
    return cptr, rows, vals, Wd, P


def _solve_csr(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, q: np.ndarray, mu: np.ndarray, m: int,
               r: np.ndarray, reverse: bool, omega: float, tol: float, cap: int,
               check: int) -> tuple[int, float, float]:
    """The whole fixed-order NSGS solve from W's CSR arrays in one call, in place on ``r``: the error of the
    start first (``u = W r + q`` by rows; a start already within ``tol`` returns at once, without set-up),
    then :func:`_setup_csr` and :func:`_nsgs`.
    Returns (sweeps, error, last max |dr|)."""
    n = q.shape[0]
    nc = n // m
    q_norm = 0.0
    for i in range(n):
        q_norm += q[i] * q[i]
    q_norm = np.sqrt(q_norm)
    u = np.empty(n)
    for i in range(n):
        s = q[i]
        for p in range(indptr[i], indptr[i + 1]):
            s += data[p] * r[indices[p]]
        u[i] = s
    err = _error(r, u, mu, m, q_norm)
    if err <= tol or cap <= 0:
        return 0, err, 0.0
    cptr, rows, vals, Wd, P = _setup_csr(indptr, indices, data, m)
    order = np.empty(nc, dtype=np.int64)
    for a in range(nc):
        order[a] = nc - 1 - a if reverse else a
    return _nsgs(cptr, rows, vals, Wd, P, q, mu, r, u, order, omega, tol, cap, check, q_norm)


def _alart_curnier(R: np.ndarray, U: np.ndarray, mu: np.ndarray, rho_n: np.ndarray, rho_t: np.ndarray,
                   F: np.ndarray, A: np.ndarray, B: np.ndarray, jacobian: bool) -> float:
    """Alart--Curnier function of every contact into ``F`` (n_contacts, m) and, when ``jacobian``, its blocks
    into ``A``, ``B`` (n_contacts, m, m); returns ``||F||^2`` (:func:`contactopt.contact.newton.alart_curnier`,
    the same formulas contact by contact)."""
    nc, m = R.shape
    total = 0.0
    for a in range(nc):
        dn = R[a, 0] - rho_n[a] * U[a, 0]
        closed = dn > 0.0
        F[a, 0] = rho_n[a] * U[a, 0] if closed else R[a, 0]
        if jacobian:
            for i in range(m):
                for j in range(m):
                    A[a, i, j] = 0.0
                    B[a, i, j] = 0.0
            if closed:
                B[a, 0, 0] = rho_n[a]
            else:
                A[a, 0, 0] = 1.0
        if m > 1:
            b = mu[a] * dn if closed else 0.0
            nz = 0.0
            for k in range(1, m):
                z = R[a, k] - rho_t[a] * U[a, k]
                nz += z * z
            nz = np.sqrt(nz)
            if b <= 0.0:  # free tangent: F_t = r_t
                for k in range(1, m):
                    F[a, k] = R[a, k]
                    if jacobian:
                        A[a, k, k] = 1.0
            elif nz <= b:  # sticking: F_t = rho_t u_t
                for k in range(1, m):
                    F[a, k] = rho_t[a] * U[a, k]
                    if jacobian:
                        B[a, k, k] = rho_t[a]
            else:  # sliding: F_t = r_t - b e, e = z / |z|
                g = b / nz
                for k in range(1, m):
                    ek = (R[a, k] - rho_t[a] * U[a, k]) / nz
                    F[a, k] = R[a, k] - b * ek
                    if jacobian:
                        A[a, k, 0] = -mu[a] * ek
                        B[a, k, 0] = mu[a] * rho_n[a] * ek
                        for j in range(1, m):
                            ej = (R[a, j] - rho_t[a] * U[a, j]) / nz
                            G = g * ((1.0 if j == k else 0.0) - ek * ej)
                            A[a, k, j] = (1.0 if j == k else 0.0) - G
                            B[a, k, j] = rho_t[a] * G
        for k in range(m):
            total += F[a, k] * F[a, k]
    return total


def _diagonal_blocks(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, m: int) -> np.ndarray:
    """The contacts' diagonal blocks ``W_aa`` (n_contacts, m, m) from W's CSC arrays (duplicates summed)."""
    nc = (indptr.shape[0] - 1) // m
    Wd = np.zeros((nc, m, m))
    for col in range(indptr.shape[0] - 1):
        a = col // m
        for p in range(indptr[col], indptr[col + 1]):
            row = indices[p]
            if row // m == a:
                Wd[a, row % m, col % m] += data[p]
    return Wd


def _error(r: np.ndarray, u: np.ndarray, mu: np.ndarray, m: int, q_norm: float) -> float:
    """Siconos-scaled natural-map error ``||F|| / max(||q||, ||r||, ||u||)`` of ``r`` with ``u = W r + q``
    given (:meth:`ContactProblem.error`, the same formula without temporaries)."""
    nf = 0.0
    nr = 0.0
    nu = 0.0
    for a in range(r.shape[0] // m):
        base = a * m
        zero = True
        for k in range(m):
            nr += r[base + k] * r[base + k]
            nu += u[base + k] * u[base + k]
            zero = zero and r[base + k] == 0.0
        if zero and u[base] >= 0.0:  # separated at r = 0: r - u~ is in the polar cone, F_a = r_a = 0
            continue
        if m == 1:
            f = r[base] - max(r[base] - u[base], 0.0)
            nf += f * f
            continue
        ut = 0.0
        for k in range(1, m):
            ut += u[base + k] * u[base + k]
        x0 = r[base] - (u[base] + mu[a] * np.sqrt(ut))
        nt = 0.0
        for k in range(1, m):
            xk = r[base + k] - u[base + k]
            nt += xk * xk
        nt = np.sqrt(nt)
        if nt <= mu[a] * x0 and x0 >= 0.0:  # r_a - u~_a inside the cone: F_a = u~_a
            f = r[base] - x0
            nf += f * f + ut
            continue
        if mu[a] * nt <= -x0:  # projection at the apex: F_a = r_a
            for k in range(m):
                nf += r[base + k] * r[base + k]
            continue
        p0 = (x0 + mu[a] * nt) / (1.0 + mu[a] * mu[a])
        f = r[base] - p0
        nf += f * f
        for k in range(1, m):
            xk = r[base + k] - u[base + k]
            f = r[base + k] - (xk * mu[a] * p0 / nt if nt > 0.0 else 0.0)
            nf += f * f
    den = max(q_norm, np.sqrt(nr), np.sqrt(nu))
    return np.sqrt(nf) / den if den > 0.0 else np.sqrt(nf)


_KERNEL_NAMES = ("_ac_point3", "_project", "_project2", "_local_error2", "_local2", "_matvec", "_local_error", "_solve_small", "_solve3", "_local_error3", "_ac_residual3", "_ac_jacobian3", "_ac_newton3", "_prepare3", "_prepare_all3", "_mark_patterns3", "_stick3", "_slide_start3", "_fast3", "_sweep3", "_slide3", "_refine3", "_bracket3", "_scan3", "_search3", "_local_solve", "_sweep", "_sweeps", "_error", "_csr_to_csc", "_residual_velocity", "_nsgs", "_anderson", "_setup_csr", "_solve_csr", "_diagonal_blocks", "_alart_curnier")
_PLAIN = Kernels(_sweep, _sweeps, _error, _diagonal_blocks, _alart_curnier, _local_solve, _prepare_all3, _csr_to_csc,
                 _nsgs, _solve_csr, _sweep3, _setup_csr, _anderson, False)
_COMPILED: list[Kernels] = []


def _compile() -> Kernels:
    ns = compile_namespace(globals(), _KERNEL_NAMES)
    return Kernels(ns["_sweep"], ns["_sweeps"], ns["_error"], ns["_diagonal_blocks"], ns["_alart_curnier"],
                   ns["_local_solve"], ns["_prepare_all3"], ns["_csr_to_csc"], ns["_nsgs"], ns["_solve_csr"], ns["_sweep3"],
                   ns["_setup_csr"], ns["_anderson"], True)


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
    """Run the compiled kernels of a solve once on a one-contact 3D problem, so that compilation (or
    loading the disk cache) happens here and not inside the first timed solve."""
    indptr, indices, data = k.csr_to_csc(np.arange(4, dtype=np.int64), np.arange(3, dtype=np.int64), np.ones(3), 3)
    Wd = k.diagonal_blocks(indptr, indices, data, 3)
    P = k.prepare3(Wd)
    mu, order = np.full(1, 0.5), np.zeros(1, dtype=np.int64)
    k.nsgs(indptr, indices, data, Wd, P, np.array([-1.0, 1.0, 0.0]), mu, np.zeros(3), np.empty(3), order, 1.0, 1e-8,
           10, 5, 1.0)
    k.sweep(indptr, indices, data, Wd, mu, np.zeros(3), np.array([-1.0, 1.0, 0.0]), order, 1.0)
    for itype in (np.int32, np.int64):  # scipy's CSR index types
        k.solve_csr(np.arange(4, dtype=itype), np.arange(3, dtype=itype), np.ones(3), np.array([-1.0, 1.0, 0.0]), mu,
                    3, np.zeros(3), False, 1.0, 1e-8, 10, 5)
        c, rows, vals, Wd3, P3 = k.setup_csr(np.arange(4, dtype=itype), np.arange(3, dtype=itype), np.ones(3), 3)
    k.sweep3(c, rows, vals, Wd3, P3, mu, np.zeros(3), np.array([-1.0, 1.0, 0.0]), order, 1.0)
    for mm in (1, 2, 3):
        c, rows, vals, Wdm, Pm = k.setup_csr(np.arange(mm + 1, dtype=np.int64), np.arange(mm, dtype=np.int64),
                                             np.ones(mm), mm)
        k.anderson(c, rows, vals, Wdm, Pm, -np.ones(mm), mu, np.zeros(mm), np.empty(mm), order, 1.0, 1e-8, 3, 1,
                   1.0, 2, 0, np.zeros(4, dtype=np.int64), np.zeros(4))
    k.error(np.zeros(3), np.ones(3), mu, 3, 1.0)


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
