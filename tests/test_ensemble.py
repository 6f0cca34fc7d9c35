"""Force-network ensemble: uniformity on a set known by hand, admissibility of every
sample, seeding, refusals, and the autocorrelation diagnostic."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from contactopt import ContactNetwork, Wall, library
from contactopt.detect import detect_pairs
from contactopt.errors import NetworkError, OptionError
from contactopt.static import StaticProblem
from contactopt.static.ensemble import autocorrelation_time, sample_forces
from contactopt.static.nullspace import self_stress


def rectangle_network(P: float = 2.0, Q: float = 1.0, n: int = 2) -> ContactNetwork:
    """n x n unit disks (weight 1) in a box of side 2n, top wall loaded down by P,
    left wall loaded right by Q, bottom and right walls fixed (tests/test_bounds.py
    derives n = 2). Frictionless, vertical line i carries a_i from the top wall
    (a_i + k further down) with sum_i a_i = P, horizontal line j carries b_j
    throughout with sum_j b_j = Q: the admissible set is the product of two
    simplices, of dimension 2 (n - 1), bounded."""
    c = 1.0 + 2.0 * np.arange(n)
    pos = np.stack(np.meshgrid(c, c, indexing="ij"), axis=-1).reshape(-1, 2)
    L = 2.0 * n
    walls = [Wall([0, 0], [0, 1], name="bottom"),
             Wall([0, L], [0, -1], dofs=("fixed", "loaded"), load=[0, -P], mass=1.0, name="top"),
             Wall([0, 0], [1, 0], dofs=("loaded", "fixed"), load=[Q, 0], mass=1.0, name="left"),
             Wall([L, 0], [-1, 0], name="right")]
    pairs, _ = detect_pairs(pos, np.ones(n * n), walls, tol=1e-9)
    return ContactNetwork(pos, np.ones(n * n), pairs, masses=np.ones(n * n), boundaries=walls, mu=0.5,
                          loads=np.tile([0.0, -1.0], (n * n, 1)))


def _contact(net: ContactNetwork, wall: str) -> int:
    k = [b.name for b in net.boundaries].index(wall) + net.n_particles
    return int(np.flatnonzero(net.pairs[:, 0] == k)[0])


def test_rectangle_marginals_are_uniform():
    P, Q = 2.0, 1.0
    net = rectangle_network(P, Q)
    ens = sample_forces(net, n_samples=3000, seed=7, friction=False)
    assert ens.dimension == 2 and not ens.fixed.any()
    assert ens.acceptance == 1.0
    a = ens.normal[:, _contact(net, "top")]
    b = ens.normal[:, _contact(net, "left")]
    step = int(np.ceil(max(ens.tau[_contact(net, "top")], ens.tau[_contact(net, "left")])))
    for x, L in ((a[::step], P), (b[::step], Q)):
        assert x.min() >= -1e-9 and x.max() <= L + 1e-9
        assert stats.kstest(x / L, "uniform").pvalue > 1e-3
        assert abs(x.mean() - L / 2) < 4 * L / np.sqrt(12 * x.size)
    # uniform on a rectangle: the two coordinates are uncorrelated
    assert abs(np.corrcoef(a[::step], b[::step])[0, 1]) < 4 / np.sqrt(a[::step].size)


def test_simplex_marginal_and_admissibility():
    """n = 3: (a_1, a_2, a_3) is uniform on the simplex sum = P, so a_1 / P ~ Beta(1, 2)."""
    P, Q = 3.0, 2.0
    net = rectangle_network(P, Q, n=3)
    ens = sample_forces(net, n_samples=2000, seed=4, friction=False)
    assert ens.dimension == 4 == self_stress(net, friction=False).h
    p = StaticProblem.from_network(net)
    for r in ens.samples[::50]:
        rs = r.ravel() / p.f_ref
        assert p.equilibrium_residual(rs) < 1e-8 and p.cone_violation(rs) < 1e-9
    assert np.all(ens.normal >= ens.lo - 1e-9) and np.all(ens.normal <= ens.hi + 1e-9)
    top = np.flatnonzero(net.pairs[:, 0] == net.n_particles + 1)
    a = ens.normal[:, top]
    np.testing.assert_allclose(a.sum(axis=1), P, atol=1e-9)
    step = int(np.ceil(np.nanmax(ens.tau[top])))
    assert stats.kstest(a[::step, 0] / P, stats.beta(1, 2).cdf).pvalue > 1e-3
    assert np.all(np.isfinite(ens.ess[top])) and np.all(ens.ess[top] > 0)


def test_friction_2d_samples_are_admissible():
    net = rectangle_network()
    ens = sample_forces(net, n_samples=200, friction=True, seed=3)
    p = StaticProblem.from_network(net, friction=True)
    assert ens.samples.shape == (200, net.n_contacts, 2)
    assert ens.dimension > 2  # friction adds tangential freedom
    for r in ens.samples[::5]:
        rs = r.ravel() / p.f_ref
        assert p.equilibrium_residual(rs) < 1e-8 and p.cone_violation(rs) < 1e-9


def test_seeded():
    net = rectangle_network()
    a = sample_forces(net, n_samples=50, seed=11, friction=False)
    b = sample_forces(net, n_samples=50, seed=11, friction=False)
    c = sample_forces(net, n_samples=50, seed=12, friction=False)
    np.testing.assert_array_equal(a.samples, b.samples)
    assert not np.allclose(a.samples, c.samples)


def test_contacts_forced_to_zero_are_fixed():
    """A disk on a floor touching one side wall: the side contact carries nothing."""
    walls = [Wall([0, 0], [0, 1], name="floor"), Wall([0, 0], [1, 0], name="left")]
    net = ContactNetwork([[1.0, 1.0]], [1.0], [[1, 0], [2, 0]], masses=[1.0], boundaries=walls,
                         loads=[[0.0, -1.0]])
    ens = sample_forces(net, n_samples=5, seed=0)
    assert ens.dimension == 0
    np.testing.assert_array_equal(ens.fixed, [False, True])
    np.testing.assert_allclose(ens.normal, [[1.0, 0.0]] * 5, atol=1e-9)


def test_unbounded_set_is_refused_with_advice():
    with pytest.raises(NetworkError, match="unbounded.*load.*wall instead of fixing it"):
        sample_forces(library.disk_four_walls(), friction=False)


def test_refusals():
    with pytest.raises(NetworkError, match="no static solution"):
        sample_forces(library.one_sided_support())
    with pytest.raises(OptionError, match="3D Coulomb cones are not polyhedral"):
        sample_forces(library.sphere_in_corner(), friction=True)
    with pytest.raises(OptionError, match="n_samples must be >= 1, got 0"):
        sample_forces(rectangle_network(), n_samples=0)
    with pytest.raises(OptionError, match="thin must be >= 1, got 0"):
        sample_forces(rectangle_network(), thin=0)


def test_autocorrelation_time_of_ar1():
    """AR(1) with coefficient phi has tau = (1 + phi) / (1 - phi)."""
    rng = np.random.default_rng(5)
    phi, n = 0.8, 100_000
    e = rng.normal(size=n)
    x = np.empty(n)
    x[0] = e[0]
    for t in range(1, n):
        x[t] = phi * x[t - 1] + e[t]
    assert autocorrelation_time(x) == pytest.approx((1 + phi) / (1 - phi), rel=0.15)
    assert np.isnan(autocorrelation_time(np.ones(10)))
