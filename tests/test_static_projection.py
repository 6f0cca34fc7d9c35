"""One cone projection: StaticProblem.project_cone is the transfer kernels' _project.

Checked on random inputs (mu from 0 to 3, 2D and 3D; interior, polar/apex,
surface and exactly-on-boundary points) against the conditions that define the
Euclidean projection on a closed convex cone (Moreau): p in K, x - p in the
polar cone -K*, and p . (x - p) = 0; and the numba and plain kernels against
each other.
"""

from __future__ import annotations

import numpy as np
import pytest

from contactopt import library
from contactopt.static import StaticProblem
from contactopt.static import _kernels as K


def _points(rng: np.random.Generator, m: int, mu: np.ndarray) -> np.ndarray:
    n = mu.size
    x = rng.normal(size=(n, m)) * rng.choice([1e-3, 1.0, 1e3], size=(n, 1))
    kind = np.arange(n) % 5
    t = x[:, 1:]
    nt = np.linalg.norm(t, axis=1)
    x[kind == 1, 0] = -np.abs(x[kind == 1, 0]) - mu[kind == 1] * nt[kind == 1]  # polar cone: apex
    x[kind == 2, 0] = nt[kind == 2] / mu[kind == 2]  # on the surface ||x_t|| = mu x_n (mu > 0 on these rows)
    x[kind == 3, 0] = np.abs(x[kind == 3, 0]) + nt[kind == 3] / mu[kind == 3]  # interior
    x[kind == 4, 1:] = 0.0  # on the axis (||x_t|| = 0)
    return x


@pytest.mark.parametrize("m", [2, 3])
@pytest.mark.parametrize("backend", ["python", pytest.param("numba", marks=pytest.mark.skipif(
    not K.HAVE_NUMBA, reason="numba not installed"))])
def test_projection_satisfies_moreau_conditions(m, backend):
    rng = np.random.default_rng(10 + m)
    mu = np.concatenate([[0.0, 1.0, 3.0], rng.uniform(1e-3, 3.0, 397)])
    x = _points(rng, m, mu)
    p = K.project_cones(x, mu, backend=backend)
    d = x - p
    scale = 1e-12 * (1.0 + np.linalg.norm(x, axis=1))
    # p in K
    assert np.all(p[:, 0] >= -scale)
    assert np.all(np.linalg.norm(p[:, 1:], axis=1) <= mu * p[:, 0] + scale)
    # x - p in the polar cone -K* = {y : mu ||y_t|| <= -y_n}
    assert np.all(mu * np.linalg.norm(d[:, 1:], axis=1) <= -d[:, 0] + scale)
    # orthogonality
    assert np.all(np.abs(np.einsum("ij,ij->i", p, d)) <= scale * (1.0 + np.linalg.norm(x, axis=1)))
    # fixed points: interior and surface points are their own projection; polar points go to the apex
    kind = np.arange(mu.size) % 5
    np.testing.assert_allclose(p[kind == 3], x[kind == 3], rtol=1e-12, atol=0)
    np.testing.assert_allclose(p[kind == 2], x[kind == 2], rtol=1e-12, atol=1e-12 * np.abs(x).max())
    assert np.all(p[kind == 1] == 0.0)


@pytest.mark.skipif(not K.HAVE_NUMBA, reason="numba not installed")
@pytest.mark.parametrize("m", [1, 2, 3])
def test_numba_and_plain_projection_agree(m):
    rng = np.random.default_rng(m)
    mu = rng.uniform(0.0, 3.0, 500)
    x = _points(rng, m, mu) if m > 1 else rng.normal(size=(500, 1))
    np.testing.assert_array_equal(K.project_cones(x, mu, backend="numba"), K.project_cones(x, mu, backend="python"))


@pytest.mark.parametrize("dim", [2, 3])
def test_problem_projection_is_the_kernel_projection(dim):
    net = library.random_network(n=12, dim=dim, seed=2, mu=0.7, load="consistent", friction_load=True)
    p = StaticProblem.from_network(net, True)
    rng = np.random.default_rng(dim)
    r = rng.normal(size=p.n_contacts * p.m)
    np.testing.assert_array_equal(p.project_cone(r), K.project_cones(r.reshape(-1, p.m), p.mu).ravel())
    frictionless = StaticProblem.from_network(net, False)
    q = rng.normal(size=frictionless.n_contacts)
    np.testing.assert_array_equal(frictionless.project_cone(q), np.maximum(q, 0.0))


@pytest.mark.parametrize("backend", ["python", "numba"] if K.HAVE_NUMBA else ["python"])
@pytest.mark.parametrize("m", [2, 3])
def test_frictionless_cone_is_the_normal_ray(m, backend):
    # mu = 0: the cone is {r_t = 0, r_n >= 0}; (r_n < 0, 0) goes to the apex (0 <= mu r_n = -0.0 must not count
    # as inside), (r_n, r_t) to (max(r_n, 0), 0)
    rng = np.random.default_rng(7)
    x = rng.normal(size=(400, m))
    x[:100, 1:] = 0.0
    got = K.project_cones(x, np.zeros(400), backend=backend)
    want = np.zeros_like(x)
    want[:, 0] = np.maximum(x[:, 0], 0.0)
    np.testing.assert_array_equal(got, want)
