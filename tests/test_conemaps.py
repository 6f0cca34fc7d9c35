"""The cone maps of the dual Newton methods: the projection with its Jacobian, and the barrier point.

Checked against what they must be: the projection agrees with the transfer
kernels' own, its Jacobian with finite differences away from the cone's kinks
(symmetric, eigenvalues in [0, 1]); the barrier point is stationary for its
objective, strictly inside the cone, tends to the projection as eps -> 0, and
its Jacobian matches finite differences.
"""

from __future__ import annotations

import numpy as np
import pytest

from contactopt.static._kernels import project_cones
from contactopt.static.conemaps import barrier_point, project


def _points(m: int, n: int = 400, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    V = rng.normal(size=(n, m)) * rng.uniform(0.1, 10.0, (n, 1))
    mu = rng.uniform(0.05, 1.5, n)
    mu[::9] = 0.0  # the ray
    V[::13, 1:] = 0.0  # no tangential part
    return V, mu


@pytest.mark.parametrize("m", [2, 3])
def test_projection_is_the_kernels_projection(m):
    V, mu = _points(m)
    P, _ = project(V, mu)
    assert np.abs(P - project_cones(V, mu)).max() <= 1e-12 * np.abs(V).max()
    s = np.linalg.norm(P[:, 1:], axis=1)
    assert np.all(s <= mu * P[:, 0] + 1e-12) and np.all(P[:, 0] >= 0)


@pytest.mark.parametrize("m", [1, 2, 3])
def test_projection_jacobian_is_its_derivative(m):
    V, mu = _points(m, seed=1)
    P, J = project(V, mu)
    assert np.allclose(J, np.swapaxes(J, 1, 2), atol=1e-14)
    lam = np.linalg.eigvalsh(J)
    assert lam.min() >= -1e-12 and lam.max() <= 1 + 1e-12
    h = 1e-7
    fd = np.stack([(project(V + h * np.eye(m)[k], mu)[0] - project(V - h * np.eye(m)[k], mu)[0]) / (2 * h)
                   for k in range(m)], axis=2)
    # away from the kinks (boundary of the cone and of its polar, the apex) the derivative is J
    if m == 1:
        smooth = np.abs(V[:, 0]) > 1e-5
    else:
        c = 1 / np.sqrt(1 + mu**2)
        s = np.linalg.norm(V[:, 1:], axis=1)
        a1, a2 = V[:, 0] * mu * c - s * c, V[:, 0] * c + s * mu * c
        smooth = (np.abs(a1) > 1e-5) & (np.abs(a2) > 1e-5) & (s > 1e-5) & (mu > 0)
    assert smooth.sum() > 100
    assert np.abs(fd[smooth] - J[smooth]).max() <= 1e-6


@pytest.mark.parametrize("m", [1, 2, 3])
@pytest.mark.parametrize("eps", [1.0, 1e-3])
def test_barrier_point_is_stationary_and_inside(m, eps):
    V, mu = _points(m, seed=2)
    R, J, logq = barrier_point(V, mu, eps)
    rn, rt = R[:, 0], R[:, 1:]
    assert np.all(rn > 0)
    ray = (mu <= 0) if m > 1 else np.ones(len(V), bool)
    cone = ~ray
    q = mu[cone] ** 2 * rn[cone] ** 2 - (rt[cone] ** 2).sum(axis=1)
    assert np.all(q > 0) and np.allclose(logq[cone], np.log(q))
    # gradient of 1/2 |r - v|^2 - eps log q (cone) or - eps log r_n (ray) vanishes
    grad = R - V
    grad[ray, 0] -= eps / rn[ray]
    if m > 1:
        grad[ray, 1:] = 0.0  # r_t = 0 on the ray
        gq = np.concatenate([(2 * mu[cone] ** 2 * rn[cone])[:, None], -2 * rt[cone]], axis=1)
        grad[cone] -= eps * gq / q[:, None]
    assert np.abs(grad).max() <= 1e-9 * (1 + np.abs(V).max())
    assert np.allclose(J, np.swapaxes(J, 1, 2), atol=1e-12)
    lam = np.linalg.eigvalsh(J)
    assert lam.min() >= 0 and lam.max() <= 1 + 1e-12


@pytest.mark.parametrize("m", [2, 3])
def test_barrier_jacobian_and_limit(m):
    V, mu = _points(m, n=200, seed=3)
    eps = 1e-2
    R, J, _ = barrier_point(V, mu, eps)
    h = 1e-6
    fd = np.stack([(barrier_point(V + h * np.eye(m)[k], mu, eps)[0] - barrier_point(V - h * np.eye(m)[k], mu, eps)[0])
                   / (2 * h) for k in range(m)], axis=2)
    keep = mu > 0
    assert np.abs(fd[keep] - J[keep]).max() <= 1e-5
    # a warm start gives the same point; eps -> 0 gives the projection
    assert np.abs(barrier_point(V, mu, eps, start=R * 1.01)[0] - R).max() <= 1e-9 * np.abs(V).max()
    P, _ = project(V, mu)
    err = [np.abs(barrier_point(V, mu, e)[0] - P).max() for e in (1e-4, 1e-8)]
    assert err[1] < 1e-2 * err[0] and err[1] <= 1e-3
