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
re-runs the dual simplex from the previous optimal basis (a warm start: the
new objective leaves the basis primal feasible). ``"clarabel"`` (every cone,
the default for 3D): one Clarabel solver, the objective replaced by
``update(q=...)`` so that the KKT structure and its symbolic factorisation are
reused (interior-point iterates cannot be warm-started). ``"auto"``: HiGHS
for polyhedral cones up to ``HIGHS_AUTO_LIMIT`` unknowns, Clarabel otherwise
(on the 90 x 60 Fig. 8 lattice, 14 551 contacts, two contacts' bounds took
132 s with HiGHS -- each new objective costs thousands of primal pivots -- and
5.1 s with Clarabel, both agreeing to 1e-5 relative).

Shortcuts (the fast path): only the contacts in ``contacts`` are solved for;
every LP solution is a feasible point, so a contact whose normal force is 0
at any solution found so far has ``lo = 0`` without its own LP (the vertices
of the admissible set are sparse, so most minimisations are skipped); when a
maximisation is unbounded HiGHS's primal ray ``d`` (``H d = 0``, ``d in K``) is
a self-stress, and every contact with ``d_n > 0`` has ``hi = inf`` at once.

Unbounded and infeasible sets
-----------------------------
Fixed walls on opposite sides admit a compressive self-stress of any size:
the maximisation is unbounded, ``hi = inf``, listed in
:attr:`BoundsReport.unbounded` -- a result, not a failure. When no static
solution exists the bounds are undefined: ``lo = hi = nan``, the report's
status is infeasible, and a :class:`RuntimeWarning` says so (use
:func:`contactopt.solve_static` for the mechanism).

Measured (12 x 12 Fig. 8 lattice, frictionless, 383 contacts, 766 bounds, one
core of this machine): warm-started primal simplex with the shortcuts 1.3 s
(385 LPs; 382 minima came free); warm-started without the shortcuts 3.0 s;
a fresh HiGHS model per bound (dual simplex from scratch) 16.9 s;
``scipy.optimize.linprog(method="highs")`` per bound (scipy has no warm start)
16.4 s. The dual simplex restarted from the previous basis was 4x slower than
the primal one on the same LPs (a cost change keeps the basis primal, not
dual, feasible), hence ``simplex_strategy = 4``. A 20 x 20 lattice (1069
contacts) takes 41 s (1071 LPs of about 250 primal simplex pivots each;
1068 minima free): the cost is the pivots a new objective needs, not setup.
Clarabel, 3D Coulomb cones (``random_network(n=64, dim=3)``, 144 contacts,
289 SOCPs): 6.9 s with ``update(q=...)`` against 7.4 s with a fresh solver
per bound -- the update saves only the setup, the interior-point iterations
dominate, and interior solutions are never exactly zero, so the ``lo = 0``
shortcut does not fire.
"""

from __future__ import annotations

import time
import warnings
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

ZERO_TOL = 1e-9
"""A normal force below ``ZERO_TOL`` (scaled units, i.e. times the load unit)
counts as zero for the ``lo = 0`` shortcut and for the ensemble's fixed
contacts."""


@dataclass(eq=False)
class BoundsReport:
    """How the bounds were obtained.

    Attributes
    ----------
    status : Status
        ``solved``, ``infeasible`` (no static solution: bounds are nan), or
        ``numerical_error``/``max_iter`` when a solve failed (those contacts are
        nan, listed in :attr:`failed`).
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
        LPs/SOCPs actually solved (shortcuts excluded).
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
        self.last: int | None = None

    def run(self, col: int | None, sign: float) -> tuple[str, NDArray[np.float64] | None, float, int]:
        """Minimise ``sign * r[col]`` (``col=None``: zero objective).

        Returns (``"optimal"|"unbounded"|"infeasible"|"failed"``, solution,
        objective, simplex iterations).
        """
        idx, val = [], []
        if self.last is not None and self.last != col:
            idx.append(self.last)
            val.append(0.0)
        if col is not None:
            idx.append(col)
            val.append(sign)
        if idx:
            self.h.changeColsCost(len(idx), np.asarray(idx, dtype=np.int32), np.asarray(val, dtype=float))
        self.last = col
        self.h.run()
        st = self.h.getModelStatus()
        MS = self.hs.HighsModelStatus
        iters = int(self.h.getInfo().simplex_iteration_count)
        if st == MS.kOptimal:
            x = np.asarray(self.h.getSolution().col_value, dtype=float)
            return "optimal", x, float(sign * x[col]) if col is not None else 0.0, iters
        if st == MS.kUnbounded:
            return "unbounded", self.ray(), np.inf, iters
        if st == MS.kInfeasible:
            return "infeasible", None, np.nan, iters
        if st == MS.kUnboundedOrInfeasible and col is not None:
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
        self.solver: Any = None

    def run(self, col: int | None, sign: float) -> tuple[str, NDArray[np.float64] | None, float, int]:
        q = np.zeros(self.n)
        if col is not None:
            q[col] = sign
        if self.solver is None:
            self.solver = self.cl.DefaultSolver(self.P, q, self.A, self.b, self.cones, self.settings)
        else:
            self.solver.update(q=q)
        sol = self.solver.solve()
        name = str(sol.status).split(".")[-1]
        iters = int(sol.iterations)
        if name in self._OK:
            x = np.asarray(sol.x, dtype=float)
            return "optimal", x, float(sign * x[col]) if col is not None else 0.0, iters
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
        Unknown method, HiGHS with 3D cones, or a contact index out of range.

    Notes
    -----
    .. math::  lo_a = \\min r_{a,n},\\; hi_a = \\max r_{a,n}
               \\quad\\text{s.t.}\\quad H r + F = 0,\\; r \\in K.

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
    solutions: dict[tuple[int, str], NDArray[np.float64]] = {}
    n_solves = n_short = iters = 0

    def note(x: NDArray[np.float64]) -> None:
        seen_zero[:] |= x[::m] <= ZERO_TOL

    kind, x, _, it = engine.run(None, 0.0)
    n_solves, iters = 1, it
    if kind != "optimal" or x is None:
        status = Status.INFEASIBLE if kind == "infeasible" else Status.NUMERICAL_ERROR
        message = ("no static solution exists for these loads, so the force bounds are undefined; "
                   "solve_static(network) returns the mechanism" if kind == "infeasible"
                   else f"the feasibility solve failed ({kind}); bounds not computed")
        warnings.warn(f"force_bounds: {message}", RuntimeWarning, stacklevel=2)
        report = BoundsReport(status, message, method, sel, unbounded, sel.copy(), n_solves, 0, iters,
                              build, time.perf_counter() - t1, problem.f_ref, friction=problem.friction,
                              friction_source=problem.friction_source)
        return ForceBounds(lo, hi, report)
    note(x)
    for a in sel:
        col = int(a) * m
        for sense, sign in (("max", -1.0), ("min", 1.0)):
            if sense == "max" and unbounded[a]:
                hi[a] = np.inf
                n_short += 1
                continue
            if sense == "min" and seen_zero[a]:
                lo[a] = 0.0
                n_short += 1
                continue
            kind, x, val, it = engine.run(col, sign)
            n_solves += 1
            iters += it
            if kind == "optimal" and x is not None:
                note(x)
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
    solve = time.perf_counter() - t1
    fail = np.unique(np.asarray(failed, dtype=np.int64))
    status = Status.SOLVED if fail.size == 0 else Status.NUMERICAL_ERROR
    message = (f"bounds of {sel.size} contacts; {int(unbounded.sum())} unbounded above (a compressive "
               "self-stress: fixed walls on opposite sides)" if fail.size == 0
               else f"{fail.size} contact bound solve(s) failed: contacts {fail[:10].tolist()}")
    report = BoundsReport(status, message, method, sel, unbounded, fail, n_solves, n_short, iters, build, solve,
                          problem.f_ref, solutions, friction=problem.friction, friction_source=problem.friction_source)
    return ForceBounds(lo * problem.f_ref, hi * problem.f_ref, report)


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
