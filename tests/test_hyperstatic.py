"""Cross-method tests on hyperstatic indeterminacy cases (issue 4).

For the textbook cases of :mod:`contactopt.testing.cases` (both friction
variants, with their hand counts) and for seeded random networks
(``random_network(load="consistent")`` is feasible by construction):

* feasible cases: every method reaches equilibrium within ``tol``
  (:func:`contactopt.testing.assert_admissible`);
* infeasible cases: every method says infeasible and the certificate is
  re-checked here from the network's own H and F;
* isostatic cases: every method gives the same forces, the hand ones;
* hyperstatic cases: different but admissible forces, one force set
  (:func:`contactopt.testing.assert_same_force_set`), all inside the LP bounds;
* the self-stress dimension equals the hand-derived h;
* the NNLS QPs (Clarabel, OSQP) reach the transfer relaxation's residual;
* minimum-norm QPs, the LP and cvxpy agree on the objective;
* properties (hypothesis): scaling the loads scales the minimum-norm forces,
  rotating the whole system leaves them unchanged.

``friction=True`` on a case whose mu is 0 everywhere (the frictionless
infeasible cases, solved again with friction) solves the frictional problem
(cones reduced to rays, rotation DOFs kept) through a prebuilt
:class:`StaticProblem`: ``solve_static(network, friction=True)`` refuses a
network without a friction coefficient.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from hypothesis import Phase, given, settings
from hypothesis import strategies as st

from contactopt import ContactNetwork, Wall, library
from contactopt.assembly import dof_map, equilibrium_matrix, load_vector
from contactopt.static import StaticProblem, StaticResult, Status, solve_static
from contactopt.static.bounds import force_bounds
from contactopt.static.nullspace import self_stress
from contactopt.testing import Case, assert_admissible, assert_same_force_set, cases

TOL = 1e-6
TRANSFER_MAX_ITER = 200_000

# ---------------------------------------------------------------- the cases
TEXTBOOK = ("disk_in_corner", "disk_four_walls", "three_disks_in_box", "square_packing_2", "square_packing_3",
            "sphere_in_corner", "sphere_pyramid")
"""The systems every method runs on: contactopt.library's textbook cases, both friction variants."""
TEXTBOOK_CASES = [c for c in cases.CASES.values() if c.name.rsplit("-", 1)[0] in TEXTBOOK]
FEASIBLE = [c for c in TEXTBOOK_CASES if c.feasible]
INFEASIBLE = [(c, c.friction) for c in cases.select("infeasible")] + [
    (c, True) for c in cases.select("infeasible", friction=False)]
"""Every infeasible registered case, and the frictionless ones again with friction=True (mu = 0)."""


def _id(case: Case, friction: bool) -> str:
    return case.name if friction == case.friction else f"{case.name}-solved-with-friction"


def methods(formulation: str, dim: int, friction: bool) -> list[str]:
    """Methods that take this problem (the backends' own unsupported() rules, written out)."""
    polyhedral = not friction or dim == 2
    out = {"feasibility": ["clarabel", "cvxpy"] + (["highs", "osqp"] if polyhedral else []),
           "min_norm": ["clarabel", "cvxpy"] + (["osqp"] if polyhedral else []),
           "nnls": ["clarabel", "cvxpy", "transfer"] + (["osqp"] if polyhedral else [])
           + (["scipy_nnls"] if not friction else [])}[formulation]
    return sorted(out)


def solve(net: ContactNetwork, formulation: str, method: str, friction: bool, **kw: Any) -> StaticResult:
    """solve_static with the friction stated (a prebuilt problem for the mu = 0 frictional cases)."""
    if method == "transfer":
        kw.setdefault("max_iter", TRANSFER_MAX_ITER)
    target = StaticProblem.from_network(net, True) if friction and net.friction_source is None else net
    return solve_static(target, formulation, method, friction=friction, tol=TOL, **kw)


def _params() -> list[Any]:
    out = []
    for case in FEASIBLE:
        for formulation in ("feasibility", "min_norm", "nnls"):
            for method in methods(formulation, case.dim, case.friction):
                out.append(pytest.param(case, formulation, method, id=f"{case.name}-{formulation}-{method}"))
    return out


def random_case(seed: int, dim: int, friction: bool, n: int | None = None) -> ContactNetwork:
    return library.random_network(n=n or (9 if dim == 2 else 8), dim=dim, seed=seed, mu=0.5 if friction else 0.0,
                                  load="consistent", friction_load=friction)


def check_certificate_here(net: ContactNetwork, res: StaticResult, friction: bool) -> None:
    """H^T v in K* and F . v > 0, recomputed from the network (physical units)."""
    mech = res.mechanism
    assert mech is not None
    H = equilibrium_matrix(net, friction)
    F = load_vector(net, friction)
    u = (H.T @ mech.v).reshape(net.n_contacts, -1)
    scale = max(float(np.abs(u).max(initial=0.0)), 1e-300)
    if friction:
        viol = net.mu * np.linalg.norm(u[:, 1:], axis=1) - u[:, 0]
    else:
        viol = -u[:, 0]
    assert viol.max(initial=0.0) <= 1e-6 * scale
    assert float(F @ mech.v) > 1e-9 * float(np.linalg.norm(F) * np.linalg.norm(mech.v))
    assert mech.moving_particles.size > 0


def assert_solved(res: StaticResult) -> None:
    """Solved, and admissible by the kit's check on the problem's network (residual and cones <= TOL <N>)."""
    assert res.status is Status.SOLVED, res.message
    assert res.problem.network is not None
    assert_admissible(res.problem.network, res.r, TOL)


# ------------------------------------------------------- feasible: equilibrium
@pytest.mark.parametrize("case,formulation,method", _params())
def test_feasible_textbook_cases_reach_equilibrium(case, formulation, method):
    net = case.network()
    res = solve(net, formulation, method, case.friction)
    assert_solved(res)
    # the self-check is the network's own: recompute H r + F in newtons
    H, F = equilibrium_matrix(net, case.friction), load_vector(net, case.friction)
    assert np.abs(H @ res.r.ravel() + F).max() <= 10 * TOL * max(res.mean_normal, 1.0)


RANDOM = [(seed, dim, fr) for seed in (0, 1) for dim in (2, 3) for fr in (False, True)]


@pytest.mark.parametrize("seed,dim,friction", RANDOM)
@pytest.mark.parametrize("formulation", ["feasibility", "min_norm", "nnls"])
def test_feasible_random_networks_reach_equilibrium(seed, dim, friction, formulation):
    net = random_case(seed, dim, friction)
    for method in methods(formulation, dim, friction):
        if method == "transfer":
            continue  # test_transfer_on_random_networks
        assert_solved(solve(net, formulation, method, friction))


TRANSFER_RANDOM = [pytest.param(*c, marks=pytest.mark.slow) if c == (1, 3, True) else c for c in RANDOM]
"""(1, 3, True) takes about 55 000 sweeps (20 s) to reach 1e-6 <N>: slow."""


@pytest.mark.parametrize("seed,dim,friction", TRANSFER_RANDOM)
def test_transfer_on_random_networks(seed, dim, friction):
    assert_solved(solve(random_case(seed, dim, friction), "nnls", "transfer", friction))


# ----------------------------------------------------- infeasible: certificate
def _infeasible_params() -> list[Any]:
    out = []
    for case, friction in INFEASIBLE:
        for formulation in ("feasibility", "min_norm", "nnls"):
            for method in methods(formulation, case.dim, friction):
                out.append(pytest.param(case, friction, formulation, method,
                                        id=f"{_id(case, friction)}-{formulation}-{method}"))
    return out


@pytest.mark.parametrize("case,friction,formulation,method", _infeasible_params())
def test_infeasible_cases_every_method_says_infeasible(case, friction, formulation, method):
    net = case.network()
    assert net.meta["expected"]["feasible"] is False
    res = solve(net, formulation, method, friction)
    assert res.status is Status.INFEASIBLE, res.message
    check_certificate_here(net, res, friction)
    with pytest.raises(AssertionError, match="equilibrium: worst body"):
        assert_admissible(net, res.r, TOL)  # best-effort forces cannot balance the loads


# ------------------------------------------------------- isostatic: same forces
ISOSTATIC = [c for c in FEASIBLE if c.h == 0]


@pytest.mark.parametrize("case", ISOSTATIC, ids=lambda c: c.name)
def test_isostatic_cases_give_the_same_forces_from_every_method(case):
    net = case.network()
    results = [solve(net, f, m, case.friction) for f in ("feasibility", "min_norm", "nnls")
               for m in methods(f, net.dim, case.friction) if m != "transfer"]
    ref = results[0].r
    for res in results:
        assert_solved(res)
        np.testing.assert_allclose(res.r, ref, atol=1e-6 * np.abs(ref).max())
    if case.bounds is not None:  # determinate: the hand forces (lo = hi)
        lo, hi = case.expected_bounds(net)
        np.testing.assert_allclose(ref[:, 0], lo, atol=1e-6)
        np.testing.assert_allclose(ref[:, 0], hi, atol=1e-6)


@pytest.mark.parametrize("case", ISOSTATIC, ids=lambda c: c.name)
def test_isostatic_transfer_gives_the_same_forces(case):
    net = case.network()
    ref = solve(net, "feasibility", "clarabel", case.friction)
    res = solve(net, "nnls", "transfer", case.friction)
    assert_solved(res)
    np.testing.assert_allclose(res.r, ref.r, atol=1e-5 * np.abs(ref.r).max())


def test_isostatic_list_is_not_empty():
    assert {"disk_in_corner-frictionless", "sphere_in_corner-frictionless"} <= {c.name for c in ISOSTATIC}


# -------------------------------------- hyperstatic: admissible, inside bounds
HYPERSTATIC = [c for c in FEASIBLE if c.h > 0]


def _all_results(net: ContactNetwork, friction: bool) -> dict[str, StaticResult]:
    out = {}
    for f in ("feasibility", "min_norm", "nnls"):
        for m in methods(f, net.dim, friction):
            if m != "transfer":
                out[f"{f}/{m}"] = solve(net, f, m, friction)
    return out


def assert_inside(res: StaticResult, lo: np.ndarray, hi: np.ndarray, key: str = "") -> None:
    slack = 1e-5 * max(res.mean_normal, 1.0)
    assert np.all(res.normal >= lo - slack), key
    assert np.all(res.normal <= hi + slack), key


@pytest.mark.parametrize("case", HYPERSTATIC, ids=lambda c: c.name)
def test_hyperstatic_forces_are_admissible_and_inside_the_lp_bounds(case):
    net = case.network()
    lo, hi = force_bounds(net, friction=case.friction)
    results = _all_results(net, case.friction)
    ref = results["min_norm/clarabel"].r
    for key, res in results.items():
        assert_solved(res)
        assert_inside(res, lo, hi, key)
        assert_same_force_set(net, res.r, ref, tol=10 * TOL)  # different answers differ by a self-stress
        if case.bounds is not None:
            assert_inside(res, *case.expected_bounds(net), key=f"{key} (hand bounds)")


def hyperstatic_case(seed: int, dim: int, friction: bool) -> ContactNetwork:
    """Frictionless random networks are hypostatic (h0 = 0); the frictionless
    hyperstatic random case is a small Fig. 8 lattice with 10 % contacts removed."""
    if friction:
        return random_case(seed, dim, friction)
    return library.fig8_network(nx=4, ny=4, removal=0.1, seed=seed)


HYPER_RANDOM = [(seed, dim, fr) for seed in (0, 1) for dim, fr in ((2, False), (2, True), (3, True))]


@pytest.mark.parametrize("seed,dim,friction", HYPER_RANDOM)
def test_random_hyperstatic_methods_differ_but_stay_inside_bounds(seed, dim, friction):
    net = hyperstatic_case(seed, dim, friction)
    assert self_stress(net, friction, basis="none").h > 0
    lo, hi = force_bounds(net, friction=friction)
    results = _all_results(net, friction)
    for key, res in results.items():
        assert_solved(res)
        assert_inside(res, lo, hi, key)
        assert_same_force_set(net, res.r, results["min_norm/clarabel"].r, tol=10 * TOL)
    # the methods pick different members of the admissible set: the interior-point
    # NNLS and zero-objective solutions are interior, the LP's is a vertex (the
    # minimum-norm point may coincide with a vertex, so it is not singled out)
    unit = results["min_norm/clarabel"].mean_normal
    vertex = results["feasibility/highs"].r if "feasibility/highs" in results else results["feasibility/cvxpy"].r
    for key in ("nnls/clarabel", "feasibility/clarabel"):
        assert np.abs(results[key].r - vertex).max() > 1e-3 * unit, key


@pytest.mark.parametrize("case", HYPERSTATIC, ids=lambda c: c.name)
def test_transfer_forces_are_admissible_and_inside_the_lp_bounds(case):
    net = case.network()
    res = solve(net, "nnls", "transfer", case.friction)
    assert_solved(res)
    assert_inside(res, *force_bounds(net, friction=case.friction))


# ----------------------------------------------------- null-space dimension
COUNTED = [c for c in cases.CASES.values() if not (c.friction and np.any(c.network().mu == 0))]
"""Registered cases whose self-stress space is the full H's (self_stress drops the tangential columns of
mu = 0 contacts: test_null_space_drops_tangential_columns_of_frictionless_contacts)."""


@pytest.mark.parametrize("case", COUNTED, ids=lambda c: c.name)
def test_null_space_dimension_equals_hand_count(case):
    net = case.network()
    s = self_stress(net, case.friction)
    assert s.h == case.h
    H = equilibrium_matrix(net, case.friction).toarray()
    assert s.basis is not None and s.basis.shape == (H.shape[1], case.h)
    np.testing.assert_allclose(H @ s.basis, 0.0, atol=1e-10)
    np.testing.assert_allclose(s.basis.T @ s.basis, np.eye(case.h), atol=1e-10)


@pytest.mark.parametrize("seed,dim,friction", RANDOM)
def test_null_space_dimension_on_random_networks(seed, dim, friction):
    net = random_case(seed, dim, friction)
    H = equilibrium_matrix(net, friction).toarray()
    s = self_stress(net, friction)
    assert s.h == H.shape[1] - np.linalg.matrix_rank(H)
    assert self_stress(net, friction, basis="none").basis is None


def test_null_space_dimension_matches_structure():
    from contactopt.structure import structure

    for case in COUNTED:
        net = case.network()
        assert self_stress(net, case.friction, basis="none").h == structure(net, case.friction).h, case.name


def test_null_space_drops_tangential_columns_of_frictionless_contacts():
    """mu = 0 contacts' cones span only r_n; with every mu = 0 the frictional count
    equals the frictionless one plus the pure-rotation freedom of nothing: h = h0."""
    net = library.square_packing(2, mu=0.0)
    s = self_stress(net, friction=True)
    assert s.h == self_stress(net).h == self_stress(net, friction=False).h == 4
    assert not s.span.reshape(-1, 2)[:, 1].any()


# -------------------------------------- transfer and the NNLS QPs: same residual
NNLS_CASES = {"random_2d": lambda: random_case(0, 2, False),
              **{n: cases.get(f"{n}-frictionless").build for n in ("hole_in_load_path", "disk_on_slope",
                                                                    "one_sided_support")}}


@pytest.mark.parametrize("name", list(NNLS_CASES))
def test_transfer_and_nnls_qps_reach_the_same_residual(name):
    net = NNLS_CASES[name]()
    transfer = solve(net, "nnls", "transfer", False)
    for method in ("clarabel", "osqp", "scipy_nnls"):
        qp = solve(net, "nnls", method, False)
        scale = max(qp.residual_norm(), 1e-3 * qp.mean_normal)
        assert abs(transfer.residual_norm() - qp.residual_norm()) <= 1e-3 * scale, method
        assert transfer.status is qp.status


@pytest.mark.parametrize("name", ["hole_in_load_path-frictionless", "sphere_pyramid-frictionless"])
def test_nnls_qps_agree_on_the_infeasible_optimum(name):
    net = cases.get(name).network()
    norms = {m: solve(net, "nnls", m, False).residual_norm() for m in ("clarabel", "osqp", "cvxpy", "scipy_nnls")}
    ref = norms["scipy_nnls"]
    assert ref > 1e-3
    for m, v in norms.items():
        assert v == pytest.approx(ref, rel=1e-4), m


# --------------------------------------------- objectives: QP, LP and cvxpy
@pytest.mark.parametrize("case", FEASIBLE, ids=lambda c: c.name)
def test_min_norm_objective_agrees_across_methods(case):
    net, friction = case.network(), case.friction
    values = {}
    for m in methods("min_norm", net.dim, friction):
        res = solve(net, "min_norm", m, friction)
        values[m] = 0.5 * float(res.r_scaled @ res.r_scaled)
    values["cvxpy/SCS"] = 0.5 * float(np.sum(solve(net, "min_norm", "cvxpy", friction,
                                                    options={"solver": "SCS"}).r_scaled ** 2))
    ref = values["clarabel"]
    for m, v in values.items():
        assert v == pytest.approx(ref, rel=1e-6 if m != "cvxpy/SCS" else 1e-4), m


@pytest.mark.parametrize("case", [c for c in FEASIBLE if not (c.friction and c.dim == 3)], ids=lambda c: c.name)
def test_lp_objective_agrees_with_cvxpy(case):
    net, friction = case.network(), case.friction
    lp = solve(net, "feasibility", "highs", friction)
    assert lp.info["objective"] == pytest.approx(float(lp.r_scaled[:: lp.r.shape[1]].sum()), rel=1e-12)
    for solver in ("CLARABEL", "HIGHS"):
        cv = solve(net, "feasibility", "cvxpy", friction, options={"solver": solver})
        assert cv.info["objective"] == pytest.approx(lp.info["objective"], rel=1e-6), solver
    # the LP optimum is a lower bound of the total normal force of every admissible solution
    mn = solve(net, "min_norm", "clarabel", friction)
    assert float(mn.r_scaled[:: mn.r.shape[1]].sum()) >= lp.info["objective"] * (1 - 1e-6)


# --------------------------------------------------------- properties
def _scaled_loads(net: ContactNetwork, c: float) -> ContactNetwork:
    walls = [Wall(b.point, b.normal, b.dofs, np.asarray(b.load) * c, b.velocity, b.mass, b.name)
             for b in net.boundaries]
    return net.replace(loads=net.loads * c, torques=net.torques * c, boundaries=walls)


def _fixed_wall_case(seed: int, dim: int, friction: bool) -> ContactNetwork:
    """A random network with every wall fixed and particle loads -H r0 (r0 admissible)."""
    base = library.random_network(n=9 if dim == 2 else 8, dim=dim, seed=seed, mu=0.5)
    walls = [Wall(b.point, b.normal, name=b.name) for b in base.boundaries]
    net = base.replace(boundaries=walls, loads=np.zeros_like(base.loads), torques=np.zeros_like(base.torques))
    rng = np.random.default_rng(seed)
    m = dim if friction else 1
    r0 = np.zeros((net.n_contacts, m))
    r0[:, 0] = rng.uniform(0.5, 1.5, net.n_contacts)
    if friction:
        t = rng.normal(size=(net.n_contacts, dim - 1))
        r0[:, 1:] = t * (0.5 * 0.9 * r0[:, :1] / np.linalg.norm(t, axis=1, keepdims=True))
    F = -(equilibrium_matrix(net, friction) @ r0.ravel())
    dofs = dof_map(net, friction)
    kw: dict[str, Any] = {"loads": F[dofs.particle_translation]}
    if friction:
        kw["torques"] = F[dofs.particle_rotation]
    return net.replace(**kw)


def _rotation(dim: int, angle: float, seed: int) -> np.ndarray:
    if dim == 2:
        c, s = np.cos(angle), np.sin(angle)
        return np.array([[c, -s], [s, c]])
    from scipy.spatial.transform import Rotation

    axis = np.random.default_rng(seed).normal(size=3)
    return Rotation.from_rotvec(angle * axis / np.linalg.norm(axis)).as_matrix()


def _rotated(net: ContactNetwork, Q: np.ndarray) -> ContactNetwork:
    walls = [Wall(Q @ b.point, Q @ b.normal, name=b.name) for b in net.boundaries]
    torques = net.torques if net.dim == 2 else net.torques @ Q.T
    return net.replace(positions=net.positions @ Q.T, boundaries=walls, loads=net.loads @ Q.T, torques=torques)


# seeded (derandomize), no example database, no "explain" phase (it writes patch files)
PROPERTY_SETTINGS = settings(max_examples=8, deadline=None, derandomize=True, database=None,
                             phases=[Phase.explicit, Phase.generate, Phase.shrink])


@PROPERTY_SETTINGS
@given(seed=st.integers(0, 50), c=st.floats(0.05, 20.0), dim=st.sampled_from([2, 3]), friction=st.booleans())
def test_property_scaling_the_load_scales_min_norm_forces(seed, c, dim, friction):
    net = random_case(seed, dim, friction)
    opts = {"f_ref": 1.0}  # the same solver scaling for both, so the solver sees two different problems
    a = solve(net, "min_norm", "clarabel", friction, options=opts)
    b = solve(_scaled_loads(net, c), "min_norm", "clarabel", friction, options=opts)
    assert_solved(a)
    assert b.status is Status.SOLVED
    np.testing.assert_allclose(b.r, c * a.r, atol=1e-4 * c * np.abs(a.r).max())


def random_load_case(seed: int, sigma: float) -> ContactNetwork:
    """A 4 x 4 Fig. 8 lattice under weight plus Gaussian particle loads of size sigma
    (feasible or not: about half of the seeds are either way)."""
    net = library.fig8_network(nx=4, ny=4, seed=seed)
    rng = np.random.default_rng(seed)
    return net.replace(loads=rng.normal(size=(net.n_particles, 2)) * sigma + [0.0, -1.0])


@PROPERTY_SETTINGS
@given(seed=st.integers(0, 200), sigma=st.floats(0.0, 0.6), c=st.floats(0.05, 20.0))
def test_property_random_loads_scale_or_stay_infeasible(seed, sigma, c):
    """Random loads: the verdict is scale invariant, the minimum-norm forces of a feasible
    load scale with it, and an infeasible one has a certificate."""
    net = random_load_case(seed, sigma)
    opts = {"f_ref": 1.0}
    a = solve(net, "min_norm", "clarabel", False, options=opts)
    b = solve(_scaled_loads(net, c), "min_norm", "clarabel", False, options=opts)
    lp = solve(net, "feasibility", "highs", False)
    assert a.status is b.status is lp.status
    assert a.status in (Status.SOLVED, Status.INFEASIBLE)
    if a.status is Status.SOLVED:
        np.testing.assert_allclose(b.r, c * a.r, atol=1e-4 * c * np.abs(a.r).max())
    else:
        check_certificate_here(net, a, False)


def test_random_load_cases_cover_both_verdicts():
    verdicts = {solve(random_load_case(s, 0.3), "feasibility", "highs", False).status for s in range(6)}
    assert verdicts == {Status.SOLVED, Status.INFEASIBLE}


@PROPERTY_SETTINGS
@given(seed=st.integers(0, 50), angle=st.floats(-np.pi, np.pi), dim=st.sampled_from([2, 3]),
       friction=st.booleans())
def test_property_rigid_rotation_leaves_forces_unchanged(seed, angle, dim, friction):
    net = _fixed_wall_case(seed, dim, friction)
    rot = _rotated(net, _rotation(dim, angle, seed))
    opts = {"f_ref": 1.0}
    a = solve(net, "min_norm", "clarabel", friction, options=opts)
    b = solve(rot, "min_norm", "clarabel", friction, options=opts)
    assert_solved(a)
    assert_solved(b)
    atol = 1e-4 * np.abs(a.r).max()
    np.testing.assert_allclose(b.r[:, 0], a.r[:, 0], atol=atol)
    if friction and dim == 2:
        np.testing.assert_allclose(b.r[:, 1], a.r[:, 1], atol=atol)  # t = n turned by +90 degrees rotates along
    elif friction:
        # 3D tangent bases depend on the coordinate axes; the tangential magnitude does not
        np.testing.assert_allclose(np.linalg.norm(b.r[:, 1:], axis=1), np.linalg.norm(a.r[:, 1:], axis=1), atol=atol)


@PROPERTY_SETTINGS
@given(seed=st.integers(0, 50), angle=st.floats(-np.pi, np.pi))
def test_property_rotation_leaves_the_lp_bounds_unchanged(seed, angle):
    net = _fixed_wall_case(seed, 2, False)
    lo, hi = force_bounds(net, friction=False)
    lo2, hi2 = force_bounds(_rotated(net, _rotation(2, angle, seed)), friction=False)
    np.testing.assert_array_equal(np.isinf(hi), np.isinf(hi2))
    np.testing.assert_allclose(lo2, lo, atol=1e-6)
    np.testing.assert_allclose(hi2[np.isfinite(hi)], hi[np.isfinite(hi)], atol=1e-6)


# --------------------------------------------------------------- larger cases
LARGE = [(2, False), (2, True), (3, False), (3, True)]


def _large_case(dim: int, friction: bool) -> ContactNetwork:
    return library.random_network(n=64, dim=dim, seed=9, mu=0.5 if friction else 0.0,
                                  load="consistent", friction_load=friction)


@pytest.mark.slow
@pytest.mark.parametrize("dim,friction", LARGE)
def test_larger_random_networks_all_methods(dim, friction):
    net = _large_case(dim, friction)
    lo, hi = force_bounds(net, friction=friction)
    assert np.all(np.isfinite(lo))
    for f in ("feasibility", "min_norm", "nnls"):
        for m in methods(f, dim, friction):
            if m == "transfer":
                continue  # below
            res = solve(net, f, m, friction)
            assert_solved(res)
            assert np.all(res.normal >= lo - 1e-5 * res.mean_normal)
            assert np.all(res.normal <= hi + 1e-5 * res.mean_normal)


@pytest.mark.slow
@pytest.mark.parametrize("dim,friction", LARGE)
def test_larger_random_networks_transfer(dim, friction):
    net = _large_case(dim, friction)
    res = solve(net, "nnls", "transfer", friction)
    assert_solved(res)
    lo, hi = force_bounds(net, friction=friction)
    assert np.all(res.normal >= lo - 1e-5 * res.mean_normal) and np.all(res.normal <= hi + 1e-5 * res.mean_normal)


@pytest.mark.slow
def test_fig8_lattice_nnls_qps_and_transfer():
    net = library.fig8_network(nx=12, ny=12, seed=3)
    qps = {m: solve(net, "nnls", m, False) for m in ("clarabel", "osqp", "scipy_nnls")}
    for res in qps.values():
        assert_solved(res)
    lo, hi = force_bounds(net, friction=False)
    for res in qps.values():
        assert np.all(res.normal >= lo - 1e-5 * res.mean_normal) and np.all(res.normal <= hi + 1e-5 * res.mean_normal)
    transfer = solve(net, "nnls", "transfer", False)
    assert_solved(transfer)
    assert np.all(transfer.normal >= lo - 1e-5) and np.all(transfer.normal <= hi + 1e-5)
