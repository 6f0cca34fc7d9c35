"""The per-step contact problem: its construction, its checks and its error measures."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from contactopt import NetworkError, OptionError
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


# ------------------------------------------------------------------ the step problem of a network
def _ball_on_floor(v0: float, driven: float = 0.0, mu: float = 0.0):
    from contactopt import ContactNetwork, Wall

    floor = Wall([0.0, 0.0], [0.0, 1.0], dofs="driven" if driven else "fixed", velocity=[0.0, driven], name="floor")
    return ContactNetwork([[0.0, 0.5]], [0.5], [[1, 0]], masses=[2.0], boundaries=[floor], mu=mu,
                          velocities=[[0.3, -v0]], loads=[[0.0, -2.0 * 9.81]])


def _impulse(p: ContactProblem) -> float:
    """The 1-contact frictionless LCP by hand: r = max(0, -q / W)."""
    return max(0.0, -float(p.q[0]) / float(p.W[0, 0]))


@pytest.mark.parametrize("e_n", [0.0, 0.5, 1.0])
def test_ball_dropped_on_a_floor_rebounds_with_e_n_times_the_impact_speed(e_n):
    dt, v0, mass = 1e-3, 3.0, 2.0
    net = _ball_on_floor(v0)
    p = ContactProblem.from_network(net, dt, e_n=e_n)
    assert p.m == 1 and p.info["n_closing"] == 1
    r = _impulse(p)
    assert p.error([r]) == pytest.approx(0.0, abs=1e-15)
    v_after = -v0 - 9.81 * dt + r / mass  # M (v+ - v-) = dt F + H r
    assert v_after == pytest.approx(e_n * v0, rel=1e-12)
    # the modified velocity u~ = u+ + e_n u- is what the law holds on: zero on a persisting contact
    assert p.velocity([r])[0] == pytest.approx(0.0, abs=1e-12)


def test_resting_ball_carries_its_weight_and_a_driven_floor_pushes():
    dt = 1e-3
    rest = ContactProblem.from_network(_ball_on_floor(0.0), dt)
    assert _impulse(rest) == pytest.approx(2.0 * 9.81 * dt, rel=1e-12)  # the weight's impulse over the step
    lift = ContactProblem.from_network(_ball_on_floor(0.0, driven=1.5), dt)
    # u = v_ball - v_floor: the floor rising at 1.5 m/s closes the contact by 1.5 m/s plus gravity's g dt
    assert lift.q[0] == pytest.approx(-1.5 - 9.81 * dt, rel=1e-12)
    assert _impulse(lift) / 2.0 - 9.81 * dt == pytest.approx(1.5, rel=1e-12)


def test_step_problem_uses_the_static_operators():
    from contactopt import delassus
    from contactopt.library import disk_in_corner

    net = disk_in_corner(mu=0.4)
    p = ContactProblem.from_network(net, 1e-2)
    assert p.m == 2 and p.info["friction"] is True  # mu came from an argument
    assert np.allclose(p.W.toarray(), delassus(net, friction=True).toarray())
    assert ContactProblem.from_network(net, 1e-2, friction=False).m == 1
    with pytest.raises(OptionError, match="dt must be a positive number"):
        ContactProblem.from_network(net, 0.0)
    with pytest.raises(OptionError, match=r"e_n must be in \[0, 1\]"):
        ContactProblem.from_network(net, 1e-2, e_n=1.5)
