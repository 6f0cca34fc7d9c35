"""Certificate verdicts agree across methods (issue 10, item 6).

On a strongly infeasible frictional problem every method that takes it says
``infeasible`` with a mechanism verified here from the network's own H and F;
on feasible ones every method says ``solved``. Before the Clarabel NNLS's dual
ray was a candidate, transfer said infeasible (dual-cone violation 7.7e-7)
and Clarabel inaccurate (1.06e-6, above CERT_TOL) on the first case.

Soundness (the work criterion of :mod:`contactopt.static.certify`): a
near-certificate of a feasible problem -- positive work, relative dual-cone
violation below CERT_TOL -- is refused, the registered infeasible cases clear
the margin, and force_bounds says infeasible only with a certificate.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest
import scipy.sparse as sp

from contactopt import equilibrium_matrix, library, load_vector, solve_static
from contactopt.static import METHODS, StaticProblem, Status, check_certificate
from contactopt.static.certify import CERT_TOL, FORCE_REACH, lp_certificate
from contactopt.testing import cases

INFEASIBLE = [dict(n=27, dim=3, seed=3), dict(n=16, dim=2, seed=1), dict(n=27, dim=3, seed=5)]
FEASIBLE = [dict(n=9, dim=2, seed=0), dict(n=8, dim=3, seed=1)]


def _runs(problem: StaticProblem) -> list[tuple[str, str]]:
    out = []
    for method, module in sorted(METHODS.items()):
        backend = importlib.import_module(module)
        for formulation in ("nnls", "feasibility", "min_norm"):
            if backend.unsupported(problem, formulation, method) is None:
                out.append((formulation, method))
    return out


@pytest.mark.parametrize("case", INFEASIBLE, ids=lambda c: f"n{c['n']}-d{c['dim']}-s{c['seed']}")
def test_infeasible_gravity_networks_every_method_says_infeasible(case):
    net = library.random_network(**case, mu=0.3, load="gravity")
    problem = StaticProblem.from_network(net, True)
    runs = _runs(problem)
    assert {"transfer", "transfer_accel", "clarabel", "cvxpy"} <= {m for _, m in runs}
    H, F = equilibrium_matrix(net, True), load_vector(net, True)
    verdicts = {}
    for formulation, method in runs:
        res = solve_static(net, formulation, method, friction=True, max_iter=20_000 if "transfer" in method else None)
        verdicts[f"{formulation}/{method}"] = res.status
        mech = res.mechanism
        assert mech is not None, f"{formulation}/{method}: {res.message}"
        u = (H.T @ mech.v).reshape(net.n_contacts, -1)
        viol = net.mu * np.linalg.norm(u[:, 1:], axis=1) - u[:, 0]
        assert viol.max() <= CERT_TOL * np.abs(u).max()
        assert float(F @ mech.v) > 0
    assert set(verdicts.values()) == {Status.INFEASIBLE}, verdicts


@pytest.mark.parametrize("case", FEASIBLE, ids=lambda c: f"n{c['n']}-d{c['dim']}-s{c['seed']}")
def test_feasible_random_networks_every_method_says_solved(case):
    net = library.random_network(**case, mu=0.5, load="consistent", friction_load=True)
    runs = _runs(StaticProblem.from_network(net, True))
    verdicts = {f"{f}/{m}": solve_static(net, f, m, friction=True, max_iter=200_000 if "transfer" in m else None).status
                for f, m in runs}
    assert set(verdicts.values()) == {Status.SOLVED}, verdicts


def test_clarabel_nnls_ray_is_exact_where_the_residual_is_not():
    """The tight NNLS's dual ray verifies with a violation far below CERT_TOL."""
    net = library.random_network(n=27, dim=3, seed=3, mu=0.3, load="gravity")
    res = solve_static(net, "nnls", "clarabel", friction=True)
    assert res.status is Status.INFEASIBLE and res.mechanism is not None
    assert res.mechanism.dual_violation <= 1e-2 * CERT_TOL


@pytest.mark.parametrize("formulation,method", [("feasibility", "highs"), ("feasibility", "clarabel"),
                                                ("min_norm", "osqp")])
def test_record_says_which_solver_produced_r(formulation, method):
    """An infeasible constrained formulation keeps the certificate search's NNLS forces: r_source says so."""
    net = library.hole_in_load_path()
    res = solve_static(net, formulation, method, friction=False)
    assert res.status is Status.INFEASIBLE and res.method == method
    assert res.r_source == "clarabel_nnls" and res.summary()["r_source"] == "clarabel_nnls"
    assert "forces from clarabel_nnls" in str(res) and "the tight Clarabel NNLS minimiser" in res.message
    # they are the NNLS minimiser: the same residual norm as the NNLS solved directly
    direct = solve_static(net, "nnls", "clarabel", friction=False, tol=1e-8)
    assert direct.r_source == "clarabel"
    assert res.residual_norm() == pytest.approx(direct.residual_norm(), rel=1e-6)


# ----------------------------------------------- soundness: near-certificates
def _relaxed_farkas(problem: StaticProblem, eta: float) -> np.ndarray:
    """``max F.v`` s.t. every contact's dual-cone violation of ``H^T v`` is <= eta, ``|v| <= 1`` (an LP).

    On a feasible problem the exact LP (eta = 0) has optimum 0; relaxed, it
    returns the best near-certificate: positive work, violation eta.
    """
    from scipy.optimize import linprog

    HT = problem.H.T.tocsr()
    if problem.m == 1:
        rows = -HT  # u_n >= -eta
    else:  # 2D Coulomb: u_n -+ mu u_t >= -eta
        n_rows, t_rows = HT[0::2], HT[1::2]
        mu = sp.diags(problem.mu)
        rows = -sp.vstack([n_rows - mu @ t_rows, n_rows + mu @ t_rows]).tocsr()
    res = linprog(-problem.F, A_ub=rows, b_ub=np.full(rows.shape[0], eta), bounds=(-1.0, 1.0), method="highs")
    assert res.status == 0, res.message
    return np.asarray(res.x, dtype=float)


NEAR = {"fig8_6x5-frictionless": (lambda: library.fig8_network(nx=6, ny=5), False),
        # the box bound lets the rattler's free motion make max |H^T v| of order 1, hence the small relative violation
        "square_with_rattler-coulomb": (lambda: cases.get("square_with_rattler-coulomb").network(), True)}


@pytest.mark.parametrize("name", sorted(NEAR))
def test_near_certificate_of_a_feasible_problem_is_not_certified(name):
    """A v with positive work and a relative dual-cone violation far below CERT_TOL -- what the old test
    accepted -- on a problem that has a static solution: the work is what that solution's forces allow
    through the violation, and check_certificate refuses it."""
    build, friction = NEAR[name]
    problem = StaticProblem.from_network(build(), friction)
    sol = solve_static(problem, "feasibility", "highs" if problem.m == 1 else "clarabel", tol=1e-9)
    assert sol.status is Status.SOLVED
    v = _relaxed_farkas(problem, 1e-8)
    u = problem.H.T @ v
    delta = problem.dual_cone_violation(u)
    work = float(problem.F @ v)
    # the old conditions hold: work above round-off, relative violation below CERT_TOL
    assert work > 1e-10 * np.linalg.norm(problem.F) * np.linalg.norm(v) > 0
    assert 0 < delta.max() <= 1e-1 * CERT_TOL * np.abs(u).max()
    assert check_certificate(problem, v, reach=0.0) is not None
    # Farkas: any static solution r bounds the work by sum_a r_n delta_a
    rn = sol.r_scaled.reshape(-1, problem.m)[:, 0]
    assert work <= float(rn @ delta) * (1 + 1e-6)
    margin = work / (np.abs(problem.F).sum() * delta.sum())
    assert margin < 1.0 < FORCE_REACH  # the reach is below the total load: the load's own forces can do it
    assert check_certificate(problem, v) is None


def test_lp_certificates_of_an_infeasible_case_verify_exact_and_relaxed():
    """On an infeasible problem the exact Farkas LP certificate verifies, and so does the relaxed LP's
    (violation up to 1e-12 per contact): the work stays of the order of the load as the violation vanishes."""
    problem = StaticProblem.from_network(library.hole_in_load_path(), False)
    v = lp_certificate(problem)
    assert v is not None
    mech = check_certificate(problem, v)
    assert mech is not None and mech.work > 0
    near = _relaxed_farkas(problem, 1e-12)
    delta = problem.dual_cone_violation(problem.H.T @ near)
    assert float(problem.F @ near) > FORCE_REACH * np.abs(problem.F).sum() * delta.sum()
    assert check_certificate(problem, near) is not None


@pytest.mark.parametrize("case", cases.select("infeasible"), ids=lambda c: c.name)
def test_infeasible_cases_clear_the_reach(case):
    """The mechanism of every registered infeasible case, re-measured from the unscaled H and F: any static
    solution would need a normal force above FORCE_REACH times the total load."""
    net = case.network()
    res = solve_static(net, "nnls", "clarabel", friction=case.friction)
    assert res.status is Status.INFEASIBLE and res.mechanism is not None, res.message
    H, F = equilibrium_matrix(net, case.friction), load_vector(net, case.friction)
    scale = res.problem.dofs.scale  # torque rows in force units: tau / R
    v = res.mechanism.v
    delta = res.problem.dual_cone_violation(H.T @ v)
    work = float(F @ v)
    assert work > 0
    assert work > FORCE_REACH * float(np.abs(F / scale).sum()) * float(delta.sum())


@pytest.mark.slow
def test_fig8_osqp_near_certificate_is_inaccurate_not_infeasible():
    """The finding: OSQP's NNLS on the suite's fig8_80x56 (feasible: HiGHS reaches 3.4e-13) stops at
    residual 1.9e-6; its residual, relative dual-cone violation 1.4e-7, was certified as a mechanism of 84
    particles. Its work is 0.008 times the total load times the summed violation, not FORCE_REACH times."""
    net = library.fig8_network(nx=80, ny=56)
    res = solve_static(net, "nnls", "osqp")
    assert res.status is Status.INACCURATE and res.mechanism is None, res.message
    assert "a static solution exists" in res.message
    problem = res.problem
    v = problem.residual(res.r_scaled)
    delta = problem.dual_cone_violation(problem.H.T @ v)
    assert float(problem.F @ v) < 1e-1 * np.abs(problem.F).sum() * delta.sum()


def test_force_bounds_needs_a_certificate_for_infeasible(monkeypatch):
    """A backend's infeasible verdict on a feasible problem is inaccurate, not infeasible."""
    from contactopt import force_bounds
    from contactopt.static import bounds

    def says_infeasible(self, cols, sign, attempt=0):
        return "infeasible", None, np.nan, 0

    monkeypatch.setattr(bounds._HighsBounds, "run", says_infeasible)
    with pytest.warns(RuntimeWarning, match="said infeasible but no certificate verifies"):
        b = force_bounds(library.disk_in_corner(), friction=False, method="highs")
    assert b.report.status is Status.INACCURATE
    monkeypatch.undo()
    with pytest.warns(RuntimeWarning, match="no static solution"):
        b = force_bounds(library.one_sided_support(), friction=False, method="highs")
    assert b.report.status is Status.INFEASIBLE
