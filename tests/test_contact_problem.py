"""The per-step contact problem: its construction, its checks and its error measures."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from contactopt import NetworkError
from contactopt.contact import ContactProblem


def test_errors_vanish_exactly_at_solutions():
    # frictionless: u = 2 r - 1, solution r = 1/2 (u = 0)
    p = ContactProblem(W=sp.csr_matrix([[2.0]]), q=[-1.0], mu=0.0, m=1)
    assert p.error([0.5]) == 0.0 and p.error([0.5], "fclib") == 0.0
    assert p.error([0.0]) == pytest.approx(1.0)  # F = r - max(0, r - u) = 0 - max(0, 1) = -1; max(|q|, |r|, |u|) = 1
    # 2D sticking (r inside the cone, u = 0) and sliding (r on the cone, u~ in the dual cone, orthogonal)
    I2 = sp.identity(2, format="csr")
    assert ContactProblem(W=I2, q=[-1.0, 0.1], mu=0.5, m=2).error([1.0, -0.1]) == 0.0
    slide = ContactProblem(W=I2, q=[-1.0, 1.0], mu=0.5, m=2)
    assert slide.error([1.0, -0.5]) == pytest.approx(0.0, abs=1e-16)
    assert slide.error([1.0, -0.4]) > 1e-2  # inside the cone while u_t != 0: not Coulomb


def test_modified_velocity_and_cone_violation():
    p = ContactProblem(W=sp.identity(6, format="csr"), q=np.zeros(6), mu=[0.5, 1.0], m=3)
    u = np.array([0.0, 3.0, 4.0, 1.0, 0.0, 0.0])
    assert np.allclose(p.modified_velocity(u), [2.5, 3.0, 4.0, 1.0, 0.0, 0.0])
    assert p.cone_violation([1.0, 0.3, 0.4, -2.0, 0.0, 0.0]) == pytest.approx(2.0)
    assert p.cone_violation([1.0, 0.3, 0.4, 1.0, 1.0, 0.0]) == pytest.approx(0.0)


def test_local_form_of_a_global_problem():
    rng = np.random.default_rng(0)
    H = sp.random(12, 9, density=0.4, random_state=1, format="csr")
    d = rng.uniform(1.0, 3.0, 12)
    f, w = rng.standard_normal(12), rng.standard_normal(9)
    for M in (sp.diags(d), sp.diags(d) + sp.diags(0.1 * np.ones(11), 1) + sp.diags(0.1 * np.ones(11), -1)):
        p = ContactProblem.from_global(M, H, f, w, mu=0.3, m=3)
        Minv = np.linalg.inv(M.toarray())
        assert np.allclose(p.W.toarray(), H.T @ Minv @ H.toarray())
        assert np.allclose(p.q, H.T @ Minv @ f + w)
        # u = W r + q equals H^T v + w with M v = H r + f
        r = rng.standard_normal(9)
        v = np.linalg.solve(M.toarray(), H @ r + f)
        assert np.allclose(p.velocity(r), H.T @ v + w)


@pytest.mark.parametrize("kw, msg", [
    ({"W": sp.identity(3, format="csr"), "q": np.zeros(3), "mu": 0.1, "m": 2}, "multiple of m = 2"),
    ({"W": sp.identity(2, format="csr"), "q": np.zeros(3), "mu": 0.1, "m": 2}, "q has 3 entries, expected 2"),
    ({"W": sp.identity(2, format="csr"), "q": [0.0, np.nan], "mu": 0.1, "m": 2}, r"q\[1\] is nan"),
    ({"W": sp.identity(2, format="csr"), "q": np.zeros(2), "mu": -0.1, "m": 2}, r"mu\[0\] is -0.1"),
    ({"W": sp.identity(2, format="csr"), "q": np.zeros(2), "mu": 0.1, "m": 4}, "must be 1, 2 or 3"),
])
def test_bad_problems_are_rejected(kw, msg):
    with pytest.raises(NetworkError, match=msg):
        ContactProblem(**kw)


def test_global_form_needs_a_symmetric_mass_matrix():
    M = sp.csr_matrix([[2.0, 0.5], [0.0, 2.0]])
    with pytest.raises(NetworkError, match="M is not symmetric"):
        ContactProblem.from_global(M, sp.csr_matrix([[1.0], [0.0]]), f=[0.0, 0.0], w=[0.0], mu=0.0, m=1)
