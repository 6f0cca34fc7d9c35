"""The multilevel static method ``newton_amg`` (interior point, then semismooth Newton on AMG-CG).

Its answers are the strictly convex selections, so they are checked against
Clarabel's: the same objective value, the same forces to the solvers'
accuracy, and the admissibility asserts of the testing kit; on the registered
cases, with and without friction, it agrees with the hand verdicts (solved or infeasible with
a verified mechanism).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import contactopt as co
from contactopt import library, solve_static
from contactopt.errors import OptionError
from contactopt.static import StaticProblem, Status
from contactopt.testing import assert_admissible, cases

DATA = Path(__file__).parent / "data"


def _mean(r: np.ndarray) -> float:
    return float(r[r > 0].mean())


@cases.parametrize()
def test_registered_cases(case):
    net = case.network()
    res = solve_static(net, "min_norm", "newton_amg", friction=case.friction)
    if case.feasible:
        assert res.status is Status.SOLVED, res.message
        assert_admissible(net, res.r, friction=case.friction)
        ref = solve_static(net, "min_norm", "clarabel", friction=case.friction)
        assert float((res.r**2).sum()) <= float((ref.r**2).sum()) * (1 + 1e-6) + 1e-12
    else:
        assert res.status is Status.INFEASIBLE, res.message
        assert res.mechanism is not None


@pytest.mark.parametrize("network", [lambda: library.fig8_network(nx=24, ny=16),
                                     lambda: library.fcc_network(4, 4, 4)], ids=["fig8", "fcc"])
def test_min_norm_matches_clarabel(network):
    net = network()
    res = solve_static(net, "min_norm", "newton_amg", friction=False, tol=1e-8)
    ref = solve_static(net, "min_norm", "clarabel", friction=False, tol=1e-8)
    assert res.status is Status.SOLVED and res.equilibrium_residual() <= 1e-8
    assert np.all(res.r >= 0)
    # the minimiser is unique: both are within their accuracy of it
    assert np.abs(res.r - ref.r).max() <= 1e-3 * _mean(ref.r)
    n_amg, n_ref = float((res.r**2).sum()), float((ref.r**2).sum())
    assert n_amg <= n_ref * (1 + 1e-7)
    assert n_amg >= n_ref * (1 - 1e-5)
    assert res.info["phase1_iterations"] > 0 and res.info["phase2_iterations"] > 0


def test_nearest_to_an_admissible_reference_returns_it():
    net = library.fig8_network(nx=12, ny=8)
    target = solve_static(net, "feasibility", "clarabel", friction=False, tol=1e-9).r  # an interior point
    res = solve_static(net, "nearest", "newton_amg", friction=False, tol=1e-9, options={"reference": target})
    assert res.status is Status.SOLVED
    assert np.abs(res.r - target).max() <= 1e-5 * _mean(target)


def test_min_compliance_matches_clarabel():
    net = library.fig8_network(nx=12, ny=8, seed=2)
    k = np.random.default_rng(0).uniform(0.5, 2.0, net.n_contacts) * 1e6
    opts = {"stiffness": k}
    res = solve_static(net, "min_compliance", "newton_amg", friction=False, tol=1e-9, options=opts)
    ref = solve_static(net, "min_compliance", "clarabel", friction=False, tol=1e-9, options=opts)
    assert res.status is Status.SOLVED
    assert np.abs(res.r - ref.r).max() <= 1e-3 * _mean(ref.r)
    c = 1.0 / k
    assert float((c * res.r[:, 0] ** 2).sum()) <= float((c * ref.r[:, 0] ** 2).sum()) * (1 + 1e-7)


def test_feasibility_is_solved_as_min_norm():
    res = solve_static(library.fig8_network(nx=10, ny=6), "feasibility", "newton_amg", friction=False)
    assert res.status is Status.SOLVED
    assert res.info["objective_used"] == "min_norm"


def test_refusals_name_the_methods_that_can():
    net = library.fig8_network(nx=6, ny=4)
    with pytest.raises(OptionError, match="cannot solve 'nnls'.*clarabel"):
        solve_static(net, "nnls", "newton_amg", friction=False)
    problem = StaticProblem.from_network(library.fcc_network(3, 3, 3, mu=0.3), True, stiffness=1e6)
    c = problem.compliance.reshape(-1, 3).copy()
    c[:, 2] *= 2.0
    with pytest.raises(OptionError, match="tangential compliances.*clarabel"):
        solve_static(dataclasses.replace(problem, compliance=c.ravel()), "min_compliance", "newton_amg")


def _mixed_friction(net):
    mu = net.mu.copy()
    mu[::5], mu[1::7] = 0.0, 1.5  # frictionless contacts (a ray) and wide cones among mu = 0.3
    return net.replace(mu=mu)


@pytest.mark.parametrize("network", [lambda: library.fcc_network(5, 5, 5, mu=0.3),
                                     lambda: library.fig8_network(nx=24, ny=16).replace(mu=0.3)], ids=["fcc", "fig8"])
def test_frictional_min_norm_matches_clarabel(network):
    net = _mixed_friction(network())
    phases: list[str] = []
    res = solve_static(net, "min_norm", "newton_amg", friction=True, tol=1e-8, callback=lambda it: phases.append(it["phase"]))
    ref = solve_static(net, "min_norm", "clarabel", friction=True, tol=1e-8)
    assert res.status is Status.SOLVED and res.equilibrium_residual() <= 1e-8
    assert res.cone_violation() <= 1e-12  # every iterate is a projection on the cones
    assert_admissible(net, res.r, friction=True)
    assert np.abs(res.r - ref.r).max() <= 1e-3 * _mean(ref.r[:, 0])
    n_amg, n_ref = float((res.r**2).sum()), float((ref.r**2).sum())
    assert n_ref * (1 - 1e-5) <= n_amg <= n_ref * (1 + 1e-7)
    assert phases[0] == "barrier" and phases[-1] == "newton"
    assert res.info["phase1_iterations"] > 0


def test_frictional_nearest_and_min_compliance():
    net = _mixed_friction(library.fcc_network(4, 4, 4, mu=0.3, seed=1))
    target = solve_static(net, "feasibility", "clarabel", friction=True, tol=1e-9).r
    res = solve_static(net, "nearest", "newton_amg", friction=True, tol=1e-9, options={"reference": target})
    assert res.status is Status.SOLVED
    assert np.abs(res.r - target).max() <= 1e-5 * _mean(target[:, 0])
    k = np.random.default_rng(0).uniform(0.5, 2.0, net.n_contacts) * 1e6
    opts = {"stiffness": k, "tangential_stiffness": 0.3 * k}  # tangential compliance > normal: a scaled cone
    res = solve_static(net, "min_compliance", "newton_amg", friction=True, tol=1e-9, options=opts)
    ref = solve_static(net, "min_compliance", "clarabel", friction=True, tol=1e-9, options=opts)
    assert res.status is Status.SOLVED and res.cone_violation() <= 1e-12
    assert np.abs(res.r - ref.r).max() <= 1e-3 * _mean(ref.r[:, 0])


def test_callback_sees_both_phases_and_can_stop():
    net = library.fig8_network(nx=10, ny=6)
    phases: list[str] = []

    def watch(it):
        phases.append(it["phase"])

    solve_static(net, "min_norm", "newton_amg", friction=False, callback=watch)
    assert phases[0] == "interior_point" and phases[-1] == "newton"

    def stop(it):
        if it["iteration"] >= 2:
            raise StopIteration

    assert solve_static(net, "min_norm", "newton_amg", friction=False, callback=stop).status is Status.STOPPED


def test_iteration_cap_is_a_status_not_a_solution():
    res = solve_static(library.fig8_network(nx=20, ny=14), "min_norm", "newton_amg", friction=False, max_iter=3)
    assert res.status is not Status.SOLVED
    assert "residual" in res.message


@pytest.mark.parametrize("sample", ["lammps_2d_N500", "yade_3d_N500"])
def test_frictional_dem_export_matches_clarabel(sample):
    net = co.read(DATA / sample)
    res = solve_static(net, "min_norm", "newton_amg", friction=True)
    ref = solve_static(net, "min_norm", "clarabel", friction=True, tol=1e-9)
    assert res.status is Status.SOLVED, res.message
    assert_admissible(net, res.r, friction=True)
    assert np.abs(res.r - ref.r).max() <= 1e-3 * _mean(ref.r[:, 0])


def test_failing_cg_falls_back_to_a_factorisation():
    net = _mixed_friction(library.fcc_network(3, 3, 3, mu=0.3))
    res = solve_static(net, "min_norm", "newton_amg", friction=True, tol=1e-8, options={"max_cg": 1})
    assert res.status is Status.SOLVED
    assert res.info["direct_solves"] > 0 and res.info["amg_setups"] == 1
    # the factors of one matrix precondition CG on the next ones: fewer factorisations than solves
    assert 1 <= res.info["factorisations"] < res.info["direct_solves"]
    ref = solve_static(net, "min_norm", "clarabel", friction=True, tol=1e-8)
    assert np.abs(res.r - ref.r).max() <= 1e-3 * _mean(ref.r[:, 0])


def test_factorisation_keeps_the_dense_rows_of_a_periodic_cell_cheap():
    """The strain DOFs of a stress-controlled periodic cell couple every contact (dense rows of H); the
    symmetric minimum-degree ordering keeps them last: the factor solves to round-off with less fill than
    scipy's default ordering."""
    from contactopt.static.newton_amg import _factorise

    net = library.random_network(n=216, dim=3, seed=1, mu=0.4, boundary="periodic")
    H = StaticProblem.from_network(net, friction=True).H.tocsr()
    assert np.diff(H.indptr).max() == 3 * net.n_contacts  # a strain row touches every contact
    A = (H @ H.T).tocsr()
    A = (A + 1e-3 * A.diagonal().mean() * sp.identity(A.shape[0])).tocsr()
    lu = _factorise(A)
    b = np.arange(A.shape[0], dtype=float)
    assert np.linalg.norm(A @ lu.solve(b) - b) <= 1e-8 * np.linalg.norm(b)
    default = spla.splu(A.tocsc())
    assert lu.L.nnz + lu.U.nnz < default.L.nnz + default.U.nnz


def test_the_solve_does_not_depend_on_numpy_global_random_state():
    """pyamg draws its spectral-radius start vectors from np.random: the set-up seeds it and restores the
    caller's stream, so the same network gives the same forces whatever ran before."""
    net = library.fcc_network(3, 3, 3, mu=0.3)
    answers = []
    outer = np.random.get_state()  # noqa: NPY002 (restored below: other tests never see these seeds)
    for seed in (1, 2):
        np.random.seed(seed)  # noqa: NPY002 (the legacy stream pyamg reads)
        before = np.random.get_state()[1].copy()  # noqa: NPY002
        res = solve_static(net, "min_norm", "newton_amg", friction=True, tol=1e-8)
        assert np.array_equal(np.random.get_state()[1], before)  # noqa: NPY002
        answers.append((res.iterations, res.info["cg_iterations"], res.r))
    np.random.set_state(outer)  # noqa: NPY002
    assert answers[0][:2] == answers[1][:2]
    assert np.array_equal(answers[0][2], answers[1][2])
