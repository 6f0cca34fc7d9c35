"""Per-contact force bounds: the range of each normal force over all static solutions.

Formulation
-----------
For every selected contact ``a``

.. math::

    lo_a = \\min r_{a,n}, \\qquad hi_a = \\max r_{a,n}
    \\qquad \\text{s.t.}\\quad H r + F = 0,\\; r_b \\in K_b \\;\\forall b,

an LP for polyhedral cones (frictionless, 2D Coulomb) and a second-order cone
program for 3D Coulomb cones (docs/design.md section 3, "bounds"). The feasible set
is the same for every contact; only the objective changes.

Methods
-------
``"highs"`` (polyhedral cones): one HiGHS model through ``highspy``, built
once; each bound changes two cost coefficients (``changeColsCost``) and
re-runs the primal simplex from the previous optimal basis (a warm start: the
new objective leaves the basis primal feasible). ``"clarabel"`` (every cone,
the default for 3D): one Clarabel solver, the objective replaced by
``update(q=...)`` so that the KKT structure and its symbolic factorisation are
reused (interior-point iterates cannot be warm-started). ``"auto"``: HiGHS
for polyhedral cones up to ``HIGHS_AUTO_LIMIT`` unknowns, Clarabel otherwise
(on large lattices each new objective costs HiGHS thousands of primal pivots;
docs/static.md, "Measured alternatives").

Shortcuts (the fast path): only the contacts in ``contacts`` are solved for;
every solution is a feasible point, so a contact whose normal force is 0
(below :data:`ZERO_TOL` for HiGHS, :data:`CLARABEL_ZERO_TOL` for Clarabel)
at any solution found so far has ``lo = 0`` without its own minimisation.
Before the per-contact solves, zero lower bounds are sought in groups: ``min
sum_{a in S} r_a,n`` over the contacts ``S`` not yet known to reach zero;
every contact at zero in its optimum has ``lo = 0``, and the group LP is
repeated on the rest while it finds new ones (one LP usually settles all the
contacts that can carry no force, which the per-contact minimisations of an
interior-point method never showed). When a maximisation is unbounded
HiGHS's primal ray ``d`` (``H d = 0``, ``d in K``) is a self-stress, and every
contact with ``d_n > 0`` has ``hi = inf`` at once.

Progress and interruption: ``progress=True`` prints a line on stderr about
every :data:`PROGRESS_EVERY` seconds, a callable receives a dict after every
contact; Ctrl-C returns the bounds completed so far (``report.interrupted``).

Unbounded and infeasible sets
-----------------------------
Fixed walls on opposite sides admit a compressive self-stress of any size:
the maximisation is unbounded, ``hi = inf``, listed in
:attr:`BoundsReport.unbounded` -- a result, not a failure. When no static
solution exists the bounds are undefined: ``lo = hi = nan``, the report's
status is infeasible, and a :class:`RuntimeWarning` says so (use
:func:`contactopt.solve_static` for the mechanism).
"""

from __future__ import annotations

import sys
import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from ..errors import OptionError
from ..network import ContactNetwork
from ..structure import _quiet_fd
from .cones import is_polyhedral, linear_rows
from .problem import StaticProblem, static_problem
from .result import Status

__all__ = ["force_bounds", "ForceBounds", "BoundsReport", "BOUND_METHODS"]

BOUND_METHODS = ("auto", "highs", "clarabel")
HIGHS_AUTO_LIMIT = 2000
"""Largest number of unknowns (n_c * m) for which ``method="auto"`` picks HiGHS."""

PROGRESS_EVERY = 2.0
"""Seconds between the progress lines of ``force_bounds(..., progress=True)``."""

ZERO_TOL = 1e-9
"""A normal force below ``ZERO_TOL`` (scaled units, i.e. times the load unit)
counts as zero for the ``lo = 0`` shortcut and for the ensemble's fixed
contacts."""

CLARABEL_ZERO_TOL = 1e-6
"""The same for Clarabel's interior-point solutions, which are never exactly
zero: a contact whose normal force is below it (scaled units) in one of them
gets ``lo = 0``, the true bound lying in ``[0, CLARABEL_ZERO_TOL]`` times the
load unit."""


@dataclass(eq=False)
class BoundsReport:
    """How the bounds were obtained.

    Attributes
    ----------
    status : Status
        ``solved``, ``infeasible`` (no static solution: bounds are nan),
        ``numerical_error``/``max_iter`` when a solve failed (those contacts are
        nan, listed in :attr:`failed`), or ``stopped`` (interrupted).
    message : str
    method : str
        ``"highs"`` or ``"clarabel"``.
    contacts : ndarray of int
        Contacts whose bounds were computed (the others are nan).
    unbounded : (n_c,) bool
        ``hi = inf``: a compressive self-stress loads the contact.
    failed : ndarray of int
        Contacts where a solve ended without an answer.
    n_solves : int
        LPs/SOCPs actually solved: the feasibility solve, the group
        zero-lower-bound LPs and the per-contact ones (shortcuts excluded).
    n_shortcuts : int
        Bounds obtained without a solve (``lo = 0`` from a previous solution,
        ``hi = inf`` from a ray).
    iterations : int
        Simplex or interior-point iterations, summed.
    build_time, solve_time : float
        Seconds.
    f_ref : float
        Force unit of the scaled problem (N).
    solutions : dict
        When asked for (``keep_solutions=True``): ``(contact, "min"|"max") ->``
        the bound-achieving reactions (n_c, m) in newtons.
    friction : bool
        Whether the admissible set has Coulomb cones.
    friction_source : str or None
        Where the friction coefficients came from (None when frictionless).
    interrupted : bool
        The computation was stopped by Ctrl-C (KeyboardInterrupt); the bounds
        of the contacts not in :attr:`done` are nan and ``status`` is ``stopped``.
    done : ndarray of int
        Contacts whose two bounds were completed.
    """

    status: Status
    message: str
    method: str
    contacts: NDArray[np.int64]
    unbounded: NDArray[np.bool_]
    failed: NDArray[np.int64]
    n_solves: int
    n_shortcuts: int
    iterations: int
    build_time: float
    solve_time: float
    f_ref: float
    solutions: dict[tuple[int, str], NDArray[np.float64]] = field(default_factory=dict)
    friction: bool = False
    friction_source: str | None = None
    interrupted: bool = False
    done: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __str__(self) -> str:
        return (f"force bounds ({self.method}): {self.status.value}; {self.contacts.size} contacts, "
                f"{int(self.unbounded.sum())} unbounded above, {self.n_solves} solves + {self.n_shortcuts} "
                f"shortcuts in {self.solve_time:.3g} s")


class ForceBounds(tuple):  # type: ignore[type-arg]
    """``(lo, hi)`` normal-force bounds in newtons, with the :class:`BoundsReport` as ``.report``.

    Unpacks as a pair: ``lo, hi = force_bounds(net)``.
    """

    report: BoundsReport

    def __new__(cls, lo: NDArray[np.float64], hi: NDArray[np.float64], report: BoundsReport) -> ForceBounds:
        obj = super().__new__(cls, (lo, hi))
        obj.report = report
        return obj

    @property
    def lo(self) -> NDArray[np.float64]:
        return self[0]  # type: ignore[no-any-return]

    @property
    def hi(self) -> NDArray[np.float64]:
        return self[1]  # type: ignore[no-any-return]


class _HighsBounds:
    """One warm-started HiGHS LP over the admissible set (module docstring)."""

    def __init__(self, problem: StaticProblem, tol: float) -> None:
        import highspy

        self.hs = highspy
        n_c, m = problem.n_contacts, problem.m
        n = n_c * m
        H = problem.H
        rows = [H]
        lo_r = [-problem.F]
        hi_r = [-problem.F]
        if m == 2:
            G = linear_rows(problem)[n_c:]
            rows.append(G)
            lo_r.append(np.zeros(G.shape[0]))
            hi_r.append(np.full(G.shape[0], np.inf))
        A = sp.vstack(rows, format="csc")
        lp = highspy.HighsLp()
        lp.num_col_ = n
        lp.num_row_ = A.shape[0]
        lp.col_cost_ = np.zeros(n)
        col_lo = np.full(n, -np.inf)
        col_lo[::m] = 0.0
        lp.col_lower_ = col_lo
        lp.col_upper_ = np.full(n, np.inf)
        lp.row_lower_ = np.concatenate(lo_r)
        lp.row_upper_ = np.concatenate(hi_r)
        lp.a_matrix_.format_ = highspy.MatrixFormat.kColwise
        lp.a_matrix_.start_ = A.indptr.astype(np.int32)
        lp.a_matrix_.index_ = A.indices.astype(np.int32)
        lp.a_matrix_.value_ = A.data.astype(float)
        with _quiet_fd():  # highspy prints its banner on stdout before any option is set
            h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("primal_feasibility_tolerance", tol)
        h.setOptionValue("dual_feasibility_tolerance", tol)
        # a new objective leaves the last optimal basis primal feasible: primal simplex restarts from it
        h.setOptionValue("simplex_strategy", 4)
        # presolve called feasible networks with dependent equilibrium rows infeasible (highs_ docstring)
        h.setOptionValue("presolve", "off")
        h.passModel(lp)
        self.h = h
        self.n = n
        self.zero_tol = ZERO_TOL
        self.last = np.zeros(0, dtype=np.int32)

    def run(self, cols: NDArray[np.int64], sign: float) -> tuple[str, NDArray[np.float64] | None, float, int]:
        """Minimise ``sign * sum(r[cols])`` (no columns: zero objective).

        Returns (``"optimal"|"unbounded"|"infeasible"|"failed"``, solution,
        objective, simplex iterations).
        """
        new = np.asarray(cols, dtype=np.int32)
        old = np.setdiff1d(self.last, new)
        idx = np.concatenate([old, new]).astype(np.int32)
        val = np.concatenate([np.zeros(old.size), np.full(new.size, sign)])
        if idx.size:
            self.h.changeColsCost(int(idx.size), idx, val)
        self.last = new
        self.h.run()
        st = self.h.getModelStatus()
        MS = self.hs.HighsModelStatus
        iters = int(self.h.getInfo().simplex_iteration_count)
        if st == MS.kOptimal:
            x = np.asarray(self.h.getSolution().col_value, dtype=float)
            return "optimal", x, float(sign * x[new].sum()), iters
        if st == MS.kUnbounded:
            return "unbounded", self.ray(), np.inf, iters
        if st == MS.kInfeasible:
            return "infeasible", None, np.nan, iters
        if st == MS.kUnboundedOrInfeasible and new.size:
            return "unbounded", None, np.inf, iters
        return "failed", None, np.nan, iters

    def ray(self) -> NDArray[np.float64] | None:
        _, has_ray, d = self.h.getPrimalRay()  # type: ignore[attr-defined]
        return np.asarray(d, dtype=float) if has_ray else None


class _ClarabelBounds:
    """One Clarabel SOCP over the admissible set, the objective swapped by ``update(q=...)``."""

    _OK = {"Solved", "AlmostSolved"}

    def __init__(self, problem: StaticProblem, tol: float) -> None:
        import clarabel

        from . import clarabel_

        self.cl = clarabel
        P, _, A, b, cones, _ = clarabel_._assemble(problem, "feasibility", {})
        self.n = problem.n_contacts * problem.m
        self.P, self.A, self.b, self.cones = P, A, b, cones
        st = clarabel_._settings(max(tol, 1e-10) * 100, None, {})
        st.presolve_enable = False
        self.settings = st
        self.zero_tol = CLARABEL_ZERO_TOL
        self.solver: Any = None

    def run(self, cols: NDArray[np.int64], sign: float) -> tuple[str, NDArray[np.float64] | None, float, int]:
        """Minimise ``sign * sum(r[cols])`` (as :meth:`_HighsBounds.run`)."""
        q = np.zeros(self.n)
        q[cols] = sign
        if self.solver is None:
            self.solver = self.cl.DefaultSolver(self.P, q, self.A, self.b, self.cones, self.settings)
        else:
            self.solver.update(q=q)
        sol = self.solver.solve()
        name = str(sol.status).split(".")[-1]
        iters = int(sol.iterations)
        if name in self._OK:
            x = np.asarray(sol.x, dtype=float)
            return "optimal", x, float(sign * x[cols].sum()), iters
        if name in ("DualInfeasible", "AlmostDualInfeasible"):
            return "unbounded", np.asarray(sol.x, dtype=float), np.inf, iters
        if name in ("PrimalInfeasible", "AlmostPrimalInfeasible"):
            return "infeasible", None, np.nan, iters
        return "failed", None, np.nan, iters

    def ray(self) -> NDArray[np.float64] | None:
        return None


def force_bounds(
    network: ContactNetwork | StaticProblem,
    contacts: ArrayLike | None = None,
    friction: bool | None = None,
    method: str = "auto",
    tol: float = 1e-7,
    keep_solutions: bool = False,
    progress: bool | Callable[[dict[str, Any]], None] = False,
) -> ForceBounds:
    """Min and max of every normal force over the admissible static solutions.

    Parameters
    ----------
    network : ContactNetwork or StaticProblem
        The network with its loads, or a prebuilt problem (which fixes ``friction``).
    contacts : array_like of int or bool mask, optional
        Contacts to bound (default all); the others are nan.
    friction : bool or None
        None (default): as the network says, Coulomb cones when its ``mu > 0``
        came from a source, frictionless otherwise
        (:func:`contactopt.static.problem.static_problem`); True on a network
        without a friction coefficient raises :class:`OptionError`. A prebuilt
        problem fixes it. Frictional: an LP in 2D, an SOCP in 3D.
    method : {"auto", "highs", "clarabel"}
        See the module docstring; ``"highs"`` needs polyhedral cones.
    tol : float
        Solver feasibility tolerance in scaled units (HiGHS primal/dual
        feasibility tolerance, default HiGHS's own 1e-7; 1e-9 made HiGHS call
        a feasible random network infeasible. Clarabel's gap and feasibility
        tolerances are ``min(1e-8, tol)``).
    keep_solutions : bool
        Keep every bound-achieving solution in ``report.solutions``.
    progress : bool or callable
        ``True``: a line on stderr about every :data:`PROGRESS_EVERY` seconds
        (contacts done / total, elapsed, estimated remaining). A callable is
        called after every contact (and after each zero-lower-bound LP) with a
        dict: ``done`` (contacts whose bounds are complete), ``total``,
        ``elapsed`` (s), ``remaining`` (estimated s, or None before the first
        contact), ``n_solves``.

    Returns
    -------
    ForceBounds
        ``(lo, hi)``, two (n_c,) arrays in newtons; ``hi = inf`` where a
        compressive self-stress makes the force unbounded, nan for contacts not
        asked for (and everywhere when no static solution exists). The
        :class:`BoundsReport` is ``.report``.

    Raises
    ------
    OptionError
        Unknown method, HiGHS with 3D cones, a contact index out of range,
        ``progress`` neither a bool nor a callable, or ``friction=True`` on a
        network without a friction coefficient.

    Notes
    -----
    .. math::  lo_a = \\min r_{a,n},\\; hi_a = \\max r_{a,n}
               \\quad\\text{s.t.}\\quad H r + F = 0,\\; r \\in K.

    Ctrl-C (KeyboardInterrupt) during the solves ends the computation cleanly:
    the bounds of the contacts completed so far are returned, the others are
    nan, ``report.interrupted`` is True, ``report.status`` is ``stopped`` and
    ``report.done`` lists the completed contacts. The solvers do not poll for
    signals, so the interrupt takes effect when the LP/SOCP under way returns.

    Examples
    --------
    >>> from contactopt.library import disk_in_corner, disk_four_walls
    >>> lo, hi = force_bounds(disk_in_corner(), friction=False)
    >>> bool(abs(lo[0] - 2 ** -0.5) < 1e-9 and abs(hi[0] - 2 ** -0.5) < 1e-9)
    True
    >>> lo, hi = force_bounds(disk_four_walls(), friction=False)   # fixed walls on opposite sides
    >>> hi.tolist()
    [inf, inf, inf, inf]
    """
    if method not in BOUND_METHODS:
        raise OptionError(f"force_bounds: unknown method {method!r}; available: {', '.join(BOUND_METHODS)}")
    if not (isinstance(progress, bool) or callable(progress)):
        raise OptionError(f"force_bounds: progress must be True, False or a callable taking a dict, got {progress!r}")
    t0 = time.perf_counter()
    problem = static_problem(network, friction, "force_bounds")
    n_c, m = problem.n_contacts, problem.m
    if method == "auto":
        method = "highs" if is_polyhedral(problem) and n_c * m <= HIGHS_AUTO_LIMIT else "clarabel"
    if method == "highs" and not is_polyhedral(problem):
        raise OptionError("force_bounds: method 'highs' solves LPs; 3D Coulomb cones need method 'clarabel'")
    sel = _contacts(contacts, n_c)
    engine: _HighsBounds | _ClarabelBounds = (
        _HighsBounds(problem, tol) if method == "highs" else _ClarabelBounds(problem, tol))
    build = time.perf_counter() - t0
    t1 = time.perf_counter()
    lo = np.full(n_c, np.nan)
    hi = np.full(n_c, np.nan)
    unbounded = np.zeros(n_c, dtype=bool)
    seen_zero = np.zeros(n_c, dtype=bool)
    failed: list[int] = []
    done: list[int] = []
    solutions: dict[tuple[int, str], NDArray[np.float64]] = {}
    counts = {"solves": 0, "shortcuts": 0, "iterations": 0}
    report_progress = _Progress(progress, sel.size, t1)

    def report(status: Status, message: str, interrupted: bool = False) -> BoundsReport:
        return BoundsReport(
            status, message, method, sel, unbounded, np.unique(np.asarray(failed, dtype=np.int64)),
            counts["solves"], counts["shortcuts"], counts["iterations"], build, time.perf_counter() - t1,
            problem.f_ref, solutions, friction=problem.friction, friction_source=problem.friction_source,
            interrupted=interrupted, done=np.asarray(done, dtype=np.int64))

    def run(cols: NDArray[np.int64], sign: float) -> tuple[str, NDArray[np.float64] | None, float]:
        kind, x, val, it = engine.run(cols, sign)
        counts["solves"] += 1
        counts["iterations"] += it
        if kind == "optimal" and x is not None:
            seen_zero[:] |= x[::m] <= engine.zero_tol
        return kind, x, val

    try:
        kind, x, _ = run(np.zeros(0, dtype=np.int64), 0.0)
        if kind != "optimal" or x is None:
            message = ("no static solution exists for these loads, so the force bounds are undefined; "
                       "solve_static(network) returns the mechanism" if kind == "infeasible"
                       else f"the feasibility solve failed ({kind}); bounds not computed")
            warnings.warn(f"force_bounds: {message}", RuntimeWarning, stacklevel=2)
            failed.extend(int(a) for a in sel)
            return ForceBounds(lo, hi, report(Status.INFEASIBLE if kind == "infeasible" else Status.NUMERICAL_ERROR,
                                              message))
        # zero lower bounds in groups: min sum_{a in S} r_a,n; every contact at zero in the optimum has lo = 0
        while True:
            rest = sel[~seen_zero[sel]]
            if rest.size < 2:
                break
            before = int(seen_zero[sel].sum())
            kind, x, _ = run(rest * m, 1.0)
            report_progress(len(done), counts["solves"])
            if kind != "optimal" or int(seen_zero[sel].sum()) == before:
                break
        for a in sel:
            col = np.array([int(a) * m])
            for sense, sign in (("max", -1.0), ("min", 1.0)):
                if sense == "max" and unbounded[a]:
                    hi[a] = np.inf
                    counts["shortcuts"] += 1
                    continue
                if sense == "min" and seen_zero[a]:
                    lo[a] = 0.0
                    counts["shortcuts"] += 1
                    continue
                kind, x, val = run(col, sign)
                if kind == "optimal" and x is not None:
                    if sense == "max":
                        hi[a] = -val if -val > 0 else 0.0
                    else:
                        lo[a] = val if val > 0 else 0.0
                    if keep_solutions:
                        solutions[(int(a), sense)] = x.reshape(n_c, m) * problem.f_ref
                elif kind == "unbounded" and sense == "max":
                    hi[a] = np.inf
                    unbounded[a] = True
                    if x is not None:
                        unbounded |= _ray_support(x, m, problem)
                else:
                    failed.append(int(a))
            done.append(int(a))
            report_progress(len(done), counts["solves"])
    except KeyboardInterrupt:
        finished = np.zeros(n_c, dtype=bool)
        finished[np.asarray(done, dtype=np.int64)] = True
        lo[~finished] = np.nan
        hi[~finished] = np.nan
        message = (f"interrupted after {len(done)} of {sel.size} contacts ({time.perf_counter() - t1:.3g} s); "
                   "the other bounds are nan")
        report_progress.finish(len(done), counts["solves"], "interrupted")
        return ForceBounds(lo * problem.f_ref, hi * problem.f_ref, report(Status.STOPPED, message, True))
    report_progress.finish(len(done), counts["solves"], "done")
    fail = np.unique(np.asarray(failed, dtype=np.int64))
    status = Status.SOLVED if fail.size == 0 else Status.NUMERICAL_ERROR
    message = (f"bounds of {sel.size} contacts; {int(unbounded.sum())} unbounded above (a compressive "
               "self-stress: fixed walls on opposite sides)" if fail.size == 0
               else f"{fail.size} contact bound solve(s) failed: contacts {fail[:10].tolist()}")
    return ForceBounds(lo * problem.f_ref, hi * problem.f_ref, report(status, message))


class _Progress:
    """Progress of :func:`force_bounds`: a callable's dict, or a stderr line every PROGRESS_EVERY s."""

    def __init__(self, progress: bool | Callable[[dict[str, Any]], None], total: int, t0: float) -> None:
        self.callback = progress if callable(progress) else None
        self.print = progress is True
        self.total = total
        self.t0 = t0
        self.last = t0
        self.printed = False

    def state(self, done: int, n_solves: int) -> dict[str, Any]:
        elapsed = time.perf_counter() - self.t0
        remaining = elapsed / done * (self.total - done) if done else None
        return {"done": done, "total": self.total, "elapsed": elapsed, "remaining": remaining, "n_solves": n_solves}

    def __call__(self, done: int, n_solves: int) -> None:
        if self.callback is None and not self.print:
            return
        st = self.state(done, n_solves)
        if self.callback is not None:
            self.callback(st)
        if self.print and time.perf_counter() - self.last >= PROGRESS_EVERY:
            self.last = time.perf_counter()
            self.printed = True
            rem = "?" if st["remaining"] is None else f"{st['remaining']:.0f} s"
            print(f"force_bounds: {done}/{self.total} contacts, {st['elapsed']:.0f} s elapsed, "
                  f"~{rem} remaining ({n_solves} solves)", file=sys.stderr, flush=True)

    def finish(self, done: int, n_solves: int, how: str) -> None:
        if self.print and self.printed:
            print(f"force_bounds: {how}, {done}/{self.total} contacts in {time.perf_counter() - self.t0:.1f} s "
                  f"({n_solves} solves)", file=sys.stderr, flush=True)


def _ray_support(d: NDArray[np.float64], m: int, problem: StaticProblem) -> NDArray[np.bool_]:
    """Contacts loaded by a verified self-stress ray ``d`` (``H d = 0``, ``d in K``)."""
    dn = d[::m]
    scale = float(np.abs(d).max(initial=0.0))
    if not scale > 0:
        return np.zeros(problem.n_contacts, dtype=bool)
    ok = (np.linalg.norm(problem.H @ d) <= 1e-8 * scale * max(1.0, float(np.sqrt(problem.col_norm2.max())))
          and problem.cone_violation(d / scale) <= 1e-8)
    return dn > 1e-7 * scale if ok else np.zeros(problem.n_contacts, dtype=bool)


def _contacts(contacts: ArrayLike | None, n_c: int) -> NDArray[np.int64]:
    if contacts is None:
        return np.arange(n_c, dtype=np.int64)
    arr = np.asarray(contacts)
    if arr.dtype == bool:
        if arr.shape != (n_c,):
            raise OptionError(f"force_bounds: contacts mask has shape {arr.shape}; expected ({n_c},)")
        return np.flatnonzero(arr).astype(np.int64)
    idx = np.unique(arr.astype(np.int64).ravel())
    if idx.size and (idx.min() < 0 or idx.max() >= n_c):
        bad = int(idx[(idx < 0) | (idx >= n_c)][0])
        raise OptionError(f"force_bounds: contact index {bad} out of range; the network has {n_c} contacts")
    return idx
