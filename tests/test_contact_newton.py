"""solve_contact(method="newton"): proximal semismooth Newton on the Alart--Curnier function."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp
from test_contact_solve import random_problem, rel

from contactopt import OptionError, Status
from contactopt.contact import ContactProblem, solve_contact
from contactopt.contact._kernels import kernels
from contactopt.contact.newton import alart_curnier

FCLIB_DATA = Path(__file__).parent / "data" / "fclib"


def test_two_contact_lcps_with_known_answers():
    # W = [[2, 1], [1, 2]], q = (-1, 2): r = (1/2, 0), u = (0, 5/2) (worked out in test_contact_solve)
    p = ContactProblem(W=sp.csr_matrix([[2.0, 1.0], [1.0, 2.0]]), q=[-1.0, 2.0], mu=0.0, m=1)
    res = solve_contact(p, method="newton", tol=1e-12)
    assert res.status is Status.SOLVED, res.message
    assert res.formulation_solved == "lcp" and res.error_siconos <= 1e-12
    assert np.allclose(res.r, [0.5, 0.0], atol=1e-12) and np.allclose(res.u, [0.0, 2.5], atol=1e-12)
    # singular W = [[1, 1], [1, 1]], q = (-1, -1): every solution has u = 0 and r_1 + r_2 = 1
    p = ContactProblem(W=sp.csr_matrix(np.ones((2, 2))), q=[-1.0, -1.0], mu=0.0, m=1)
    res = solve_contact(p, method="newton", tol=1e-12)
    assert res.status is Status.SOLVED, res.message
    assert np.allclose(res.u, 0.0, atol=1e-12) and res.r.sum() == pytest.approx(1.0, abs=1e-12)
    assert np.all(res.r >= 0.0)


@pytest.mark.parametrize("m", [2, 3])
def test_one_sliding_contact(m):
    # W = I, q = (-1, 1[, 0]), mu = 1/2: sticking would need r = (1, -1), outside the cone; sliding along +t
    # gives r = (1, -1/2), u = (0, 1/2) (test_contact_solve works it out)
    q = [-1.0, 1.0] + [0.0] * (m - 2)
    p = ContactProblem(W=sp.identity(m, format="csr"), q=q, mu=0.5, m=m)
    res = solve_contact(p, method="newton", tol=1e-14)
    assert res.status is Status.SOLVED and res.formulation_solved == "coulomb"
    assert np.allclose(res.r, [1.0, -0.5] + [0.0] * (m - 2), atol=1e-14)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_random_frictionless_lcps_against_lemke(seed):
    rng = np.random.default_rng(seed)
    n = 40
    k = 25 if seed % 2 else 60  # k < n: W = A^T A singular (hyperstatic); k > n: regular
    A = rng.standard_normal((k, n))
    q = A.T @ rng.standard_normal(k) + np.abs(rng.standard_normal(n)) * (rng.random(n) < 0.5)  # solvable
    p = ContactProblem(W=sp.csr_matrix(A.T @ A), q=q, mu=0.0, m=1)
    ref = solve_contact(p, method="lemke", tol=1e-8)
    res = solve_contact(p, method="newton", tol=1e-10)
    assert ref.status is Status.SOLVED and res.status is Status.SOLVED, res.message
    assert res.error_siconos <= 1e-10 and res.error_siconos == pytest.approx(p.error(res.r))
    assert rel(res.u, ref.u) <= 1e-8
    assert np.all(res.r >= 0.0)


@pytest.mark.parametrize("m", [2, 3])
def test_newton_nsgs_and_the_clarabel_fixed_point_agree(m):
    p = random_problem(n_bodies=25, n_contacts=50, m=m, mu=0.3, seed=m)  # hyperstatic: W singular
    results = {meth: solve_contact(p, method=meth, tol=1e-8) for meth in ("newton", "nsgs", "clarabel")}
    for meth, res in results.items():
        assert res.status is Status.SOLVED, (meth, res.message)
        assert res.formulation_solved == "coulomb" and p.cone_violation(res.r) <= 1e-8
    U = results["newton"].u.reshape(-1, m)
    R = results["newton"].r.reshape(-1, m)
    # separation, sticking and sliding all occur
    assert np.any(R[:, 0] == 0) and np.any(np.linalg.norm(U[:, 1:], axis=1) > 1e-3)
    assert np.any((R[:, 0] > 0) & (np.linalg.norm(U, axis=1) < 1e-9))
    for meth in ("nsgs", "clarabel"):
        assert rel(results[meth].u, results["newton"].u) <= 1e-6, meth


def test_warm_start_from_the_solution_and_caps():
    p = random_problem(n_bodies=20, n_contacts=40, m=3, mu=0.5, seed=4)
    base = solve_contact(p, method="newton", tol=1e-10)
    assert base.status is Status.SOLVED and base.method == "newton"
    assert base.info["proximal_iterations"] >= 1 and base.iterations >= 1
    warm = solve_contact(p, method="newton", tol=1e-10, warm_start=base.r)
    assert warm.status is Status.SOLVED and warm.iterations <= 1
    assert rel(warm.u, base.u) <= 1e-9
    capped = solve_contact(p, method="newton", tol=1e-10, max_iter=1)
    assert capped.status is Status.MAX_ITER and capped.iterations == 1 and "max_iter" in capped.message
    assert capped.error_siconos > 1e-10 and capped.error_siconos == pytest.approx(min(capped.info["errors"]))
    for opts in ({"sigma": 0.0}, {"rho": 1.0}, {"inner_steps": 5}, {"backend": "python"}):
        res = solve_contact(p, method="newton", tol=1e-10, options=opts)
        assert res.status is Status.SOLVED, (opts, res.message)
        assert rel(res.u, base.u) <= 1e-7
    with pytest.raises(OptionError, match="newton rho must be a positive number"):
        solve_contact(p, method="newton", options={"rho": -1.0})
    with pytest.raises(OptionError, match="newton inner_steps must be >= 1"):
        solve_contact(p, method="newton", options={"inner_steps": 0})
    with pytest.raises(OptionError, match=r"unknown option\(s\) \['omega'\].*valid: backend, inner_steps, rho, sigma"):
        solve_contact(p, method="newton", options={"omega": 1.2})


@pytest.mark.parametrize("m", [1, 2, 3])
def test_alart_curnier_jacobian_matches_finite_differences(m):
    # dF = A dr + B du on the active piece: away from the piece boundaries, central differences agree;
    # the compiled kernel the solver uses equals the numpy reference
    rng = np.random.default_rng(m)
    nc = 200
    R = rng.standard_normal((nc, m)) * rng.uniform(0.1, 2.0, (nc, 1))
    R[:, 0] = np.abs(R[:, 0]) * (rng.random(nc) < 0.8)
    U = rng.standard_normal((nc, m))
    mu = rng.uniform(0.1, 1.0, nc)
    rho_n, rho_t = rng.uniform(0.5, 2.0, nc), rng.uniform(0.5, 2.0, nc)
    F, A, B = alart_curnier(R, U, mu, rho_n, rho_t)
    assert A is not None and B is not None
    for backend in ("numba", "python"):  # the kernel twin used by the solver computes the same
        Fk, Ak, Bk = np.empty_like(F), np.empty_like(A), np.empty_like(B)
        th = kernels(backend).alart_curnier(R, U, mu, rho_n, rho_t, Fk, Ak, Bk, True)
        assert np.allclose(Fk, F, rtol=1e-14, atol=1e-15) and th == pytest.approx(float(np.sum(F * F)), rel=1e-13)
        assert np.allclose(Ak, A, rtol=1e-14, atol=1e-15) and np.allclose(Bk, B, rtol=1e-14, atol=1e-15)
    h = 1e-7
    checked = 0
    for k in range(m):
        for which, X in (("r", R), ("u", U)):
            E = np.zeros_like(X)
            E[:, k] = h
            Fp = alart_curnier(R + E if which == "r" else R, U + E if which == "u" else U, mu, rho_n, rho_t, False)[0]
            Fm = alart_curnier(R - E if which == "r" else R, U - E if which == "u" else U, mu, rho_n, rho_t, False)[0]
            fd = (Fp - Fm) / (2 * h)
            jac = (A if which == "r" else B)[:, :, k]
            one_sided = (Fp - F) / h
            smooth = np.all(np.abs(one_sided - fd) <= 1e-5 * (1 + np.abs(fd)), axis=1)  # no kink within h
            assert np.allclose(jac[smooth], fd[smooth], rtol=1e-5, atol=1e-6), (which, k)
            checked += int(smooth.sum())
    assert checked >= 0.9 * nc * 2 * m


@pytest.mark.parametrize("path", sorted(p for p in FCLIB_DATA.glob("*.hdf5") if "Chute" not in p.name),
                         ids=lambda p: p.name)
def test_fclib_files_are_solved(path):
    # every 3D FCLIB file of tests/data (the rolling-friction Chute file is refused by read_fclib) reaches 1e-8,
    # fclib_local_problem_test included, where NSGS stalls at 1.8e-4
    from contactopt.io.fclib import read_fclib

    problem = read_fclib(path)
    res = solve_contact(problem, method="newton", tol=1e-8)
    err = problem.error(res.r)
    assert res.error_siconos == pytest.approx(err, rel=1e-12, abs=1e-300)
    assert res.status is Status.SOLVED and err <= 1e-8, res.message
