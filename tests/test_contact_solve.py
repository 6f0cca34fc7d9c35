"""Solvers of the per-step contact problem: solve_contact and its methods."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import contactopt as co
from contactopt import OptionError, Status
from contactopt.contact import ContactProblem, solve_contact
from contactopt.contact._kernels import kernels, local_solve
from contactopt.contact.nsgs import diagonal_blocks

FRICTIONLESS = ("nsgs", "clarabel", "osqp", "lemke")


def random_problem(n_bodies: int, n_contacts: int, m: int, mu: float, seed: int, dof: int = 3) -> ContactProblem:
    """W = H^T M^-1 H of a random contact structure: each contact couples two random bodies of ``dof`` DOFs."""
    rng = np.random.default_rng(seed)
    rows, cols, vals = [], [], []
    for a in range(n_contacts):
        for b, sign in zip(rng.choice(n_bodies, 2, replace=False), (-1.0, 1.0)):
            blk = sign * rng.standard_normal((dof, m))
            for p in range(dof):
                for k in range(m):
                    rows.append(b * dof + p)
                    cols.append(a * m + k)
                    vals.append(blk[p, k])
    H = sp.csr_matrix((vals, (rows, cols)), shape=(n_bodies * dof, n_contacts * m))
    W = (H.T @ sp.diags(rng.uniform(0.5, 2.0, n_bodies * dof)) @ H).tocsr()
    q = H.T @ rng.standard_normal(n_bodies * dof) + 0.3 * rng.standard_normal(n_contacts * m)
    return ContactProblem(W=W, q=q, mu=mu, m=m)


def rel(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.linalg.norm(a - b) / max(np.linalg.norm(b), 1e-300))


@pytest.mark.parametrize("method", FRICTIONLESS)
def test_two_contact_lcps_with_known_answers(method):
    # W = [[2, 1], [1, 2]], q = (-1, 2). Try r_2 = 0: u_1 = 2 r_1 - 1 = 0 gives r_1 = 1/2, and then
    # u_2 = r_1 + 2 = 5/2 >= 0: r = (1/2, 0), u = (0, 5/2), complementary. (Both active would need
    # r = -W^-1 q = (4/3, -5/3), negative.) W is PD, so this solution is the only one.
    p = ContactProblem(W=sp.csr_matrix([[2.0, 1.0], [1.0, 2.0]]), q=[-1.0, 2.0], mu=0.0, m=1)
    res = solve_contact(p, method=method, tol=1e-10)
    assert res.status is Status.SOLVED, res.message
    assert np.allclose(res.r, [0.5, 0.0], atol=1e-9) and np.allclose(res.u, [0.0, 2.5], atol=1e-9)
    assert res.error_siconos <= 1e-10 and res.formulation_solved == "lcp"
    # Singular W = [[1, 1], [1, 1]], q = (-1, -1): u_1 = u_2 = r_1 + r_2 - 1; with r_1 + r_2 = 1 both u are 0,
    # while r_1 + r_2 < 1 gives u < 0 and > 1 gives u > 0 with r != 0: every solution has u = 0, r_1 + r_2 = 1,
    # r itself is not unique.
    p = ContactProblem(W=sp.csr_matrix(np.ones((2, 2))), q=[-1.0, -1.0], mu=0.0, m=1)
    res = solve_contact(p, method=method, tol=1e-10)
    assert res.status is Status.SOLVED, res.message
    assert np.allclose(res.u, 0.0, atol=1e-9) and res.r.sum() == pytest.approx(1.0, abs=1e-9)
    assert np.all(res.r >= -1e-12)


def test_lemke_ray_on_an_infeasible_lcp():
    # W = [[1, -1], [-1, 1]], q = (-1, -1): d = (1, 1) has W d = 0 and q.d = -2 < 0, so u = W r + q >= 0 forces
    # (u_1 + u_2) = -2 >= 0: impossible. Lemke must end on a ray, reported as infeasible, never solved.
    p = ContactProblem(W=sp.csr_matrix([[1.0, -1.0], [-1.0, 1.0]]), q=[-1.0, -1.0], mu=0.0, m=1)
    res = solve_contact(p, method="lemke")
    assert res.status is Status.INFEASIBLE and "ray" in res.message
    assert res.error_siconos > 0.1


def test_lemke_on_degenerate_integer_lcps_agrees_with_an_lp_feasibility_test():
    # Integer W = A^T A (duplicated columns: tied rows), integer q with runs of equal entries: degenerate
    # pivots everywhere. For PSD W the LCP is solvable iff no d >= 0 has W d = 0 and q.d < 0 (an LP decides it).
    from scipy.optimize import linprog

    rng = np.random.default_rng(0)
    verdicts = {"solved": 0, "infeasible": 0}
    for trial in range(130):  # trial 120 ends on a ray with max r = 1.5e13 and scaled error 2.6e-12
        n = int(rng.integers(2, 30))
        k = int(rng.integers(1, n + 3))
        A = rng.integers(-2, 3, (k, n)).astype(float)
        if trial % 3 == 0:
            A[:, 1] = A[:, 0]
        W = A.T @ A
        q = A.T @ rng.integers(-2, 3, k).astype(float) + rng.integers(0, 2, n) * rng.integers(0, 3, n)
        if trial % 4 == 0:
            q[: n // 2] = q[0]
        lp = linprog(q, A_eq=W, b_eq=np.zeros(n), bounds=[(0, 1)] * n)
        res = solve_contact(ContactProblem(W=sp.csr_matrix(W), q=q, mu=0.0, m=1), method="lemke", tol=1e-10)
        expected = "infeasible" if lp.fun < -1e-9 else "solved"
        assert res.status.value == expected, (trial, res.message)
        verdicts[expected] += 1
    assert min(verdicts.values()) >= 5, verdicts


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_random_frictionless_lcps_against_lemke(seed):
    rng = np.random.default_rng(seed)
    n = 40
    k = 25 if seed % 2 else 60  # k < n: W = A^T A singular (hyperstatic); k > n: regular
    A = rng.standard_normal((k, n))
    W = sp.csr_matrix(A.T @ A)
    # q = A^T b + c, c >= 0: q.d = c.d >= 0 on every d >= 0 with W d = 0, so a solution exists
    q = A.T @ rng.standard_normal(k) + np.abs(rng.standard_normal(n)) * (rng.random(n) < 0.5)
    p = ContactProblem(W=W, q=q, mu=0.0, m=1)
    ref = solve_contact(p, method="lemke", tol=1e-8)
    assert ref.status is Status.SOLVED and ref.error_siconos <= 1e-12
    for method in ("nsgs", "clarabel", "osqp"):
        res = solve_contact(p, method=method, tol=1e-8, max_iter=200_000 if method == "nsgs" else None)
        assert res.status is Status.SOLVED, (method, res.message)
        assert res.error_siconos <= 1e-8 and res.error_fclib <= 1e-8
        assert rel(res.u, ref.u) <= 1e-5, method
        assert np.allclose(res.u, p.W @ res.r + p.q)


@pytest.mark.parametrize("m", [2, 3])
def test_nsgs_and_the_clarabel_fixed_point_reach_the_same_coulomb_solution(m):
    p = random_problem(n_bodies=25, n_contacts=50, m=m, mu=0.3, seed=m)
    results = {meth: solve_contact(p, method=meth, tol=1e-8)
               for meth in (("nsgs", "clarabel", "osqp") if m == 2 else ("nsgs", "clarabel"))}
    for meth, res in results.items():
        assert res.status is Status.SOLVED, (meth, res.message)
        assert res.formulation_solved == "coulomb"
        assert res.error_siconos <= 1e-8 and res.error_fclib <= 1e-8
        assert res.error_siconos == pytest.approx(p.error(res.r))
        assert p.cone_violation(res.r) <= 1e-8
    U = results["nsgs"].u
    R = results["nsgs"].r.reshape(-1, m)
    # all three regimes occur, so the comparison exercises the whole law
    assert np.any(R[:, 0] == 0) and np.any(np.linalg.norm(U.reshape(-1, m)[:, 1:], axis=1) > 1e-3)
    for meth, res in results.items():
        assert rel(res.u, U) <= 1e-6, meth


@pytest.mark.parametrize("m", [2, 3])
def test_a_sliding_contact_separates_in_the_relaxation_and_not_under_coulomb(m):
    # W = I, q = (-1, 1[, 0]), mu = 1/2. Coulomb: sticking would need r = -q = (1, -1), outside the cone;
    # sliding along +t: r_t = -mu r_n, u_n = r_n - 1 = 0 -> r = (1, -1/2), u = (0, 1/2) with u_t > 0: consistent.
    # Relaxation min 1/2 |r|^2 + q.r over the cone: r = projection of -q = (1, -1) on the cone,
    # s = (1 + mu |1|) / (1 + mu^2) = 6/5 -> r = (6/5, -3/5), u = r + q = (1/5, 2/5): u_n = mu |u_t| > 0, it separates.
    q = [-1.0, 1.0] + [0.0] * (m - 2)
    p = ContactProblem(W=sp.identity(m, format="csr"), q=q, mu=0.5, m=m)
    coulomb = [1.0, -0.5] + [0.0] * (m - 2)
    relaxed = [1.2, -0.6] + [0.0] * (m - 2)
    methods = ("clarabel", "osqp") if m == 2 else ("clarabel",)
    for method in methods:
        rx = solve_contact(p, method=method, tol=1e-9, options={"fixed_point": False})
        assert rx.formulation_solved == "anitescu" and rx.status is Status.SOLVED, rx.message
        assert np.allclose(rx.r, relaxed, atol=1e-7) and rx.u[0] == pytest.approx(0.2, abs=1e-7)
        assert rx.error_relaxation <= 1e-9 and rx.error_siconos > 1e-2  # not Coulomb
        fp = solve_contact(p, method=method, tol=1e-9)
        assert fp.formulation_solved == "coulomb" and fp.status is Status.SOLVED, fp.message
        assert np.allclose(fp.r, coulomb, atol=1e-7) and abs(fp.u[0]) <= 1e-7
    ns = solve_contact(p, method="nsgs", tol=1e-12)
    assert np.allclose(ns.r, coulomb, atol=1e-14) and ns.error_siconos <= 1e-14


@pytest.mark.parametrize(("m", "backend"), [(3, "numba"), (3, "python"), (2, "numba")])
def test_local_solver_on_random_single_contacts(m, backend):
    # the 3D angle search (and the 2D closed form): exact Coulomb solutions of one contact
    rng = np.random.default_rng(7)
    regimes = {"separation": 0, "sticking": 0, "sliding": 0}
    worst = 0.0
    for _ in range(600 if backend == "numba" else 150):
        A = rng.standard_normal((m, m))
        W = A @ A.T + 0.05 * np.eye(m)
        q = rng.standard_normal(m) * rng.uniform(0.01, 10.0)
        mu = rng.uniform(0.0, 2.0)
        r = local_solve(W, q, mu, backend=backend)
        p = ContactProblem(W=sp.csr_matrix(W), q=q, mu=mu, m=m)
        worst = max(worst, p.error(r))
        u = W @ r + q
        if r[0] == 0.0:
            regimes["separation"] += 1
        elif np.linalg.norm(u) <= 1e-12 * np.linalg.norm(q):
            regimes["sticking"] += 1
        else:
            regimes["sliding"] += 1
            assert np.linalg.norm(r[1:]) == pytest.approx(mu * r[0], rel=1e-12)
    assert worst <= 1e-14
    assert min(regimes.values()) >= 10, regimes


@pytest.mark.parametrize("backend", ["numba", "python"])
def test_scalar_2d_sweep_gives_the_local_solvers_answers(backend):
    # one visit of each contact in turn is exactly local_solve's answer for that contact (same operations)
    rng = np.random.default_rng(3)
    for seed in range(40 if backend == "numba" else 10):
        p = random_problem(n_bodies=6, n_contacts=8, m=2, mu=rng.uniform(0.0, 1.5), seed=100 + seed)
        Wc = p.W.tocsc()
        Wd = diagonal_blocks(p)
        r = rng.standard_normal(p.n) * 0.1
        u = p.W @ r + p.q
        for a in range(p.n_contacts):
            ra = r[2 * a:2 * a + 2].copy()
            qa = u[2 * a:2 * a + 2] - Wd[a] @ ra
            expect = local_solve(Wd[a], qa, p.mu[a], ra, backend=backend)
            kernels(backend).sweep(Wc.indptr.astype(np.int64), Wc.indices.astype(np.int64), Wc.data, Wd, p.mu, r, u,
                                   np.array([a], dtype=np.int64), 1.0)
            np.testing.assert_allclose(r[2 * a:2 * a + 2], expect, rtol=1e-13, atol=1e-15)


@pytest.mark.parametrize("m", [1, 2, 3])
def test_numba_sweep_equals_the_python_sweep(m):
    p = random_problem(n_bodies=15, n_contacts=30, m=m, mu=0.4, seed=10 + m)
    Wc = p.W.tocsc()
    args = (Wc.indptr.astype(np.int64), Wc.indices.astype(np.int64), Wc.data, diagonal_blocks(p), p.mu)
    order = np.random.default_rng(0).permutation(p.n_contacts).astype(np.int64)
    out = []
    for backend in ("numba", "python"):
        r, u = np.zeros(p.n), p.q.copy()
        for _ in range(4):
            kernels(backend).sweep(*args, r, u, order, 1.3)
        out.append((r, u))
    assert np.any(out[0][0] != 0)
    assert np.allclose(out[0][0], out[1][0], rtol=1e-12, atol=1e-14)
    assert np.allclose(out[0][1], out[1][1], rtol=1e-12, atol=1e-14)



@pytest.mark.parametrize("m", [1, 2, 3])
def test_compiled_error_diagonal_blocks_and_multi_sweep_kernels(m):
    # the kernels' diagonal blocks and error (used by nsgs and newton to stop) is ContactProblem.error's formula, on points inside,
    # on and outside the cones; several sweeps in one call are the same sweeps one by one
    p = random_problem(n_bodies=15, n_contacts=30, m=m, mu=0.4, seed=20 + m)
    rng = np.random.default_rng(1)
    q_norm = float(np.linalg.norm(p.q))
    for backend in ("numba", "python"):
        for _ in range(5):
            r = rng.standard_normal(p.n) * (rng.random(p.n) < 0.7)
            u = p.W @ r + p.q
            assert kernels(backend).error(r, u, p.mu, m, q_norm) == pytest.approx(p.error(r, "siconos", u), rel=1e-13)
    Wc = p.W.tocsc()
    args = (Wc.indptr.astype(np.int64), Wc.indices.astype(np.int64), Wc.data, diagonal_blocks(p), p.mu)
    for backend in ("numba", "python"):
        assert np.array_equal(kernels(backend).diagonal_blocks(*args[:3], m), args[3])
    order = np.arange(p.n_contacts, dtype=np.int64)
    r1, u1, r2, u2 = np.zeros(p.n), p.q.copy(), np.zeros(p.n), p.q.copy()
    for _ in range(3):
        kernels("numba").sweep(*args, r1, u1, order, 1.0)
    kernels("numba").sweeps(*args, r2, u2, order, 1.0, 3)
    assert np.array_equal(r1, r2) and np.array_equal(u1, u2)


@pytest.mark.parametrize("m", [1, 2, 3])
def test_compiled_nsgs_loop_equals_the_python_loop(m):
    # the one-call loop (CSC from CSR, prepared 3D blocks, sweeps and checks) on both kernel paths: the same
    # sweeps and reactions; its CSC arrays are scipy's; every local answer of the 3D sweep is exact
    p = random_problem(n_bodies=15, n_contacts=30, m=m, mu=0.4, seed=30 + m)
    res = {b: solve_contact(p, tol=1e-10, options={"backend": b}) for b in ("numba", "python")}
    assert res["numba"].status is Status.SOLVED and res["numba"].iterations == res["python"].iterations
    # equal to round-off, relative to the largest reaction (3e-14 measured for m = 3, where the Anderson phase
    # mixes sweeps whose local Newton solves round differently when compiled)
    assert np.abs(res["numba"].r - res["python"].r).max() <= 1e-12 * np.abs(res["python"].r).max()
    W = p.W
    for b in ("numba", "python"):
        ip, ix, d = kernels(b).csr_to_csc(W.indptr.astype(np.int64), W.indices.astype(np.int64), W.data, p.n)
        ref = W.tocsc()
        ref.sort_indices()
        assert np.array_equal(ip, ref.indptr) and np.array_equal(ix, ref.indices) and np.array_equal(d, ref.data)
    if m == 3:
        Wc = W.tocsc()
        args = (Wc.indptr.astype(np.int64), Wc.indices.astype(np.int64), Wc.data, diagonal_blocks(p))
        P = kernels("numba").prepare3(args[3])
        rng = np.random.default_rng(2)
        r, u = np.zeros(p.n), p.q.copy()
        for _ in range(3):
            order = rng.permutation(p.n_contacts).astype(np.int64)
            before = r.copy()
            kernels("numba").sweep3(*args, P, p.mu, r, u, order, 1.0)
            assert np.any(r != before)
        for a in range(p.n_contacts):  # one visit at a time: each answer is the exact one-contact solution
            kernels("numba").sweep3(*args, P, p.mu, r, u, np.array([a], dtype=np.int64), 1.0)
            Wa, ra = args[3][a], r[3 * a:3 * a + 3]
            one = ContactProblem(W=sp.csr_matrix(Wa), q=u[3 * a:3 * a + 3] - Wa @ ra, mu=p.mu[a], m=3)
            assert one.error(ra) <= 1e-14
        x = local_solve(args[3][0], -np.array([1.0, 0.3, -0.2]), 0.4)
        one = ContactProblem(W=sp.csr_matrix(args[3][0]), q=-np.array([1.0, 0.3, -0.2]), mu=0.4, m=3)
        assert one.error(x) <= 1e-14


def test_nsgs_options_warm_start_and_status():
    p = random_problem(n_bodies=20, n_contacts=40, m=3, mu=0.5, seed=4)
    base = solve_contact(p, tol=1e-9)
    assert base.status is Status.SOLVED and base.method == "nsgs"
    for opts in ({"order": "reversed"}, {"order": "random", "seed": 3}, {"omega": 1.2, "check_every": 1}):
        res = solve_contact(p, tol=1e-9, options=opts)
        assert res.status is Status.SOLVED, opts
        assert rel(res.u, base.u) <= 1e-6
    warm = solve_contact(p, tol=1e-9, warm_start=base.r)
    assert warm.status is Status.SOLVED and warm.iterations == 0
    capped = solve_contact(p, tol=1e-9, max_iter=2)
    assert capped.status is Status.MAX_ITER and capped.error_siconos > 1e-9 and capped.iterations == 2
    s = capped.summary()
    assert s["status"] == "max_iter" and s["error_siconos"] == capped.error_siconos
    assert co.solve_contact is solve_contact and isinstance(base, co.ContactResult)


@pytest.mark.parametrize("case", ["fig8", "random2d"])
def test_anderson_cuts_the_sweeps_of_a_dense_packing_and_answers_with_a_sweep(case):
    # a dense step problem from rest: plain NSGS needs thousands of sweeps (the slow modes of the force
    # chains), the Anderson-mixed sweeps a tenth or less (measured: 2205 vs 190 and 14 880 vs 330); the
    # answer is a sweep's output, so it lies in the cones exactly, and the u agree to the tolerance
    from contactopt.library import fig8_network, random_network

    if case == "fig8":
        p = ContactProblem.from_network(fig8_network(nx=30, ny=20), 1e-4, False)
    else:
        net = random_network(n=300, dim=2, seed=0, mu=0.5, load="consistent", friction_load=True)
        p = ContactProblem.from_network(net, 1e-4, True)
    plain = solve_contact(p, tol=1e-6, max_iter=50_000, options={"acceleration": "none"})
    fast = solve_contact(p, tol=1e-6, max_iter=50_000)
    assert plain.status is Status.SOLVED and fast.status is Status.SOLVED
    assert fast.info["acceleration"] == "anderson" and plain.info["acceleration"] == "none"
    assert 5 * fast.iterations <= plain.iterations
    assert p.cone_violation(fast.r) <= 1e-15 * np.abs(fast.r).max()
    assert np.linalg.norm(fast.u - plain.u) <= 1e-5 * np.linalg.norm(p.q)  # u ~ 0 at rest: scaled by q
    hist = fast.info["history"]
    assert hist["iteration"][0] == 0 and hist["iteration"][-1] == fast.iterations
    assert hist["residual"][-1] == pytest.approx(fast.error_siconos, rel=1e-9) and hist["residual"][0] > 1e3 * 1e-6
    again = solve_contact(p, tol=1e-6, max_iter=50_000)  # no hidden state: the same sweeps, the same r
    assert again.iterations == fast.iterations and np.array_equal(again.r, fast.r)
    capped = solve_contact(p, tol=1e-6, max_iter=40)  # the cap falls inside the accelerated phase
    assert capped.status is Status.MAX_ITER and capped.iterations == 40
    assert p.cone_violation(capped.r) <= 1e-15 * np.abs(capped.r).max()


def test_bad_input():
    p3 = random_problem(n_bodies=4, n_contacts=4, m=3, mu=0.3, seed=0)
    p1 = random_problem(n_bodies=4, n_contacts=4, m=1, mu=0.0, seed=0)
    with pytest.raises(OptionError, match="unknown method 'pgs'; available: nsgs, clarabel, osqp, lemke, newton"):
        solve_contact(p1, method="pgs")
    with pytest.raises(OptionError, match=r"unknown option\(s\) \['sweeps'\].*valid: acceleration, backend, check_every"):
        solve_contact(p1, options={"sweeps": 3})
    with pytest.raises(OptionError, match="valid: none"):
        solve_contact(p1, method="lemke", options={"eps": 1e-9})
    with pytest.raises(OptionError, match="osqp' cannot solve.*3D Coulomb.*methods that can: nsgs, clarabel, newton$"):
        solve_contact(p3, method="osqp")
    with pytest.raises(OptionError, match="lemke' cannot solve.*frictionless.*methods that can: nsgs, clarabel, newton$"):
        solve_contact(p3, method="lemke")
    with pytest.raises(OptionError, match="order 'zigzag' unknown; valid: natural, reversed, random"):
        solve_contact(p1, options={"order": "zigzag"})
    with pytest.raises(OptionError, match="omega must be in"):
        solve_contact(p1, options={"omega": 2.5})
    with pytest.raises(OptionError, match="acceleration 'aitken' unknown; valid: anderson, none"):
        solve_contact(p1, options={"acceleration": "aitken"})
    with pytest.raises(OptionError, match="memory must be >= 1, got 0"):
        solve_contact(p1, options={"memory": 0})
    with pytest.raises(OptionError, match="warm_start must be 4 finite numbers"):
        solve_contact(p1, warm_start=[0.0, 1.0])
    with pytest.raises(OptionError, match="tol must be a positive number"):
        solve_contact(p1, tol=0.0)


def test_statuses_follow_contactopts_error_not_the_backend():
    p1 = random_problem(n_bodies=20, n_contacts=40, m=1, mu=0.0, seed=5)
    loose = solve_contact(p1, method="clarabel", tol=1e-10, options={"eps": 1e-4})
    assert loose.info["backend_message"] == "Clarabel Solved"  # Clarabel says solved ...
    assert loose.status is Status.INACCURATE and loose.error_siconos > 1e-10  # ... to its own loose tolerance
    p3 = random_problem(n_bodies=20, n_contacts=40, m=3, mu=0.3, seed=5)
    capped = solve_contact(p3, method="clarabel", tol=1e-8, max_iter=2)
    assert capped.status is Status.MAX_ITER and capped.iterations == 2 and capped.error_siconos > 1e-8
    errs = capped.info["fixed_point_errors"]
    assert capped.error_siconos == pytest.approx(min(errs))  # the best iterate is returned


# ---------------------------------------------------------------- real FCLIB problems
FCLIB_DATA = __import__("pathlib").Path(__file__).parent / "data" / "fclib"
SOLVABLE = {"LMGC_100_PR_PerioBox-i00361-60-03000.hdf5", "LMGC_GlobalFrictionContactProblem00046.hdf5"}


@pytest.mark.parametrize("path", sorted(p for p in FCLIB_DATA.glob("*.hdf5") if "Chute" not in p.name),
                         ids=lambda p: p.name)
@pytest.mark.parametrize("method", ["nsgs", "clarabel"])
def test_fclib_files_are_solved_or_say_why_not(path, method):
    from contactopt.io.fclib import read_fclib

    problem = read_fclib(path)
    res = solve_contact(problem, method=method, tol=1e-8)
    err = problem.error(res.r)
    assert res.error_siconos == pytest.approx(err, rel=1e-12, abs=1e-300)  # contactopt's own error, recomputed
    assert (res.status.value == "solved") == (err <= 1e-8), (res.status, err, res.message)
    if res.status.value != "solved":
        assert res.message
    if path.name in SOLVABLE:
        assert res.status.value == "solved"


def test_clarabel_retries_a_solve_that_makes_no_progress():
    # Box_Stacks: Clarabel's first convex solve at eps 1e-12 ends InsufficientProgress; the retry without
    # equilibration is solved, and the fixed point stalls near 1e-6 (Clarabel's floor): inaccurate, not a
    # numerical error with the unsolved iterate (error 0.41 before the retry)
    from contactopt.io.fclib import read_fclib

    problem = read_fclib(FCLIB_DATA / "Box_Stacks-i0122-82-5.hdf5")
    res = solve_contact(problem, method="clarabel", tol=1e-8)
    assert res.status.value in ("inaccurate", "solved"), res.message
    assert problem.error(res.r) < 1e-5
    assert "InsufficientProgress" in res.message
