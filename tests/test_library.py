"""Built-in networks: the Fig. 8 lattice, seeded random networks, textbook feasibility labels."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from contactopt import NetworkError, dof_map, equilibrium_matrix, load_vector
from contactopt.library import (
    FIG8_DEFAULTS,
    TEXTBOOK_CASES,
    disk_on_slope,
    fcc_network,
    fig8_network,
    random_network,
)
from contactopt.testing import assert_admissible, cases

# ------------------------------------------------------------------ Fig. 8


def lattice_pp_contacts(nx: int, ny: int) -> int:
    """Triangular lattice, rows of nx disks, odd rows offset by R: nx - 1 contacts in each row, and each of
    the ny - 1 row gaps has 2 nx - 1 contacts (every disk of the upper row touches two below, but one at
    the end touches one)."""
    return ny * (nx - 1) + (ny - 1) * (2 * nx - 1)


@pytest.mark.parametrize("nx,ny,removal", [(6, 5, 0.1), (7, 4, 0.25), (10, 10, 0.0)])
def test_fig8_counts(nx, ny, removal):
    net = fig8_network(nx=nx, ny=ny, removal=removal, seed=3)
    n = nx * ny
    assert net.n_particles == n
    n_pp = lattice_pp_contacts(nx, ny)
    removed = round(removal * n_pp)
    assert net.meta["n_removed"] == removed
    pp = ~net.is_wall_contact
    assert int(pp.sum()) == n_pp - removed
    # walls: bottom and top rows touch floor and lid, even rows the left wall, odd rows the right wall
    names = [net.boundaries[b - n].name for b in net.pairs[~pp, 0]]
    assert names.count("bottom") == nx and names.count("top") == nx
    assert names.count("left") == (ny + 1) // 2 and names.count("right") == ny // 2
    # every listed contact touches (equal disks on a lattice)
    np.testing.assert_allclose(net.gaps, 0.0, atol=1e-12 * net.radii[0])
    # pp contacts join lattice neighbours only: centre distance 2R
    b = net.branch_vectors[pp]
    np.testing.assert_allclose(np.linalg.norm(b, axis=1), 2 * net.radii[0], rtol=1e-12)


def test_fig8_defaults_and_load():
    net = fig8_network()
    assert net.n_particles == FIG8_DEFAULTS["nx"] * FIG8_DEFAULTS["ny"] == 15000
    n_pp = lattice_pp_contacts(150, 100)
    assert net.meta["n_removed"] == round(0.10 * n_pp) == 4450
    assert net.n_contacts == n_pp - 4450 + 2 * 150 + 2 * 50
    top = [b for b in net.boundaries if b.name == "top"][0]
    assert top.dofs == ("fixed", "loaded")
    np.testing.assert_allclose(top.load, [0.0, -150 * FIG8_DEFAULTS["force_per_disk"]])
    # the only unknown boundary DOF is the lid's vertical translation, loaded by the total force
    F = load_vector(net)
    dofs = dof_map(net)
    assert np.flatnonzero(dofs.body >= net.n_particles).size == 1
    assert F.sum() == pytest.approx(-150.0)
    assert np.all(net.loads == 0)  # no gravity


def test_fig8_seeds():
    a = fig8_network(nx=8, ny=6, seed=1)
    b = fig8_network(nx=8, ny=6, seed=1)
    c = fig8_network(nx=8, ny=6, seed=2)
    np.testing.assert_array_equal(a.pairs, b.pairs)
    assert a.n_contacts == c.n_contacts
    assert not np.array_equal(a.pairs, c.pairs)
    full = fig8_network(nx=8, ny=6, removal=0.0)
    # the removed contacts are particle-particle ones of the full lattice
    full_set = set(map(tuple, full.pairs.tolist()))
    kept = set(map(tuple, a.pairs.tolist()))
    assert kept <= full_set
    assert all(p[0] < a.n_particles for p in full_set - kept)


def test_fig8_errors():
    with pytest.raises(NetworkError, match=r"fig8_network: need nx, ny >= 2, got nx=1, ny=5"):
        fig8_network(nx=1, ny=5)
    with pytest.raises(NetworkError, match=r"fig8_network: removal must be in \[0, 1\), got 1.0"):
        fig8_network(nx=3, ny=3, removal=1.0)



# ------------------------------------------------------------------ FCC (3D Fig. 8)


def fcc_layer_index(net, nx: int, ny: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(i, j, k) lattice indices of every sphere, from the documented numbering (layer, row, column)."""
    k, rest = np.divmod(np.arange(net.n_particles), nx * ny)
    j, i = np.divmod(rest, nx)
    return i, j, k


@pytest.mark.parametrize("nx,ny,nz", [(4, 3, 3), (5, 4, 6)])
def test_fcc_full_lattice_counts_and_bulk_coordination(nx, ny, nz):
    net = fcc_network(nx, ny, nz, removal=0.0)
    n = nx * ny * nz
    assert net.n_particles == n and net.dim == 3
    R = net.radii[0]
    # particle-particle contacts: every pair at centre distance 2R, counted by brute force
    d = np.linalg.norm(net.positions[:, None, :] - net.positions[None, :, :], axis=-1)
    touching = np.abs(d - 2 * R) < 1e-9 * R
    n_pp = int(np.triu(touching, 1).sum())
    pp = ~net.is_wall_contact
    assert int(pp.sum()) == n_pp == net.meta["n_pp_full"]
    assert np.all(d[~np.eye(n, dtype=bool)] > 2 * R * (1 - 1e-9))  # no overlaps
    np.testing.assert_allclose(net.gaps, 0.0, atol=1e-12 * R)
    # coordination 12 exactly for the bulk spheres, fewer elsewhere
    z = np.bincount(net.pairs[pp].ravel(), minlength=n)
    i, j, k = fcc_layer_index(net, nx, ny)
    bulk = (i > 0) & (i < nx - 1) & (j > 0) & (j < ny - 1) & (k > 0) & (k < nz - 1)
    assert bulk.any()
    assert np.all(z[bulk] == 12) and np.all(z[~bulk] < 12)
    # 6 neighbours in the own layer and 3 in each adjacent one, for a bulk sphere
    b = int(np.flatnonzero(bulk)[0])
    nb = np.concatenate([net.pairs[pp][net.pairs[pp][:, 0] == b, 1], net.pairs[pp][net.pairs[pp][:, 1] == b, 0]])
    assert sorted(np.bincount(k[nb] - k[b] + 1, minlength=3).tolist()) == [3, 3, 6]


def test_fcc_walls_and_load():
    nx, ny, nz = 5, 4, 4
    net = fcc_network(nx, ny, nz, removal=0.1, force_per_sphere=2.0)
    n = net.n_particles
    i, j, k = fcc_layer_index(net, nx, ny)
    wall = net.is_wall_contact
    names = np.array([net.boundaries[b - n].name for b in net.pairs[wall, 0]])
    touched = net.pairs[wall, 1]
    # floor and lid: the whole bottom and top layer
    assert sorted(touched[names == "bottom"].tolist()) == np.flatnonzero(k == 0).tolist()
    assert sorted(touched[names == "top"].tolist()) == np.flatnonzero(k == nz - 1).tolist()
    # x walls: every row touches exactly one of them
    rows = k * ny + j
    lr = np.isin(names, ["left", "right"])
    assert sorted(rows[touched[lr]].tolist()) == list(range(ny * nz))
    # y walls: the first row of the A layers, the last row of the C layers
    assert sorted(touched[names == "front"].tolist()) == np.flatnonzero((j == 0) & (k % 3 == 0)).tolist()
    assert sorted(touched[names == "back"].tolist()) == np.flatnonzero((j == ny - 1) & (k % 3 == 2)).tolist()
    # the lid: fixed horizontally, loaded vertically by the total force; nothing else is loaded
    top = [bd for bd in net.boundaries if bd.name == "top"][0]
    assert top.dofs == ("fixed", "fixed", "loaded")
    dofs = dof_map(net)
    assert np.flatnonzero(dofs.body >= n).size == 1
    assert load_vector(net).sum() == pytest.approx(-2.0 * nx * ny)
    assert np.all(net.loads == 0)


@pytest.mark.parametrize("removal", [0.1, 0.3])
def test_fcc_removal_and_seeds(removal):
    full = fcc_network(5, 4, 4, removal=0.0)
    a = fcc_network(5, 4, 4, removal=removal, seed=1)
    b = fcc_network(5, 4, 4, removal=removal, seed=1)
    c = fcc_network(5, 4, 4, removal=removal, seed=2)
    n_pp = full.meta["n_pp_full"]
    assert a.meta["n_removed"] == round(removal * n_pp)
    assert int((~a.is_wall_contact).sum()) == n_pp - a.meta["n_removed"]
    assert a.n_contacts == full.n_contacts - a.meta["n_removed"]
    np.testing.assert_array_equal(a.pairs, b.pairs)
    assert a.n_contacts == c.n_contacts and not np.array_equal(a.pairs, c.pairs)
    full_set = set(map(tuple, full.pairs.tolist()))
    kept = set(map(tuple, a.pairs.tolist()))
    assert kept <= full_set and all(p[0] < a.n_particles for p in full_set - kept)


@pytest.mark.parametrize("mu", [0.0, 0.3])
def test_fcc_solves_static_admissibly(mu):
    from contactopt import solve_static

    net = fcc_network(5, 4, 5, removal=0.1, seed=4, mu=mu)
    res = solve_static(net, method="clarabel", tol=1e-8)
    assert res.status.value == "solved"
    assert res.friction is (mu > 0)
    assert_admissible(net, res.r, tol=1e-6)
    if mu == 0:  # frictionless side walls push horizontally only: the floor carries the lid's load
        floor = net.pairs[:, 0] == net.n_particles + [bd.name for bd in net.boundaries].index("bottom")
        assert res.r[floor, 0].sum() == pytest.approx(5 * 4 * 1.0, rel=1e-6)


def test_fcc_errors():
    with pytest.raises(NetworkError, match=r"fcc_network: need nx, ny, nz >= 2, got nx=3, ny=1, nz=3"):
        fcc_network(3, 1, 3)
    with pytest.raises(NetworkError, match=r"fcc_network: removal must be in \[0, 1\), got -0.1"):
        fcc_network(3, 3, 3, removal=-0.1)
    with pytest.raises(NetworkError, match=r"fcc_network: mu must be >= 0, got -1"):
        fcc_network(3, 3, 3, mu=-1)


# --------------------------------------------------------- random networks

VARIANTS = [
    pytest.param(2, "walls", id="2d-walls"),
    pytest.param(3, "walls", id="3d-walls"),
    pytest.param(2, "periodic", id="2d-periodic"),
    pytest.param(3, "periodic", id="3d-periodic"),
]


@pytest.mark.parametrize("dim,boundary", VARIANTS)
@pytest.mark.parametrize("friction_load", [False, True])
def test_random_network_consistent_load_is_feasible_by_construction(dim, boundary, friction_load):
    net = random_network(n=25 if dim == 2 else 27, dim=dim, seed=5, boundary=boundary, mu=0.4,
                         load="consistent", friction_load=friction_load)
    r0 = np.asarray(net.meta["r0"])
    m = dim if friction_load else 1
    assert r0.shape == (net.n_contacts, m)
    assert np.all(r0[:, 0] > 0)
    if friction_load:
        assert np.all(np.linalg.norm(r0[:, 1:], axis=1) <= 0.4 * r0[:, 0])
        assert np.abs(r0[:, 1:]).max() > 0
    H = equilibrium_matrix(net, friction_load)
    F = load_vector(net, friction_load)
    assert np.abs(H @ r0.ravel() + F).max() < 1e-12
    assert np.abs(F).max() > 0.1
    if boundary == "periodic":
        # the cell's stress carries the load; it is the Love-Weber stress of r0
        assert net.cell.stress is not None and np.all(net.cell.periodic)
        assert np.all(net.loads.sum(axis=0) == pytest.approx(0.0, abs=1e-12))
    else:
        lid = net.boundaries[-1]
        assert lid.dofs[-1] == "loaded" and lid.load[-1] < 0  # the top wall is pushed down on the packing


@pytest.mark.parametrize("dim,boundary", VARIANTS)
def test_random_network_shape_and_walls(dim, boundary):
    net = random_network(n=30, dim=dim, seed=2, boundary=boundary, load="gravity")
    side = max(2, round(30 ** (1 / dim)))
    assert net.n_particles == side**dim and net.dim == dim
    assert np.all(net.gaps <= 1e-12)  # only touching pairs
    assert np.all((net.radii >= 0.5) & (net.radii <= 0.62))
    np.testing.assert_allclose(net.loads[:, -1], -net.masses)
    if boundary == "walls":
        assert net.n_boundaries == 2 * dim and net.cell is None
        # every wall touches the outermost particle(s)
        hit = np.bincount(net.pairs[net.is_wall_contact, 0] - net.n_particles, minlength=2 * dim)
        assert np.all(hit >= 1)
        np.testing.assert_allclose(net.gaps[net.is_wall_contact].max(), 0.0, atol=1e-12)
    else:
        assert net.n_boundaries == 0 and np.any(net.shifts != 0)


def test_random_network_seeds_and_errors():
    a = random_network(n=25, seed=4, load="random")
    b = random_network(n=25, seed=4, load="random")
    c = random_network(n=25, seed=5, load="random")
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.loads, b.loads)
    np.testing.assert_array_equal(a.pairs, b.pairs)
    assert not np.array_equal(a.positions, c.positions)
    assert not np.allclose(a.loads, c.loads)
    with pytest.raises(NetworkError, match=r"random_network: boundary must be 'walls' or 'periodic', got 'box'"):
        random_network(boundary="box")
    with pytest.raises(NetworkError, match=r"random_network: load must be 'consistent', 'gravity' or 'random', "
                                           r"got 'wind'"):
        random_network(load="wind")


# ------------------------------------------------- textbook feasibility labels


def lp_feasible(net, friction: bool, bounded_check: bool = False, cone: str = "inner") -> tuple[bool, bool]:
    """Is there r in the cone with H r + F = 0 (HiGHS LP), and is sum r_n bounded on that set?

    Frictionless: r_n >= 0. 2D friction: the exact cone |r_t| <= mu r_n (two half-planes). 3D friction: the
    octagonal pyramid e_k . r_t <= c mu r_n over 8 directions e_k, inscribed in the Coulomb cone for
    c = cos(pi/8) ("inner": feasible proves feasible) and circumscribed for c = 1 ("outer": infeasible proves
    infeasible).
    """
    H = equilibrium_matrix(net, friction).toarray()
    F = load_vector(net, friction)
    d = net.dim
    m = d if friction else 1
    n_c = net.n_contacts
    A_ub, b_ub = [], []
    if friction:
        c = np.cos(np.pi / 8) if (cone == "inner" and d == 3) else 1.0
        if d == 2:
            dirs = [np.array([1.0]), np.array([-1.0])]
        else:
            dirs = [np.array([np.cos(t), np.sin(t)]) for t in 2 * np.pi * np.arange(8) / 8]
        for a in range(n_c):
            for e in dirs:
                row = np.zeros(n_c * m)
                row[a * m + 1: a * m + m] = e
                row[a * m] = -c * net.mu[a]
                A_ub.append(row)
                b_ub.append(0.0)
    bounds = [(0, None) if k % m == 0 else (None, None) for k in range(n_c * m)]
    kw = dict(A_eq=H, b_eq=-F, bounds=bounds, method="highs")
    if A_ub:
        kw.update(A_ub=np.array(A_ub), b_ub=np.array(b_ub))
    res = linprog(np.zeros(n_c * m), **kw)
    feasible = res.status == 0
    bounded = True
    if feasible and bounded_check:
        cost = np.zeros(n_c * m)
        cost[::m] = -1.0
        bounded = linprog(cost, **kw).status != 3
    return feasible, bounded


@pytest.mark.parametrize("name", sorted(TEXTBOOK_CASES))
def test_textbook_feasibility_and_boundedness_labels(name):
    net = TEXTBOOK_CASES[name]()
    exp = net.meta["expected"]
    frictionless = exp.get("feasible_frictionless", exp["feasible"])
    feasible0, bounded0 = lp_feasible(net, friction=False, bounded_check=True)
    assert feasible0 == frictionless
    if feasible0:
        assert bounded0 == exp["bounded"]
    assert lp_feasible(net, friction=True, cone="inner" if exp["feasible"] else "outer")[0] == exp["feasible"]


@pytest.mark.parametrize(
    "mu,mu_floor,feasible",
    [(0.5, 0.0, False), (0.5, 0.5, True), (0.28, 0.5, False), (0.36, 0.5, True), (0.5, 0.07, False),
     (0.5, 0.09, True), (0.05, 0.05, False)],
)
def test_sphere_pyramid_friction_thresholds(mu, mu_floor, feasible):
    # thresholds tan(theta/2) = 0.318 (sphere-sphere) and tan(theta/2)/4 = 0.0795 (floor), sin(theta) = 1/sqrt(3);
    # the values are chosen outside the 8% gap between the inscribed and circumscribed octagonal cones
    net = TEXTBOOK_CASES["sphere_pyramid"](mu=mu, mu_floor=mu_floor)
    assert net.meta["expected"]["feasible"] is feasible
    assert lp_feasible(net, friction=True, cone="inner" if feasible else "outer")[0] is feasible
    assert lp_feasible(net, friction=False)[0] is False


@cases.parametrize("infeasible")
def test_infeasible_cases_are_infeasible(case):
    """contactopt.testing's infeasible cases (library's disk_on_slope, one_sided_support, hole_in_load_path,
    sphere_pyramid among them), frictionless and Coulomb, by plain LPs (the circumscribed 3D cone)."""
    net = case.network()
    assert net.meta["expected"]["feasible"] is False
    assert lp_feasible(net, friction=False)[0] is False
    assert lp_feasible(net, friction=case.friction, cone="outer")[0] is False


@cases.parametrize("feasible")
def test_feasible_cases_are_feasible(case):
    """The registry's feasible cases by plain LPs (the inscribed 3D cone)."""
    assert lp_feasible(case.network(), friction=case.friction, cone="inner")[0] is True


def test_disk_on_flat_slope_is_feasible():
    net = disk_on_slope(angle_deg=0.0)
    assert net.meta["expected"]["feasible"] is True
    assert lp_feasible(net, friction=False)[0] is True
