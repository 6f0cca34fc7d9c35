"""Equilibrium matrix H, load vector, Delassus operator and the periodic cell rows.

Every check computes the reference independently of contactopt.assembly: contact
geometry from the centres, tangents from the docs/design.md section 2 definition,
rigid-body kinematics with exact rotation matrices.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from contactopt import (
    ContactNetwork,
    Cylinder,
    NetworkError,
    PeriodicCell,
    Wall,
    body_residuals,
    delassus,
    detect_contacts,
    dof_map,
    equilibrium_matrix,
    load_vector,
    mass_vector,
    relative_velocity,
)
from contactopt.library import random_network
from contactopt.stress import stress_tensor

# ----------------------------------------------------------------- helpers


def tangents(n: np.ndarray) -> np.ndarray:
    """Tangent rows (n_c, d-1, d) straight from docs/design.md section 2."""
    n_c, d = n.shape
    if d == 2:
        return np.stack([-n[:, 1], n[:, 0]], axis=1)[:, None, :]
    out = np.empty((n_c, 2, 3))
    for a in range(n_c):
        e = np.zeros(3)
        e[np.argmin(np.abs(n[a]))] = 1.0
        t1 = np.cross(n[a], e)
        t1 /= np.linalg.norm(t1)
        out[a, 0] = t1
        out[a, 1] = np.cross(n[a], t1)
    return out


def rotation(theta: np.ndarray) -> np.ndarray:
    """Exact rotation matrix of a rotation vector (2D: a (1,) angle)."""
    if theta.size == 1:
        c, s = np.cos(theta[0]), np.sin(theta[0])
        return np.array([[c, -s], [s, c]])
    ang = float(np.linalg.norm(theta))
    if ang == 0.0:
        return np.eye(3)
    k = theta / ang
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(ang) * K + (1 - np.cos(ang)) * K @ K


def image_offsets(net: ContactNetwork) -> np.ndarray:
    """shifts * L (zero without a cell)."""
    if net.cell is None:
        return np.zeros((net.n_contacts, net.dim))
    return net.shifts * net.cell.lengths


def assemble_v(net, friction, dx, dth=None, dwall=None, strain=None) -> np.ndarray:
    """Generalised velocity in the documented DOF order (module docstring of assembly)."""
    dofs = dof_map(net, friction)
    v = np.zeros(dofs.n_dof)
    v[dofs.particle_translation] = dx
    if friction:
        v[dofs.particle_rotation] = dth
    for r in range(dofs.n_dof):
        if dofs.kind[r] == 0 and dofs.body[r] >= net.n_particles:
            v[r] = dwall[dofs.body[r] - net.n_particles, dofs.component[r]]
    if strain is not None:
        comps = net.cell.strain_components()
        rows = np.flatnonzero(dofs.kind == 2)
        assert rows.size == len(comps)
        for r, (al, be) in zip(rows, comps):
            # engineering shear: the off-diagonal coordinate is 2 E_ab
            v[r] = strain[al, be] if al == be else 2.0 * strain[al, be]
    return v


def random_state(net: ContactNetwork, rng: np.random.Generator, strain: bool):
    d = net.dim
    n_rot = 1 if d == 2 else 3
    dx = rng.normal(size=(net.n_particles, d))
    dth = rng.normal(size=(net.n_particles, n_rot))
    dwall = np.zeros((net.n_boundaries, d))
    for k, b in enumerate(net.boundaries):
        # only loaded DOFs are unknowns; fixed/driven ones have zero virtual velocity
        dwall[k, b.loaded_dofs] = rng.normal(size=b.loaded_dofs.size)
    E = None
    if strain:
        E = np.zeros((d, d))
        per = np.flatnonzero(net.cell.periodic)
        A = rng.normal(size=(per.size, per.size))
        E[np.ix_(per, per)] = 0.5 * (A + A.T)
    return dx, dth, dwall, E


NETWORKS = [
    pytest.param(dict(dim=2, boundary="walls"), id="2d-walls"),
    pytest.param(dict(dim=3, boundary="walls"), id="3d-walls"),
    pytest.param(dict(dim=2, boundary="periodic"), id="2d-periodic"),
    pytest.param(dict(dim=3, boundary="periodic"), id="3d-periodic"),
]


def make(params: dict, seed: int = 3) -> ContactNetwork:
    n = 30 if params["dim"] == 2 else 27
    return random_network(n=n, seed=seed, load="random", **params)


def partly_periodic_cell() -> ContactNetwork:
    """2D: periodic in x, floor and a loaded lid in y, prescribed stress on the cell."""
    rng = np.random.default_rng(7)
    x = np.array([[0.5 + 1.0 * k + rng.uniform(-0.05, 0.05), 0.6 + 1.0 * r] for r in range(3) for k in range(5)])
    rad = np.full(len(x), 0.56)
    cell = PeriodicCell([0.0, 0.0], [5.0, 10.0], [True, False], stress=[[1.0, 0.0], [0.0, 0.0]])
    walls = [Wall([0.0, 0.04], [0.0, 1.0], name="floor"),
             Wall([0.0, 3.16], [0.0, -1.0], dofs=("fixed", "loaded"), load=[0.0, -1.0], mass=1.0, name="lid")]
    return detect_contacts(x, rad, boundaries=walls, cell=cell, tol=1e-9)


# ------------------------------------------------------ relative velocity


def test_relative_velocity_two_disks_by_hand():
    # i at the origin, j at (2, 0), unit radii: n = (1, 0), t = (0, 1); l_i = (1, 0), l_j = (-1, 0).
    net = ContactNetwork([[0.0, 0.0], [2.0, 0.0]], [1.0, 1.0], [[0, 1]])
    # i moves towards j at speed 1: u_n = n . (v_j - v_i) = -1 (approaching), no slip.
    u = relative_velocity(net, [[1.0, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(u, [[-1.0, 0.0]], atol=1e-15)
    # both spin counter-clockwise at 1 rad/s, like meshing gears: w x l_j = (0, -1), w x l_i = (0, 1),
    # so u_t = t . ((0, -1) - (0, 1)) = -2 and u_n = 0.
    u = relative_velocity(net, np.zeros((2, 2)), spins=[[1.0], [1.0]])
    np.testing.assert_allclose(u, [[0.0, -2.0]], atol=1e-15)
    # rolling without slip: opposite spins give no relative motion of the contact points.
    u = relative_velocity(net, np.zeros((2, 2)), spins=[[1.0], [-1.0]])
    np.testing.assert_allclose(u, [[0.0, 0.0]], atol=1e-15)


def test_relative_velocity_sphere_on_loaded_floor_by_hand():
    # A unit sphere resting on a floor z = 0 (boundary body 1, i), normal +z from the floor to the sphere.
    floor = Wall([0, 0, 0], [0, 0, 1], dofs=("fixed", "fixed", "loaded"), mass=1.0, load=[0, 0, 0], name="floor")
    net = ContactNetwork([[0.0, 0.0, 1.0]], [1.0], [[1, 0]], boundaries=[floor])
    # n = e_z; the least-aligned axis is e_x, t1 = e_z x e_x = e_y, t2 = n x t1 = -e_x.
    np.testing.assert_allclose(net.basis[0], [[0, 0, 1], [0, 1, 0], [-1, 0, 0]], atol=1e-15)
    # rolling along +x at speed 1 with spin (0, 1, 0): contact point velocity v + w x l = (1,0,0) + (0,1,0) x
    # (0,0,-1) = (1,0,0) + (-1,0,0) = 0, so nothing slips.
    u = relative_velocity(net, [[1.0, 0.0, 0.0]], spins=[[0.0, 1.0, 0.0]])
    np.testing.assert_allclose(u, [[0.0, 0.0, 0.0]], atol=1e-15)
    # the floor rises at 0.5 (its loaded DOF) while the sphere is still: u_n = -0.5, approaching.
    u = relative_velocity(net, [[0.0, 0.0, 0.0]], boundary_velocities=[[0.0, 0.0, 0.5]])
    np.testing.assert_allclose(u, [[-0.5, 0.0, 0.0]], atol=1e-15)
    # H^T v agrees, the floor's loaded DOF entering: v = (vx, vy, vz, wx, wy, wz, floor_z)
    H = equilibrium_matrix(net, friction=True)
    assert H.shape == (7, 3)
    v = np.array([1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0])
    np.testing.assert_allclose(H.T @ v, 0.0, atol=1e-15)
    v = np.zeros(7)
    v[6] = 0.5
    np.testing.assert_allclose(H.T @ v, [-0.5, 0.0, 0.0], atol=1e-15)


def direct_relative_velocity(net, dx, dth, dwall, E):
    """u from body velocities with independently computed geometry (no core kinematics)."""
    n_p = net.n_particles
    i, j = net.pairs[:, 0], net.pairs[:, 1]
    pp = i < n_p
    S = image_offsets(net)
    b = np.zeros((net.n_contacts, net.dim))
    b[pp] = net.positions[j[pp]] + S[pp] - net.positions[i[pp]]
    dist = np.linalg.norm(b, axis=1)
    n = np.zeros_like(b)
    gap = np.zeros(net.n_contacts)
    n[pp] = b[pp] / dist[pp, None]
    gap[pp] = dist[pp] - net.radii[i[pp]] - net.radii[j[pp]]
    for a in np.flatnonzero(~pp):
        wall = net.boundaries[i[a] - n_p]
        n[a] = wall.normal
        gap[a] = (net.positions[j[a]] - wall.point) @ wall.normal - net.radii[j[a]]
        b[a] = (net.radii[j[a]] + gap[a]) * n[a]
    l_j = -(net.radii[j] + 0.5 * gap)[:, None] * n
    l_i = np.where(pp[:, None], b + l_j, 0.0)

    def wx(w, lv):
        if net.dim == 2:
            return w[:, :1] * np.stack([-lv[:, 1], lv[:, 0]], axis=1)
        return np.cross(w, lv)

    vall = np.vstack([dx, dwall])
    wall_ = np.vstack([dth, np.zeros((net.n_boundaries, dth.shape[1]))])
    g = vall[j] - vall[i] + wx(wall_[j], l_j) - wx(wall_[i], l_i)
    if E is not None:
        g = g + b @ E.T
    basis = np.concatenate([n[:, None, :], tangents(n)], axis=1)
    return np.einsum("akl,al->ak", basis, g)


@pytest.mark.parametrize("params", NETWORKS)
@pytest.mark.parametrize("friction", [False, True])
def test_HT_v_equals_relative_velocity(params, friction):
    net = make(params)
    rng = np.random.default_rng(11)
    with_cell = net.cell is not None
    if with_cell:
        # load the cell so that its strain DOFs exist
        net = net.replace(cell=PeriodicCell(net.cell.lo, net.cell.hi, net.cell.periodic, stress=np.eye(net.dim)))
    dx, dth, dwall, E = random_state(net, rng, strain=with_cell)
    if not with_cell:
        assert any(b.loaded_dofs.size for b in net.boundaries), "the network must have a loaded wall DOF"
        loaded = [net.n_particles + k for k, b in enumerate(net.boundaries) if b.loaded_dofs.size]
        assert np.isin(net.pairs[:, 0], loaded).any(), 'a contact must touch the loaded wall'
    H = equilibrium_matrix(net, friction)
    m = net.dim if friction else 1
    # frictionless: d translations per particle, no rotation DOFs; frictional: 1 (2D) or 3 (3D) rotations more
    n_rot = (1 if net.dim == 2 else 3) if friction else 0
    n_loaded = sum(b.loaded_dofs.size for b in net.boundaries)
    n_strain = net.dim * (net.dim + 1) // 2 if with_cell else 0
    assert H.shape == (net.n_particles * (net.dim + n_rot) + n_loaded + n_strain, net.n_contacts * m)
    v = assemble_v(net, friction, dx, dth if friction else None, dwall, E)
    u_H = (H.T @ v).reshape(net.n_contacts, m)
    u_core = relative_velocity(net, dx, dth if friction else None, dwall, E)
    u_ref = direct_relative_velocity(net, dx, dth if friction else np.zeros_like(dth), dwall, E)
    np.testing.assert_allclose(u_core, u_ref, atol=1e-12)
    np.testing.assert_allclose(u_H, u_ref[:, :m], atol=1e-12)
    if not friction:
        # normal forces pass through the centres: spins never change u_n
        u_spin = relative_velocity(net, dx, dth, dwall, E)
        np.testing.assert_allclose(u_spin[:, 0], u_H[:, 0], atol=1e-12)


@pytest.mark.parametrize("friction", [False, True])
def test_HT_v_partly_periodic_cell_with_walls(friction):
    net = partly_periodic_cell()
    assert net.cell.strain_components() == [(0, 0)]
    assert np.any(net.shifts[:, 0] != 0), "some contacts must cross the periodic boundary"
    assert net.is_wall_contact.any()
    rng = np.random.default_rng(5)
    dx, dth, dwall, E = random_state(net, rng, strain=True)
    H = equilibrium_matrix(net, friction)
    m = net.dim if friction else 1
    v = assemble_v(net, friction, dx, dth if friction else None, dwall, E)
    u_ref = direct_relative_velocity(net, dx, dth if friction else np.zeros_like(dth), dwall, E)
    np.testing.assert_allclose((H.T @ v).reshape(-1, m), u_ref[:, :m], atol=1e-12)


def test_HT_v_cylinder_with_loaded_dofs():
    # spheres inside a cylinder that may translate along x (loaded) and sits on a loaded floor
    x = np.array([[0.0, 0.0, 1.0], [1.2, 0.0, 1.0], [-0.6, 1.04, 1.0], [0.3, 0.3, 2.8]])
    rad = np.array([1.0, 0.95, 1.0, 0.9])
    cyl = Cylinder([0, 0, 0], [0, 0, 1], 2.2, dofs=("loaded", "fixed", "fixed"), mass=2.0)
    floor = Wall([0, 0, 0], [0, 0, 1], dofs=("fixed", "fixed", "loaded"), mass=1.0, name="floor")
    net = detect_contacts(x, rad, boundaries=[cyl, floor], tol=0.3)
    assert np.sum(net.pairs[:, 0] == 4) >= 2 and np.sum(net.pairs[:, 0] == 5) >= 3
    rng = np.random.default_rng(2)
    dx, dth, dwall, _ = random_state(net, rng, strain=False)
    H = equilibrium_matrix(net, True)
    v = assemble_v(net, True, dx, dth, dwall)
    u = (H.T @ v).reshape(-1, 3)
    np.testing.assert_allclose(u, relative_velocity(net, dx, dth, dwall), atol=1e-12)
    # the cylinder's normal is the inward radial direction at each particle
    for a in np.flatnonzero(net.pairs[:, 0] == 4):
        p = net.positions[net.pairs[a, 1]]
        radial = np.array([p[0], p[1], 0.0])
        np.testing.assert_allclose(net.normals[a], -radial / np.linalg.norm(radial), atol=1e-14)
        # the cylinder's x translation moves the contact towards/away from the particle
        np.testing.assert_allclose(u[a, 0], net.normals[a] @ (dx[net.pairs[a, 1]] - [dwall[0, 0], 0, 0]),
                                   atol=1e-12)


# ------------------------------------------------------------ rigid motions


def free_cluster(dim: int, seed: int) -> ContactNetwork:
    base = random_network(n=30 if dim == 2 else 27, dim=dim, seed=seed, load="random")
    return base.replace(pairs=base.pairs[~base.is_wall_contact], boundaries=())


@pytest.mark.parametrize("dim", [2, 3])
def test_rigid_motion_of_free_cluster_gives_zero_relative_velocity(dim):
    net = free_cluster(dim, seed=4)
    assert net.n_boundaries == 0 and net.n_contacts > 10
    rng = np.random.default_rng(0)
    V = rng.normal(size=dim)
    Om = rng.normal(size=1 if dim == 2 else 3)
    x = net.positions
    if dim == 2:
        v = V + Om[0] * np.stack([-x[:, 1], x[:, 0]], axis=1)
    else:
        v = V + np.cross(Om, x)
    spins = np.tile(Om, (net.n_particles, 1))
    H1 = equilibrium_matrix(net, friction=True)
    H0 = equilibrium_matrix(net, friction=False)
    v1 = assemble_v(net, True, v, spins)
    v0 = assemble_v(net, False, v)
    scale = np.abs(v).max()
    np.testing.assert_allclose(H1.T @ v1, 0.0, atol=1e-12 * scale)
    np.testing.assert_allclose(H0.T @ v0, 0.0, atol=1e-12 * scale)
    np.testing.assert_allclose(relative_velocity(net, v, spins), 0.0, atol=1e-12 * scale)
    # a non-rigid field is not in the kernel (the test can fail)
    assert np.abs(H0.T @ assemble_v(net, False, rng.normal(size=x.shape))).max() > 1e-3


@pytest.mark.parametrize("dim", [2, 3])
def test_rigid_translation_of_periodic_packing_gives_zero(dim):
    net = make(dict(dim=dim, boundary="periodic"))
    V = np.arange(1.0, dim + 1.0)
    v = assemble_v(net, True, np.tile(V, (net.n_particles, 1)), np.zeros((net.n_particles, 1 if dim == 2 else 3)))
    np.testing.assert_allclose(equilibrium_matrix(net, True).T @ v, 0.0, atol=1e-12)


# ----------------------------------------------------- finite differences


def gaps_and_points(net: ContactNetwork, eps: float, dx, dth, dwall, E):
    """Gaps and material-point separation after moving the bodies by eps * (dx, dth, dwall, E).

    Positions deform affinely with the cell, x' = (I + eps E) x + eps dx (E = 0 without cell strain);
    rigid particles rotate by the exact rotation of eps * dth; walls translate by eps * dwall.
    """
    d, n_p = net.dim, net.n_particles
    A = np.eye(d) + (0.0 if E is None else eps * E)
    x = net.positions @ A.T + eps * dx
    S = image_offsets(net) @ A.T
    i, j = net.pairs[:, 0], net.pairs[:, 1]
    pp = i < n_p
    # contact point and lever arms in the reference configuration, from the centres only
    b0 = np.zeros((net.n_contacts, d))
    b0[pp] = net.positions[j[pp]] + image_offsets(net)[pp] - net.positions[i[pp]]
    n0 = np.zeros_like(b0)
    g0 = np.zeros(net.n_contacts)
    n0[pp] = b0[pp] / np.linalg.norm(b0[pp], axis=1)[:, None]
    g0[pp] = np.linalg.norm(b0[pp], axis=1) - net.radii[i[pp]] - net.radii[j[pp]]
    for a in np.flatnonzero(~pp):
        w = net.boundaries[i[a] - n_p]
        if isinstance(w, Wall):
            n0[a] = w.normal
            g0[a] = (net.positions[j[a]] - w.point) @ w.normal - net.radii[j[a]]
        else:
            rel = net.positions[j[a]] - w.point
            rad = rel - (rel @ w.axis) * w.axis
            n0[a] = -rad / np.linalg.norm(rad)
            g0[a] = w.radius - np.linalg.norm(rad) - net.radii[j[a]]
    l_j = -(net.radii[j] + 0.5 * g0)[:, None] * n0
    l_i = b0 + l_j
    gap = np.empty(net.n_contacts)
    sep = np.empty((net.n_contacts, d))
    for a in range(net.n_contacts):
        pj = x[j[a]] + S[a] + rotation(eps * dth[j[a]]) @ l_j[a]
        if pp[a]:
            bb = x[j[a]] + S[a] - x[i[a]]
            gap[a] = np.linalg.norm(bb) - net.radii[i[a]] - net.radii[j[a]]
            pi = x[i[a]] + rotation(eps * dth[i[a]]) @ l_i[a]
        else:
            w = net.boundaries[i[a] - n_p]
            p_w = w.point + eps * dwall[i[a] - n_p]
            if isinstance(w, Wall):
                gap[a] = (x[j[a]] - p_w) @ w.normal - net.radii[j[a]]
            else:
                rel = x[j[a]] - p_w
                gap[a] = w.radius - np.linalg.norm(rel - (rel @ w.axis) * w.axis) - net.radii[j[a]]
            # the wall's material point at the contact translates with the wall
            pi = net.positions[j[a]] + l_j[a] + eps * dwall[i[a] - n_p]
        sep[a] = pj - pi
    return gap, sep, n0


@pytest.mark.parametrize(
    "params",
    [
        pytest.param(dict(dim=2, boundary="walls"), id="2d-walls"),
        pytest.param(dict(dim=3, boundary="walls"), id="3d-walls"),
        pytest.param(dict(dim=2, boundary="periodic"), id="2d-periodic"),
        pytest.param(dict(dim=3, boundary="periodic"), id="3d-periodic"),
    ],
)
def test_H_matches_finite_difference_virtual_work(params):
    net = make(params, seed=8)
    rng = np.random.default_rng(21)
    dx, dth, dwall, E = random_state(net, rng, strain=net.cell is not None)
    eps = 1e-5
    gp, sp_, n0 = gaps_and_points(net, eps, dx, dth, dwall, E)
    gm, sm, _ = gaps_and_points(net, -eps, dx, dth, dwall, E)
    g0, s0, _ = gaps_and_points(net, 0.0, dx, dth, dwall, E)
    np.testing.assert_allclose(g0, net.gaps, atol=1e-12)
    np.testing.assert_allclose(s0, 0.0, atol=1e-12)  # both material points start at the contact point
    dgap = (gp - gm) / (2 * eps)
    dsep = (sp_ - sm) / (2 * eps)
    dtan = np.einsum("akl,al->ak", tangents(n0), dsep)
    d = net.dim
    for friction in (False, True):
        H = equilibrium_matrix(net, friction)
        v = assemble_v(net, friction, dx, dth if friction else None, dwall, E)
        u = (H.T @ v).reshape(net.n_contacts, d if friction else 1)
        # first order: the gap grows at u_n, the contact points slide at u_t
        np.testing.assert_allclose(u[:, 0], dgap, atol=1e-7)
        if friction:
            np.testing.assert_allclose(u[:, 1:], dtan, atol=1e-7)
    # the virtual work of any reaction r along dq is r . (H^T dq): the duality of power
    r = rng.normal(size=(net.n_contacts, d))
    H = equilibrium_matrix(net, True)
    v = assemble_v(net, True, dx, dth, dwall, E)
    work = np.sum(r[:, 0] * dgap + np.sum(r[:, 1:] * dtan, axis=1))
    np.testing.assert_allclose(v @ (H @ r.ravel()), work, rtol=1e-7)


def test_H_finite_difference_cylinder():
    x = np.array([[0.0, 0.0, 1.0], [1.2, 0.0, 1.0], [-0.6, 1.04, 1.0], [0.3, 0.3, 2.8]])
    rad = np.array([1.0, 0.95, 1.0, 0.9])
    cyl = Cylinder([0, 0, 0], [0, 0, 1], 2.2, dofs=("loaded", "loaded", "fixed"), mass=2.0)
    floor = Wall([0, 0, 0], [0, 0, 1], dofs=("fixed", "fixed", "loaded"), mass=1.0, name="floor")
    net = detect_contacts(x, rad, boundaries=[cyl, floor], tol=0.3)
    rng = np.random.default_rng(9)
    dx, dth, dwall, _ = random_state(net, rng, strain=False)
    eps = 1e-5
    gp, sp_, n0 = gaps_and_points(net, eps, dx, dth, dwall, None)
    gm, sm, _ = gaps_and_points(net, -eps, dx, dth, dwall, None)
    u = (equilibrium_matrix(net, True).T @ assemble_v(net, True, dx, dth, dwall)).reshape(-1, 3)
    np.testing.assert_allclose(u[:, 0], (gp - gm) / (2 * eps), atol=1e-7)
    np.testing.assert_allclose(u[:, 1:], np.einsum("akl,al->ak", tangents(n0), (sp_ - sm) / (2 * eps)), atol=1e-7)


# ------------------------------------------------------------ periodic cell


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("friction", [False, True])
def test_cell_rows_give_V_times_love_weber_stress(dim, friction):
    net = make(dict(dim=dim, boundary="periodic"), seed=6)
    V = float(np.prod(net.cell.hi - net.cell.lo))
    m = dim if friction else 1
    rng = np.random.default_rng(1)
    r = rng.uniform(0.1, 1.0, size=(net.n_contacts, m))
    # independent Love-Weber: f = r_n n + r_t t on j, b = x_j + s L - x_i
    n = net.normals
    basis = np.concatenate([n[:, None, :], tangents(n)], axis=1)[:, :m]
    f = np.einsum("akl,ak->al", basis, r)
    b = net.positions[net.pairs[:, 1]] + net.shifts * (net.cell.hi - net.cell.lo) - net.positions[net.pairs[:, 0]]
    sigma = sum(np.outer(f[a], b[a]) for a in range(net.n_contacts)) / V
    sym = 0.5 * (sigma + sigma.T)
    H = equilibrium_matrix(net, friction)
    dofs = dof_map(net, friction)
    rows = np.flatnonzero(dofs.kind == 2)
    comps = net.cell.strain_components()
    assert len(comps) == dim * (dim + 1) // 2
    Hr = H @ r.ravel()
    np.testing.assert_allclose(Hr[rows], [V * sym[al, be] for al, be in comps], rtol=1e-12, atol=1e-12)
    # the frictional stress is not symmetric by itself: the rows see its symmetric part only
    if friction:
        assert np.abs(sigma - sigma.T).max() > 1e-6
    # the stress module computes the same stress (one implementation of the Love-Weber sum)
    np.testing.assert_allclose(stress_tensor(net, r, volume="cell"), sym, rtol=1e-12, atol=1e-12)
    # and the load -V sym(sigma_0) cancels them when sigma_0 is that stress
    loaded = net.replace(cell=PeriodicCell(net.cell.lo, net.cell.hi, net.cell.periodic, stress=sigma))
    F = load_vector(loaded, friction)
    np.testing.assert_allclose((equilibrium_matrix(loaded, friction) @ r.ravel() + F)[rows], 0.0, atol=1e-11)


@pytest.mark.parametrize("dim", [2, 3])
def test_homogeneous_strain_rate_gives_affine_relative_velocity(dim):
    net = make(dict(dim=dim, boundary="periodic"), seed=2)
    rng = np.random.default_rng(3)
    A = rng.normal(size=(dim, dim))
    E = 0.5 * (A + A.T)
    L = net.cell.hi - net.cell.lo
    b = net.positions[net.pairs[:, 1]] + net.shifts * L - net.positions[net.pairs[:, 0]]
    n = net.normals
    basis = np.concatenate([n[:, None, :], tangents(n)], axis=1)
    u_aff = np.einsum("akl,al->ak", basis, b @ E.T)  # u = basis . (E b)
    for friction in (False, True):
        m = dim if friction else 1
        H = equilibrium_matrix(net, friction)
        dofs = dof_map(net, friction)
        v = np.zeros(dofs.n_dof)
        rows = np.flatnonzero(dofs.kind == 2)
        # engineering shear convention (assembly.py): the coordinate of (a, b), a < b, is 2 E_ab
        for r_, (al, be) in zip(rows, net.cell.strain_components()):
            v[r_] = E[al, be] if al == be else 2.0 * E[al, be]
        np.testing.assert_allclose((H.T @ v).reshape(-1, m), u_aff[:, :m], atol=1e-12)
    # a pure shear coordinate gamma = 1 on (0, 1) is E_01 = E_10 = 1/2
    H = equilibrium_matrix(net, False)
    dofs = dof_map(net, False)
    v = np.zeros(dofs.n_dof)
    comps = net.cell.strain_components()
    v[np.flatnonzero(dofs.kind == 2)[comps.index((0, 1))]] = 1.0
    Es = np.zeros((dim, dim))
    Es[0, 1] = Es[1, 0] = 0.5
    np.testing.assert_allclose(H.T @ v, np.einsum("ak,ak->a", n, b @ Es.T), atol=1e-12)
    # the affine field seen through particle velocities: contacts inside the cell move as E b, those across
    # the boundary do not unless the cell strains too, which the cell DOFs supply
    v_aff = net.positions @ E.T
    u_part = relative_velocity(net, v_aff)[:, 0]
    inside = ~np.any(net.shifts != 0, axis=1)
    assert inside.any() and (~inside).any()
    np.testing.assert_allclose(u_part[inside], u_aff[inside, 0], atol=1e-12)
    assert np.abs(u_part[~inside] - u_aff[~inside, 0]).max() > 1e-3


def test_cell_without_stress_has_no_strain_dofs_and_stress_load():
    net = make(dict(dim=2, boundary="periodic"))
    fixed = net.replace(cell=PeriodicCell(net.cell.lo, net.cell.hi, net.cell.periodic))
    assert dof_map(fixed).n_dof == 2 * net.n_particles
    sig = np.array([[2.0, 0.3], [0.3, 1.0]])
    loaded = net.replace(cell=PeriodicCell(net.cell.lo, net.cell.hi, net.cell.periodic, stress=sig))
    dofs = dof_map(loaded)
    F = load_vector(loaded)
    V = loaded.cell.volume
    np.testing.assert_allclose(F[dofs.kind == 2], [-V * 2.0, -V * 0.3, -V * 1.0])
    with pytest.raises(NetworkError, match="no inertia"):
        mass_vector(loaded)


# ------------------------------------------------------- F, M, W, residuals


def test_load_vector_mass_vector_and_dof_map_order():
    net = random_network(n=9, dim=2, seed=1, load="gravity")
    dofs = dof_map(net, True)
    n_p = net.n_particles
    # documented order: per particle (x, y, theta), then loaded boundary DOFs
    assert dofs.n_dof == 3 * n_p + 1
    np.testing.assert_array_equal(dofs.particle_translation, np.arange(3 * n_p).reshape(n_p, 3)[:, :2])
    assert dofs.body[-1] == n_p + 3 and dofs.component[-1] == 1 and dofs.kind[-1] == 0
    assert dofs.label(2) == "body 0 rotation 0"
    np.testing.assert_allclose(dofs.scale[2::3][:n_p], net.radii)
    F = load_vector(net, True)
    np.testing.assert_allclose(F[dofs.particle_translation[:, 1]], -net.masses)
    np.testing.assert_allclose(F[dofs.particle_translation[:, 0]], 0.0)
    M = mass_vector(net, True)
    np.testing.assert_allclose(M[dofs.particle_rotation[:, 0]], net.inertia)
    assert M[-1] == net.boundaries[3].mass


@pytest.mark.parametrize("friction", [False, True])
def test_delassus_is_HT_Minv_H(friction):
    net = random_network(n=16, dim=2, seed=5, load="random")
    H = equilibrium_matrix(net, friction).toarray()
    M = mass_vector(net, friction)
    W = delassus(net, friction)
    assert sp.issparse(W)
    np.testing.assert_allclose(W.toarray(), H.T @ np.diag(1.0 / M) @ H, atol=1e-12)
    assert np.linalg.eigvalsh(W.toarray()).min() > -1e-10


def test_body_residuals_of_consistent_load_vanish():
    net = random_network(n=16, dim=3, seed=2, mu=0.5, load="consistent", friction_load=True)
    r0 = np.asarray(net.meta["r0"])
    res = body_residuals(net, r0)
    assert np.abs(res).max() < 1e-12
    # perturbing one contact force breaks equilibrium of its bodies only
    r1 = r0.copy()
    r1[0, 0] += 1.0
    res1 = body_residuals(net, r1)
    dofs = dof_map(net, True)
    moved = set(dofs.body[np.abs(res1) > 1e-9].tolist())
    assert moved <= set(net.pairs[0].tolist()) and len(moved) >= 1


# --------------------------------------------------------------- hypothesis


@settings(max_examples=25, deadline=None, database=None)
@given(seed=st.integers(0, 10_000), dim=st.sampled_from([2, 3]), periodic=st.booleans(), friction=st.booleans())
def test_property_HT_v_equals_direct_relative_velocity(seed, dim, periodic, friction):
    net = random_network(n=9 if dim == 2 else 27, dim=dim, seed=seed, load="random",
                         boundary="periodic" if periodic else "walls")
    rng = np.random.default_rng(seed)
    dx, dth, dwall, E = random_state(net, rng, strain=net.cell is not None)
    m = dim if friction else 1
    v = assemble_v(net, friction, dx, dth if friction else None, dwall, E)
    u = (equilibrium_matrix(net, friction).T @ v).reshape(-1, m)
    ref = direct_relative_velocity(net, dx, dth if friction else np.zeros_like(dth), dwall, E)
    np.testing.assert_allclose(u, ref[:, :m], atol=1e-11)


unit_vectors = st.integers(2, 3).flatmap(
    lambda d: st.lists(st.floats(-1.0, 1.0, allow_nan=False), min_size=d, max_size=d)
    .filter(lambda v: np.linalg.norm(v) > 1e-3)
    .map(lambda v: np.asarray(v) / np.linalg.norm(v))
)


@settings(max_examples=100, deadline=None, database=None)
@given(n=unit_vectors)
def test_property_local_basis_orthonormal_right_handed(n):
    from contactopt.frames import local_basis

    B = local_basis(n[None, :])[0]
    d = n.size
    np.testing.assert_array_equal(B[0], n)
    np.testing.assert_allclose(B @ B.T, np.eye(d), atol=1e-12)
    assert np.linalg.det(B) == pytest.approx(1.0, abs=1e-12)
    if d == 2:
        np.testing.assert_allclose(B[1], [-n[1], n[0]], atol=0)  # n turned by +90 degrees
    else:
        e = np.zeros(3)
        e[np.argmin(np.abs(n))] = 1.0
        assert abs(B[1] @ e) < 1e-12  # t1 = unit(n x e) is orthogonal to the least-aligned axis
        np.testing.assert_allclose(B[2], np.cross(n, B[1]), atol=1e-15)


def test_edge_cases_without_contacts_or_periodic_directions():
    x = np.array([[0.5, 0.5], [1.5, 0.5]])
    # a cell exported with no periodic direction: a stress on it has no strain DOF to act on
    boxed = ContactNetwork(x, [0.5, 0.5], [[0, 1]], cell=PeriodicCell([0, 0], [3, 3], [False, False], stress=np.eye(2)))
    assert equilibrium_matrix(boxed).shape == (4, 1)
    np.testing.assert_array_equal(load_vector(boxed), 0.0)
    free = ContactNetwork(x, [0.5, 0.5])
    assert equilibrium_matrix(free, True).shape == (6, 0)
    assert delassus(free).shape == (0, 0)
    assert relative_velocity(free, np.zeros((2, 2))).shape == (0, 2)
    empty_cell = ContactNetwork(x, [0.5, 0.5], cell=PeriodicCell([0, 0], [3, 3], [True, True]))
    np.testing.assert_array_equal(stress_tensor(empty_cell, np.zeros((0, 2)), volume="cell"), np.zeros((2, 2)))


def test_velocity_vector_reproduces_the_relative_velocities():
    # H^T v with v = velocity_vector equals the direct relative velocities, a loaded wall's velocity included
    from contactopt.assembly import relative_velocity, velocity_vector

    rng = np.random.default_rng(4)
    lid = Wall([0.0, 2.0], [0.0, -1.0], dofs=("fixed", "loaded"), load=[0.0, -1.0], velocity=[0.0, -0.3],
               mass=2.0, name="lid")
    net = ContactNetwork([[0.0, 1.0]], [1.0], [[1, 0], [2, 0]], boundaries=[Wall([0.0, 0.0], [0.0, 1.0]), lid],
                         velocities=rng.normal(size=(1, 2)), spins=rng.normal(size=(1, 1)))
    for friction in (False, True):
        u = equilibrium_matrix(net, friction).T @ velocity_vector(net, friction)
        ref = relative_velocity(net, net.velocities, net.spins if friction else None,
                                boundary_velocities=[[0.0, 0.0], [0.0, -0.3]])
        np.testing.assert_allclose(u.reshape(net.n_contacts, -1), ref[:, : (2 if friction else 1)], atol=1e-14)
