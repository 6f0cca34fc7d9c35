"""Per-contact force bounds: hand-derived ranges, unbounded self-stresses, subsets,
agreement of the HiGHS and Clarabel engines, and the shortcuts against plain LPs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import linprog

from contactopt import library, read
from contactopt.errors import OptionError
from contactopt.static import StaticProblem, Status
from contactopt.static import bounds as bounds_mod
from contactopt.static.bounds import force_bounds
from contactopt.static.highs_ import lp_data
from contactopt.testing import cases
from contactopt.testing.cases import loaded_box

LOADED_BOX = cases.get("loaded_box-frictionless")
"""2 x 2 disks in a box with a loaded lid (P) and left wall (Q): the admissible set is the rectangle
[0, P] x [0, Q] of the two load splits, h = 2, every bound in closed form (its Case.derivation)."""


def test_disk_in_corner_is_determinate():
    case = cases.get("disk_in_corner-frictionless")
    lo_x, hi_x = case.expected_bounds()
    np.testing.assert_allclose(lo_x, 2 ** -0.5, rtol=1e-15)
    lo, hi = force_bounds(case.network(), friction=False)
    np.testing.assert_allclose(lo, lo_x, atol=1e-9)
    np.testing.assert_allclose(hi, hi_x, atol=1e-9)


@pytest.mark.parametrize("P,Q", [(2.0, 1.0), (3.0, 0.5)])
@pytest.mark.parametrize("method", ["highs", "clarabel"])
def test_rectangle_bounds_by_hand(method, P, Q):
    net = loaded_box(P, Q)
    b = force_bounds(net, method=method, friction=False)
    lo_x, hi_x = LOADED_BOX.expected_bounds(net)
    tol = 1e-9 if method == "highs" else 1e-6
    np.testing.assert_allclose(b.lo, lo_x, atol=tol * 10)
    np.testing.assert_allclose(b.hi, hi_x, atol=tol * 10)
    assert b.report.status is Status.SOLVED and not b.report.unbounded.any()


@pytest.mark.parametrize("method", ["highs", "clarabel"])
def test_fixed_walls_on_opposite_sides_give_inf(method):
    net = library.disk_four_walls()
    b = force_bounds(net, method=method, friction=False)
    lo, hi = b
    assert np.all(np.isinf(hi)) and b.report.unbounded.all()
    assert b.report.status is Status.SOLVED  # a result, not a failure
    # the floor carries at least the weight; the other walls can be unloaded
    np.testing.assert_allclose(lo, [1.0, 0.0, 0.0, 0.0], atol=1e-7)


def test_three_disks_in_box_only_the_horizontal_chain_is_unbounded():
    net = library.three_disks_in_box()
    lo, hi = force_bounds(net, friction=False)
    horizontal = np.abs(net.normals[:, 0]) > 0.99
    assert np.all(np.isinf(hi[horizontal])) and np.all(np.isfinite(hi[~horizontal]))
    # the top disk's two contacts are determinate: N = 1 / (2 cos 30)
    top = np.flatnonzero(net.pairs[:, 1] == 2)
    np.testing.assert_allclose(lo[top], 1 / np.sqrt(3), atol=1e-9)
    np.testing.assert_allclose(hi[top], 1 / np.sqrt(3), atol=1e-9)


def test_subset_fast_path_matches_full():
    net = library.random_network(n=16, seed=3)
    full = force_bounds(net)
    sub = force_bounds(net, contacts=[2, 5, 7])
    np.testing.assert_allclose(sub.lo[[2, 5, 7]], full.lo[[2, 5, 7]], atol=1e-7)
    np.testing.assert_allclose(sub.hi[[2, 5, 7]], full.hi[[2, 5, 7]], atol=1e-7)
    others = np.setdiff1d(np.arange(net.n_contacts), [2, 5, 7])
    assert np.all(np.isnan(sub.lo[others])) and np.all(np.isnan(sub.hi[others]))
    assert sub.report.n_solves < full.report.n_solves
    mask = np.zeros(net.n_contacts, dtype=bool)
    mask[[2, 5]] = True
    np.testing.assert_array_equal(force_bounds(net, contacts=mask).report.contacts, [2, 5])


@pytest.mark.parametrize("seed", [0, 1])
def test_shortcuts_agree_with_plain_linprog(seed):
    """Every bound (including lo = 0 shortcuts and inf from rays) against an independent LP."""
    net = library.random_network(n=9, seed=seed)
    b = force_bounds(net)
    p = StaticProblem.from_network(net)
    _, _, bounds = lp_data(p)
    for a in range(net.n_contacts):
        c = np.zeros(p.n_contacts)
        c[a] = 1.0
        mn = linprog(c, A_eq=p.H, b_eq=-p.F, bounds=bounds, method="highs")
        mx = linprog(-c, A_eq=p.H, b_eq=-p.F, bounds=bounds, method="highs")
        assert mn.status == 0
        assert np.isclose(b.lo[a], mn.fun * p.f_ref, atol=1e-7)
        if mx.status == 3:
            assert np.isinf(b.hi[a])
        else:
            assert np.isclose(b.hi[a], -mx.fun * p.f_ref, atol=1e-7)


@pytest.mark.parametrize("seed", [0, 4])
def test_highs_and_clarabel_agree_with_friction_2d(seed):
    net = library.random_network(n=9, seed=seed, mu=0.4, load="consistent", friction_load=True)
    a = force_bounds(net, friction=True, method="highs")
    c = force_bounds(net, friction=True, method="clarabel")
    np.testing.assert_array_equal(np.isinf(a.hi), np.isinf(c.hi))
    fin = np.isfinite(a.hi)
    scale = max(1.0, float(np.abs(a.hi[fin]).max(initial=1.0)))
    np.testing.assert_allclose(a.lo, c.lo, atol=1e-5 * scale)
    np.testing.assert_allclose(a.hi[fin], c.hi[fin], atol=1e-5 * scale)


def test_bound_achieving_solutions_are_admissible_3d():
    net = library.sphere_pyramid()
    b = force_bounds(net, friction=True, keep_solutions=True)
    p = StaticProblem.from_network(net, friction=True)
    assert b.report.method == "clarabel" and b.report.solutions
    for (a, sense), r in b.report.solutions.items():
        rs = r.ravel() / p.f_ref
        assert p.equilibrium_residual(rs) < 1e-6 and p.cone_violation(rs) < 1e-6
        assert np.isclose(r[a, 0], b.lo[a] if sense == "min" else b.hi[a], atol=1e-6)
    assert np.all(b.lo <= b.hi + 1e-9)


def test_infeasible_network_returns_status_and_warns():
    with pytest.warns(RuntimeWarning, match="no static solution"):
        b = force_bounds(library.one_sided_support())
    assert b.report.status is Status.INFEASIBLE
    assert np.all(np.isnan(b.lo)) and np.all(np.isnan(b.hi))


def test_bad_arguments():
    net = library.disk_in_corner()
    with pytest.raises(OptionError, match="unknown method 'simplex'; available: auto, highs, clarabel"):
        force_bounds(net, method="simplex")
    with pytest.raises(OptionError, match="contact index 5 out of range; the network has 2 contacts"):
        force_bounds(net, contacts=[0, 5], friction=False)
    with pytest.raises(OptionError, match="3D Coulomb cones need method 'clarabel'"):
        force_bounds(library.sphere_in_corner(), friction=True, method="highs")
    with pytest.raises(OptionError, match=r"mask has shape \(3,\); expected \(2,\)"):
        force_bounds(net, contacts=np.ones(3, dtype=bool), friction=False)


def test_top_level_export():
    import contactopt

    assert contactopt.force_bounds is force_bounds and "force_bounds" in contactopt.__all__
    lo, hi = contactopt.force_bounds(library.disk_four_walls(), friction=False)
    assert np.all(np.isinf(hi)) and lo[0] == pytest.approx(1.0)


def test_dependent_equilibrium_rows_are_not_called_infeasible():
    """Feasible by construction; HiGHS presolve would call it infeasible (highs_ docstring)."""
    net = library.random_network(n=64, dim=2, seed=9, load="consistent")
    b = force_bounds(net, contacts=[0, 1, 2])
    assert b.report.status is Status.SOLVED
    r0 = np.asarray(net.meta["r0"])[:, 0]
    assert np.all(b.lo[:3] <= r0[:3] + 1e-7) and np.all(b.hi[:3] >= r0[:3] - 1e-7)


# ---------------------------------------------------------------- every bound checked by contactopt

DATA = Path(__file__).parent / "data"


def _assert_attained(b, problem: StaticProblem) -> None:
    """Every finite bound is the normal force of a solution that passes contactopt's own check."""
    rep = b.report
    zero_tol = (bounds_mod.ZERO_TOL if rep.method == "highs" else bounds_mod.CLARABEL_ZERO_TOL) * problem.f_ref
    for a in rep.contacts:
        a = int(a)
        for sense, value, status in (("min", b.lo[a], rep.lo_status[a]), ("max", b.hi[a], rep.hi_status[a])):
            assert status in ("verified", "shortcut", "unbounded"), (a, sense, status)
            if status == "unbounded":
                assert sense == "max" and np.isposinf(value) and rep.unbounded[a]
                continue
            r = (rep.solutions if status == "verified" else rep.witnesses)[(a, sense)]
            rs = r.ravel() / problem.f_ref
            assert problem.equilibrium_residual(rs) <= rep.check_tol
            assert problem.cone_violation(rs) <= rep.check_tol
            if status == "verified":
                assert value == pytest.approx(max(r[a, 0], 0.0), rel=1e-12, abs=1e-300)
            else:
                assert value == 0.0 and r[a, 0] <= zero_tol
    assert rep.n_verified == rep.n_checked and rep.unverified.size == 0
    assert rep.max_residual <= rep.check_tol and rep.max_cone_violation <= rep.check_tol


@pytest.mark.parametrize("method", ["highs", "clarabel"])
def test_every_bound_attained_by_a_checked_solution_hyperstatic(method):
    net = loaded_box()
    p = StaticProblem.from_network(net, friction=False)
    b = force_bounds(p, method=method, keep_solutions=True)
    assert b.report.status is Status.SOLVED
    _assert_attained(b, p)
    assert np.count_nonzero(b.report.lo_status == "shortcut") > 0  # witnesses were needed


def test_every_bound_attained_by_a_checked_solution_3d_friction():
    p = StaticProblem.from_network(library.sphere_pyramid(), friction=True)
    b = force_bounds(p, keep_solutions=True)
    assert b.report.method == "clarabel" and b.report.status is Status.SOLVED
    _assert_attained(b, p)


@pytest.mark.parametrize("sample, contacts", [("liggghts_walls_3d", [0, 200, 455, 598]),
                                              ("lammps_3d_N500", [450])])
def test_dem_frictional_bounds_are_checked(sample, contacts):
    """The two samples whose unscaled Clarabel solves failed contactopt's check (docs/static.md)."""
    p = StaticProblem.from_network(read(DATA / sample), friction=True)
    b = force_bounds(p, contacts=contacts, keep_solutions=True)
    assert b.report.status is Status.SOLVED, b.report.message
    assert b.report.scale > 10  # <N> is tens of load units: the engine's unknowns are r / <N>
    _assert_attained(b, p)
    assert np.all(b.lo[contacts] <= b.hi[contacts])


@pytest.fixture
def perturbed_clarabel(monkeypatch):
    """Clarabel's answers to ``max r_{contact,n}`` raised by 5 % of their largest force (out of equilibrium);
    ``contact`` None (the start) perturbs nothing, ``attempts`` selects which solver attempts are perturbed."""
    state = {"contact": None, "attempts": (0, 1), "m": 1}
    orig = bounds_mod._ClarabelBounds._solve

    def solve(self, q, attempt):
        name, y, it = orig(self, q, attempt)
        if state["contact"] is None:
            return name, y, it
        target = np.zeros_like(q)
        target[state["contact"] * state["m"]] = -1.0
        if y is not None and attempt in state["attempts"] and np.array_equal(q, target):
            y = y.copy()
            y[::state["m"]] += 0.05 * np.abs(y).max()
        return name, y, it

    monkeypatch.setattr(bounds_mod._ClarabelBounds, "_solve", solve)
    return state


def test_unverifiable_bound_is_flagged_not_returned(perturbed_clarabel):
    net = loaded_box()
    p = StaticProblem.from_network(net, friction=False)
    good = force_bounds(p, method="clarabel")
    perturbed_clarabel.update(contact=3, m=1)
    with pytest.warns(RuntimeWarning, match=r"1 bound\(s\) are nan: 1 contact\(s\) whose optimiser failed"):
        b = force_bounds(p, method="clarabel")
    rep = b.report
    assert np.isnan(b.hi[3]) and rep.hi_status[3] == "unverified" and rep.unverified.tolist() == [3]
    assert rep.status is Status.INACCURATE and rep.status is not Status.SOLVED
    assert rep.n_checked == rep.n_verified + 2 and rep.n_retried == 1  # both attempts rejected
    others = np.arange(net.n_contacts) != 3
    np.testing.assert_allclose(b.hi[others], good.hi[others], atol=1e-6)
    np.testing.assert_allclose(b.lo, good.lo, atol=1e-6)
    assert "1 contacts unverified" in str(rep)


def test_retry_recovers_a_rejected_answer(perturbed_clarabel):
    p = StaticProblem.from_network(loaded_box(), friction=False)
    perturbed_clarabel.update(contact=3, m=1, attempts=(0,))
    b = force_bounds(p, method="clarabel", keep_solutions=True)
    rep = b.report
    assert rep.status is Status.SOLVED and rep.hi_status[3] == "verified" and rep.n_retried == 1
    assert rep.n_checked == rep.n_verified + 1
    assert p.equilibrium_residual(rep.solutions[(3, "max")].ravel() / p.f_ref) <= rep.check_tol


def test_unverifiable_highs_answers_and_rays_are_flagged(monkeypatch):
    orig_run = bounds_mod._HighsBounds.run

    def run(self, cols, sign, attempt=0):
        kind, x, val, it = orig_run(self, cols, sign, attempt)
        if kind == "optimal" and len(cols) == 1 and cols[0] == 0 and sign < 0:
            x = x.copy()
            x[0] += 0.5  # max r_0: a larger value than the optimum, out of equilibrium
            val = -x[0]
        return kind, x, val, it

    monkeypatch.setattr(bounds_mod._HighsBounds, "run", run)
    p = StaticProblem.from_network(loaded_box(), friction=False)
    with pytest.warns(RuntimeWarning, match="failed contactopt's check"):
        b = force_bounds(p, method="highs")
    assert np.isnan(b.hi[0]) and b.report.hi_status[0] == "unverified" and b.report.unverified.tolist() == [0]
    assert np.isfinite(b.hi[1:]).all() and np.isfinite(b.lo).all()
    # an unbounded maximisation without a ray to verify is not reported as inf
    monkeypatch.setattr(bounds_mod._HighsBounds, "run", orig_run)
    monkeypatch.setattr(bounds_mod._HighsBounds, "ray", lambda self: None)
    with pytest.warns(RuntimeWarning, match="failed contactopt's check"):
        b = force_bounds(library.disk_four_walls(), friction=False, method="highs")
    assert np.all(np.isnan(b.hi)) and set(b.report.hi_status) == {"unverified"}
    assert not b.report.unbounded.any()


def test_check_tol_must_be_positive():
    with pytest.raises(OptionError, match="check_tol must be a positive number, got 0.0"):
        force_bounds(library.disk_in_corner(), friction=False, check_tol=0.0)
