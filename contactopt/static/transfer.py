"""The paper's transfer relaxation (methods ``"transfer"`` and ``"transfer_accel"``).

Formulation
-----------
Radjai, Roux & Moreau (1999), Eq. 6-7, read as in docs/design.md section 3: sweep
over the contacts and replace each normal force by

.. math::  N_a \\leftarrow \\max\\Big(0,\\; N_a - \\frac{H_a^T (H N + F)}{\\|H_a\\|^2}\\Big),

each contact seeing the latest forces (Gauss--Seidel; for two free disks
``||H_a||^2 = 2`` and this is ``N = (N_in - N_out)/2``). It is projected
coordinate descent on the NNLS problem ``min 1/2 ||H r + F||^2, r in K``. With
friction, each contact's update is the exact minimiser of that objective over
its own block ``r_a`` in its Coulomb cone, torques included (the frictional H
has rotation rows): :func:`contactopt.static._kernels.local_cone_qp`. The
residual ``res = H r + F`` is kept up to date incrementally (column ``H_a``
of the CSC matrix) and recomputed exactly at every check.

Only the ``"nnls"`` formulation is solved.

Stopping rules (option ``stop``)
--------------------------------
``"residual"`` (default): contactopt's per-body equilibrium residual
(:meth:`StaticProblem.equilibrium_residual`) <= ``tol``, checked every
``check_every`` sweeps. ``"step"``: the paper's rule, ``max_a ||r_a(new) -
r_a(old)|| / <N> < delta`` over one sweep, with ``delta = tol``. Both
measures of the last iterate are reported in ``info["residual"]`` and
``info["step"]`` (and ``info["history"]``: iteration, residual, step at every
check). A relaxation that stalls (step below ``stall`` <N>) or stagnates above
``tol`` has reached the NNLS minimum: its residual is then tested as an
infeasibility certificate (status ``infeasible`` if it verifies, else
``max_iter``; :func:`contactopt.static.solve.solve_static` decides by residual
and certificate, never by iteration count alone).

Sweep orders (option ``order``)
-------------------------------
``"natural"`` (contact order), ``"reversed"``, ``"random"`` (seeded by
``seed``; with ``reshuffle=True``, the default, a new permutation every
sweep, else one permutation drawn once and reused), ``"coloring"`` (greedy
colouring of the contact graph, two contacts adjacent when they share a DOF
row of H; colours swept one after the other, the contacts of one colour being
independent). Without numba, the frictionless colour sweep is vectorised with
numpy (the other orders then run as plain Python loops: use ``"coloring"``
for large networks).

Accelerated variant (``"transfer_accel"``)
------------------------------------------
Anderson acceleration (type II, memory ``memory``, default 3) of the map
``G`` made of ``mix_every`` Gauss--Seidel sweeps (default 2): with ``f_k = G(r_k) - r_k`` and the differences of the last
iterates, ``gamma = argmin ||f_k - dF gamma||`` and the candidate
``P_K(G(r_k) - dG gamma)`` is taken when it lowers ``||H r + F||`` below that
of ``G(r_k)`` (else ``G(r_k)``): every iterate decreases the NNLS objective.

Anderson mixing on pairs of sweeps with memory 3 was kept among projected
SOR, APGD, a Gauss--Seidel + CG hybrid and other Anderson variants, measured
on the Fig. 8 network (docs/static.md, "Measured alternatives").

Which admissible forces
-----------------------
On a hyperstatic network the relaxation returns the limit of its iterates
from the start (option ``initial``, default zero forces) in the sweep order:
one member of the admissible set, not a named selection; it changes with
the start and the order (:func:`contactopt.static.spread.transfer_spread`).
Use ``formulation="min_norm"`` or ``"min_compliance"`` for force statistics.

References
----------
Radjai, Roux & Moreau, Chaos 9, 544 (1999), doi:10.1063/1.166428.
Walker & Ni, SIAM J. Numer. Anal. 49, 1715 (2011), doi:10.1137/10078356X
(Anderson acceleration).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..errors import OptionError
from . import _kernels
from .certify import check_certificate
from .problem import StaticProblem
from .result import RawSolution, StaticResult, Status

__all__ = ["OPTIONS", "DEFAULTS", "MAX_ITER", "ITERATES", "unsupported", "solve", "contact_coloring", "sweep_order"]

ITERATES = True
"""The callback is called after every sweep (see :func:`contactopt.static.solve.solve_static`)."""

MAX_ITER = 100_000
"""Default cap on sweeps."""

OPTIONS = {
    "initial": "initial forces: 'zeros' (default), an (n_c, m) array in newtons, or a StaticResult",
    "order": "sweep order: 'natural' (default), 'reversed', 'random', 'coloring'",
    "seed": "seed of the 'random' order (default 0)",
    "reshuffle": "'random' order: new permutation every sweep (True, default) or one fixed permutation",
    "stop": "stopping rule: 'residual' (default; per-body residual <= tol) or 'step' (paper: max step < tol <N>)",
    "check_every": "sweeps between checks of the stopping rule (default 10; every sweep with a callback)",
    "stall": "a step below stall * <N> ends the run as stalled (default 1e-13)",
    "kernel": "sweep kernels: 'auto' (numba when installed, default), 'numba' or 'python'",
    "memory": "transfer_accel: Anderson memory (default 3)",
    "mix_every": "transfer_accel: Gauss-Seidel sweeps per Anderson step (default 2)",
}

DEFAULTS: dict[str, Any] = {
    "initial": "zeros", "order": "natural", "seed": 0, "reshuffle": True, "stop": "residual",
    "check_every": 10, "stall": 1e-13, "kernel": "auto", "memory": 3, "mix_every": 2,
}

_ORDERS = ("natural", "reversed", "random", "coloring")


def unsupported(problem: StaticProblem, formulation: str, method: str) -> str | None:
    """The transfer relaxation solves the NNLS formulation only."""
    if formulation != "nnls":
        return (f"the transfer relaxation minimises ||H r + F||^2 (formulation 'nnls'); "
                f"it cannot solve {formulation!r}")
    return None


# ----------------------------------------------------------------- options
def _options(options: dict[str, Any], method: str) -> dict[str, Any]:
    opts = {**DEFAULTS, **{k: v for k, v in options.items() if k in DEFAULTS}}
    if opts["order"] not in _ORDERS:
        raise OptionError(f"transfer: option 'order' must be one of {', '.join(_ORDERS)}, got {opts['order']!r}")
    if opts["stop"] not in ("residual", "step"):
        raise OptionError(f"transfer: option 'stop' must be 'residual' or 'step', got {opts['stop']!r}")
    for key in ("check_every", "memory", "mix_every"):
        val = opts[key]
        if isinstance(val, bool) or not isinstance(val, (int, np.integer)) or val < 1:
            raise OptionError(f"transfer: option {key!r} must be a positive integer, got {val!r}")
    if isinstance(opts["seed"], bool) or not isinstance(opts["seed"], (int, np.integer)):
        raise OptionError(f"transfer: option 'seed' must be an integer, got {opts['seed']!r}")
    if not isinstance(opts["reshuffle"], (bool, np.bool_)):
        raise OptionError(f"transfer: option 'reshuffle' must be True or False, got {opts['reshuffle']!r}")
    if not (isinstance(opts["stall"], (int, float)) and opts["stall"] >= 0):
        raise OptionError(f"transfer: option 'stall' must be a number >= 0, got {opts['stall']!r}")
    for key in ("memory", "mix_every"):
        if key in options and method != "transfer_accel":
            raise OptionError(f"transfer: option {key!r} applies to method 'transfer_accel' only")
    return opts


def _initial(problem: StaticProblem, initial: Any) -> NDArray[np.float64]:
    """Scaled initial reactions (n_c*m,), projected on the cones."""
    n_c, m = problem.n_contacts, problem.m
    if isinstance(initial, str):
        if initial != "zeros":
            raise OptionError(f"transfer: option 'initial' must be 'zeros', an (n_c, m) array or a StaticResult, "
                              f"got {initial!r}")
        return np.zeros(n_c * m)
    arr = initial.r if isinstance(initial, StaticResult) else initial
    try:
        R = np.asarray(arr, dtype=float)
    except (TypeError, ValueError) as exc:
        raise OptionError(f"transfer: option 'initial' is not a numeric array ({exc})") from None
    if R.ndim == 1 and m == 1:
        R = R[:, None]
    if R.ndim != 2 or R.shape[0] != n_c:
        raise OptionError(f"transfer: option 'initial' must have shape ({n_c}, {m}) (one row per contact), "
                          f"got {R.shape}")
    if R.shape[1] < m:  # a frictionless result as the start of a frictional solve
        R = np.hstack([R, np.zeros((n_c, m - R.shape[1]))])
    R = R[:, :m]
    if not np.all(np.isfinite(R)):
        bad = int(np.flatnonzero(~np.all(np.isfinite(R), axis=1))[0])
        raise OptionError(f"transfer: option 'initial' has a non-finite force at contact {bad}")
    return problem.project_cone(R.ravel() / problem.f_ref)


# ----------------------------------------------------------------- colouring
def contact_coloring(problem: StaticProblem, kernel: str = "auto") -> NDArray[np.int64]:
    """Greedy colouring of the contact graph: contacts sharing a DOF row of H differ.

    Parameters
    ----------
    problem : StaticProblem
    kernel : str
        ``"auto"``, ``"numba"`` or ``"python"``.

    Returns
    -------
    (n_c,) ndarray of int
        Colour of every contact, 0, 1, ... Contacts of one colour have
        disjoint supports in H, so their transfer updates are independent.
    """
    n_c, m = problem.n_contacts, problem.m
    pattern = abs(problem.H).tocsc()
    if m > 1:
        gather = sp.csr_matrix((np.ones(n_c * m), (np.arange(n_c * m), np.repeat(np.arange(n_c), m))),
                               shape=(n_c * m, n_c))
        pattern = (pattern @ gather).tocsc()
    pattern.data[:] = 1.0
    adj = (pattern.T @ pattern).tocsr()
    adj.sort_indices()
    return _kernels.kernels(kernel).greedy_coloring(adj.indptr.astype(np.int64), adj.indices.astype(np.int64), n_c)


def sweep_order(problem: StaticProblem, order: str = "natural", seed: int = 0,
                kernel: str = "auto") -> NDArray[np.int64]:
    """The contact permutation of one sweep (``"random"``: one draw from ``seed``)."""
    n_c = problem.n_contacts
    if order == "natural":
        return np.arange(n_c, dtype=np.int64)
    if order == "reversed":
        return np.arange(n_c - 1, -1, -1, dtype=np.int64)
    if order == "random":
        return np.random.default_rng(seed).permutation(n_c).astype(np.int64)
    if order == "coloring":
        return np.argsort(contact_coloring(problem, kernel), kind="stable").astype(np.int64)
    raise OptionError(f"transfer: order must be one of {', '.join(_ORDERS)}, got {order!r}")


# ----------------------------------------------------------------- sweeper
@dataclass(eq=False)
class _Sweeper:
    """One Gauss--Seidel sweep in place on (r, res); returns the max block step."""

    problem: StaticProblem
    kern: _kernels.Kernels
    order: str
    seed: int
    reshuffle: bool

    def __post_init__(self) -> None:
        p = self.problem
        Hc = p.H.tocsc()
        Hc.sort_indices()
        self.indptr = Hc.indptr.astype(np.int64)
        self.indices = Hc.indices.astype(np.int64)
        self.data = np.ascontiguousarray(Hc.data, dtype=float)
        self.cn2 = np.ascontiguousarray(p.col_norm2, dtype=float)
        m = p.m
        self.mu = np.ascontiguousarray(p.mu, dtype=float)
        if m > 1:
            W = np.empty((p.n_contacts, m, m))
            for a in range(m):
                for b in range(a, m):
                    w = np.asarray(Hc[:, a::m].multiply(Hc[:, b::m]).sum(axis=0)).ravel()
                    W[:, a, b] = W[:, b, a] = w
            self.W = W
        self.rng = np.random.default_rng(self.seed)
        self.colors: NDArray[np.int64] | None = None
        if self.order == "coloring":
            self.colors = contact_coloring(p, self._kernel_name)
            self.perm = np.argsort(self.colors, kind="stable").astype(np.int64)
        elif self.order == "random":
            self.perm = self.rng.permutation(p.n_contacts).astype(np.int64)
        else:
            self.perm = sweep_order(p, self.order)
        self.blocks: list[tuple[NDArray[np.int64], sp.csc_matrix, sp.csr_matrix]] | None = None
        if self.colors is not None and m == 1 and not self.kern.compiled:
            self.blocks = []
            for c in range(int(self.colors.max(initial=-1)) + 1):
                idx = np.flatnonzero(self.colors == c)
                sub = Hc[:, idx].tocsc()
                self.blocks.append((idx, sub, sub.T.tocsr()))

    @property
    def _kernel_name(self) -> str:
        return "numba" if self.kern.compiled else "python"

    @property
    def n_colors(self) -> int | None:
        return None if self.colors is None else int(self.colors.max(initial=-1)) + 1

    def __call__(self, r: NDArray[np.float64], res: NDArray[np.float64]) -> float:
        if self.order == "random" and self.reshuffle:
            self.perm = self.rng.permutation(self.problem.n_contacts).astype(np.int64)
        if self.blocks is not None:
            return self._color_numpy(r, res)
        if self.problem.m == 1:
            return float(self.kern.sweep_normal(self.indptr, self.indices, self.data, self.cn2, self.perm,
                                                r, res))
        return float(self.kern.sweep_block(self.indptr, self.indices, self.data, self.W, self.mu, self.perm,
                                           r, res))

    def _color_numpy(self, r: NDArray[np.float64], res: NDArray[np.float64]) -> float:
        """Frictionless colour-by-colour sweep, vectorised within each colour."""
        assert self.blocks is not None
        step = 0.0
        for idx, sub, subT in self.blocks:
            d = self.cn2[idx]
            g = subT @ res
            old = r[idx]
            new = np.where(d > 0, np.maximum(0.0, old - g / np.where(d > 0, d, 1.0)), old)
            dr = new - old
            res += sub @ dr
            r[idx] = new
            step = max(step, float(np.abs(dr).max(initial=0.0)))
        return step


# ----------------------------------------------------------------- measures
class _Measure:
    """Per-body residual of a maintained ``res``, identical to StaticProblem.equilibrium_residual."""

    def __init__(self, problem: StaticProblem) -> None:
        self.problem = problem
        _, self.inv = np.unique(problem.group, return_inverse=True)
        self.n_groups = int(self.inv.max(initial=-1)) + 1

    def residual(self, r: NDArray[np.float64], res: NDArray[np.float64]) -> float:
        if res.size == 0:
            return 0.0
        worst = float(np.sqrt(np.bincount(self.inv, weights=res * res, minlength=self.n_groups)).max())
        return worst / self.problem.mean_normal(r)


def _sqnorm(x: NDArray[np.float64]) -> float:
    # einsum, not BLAS ddot: immune to BLAS thread oversubscription in the hot loop
    return float(np.einsum("i,i->", x, x))


class _Anderson:
    """Type-II Anderson mixing of the sweep map (memory m).

    Keeps the last m differences of the sweep outputs ``dG`` and of the
    fixed-point residuals ``dF`` in circular buffers, and their Gram matrix
    incrementally (2 m + 1 inner products per iteration, einsum rather than
    BLAS so that the hot loop does not depend on BLAS threading).
    """

    def __init__(self, memory: int, n: int) -> None:
        self.memory = memory
        self.dG = np.zeros((memory, n))
        self.dF = np.zeros((memory, n))
        self.gram = np.zeros((memory, memory))
        self.count = 0  # differences stored
        self.head = 0  # slot of the next difference
        self.g_prev: NDArray[np.float64] | None = None
        self.f_prev: NDArray[np.float64] | None = None
        self.accepted = 0

    def candidate(self, x: NDArray[np.float64], g: NDArray[np.float64]) -> NDArray[np.float64] | None:
        """Record ``g = G(x)``; the mixed point (before projection), or None without history."""
        f = g - x
        if self.g_prev is None or self.f_prev is None:
            self.g_prev, self.f_prev = g.copy(), f
            return None
        s = self.head
        np.subtract(g, self.g_prev, out=self.dG[s])
        np.subtract(f, self.f_prev, out=self.dF[s])
        self.g_prev, self.f_prev = g.copy(), f
        self.head = (s + 1) % self.memory
        self.count = min(self.count + 1, self.memory)
        k = self.count
        dots = np.einsum("ij,j->i", self.dF[:k], self.dF[s])
        self.gram[s, :k] = dots
        self.gram[:k, s] = dots
        rhs = np.einsum("ij,j->i", self.dF[:k], f)
        G = self.gram[:k, :k]
        reg = 1e-12 * max(float(np.trace(G)), 1e-300)
        try:
            gamma = np.linalg.solve(G + reg * np.eye(k), rhs)
        except np.linalg.LinAlgError:
            return None
        return g - np.einsum("i,ij->j", gamma, self.dG[:k])


# ----------------------------------------------------------------- solve
def solve(
    problem: StaticProblem,
    formulation: str,
    method: str,
    tol: float,
    max_iter: int | None,
    callback: Callable[[dict[str, Any]], None] | None,
    options: dict[str, Any],
) -> RawSolution:
    """Run the transfer relaxation (module docstring) on the scaled problem.

    Returns
    -------
    RawSolution
        Scaled reactions; status ``solved`` when the stopping rule is met,
        ``infeasible`` when the stalled residual verifies as a certificate,
        ``max_iter`` otherwise, ``stopped`` on a callback's StopIteration or
        KeyboardInterrupt. ``info``: ``residual``, ``step`` (both relative to
        <N>), ``stop``, ``order``, ``kernel``, ``history`` (arrays of
        iteration, residual, step at each check), ``n_colors`` (order
        ``coloring``), ``accepted`` (transfer_accel: Anderson steps taken),
        ``certificate`` (when infeasible).
    """
    opts = _options(options, method)
    kern = _kernels.kernels(opts["kernel"])
    n_sweeps = MAX_ITER if max_iter is None else int(max_iter)
    r = _initial(problem, opts["initial"])
    res = problem.residual(r)
    sweeper = _Sweeper(problem, kern, opts["order"], int(opts["seed"]), bool(opts["reshuffle"]))
    measure = _Measure(problem)
    accel = _Anderson(int(opts["memory"]), r.size) if method == "transfer_accel" else None
    every = 1 if callback is not None else int(opts["check_every"])
    mix = int(opts["mix_every"])
    stall = float(opts["stall"])
    hist_it: list[int] = []
    hist_res: list[float] = []
    hist_step: list[float] = []
    info: dict[str, Any] = {"stop": opts["stop"], "order": opts["order"],
                            "kernel": "numba" if kern.compiled else "python"}
    if sweeper.n_colors is not None:
        info["n_colors"] = sweeper.n_colors

    def finish(status: Status, message: str, it: int, resid: float, step: float) -> RawSolution:
        info.update(residual=resid, step=step, sweeps=it,
                    history={"iteration": np.array(hist_it), "residual": np.array(hist_res),
                             "step": np.array(hist_step)})
        if accel is not None:
            info["accepted"] = accel.accepted
        return RawSolution(r, status, message, it, info)

    it = 0
    step_rel = np.inf
    resid = measure.residual(r, res)
    last_check = np.inf
    t0 = time.perf_counter()
    try:
        while it < n_sweeps:
            step = 0.0
            stop_at = min(it + every, n_sweeps)
            while it < stop_at:
                if accel is None:
                    step = sweeper(r, res)
                    it += 1
                else:
                    k = min(mix, n_sweeps - it)
                    step = _accel_step(problem, sweeper, accel, r, res, k)
                    it += k
                if callback is not None:
                    resid = measure.residual(r, res)
                    callback({"iteration": it, "residual": resid, "step": step / problem.mean_normal(r),
                              "r": r.copy()})
            res[:] = problem.residual(r)  # exact, removes incremental round-off
            resid = measure.residual(r, res)
            step_rel = step / problem.mean_normal(r)
            hist_it.append(it)
            hist_res.append(resid)
            hist_step.append(step_rel)
            if opts["stop"] == "residual" and resid <= tol:
                return finish(Status.SOLVED, f"residual {resid:.2e} <N> <= tol after {it} sweeps", it, resid,
                              step_rel)
            if opts["stop"] == "step" and step_rel < tol:
                return finish(Status.SOLVED, f"step {step_rel:.2e} <N> < delta = {tol:g} after {it} sweeps "
                              f"(residual {resid:.2e} <N>)", it, resid, step_rel)
            stalled = step_rel <= stall
            if resid > tol and (stalled or resid > 0.999 * last_check):
                mech = check_certificate(problem, res)
                if mech is not None:
                    info["certificate"] = res.copy()
                    return finish(Status.INFEASIBLE, f"the relaxation stalled at residual {resid:.2e} <N>, "
                                  f"which is a verified mechanism (load power {mech.work:.3g})", it, resid,
                                  step_rel)
                if stalled:
                    return finish(Status.MAX_ITER, f"stalled: step {step_rel:.2e} <N> with residual {resid:.2e} "
                                  f"<N> above tol {tol:g} after {it} sweeps", it, resid, step_rel)
            last_check = resid
    except StopIteration:
        return finish(Status.STOPPED, f"stopped by callback after {it} sweeps", it, measure.residual(r, res),
                      step_rel)
    except KeyboardInterrupt:
        res[:] = problem.residual(r)
        return finish(Status.STOPPED, f"interrupted after {it} sweeps ({time.perf_counter() - t0:.3g} s)", it,
                      measure.residual(r, res), step_rel)
    return finish(Status.MAX_ITER, f"{it} sweeps without meeting the {opts['stop']} rule "
                  f"(residual {resid:.2e} <N>, step {step_rel:.2e} <N>, tol {tol:g})", it, resid, step_rel)


def _accel_step(problem: StaticProblem, sweeper: _Sweeper, accel: _Anderson, r: NDArray[np.float64],
                res: NDArray[np.float64], sweeps: int) -> float:
    """One Anderson-mixed step of ``sweeps`` Gauss-Seidel sweeps, in place;
    returns the max block change."""
    x = r.copy()
    for _ in range(sweeps):
        sweeper(r, res)  # r, res <- G(x), H G(x) + F
    cand = accel.candidate(x, r)
    if cand is not None:
        cand = np.maximum(cand, 0.0) if problem.m == 1 else problem.project_cone(cand)
        rc = problem.residual(cand)
        if _sqnorm(rc) < _sqnorm(res):
            r[:] = cand
            res[:] = rc
            accel.accepted += 1
    d = r - x
    if problem.m == 1:
        return float(np.abs(d).max(initial=0.0))
    d2 = (d * d).reshape(-1, problem.m).sum(axis=1)
    return float(np.sqrt(d2.max(initial=0.0)))
