"""The transfer relaxation (methods "transfer" and "transfer_accel") and its kernels.

References come from outside the code under test: the paper's transfer
equation written from in/out forces by hand, Clarabel's NNLS on the same
problems, and Clarabel on each small local cone problem.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from contactopt import ContactNetwork, OptionError, Wall, solve_static
from contactopt.library import (
    TEXTBOOK_CASES,
    disk_in_corner,
    disk_on_slope,
    hole_in_load_path,
    one_sided_support,
    random_network,
    sphere_in_corner,
    sphere_pyramid,
    square_packing,
)
from contactopt.static import StaticProblem, Status
from contactopt.static import _kernels as K
from contactopt.static.certify import CERT_TOL
from contactopt.static.transfer import contact_coloring

KERNELS = ["python"] + (["numba"] if K.HAVE_NUMBA else [])
METHODS = ["transfer", "transfer_accel"]


def _two_disks(load0: float, load1: float) -> ContactNetwork:
    """Wall | disk 0 | disk 1 | wall along x; middle contact first."""
    walls = [Wall([0.0, 0.0], [1.0, 0.0], name="left"), Wall([4.0, 0.0], [-1.0, 0.0], name="right")]
    return ContactNetwork([[1.0, 0.0], [3.0, 0.0]], [1.0, 1.0], [[0, 1], [2, 0], [3, 1]], masses=[1.0, 1.0],
                          boundaries=walls, loads=[[load0, 0.0], [load1, 0.0]])


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("loads, forces", [((3.0, -1.0), (5.0, 0.5, 2.0)), ((-3.0, 1.0), (0.2, 0.1, 0.3)),
                                           ((0.7, -0.2), (0.0, 2.0, 0.0))])
def test_two_disks_transfer_equation(kernel: str, loads: tuple[float, float], forces: tuple[float, float, float]):
    # paper Eq. 6-7: N' = (N_in - N_out)/2, N'' = max(0, N'), for the contact between two free disks
    net = _two_disks(*loads)
    p = StaticProblem.from_network(net)
    assert p.col_norm2[0] == pytest.approx(2.0)
    _, a, b = forces
    # along n = +x: pushes disk 0 towards disk 1 (+x) and disk 1 towards disk 0 (-x)
    comps = [loads[0], a, -loads[1], b]  # load on 0, left wall on 0, load on 1 (sign flipped), right wall on 1
    n_in = sum(c for c in comps if c > 0)
    n_out = -sum(c for c in comps if c < 0)
    expected = max(0.0, 0.5 * (n_in - n_out))
    r = np.array(forces) / p.f_ref
    res = p.residual(r)
    Hc = p.H.tocsc()
    Hc.sort_indices()
    k = K.kernels(kernel)
    k.sweep_normal(Hc.indptr.astype(np.int64), Hc.indices.astype(np.int64), Hc.data, p.col_norm2,
                   np.array([0], dtype=np.int64), r, res)
    assert r[0] * p.f_ref == pytest.approx(expected, abs=1e-12)
    assert np.allclose(res, p.residual(r), atol=1e-12)  # incremental residual stays exact


def _cases() -> list[tuple[str, ContactNetwork, bool]]:
    out = []
    for name, make in TEXTBOOK_CASES.items():
        net = make()
        for fr in (False, True):
            if name == "sphere_pyramid" and not fr:
                continue  # frictionless pyramid is infeasible: tested below
            out.append((f"{name}-{'fr' if fr else 'nofr'}", net, fr))
    for dim, mu, n in ((2, 0.0, 30), (2, 0.5, 30), (3, 0.0, 27), (3, 0.5, 8)):
        net = random_network(n=n, dim=dim, mu=mu, seed=3, load="consistent", friction_load=mu > 0)
        out.append((f"random{dim}d-mu{mu}", net, mu > 0))
    return out


CASES = _cases()


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name, net, friction", CASES, ids=[c[0] for c in CASES])
def test_same_residual_as_clarabel_nnls(method: str, name: str, net: ContactNetwork, friction: bool):
    tol = 1e-7
    res = solve_static(net, method=method, friction=friction, tol=tol)
    ref = solve_static(net, method="clarabel", friction=friction, tol=tol)
    assert ref.status is Status.SOLVED
    assert res.status is Status.SOLVED, res.message
    assert res.equilibrium_residual() <= tol and res.cone_violation() <= 1e-12
    # the same (zero) NNLS residual, in newtons, relative to the load scale
    assert abs(res.residual_norm() - ref.residual_norm()) <= 1e-6 * res.mean_normal
    # both rules' measures are reported and the residual is contactopt's own
    assert res.info["residual"] == pytest.approx(res.equilibrium_residual(), rel=1e-9, abs=1e-15)
    assert np.isfinite(res.info["step"])


@pytest.mark.parametrize("method", METHODS)
def test_infeasible_nnls_value_matches_clarabel(method: str):
    net = sphere_pyramid()  # frictionless: no equilibrium
    res = solve_static(net, method=method, tol=1e-8, friction=False)
    ref = solve_static(net, method="clarabel", tol=1e-8, friction=False)
    assert res.status is Status.INFEASIBLE
    assert res.residual_norm() == pytest.approx(ref.residual_norm(), rel=1e-5)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("make", [disk_in_corner, sphere_in_corner])
def test_isostatic_same_forces_as_clarabel(method: str, make):
    net = make()
    res = solve_static(net, method=method, tol=1e-10, friction=False)
    ref = solve_static(net, method="clarabel", formulation="feasibility", tol=1e-10, friction=False)
    assert res.status is Status.SOLVED
    np.testing.assert_allclose(res.r, ref.r, atol=1e-8)


INFEASIBLE = [("disk_on_slope", disk_on_slope, False), ("disk_on_slope_mu", lambda: disk_on_slope(mu=0.3), True),
              ("one_sided_support", one_sided_support, False), ("hole_in_load_path", hole_in_load_path, False),
              ("hole_in_load_path_fr", hole_in_load_path, True),
              ("sphere_pyramid_mu_floor_0", lambda: sphere_pyramid(mu_floor=0.0), False)]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("name, make, friction", INFEASIBLE, ids=[c[0] for c in INFEASIBLE])
def test_infeasible_cases_give_verified_mechanism(method: str, name: str, make, friction: bool):
    net = make()
    # a prebuilt problem: hole_in_load_path has mu = 0, whose frictional problem (cones reduced to
    # rays, rotations kept) solve_static(net, friction=True) refuses
    res = solve_static(StaticProblem.from_network(net, friction), method=method, friction=friction, tol=1e-8)
    assert res.status is Status.INFEASIBLE, res.message
    mech = res.mechanism
    assert mech is not None and mech.moving_particles.size > 0
    # check the certificate here, from the unscaled H and F: H^T v in K*, F.v > 0
    from contactopt import equilibrium_matrix, load_vector
    H = equilibrium_matrix(net, friction)
    F = load_vector(net, friction)
    u = (H.T @ mech.v).reshape(net.n_contacts, -1)
    assert float(F @ mech.v) > 1e-8
    slack = CERT_TOL * np.abs(u).max()  # the tolerance solve_static accepts a certificate at
    if friction:
        assert np.all(net.mu * np.linalg.norm(u[:, 1:], axis=1) <= u[:, 0] + slack)
    else:
        assert np.all(u[:, 0] >= -slack)


def _random_case(dim: int, mu: float) -> StaticProblem:
    net = random_network(n=12 if dim == 2 else 8, dim=dim, mu=mu, seed=5, load="consistent", friction_load=mu > 0)
    return StaticProblem.from_network(net, friction=mu > 0)


@pytest.mark.skipif(not K.HAVE_NUMBA, reason="numba not installed")
@pytest.mark.parametrize("dim, mu", [(2, 0.0), (2, 0.4), (3, 0.0), (3, 0.4)])
@pytest.mark.parametrize("order", ["natural", "coloring", "random"])
def test_numba_and_python_paths_agree(dim: int, mu: float, order: str):
    p = _random_case(dim, mu)
    opts = {"order": order, "check_every": 1}
    a = solve_static(p, method="transfer", tol=1e-3, max_iter=7, options={**opts, "kernel": "numba"})
    b = solve_static(p, method="transfer", tol=1e-3, max_iter=7, options={**opts, "kernel": "python"})
    assert a.info["kernel"] == "numba" and b.info["kernel"] == "python"
    assert a.iterations == b.iterations
    np.testing.assert_allclose(a.r, b.r, rtol=1e-10, atol=1e-12 * a.mean_normal)


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("order, extra", [("natural", {}), ("reversed", {}), ("random", {"reshuffle": True}),
                                          ("random", {"reshuffle": False, "seed": 4}), ("coloring", {})])
def test_every_sweep_order_converges(kernel: str, order: str, extra: dict):
    net = random_network(n=30, seed=2, load="consistent")
    res = solve_static(net, method="transfer", tol=1e-8, options={"order": order, "kernel": kernel, **extra})
    assert res.status is Status.SOLVED
    assert res.equilibrium_residual() <= 1e-8
    assert res.info["order"] == order


def test_initial_forces_select_different_admissible_solutions():
    # hyperstatic (h = 6): the answer depends on the start, every answer balances
    net = square_packing(3, mu=0.0)
    start = np.random.default_rng(0).uniform(0.0, 2.0, (net.n_contacts, 1))
    a = solve_static(net, method="transfer", tol=1e-10)
    b = solve_static(net, method="transfer", tol=1e-10, options={"initial": start})
    for res in (a, b):
        assert res.status is Status.SOLVED and res.r.min() >= 0
    assert np.abs(a.r - b.r).max() > 1e-2 * a.mean_normal


def test_coloring_is_proper():
    for fr in (False, True):
        p = StaticProblem.from_network(random_network(n=30, seed=1, mu=0.5), friction=fr)
        col = contact_coloring(p, "python")
        pat = abs(p.H).tocsc()
        rows = [set() for _ in range(p.n_contacts)]
        for j in range(pat.shape[1]):
            rows[j // p.m].update(pat.indices[pat.indptr[j]:pat.indptr[j + 1]].tolist())
        for a in range(p.n_contacts):
            for b in range(a + 1, p.n_contacts):
                if rows[a] & rows[b]:
                    assert col[a] != col[b]
        if K.HAVE_NUMBA:
            np.testing.assert_array_equal(col, contact_coloring(p, "numba"))


def test_step_rule_and_residual_rule():
    net = random_network(n=30, seed=4, load="consistent")
    step = solve_static(net, method="transfer", tol=1e-2, options={"stop": "step", "check_every": 1})
    resid = solve_static(net, method="transfer", tol=1e-2, options={"stop": "residual", "check_every": 1})
    assert step.info["stop"] == "step" and resid.info["stop"] == "residual"
    assert step.info["step"] < 1e-2
    assert resid.info["residual"] <= 1e-2
    # both measures reported for both rules, the residual being contactopt's own
    for res in (step, resid):
        assert res.info["residual"] == pytest.approx(res.equilibrium_residual(), rel=1e-9)
        h = res.info["history"]
        assert len(h["iteration"]) == len(h["residual"]) == len(h["step"]) == res.iterations
    # the step is not the residual: the rules stop at different sweeps
    assert step.iterations != resid.iterations


@pytest.mark.parametrize("method", METHODS)
def test_callback_protocol_and_stop(method: str):
    net = random_network(n=30, seed=4, load="consistent")
    seen: list[dict] = []

    def cb(d: dict) -> None:
        seen.append(d)
        if d["iteration"] >= 3:
            raise StopIteration

    res = solve_static(net, method=method, tol=1e-12, callback=cb)
    assert res.status is Status.STOPPED
    # called after every sweep (transfer) or every Anderson step of mix_every = 2 sweeps (transfer_accel)
    expected = [1, 2, 3] if method == "transfer" else [2, 4]
    assert [d["iteration"] for d in seen] == expected
    assert set(seen[0]) >= {"iteration", "residual", "step", "r"}
    p = res.problem
    assert seen[-1]["residual"] == pytest.approx(p.equilibrium_residual(seen[-1]["r"]), rel=1e-9)
    np.testing.assert_allclose(res.r_scaled, seen[-1]["r"])


def test_keyboard_interrupt_returns_current_forces():
    net = random_network(n=30, seed=4, load="consistent")

    def cb(d: dict) -> None:
        if d["iteration"] == 2:
            raise KeyboardInterrupt

    res = solve_static(net, method="transfer", tol=1e-12, callback=cb)
    assert res.status is Status.STOPPED and res.iterations == 2
    assert "interrupted" in res.message


def test_max_iter_status_and_warm_start():
    net = random_network(n=30, seed=4, load="consistent")
    short = solve_static(net, method="transfer", tol=1e-10, max_iter=3)
    assert short.status is Status.MAX_ITER and short.iterations == 3
    # a previous result, or its forces in newtons, as the initial forces
    full = solve_static(net, method="transfer", tol=1e-9)
    again = solve_static(net, method="transfer", tol=1e-9, options={"initial": full, "check_every": 1})
    assert again.status is Status.SOLVED and again.iterations == 1
    arr = solve_static(net, method="transfer", tol=1e-9, max_iter=1, options={"initial": full.r})
    np.testing.assert_allclose(arr.r, again.r, atol=1e-12)


def test_accel_needs_fewer_sweeps():
    net = random_network(n=100, seed=6, load="consistent")
    plain = solve_static(net, method="transfer", tol=1e-8)
    accel = solve_static(net, method="transfer_accel", tol=1e-8)
    assert plain.status is accel.status is Status.SOLVED
    assert accel.iterations < plain.iterations
    assert accel.info["accepted"] > 0


def test_option_errors_name_the_problem():
    net = disk_in_corner()
    with pytest.raises(OptionError, match="order.*natural, reversed, random, coloring.*'zigzag'"):
        solve_static(net, method="transfer", options={"order": "zigzag"}, friction=False)
    with pytest.raises(OptionError, match=r"shape \(2, 1\).*\(3, 1\)"):
        solve_static(net, method="transfer", options={"initial": np.ones((3, 1))}, friction=False)
    with pytest.raises(OptionError, match="'zeros', an \\(n_c, m\\) array or a StaticResult"):
        solve_static(net, method="transfer", options={"initial": "ones"})
    with pytest.raises(OptionError, match="'stop' must be 'residual' or 'step'"):
        solve_static(net, method="transfer", options={"stop": "forever"})
    with pytest.raises(OptionError, match="'memory' applies to method 'transfer_accel'"):
        solve_static(net, method="transfer", options={"memory": 3})
    with pytest.raises(OptionError, match="cannot solve 'feasibility'.*formulation 'nnls'"):
        solve_static(net, method="transfer", formulation="feasibility")
    with pytest.raises(OptionError, match="'seed' must be an integer, got 'a'"):
        solve_static(net, method="transfer", options={"order": "random", "seed": "a"})
    with pytest.raises(OptionError, match="'check_every' must be a positive integer, got 0"):
        solve_static(net, method="transfer", options={"check_every": 0})
    with pytest.raises(OptionError, match="kernel backend must be 'auto', 'numba' or 'python'"):
        solve_static(net, method="transfer", options={"kernel": "cuda"})


# ------------------------------------------------------------- local cone problem
def _clarabel_block(W: np.ndarray, c: np.ndarray, mu: float) -> np.ndarray:
    import clarabel

    m = c.size
    P = sp.csc_matrix(np.triu(W))
    if m == 2:
        A = sp.csc_matrix(-np.array([[1.0, 0.0], [mu, -1.0], [mu, 1.0]]))
        b = np.zeros(3)
        cones = [clarabel.NonnegativeConeT(3)]
    else:
        A = sp.csc_matrix(-np.array([[1.0, 0, 0], [mu, 0, 0], [0, 1.0, 0], [0, 0, 1.0]]))
        b = np.zeros(4)
        cones = [clarabel.NonnegativeConeT(1), clarabel.SecondOrderConeT(3)]
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_gap_abs = st.tol_gap_rel = st.tol_feas = 1e-12
    sol = clarabel.DefaultSolver(P, c, A, b, cones, st).solve()
    return np.asarray(sol.x)


def _cone_projection(x: np.ndarray, mu: float) -> np.ndarray:
    """Euclidean projection on {x_n >= 0, |x_t| <= mu x_n} (written here, independently of the kernels)."""
    rn, t = x[0], float(np.linalg.norm(x[1:]))
    if t <= mu * rn:
        return x.copy()
    if mu * t <= -rn:
        return np.zeros_like(x)
    s = (rn + mu * t) / (1.0 + mu * mu)
    return np.concatenate([[s], x[1:] * mu * s / t])


@pytest.mark.parametrize("kernel", KERNELS)
@pytest.mark.parametrize("m", [2, 3])
def test_local_cone_qp_matches_clarabel(kernel: str, m: int):
    rng = np.random.default_rng(10 + m)
    for trial in range(60):
        rank = m if trial % 3 else int(rng.integers(1, m))  # a third of the blocks singular
        A = rng.normal(size=(m, rank))
        W = A @ A.T
        c = A @ rng.normal(size=rank)  # in the range of W, as b - W r_a is in a sweep
        mu = float(rng.uniform(0.05, 3.0))  # mu > 1 too: the dual cone is then narrower than the cone
        x = K.local_cone_qp(W, c, mu, backend=kernel)
        y = _clarabel_block(W, c, mu)
        qx, qy = (0.5 * z @ W @ z + c @ z for z in (x, y))
        assert x[0] >= 0 and np.linalg.norm(x[1:]) <= mu * x[0] * (1 + 1e-12) + 1e-15
        assert qx <= qy + 1e-7 * (1 + abs(qy))
        if rank == m:
            # optimality itself: x is a fixed point of the projected gradient step (exact to round-off;
            # Clarabel's interior point, the reference, is only good to ~1e-6 here)
            step = 1.0 / np.linalg.norm(W, 2)
            fixed = _cone_projection(x - step * (W @ x + c), mu)
            assert np.abs(fixed - x).max() <= 1e-10 * (1 + np.abs(x).max())
            np.testing.assert_allclose(x, y, atol=1e-4 * (1 + np.abs(y).max()))


def test_local_cone_qp_never_worse_than_start_and_frictionless():
    W = np.array([[2.0]])
    assert K.local_cone_qp(W, np.array([-3.0]), 0.0)[0] == pytest.approx(1.5)
    assert K.local_cone_qp(W, np.array([3.0]), 0.0)[0] == 0.0
    rng = np.random.default_rng(0)
    A = rng.normal(size=(3, 3))
    W3 = A @ A.T
    c = A @ rng.normal(size=3)
    x0 = np.array([1.0, 0.1, 0.2])
    x = K.local_cone_qp(W3, c, 0.5, x0)
    q = lambda z: 0.5 * z @ W3 @ z + c @ z  # noqa: E731
    assert q(x) <= q(x0)
    with pytest.raises(OptionError, match="m in 1..3"):
        K.local_cone_qp(np.eye(4), np.ones(4), 0.5)
