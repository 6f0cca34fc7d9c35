"""Backend contracts of the OSQP, HiGHS, cvxpy and scipy-nnls static backends.

Each rewrite (NNLS -> lifted QP, feasibility -> LP) gets a round-trip check;
each backend's refusals, status mapping, certificates, options and callback
are checked on small cases with known answers.
"""

from __future__ import annotations

import numpy as np
import pytest

from contactopt import library
from contactopt.errors import NetworkError, OptionError
from contactopt.static import StaticProblem, Status, check_certificate, cvxpy_, highs_, nnls_, osqp_, solve_static
from contactopt.static.cones import linear_rows


def _problem(net, friction=False):
    return StaticProblem.from_network(net, friction)


# ------------------------------------------------------------------ round trips
@pytest.mark.parametrize("friction", [False, True])
def test_osqp_lifted_nnls_round_trip(friction):
    """x = (r, H r + F) satisfies the lifted rows, and 1/2 x'Px is the NNLS objective."""
    p = _problem(library.three_disks_in_box(), friction)
    P, q, A, lo, hi, used = osqp_._assemble(p, "nnls", {})
    rng = np.random.default_rng(0)
    r = p.project_cone(rng.normal(size=p.n_contacts * p.m))
    x = np.concatenate([r, p.residual(r)])
    Ax = A @ x
    assert np.all(Ax >= lo - 1e-12) and np.all(Ax <= hi + 1e-12)
    Pd = P.toarray()
    Pfull = Pd + Pd.T - np.diag(np.diag(Pd))
    assert np.isclose(0.5 * x @ (Pfull @ x) + q @ x, 0.5 * np.sum(p.residual(r) ** 2))
    assert used == "nnls"
    # a reaction outside the cone violates a cone row
    bad = r.copy()
    bad[0] = -1.0
    xb = np.concatenate([bad, p.residual(bad)])
    assert np.any(A @ xb < lo - 1e-12)


def test_osqp_feasibility_is_solved_as_min_norm():
    res = solve_static(library.disk_four_walls(), "feasibility", "osqp", friction=False)
    ref = solve_static(library.disk_four_walls(), "min_norm", "clarabel", friction=False)
    assert res.info["objective_used"] == "min_norm"
    assert res.status is Status.SOLVED
    # an interior-point optimum is accurate to ~sqrt(gap tolerance) in r (Clarabel: 2.4e-5 here)
    np.testing.assert_allclose(res.r, ref.r, atol=1e-4)
    np.testing.assert_allclose(res.r[:, 0], [1.0, 0.0, 0.0, 0.0], atol=1e-6)


def test_highs_lp_rows_are_the_polyhedral_cone():
    """A_ub r <= 0 plus the r_n >= 0 bounds is exactly G r >= 0."""
    p = _problem(library.square_packing(2), friction=True)
    A_ub, b_ub, bounds = highs_.lp_data(p)
    G = linear_rows(p)
    rng = np.random.default_rng(1)
    for _ in range(50):
        r = rng.normal(size=p.n_contacts * 2)
        in_lp = np.all(A_ub @ r <= b_ub + 1e-14) and all(
            (lo is None or v >= lo) and (up is None or v <= up) for v, (lo, up) in zip(r, bounds))
        assert in_lp == bool(np.all(G @ r >= -1e-14))


# -------------------------------------------------------------------- refusals
# (the backends' own reasons; solve_static appends the list of methods that can)
def test_osqp_refuses_3d_cones():
    p = _problem(library.sphere_in_corner(), friction=True)
    for formulation in ("nnls", "min_norm", "feasibility"):
        assert "OSQP takes polyhedral cones only" in osqp_.unsupported(p, formulation, "osqp")
    assert osqp_.unsupported(_problem(library.disk_in_corner(), True), "nnls", "osqp") is None


def test_highs_refuses_qps_and_3d_cones():
    p = _problem(library.disk_in_corner())
    for formulation in ("nnls", "min_norm", "min_compliance", "nearest"):
        reason = highs_.unsupported(p, formulation, "highs")
        assert "quadratic program" in reason and "clarabel" in reason and "osqp" in reason
    p3 = _problem(library.sphere_in_corner(), friction=True)
    assert "second-order cones" in highs_.unsupported(p3, "feasibility", "highs")
    assert highs_.unsupported(_problem(library.disk_in_corner(), True), "feasibility", "highs") is None


def test_highs_objective_option():
    net = library.three_disks_in_box()
    res = solve_static(net, "feasibility", "highs", friction=False)
    assert np.isclose(res.info["objective"], res.r_scaled.sum())
    res0 = solve_static(net, "feasibility", "highs", options={"objective": "zero"}, friction=False)
    assert res0.status is Status.SOLVED and res0.info["objective_used"] == "zero"
    with pytest.raises(OptionError, match="objective='least'.*sum_normal"):
        solve_static(net, "feasibility", "highs", options={"objective": "least"}, friction=False)


def test_scipy_nnls_refusals():
    assert "frictionless" in nnls_.unsupported(_problem(library.disk_in_corner(), True), "nnls", "scipy_nnls")
    assert "NNLS least-squares problem only" in nnls_.unsupported(
        _problem(library.disk_in_corner()), "min_norm", "scipy_nnls")
    p = _problem(library.fig8_network(nx=8, ny=8, seed=0))
    assert nnls_.unsupported(p, "nnls", "scipy_nnls") is None
    old = nnls_.MAX_CONTACTS
    try:
        nnls_.MAX_CONTACTS = p.n_contacts - 1
        reason = nnls_.unsupported(p, "nnls", "scipy_nnls")
    finally:
        nnls_.MAX_CONTACTS = old
    assert reason is not None and "too large" in reason and "transfer" in reason and "clarabel" in reason


def test_cvxpy_solver_option():
    with pytest.raises(OptionError, match="solver='NOPE' is not available"):
        solve_static(library.disk_in_corner(), "min_norm", "cvxpy", options={"solver": "nope"}, friction=False)
    with pytest.raises(OptionError, match="cannot take 3D Coulomb"):
        solve_static(library.sphere_in_corner(), "min_norm", "cvxpy", friction=True, options={"solver": "OSQP"})


# ----------------------------------------------------------- agreement, statuses
@pytest.mark.parametrize("solver", ["CLARABEL", "SCS", "OSQP", "HIGHS"])
def test_cvxpy_solvers_agree_on_min_norm(solver):
    net = library.square_packing(2)
    ref = solve_static(net, "min_norm", "clarabel", friction=True)
    res = solve_static(net, "min_norm", "cvxpy", friction=True, options={"solver": solver})
    assert res.status is Status.SOLVED
    np.testing.assert_allclose(res.r, ref.r, atol=1e-4 * np.abs(ref.r).max())


def test_scipy_nnls_matches_clarabel_on_infeasible_nnls():
    net = library.hole_in_load_path()
    a = solve_static(net, "nnls", "scipy_nnls")
    b = solve_static(net, "nnls", "clarabel")
    assert a.status is Status.INFEASIBLE and b.status is Status.INFEASIBLE
    assert np.isclose(a.residual_norm(), b.residual_norm(), rtol=1e-6)
    assert np.isclose(a.info["objective"], 0.5 * np.sum(a.problem.residual(a.r_scaled) ** 2))
    A, rhs = a.problem.H.toarray(), -a.problem.F
    assert nnls_.kkt_ok(A, rhs, a.r_scaled)


def test_nnls_optimality_check_rejects_a_suboptimal_point():
    """scipy's nnls can return a non-minimiser (module docstring); the check must catch such points."""
    p = _problem(library.hole_in_load_path())
    A, rhs = p.H.toarray(), -p.F
    good = solve_static(p, "nnls", "clarabel").r_scaled
    assert not nnls_.kkt_ok(A, rhs, np.zeros_like(good))
    assert not nnls_.kkt_ok(A, rhs, good + 0.05)


def test_osqp_status_mapping():
    assert osqp_._status(1)[0] is Status.SOLVED
    assert osqp_._status(3)[0] is Status.INFEASIBLE
    assert osqp_._status(7)[0] is Status.MAX_ITER
    assert osqp_._status(12345)[0] is Status.NUMERICAL_ERROR


def test_osqp_max_iter_is_a_status():
    res = solve_static(library.fig8_network(nx=6, ny=6, seed=2), "nnls", "osqp", max_iter=3,
                       options={"polishing": False})
    assert res.status is not Status.SOLVED
    assert res.iterations <= 3


@pytest.mark.parametrize("method,formulation", [("osqp", "feasibility"), ("cvxpy", "feasibility")])
def test_backend_certificate_is_a_farkas_ray(method, formulation):
    """The backend's own ray (before contactopt's checks) proves the infeasibility."""
    res = solve_static(library.one_sided_support(), formulation, method)
    assert res.status is Status.INFEASIBLE
    v = res.info["certificate"]
    assert check_certificate(res.problem, v) is not None
    assert res.problem.F @ v > 0
    assert np.all(res.problem.H.T @ v >= -1e-6 * np.abs(res.problem.H.T @ v).max())


@pytest.mark.parametrize("method,formulation", [
    ("osqp", "nnls"), ("highs", "feasibility"), ("cvxpy", "min_norm"), ("scipy_nnls", "nnls")])
def test_callback_stop(method, formulation):
    seen = []

    def cb(state):
        seen.append(state["iteration"])
        raise StopIteration

    res = solve_static(library.three_disks_in_box(), formulation, method, callback=cb, friction=False)
    assert res.status is Status.STOPPED and seen


def test_unknown_option_lists_valid_ones():
    with pytest.raises(OptionError, match="unknown option.*eps.*polishing"):
        solve_static(library.disk_in_corner(), "min_norm", "osqp", options={"warm": True}, friction=False)
    assert set(osqp_.OPTIONS) >= {"eps", "polishing"}
    assert "solver" in cvxpy_.OPTIONS


def test_highs_presolve_infeasible_verdict_is_rechecked():
    """HiGHS presolve calls this feasible-by-construction network infeasible (dependent rows)."""
    net = library.random_network(n=64, dim=2, seed=9, load="consistent")
    res = solve_static(net, "feasibility", "highs")
    assert res.status is Status.SOLVED
    assert res.info["resolved_without_presolve"] is True
    assert solve_static(net, "feasibility", "highs", options={"presolve": False}).status is Status.SOLVED


@pytest.mark.parametrize("method", ["clarabel", "osqp", "cvxpy"])
@pytest.mark.parametrize("friction", [False, True])
def test_nearest_to_an_admissible_reference_returns_it(method, friction):
    """random_network(load="consistent") stores an admissible r0: the nearest admissible forces are r0."""
    net = library.random_network(n=9, seed=5, mu=0.5, load="consistent", friction_load=friction)
    r0 = np.asarray(net.meta["r0"])
    res = solve_static(net, "nearest", method, friction=friction, options={"reference": r0})
    assert res.status is Status.SOLVED
    np.testing.assert_allclose(res.r, r0, atol=1e-5 * np.abs(r0).max())


@pytest.mark.parametrize("friction", [False, True])
def test_min_compliance_agrees_across_backends(friction):
    # hyperstatic with a bounded self-stress part (square packings minimise to "no self-stress" either way)
    net = (library.random_network(n=16, seed=0, mu=0.5, load="consistent", friction_load=True) if friction
           else library.fig8_network(nx=4, ny=4, seed=0))
    k = np.linspace(1.0, 3.0, net.n_contacts)  # stiffer contacts take more force
    opts = {"stiffness": k}
    results = {m: solve_static(net, "min_compliance", m, friction=friction, options=opts)
               for m in ("clarabel", "osqp", "cvxpy")}
    ref = results["clarabel"]
    for m, res in results.items():
        assert res.status is Status.SOLVED, m
        np.testing.assert_allclose(res.r, ref.r, atol=1e-4 * np.abs(ref.r).max())
    # it is not the minimum-norm selection when the stiffnesses differ
    mn = solve_static(net, "min_norm", "clarabel", friction=friction)
    assert np.abs(mn.r - ref.r).max() > 1e-3 * np.abs(ref.r).max()


def test_min_compliance_tangential_stiffness():
    """Softer tangential springs (weight 1/k_t on r_t^2) never increase the
    selection's tangential term sum r_t^2 / k_n; k_t = k_n is the default; the
    backends agree."""
    net = library.random_network(n=16, seed=0, mu=0.5, load="consistent", friction_load=True)
    k = np.linspace(1.0, 3.0, net.n_contacts)
    same = solve_static(net, "min_compliance", "clarabel", friction=True, options={"stiffness": k})
    explicit = solve_static(net, "min_compliance", "clarabel", friction=True,
                            options={"stiffness": k, "tangential_stiffness": k})
    np.testing.assert_allclose(explicit.r, same.r, atol=1e-7 * np.abs(same.r).max())
    weighted, selected = [], []  # sum r_t^2 / k: the term whose weight 1/ratio grows; it cannot grow with it
    for ratio in (1.0, 2.0 / 7.0, 0.01):
        runs = {m: solve_static(net, "min_compliance", m, friction=True,
                                options={"stiffness": k, "tangential_stiffness": ratio * k})
                for m in ("clarabel", "osqp", "cvxpy")}
        for m, res in runs.items():
            assert res.status is Status.SOLVED, m
            np.testing.assert_allclose(res.r, runs["clarabel"].r, atol=1e-4 * np.abs(res.r).max())
        weighted.append(float(np.sum(runs["clarabel"].r[:, 1:] ** 2 / k[:, None])))
        selected.append(runs["clarabel"].r)
    assert weighted[0] >= weighted[1] * (1 - 1e-6) >= weighted[2] * (1 - 1e-6) ** 2
    # and the selection does move (h = 3 here: by 2.5 % of the largest force)
    assert np.abs(selected[0] - selected[2]).max() > 1e-2 * np.abs(selected[0]).max()
    with pytest.raises(NetworkError, match="tangential_stiffness: given without stiffness"):
        solve_static(net, "min_compliance", "clarabel", friction=True, options={"tangential_stiffness": k})
