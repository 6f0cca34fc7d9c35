"""The front door for static forces: :func:`solve_static`.

Formulations (docs/design.md section 3; ``K`` the cone of each contact)
------------------------------------------------------------------
``"nnls"``
    ``min 1/2 ||H r + F||^2`` over ``r in K``: zero at a static solution,
    positive when none exists (its residual is then the mechanism).
``"feasibility"``
    find ``r in K`` with ``H r + F = 0``.
``"min_norm"``
    ``min 1/2 ||r||^2`` subject to the feasibility constraints.
``"min_compliance"``
    ``min 1/2 r^T C r``, ``C = diag(1/k_n)`` (option ``stiffness``), subject
    to the same: the small-strain elastic limit of linear springs.
``"nearest"``
    ``min 1/2 ||r - r_ref||^2`` subject to the same (option ``reference``, an
    (n_c, m) array of forces in newtons; default the network's own forces): the
    admissible force set closest to measured forces.

Methods
-------
``"transfer"`` (the paper's relaxation, projected Gauss--Seidel on NNLS),
``"transfer_accel"`` (its accelerated variant), ``"clarabel"``, ``"osqp"``,
``"highs"`` (scipy's linprog), ``"cvxpy"``, ``"scipy_nnls"`` and
``"newton_amg"`` (the strictly convex selections on particle-space multigrid,
with and without friction: the method that scales to 10^6 contacts,
docs/static.md "Scaling"). Default:
``clarabel`` for every formulation, by measurement
(``benchmarks/static_defaults.py``, table in docs/static.md, "Default
methods"): over the full Fig. 8 network and the seven DEM samples of
tests/data, with and without friction, at ``tol=1e-6``, Clarabel is the only
method that reaches the tolerance (or proves infeasibility) on all 15
problems for ``nnls`` and the fastest of those that do for the others
(feasibility 7.9 s in all against 33.7 s for cvxpy; HiGHS has no 3D cones
and took 161 s on Fig. 8). The paper's relaxation is ``method="transfer"``
(the demo runs it); it is faster than Clarabel on the frictionless Fig. 8
lattice but misses 1e-6 within 20 000 sweeps on five frictional packings.

Which admissible forces a method returns
----------------------------------------
A hyperstatic packing has a set of admissible forces, not one; ``nnls`` and
``feasibility`` only ask for a member of it, and which member comes back
depends on the method:

* ``feasibility`` with ``highs``: an LP vertex. The objective ``min sum_a
  r_a,n`` (option ``objective``) selects a vertex of least total normal
  force, with at most ``rank(H)`` non-zero components -- an isostatic
  sub-network carrying the load; most hyperstatic contacts get exactly zero.
  On ``library.fig8_network(nx=60, ny=40)`` (6461 contacts, frictionless)
  60.9 % of the normal forces are <= 1e-6 <N> against 6.3 % with Clarabel
  feasibility (docs/static.md, "Measured alternatives").
* ``feasibility`` with ``clarabel`` (or ``cvxpy``): a solver-dependent
  interior point of the admissible set (objective zero: whichever point the
  interior-point path reaches first, close to its analytic centre).
* ``nnls`` with ``transfer``/``transfer_accel`` (and the other NNLS
  methods): the limit of the relaxation from its start (option ``initial``,
  default zero forces) in its sweep order; it depends on both
  (:func:`contactopt.static.spread.transfer_spread` measures how much).
* ``min_norm`` and ``min_compliance`` (and ``nearest``): the unique
  minimiser of a strictly convex objective, the same for every method up to
  ``tol``. Use these named selections when analysing force statistics such
  as P(N): the others answer "some admissible forces", and their statistics
  are those of the method.

Tolerance
---------
``tol`` has one meaning for every method: the target of
:meth:`StaticResult.equilibrium_residual`, the largest per-body residual
``max(|f|, |tau|/R)`` over the mean normal force ``<N>``. A result is ``solved``
only when contactopt's own residual and cone violation are both <= ``tol``,
whatever the backend said. Otherwise an infeasibility certificate is sought
(:mod:`contactopt.static.certify`): ``infeasible`` when one verifies, else the
backend's ``max_iter``/``numerical_error``, or ``inaccurate`` -- the message
then says whether a static solution exists (the certificate search's tight
NNLS reached equilibrium). The forces of an infeasible constrained
formulation (which has no admissible forces) are the NNLS minimiser of that
search, the best effort; :attr:`StaticResult.r_source` then says
``"clarabel_nnls"``. In every other case ``r`` is the method's own result
(``r_source == method``).
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import OptionError
from ..network import ContactNetwork
from .certify import CERT_TOL, find_mechanism
from .problem import StaticProblem, static_problem
from .result import RawSolution, StaticResult, Status

__all__ = ["solve_static", "FORMULATIONS", "METHODS", "default_method", "NNLS_SOURCE"]

NNLS_SOURCE = "clarabel_nnls"
"""``StaticResult.r_source`` when the forces are the certificate search's tight
Clarabel NNLS minimiser rather than the method's own."""

FORMULATIONS = ("nnls", "feasibility", "min_norm", "min_compliance", "nearest")

METHODS: dict[str, str] = {
    "transfer": "contactopt.static.transfer",
    "transfer_accel": "contactopt.static.transfer",
    "clarabel": "contactopt.static.clarabel_",
    "osqp": "contactopt.static.osqp_",
    "highs": "contactopt.static.highs_",
    "cvxpy": "contactopt.static.cvxpy_",
    "scipy_nnls": "contactopt.static.nnls_",
    "newton_amg": "contactopt.static.newton_amg",
}
"""Method name -> backend module. A backend module defines ``OPTIONS`` (valid
option keys with one-line descriptions), ``unsupported(problem, formulation,
method) -> str | None`` (a reason, or None when it can solve it) and
``solve(problem, formulation, method, tol, max_iter, callback, options) ->
RawSolution`` (scaled units). A backend that iterates in Python and calls
the callback itself sets ``ITERATES = True``; for the others (one call into a
compiled solver) :func:`solve_static` calls it once, with the final iterate."""

COMMON_OPTIONS = {
    "stiffness": "normal contact stiffness k_n (scalar or per contact) for min_compliance",
    "tangential_stiffness": "tangential stiffness k_t (scalar or per contact) for min_compliance (default k_n)",
    "reference": "reference forces (n_c, m) in newtons for 'nearest' (default: the network's forces)",
    "f_ref": "force unit of the scaled problem (default: load per loaded contact)",
}


def default_method(formulation: str) -> str:
    """The documented default method of a formulation: ``"clarabel"`` for all (module docstring)."""
    if formulation not in FORMULATIONS:
        raise OptionError(f"default_method: unknown formulation {formulation!r}; available: {', '.join(FORMULATIONS)}")
    return "clarabel"


def _backend(method: str) -> Any:
    if method not in METHODS:
        raise OptionError(f"solve_static: unknown method {method!r}; available: {', '.join(sorted(METHODS))}")
    return importlib.import_module(METHODS[method])


def solve_static(
    network: ContactNetwork | StaticProblem,
    formulation: str = "nnls",
    method: str | None = None,
    friction: bool | None = None,
    tol: float = 1e-6,
    max_iter: int | None = None,
    callback: Callable[[dict[str, Any]], None] | None = None,
    options: dict[str, Any] | None = None,
) -> StaticResult:
    """Contact forces in static equilibrium, or a proof that none exist.

    Parameters
    ----------
    network : ContactNetwork or StaticProblem
        The contact network (with its loads), or a prebuilt problem.
    formulation : str
        One of :data:`FORMULATIONS` (module docstring); default ``"nnls"``.
    method : str, optional
        One of :data:`METHODS`; default :func:`default_method`.
    friction : bool or None
        None (default): as the network says -- Coulomb cones with its ``mu``
        when ``mu > 0`` came from a source (a file, a parameter file, an
        argument; :attr:`ContactNetwork.friction_source`), frictionless
        otherwise. True: Coulomb cones; an error on a network whose ``mu`` is 0
        or came from no source. False: frictionless. A prebuilt problem fixes
        the friction: None, or the value it was built with.
    tol : float
        Target largest per-body residual ``max(|f|, |tau|/R) / <N>``.
    max_iter : int, optional
        Iteration cap (sweeps, IPM iterations); backend default when None.
    callback : callable, optional
        Called after each iteration (sweep) with a dict of the iterate's
        figures (keys at least ``iteration`` and ``residual``); raising
        ``StopIteration`` ends the solve with status ``stopped``.
    options : dict, optional
        Backend settings; unknown keys raise an error listing the valid ones.

    Returns
    -------
    StaticResult
        ``.r`` (n_c, m) in newtons, ``.status``, ``.mechanism`` when infeasible,
        ``.r_source`` (the solver that produced ``r``: the method, or the
        certificate search's NNLS for an infeasible constrained formulation),
        ``.friction`` and ``.friction_source``, and methods that recompute the
        residuals from the problem.

    Raises
    ------
    OptionError
        Unknown formulation, method or option; a method that cannot solve the
        formulation (the message says which can); ``friction=True`` on a
        network without a friction coefficient (the message names the
        reader's ``mu=`` option), or a ``friction`` that contradicts a
        prebuilt problem.

    Examples
    --------
    >>> from contactopt.library import disk_in_corner
    >>> res = solve_static(disk_in_corner(), method="clarabel", formulation="feasibility", friction=False)
    >>> res.status.value, round(float(res.r[0, 0]), 6)
    ('solved', 0.707107)
    """
    if formulation not in FORMULATIONS:
        raise OptionError(f"solve_static: unknown formulation {formulation!r}; available: {', '.join(FORMULATIONS)}")
    if not (np.isfinite(tol) and tol > 0):
        raise OptionError(f"solve_static: tol must be a positive number, got {tol}")
    opts = dict(options or {})
    t0 = time.perf_counter()
    problem = static_problem(network, friction, "solve_static", stiffness=opts.get("stiffness"),
                             f_ref=opts.get("f_ref"), tangential_stiffness=opts.get("tangential_stiffness"))
    if formulation == "min_compliance" and problem.compliance is None:
        raise OptionError("solve_static: formulation 'min_compliance' needs options={'stiffness': k_n}")
    method = default_method(formulation) if method is None else method
    backend = _backend(method)
    valid = {**COMMON_OPTIONS, **backend.OPTIONS}
    unknown = sorted(set(opts) - set(valid))
    if unknown:
        raise OptionError(
            f"solve_static: unknown option(s) {unknown} for method {method!r}; valid: {', '.join(sorted(valid))}"
        )
    reason = backend.unsupported(problem, formulation, method)
    if reason is not None:
        able = [m for m in sorted(METHODS) if _backend(m).unsupported(problem, formulation, m) is None]
        raise OptionError(f"solve_static: method {method!r} cannot solve {formulation!r}: {reason}; "
                          f"methods that can: {', '.join(able)}")
    if formulation == "nearest":
        ref = opts.get("reference")
        if ref is None:
            if problem.network is None or problem.network.forces is None:
                raise OptionError("solve_static: 'nearest' needs options={'reference': forces} or a network with forces")
            ref = problem.network.forces[:, : problem.m]
        opts["reference"] = _reference(ref, problem)
    build = time.perf_counter() - t0
    t1 = time.perf_counter()
    iterates = getattr(backend, "ITERATES", False)
    raw: RawSolution = backend.solve(problem, formulation, method, tol, max_iter, callback if iterates else None, opts)
    if callback is not None and not iterates:
        try:
            callback({"iteration": raw.iterations, "residual": problem.equilibrium_residual(raw.r), "r": raw.r})
        except StopIteration:
            raw = RawSolution(raw.r, Status.STOPPED, "stopped by callback", raw.iterations, raw.info)
    return _finish(problem, raw, formulation, method, tol, build, time.perf_counter() - t1)


def _reference(ref: ArrayLike, problem: StaticProblem) -> np.ndarray:
    arr = np.asarray(ref, dtype=float)
    arr = arr.reshape(problem.n_contacts, -1)
    if arr.shape[1] < problem.m:
        arr = np.hstack([arr, np.zeros((arr.shape[0], problem.m - arr.shape[1]))])
    return arr[:, : problem.m].ravel() / problem.f_ref


def _finish(
    problem: StaticProblem, raw: RawSolution, formulation: str, method: str, tol: float,
    build: float, solve: float,
) -> StaticResult:
    r = np.asarray(raw.r, dtype=float).ravel()
    status, message, mech = raw.status, raw.message, None
    r_source = method
    ok = (
        np.all(np.isfinite(r))
        and problem.equilibrium_residual(r) <= tol
        and problem.cone_violation(r) <= tol
    )
    if status is Status.STOPPED:
        pass
    elif ok:
        if status is not Status.SOLVED:
            message = f"{message} (residual {problem.equilibrium_residual(r):.2e} <N> meets tol)"
        status = Status.SOLVED
    else:
        t2 = time.perf_counter()
        mech, r_nnls = find_mechanism(problem, r if np.all(np.isfinite(r)) else None,
                                      raw.info.get("certificate"), need_forces=formulation != "nnls")
        solve += time.perf_counter() - t2
        if mech is not None:
            if r_nnls is not None and formulation != "nnls":
                r = r_nnls  # best effort of a constrained formulation; an NNLS backend's r already is one
                r_source = NNLS_SOURCE
            status = Status.INFEASIBLE
            message = (f"no static solution: the loads do positive work along a mechanism of "
                       f"{mech.moving_particles.size} particles (backend said: {raw.message})"
                       + ("; forces: the tight Clarabel NNLS minimiser" if r_source != method else ""))
        else:
            if not np.all(np.isfinite(r)):
                status = Status.NUMERICAL_ERROR
            elif status in (Status.SOLVED, Status.INFEASIBLE):
                status = Status.INACCURATE
            exists = (r_nnls is not None and problem.equilibrium_residual(r_nnls) <= CERT_TOL
                      and problem.cone_violation(r_nnls) <= CERT_TOL)
            message = (f"{raw.message}; contactopt residual {problem.equilibrium_residual(r):.2e} <N>, "
                       f"cone violation {problem.cone_violation(r):.2e} (tol {tol:g}), "
                       + ("not solved, but a static solution exists (a tight Clarabel NNLS reaches equilibrium)"
                          if exists else "no certificate verified"))
    R = r.reshape(problem.n_contacts, problem.m) * problem.f_ref
    return StaticResult(
        r=R, status=status, message=message, method=method, formulation=formulation,
        iterations=raw.iterations, build_time=build, solve_time=solve, problem=problem, tol=tol,
        mechanism=mech, info=raw.info, r_source=r_source,
    )
