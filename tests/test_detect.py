"""detect_contacts / detect_pairs against brute force: pairs, walls, cylinder, periodic images, tolerance."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from contactopt import Cylinder, NetworkError, PeriodicCell, Wall, detect_contacts, detect_pairs


def random_packing(n: int, dim: int, seed: int, box: float):
    rng = np.random.default_rng(seed)
    x = rng.uniform(0.0, box, size=(n, dim))
    rad = rng.uniform(0.3, 0.7, size=n)
    return x, rad


def brute_force_pairs(x, rad, tol, cell=None):
    """{(i, j): shift} for every pair with a gap <= tol, trying the images in periodic directions.

    In a periodic direction, delta - L floor(delta / L) lies in [0, L): the nearest image is that one
    or the one a cell length below, so shifts -floor(delta / L) + {-1, 0} cover it.
    """
    n, d = x.shape
    found = {}
    per = np.zeros(d, bool) if cell is None else cell.periodic
    L = np.ones(d) if cell is None else cell.hi - cell.lo
    offsets = [np.array(s) for s in itertools.product(*[(-1, 0) if p else (0,) for p in per])]
    for i in range(n):
        for j in range(i + 1, n):
            base = np.where(per, -np.floor((x[j] - x[i]) / L), 0.0)
            best = min((base + o for o in offsets), key=lambda s: np.linalg.norm(x[j] + s * L - x[i]))
            gap = np.linalg.norm(x[j] + best * L - x[i]) - rad[i] - rad[j]
            if gap <= tol:
                found[(i, j)] = tuple(int(v) for v in best)
    return found


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("tol", [0.0, 0.05])
@pytest.mark.parametrize("seed", [0, 1])
def test_particle_pairs_match_brute_force(dim, tol, seed):
    x, rad = random_packing(60 if dim == 2 else 80, dim, seed, box=6.0 if dim == 2 else 3.5)
    pairs, shifts = detect_pairs(x, rad, tol=tol)
    want = brute_force_pairs(x, rad, tol)
    assert len(want) > 10
    assert [tuple(p) for p in pairs] == sorted(want)  # i < j, lexicographically sorted
    assert not shifts.any()
    net = detect_contacts(x, rad, tol=tol)
    assert np.all(net.gaps <= tol + 1e-12)
    np.testing.assert_allclose(
        net.gaps, [np.linalg.norm(x[j] - x[i]) - rad[i] - rad[j] for i, j in net.pairs], atol=1e-12)


def test_tolerance_keeps_near_contacts_with_positive_gap():
    x = [[0.0, 0.0], [2.01, 0.0], [0.0, 1.999]]
    rad = [1.0, 1.0, 1.0]
    floor = Wall([0.0, -1.02], [0.0, 1.0], name="floor")
    touching = detect_contacts(x, rad, boundaries=[floor])
    assert touching.pairs.tolist() == [[0, 2]]  # overlap only
    near = detect_contacts(x, rad, boundaries=[floor], tol=0.03)
    assert near.pairs.tolist() == [[0, 1], [0, 2], [3, 0], [3, 1]]
    gaps = dict(zip(map(tuple, near.pairs.tolist()), near.gaps))
    np.testing.assert_allclose(gaps[(0, 1)], 0.01, atol=1e-12)
    np.testing.assert_allclose(gaps[(0, 2)], -0.001, atol=1e-12)
    np.testing.assert_allclose(gaps[(3, 0)], 0.02, atol=1e-12)
    np.testing.assert_allclose(gaps[(3, 1)], 0.02, atol=1e-12)
    # a negative tolerance keeps only overlaps deeper than it
    assert detect_pairs(x, rad, tol=-0.01)[0].shape == (0, 2)


@pytest.mark.parametrize("dim", [2, 3])
def test_wall_contacts_match_brute_force(dim):
    x, rad = random_packing(50, dim, 4, box=4.0)
    walls = []
    for ax in range(dim):
        e = np.zeros(dim)
        e[ax] = 1.0
        walls += [Wall(0.4 * e, e, name=f"lo{ax}"), Wall(3.6 * e, -e, name=f"hi{ax}")]
    tol = 0.02
    pairs, _ = detect_pairs(x, rad, walls, tol=tol)
    n_p = len(x)
    wall_pairs = pairs[pairs[:, 0] >= n_p]
    want = [(n_p + k, j) for k, w in enumerate(walls) for j in range(n_p)
            if (x[j] - w.point) @ w.normal - rad[j] <= tol]
    assert len(want) > 5
    assert [tuple(p) for p in wall_pairs] == want  # boundary first, grouped by wall
    # particle pairs come first
    assert np.all(pairs[: len(pairs) - len(wall_pairs), 0] < n_p)
    net = detect_contacts(x, rad, boundaries=walls, tol=tol)
    for a in np.flatnonzero(net.is_wall_contact):
        w = walls[net.pairs[a, 0] - n_p]
        np.testing.assert_allclose(net.normals[a], w.normal)
        np.testing.assert_allclose(net.gaps[a], (x[net.pairs[a, 1]] - w.point) @ w.normal - rad[net.pairs[a, 1]])


def test_cylinder_and_lid_contacts():
    rng = np.random.default_rng(3)
    n = 40
    rho = rng.uniform(1.5, 2.45, n)
    phi = rng.uniform(0, 2 * np.pi, n)
    x = np.column_stack([1.0 + rho * np.cos(phi), -2.0 + rho * np.sin(phi), rng.uniform(0.5, 4.5, n)])
    rad = rng.uniform(0.3, 0.6, n)
    cyl = Cylinder([1.0, -2.0, 7.0], [0.0, 0.0, 1.0], 2.8)
    lids = [Wall([0, 0, 0.3], [0, 0, 1], name="floor"), Wall([0, 0, 4.8], [0, 0, -1], name="lid")]
    net = detect_contacts(x, rad, boundaries=[cyl, *lids], tol=0.0)
    radial = np.hypot(x[:, 0] - 1.0, x[:, 1] + 2.0)
    want_cyl = np.flatnonzero(2.8 - radial - rad <= 0.0)
    assert want_cyl.size >= 3
    got_cyl = net.pairs[net.pairs[:, 0] == n, 1]
    np.testing.assert_array_equal(got_cyl, want_cyl)
    for a in np.flatnonzero(net.pairs[:, 0] == n):
        j = net.pairs[a, 1]
        inward = -np.array([x[j, 0] - 1.0, x[j, 1] + 2.0, 0.0]) / radial[j]
        np.testing.assert_allclose(net.normals[a], inward, atol=1e-14)
        np.testing.assert_allclose(net.gaps[a], 2.8 - radial[j] - rad[j], atol=1e-14)
    np.testing.assert_array_equal(net.pairs[net.pairs[:, 0] == n + 1, 1], np.flatnonzero(x[:, 2] - 0.3 - rad <= 0))
    np.testing.assert_array_equal(net.pairs[net.pairs[:, 0] == n + 2, 1], np.flatnonzero(4.8 - x[:, 2] - rad <= 0))
    with pytest.raises(NetworkError, match=r"cylinder: a particle centre lies on the axis; normal undefined"):
        detect_contacts([[1.0, -2.0, 1.0]], [3.0], boundaries=[cyl])


@pytest.mark.parametrize(
    "periodic", [(True, True), (True, False), (True, True, True), (False, True, True)],
    ids=["2d-xy", "2d-x", "3d-xyz", "3d-yz"],
)
def test_periodic_minimum_image_matches_brute_force(periodic):
    dim = len(periodic)
    L = np.array([6.0, 5.0, 4.0][:dim])
    lo = np.array([-1.0, 2.0, 0.5][:dim])
    cell = PeriodicCell(lo, lo + L, periodic)
    rng = np.random.default_rng(len(periodic) + sum(periodic))
    n = 50 if dim == 2 else 70
    x = lo + rng.uniform(0, 1, (n, dim)) * L
    rad = rng.uniform(0.3, 0.6, n)
    # DEM files may give unwrapped coordinates: move a few particles by whole cell lengths
    per = np.array(periodic)
    x[:5] += np.where(per, L * np.array([2, -1, 3][:dim]), 0.0)
    tol = 0.01
    pairs, shifts = detect_pairs(x, rad, cell=cell, tol=tol)
    want = brute_force_pairs(x, rad, tol, cell)
    assert sum(any(s) for s in want.values()) >= 3, "some contacts must cross the boundary"
    assert {tuple(p): tuple(s) for p, s in zip(pairs.tolist(), shifts.tolist())} == want
    assert [tuple(p) for p in pairs] == sorted(want)
    net = detect_contacts(x, rad, cell=cell, tol=tol)
    b = x[net.pairs[:, 1]] + net.shifts * L - x[net.pairs[:, 0]]
    np.testing.assert_allclose(net.branch_vectors, b, atol=1e-12)
    np.testing.assert_allclose(net.normals, b / np.linalg.norm(b, axis=1)[:, None], atol=1e-12)
    np.testing.assert_allclose(net.gaps, np.linalg.norm(b, axis=1) - rad[net.pairs].sum(axis=1), atol=1e-12)
    # minimum images are short: no branch vector longer than the contact reach
    assert np.linalg.norm(b, axis=1).max() <= 2 * rad.max() + tol + 1e-12


def test_periodic_contact_across_the_boundary_by_hand():
    cell = PeriodicCell([0.0, 0.0], [10.0, 10.0], [True, True])
    # 0 near the left edge, 1 near the right edge, 2 near the top right corner
    x = [[0.4, 5.0], [9.5, 5.0], [9.8, 9.7], [0.3, 0.2]]
    net = detect_contacts(x, [0.5, 0.5, 0.4, 0.4], cell=cell)
    got = {tuple(p): tuple(s) for p, s in zip(net.pairs.tolist(), net.shifts.tolist())}
    assert got == {(0, 1): (-1, 0), (2, 3): (1, 1)}
    bv = dict(zip(map(tuple, net.pairs.tolist()), net.branch_vectors.tolist()))
    np.testing.assert_allclose(bv[(0, 1)], [-0.9, 0.0], atol=1e-12)
    np.testing.assert_allclose(bv[(2, 3)], [0.5, 0.5], atol=1e-12)


def test_detection_errors():
    cell = PeriodicCell([0.0, 0.0], [2.0, 10.0], [True, False])
    with pytest.raises(NetworkError, match=r"detect_contacts: periodic cell lengths \[2.0, 10.0\] are less than "
                                           r"twice the contact reach 1.2; minimum images would be ambiguous"):
        detect_pairs([[0.5, 0.5], [1.5, 0.5]], [0.6, 0.6], cell=cell)
    with pytest.raises(NetworkError, match=r"detect_contacts: positions and radii must be finite"):
        detect_pairs([[0.0, np.nan]], [1.0])
    with pytest.raises(NetworkError, match=r"detect_contacts: positions \(n, d\) and radii \(n,\) expected"):
        detect_pairs([[0.0, 0.0]], [1.0, 1.0])


def test_network_kwargs_pass_through():
    net = detect_contacts([[0.0, 0.0], [1.9, 0.0]], [1.0, 1.0], mu=0.3, loads=[[0.0, -1.0], [0.0, -1.0]], density=1.0)
    assert net.mu.tolist() == [0.3]
    np.testing.assert_allclose(net.masses, np.pi)
    np.testing.assert_allclose(net.loads[:, 1], -1.0)
