"""Multilevel backend: interior point or barrier path, then semismooth Newton, on particle-space AMG.

The selections are strictly convex quadratic programs over the contact forces
(scaled units; ``w`` the weights, ``rho`` the reference):

.. math::  \\min_{r \\in K} \\tfrac12 \\sum_a w_a (r_a - \\rho_a)^2
           \\quad \\text{subject to} \\quad H r + F = 0,

with ``K`` the cones (``r_n >= 0`` without friction, ``||r_t|| <= mu r_n``
with it) and ``w``, ``rho`` per component,

``min_norm`` (``w = 1``, ``rho = 0``; also ``feasibility``, solved as
``min_norm`` and recorded in ``info["objective_used"]``), ``nearest``
(``w = 1``, ``rho = r_ref``) and ``min_compliance`` (``w = C``). Every
linear system below lives on the DOFs, not on the contacts: a weighted
graph Laplacian ``A = H diag(D) H^T`` of the packing (``D > 0``), which
smoothed-aggregation algebraic multigrid (PyAMG, with the rigid
translations as near-null space) preconditions for conjugate gradients
with a number of iterations nearly independent of the size. Nothing is
factorised, so memory and time per iteration stay linear in the contacts.

Phase 1: primal--dual interior point (Mehrotra predictor--corrector).
    With the multiplier ``x`` of equilibrium and ``s >= 0`` of ``r >= 0``,
    ``w (r - rho) - H^T x - s = 0``, ``H r + F = 0``, ``r s = sigma mu``.
    Eliminating ``dr`` and ``ds`` leaves ``H D H^T dx = -r_p + H D (r_d +
    r_c / r)`` with ``D = r / (w r + s)`` in ``(0, 1/w)``. Run until the
    complementarity ``mu = r.s / n`` falls below ``switch`` times the mean
    force: the path's first iterations are cheap for CG, its last ones (``D``
    near 0 or ``1/w``) are not.
Phase 2: semismooth Newton on the dual.
    ``r(x) = max(rho + H^T x / w, 0)`` minimises the Lagrangian, and the dual
    function ``Phi(x) = sum_a [a_a r_a - w_a/2 (r_a - rho_a)^2] + F.x`` (``a =
    H^T x``) is convex, C^1 and piecewise quadratic with ``grad Phi = H r(x) +
    F``, the equilibrium residual: its minimiser is the selection. Newton
    steps ``H diag(J / w) H^T dx = -grad Phi`` (``J`` the contacts in
    compression), Armijo backtracking on ``Phi``, CG to a relative tolerance
    that follows the residual down. Started from phase 1's ``x`` the contact
    states are nearly right and a few steps converge; started from zero it
    needs many more (measured on the 2D lattice: 22 and 49 steps at 6e3 and
    4e4 contacts, the active set changing by tens of contacts per step),
    and the interior point alone ends in ill-conditioned systems (at 6e3
    contacts 209, 526 and more than 600 CG iterations in its last three).

Reuse. ``D`` changes at every iteration, and setting up the AMG hierarchy of
each new ``A`` took half of the time in 2D and two thirds in 3D. The
hierarchy of an earlier ``A`` is kept with the new ``A`` on its fine level
(smoother and residuals), its coarse levels those of the earlier matrix: a
V-cycle that is still symmetric positive definite, so CG on the new ``A``
converges to the same tolerance, with the iterations of a slightly worse
preconditioner. It is set up afresh when CG needs more than ``reuse`` times
the iterations per decade of residual reduction that it needed right after
the last set-up, or fails to converge. Measured (``min_norm``,
1e-6 <N>, 2-core machine with a second job running), ``reuse`` 0 (a set-up
per matrix) against 5:

===========  =========  ========================  ================
network      contacts   reuse 0                   reuse 5
===========  =========  ========================  ================
2D lattice   1.0e5      16.0 s, 21 set-ups        8.1 s, 1 set-up
2D lattice   3.0e5      77.6 s, 32                25.3 s, 1
2D lattice   1.0e6      199 s, 35 (earlier run)   118 s, 1
FCC          9.5e4      13.6 s, 14                7.1 s, 1
FCC          2.9e5      61.8 s, 19                21.9 s, 1
===========  =========  ========================  ================

The CG iterations stay within 25 % of those with a set-up per matrix (fewer at
3e5 in 2D: 290 against 390). Keeping the hierarchy with its old fine matrix
instead took 1.6 times as many CG iterations at 1e5 and gained only 11 %;
``reuse`` 3 set up a second time and took 0.98-1.13 times as long, 1.5 set up
more often and was slower still (29.1 s and 24.4 s at 3e5).

Every iterate ``r`` of phase 2 lies in the cone exactly, so the result is
checked (as always) by contactopt's equilibrium residual; ``tol`` is that
target. Rattlers and other DOFs without contacts get a tiny diagonal shift
(``1e-12`` of the mean diagonal); a Newton direction that fails the line
search raises the shift 1000-fold (Levenberg--Marquardt; it falls back after
a successful step), and a shift above the diagonal itself ends the solve
(``numerical_error``). When no static solution exists the dual is
unbounded below, the iterations stop without reaching ``tol``, and
:func:`contactopt.static.solve.solve_static` seeks the certificate.

Friction. The dual is the same with ``r(x)`` the projection of ``rho + H^T x / w``
on the cones (in the coordinates ``sqrt(w) r``, where the weighted projection is
Euclidean: :class:`_Dual`), and phase 2 the same semismooth Newton with the
projection's Jacobian, a 2x2 or 3x3 block per contact
(:func:`contactopt.static.conemaps.project`), in ``A = H blockdiag(J) H^T``.
Phase 1 is a barrier path instead of the interior point: Newton steps on the
smooth dual ``Phi_eps`` whose gradient map is the barrier point
(:func:`contactopt.static.conemaps.barrier_point`), ``eps`` from
:data:`EPS_START`, multiplied by :data:`EPS_FULL` after a full step and by
:data:`EPS_DAMPED` after a damped one, until ``eps`` is below ``switch``
times the mean force and the residual below :data:`BARRIER_RESIDUAL`. Its
Jacobians have eigenvalues in (0, 1), not 0 or 1, so CG stays cheap while
the contact states (open, sticking, sliding) settle. Measured (FCC lattice,
mu 0.3, 3.0e4 contacts; ``min_norm`` to 1e-6): Newton alone from zero 29
steps and 660 CG iterations on 5e3 contacts where the barrier path and Newton
take 17 + 4 and 172; the frictionless interior point's multiplier as a start
saves nothing (29 steps); on 3.0e4 contacts, ending phase 1 on ``eps`` alone
left a residual of 1e-3 to 1e-2 and took 17 + 28 steps (24.2 s), with the
residual test 28 + 3 (16.9 s); dividing ``eps`` only once a step is centred
(decrement <= eps, a textbook long-step rule) took 68 + 33 steps (62.1 s).
The rigid rotations of the particles added to the near-null space did not
reduce the CG iterations (16.8 s against 17.3 s). On the small disordered
DEM samples of tests/data the AMG preconditioner of their walls and rattlers
lets CG fail (300 iterations without reaching its tolerance): from the first
failure on, a system of at most :data:`DIRECT_MAX` DOFs is factorised (sparse
LU, :func:`_factorise`) instead, and the factors of one matrix precondition CG
on the next ones until CG needs more iterations than :data:`REFACTOR_CG` allows.
Measured (``min_norm`` to 1e-6): lammps_3d_N500 ended at the 200-iteration cap
(77.5 s) without the fallback; with it, it is solved in 4.8 s (32
factorisations for 75 solves), liggghts_walls_3d in 7.0 s (31 for 110); every
sample is solved, in 1.0 to 7.0 s, against Clarabel's 0.03 to 1.1 s: on such
packings the semismooth phase changes many contact states (up to 140 steps).
It is the method for large networks (docs/static.md, "Scaling").

The AMG set-up seeds numpy's global generator (:data:`AMG_SEED`, the caller's
state restored after it): pyamg draws the start vectors of its spectral-radius
estimates from it, so a solve would otherwise depend on what ran before it
(forces differing at round-off, iteration counts by tens on the DEM samples).

References
----------
Mehrotra, On the implementation of a primal-dual interior point method, SIAM
J. Optim. 2, 575 (1992). Hintermueller, Ito & Kunisch, The primal-dual active
set strategy as a semismooth Newton method, SIAM J. Optim. 13, 865 (2003).
Vanek, Mandel & Brezina, Algebraic multigrid by smoothed aggregation for
second and fourth order elliptic problems, Computing 56, 179 (1996); Bell,
Olson & Schroder, PyAMG: algebraic multigrid solvers in Python, JOSS 7, 4142
(2022).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from . import conemaps
from .problem import StaticProblem
from .result import RawSolution, Status

__all__ = ["OPTIONS", "ITERATES", "MAX_ITER", "SWITCH", "REUSE", "unsupported", "solve"]

ITERATES = True

OPTIONS = {
    "switch": "phase 1 -> 2 when the complementarity r.s/n (with friction: the barrier weight) falls below this "
              "times the mean force (default 1e-4)",
    "max_cg": "conjugate-gradient iterations per linear solve (default 300)",
    "reuse": "keep an AMG hierarchy for later matrices while CG needs at most this many times the iterations "
             "per decade it needed right after the set-up (default REUSE; 0: a set-up for every matrix)",
}

MAX_ITER = 200
"""Interior-point plus Newton iterations."""

SWITCH = 1e-4
"""Default ``switch`` (module docstring), measured on 2.4e5 contacts of the 2D lattice and 3.4e5 of the
FCC one: 1e-4 took 0.81x (2D) and 0.90x (3D) the time of 1e-3; 1e-5 took 0.76x and 1.10x."""

REUSE = 5.0
"""Default ``reuse`` (module docstring, "Reuse": measured against 0, 1.5 and 3 at 1e5 to 1e6 contacts)."""

EPS_START = 1.0
"""Barrier weight of the first frictional phase-1 step (scaled units: forces of order 1)."""

EPS_FULL, EPS_DAMPED = 0.3, 0.8
"""Factors on the barrier weight after a full and after a damped Newton step (module docstring, "Friction")."""

BARRIER_RESIDUAL = 1e-2
"""Phase 1 with friction also waits for this equilibrium residual (relative to <N>) before Newton takes over,
while the barrier weight is above 1e-4 of its target."""

DIRECT_MAX = 20_000
"""Systems with at most this many DOFs that CG fails to solve are solved by a sparse LU factorisation instead
(module docstring, "Friction")."""

AMG_SEED = 0
"""Seed of the random start vectors of pyamg's spectral-radius estimates (set-up of the hierarchy)."""

REFACTOR_CG = 10
"""In direct mode the factors of an earlier matrix precondition CG on the next ones; a new factorisation when CG
needs more than this many iterations, or more than a quarter of the factorisation's flops in CG iterations with
the factors if that allows more (:func:`_factorisation_cost`; a count, so that the path of a solve does not depend
on the clock). SuperLU factorises at about twice the flop rate of its solves (time ratios factorisation / CG
iteration 162 and 50 where the flop ratios are 343 and 64, on the periodic random packing of docs/static.md and
lammps_3d_N500), so the quarter is about half the factorisation's time. Measured on that packing (factorisations
of systems, seconds in direct solves of the whole solve; a second job on the machine): a factorisation per system
52 of 52, 126 s of 137 s; a cap of 10 iterations 40 of 48, 98 of 115 s; half the factorisation's time (clocked)
19 of 40, 84 of 99 s; this rule, on the idle machine, 19 of 40, 66 of 75 s."""

_SHIFT = 1e-12
_NEWTON_RTOL = 1e-2  # CG forcing cap; with 0.1, Newton stalled at 1e5 contacts (74 iterations, 40 s, against 22, 19 s)
_PHASE1_RTOL = 1e-2  # interior-point directions need little accuracy (measured: 0.8x the time of 1e-3, 40k contacts)
_T_MIN = 1e-8


def unsupported(problem: StaticProblem, formulation: str, method: str) -> str | None:
    """Reason this backend cannot solve the problem, or None."""
    if formulation == "min_compliance" and problem.m == 3 and problem.compliance is not None:
        c = np.asarray(problem.compliance).reshape(-1, 3)
        if not np.allclose(c[:, 1], c[:, 2], rtol=1e-12, atol=0.0):
            return "newton_amg needs the two tangential compliances of a contact equal (use clarabel)"
    if formulation == "nnls":
        return "newton_amg solves the strictly convex selections (min_norm, nearest, min_compliance, feasibility)"
    return None


class _Laplacian:
    """``A(D) = H D H^T + shift I`` (``D`` diagonal, or block diagonal with friction) and conjugate gradients
    preconditioned by an AMG hierarchy; a sparse LU instead where CG has failed on a small system.

    The hierarchy is that of the present ``A`` or, with ``reuse`` > 0, of an
    earlier one, kept while CG needs at most ``reuse`` times the iterations
    per decade of residual reduction that it needed right after its set-up
    (module docstring, "Reuse").
    """

    def __init__(self, H: sp.csr_matrix, B: NDArray[np.float64], max_cg: int, reuse: float,
                 info: dict[str, Any]) -> None:
        self.H, self.HT, self.B, self.max_cg, self.reuse, self.info = H, H.T.tocsr(), B, max_cg, reuse, info
        self.A: sp.csr_matrix | None = None
        self.ml: Any = None  # the hierarchy (pyamg MultilevelSolver); its V-cycle reads levels[0].A when run
        self.stale = False  # ml was set up for an earlier A
        self.keep = False  # the next set() keeps ml
        self.fresh_rate = np.inf  # CG iterations per decade right after the last set-up
        self.direct = False  # CG failed on a small system: factorise from now on
        self.lu: Any = None  # the last factors (scipy SuperLU) in direct mode
        self.lu_cost = 0.0  # their factorisation's flops over those of one CG iteration with them

    def set(self, D: NDArray[np.float64], shift: float = _SHIFT) -> None:
        """Assemble ``A(D)`` with ``shift`` times its mean diagonal added; set up its AMG hierarchy unless
        the present one is kept. ``D``: (n,) diagonal, or (n, m, m) blocks, one per contact."""
        t0 = time.perf_counter()
        A = (self.H @ _block_diagonal(D) @ self.HT).tocsr()
        lam = shift * float(A.diagonal().mean() or 1.0)
        self.A = (A + lam * sp.identity(A.shape[0], format="csr")).tocsr()
        self.info["seconds"]["assembly"] += time.perf_counter() - t0
        if self.direct:
            return
        if self.keep and self.ml is not None:  # the fine level (smoother, residuals) on the new A
            self.ml.levels[0].A = self.A
            self.stale = True
            self.info["amg_reuses"] += 1
        else:
            self._setup()

    def _setup(self) -> None:
        import pyamg

        t0 = time.perf_counter()
        # pyamg estimates spectral radii from np.random's global stream: seeded here, so that a solve does not
        # depend on what ran before it, and the caller's stream is left as it was
        state = np.random.get_state()  # noqa: NPY002 (pyamg reads the legacy global stream)
        np.random.seed(AMG_SEED)  # noqa: NPY002
        try:
            self.ml = pyamg.smoothed_aggregation_solver(self.A, B=self.B, symmetry="symmetric", max_coarse=100,
                                                        coarse_solver="pinv")
        finally:
            np.random.set_state(state)  # noqa: NPY002
        self.stale = False
        self.fresh_rate = np.inf
        self.info["amg_setups"] += 1
        self.info["seconds"]["amg_setup"] += time.perf_counter() - t0

    def _pcg(self, b: NDArray[np.float64], rtol: float, M: Any, maxiter: int) -> tuple[NDArray[np.float64], int, bool]:
        """CG on ``A`` preconditioned by ``M``: the iterate, the iterations (added to ``info``), convergence."""
        assert self.A is not None
        count = [0]

        def tick(_: Any) -> None:
            count[0] += 1

        x, flag = spla.cg(self.A, b, rtol=rtol, M=M, maxiter=maxiter, callback=tick)
        self.info["cg_iterations"] += count[0]
        return np.asarray(x), count[0], flag == 0

    def _cg(self, b: NDArray[np.float64], rtol: float) -> tuple[NDArray[np.float64], int, bool]:
        t0 = time.perf_counter()
        out = self._pcg(b, rtol, self.ml.aspreconditioner(cycle="V"), self.max_cg)
        self.info["seconds"]["cg"] += time.perf_counter() - t0
        return out

    def _direct(self, b: NDArray[np.float64], rtol: float) -> NDArray[np.float64]:
        """``A^-1 b`` to ``rtol`` by CG preconditioned with the LU factors of an earlier ``A`` (the iterations
        :data:`REFACTOR_CG` allows), else exactly by the factors of this ``A``, kept for the next ones."""
        assert self.A is not None
        t0 = time.perf_counter()
        ok = False
        if self.lu is not None:
            pre = spla.LinearOperator(self.A.shape, matvec=self.lu.solve, dtype=float)
            x, _, ok = self._pcg(b, rtol, pre, max(REFACTOR_CG, int(0.25 * self.lu_cost)))
        if not ok:
            self.lu = _factorise(self.A)
            x = self.lu.solve(b)
            self.lu_cost = _factorisation_cost(self.lu, self.A)
            self.info["factorisations"] += 1
        self.info["direct_solves"] += 1
        self.info["seconds"]["direct"] += time.perf_counter() - t0
        return np.asarray(x)

    def solve(self, b: NDArray[np.float64], rtol: float) -> NDArray[np.float64]:
        """``A^-1 b`` by preconditioned CG to ``rtol`` (at most ``max_cg`` iterations); from the first failure of
        CG on, when the system is small (:data:`DIRECT_MAX`), by sparse LU factors (:meth:`_direct`)."""
        if self.direct:
            return self._direct(b, rtol)
        x, n_cg, ok = self._cg(b, rtol)
        if self.stale and not ok:  # the kept hierarchy no longer does: set one up for this A and solve again
            self._setup()
            x, n_cg, ok = self._cg(b, rtol)
        if not ok and self.H.shape[0] <= DIRECT_MAX:  # AMG fails on some small disordered packings: factorise
            self.direct = True
            return self._direct(b, rtol)
        rate = n_cg / max(1.0, -np.log10(rtol))
        if not self.stale:
            self.fresh_rate = min(self.fresh_rate, rate)
        self.keep = self.reuse > 0 and rate <= self.reuse * self.fresh_rate
        return x


def _factorisation_cost(lu: Any, A: sp.csr_matrix) -> float:
    """Flops of the factorisation (``sum_j nnz(L_j)^2`` over the columns of L) over those of one CG iteration
    preconditioned with it (``2 nnz(L + U) + nnz(A)``): a count, so the solve does not depend on the clock."""
    counts = np.diff(lu.L.indptr).astype(float)
    return float(counts @ counts) / (2.0 * (lu.L.nnz + lu.U.nnz) + A.nnz)


def _factorise(A: sp.csr_matrix) -> Any:
    """Sparse LU of the SPD ``A``: minimum degree on ``A + A^T`` (symmetric mode, diagonal pivots), which keeps
    the dense rows of a periodic cell's strain DOFs last; partial pivoting and COLAMD only if a pivot vanishes.

    Measured on a periodic random packing (3000 spheres, mu 0.4, 18 006 DOFs, 7.1e5 nonzeros): 1.8 s and
    1.2e7 factor entries, against 12.8 s for ``spsolve``'s default (COLAMD, 7.1 s and 3.0e7 entries with the
    symmetric mode).
    """
    Ac = A.tocsc()
    try:
        return spla.splu(Ac, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    except RuntimeError:  # an exactly zero pivot on the diagonal
        return spla.splu(Ac)


def _block_diagonal(D: NDArray[np.float64]) -> sp.spmatrix:
    """The sparse matrix of ``D``: (n,) a diagonal, (n, m, m) one block per contact."""
    if D.ndim == 1:
        return sp.diags(D)
    n, m, _ = D.shape
    return sp.bsr_matrix((D, np.arange(n), np.arange(n + 1)), shape=(n * m, n * m))


_Trial = tuple[float, NDArray[np.float64], NDArray[np.float64] | None, NDArray[np.float64]]


class _Dual:
    """The dual function and its gradient map (module docstring), exact or with a barrier.

    In the coordinates ``y = sqrt(w) r`` the weighted objective is Euclidean and a contact's cone
    ``||r_t|| <= mu r_n`` is ``||y_t|| <= mu sqrt(w_t / w_n) y_n``; ``r(x)`` is the projection
    (:func:`contactopt.static.conemaps.project`) or the barrier point (``eps > 0``,
    :func:`contactopt.static.conemaps.barrier_point`) of ``sqrt(w) rho + H^T x / sqrt(w)``,
    divided by ``sqrt(w)``; its Jacobian with respect to ``H^T x`` is returned with it.
    """

    def __init__(self, problem: StaticProblem, HT: sp.csr_matrix, w: NDArray[np.float64],
                 rho: NDArray[np.float64]) -> None:
        n, m = problem.n_contacts, problem.m
        self.HT, self.F, self.w, self.rho, self.shape = HT, problem.F, w, rho, (n, m)
        self.sw = np.sqrt(w).reshape(n, m)
        self.mu = problem.mu * self.sw[:, 1] / self.sw[:, 0] if m > 1 else np.zeros(n)
        self.origin = self.sw * rho.reshape(n, m)

    def __call__(self, x: NDArray[np.float64], eps: float = 0.0, start: NDArray[np.float64] | None = None,
                 jacobian: bool = True) -> _Trial:
        """``Phi(x)`` (with ``eps sum log q`` for eps > 0), ``r(x)``, its Jacobian if ``jacobian`` (a diagonal (n,)
        without friction, else (n, m, m) blocks; None if not asked for) and the point in ``y`` coordinates (a warm
        start for the next barrier call)."""
        a = self.HT @ x
        V = self.origin + a.reshape(self.shape) / self.sw
        if eps > 0:
            Y, Jy, logq = conemaps.barrier_point(V, self.mu, eps, start, jacobian)
            barrier = eps * float(logq.sum())
        else:
            Y, Jy = conemaps.project(V, self.mu, jacobian)
            barrier = 0.0
        r = (Y / self.sw).ravel()
        phi = float(a @ r - 0.5 * (self.w * (r - self.rho) ** 2).sum()) + barrier + float(self.F @ x)
        if Jy is None:
            return phi if np.isfinite(Y).all() else np.inf, r, None, Y
        J = Jy / (self.sw[:, :, None] * self.sw[:, None, :])
        if not np.isfinite(J).all():  # the barrier argument underflowed: no step may end here
            phi = np.inf
        return phi, r, (J[:, 0, 0] if self.shape[1] == 1 else J), Y


def _near_null_space(problem: StaticProblem) -> NDArray[np.float64]:
    """Rigid translations of the particles (the Laplacian's near-null space), one column per axis."""
    tr = problem.dofs.particle_translation
    B = np.zeros((problem.n_dof, tr.shape[1]))
    for k in range(tr.shape[1]):
        B[tr[:, k], k] = 1.0
    return B


def _weights(problem: StaticProblem, formulation: str, options: dict[str, Any]
             ) -> tuple[NDArray[np.float64], NDArray[np.float64], str]:
    n = problem.n_contacts * problem.m
    w, rho, used = np.ones(n), np.zeros(n), formulation
    if formulation == "feasibility":
        used = "min_norm"
    elif formulation == "min_compliance":
        assert problem.compliance is not None
        w = np.asarray(problem.compliance, dtype=float).copy()
    elif formulation == "nearest":
        rho = np.asarray(options["reference"], dtype=float).copy()
    return w, rho, used


@np.errstate(over="ignore", invalid="ignore", divide="ignore")  # a diverging solve ends in a status, not warnings
def solve(
    problem: StaticProblem,
    formulation: str,
    method: str,
    tol: float,
    max_iter: int | None,
    callback: Callable[[dict[str, Any]], None] | None,
    options: dict[str, Any],
) -> RawSolution:
    """Interior point (frictionless) or barrier path (frictional), then semismooth Newton (module docstring)."""
    H = problem.H.tocsr()
    w, rho, used = _weights(problem, formulation, options)
    switch = float(options.get("switch", SWITCH))
    cap = MAX_ITER if max_iter is None else int(max_iter)
    info: dict[str, Any] = {"objective_used": used, "phase1_iterations": 0, "phase2_iterations": 0,
                            "cg_iterations": 0, "amg_setups": 0, "amg_reuses": 0, "direct_solves": 0,
                            "factorisations": 0,
                            "seconds": {"assembly": 0.0, "amg_setup": 0.0, "cg": 0.0, "direct": 0.0}}
    lap = _Laplacian(H, _near_null_space(problem), int(options.get("max_cg", 300)),
                     float(options.get("reuse", REUSE)), info)
    dual = _Dual(problem, lap.HT, w, rho)

    def report(it: int, phase: str, r: NDArray[np.float64]) -> bool:
        if callback is None:
            return False
        try:
            callback({"iteration": it, "residual": problem.equilibrium_residual(r), "phase": phase, "r": r})
        except StopIteration:
            return True
        return False

    phase1 = _barrier_path if problem.friction else _interior_point
    x, it, stopped = phase1(problem, lap, dual, w, rho, switch, cap, report)
    info["phase1_iterations"] = it
    if stopped is not None:
        return RawSolution(stopped, Status.STOPPED, "newton_amg: stopped by callback", it, info)

    # ---- phase 2: semismooth Newton on the dual
    phi, r, J, _ = dual(x)
    shift = _SHIFT
    status, message = Status.MAX_ITER, f"newton_amg: {cap} iterations without reaching tol {tol:g}"
    previous = np.inf
    while True:
        g, res = problem.residual(r), problem.equilibrium_residual(r)
        if report(it, "newton", r):
            return RawSolution(r, Status.STOPPED, "newton_amg: stopped by callback", it, info)
        if res <= tol:
            status, message = Status.SOLVED, f"newton_amg: residual {res:.2e} <N> after {it} iterations"
            break
        if it >= cap:
            break
        gnorm = float(np.linalg.norm(g))
        # inexact Newton: tighter as the residual falls (superlinear), never tighter than needed for tol
        rtol = float(np.clip((gnorm / previous) ** 2 if np.isfinite(previous) else _NEWTON_RTOL, 1e-10, _NEWTON_RTOL))
        rtol = min(_NEWTON_RTOL, max(rtol, 0.1 * tol * problem.mean_normal(r) / max(gnorm, 1e-300)))
        previous = gnorm
        assert J is not None  # every accepted point of phase 2 carries its Jacobian
        lap.set(J, shift)
        d = lap.solve(-g, rtol)
        t, trial = _line_search(dual, x, d, phi, float(g @ d), 0.0, None, True)
        if trial is None:
            # a singular Newton matrix (DOFs whose contacts all opened): damp it (Levenberg--Marquardt)
            shift *= 1e3
            if shift > 1.0:
                status, message = Status.NUMERICAL_ERROR, f"newton_amg: line search failed at residual {res:.2e} <N>"
                break
            it += 1
            continue
        shift = max(_SHIFT, shift * 1e-3)
        x = x + t * d
        phi, r, J, _ = trial
        it += 1
        info["phase2_iterations"] += 1
    return RawSolution(r, status, message, it, info)


def _line_search(dual: _Dual, x: NDArray[np.float64], d: NDArray[np.float64], phi: float, slope: float,
                 eps: float, start: NDArray[np.float64] | None, jacobian: bool) -> tuple[float, _Trial | None]:
    """Armijo backtracking on the dual along ``d``: the step and the dual at ``x + t d`` (with its Jacobian if
    ``jacobian``), or (0, None) when it fails.

    The round-off of ``Phi`` (a sum over all contacts) is slack: near the solution the decrease falls below what
    double precision resolves (seen at 10^6 contacts, residual 1.5e-6).
    """
    if not (np.isfinite(slope) and slope < 0):
        return 0.0, None
    t = 1.0
    while t >= _T_MIN:
        trial = dual(x + t * d, eps, start, jacobian)
        if trial[0] <= phi + 1e-4 * t * slope + 1e-14 * abs(phi):
            return t, trial
        t *= 0.5
    return 0.0, None


_Report = Callable[[int, str, NDArray[np.float64]], bool]


def _interior_point(problem: StaticProblem, lap: _Laplacian, dual: _Dual, w: NDArray[np.float64],
                    rho: NDArray[np.float64], switch: float, cap: int, report: _Report
                    ) -> tuple[NDArray[np.float64], int, NDArray[np.float64] | None]:
    """Phase 1 without friction (module docstring): the multiplier ``x``, the iterations, and the iterate
    when the callback stopped the solve (else None)."""
    H, F, n = lap.H, problem.F, problem.n_contacts
    r, s, x = np.ones(n) + rho.clip(min=0.0), np.ones(n), np.zeros(problem.n_dof)
    it = 0
    while it < cap:
        mu = float(r @ s) / n
        if report(it, "interior_point", r):
            return x, it, r
        if mu <= switch * float(np.mean(r)) or not np.isfinite(mu):
            break
        rd = w * (r - rho) - lap.HT @ x - s
        rp = H @ r + F
        D = r / (w * r + s)
        lap.set(D)
        dx, dr, ds = _direction(lap, r, s, D, rd, rp, r * s)
        a_p, a_d = _step(r, dr), _step(s, ds)
        sigma = (float((r + a_p * dr) @ (s + a_d * ds)) / n / mu) ** 3
        dx, dr, ds = _direction(lap, r, s, D, rd, rp, r * s + dr * ds - sigma * mu)
        a = 0.995 * min(_step(r, dr), _step(s, ds))
        r, s, x = r + a * dr, s + a * ds, x + a * dx
        it += 1
    return x, it, None


def _barrier_path(problem: StaticProblem, lap: _Laplacian, dual: _Dual, w: NDArray[np.float64],
                  rho: NDArray[np.float64], switch: float, cap: int, report: _Report
                  ) -> tuple[NDArray[np.float64], int, NDArray[np.float64] | None]:
    """Phase 1 with friction (module docstring): damped Newton steps on the barrier dual ``Phi_eps``, ``eps``
    divided after each step; returns as :func:`_interior_point`."""
    x, eps = np.zeros(problem.n_dof), EPS_START
    phi, r, J, Y = dual(x, eps)
    it = 0
    while it < cap:
        if report(it, "barrier", r):
            return x, it, r
        g = problem.residual(r)
        target = switch * problem.mean_normal(r)
        if eps <= target and (problem.equilibrium_residual(r) <= BARRIER_RESIDUAL or eps <= 1e-4 * target):
            break
        assert J is not None  # asked for at every new eps
        lap.set(J)
        d = lap.solve(-g, _PHASE1_RTOL)
        # the Jacobian is needed at the next eps only: the line search evaluates points
        t, trial = _line_search(dual, x, d, phi, float(g @ d), eps, Y, False)
        if trial is None:
            break
        x, Y = x + t * d, trial[3]
        eps *= EPS_FULL if t == 1.0 else EPS_DAMPED
        phi, r, J, Y = dual(x, eps, Y)
        it += 1
        if not np.isfinite(phi):  # diverging (no static solution): phase 2 ends in a status
            break
    return x, it, None


def _direction(lap: _Laplacian, r: NDArray[np.float64], s: NDArray[np.float64], D: NDArray[np.float64],
               rd: NDArray[np.float64], rp: NDArray[np.float64], rc: NDArray[np.float64]
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Interior-point Newton direction ``(dx, dr, ds)`` for the complementarity target ``rc`` (module docstring)."""
    dx = lap.solve(-rp + lap.H @ (D * (rd + rc / r)), _PHASE1_RTOL)
    dr = D * (lap.HT @ dx - rd - rc / r)
    return dx, dr, -(rc + s * dr) / r


def _step(v: NDArray[np.float64], dv: NDArray[np.float64]) -> float:
    """Largest step in (0, 1] keeping ``v + step dv >= 0``."""
    neg = dv < 0
    return min(1.0, float(np.min(-v[neg] / dv[neg]))) if neg.any() else 1.0
