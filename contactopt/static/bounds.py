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
every checked solution is a feasible point, so a contact whose normal force is 0
(below :data:`ZERO_TOL` for HiGHS, :data:`CLARABEL_ZERO_TOL` for Clarabel)
at any solution found so far has ``lo = 0`` without its own minimisation.
Before the per-contact solves, zero lower bounds are sought in groups: ``min
sum_{a in S} r_a,n`` over the contacts ``S`` not yet known to reach zero;
every contact at zero in its optimum has ``lo = 0``, and the group LP is
repeated on the rest while it finds new ones (one LP usually settles all the
contacts that can carry no force, which the per-contact minimisations of an
interior-point method never showed). When a maximisation is unbounded
HiGHS's primal ray ``d`` (``H d = 0``, ``d in K``) is a self-stress, and every
contact with ``d_n > 0`` has ``hi = inf`` at once (when ``d`` is verified).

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
:func:`contactopt.solve_static` for the mechanism). The backend's infeasible
verdict counts only with a certificate that
:func:`contactopt.static.certify.find_mechanism` verifies; without one the
status is inaccurate.

Verification
------------
No backend's "optimal" is trusted. Every optimiser ``r`` (feasibility, group
and per-contact solves) is checked by contactopt's own measures,
:meth:`StaticProblem.equilibrium_residual` (largest per-body residual /
``<N>``) and :meth:`StaticProblem.cone_violation` (/ ``<N>``), against
``check_tol`` (default :data:`CHECK_TOL` = 1e-6); only a checked solution
gives a bound or feeds the ``lo = 0`` shortcut, and the bound is that
solution's own normal force. An unbounded maximisation gives ``hi = inf``
only with a self-stress ray ``d`` that is verified (``H d = 0``, ``d in K``
to 1e-8) and loads the contact. A rejected answer is solved once more by the
engine's second attempt (Clarabel: Ruiz equilibration off); if that fails too
the bound is nan with status ``"unverified"`` (:attr:`BoundsReport.lo_status`,
:attr:`BoundsReport.unverified`), ``report.status`` is ``inaccurate`` and a
:class:`RuntimeWarning` lists the contacts.

Clarabel scale: the scaled forces ``r`` of a DEM packing are of order
``<N>``, 57-122 load units on the 3D samples of ``tests/data`` (``f_ref`` is
the load per contact of the loaded DOFs, :mod:`.problem`), while the interior point's
tolerances are relative to ``max(1, ...)`` of its iterates and the objective
``+-r_a`` has unit coefficients. Unscaled, Clarabel ended ``NumericalError``
or ``AlmostSolved`` on 24 of 26 SOCPs measured on two 3D DEM samples, with
cone violations up to 3.5e-6 <N> or residuals up to 2e-4 <N>
(docs/static.md, "Force bounds"). The engine therefore solves for ``y = r /
s``, with ``s`` the ``<N>`` of a first, unscaled feasibility solve (the scale probe, one more
SOCP; :attr:`BoundsReport.scale`): the same 26 SOCPs then end ``Solved``,
and on the seven samples the accepted optimisers have residuals below 1e-8
and cone violations below 6e-8 <N> (one answer in 386 needed the retry).
Tighter tolerances did not help (``tol_feas = tol_gap = 1e-9``: the same
iterations and the same answers). HiGHS works in the scaled units of
:class:`StaticProblem` (its primal feasibility tolerance is absolute, 1e-7
load units, far below ``check_tol`` <N>).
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
from .certify import find_mechanism
from .cones import is_polyhedral, linear_rows
from .problem import StaticProblem, static_problem
from .result import Status

__all__ = ["force_bounds", "ForceBounds", "BoundsReport", "BOUND_METHODS", "BOUND_STATUSES", "CHECK_TOL"]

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


CHECK_TOL = 1e-6
"""Default ``check_tol`` of :func:`force_bounds`: the largest equilibrium
residual and cone violation (both relative to ``<N>``) of an accepted bound
solve."""

BOUND_STATUSES = ("", "verified", "shortcut", "unbounded", "unverified", "failed")
"""Per-bound codes of :attr:`BoundsReport.lo_status` / :attr:`BoundsReport.hi_status`."""

_STATUS_DTYPE = "<U10"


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
    unverified : ndarray of int
        Contacts with a bound whose solve returned an answer that failed
        contactopt's check (after the retry): that bound is nan.
    lo_status, hi_status : (n_c,) ndarray of str
        Per bound, one of :data:`BOUND_STATUSES`: ``"verified"`` (its own
        solve, checked), ``"shortcut"`` (``lo = 0`` shown by an earlier checked
        solution), ``"unbounded"`` (``hi = inf``, a verified self-stress ray),
        ``"unverified"`` or ``"failed"`` (nan), ``""`` (not asked for, or not
        reached before an interruption).
    check_tol : float
        The acceptance tolerance (``check_tol`` of :func:`force_bounds`).
    n_checked, n_verified : int
        Solves that returned an optimiser, and those whose optimiser passed
        the check (equilibrium residual and cone violation <= ``check_tol``
        <N>).
    n_retried : int
        Solves repeated by the engine's second attempt (Clarabel without
        equilibration) after a failed check or a failed solve.
    max_residual, max_cone_violation : float
        Largest equilibrium residual and cone violation (relative to <N>)
        among the accepted solutions.
    scale : float
        Force unit of the engine's unknowns, in units of :attr:`f_ref`
        (Clarabel: ``<N>`` of a first, unscaled feasibility solve; HiGHS: 1).
    witnesses : dict
        With ``keep_solutions=True``: ``(contact, "min") ->`` the checked
        solution (n_c, m) in newtons that showed a ``lo = 0`` shortcut (its
        normal force there is below the zero tolerance).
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
    unverified: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    lo_status: NDArray[np.str_] = field(default_factory=lambda: np.zeros(0, dtype=_STATUS_DTYPE))
    hi_status: NDArray[np.str_] = field(default_factory=lambda: np.zeros(0, dtype=_STATUS_DTYPE))
    check_tol: float = CHECK_TOL
    n_checked: int = 0
    n_verified: int = 0
    n_retried: int = 0
    max_residual: float = 0.0
    max_cone_violation: float = 0.0
    scale: float = 1.0
    witnesses: dict[tuple[int, str], NDArray[np.float64]] = field(default_factory=dict)

    def __str__(self) -> str:
        return (f"force bounds ({self.method}): {self.status.value}; {self.contacts.size} contacts, "
                f"{int(self.unbounded.sum())} unbounded above, {self.n_solves} solves + {self.n_shortcuts} "
                f"shortcuts in {self.solve_time:.3g} s; {self.n_verified}/{self.n_checked} optimisers passed the "
                f"check (worst residual {self.max_residual:.1e}, cone violation {self.max_cone_violation:.1e} <N>)"
                + (f", {self.unverified.size} contacts unverified" if self.unverified.size else ""))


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

    n_attempts = 1
    scale = 1.0
    probe_iterations = 0

    def run(self, cols: NDArray[np.int64], sign: float,
            attempt: int = 0) -> tuple[str, NDArray[np.float64] | None, float, int]:
        """Minimise ``sign * sum(r[cols])`` (no columns: zero objective; one attempt only).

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
    """One Clarabel SOCP over the admissible set, the objective swapped by ``update(q=...)``.

    The unknowns are ``y = r / scale`` with ``scale`` the mean normal force
    ``<N>`` (scaled units) of a first, unscaled feasibility solve, so that the
    forces are of order 1 (module docstring, "Verification"). Attempt 0 is the
    equilibrated solver; attempt 1 a second solver with Ruiz equilibration off
    (built on first use), as :func:`contactopt.static.clarabel_.solve` retries.
    """

    _OK = {"Solved", "AlmostSolved"}
    n_attempts = 2

    def __init__(self, problem: StaticProblem, tol: float) -> None:
        import clarabel

        from . import clarabel_

        self.cl = clarabel
        P, _, A, b, cones, _ = clarabel_._assemble(problem, "feasibility", {})
        self.n = problem.n_contacts * problem.m
        self.P, self.A, self.b, self.cones = P, A, b, cones
        self.settings = [self._settings(tol, True), self._settings(tol, False)]
        self.zero_tol = CLARABEL_ZERO_TOL
        self.solvers: list[Any] = [None, None]
        self.scale = 1.0
        self.probe_iterations = 0
        # scale probe: <N> of an unscaled feasibility solve (its answer is not used otherwise)
        name, x, it = self._solve(np.zeros(self.n), 0)
        self.probe_iterations = it
        self.solvers[0] = None
        if x is not None and np.all(np.isfinite(x)):
            mean = problem.mean_normal(x)
            if mean > 0 and np.isfinite(mean):
                self.scale = float(mean)

    @staticmethod
    def _settings(tol: float, equilibrate: bool) -> Any:
        from . import clarabel_

        st = clarabel_._settings(max(tol, 1e-10) * 100, None, {})
        st.presolve_enable = False
        st.equilibrate_enable = equilibrate
        return st

    def _solve(self, q: NDArray[np.float64], attempt: int) -> tuple[str, NDArray[np.float64] | None, int]:
        """One Clarabel solve of ``min q.y`` by solver ``attempt``: (status name, y, iterations)."""
        if self.solvers[attempt] is None:
            self.solvers[attempt] = self.cl.DefaultSolver(self.P, q, self.A, self.b / self.scale, self.cones,
                                                          self.settings[attempt])
        else:
            self.solvers[attempt].update(q=q)
        sol = self.solvers[attempt].solve()
        x = np.asarray(sol.x, dtype=float)
        return str(sol.status).split(".")[-1], (x if x.size == self.n else None), int(sol.iterations)

    def run(self, cols: NDArray[np.int64], sign: float,
            attempt: int = 0) -> tuple[str, NDArray[np.float64] | None, float, int]:
        """Minimise ``sign * sum(r[cols])`` (as :meth:`_HighsBounds.run`; ``r`` in scaled units)."""
        q = np.zeros(self.n)
        q[cols] = sign
        name, y, iters = self._solve(q, attempt)
        if name in self._OK and y is not None:
            x = y * self.scale
            return "optimal", x, float(sign * x[cols].sum()), iters
        if name in ("DualInfeasible", "AlmostDualInfeasible"):
            return "unbounded", y, np.inf, iters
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
    check_tol: float = CHECK_TOL,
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
        Backend tolerance in the backend's own units (HiGHS primal/dual
        feasibility tolerance in scaled units, default HiGHS's own 1e-7; 1e-9
        made HiGHS call a feasible random network infeasible. Clarabel's gap
        and feasibility tolerances are ``min(1e-8, tol)`` on forces divided by
        ``<N>``). It is not the acceptance test: ``check_tol`` is.
    keep_solutions : bool
        Keep every bound-achieving solution in ``report.solutions``, and the
        solution that showed each ``lo = 0`` shortcut in ``report.witnesses``.
    progress : bool or callable
        ``True``: a line on stderr about every :data:`PROGRESS_EVERY` seconds
        (contacts done / total, elapsed, estimated remaining). A callable is
        called after every contact (and after each zero-lower-bound LP) with a
        dict: ``done`` (contacts whose bounds are complete), ``total``,
        ``elapsed`` (s), ``remaining`` (estimated s, or None before the first
        contact), ``n_solves``.
    check_tol : float
        contactopt's acceptance test of every solve (default
        :data:`CHECK_TOL` = 1e-6, the meaning of :func:`contactopt.solve_static`'s
        ``tol``): the optimiser ``r`` must have
        :meth:`StaticProblem.equilibrium_residual` (largest per-body residual
        / ``<N>``) and :meth:`StaticProblem.cone_violation` (/ ``<N>``) both
        ``<= check_tol``; an unbounded maximisation needs a verified
        self-stress ray. A bound whose solve fails the test (after the
        backend's retry) is nan, listed in :attr:`BoundsReport.unverified`,
        and warned about.

    Returns
    -------
    ForceBounds
        ``(lo, hi)``, two (n_c,) arrays in newtons; ``hi = inf`` where a
        compressive self-stress makes the force unbounded, nan for contacts not
        asked for, for bounds whose solve could not be verified, and
        everywhere when no static solution exists. The
        :class:`BoundsReport` is ``.report``.

    Raises
    ------
    OptionError
        Unknown method, HiGHS with 3D cones, a contact index out of range,
        ``progress`` neither a bool nor a callable, ``check_tol`` not positive,
        or ``friction=True`` on a network without a friction coefficient.

    Warns
    -----
    RuntimeWarning
        No static solution exists, or some bound solves failed or could not
        be verified (their bounds are nan; ``report.status`` is not solved).

    Notes
    -----
    .. math::  lo_a = \\min r_{a,n},\\; hi_a = \\max r_{a,n}
               \\quad\\text{s.t.}\\quad H r + F = 0,\\; r \\in K.

    Every finite bound is the normal force of a solution that passed the
    check (``lo = 0`` from a shortcut: of a checked solution whose force there
    is below the zero tolerance). Ctrl-C (KeyboardInterrupt) during the solves
    ends the computation cleanly: the bounds of the contacts completed so far
    are returned, the others are nan, ``report.interrupted`` is True,
    ``report.status`` is ``stopped`` and ``report.done`` lists the completed
    contacts. The solvers do not poll for signals, so the interrupt takes
    effect when the LP/SOCP under way returns.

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
    if not (np.isfinite(check_tol) and check_tol > 0):
        raise OptionError(f"force_bounds: check_tol must be a positive number, got {check_tol!r}")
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
    lo_status = np.full(n_c, "", dtype=_STATUS_DTYPE)
    hi_status = np.full(n_c, "", dtype=_STATUS_DTYPE)
    unbounded = np.zeros(n_c, dtype=bool)
    seen_zero = np.zeros(n_c, dtype=bool)
    failed: list[int] = []
    unverified: list[int] = []
    done: list[int] = []
    solutions: dict[tuple[int, str], NDArray[np.float64]] = {}
    witnesses: dict[tuple[int, str], NDArray[np.float64]] = {}
    zero_witness: dict[int, NDArray[np.float64]] = {}
    report_progress = _Progress(progress, sel.size, t1)
    counts: dict[str, Any] = {"solves": 1 if method == "clarabel" else 0, "shortcuts": 0,
                              "iterations": engine.probe_iterations, "checked": 0, "verified": 0, "retried": 0,
                              "rejected": 0, "residual": 0.0, "cone": 0.0}

    def report(status: Status, message: str, interrupted: bool = False) -> BoundsReport:
        return BoundsReport(
            status, message, method, sel, unbounded, np.unique(np.asarray(failed, dtype=np.int64)),
            counts["solves"], counts["shortcuts"], counts["iterations"], build, time.perf_counter() - t1,
            problem.f_ref, solutions, friction=problem.friction, friction_source=problem.friction_source,
            interrupted=interrupted, done=np.asarray(done, dtype=np.int64),
            unverified=np.unique(np.asarray(unverified, dtype=np.int64)), lo_status=lo_status,
            hi_status=hi_status, check_tol=check_tol, n_checked=counts["checked"], n_verified=counts["verified"],
            n_retried=counts["retried"], max_residual=counts["residual"], max_cone_violation=counts["cone"],
            scale=engine.scale, witnesses=witnesses)

    def check(x: NDArray[np.float64]) -> tuple[bool, float, float]:
        if not np.all(np.isfinite(x)):
            return False, np.inf, np.inf
        res, cone = problem.equilibrium_residual(x), problem.cone_violation(x)
        return bool(res <= check_tol and cone <= check_tol), res, cone

    def run(cols: NDArray[np.int64], sign: float, contact: int = -1) -> tuple[str, NDArray[np.float64] | None, float]:
        """One bound solve, checked; retried by the engine's next attempt when the check fails.

        ``"optimal"`` only for a checked solution, ``"unbounded"`` only with a
        verified ray supporting ``contact`` (any contact for ``contact < 0``),
        ``"unverified"`` when every attempt's answer failed the check.
        """
        kind, x, val = "failed", None, np.nan
        for attempt in range(engine.n_attempts):
            if attempt:
                counts["retried"] += 1
            kind, x, val, it = engine.run(cols, sign, attempt)
            counts["solves"] += 1
            counts["iterations"] += it
            if kind == "optimal" and x is not None:
                counts["checked"] += 1
                ok, res, cone = check(x)
                if ok:
                    counts["verified"] += 1
                    counts["residual"] = max(counts["residual"], res)
                    counts["cone"] = max(counts["cone"], cone)
                    new = (x[::m] <= engine.zero_tol) & ~seen_zero
                    seen_zero[:] |= new
                    if keep_solutions and new.any():
                        w = x.reshape(n_c, m) * problem.f_ref
                        for b in np.flatnonzero(new):
                            zero_witness[int(b)] = w
                    return kind, x, val
                counts["rejected"] += 1
                kind = "unverified"
            elif kind == "unbounded":
                support = _ray_support(x, m, problem) if x is not None else np.zeros(n_c, dtype=bool)
                if support[contact] if contact >= 0 else support.any():
                    return kind, support.astype(float), val
                kind = "unverified"
            elif kind == "infeasible":
                return kind, None, val
        return kind, None, np.nan

    try:
        kind, x, _ = run(np.zeros(0, dtype=np.int64), 0.0)
        if kind in ("infeasible", "failed"):
            if kind == "infeasible" and find_mechanism(problem)[0] is not None:
                status, message = Status.INFEASIBLE, ("no static solution exists for these loads, so the force "
                                                      "bounds are undefined; solve_static(network) returns the "
                                                      "mechanism")
            elif kind == "infeasible":  # the backend's verdict, unproved (module docstring)
                status, message = Status.INACCURATE, (f"the {method} feasibility solve said infeasible but no "
                                                      "certificate verifies; bounds not computed")
            else:
                status, message = Status.NUMERICAL_ERROR, f"the feasibility solve failed ({kind}); bounds not computed"
            warnings.warn(f"force_bounds: {message}", RuntimeWarning, stacklevel=2)
            failed.extend(int(a) for a in sel)
            lo_status[sel] = hi_status[sel] = "failed"
            return ForceBounds(lo, hi, report(status, message))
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
            a = int(a)
            col = np.array([a * m])
            for sense, sign in (("max", -1.0), ("min", 1.0)):
                bound, codes = (hi, hi_status) if sense == "max" else (lo, lo_status)
                if sense == "max" and unbounded[a]:
                    hi[a] = np.inf
                    codes[a] = "unbounded"
                    counts["shortcuts"] += 1
                    continue
                if sense == "min" and seen_zero[a]:
                    lo[a] = 0.0
                    codes[a] = "shortcut"
                    counts["shortcuts"] += 1
                    if keep_solutions and a in zero_witness:
                        witnesses[(a, "min")] = zero_witness[a]
                    continue
                kind, x, val = run(col, sign, a)
                if kind == "optimal" and x is not None:
                    value = float(x[a * m])
                    bound[a] = value if value > 0 else 0.0
                    codes[a] = "verified"
                    if keep_solutions:
                        solutions[(a, sense)] = x.reshape(n_c, m) * problem.f_ref
                elif kind == "unbounded" and sense == "max" and x is not None:
                    hi[a] = np.inf
                    codes[a] = "unbounded"
                    unbounded |= x > 0
                elif kind == "unverified":
                    codes[a] = "unverified"
                    unverified.append(a)
                else:
                    codes[a] = "failed"
                    failed.append(a)
            done.append(a)
            report_progress(len(done), counts["solves"])
    except KeyboardInterrupt:
        finished = np.zeros(n_c, dtype=bool)
        finished[np.asarray(done, dtype=np.int64)] = True
        lo[~finished] = np.nan
        hi[~finished] = np.nan
        lo_status[~finished] = hi_status[~finished] = ""
        message = (f"interrupted after {len(done)} of {sel.size} contacts ({time.perf_counter() - t1:.3g} s); "
                   "the other bounds are nan")
        report_progress.finish(len(done), counts["solves"], "interrupted")
        return ForceBounds(lo * problem.f_ref, hi * problem.f_ref, report(Status.STOPPED, message, True))
    report_progress.finish(len(done), counts["solves"], "done")
    fail = np.unique(np.asarray(failed, dtype=np.int64))
    unver = np.unique(np.asarray(unverified, dtype=np.int64))
    n_bad = int(np.isin(lo_status, ("failed", "unverified")).sum() + np.isin(hi_status, ("failed", "unverified")).sum())
    if fail.size == 0 and unver.size == 0:
        status = Status.SOLVED
        message = (f"bounds of {sel.size} contacts, every solve checked (residual and cone violation <= "
                   f"{check_tol:g} <N>); {int(unbounded.sum())} unbounded above (a compressive self-stress: "
                   "fixed walls on opposite sides)")
    else:
        status = Status.NUMERICAL_ERROR if fail.size else Status.INACCURATE
        parts = []
        if fail.size:
            parts.append(f"{fail.size} contact(s) with a failed solve ({fail[:10].tolist()})")
        if unver.size:
            parts.append(f"{unver.size} contact(s) whose optimiser failed contactopt's check at {check_tol:g} <N> "
                         f"({unver[:10].tolist()})")
        message = f"{n_bad} bound(s) are nan: " + "; ".join(parts)
        warnings.warn(f"force_bounds: {message}", RuntimeWarning, stacklevel=2)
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
