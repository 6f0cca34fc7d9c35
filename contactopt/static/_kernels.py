"""Sweep kernels of the transfer relaxation, compiled by numba when it is installed.

Every kernel is written once, as plain Python over numpy arrays, and compiled
with ``numba.njit`` when numba is importable; :func:`kernels` returns either
the compiled or the plain functions, so both paths run the same arithmetic
(the tests run both and compare). Compiled code is cached on disk (numba's
``cache=True``): the first compilation of the frictional kernels takes about
20 s on the development machine, later imports load it in about a second. The plain path is slow for large networks
except for the frictionless colour-by-colour sweep, which
:mod:`contactopt.static.transfer` vectorises with numpy instead.

Data layout
-----------
``indptr, indices, data``: the scaled H in CSC form (column ``a*m + k`` is
component k of contact a). ``res = H r + F`` is kept up to date: a change
``dr`` of contact a adds ``H_a dr`` to it.

Local problem of one contact (docs/design.md section 3)
--------------------------------------------------
With ``W = H_a^T H_a`` (m x m), ``b = H_a^T res`` and the current ``r_a``,
replacing ``r_a`` by ``x`` changes ``1/2 ||H r + F||^2`` by
``q(x) - q(r_a)`` with

.. math::  q(x) = \\tfrac12 x^T W x + c^T x, \\qquad c = b - W r_a,

and the Gauss--Seidel update is the exact minimiser of ``q`` over the
contact's cone: :func:`local_cone_qp`. Frictionless (m = 1) it is
``max(0, r_a - b / ||H_a||^2)``, the paper's Eq. 6-7. A singular block
``W`` (dependent columns; ``c`` is then in its range, so ``q`` is bounded on
the cone but its minimisers are not unique) is solved as the proximal problem
``q(x) + eps/2 ||x - r_a||^2``, ``eps = 1e-9 trace W``: the minimiser nearest
the current reaction, optimal for ``q`` to ``eps ||x - r_a||^2``.
"""

from __future__ import annotations

import types
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np

from ..errors import OptionError

__all__ = ["Kernels", "kernels", "HAVE_NUMBA", "compile_namespace", "use_compiled", "local_cone_qp", "greedy_coloring", "project_cones"]

try:  # numba is a dependency, but the kernels also run without it (pure Python)
    import numba

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised on machines without numba
    numba = None  # type: ignore[assignment]
    HAVE_NUMBA = False

_N_SAMPLES = 8  # boundary rays tried as extra candidates of the 3D local problem
_PROX = 1e-9  # proximal weight (times trace W) used when a local W is singular


class Kernels(NamedTuple):
    """The kernel set of one path (compiled or plain)."""

    sweep_normal: Callable[..., float]
    sweep_block: Callable[..., float]
    greedy_coloring: Callable[..., np.ndarray]
    local_cone_qp: Callable[..., np.ndarray]
    project_cones: Callable[..., np.ndarray]
    compiled: bool


def _delta(W: np.ndarray, b: np.ndarray, x0: np.ndarray, x: np.ndarray) -> float:
    """Change of the local objective from x0 to x: 1/2 d^T W d + b^T d, d = x - x0.

    Written in the step d (b the gradient at x0), so that the tiny changes
    near convergence are not lost in the round-off of the objective itself.
    """
    m = x.shape[0]
    val = 0.0
    for i in range(m):
        di = x[i] - x0[i]
        wd = 0.0
        for j in range(m):
            wd += W[i, j] * (x[j] - x0[j])
        val += di * (0.5 * wd + b[i])
    return val


def _project(x: np.ndarray, mu: float) -> np.ndarray:
    """Euclidean projection of one reaction on the Coulomb cone (m = 1, 2, 3).

    The one implementation of the projection (:meth:`StaticProblem.project_cone`
    calls it through :func:`project_cones`): ``x`` itself inside the cone
    (``||x_t|| <= mu x_n``), the apex in the polar cone (``mu ||x_t|| <=
    -x_n``), else the nearest point of the surface, ``s (1, mu x_t / ||x_t||)``
    with ``s = (x_n + mu ||x_t||) / (1 + mu^2)``. ``mu = 0``: the normal ray.
    """
    m = x.shape[0]
    out = np.zeros(m)
    if m == 1:
        out[0] = max(x[0], 0.0)
        return out
    rn = x[0]
    nt = 0.0
    for k in range(1, m):
        nt += x[k] * x[k]
    nt = np.sqrt(nt)
    if nt <= mu * rn and rn >= 0.0:  # rn >= 0: with mu = 0, (rn < 0, 0) is not inside (0 <= -0.0 holds)
        out[:] = x
        return out
    if mu * nt <= -rn:
        return out
    s = (rn + mu * nt) / (1.0 + mu * mu)
    out[0] = s
    if nt > 0.0:
        for k in range(1, m):
            out[k] = x[k] * mu * s / nt
    return out


def _project_cones(R: np.ndarray, mu: np.ndarray) -> np.ndarray:
    """Projection of every row of ``R`` (n_c, m) on its contact's cone (:func:`_project`)."""
    out = np.empty_like(R)
    for a in range(R.shape[0]):
        out[a] = _project(R[a], mu[a])
    return out


def _ray(W: np.ndarray, c: np.ndarray, e: np.ndarray) -> np.ndarray:
    """Minimiser of q over the ray {s e, s >= 0}."""
    m = e.shape[0]
    ewe = 0.0
    ce = 0.0
    for i in range(m):
        ce += c[i] * e[i]
        for j in range(m):
            ewe += e[i] * W[i, j] * e[j]
    s = 0.0
    if ewe > 0.0:
        s = max(0.0, -ce / ewe)
    return s * e


def _take(W: np.ndarray, b: np.ndarray, x0: np.ndarray, mu: float, cand: np.ndarray, best: np.ndarray,
          fbest: float) -> float:
    """Project ``cand`` on the cone; keep it in ``best`` if it lowers the objective."""
    for k in range(cand.shape[0]):
        if not np.isfinite(cand[k]):
            return fbest
    p = _project(cand, mu)
    f = _delta(W, b, x0, p)
    if f < fbest:
        best[:] = p
        return f
    return fbest


def _solve_small(M: np.ndarray, rhs: np.ndarray) -> tuple[np.ndarray, bool]:
    """Solve M x = rhs (m <= 3) by Gaussian elimination with partial pivoting."""
    m = rhs.shape[0]
    A = M.copy()
    b = rhs.copy()
    scale = 0.0
    for i in range(m):
        for j in range(m):
            scale = max(scale, abs(A[i, j]))
    if scale == 0.0:
        return b, False
    for col in range(m):
        piv = col
        for i in range(col + 1, m):
            if abs(A[i, col]) > abs(A[piv, col]):
                piv = i
        if abs(A[piv, col]) <= 1e-13 * scale:
            return b, False
        if piv != col:
            for j in range(m):
                t = A[col, j]
                A[col, j] = A[piv, j]
                A[piv, j] = t
            t = b[col]
            b[col] = b[piv]
            b[piv] = t
        for i in range(col + 1, m):
            f = A[i, col] / A[col, col]
            for j in range(col, m):
                A[i, j] -= f * A[col, j]
            b[i] -= f * b[col]
    x = np.zeros(m)
    for i in range(m - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, m):
            s -= A[i, j] * x[j]
        x[i] = s / A[i, i]
    return x, True


def _adj_c(W: np.ndarray, lam: float, w: np.ndarray, c: np.ndarray) -> np.ndarray:
    """adj(W + lam diag(w)) c for a 3x3 symmetric W."""
    M = W.copy()
    for k in range(3):
        M[k, k] += lam * w[k]
    adj = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            r0, r1 = (j + 1) % 3, (j + 2) % 3
            c0, c1 = (i + 1) % 3, (i + 2) % 3
            adj[i, j] = M[r0, c0] * M[r1, c1] - M[r0, c1] * M[r1, c0]
    y = np.zeros(3)
    for i in range(3):
        for j in range(3):
            y[i] += adj[i, j] * c[j]
    return y


def _horner(p: np.ndarray, n: int, x: float) -> float:
    v = 0.0
    for i in range(n + 1):
        v = v * x + p[i]
    return v

def _bracketed_root(q: np.ndarray, dq: np.ndarray, d: int, lo: float, hi: float, flo: float) -> float:
    """The root of the degree-``d`` polynomial ``q`` (derivative ``dq``) in
    ``[lo, hi]``, where it changes sign (``flo = q(lo)``): Newton steps kept
    inside the shrinking bracket, bisection when a step would leave it, until
    the bracket or the step reaches round-off."""
    x = 0.5 * (lo + hi)
    for _ in range(200):
        f = _horner(q, d, x)
        if f == 0.0:
            return x
        if (f < 0.0) == (flo < 0.0):
            lo = x
            flo = f
        else:
            hi = x
        fp = _horner(dq, d - 1, x)
        xn = x - f / fp if fp != 0.0 else 0.5 * (lo + hi)
        if not (lo < xn < hi):
            xn = 0.5 * (lo + hi)
        if xn == x or hi - lo <= 4e-16 * max(abs(lo), abs(hi)):
            return xn
        x = xn
    return x


def _real_roots(p: np.ndarray) -> tuple[np.ndarray, int]:
    """Real roots (and critical points, which catch double roots) of a
    polynomial of degree n <= 4, coefficients highest first, p[0] != 0.

    Each derivative's real roots split the line into intervals where the
    next polynomial up is monotone; a sign change is solved by safeguarded
    Newton (:func:`_bracketed_root`).
    """
    n = p.shape[0] - 1
    polys = np.zeros((n + 1, n + 1))
    polys[n, :] = p
    for d in range(n - 1, 0, -1):
        for i in range(d + 1):
            polys[d, i] = polys[d + 1, i] * (d + 1 - i)
    out = np.zeros(2 * n)
    n_out = 0
    prev = np.zeros(n)
    n_prev = 1
    prev[0] = -polys[1, 1] / polys[1, 0]
    if n == 1:
        out[0] = prev[0]
        return out, 1
    for d in range(2, n + 1):
        q = polys[d]
        bound = 1.0
        for i in range(1, d + 1):
            bound = max(bound, 1.0 + abs(q[i] / q[0]))
        pts = np.zeros(n_prev + 2)
        pts[0] = -bound
        for i in range(n_prev):
            pts[i + 1] = min(max(prev[i], -bound), bound)
        pts[n_prev + 1] = bound
        pts = np.sort(pts)
        cur = np.zeros(2 * n)
        n_cur = 0
        for i in range(n_prev + 1):
            lo = pts[i]
            hi = pts[i + 1]
            flo = _horner(q, d, lo)
            fhi = _horner(q, d, hi)
            if flo == 0.0:
                cur[n_cur] = lo
                n_cur += 1
            elif flo * fhi < 0.0:
                cur[n_cur] = _bracketed_root(q, polys[d - 1], d, lo, hi, flo)
                n_cur += 1
        if d == n:
            for i in range(n_cur):
                out[i] = cur[i]
            n_out = n_cur
            for i in range(n_prev):
                out[n_out] = prev[i]
                n_out += 1
        else:
            for i in range(n_cur):
                prev[i] = cur[i]
            n_prev = n_cur
            if n_prev == 0:  # no real critical point: one monotone interval
                n_prev = 1
                prev[0] = 0.0
    return out, n_out

def _local_cone_qp(W: np.ndarray, b: np.ndarray, mu: float, x0: np.ndarray) -> np.ndarray:
    """Exact minimiser of ``1/2 x^T W x + c^T x``, ``c = b - W x0``, over one contact's Coulomb cone.

    Parameters
    ----------
    W : (m, m) ndarray
        Symmetric positive semidefinite block ``H_a^T H_a``.
    b : (m,) ndarray
        Gradient of the objective at ``x0`` (the transfer sweep's ``H_a^T res``).
    mu : float
        Friction coefficient (ignored for m = 1).
    x0 : (m,) ndarray
        The current reaction (projected on the cone first): the result never
        has a larger objective than it.

    Returns
    -------
    (m,) ndarray
        The minimiser (normal component first).

    Notes
    -----
    The minimiser is the unconstrained one ``-W^{-1} c`` if it lies in the
    cone (returned at once), the apex (returned at once when ``c`` lies in the
    dual cone, ``c_n >= mu |c_t|``: the optimality condition at 0), or a point
    of the cone's surface. m = 1: ``max(0,
    -c/W)``. m = 2: the cone is polyhedral, its surface two rays ``s (1,
    +-mu)``, each minimised in closed form. m = 3: a surface point other than
    the apex satisfies the stationarity conditions of the quadratic
    constraint ``x^T A x = 0``, ``A = diag(-mu^2, 1, 1)``:

    .. math::  (W + \\lambda A) x = -c, \\qquad x^T A x = 0,

    so with ``y(lambda) = adj(W + lambda A) c`` (quadratic in lambda) the
    multiplier is a real root of the quartic ``y^T A y``; every root gives a
    candidate ``x``. All candidates (plus the current point and a few surface
    rays, which cover the degenerate case where ``W + lambda A`` is singular
    at the optimum) are projected on the cone and the one with the lowest
    objective is returned: exact whenever the optimum is a regular
    stationary point, and never worse than ``x0``.
    """
    m = b.shape[0]
    c = b.copy()
    for i in range(m):
        for j in range(m):
            c[i] -= W[i, j] * x0[j]
    if m == 1:
        out = np.zeros(1)
        out[0] = x0[0]
        if W[0, 0] > 0.0:
            out[0] = max(0.0, x0[0] - b[0] / W[0, 0])
        return out
    e = np.zeros(m)
    e[0] = 1.0
    if mu <= 0.0:  # the cone is the ray (1, 0...)
        return _ray(W, c, e)
    ct = 0.0
    for k in range(1, m):
        ct += c[k] * c[k]
    if c[0] >= mu * np.sqrt(ct):  # c in the dual cone {y_n >= mu |y_t|}: the apex is optimal
        return np.zeros(m)
    step, ok = _solve_small(W, -b)
    if ok:  # the unconstrained minimiser, if it lies in the cone, is the answer
        nt = 0.0
        for k in range(1, m):
            nt += (x0[k] + step[k]) * (x0[k] + step[k])
        if np.sqrt(nt) <= mu * (x0[0] + step[0]) and np.all(np.isfinite(step)):
            return x0 + step
    best = _project(x0, mu)
    fbest = _delta(W, b, x0, best)
    fbest = _take(W, b, x0, mu, np.zeros(m), best, fbest)
    # candidates are generated with Wq, cq and judged with the true W, b
    Wq = W
    cq = c
    if not ok:  # singular W: proximal regularisation (module docstring)
        tr = 0.0
        for i in range(m):
            tr += W[i, i]
        Wq = W.copy()
        for i in range(m):
            Wq[i, i] += _PROX * tr + 1e-300
        cq = b.copy()
        for i in range(m):
            for j in range(m):
                cq[i] -= Wq[i, j] * x0[j]
        step, ok = _solve_small(Wq, -b)
    if ok:
        fbest = _take(W, b, x0, mu, x0 + step, best, fbest)
    if m == 2:
        for sgn in (-1.0, 1.0):
            e[1] = sgn * mu
            fbest = _take(W, b, x0, mu, _ray(Wq, cq, e), best, fbest)
        return best
    for k in range(_N_SAMPLES):
        phi = 2.0 * np.pi * k / _N_SAMPLES
        e[1] = mu * np.cos(phi)
        e[2] = mu * np.sin(phi)
        fbest = _take(W, b, x0, mu, _ray(Wq, cq, e), best, fbest)
    w = np.array([-mu * mu, 1.0, 1.0])
    y0 = _adj_c(Wq, 0.0, w, cq)
    y1 = _adj_c(Wq, 1.0, w, cq)
    ym = _adj_c(Wq, -1.0, w, cq)
    a1 = 0.5 * (y1 - ym)
    a2 = 0.5 * (y1 + ym) - y0
    coef = np.zeros(5)
    for k in range(3):
        coef[0] += w[k] * a2[k] * a2[k]
        coef[1] += w[k] * 2.0 * a1[k] * a2[k]
        coef[2] += w[k] * (a1[k] * a1[k] + 2.0 * y0[k] * a2[k])
        coef[3] += w[k] * 2.0 * y0[k] * a1[k]
        coef[4] += w[k] * y0[k] * y0[k]
    big = 0.0
    for k in range(5):
        big = max(big, abs(coef[k]))
    if big == 0.0:
        return best
    lead = 0
    while lead < 4 and abs(coef[lead]) <= 1e-14 * big:
        lead += 1
    if lead == 4:
        return best
    roots, n_roots = _real_roots(coef[lead:])
    M = np.zeros((3, 3))
    for i in range(n_roots):
        lam = roots[i]
        M[:, :] = Wq
        for k in range(3):
            M[k, k] += lam * w[k]
        x, ok = _solve_small(M, -cq)
        if ok:
            fbest = _take(W, b, x0, mu, x, best, fbest)
    return best


def _sweep_normal(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, cn2: np.ndarray,
                  order: np.ndarray, r: np.ndarray, res: np.ndarray) -> float:
    """One frictionless sweep in ``order``; returns max |dN| (scaled units)."""
    step = 0.0
    for a in order:
        d = cn2[a]
        if d <= 0.0:
            continue
        g = 0.0
        for k in range(indptr[a], indptr[a + 1]):
            g += data[k] * res[indices[k]]
        new = r[a] - g / d
        if new < 0.0:
            new = 0.0
        dr = new - r[a]
        if dr != 0.0:
            for k in range(indptr[a], indptr[a + 1]):
                res[indices[k]] += data[k] * dr
            r[a] = new
            if abs(dr) > step:
                step = abs(dr)
    return step


def _sweep_block(indptr: np.ndarray, indices: np.ndarray, data: np.ndarray, W: np.ndarray, mu: np.ndarray,
                 order: np.ndarray, r: np.ndarray, res: np.ndarray) -> float:
    """One frictional sweep (m = W.shape[1]); returns max ||dr_a|| (scaled units)."""
    m = W.shape[1]
    step = 0.0
    b = np.zeros(m)
    ra = np.zeros(m)
    for a in order:
        for p in range(m):
            col = a * m + p
            s = 0.0
            for k in range(indptr[col], indptr[col + 1]):
                s += data[k] * res[indices[k]]
            b[p] = s
            ra[p] = r[a * m + p]
        x = _local_cone_qp(W[a], b, mu[a], ra)
        n2 = 0.0
        for p in range(m):
            dr = x[p] - ra[p]
            if dr != 0.0:
                col = a * m + p
                for k in range(indptr[col], indptr[col + 1]):
                    res[indices[k]] += data[k] * dr
                r[col] = x[p]
                n2 += dr * dr
        if n2 > step * step:
            step = np.sqrt(n2)
    return step


def _greedy_coloring(indptr: np.ndarray, indices: np.ndarray, n_nodes: int) -> np.ndarray:
    """Greedy colouring of a graph in CSR adjacency form (self-loops ignored)."""
    color = -np.ones(n_nodes, dtype=np.int64)
    mark = -np.ones(n_nodes + 1, dtype=np.int64)
    for v in range(n_nodes):
        for k in range(indptr[v], indptr[v + 1]):
            u = indices[k]
            if u != v and color[u] >= 0:
                mark[color[u]] = v
        cv = 0
        while mark[cv] == v:
            cv += 1
        color[v] = cv
    return color


_KERNEL_NAMES = ("_horner", "_bracketed_root", "_real_roots", "_delta", "_project", "_project_cones", "_ray", "_take", "_solve_small", "_adj_c",
                 "_local_cone_qp", "_sweep_normal", "_sweep_block", "_greedy_coloring")


_PLAIN = Kernels(_sweep_normal, _sweep_block, _greedy_coloring, _local_cone_qp, _project_cones, False)


def compile_namespace(namespace: dict[str, Any], names: tuple[str, ...]) -> dict[str, Any]:
    """numba-compiled copies of the plain kernels ``namespace[name]``, calling each other compiled.

    Each plain function is copied with its globals rebound to a namespace in
    which its siblings are the compiled versions, so the compiled kernels call
    each other natively while the plain ones stay plain Python. Compiled
    code is cached on disk (numba's ``cache=True``). Used by every kernel
    module of the package (this one, :mod:`contactopt.contact._kernels`).
    """
    assert numba is not None
    ns = dict(namespace)
    for name in names:
        f = ns[name]
        copy = types.FunctionType(f.__code__, ns, f.__name__, f.__defaults__, f.__closure__)
        copy.__qualname__ = f.__qualname__
        ns[name] = numba.njit(nogil=True, cache=True)(copy)
    return ns


def use_compiled(backend: str) -> bool:
    """Whether ``backend`` (``"numba"``, ``"python"`` or ``"auto"``: compiled when numba is installed)
    selects the compiled kernels.

    Raises
    ------
    OptionError
        ``backend`` is not one of the three, or ``"numba"`` without numba.
    """
    if backend not in ("auto", "numba", "python"):
        raise OptionError(f"kernel backend must be 'auto', 'numba' or 'python', got {backend!r}")
    if backend == "numba" and not HAVE_NUMBA:
        raise OptionError("kernel backend 'numba' requested but numba is not installed; "
                          "install it (pip install numba) or use backend='python'")
    return backend == "numba" or (backend == "auto" and HAVE_NUMBA)


def _compile() -> Kernels:
    ns = compile_namespace(globals(), _KERNEL_NAMES)
    return Kernels(ns["_sweep_normal"], ns["_sweep_block"], ns["_greedy_coloring"], ns["_local_cone_qp"],
                   ns["_project_cones"], True)


_COMPILED: list[Kernels] = []


def kernels(backend: str = "auto") -> Kernels:
    """The sweep kernels: ``"numba"`` (compiled), ``"python"`` (plain), or
    ``"auto"`` (compiled when numba is installed) (:func:`use_compiled`)."""
    if not use_compiled(backend):
        return _PLAIN
    if not _COMPILED:
        _COMPILED.append(_compile())
    return _COMPILED[0]


def greedy_coloring(indptr: np.ndarray, indices: np.ndarray, n_nodes: int, backend: str = "auto") -> np.ndarray:
    """Colour of each node of a CSR adjacency graph, neighbours differing (greedy, natural order)."""
    return kernels(backend).greedy_coloring(np.asarray(indptr, dtype=np.int64), np.asarray(indices, dtype=np.int64),
                                            int(n_nodes))


def project_cones(R: np.ndarray, mu: np.ndarray, backend: str = "auto") -> np.ndarray:
    """Euclidean projection of each contact's reaction on its Coulomb cone.

    Parameters
    ----------
    R : (n_c, m) array_like
        Reactions, normal component first (m = 1, 2 or 3).
    mu : (n_c,) array_like
        Friction coefficient of each contact (unused for m = 1).
    backend : str
        Kernel path (:func:`kernels`).

    Returns
    -------
    (n_c, m) ndarray
    """
    Ra = np.ascontiguousarray(R, dtype=float)
    if Ra.ndim != 2 or Ra.shape[1] not in (1, 2, 3):
        raise OptionError(f"project_cones: R must be (n_c, m) with m in 1..3, got {Ra.shape}")
    mua = np.ascontiguousarray(np.broadcast_to(np.asarray(mu, dtype=float), (Ra.shape[0],)))
    return np.asarray(kernels(backend).project_cones(Ra, mua))


def local_cone_qp(W: np.ndarray, c: np.ndarray, mu: float, x0: np.ndarray | None = None,
                  backend: str = "auto") -> np.ndarray:
    """Exact minimiser of ``1/2 x^T W x + c^T x`` over one contact's Coulomb cone.

    Parameters
    ----------
    W : (m, m) array_like
        Symmetric positive semidefinite block ``H_a^T H_a`` (m = 1, 2 or 3).
    c : (m,) array_like
        Linear term.
    mu : float
        Friction coefficient (unused for m = 1).
    x0 : (m,) array_like, optional
        A point of the cone whose objective the result never exceeds
        (default the apex).
    backend : str
        Kernel path (:func:`kernels`).

    Returns
    -------
    (m,) ndarray

    Notes
    -----
    See the Notes of the kernel (module docstring and ``_build``): interior
    point, apex, or a stationary point of the surface found from the real
    roots of a quartic in the multiplier (m = 3), or the two surface rays (m =
    2).
    """
    Wa = np.ascontiguousarray(W, dtype=float)
    ca = np.ascontiguousarray(c, dtype=float).ravel()
    m = ca.shape[0]
    if Wa.shape != (m, m) or m not in (1, 2, 3):
        raise OptionError(f"local_cone_qp: W must be (m, m) and c (m,) with m in 1..3, got W {Wa.shape}, c {ca.shape}")
    xa = np.zeros(m) if x0 is None else np.ascontiguousarray(x0, dtype=float).ravel()
    return np.asarray(kernels(backend).local_cone_qp(Wa, ca + Wa @ xa, float(mu), xa))
