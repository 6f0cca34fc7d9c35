"""Certificate verdicts agree across methods (issue 10, item 6).

On a strongly infeasible frictional problem every method that takes it says
``infeasible`` with a mechanism verified here from the network's own H and F;
on feasible ones every method says ``solved``. Before the Clarabel NNLS's dual
ray was a candidate, transfer said infeasible (dual-cone violation 7.7e-7)
and Clarabel inaccurate (1.06e-6, above CERT_TOL) on the first case.
"""

from __future__ import annotations

import importlib

import numpy as np
import pytest

from contactopt import equilibrium_matrix, library, load_vector, solve_static
from contactopt.static import METHODS, StaticProblem, Status
from contactopt.static.certify import CERT_TOL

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
