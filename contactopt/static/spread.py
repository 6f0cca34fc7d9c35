"""How the transfer relaxation's answer depends on its initial forces and sweep order.

A hyperstatic packing admits a set of static force solutions, and the
relaxation (a descent method on ``1/2 ||H r + F||^2``) stops at one of its
members -- which one depends on where it starts and in which order it sweeps.
The paper leaves this open ("the influence of ... the initial values of
forces will be presented elsewhere"). :func:`transfer_spread` runs the
relaxation from several starts and orders and reports, per contact, the range
of normal forces it reached, set against the full admissible range, the LP/SOCP
bounds of :func:`contactopt.static.bounds.force_bounds`.

Starts: zero forces, then ``n_starts - 1`` random ones, normal forces uniform
in ``[0, start_scale * f_ref]`` (``f_ref`` the problem's load per loaded
contact), tangential zero, drawn from ``seed``. Each start runs with every
order in ``orders`` (``"random"`` with the run's own seed).

Measures, per contact a, over the runs that reached the tolerance:
``run_lo_a, run_hi_a`` (min and max normal force), ``spread_a = run_hi_a -
run_lo_a``, and, where the bounds are finite and ``hi_a > lo_a``, the
coverage ``spread_a / (hi_a - lo_a)`` -- the fraction of the admissible range
the relaxation explores. Every run's forces must lie inside the bounds up to
``s = max(tol, BOUNDS_SLACK) <N>`` (the LP bounds themselves are accurate to
HiGHS's feasibility tolerance, 1e-7 in scaled units):
:attr:`SpreadReport.outside` counts violations, which would be a bug.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import OptionError
from ..network import ContactNetwork
from .bounds import force_bounds
from .problem import StaticProblem, static_problem
from .result import Status
from .solve import solve_static

__all__ = ["SpreadReport", "transfer_spread", "BOUNDS_SLACK"]

BOUNDS_SLACK = 1e-6
"""Smallest slack (relative to <N>) of the inside-the-bounds test."""

_ORDERS = ("natural", "reversed", "random", "coloring")


@dataclass(eq=False)
class SpreadReport:
    """Normal forces reached by the transfer relaxation from several starts and orders.

    Attributes
    ----------
    forces : (n_runs, n_c) ndarray
        Normal force of every contact in every run (N).
    runs : list of (order, start) tuples
        Sweep order and start label (``"zeros"`` or ``"random k"``) of each run.
    status : list of Status
        Outcome of each run.
    residual : (n_runs,) ndarray
        Equilibrium residual of each run (relative to <N>).
    iterations : (n_runs,) ndarray of int
        Sweeps of each run.
    run_lo, run_hi : (n_c,) ndarray
        Min and max over the converged runs (nan when none converged).
    bounds_lo, bounds_hi : (n_c,) ndarray or None
        Admissible range of each normal force (``hi = inf`` when unbounded);
        None when not computed (``bounds=False``) or undefined (no static
        solution), with the reason in :attr:`bounds_message`.
    bounds_message : str
    tol : float
        Tolerance of the runs (and of the inside-bounds test, times <N>).
    """

    forces: NDArray[np.float64]
    runs: list[tuple[str, str]]
    status: list[Status]
    residual: NDArray[np.float64]
    iterations: NDArray[np.int64]
    run_lo: NDArray[np.float64]
    run_hi: NDArray[np.float64]
    bounds_lo: NDArray[np.float64] | None
    bounds_hi: NDArray[np.float64] | None
    bounds_message: str
    tol: float
    mean_normal: float = field(default=float("nan"))

    @property
    def converged(self) -> NDArray[np.bool_]:
        """Runs whose status is solved."""
        return np.array([s is Status.SOLVED for s in self.status], dtype=bool)

    @property
    def spread(self) -> NDArray[np.float64]:
        """``run_hi - run_lo`` per contact (N)."""
        return self.run_hi - self.run_lo

    @property
    def coverage(self) -> NDArray[np.float64] | None:
        """``spread / (hi - lo)`` where the bounds are finite and distinct, else nan."""
        if self.bounds_lo is None or self.bounds_hi is None:
            return None
        width = self.bounds_hi - self.bounds_lo
        ok = np.isfinite(width) & (width > self.tol * self.mean_normal)
        out = np.full(width.shape, np.nan)
        out[ok] = self.spread[ok] / width[ok]
        return out

    @property
    def outside(self) -> int:
        """Number of (run, contact) forces outside the bounds by more than the slack (0 expected)."""
        if self.bounds_lo is None or self.bounds_hi is None:
            return 0
        F = self.forces[self.converged]
        slack = max(self.tol, BOUNDS_SLACK) * self.mean_normal
        bad = (F < self.bounds_lo - slack) | (F > self.bounds_hi + slack)
        return int(np.count_nonzero(bad & np.isfinite(self.bounds_lo)))

    def summary(self) -> dict[str, Any]:
        """Plain-dict summary (JSON-serialisable)."""
        rel = self.spread / self.mean_normal
        cov = self.coverage
        finite_cov = cov[np.isfinite(cov)] if cov is not None else np.empty(0)
        out: dict[str, Any] = {
            "n_runs": len(self.runs),
            "n_converged": int(self.converged.sum()),
            "mean_normal_force": self.mean_normal,
            "max_spread_over_mean": float(np.nanmax(rel)) if np.any(np.isfinite(rel)) else None,
            "mean_spread_over_mean": float(np.nanmean(rel)) if np.any(np.isfinite(rel)) else None,
            "contacts_that_vary": int(np.count_nonzero(rel > 10 * self.tol)),
            "bounds": self.bounds_message,
            "outside_bounds": self.outside,
        }
        if finite_cov.size:
            out["mean_coverage"] = float(finite_cov.mean())
            out["median_coverage"] = float(np.median(finite_cov))
            out["n_bounded_indeterminate"] = int(finite_cov.size)
        if self.bounds_hi is not None:
            out["n_unbounded"] = int(np.count_nonzero(np.isinf(self.bounds_hi)))
        return out


def transfer_spread(
    network: ContactNetwork | StaticProblem,
    n_starts: int = 4,
    orders: tuple[str, ...] = ("natural", "reversed", "random", "coloring"),
    friction: bool | None = None,
    method: str = "transfer",
    tol: float = 1e-8,
    max_iter: int | None = None,
    seed: int = 0,
    start_scale: float = 2.0,
    bounds: bool = True,
) -> SpreadReport:
    """Run the transfer relaxation from several starts and orders; the spread per contact.

    Parameters
    ----------
    network : ContactNetwork or StaticProblem
    n_starts : int
        Number of starts: zero forces, then ``n_starts - 1`` random ones.
    orders : tuple of str
        Sweep orders (:mod:`contactopt.static.transfer`).
    friction : bool or None
        None (default): as the network says, Coulomb cones when its ``mu > 0``
        came from a source, frictionless otherwise
        (:func:`contactopt.static.problem.static_problem`); True on a network
        without a friction coefficient raises :class:`OptionError`. A prebuilt
        problem fixes it.
    method : {"transfer", "transfer_accel"}
    tol : float
        Residual tolerance of every run (``solve_static``'s ``tol``).
    max_iter : int, optional
        Sweep cap per run.
    seed : int
        Seed of the random starts and of the ``"random"`` orders.
    start_scale : float
        Random normal forces are uniform in ``[0, start_scale * f_ref]``.
    bounds : bool
        Also compute the admissible range with :func:`force_bounds`.

    Returns
    -------
    SpreadReport

    Raises
    ------
    OptionError
        ``n_starts < 1``, an unknown order or method, ``start_scale <= 0``.

    Notes
    -----
    The admissible set :math:`\\{r \\in K : H r + F = 0\\}` is a polytope (or,
    with 3D friction, a convex set) whose dimension is at most the degree of
    indeterminacy ``h``; the relaxation's answers are points of it. The
    coverage compares the range they span with ``[lo_a, hi_a]``.

    Examples
    --------
    >>> from contactopt.library import square_packing
    >>> rep = transfer_spread(square_packing(2, mu=0.0), n_starts=2, orders=("natural",))
    >>> rep.outside, int(rep.converged.sum())
    (0, 2)
    """
    if isinstance(n_starts, bool) or not isinstance(n_starts, (int, np.integer)) or n_starts < 1:
        raise OptionError(f"transfer_spread: n_starts must be a positive integer, got {n_starts!r}")
    bad = [o for o in orders if o not in _ORDERS]
    if bad or not orders:
        raise OptionError(f"transfer_spread: orders must be a non-empty tuple of {', '.join(_ORDERS)}, got {orders!r}")
    if method not in ("transfer", "transfer_accel"):
        raise OptionError(f"transfer_spread: method must be 'transfer' or 'transfer_accel', got {method!r}")
    if not start_scale > 0:
        raise OptionError(f"transfer_spread: start_scale must be > 0, got {start_scale!r}")
    problem = static_problem(network, friction, "transfer_spread")
    n_c, m = problem.n_contacts, problem.m
    rng = np.random.default_rng(seed)
    starts: list[tuple[str, Any]] = [("zeros", "zeros")]
    for k in range(1, n_starts):
        R = np.zeros((n_c, m))
        R[:, 0] = rng.uniform(0.0, start_scale * problem.f_ref, n_c)
        starts.append((f"random {k}", R))
    forces: list[NDArray[np.float64]] = []
    runs: list[tuple[str, str]] = []
    status: list[Status] = []
    resid: list[float] = []
    iters: list[int] = []
    for label, init in starts:
        for j, order in enumerate(orders):
            opts: dict[str, Any] = {"initial": init, "order": order}
            if order == "random":
                opts["seed"] = int(seed) * 1000 + len(runs) + j
            res = solve_static(problem, method=method, tol=tol, max_iter=max_iter, options=opts)
            forces.append(res.normal.copy())
            runs.append((order, label))
            status.append(res.status)
            resid.append(res.equilibrium_residual())
            iters.append(res.iterations)
    F = np.array(forces)
    ok = np.array([s is Status.SOLVED for s in status], dtype=bool)
    if ok.any():
        run_lo, run_hi = F[ok].min(axis=0), F[ok].max(axis=0)
        pos = F[ok][F[ok] > 0]
        mean_n = float(pos.mean()) if pos.size else problem.f_ref
    else:
        run_lo = run_hi = np.full(n_c, np.nan)
        mean_n = problem.f_ref
    lo = hi = None
    if not bounds:
        message = "bounds not computed (bounds=False)"
    elif not ok.any():
        message = "bounds not computed: no run reached equilibrium"
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            fb = force_bounds(problem)
        if fb.report.status is Status.SOLVED:
            lo, hi = np.asarray(fb.lo, dtype=float), np.asarray(fb.hi, dtype=float)
            message = f"force_bounds ({fb.report.method}): {fb.report.message}"
        else:
            message = f"bounds unavailable: force_bounds ended {fb.report.status.value} ({fb.report.message})"
    return SpreadReport(forces=F, runs=runs, status=status, residual=np.array(resid),
                        iterations=np.array(iters, dtype=np.int64), run_lo=run_lo, run_hi=run_hi,
                        bounds_lo=lo, bounds_hi=hi, bounds_message=message, tol=tol, mean_normal=mean_n)
