"""Per-contact maps of the Coulomb cone for dual (Newton) methods: the projection and its Jacobian, the barrier point.

A contact's cone is ``K = {v : ||v_t|| <= mu v_n}`` (m = 2 or 3 components,
normal first; ``mu = 0`` is the ray ``v_t = 0, v_n >= 0``). Both maps reduce
to the plane spanned by the normal and ``e = v_t / ||v_t||``, where ``K``
is the wedge between the rays at angles ``+-theta``, ``tan theta = mu``.

Projection (:func:`project`). With ``c = cos theta``, ``s = sin theta`` and
the unit vectors ``u1 = (s, -c e)`` (normal to the boundary ray) and
``u2 = (c, s e)`` (along it), ``a1 = v.u1``, ``a2 = v.u2``:

* ``a1 >= 0``: ``v`` is in ``K``; ``P(v) = v``, ``J = I``;
* ``a2 <= 0``: ``v`` is in the polar cone; ``P(v) = 0``, ``J = 0``;
* otherwise ``P(v) = a2 u2`` and ``J = u2 u2^T + (s a2 / ||v_t||) (I_t - e e^T)``
  (the second term, a rotation of ``e``, is absent in 2D).

``J`` is the derivative where ``P`` is differentiable and an element of
Clarke's generalised Jacobian elsewhere, symmetric with eigenvalues in
[0, 1]: ``P`` is the gradient of ``1/2 ||P(v)||^2``, and ``J`` its
(generalised) Hessian.

Barrier point (:func:`barrier_point`). For ``eps > 0`` the unique minimiser
over the interior of ``K``

.. math::  r_\\epsilon(v) = \\arg\\min_r \\tfrac12 \\|r - v\\|^2
           - \\epsilon \\log(\\mu^2 r_n^2 - \\|r_t\\|^2)

(frictionless or ``mu = 0``: ``- eps log r_n``, ``r_t = 0``, closed form
``r_n = (v_n + sqrt(v_n^2 + 4 eps)) / 2``). It is the gradient of a smooth
convex function of ``v``, tends to ``P(v)`` as ``eps -> 0``, and its
Jacobian is ``(I + eps nabla^2 B(r))^-1`` (``B`` the barrier), symmetric
with eigenvalues in (0, 1). By symmetry ``r_t = tau e``; the two unknowns
``(r_n, tau)`` are found by Newton's method with backtracking, kept inside
the cone, from a warm start when one is given.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from ._kernels import project_cones

__all__ = ["project", "barrier_point"]

_NEWTON_CAP = 60
_NEWTON_TOL = 1e-13


def _frame(V: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``v_n``, ``||v_t||`` and the unit tangential direction ``e`` (the first tangential axis where v_t = 0)."""
    vt = V[:, 1:]
    s = np.linalg.norm(vt, axis=1)
    e = np.zeros_like(vt)
    ok = s > 0
    e[ok] = vt[ok] / s[ok, None]
    e[~ok, 0] = 1.0
    return V[:, 0], s, e


def project(V: NDArray[np.float64], mu: NDArray[np.float64], jacobian: bool = True
            ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """Projection of every row of ``V`` (n, m) on its cone and, if ``jacobian``, its Jacobian (module docstring).

    The projection is the transfer kernels' own (:func:`contactopt.static._kernels.project_cones`).

    Returns
    -------
    P : (n, m) ndarray
    J : (n, m, m) ndarray, or None
    """
    P = project_cones(V, mu)
    if not jacobian:
        return P, None
    n, m = V.shape
    if m == 1:
        return P, (V > 0).astype(float)[:, :, None]
    vn, s, e = _frame(V)
    c = 1.0 / np.sqrt(1.0 + mu * mu)
    sn = mu * c
    a2 = vn * c + s * sn
    polar = a2 <= 0
    inside = (vn * sn - s * c >= 0) & ~polar
    edge = ~inside & ~polar
    u2 = np.concatenate([c[:, None], sn[:, None] * e], axis=1)
    J = np.zeros((n, m, m))
    J[inside] = np.eye(m)
    Je = u2[:, :, None] * u2[:, None, :]
    if m == 3:
        kappa = np.where(s > 0, sn * a2 / np.where(s > 0, s, 1.0), 0.0)
        Je[:, 1:, 1:] += kappa[:, None, None] * (np.eye(2)[None] - e[:, :, None] * e[:, None, :])
    J[edge] = Je[edge]
    return P, J


def barrier_point(V: NDArray[np.float64], mu: NDArray[np.float64], eps: float,
                  start: NDArray[np.float64] | None = None, jacobian: bool = True
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None, NDArray[np.float64]]:
    """The barrier point ``r_eps(v)`` of every row of ``V`` (n, m), its Jacobian (if ``jacobian``), and the log of
    the barrier argument.

    Parameters
    ----------
    V : (n, m) ndarray
    mu : (n,) ndarray
        Friction coefficients (unused for m = 1).
    eps : float
        Barrier weight, > 0.
    start : (n, m) ndarray, optional
        Warm start (rows strictly inside their cones are used, the others restarted).
    jacobian : bool
        Whether to compute the Jacobian (a line search needs only the point).

    Returns
    -------
    R : (n, m) ndarray
    J : (n, m, m) ndarray, or None
    logq : (n,) ndarray
        ``log(mu^2 r_n^2 - ||r_t||^2)`` (``log r_n`` where the cone is a ray), so that
        ``eps * logq.sum()`` is the barrier term of the dual function.
    """
    n, m = V.shape
    vn = V[:, 0]
    ray = mu <= 0 if m > 1 else np.ones(n, bool)
    root = np.sqrt(vn * vn + 4.0 * eps)
    rn = np.where(vn >= 0, 0.5 * (vn + root), 2.0 * eps / (root - vn))  # no cancellation for v_n << 0
    R = np.zeros((n, m))
    R[:, 0] = rn
    J = None
    if jacobian:
        J = np.zeros((n, m, m))
        J[:, 0, 0] = 1.0 / (1.0 + eps / (rn * rn))
    logq = np.log(rn)
    if m == 1 or ray.all():
        return R, J, logq
    cone = np.flatnonzero(~ray)
    vn, s, e = _frame(V[cone])
    mu2 = mu[cone] ** 2
    a, b = _reduced_newton(vn, s, mu2, eps, None if start is None else start[cone], e)
    q = mu2 * a * a - b * b
    Rc = np.concatenate([a[:, None], b[:, None] * e], axis=1)
    R[cone], logq[cone] = Rc, np.log(q)
    if J is None:
        return R, J, logq
    # Jacobian (I + eps nabla^2 B)^-1, B = -log q: nabla^2 B = -nabla^2 q / q + nabla q nabla q^T / q^2
    gq = np.concatenate([(2.0 * mu2 * a)[:, None], -2.0 * Rc[:, 1:]], axis=1)
    hq = np.full((cone.size, m), -2.0)
    hq[:, 0] = 2.0 * mu2
    M = eps * gq[:, :, None] * gq[:, None, :] / (q * q)[:, None, None]
    idx = np.arange(m)
    M[:, idx, idx] += 1.0 - eps * hq / q[:, None]
    J[cone] = _inverse(M)
    return R, J, logq


def _reduced_newton(vn: NDArray[np.float64], s: NDArray[np.float64], mu2: NDArray[np.float64], eps: float,
                    start: NDArray[np.float64] | None, e: NDArray[np.float64]
                    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Minimise ``1/2 (a - vn)^2 + 1/2 (b - s)^2 - eps log(mu2 a^2 - b^2)`` over ``mu2 a^2 > b^2``, ``a > 0``."""
    a = 0.5 * (vn + np.sqrt(vn * vn + 4.0 * eps)) + np.sqrt(eps)
    b = np.zeros_like(a)
    if start is not None:  # warm start where it lies strictly inside
        a0, b0 = start[:, 0], np.einsum("ij,ij->i", start[:, 1:], e).clip(min=0.0)
        ok = (a0 > 0) & (mu2 * a0 * a0 > b0 * b0)
        a[ok], b[ok] = a0[ok], b0[ok]

    def f(a: NDArray[np.float64], b: NDArray[np.float64], i: NDArray[np.intp]) -> NDArray[np.float64]:
        q = mu2[i] * a * a - b * b
        good = (a > 0) & (q > 0)
        val = 0.5 * (a - vn[i]) ** 2 + 0.5 * (b - s[i]) ** 2 - eps * np.log(np.where(good, q, 1.0))
        return np.where(good, val, np.inf)

    i = np.arange(a.size)
    for _ in range(_NEWTON_CAP):
        if i.size == 0:
            break
        ai, bi, m2 = a[i], b[i], mu2[i]
        q = m2 * ai * ai - bi * bi
        qa, qb = 2.0 * m2 * ai, -2.0 * bi
        ga = ai - vn[i] - eps * qa / q
        gb = bi - s[i] - eps * qb / q
        haa = 1.0 - eps * 2.0 * m2 / q + eps * qa * qa / (q * q)
        hbb = 1.0 + eps * 2.0 / q + eps * qb * qb / (q * q)
        hab = eps * qa * qb / (q * q)
        det = haa * hbb - hab * hab
        da = -(hbb * ga - hab * gb) / det
        db = -(haa * gb - hab * ga) / det
        f0 = f(ai, bi, i)
        slope = ga * da + gb * db
        t = np.ones_like(ai)
        todo = np.ones(ai.size, bool)
        for _ in range(60):  # backtracking: inside the cone and an Armijo decrease
            k = np.flatnonzero(todo)
            fk = f(ai[k] + t[k] * da[k], bi[k] + t[k] * db[k], i[k])
            ok = fk <= f0[k] + 1e-4 * t[k] * slope[k] + 1e-15 * np.abs(f0[k])
            todo[k[ok]] = False
            if not todo.any():
                break
            t[k[~ok]] *= 0.5
        a[i], b[i] = ai + t * da, bi + t * db
        step = np.abs(t * da) + np.abs(t * db)
        i = i[step > _NEWTON_TOL * (np.abs(a[i]) + np.abs(b[i]) + np.sqrt(eps))]
    return a, b


def _inverse(M: NDArray[np.float64]) -> NDArray[np.float64]:
    """Inverses of the stacked symmetric positive definite blocks ``M``; pseudo-inverses where round-off made one
    singular (a barrier argument at the limit of double precision)."""
    try:
        return np.asarray(np.linalg.inv(M), dtype=np.float64)
    except np.linalg.LinAlgError:
        return np.asarray(np.linalg.pinv(np.where(np.isfinite(M), M, 0.0), hermitian=True), dtype=np.float64)
