"""Infeasibility certificates: check a candidate mechanism, or find one.

No static solution exists when the NNLS optimum ``min 1/2 ||H r + F||^2, r in
K`` is positive. Its residual ``v = H r* + F`` then satisfies (optimality)
``H^T v in K*`` and ``r* . H^T v = 0``, hence ``F . v = ||v||^2 > 0``: a
virtual velocity compatible with the contacts along which the loads do
positive work. :func:`check_certificate` verifies a candidate ``v`` from the
problem alone; :func:`find_mechanism` takes the residual of a best-effort
solution; if it does not verify, for polyhedral cones (frictionless, 2D
friction) it solves the exact Farkas LP with HiGHS, and otherwise the NNLS
with Clarabel, whose dual ray (then residual) is the candidate. For 3D cones a
weakly infeasible problem may have no certificate: the solve is then reported
as inaccurate, not infeasible.

Criterion
---------
A computed ``v`` is never exactly in the dual cone, and a small violation is
enough to make a feasible problem look infeasible. Let ``u_a`` be contact
``a``'s part of ``u = H^T v`` and ``delta_a >= 0`` its dual-cone violation
(:meth:`StaticProblem.dual_cone_violation`: ``max(0, -u_n)`` frictionless,
``max(0, mu ||u_t|| - u_n)`` Coulomb). For every ``r_a`` in ``K_a``,
``r_a . u_a >= r_n u_n - mu r_n ||u_t|| >= -r_{a,n} delta_a``, so any static
solution (``r in K``, ``H r + F = 0``) obeys

.. math::  F \\cdot v = -r \\cdot H^T v \\le \\sum_a r_{a,n} \\delta_a
           \\le \\max_a r_{a,n} \\sum_a \\delta_a .

A ``v`` with positive work is therefore only a proof that every static
solution needs a normal force of at least ``F.v / sum_a delta_a`` (its
reach). A solver's near-certificate of a feasible problem reaches about the
forces of that problem's solutions: on ``library.fig8_network(nx=80, ny=56)``
(feasible; HiGHS residual 3.4e-13) the residual of OSQP's NNLS has ``F.v =
1.6e-11`` and a relative violation of 1.4e-7, below ``CERT_TOL``, but
``sum_a delta_a = 2.5e-11``: a reach of 0.64 ``f_ref``, while HiGHS's
solution has forces up to 8.8 and the total load is ``L = sum_k |F_k| = 80``.
:func:`check_certificate` accepts ``v`` only when

.. math::  F \\cdot v > \\rho \\, L \\sum_a \\delta_a ,
           \\qquad L = \\sum_k |F_k| , \\quad \\rho = 10^3 \\ (\\mathrm{FORCE\\_REACH}),

in the scaled units of :class:`StaticProblem` (forces in ``f_ref``, rotation
rows divided by the radius), besides ``F.v > 1e-10 ||F|| ||v||`` (above
round-off) and ``max_a delta_a <= CERT_TOL max |u|``. An accepted ``v``
proves that every static solution would need a normal force above ``rho``
times the total load (a disk wedged in a V needs ``1 / (2 sin theta)`` times
its weight: a half-angle below 5e-4 rad); an exact certificate (``delta =
0``) proves infeasibility outright. The margin ``F.v / (L sum_a delta_a)``
does not depend on ``f_ref`` nor on the length of ``v``. Measured on the
infeasible cases of the test suite (library, :mod:`contactopt.testing.cases`,
random gravity packings, backbone and DEM samples), the smallest margin
of an accepted candidate per method: 1.2e5 transfer (its stalled residuals),
4.2e5 transfer_accel, 1.1e6 clarabel, 1.6e7 osqp, 8.5e10 cvxpy, 7e13 highs
(the LP certificate; exact on every frictionless DEM sample). Rejected:
0.008 for the fig8 near-certificate and below 0.2 for the relaxed
Farkas LP (violation 1e-8 per contact) of small feasible networks
(tests/test_static_certificates.py). A candidate that fails falls back as
above; a problem with neither a solution nor a verified certificate is
``inaccurate``, never ``infeasible``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from .problem import StaticProblem
from .result import Mechanism

__all__ = ["check_certificate", "find_mechanism", "lp_certificate", "CERT_TOL", "FORCE_REACH"]

CERT_TOL = 1e-6
"""Largest relative dual-cone violation accepted for a certificate."""

FORCE_REACH = 1e3
"""Least normal force, in units of the total load, that a certificate must rule
out: ``F.v > FORCE_REACH * sum|F| * sum_a delta_a`` (module docstring)."""


def check_certificate(
    problem: StaticProblem, v: NDArray[np.float64], tol: float = CERT_TOL, reach: float = FORCE_REACH
) -> Mechanism | None:
    """The :class:`Mechanism` for scaled virtual velocity ``v`` if it proves infeasibility.

    Conditions (module docstring, "Criterion"), with ``u = H^T v`` and
    ``delta_a`` contact ``a``'s dual-cone violation of ``u``:

    * ``F . v > 0`` by more than round-off (``> 1e-10 ||F|| ||v||``);
    * ``max_a delta_a <= tol * max |u|`` (``max |u| = 0`` allowed: a pure
      load imbalance on a free DOF);
    * ``F . v > reach * sum_k |F_k| * sum_a delta_a``: any static solution
      would need a normal force above ``reach`` times the total load.

    Parameters
    ----------
    problem : StaticProblem
    v : (n_dof,) ndarray
        Candidate, in the problem's scaled units.
    tol : float
        Largest relative dual-cone violation.
    reach : float
        :data:`FORCE_REACH`: the force, in units of the total load, below which
        the candidate must exclude every static solution.

    Returns
    -------
    Mechanism or None
        The mechanism (physical units) when ``v`` verifies, else None.
    """
    v = np.asarray(v, dtype=float)
    work = float(problem.F @ v)
    scale = float(np.linalg.norm(problem.F) * np.linalg.norm(v))
    if not (work > 1e-10 * scale and work > 0):
        return None
    u = problem.H.T @ v
    umax = float(np.abs(u).max(initial=0.0))
    delta = problem.dual_cone_violation(u)
    viol = float(delta.max(initial=0.0))
    rel = max(0.0, viol / umax) if umax > 0 else 0.0
    if rel > tol:
        return None
    if not work > reach * float(np.abs(problem.F).sum()) * float(delta.sum()):
        return None  # a near-certificate: a feasible problem's solution could do this work (module docstring)
    # physical virtual velocity: Ht^T v = H^T (D v), so v_phys = D v
    vphys = v / problem.dofs.scale
    speed = np.abs(v)  # translation entries are velocities; rotation rows are |w| R
    vmax = float(speed.max())
    moving_dofs = speed > Mechanism.MOVING_TOL * vmax
    bodies = problem.dofs.body[moving_dofs]
    moving = np.unique(bodies[bodies >= 0])
    tmax = float(np.abs(vphys[problem.dofs.kind == 0]).max(initial=0.0)) or vmax
    n_p = problem.network.n_particles if problem.network is not None else int(problem.dofs.particle_translation.shape[0])
    return Mechanism(
        v=vphys / tmax,
        work=work * problem.f_ref / tmax,
        dual_violation=rel,
        moving=moving.astype(np.int64),
        n_particles=n_p,
    )


def lp_certificate(problem: StaticProblem) -> NDArray[np.float64] | None:
    """Exact Farkas certificate of a polyhedral problem by an LP (HiGHS).

    ``max F . v`` subject to ``H^T v in K*`` and ``-1 <= v <= 1``, with ``K* =
    {G^T y : y >= 0}`` for the polyhedral cone ``K = {r : G r >= 0}``
    (frictionless: ``H^T v >= 0``). A positive optimum proves infeasibility.
    """
    from scipy.optimize import linprog

    from .cones import is_polyhedral, linear_rows

    if not is_polyhedral(problem):
        return None
    n_dof = problem.n_dof
    HT = problem.H.T.tocsr()
    if problem.m == 1:
        res = linprog(-problem.F, A_ub=-HT, b_ub=np.zeros(HT.shape[0]), bounds=(-1.0, 1.0), method="highs")
        v = res.x if res.status == 0 else None
    else:
        G = linear_rows(problem)
        A_eq = sp.hstack([HT, -G.T.tocsr()], format="csr")
        c = np.concatenate([-problem.F, np.zeros(G.shape[0])])
        bounds = [(-1.0, 1.0)] * n_dof + [(0.0, None)] * G.shape[0]
        res = linprog(c, A_eq=A_eq, b_eq=np.zeros(A_eq.shape[0]), bounds=bounds, method="highs")
        v = res.x[:n_dof] if res.status == 0 else None
    if v is None or not (-res.fun > 1e-9 * float(np.abs(problem.F).sum())):
        return None
    return np.asarray(v, dtype=float)


def find_mechanism(
    problem: StaticProblem,
    r: NDArray[np.float64] | None = None,
    certificate: NDArray[np.float64] | None = None,
    need_forces: bool = False,
) -> tuple[Mechanism | None, NDArray[np.float64] | None]:
    """A verified mechanism for a problem that a solve left unbalanced.

    Candidates, in order: a backend's own ``certificate`` (e.g. a Farkas ray);
    the residual of ``r``; then a tight Clarabel NNLS -- if it reaches
    equilibrium the problem is feasible (the failed solve was only
    inaccurate) and the search ends there, which spares the Farkas LP its
    slowest, degenerate case (257 s on the 15 000-disk Fig. 8 network);
    otherwise, for polyhedral cones, the exact LP certificate
    (:func:`lp_certificate`), then the tight NNLS's dual ray (the multiplier
    of ``y = H r + F``, in ``K*`` to Clarabel's dual tolerance: the polished
    residual direction, :mod:`contactopt.static.clarabel_`), and last the
    NNLS residual. Every method whose own candidate does not verify ends on
    the same tight NNLS, so the verdict does not depend on the method's
    accuracy.

    Parameters
    ----------
    r : scaled reactions of the failed solve, or None.
    certificate : a backend's candidate virtual velocity (scaled), or None.
    need_forces : also compute the NNLS minimiser, the best-effort forces of an
        infeasible problem (when ``r`` is not already an NNLS iterate).

    Returns
    -------
    mechanism : Mechanism or None
    r_nnls : ndarray or None
        The scaled NNLS minimiser when it was computed.
    """
    from . import clarabel_

    mech = None
    for cand in (certificate, None if r is None else problem.residual(r)):
        if cand is not None and mech is None:
            mech = check_certificate(problem, cand)
    if mech is not None and not need_forces:
        return mech, None
    r_nnls, ray = clarabel_.solve_nnls_exact(problem)
    if mech is not None:
        return mech, r_nnls
    if problem.equilibrium_residual(r_nnls) <= CERT_TOL and problem.cone_violation(r_nnls) <= CERT_TOL:
        return None, r_nnls  # a static solution exists: nothing to certify
    v = lp_certificate(problem)  # exact for polyhedral cones (None otherwise)
    for cand in (v, ray, problem.residual(r_nnls)):
        if cand is not None and mech is None:
            mech = check_certificate(problem, cand)
    return mech, r_nnls
