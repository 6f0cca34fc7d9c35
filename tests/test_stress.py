"""Love--Weber stress, invariants, Eq. 8 and the Fig. 9 split (contactopt.stress)."""

from __future__ import annotations

import numpy as np
import pytest

from contactopt.assembly import dof_map, equilibrium_matrix
from contactopt.bodies import Cylinder, Wall
from contactopt.errors import ContactoptError
from contactopt.library import disk_four_walls, random_network
from contactopt.network import ContactNetwork
from contactopt.stress import (
    fabric_split,
    invariants,
    pressure_from_mean_force,
    principal,
    sample_volume,
    shear_contribution,
    stress_state,
    stress_tensor,
)


def box_walls(w: float, h: float) -> list[Wall]:
    return [Wall([0, 0], [0, 1], name="bottom"), Wall([0, h], [0, -1], name="top"),
            Wall([0, 0], [1, 0], name="left"), Wall([w, 0], [-1, 0], name="right")]


def two_disks() -> ContactNetwork:
    """Two unit disks side by side in a 4 x 2 box: N = 2 along x (3 contacts), N = 1 along y (4)."""
    pairs = [[0, 1], [2, 0], [2, 1], [3, 0], [3, 1], [4, 0], [5, 1]]
    forces = [[2.0], [1.0], [1.0], [1.0], [1.0], [2.0], [2.0]]
    return ContactNetwork([[1.0, 1.0], [3.0, 1.0]], [1.0, 1.0], pairs, boundaries=box_walls(4, 2), forces=forces)


def sheared_disk() -> ContactNetwork:
    """One unit disk in a 2 x 2 box with normal 1 and tangential +-0.5 on every wall (in equilibrium)."""
    pairs = [[1, 0], [2, 0], [3, 0], [4, 0]]
    forces = [[1.0, 0.5], [1.0, 0.5], [1.0, -0.5], [1.0, -0.5]]
    return ContactNetwork([[1.0, 1.0]], [1.0], pairs, boundaries=box_walls(2, 2), forces=forces, mu=1.0)


def test_hand_built_two_disks():
    net = two_disks()
    # by hand: sigma_xx = (2*2 + 2*1 + 2*1) / 8, sigma_yy = 4 * (1 * 1) / 8; also the wall
    # tractions: right wall 2 over height 2, top wall 1 + 1 over width 4
    s = stress_tensor(net)
    assert np.allclose(s, [[1.0, 0.0], [0.0, 0.5]])
    st = stress_state(net)
    assert st.volume == pytest.approx(8.0) and st.volume_method == "box"
    assert (st.p, st.q) == pytest.approx((0.75, 0.25))
    assert st.major_angle_deg == pytest.approx(0.0)
    assert stress_tensor(net, volume=16.0) == pytest.approx(s / 2)


def test_hand_built_sheared_disk():
    net = sheared_disk()
    st = stress_state(net)
    # f (x) l with l = n (unit radius): bottom and top give [[0, -.5], [0, 1]], the sides [[1, 0], [-.5, 0]]
    assert np.allclose(st.sigma, [[0.5, -0.25], [-0.25, 0.5]])
    assert st.asymmetry == pytest.approx(0.0, abs=1e-15)
    assert (st.p, st.q) == pytest.approx((0.5, 0.25))
    assert st.major_angle_deg == pytest.approx(-45.0)
    assert np.allclose(st.principal_values, [0.75, 0.25])


def test_isotropic_load_gives_q_zero():
    net = disk_four_walls().with_forces(np.ones((4, 1)))
    st = stress_state(net)
    assert st.q == pytest.approx(0.0, abs=1e-15) and st.p == pytest.approx(0.5)  # 2 x 1 over V = 4
    curve = shear_contribution(net)
    assert np.all(np.isnan(curve.q_below)) and "isotropic" in curve.message
    assert curve.q_over_p == 0.0
    p, q = invariants(np.diag([2.0, 2.0, 2.0]))
    assert (p, q) == (2.0, 0.0)


def test_3d_invariant_is_triaxial_deviator():
    p, q = invariants(np.diag([3.0, 1.0, 1.0]))
    assert p == pytest.approx(5 / 3) and q == pytest.approx(2.0)
    vals, vecs = principal(np.diag([1.0, 3.0, 2.0]))
    assert np.allclose(vals, [3, 2, 1]) and abs(vecs[1, 0]) == pytest.approx(1.0)


def rotation(theta: float, d: int) -> np.ndarray:
    c, s = np.cos(theta), np.sin(theta)
    if d == 2:
        return np.array([[c, -s], [s, c]])
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


@pytest.mark.parametrize("dim,friction", [(2, True), (3, False)])
def test_rigid_rotation_rotates_sigma(dim, friction):
    net = random_network(n=40 if dim == 2 else 27, dim=dim, seed=4, mu=0.5, friction_load=friction)
    r = np.array(net.meta["r0"])
    net = net.with_forces(r)
    Q = rotation(0.7, dim)
    walls = [Wall(Q @ w.point, Q @ w.normal, name=w.name) for w in net.boundaries]
    rot = ContactNetwork(net.positions @ Q.T, net.radii, net.pairs, boundaries=walls, forces=r, mu=net.mu)
    s0, s1 = stress_tensor(net), stress_tensor(rot)
    assert not np.allclose(s0, s1)
    assert np.allclose(s1, Q @ s0 @ Q.T, rtol=1e-10, atol=1e-12)
    assert invariants(s1) == pytest.approx(invariants(s0))


@pytest.mark.parametrize("dim", [2, 3])
def test_cell_rows_of_H_r_are_V_sym_sigma(dim):
    # docs/design.md section 2: the cell rows of H r are V sym(sigma), sigma from this module
    net = random_network(n=49 if dim == 2 else 27, dim=dim, boundary="periodic", seed=2, mu=0.4, friction_load=True)
    net = net.with_forces(np.array(net.meta["r0"]))
    assert np.any(net.shifts) and net.cell.stress is not None
    st = stress_state(net)
    assert st.volume_method == "cell" and st.volume == pytest.approx(np.prod(net.cell.hi - net.cell.lo))
    assert st.asymmetry > 1e-6  # frictional forces: the raw sum has a skew part that the rows do not see
    H = equilibrium_matrix(net, friction=True)
    rows = np.flatnonzero(dof_map(net, friction=True).kind == 2)
    Hr = H @ net.forces.ravel()
    comps = net.cell.strain_components()
    assert len(comps) == rows.size == dim * (dim + 1) // 2
    np.testing.assert_allclose(Hr[rows], [st.volume * st.sigma[a, b] for a, b in comps],
                               rtol=1e-12, atol=1e-12 * st.volume * abs(st.p))
    assert np.array_equal(stress_tensor(net, volume="cell"), st.sigma)
    # the network's loads were built so that the cell's prescribed stress is the stress of r0
    assert np.allclose(st.sigma, net.cell.stress, rtol=1e-10, atol=1e-12)


def test_volumes():
    net = two_disks()
    assert sample_volume(net) == (pytest.approx(8.0), "box")
    hull, method = sample_volume(net, "hull")
    # hull of two unit disks at distance 2: 2*2 rectangle plus one disk, sampled by a 64-gon
    exact = 4.0 + np.pi
    assert method == "hull" and exact * 0.99 < hull < exact
    cyl = ContactNetwork([[0.0, 0.0, 1.0]], [1.0], boundaries=[
        Cylinder([0, 0, 0], [0, 0, 1], 2.0), Wall([0, 0, 0], [0, 0, 1], name="floor"),
        Wall([0, 0, 3], [0, 0, -1], name="lid")])
    assert sample_volume(cyl) == (pytest.approx(np.pi * 4 * 3), "cylinder")
    open_box = ContactNetwork([[1.0, 1.0]], [1.0], boundaries=box_walls(2, 2)[:3])
    with pytest.raises(ContactoptError, match="do not enclose a bounded region"):
        sample_volume(open_box)
    with pytest.raises(ContactoptError, match="unknown volume 'sphere'"):
        sample_volume(net, "sphere")
    with pytest.raises(ContactoptError, match="no periodic cell"):
        sample_volume(net, "cell")


def test_pressure_from_mean_force_eq8():
    net = random_network(n=64, seed=6)
    net = net.with_forces(np.array(net.meta["r0"]))
    chk = pressure_from_mean_force(net)
    assert chk["p_eq8"] == pytest.approx(chk["p"], rel=1e-12)
    lengths = np.linalg.norm(net.branch_vectors, axis=1)
    N = net.normal_forces
    assert chk["lN_correlation"] == pytest.approx(np.mean(lengths * N) / (lengths.mean() * N.mean()) - 1)
    assert chk["paper_form"] == pytest.approx(2 * chk["p_uncorrelated"])
    assert chk["p_uncorrelated"] != chk["p"]


def test_fig9_split_hand_values():
    net = two_disks()  # <N> = 10/7: x = 1.4 (horizontal), 0.7 (vertical)
    curve = shear_contribution(net)
    assert curve.q_over_p == pytest.approx(1 / 3)
    below = curve.at(1.0)
    assert below["n_below"] == 4
    assert below["p_below"] == pytest.approx(1 / 3)
    assert below["q_below"] == pytest.approx(-1 / 3)
    assert below["fabric_below"] == pytest.approx(-4 / 7)
    assert curve.p_below[0] == 0 and curve.q_below[0] == 0
    assert curve.p_below[-1] == pytest.approx(1.0) and curve.q_below[-1] == pytest.approx(1 / 3)
    split = fabric_split(net)
    assert split["n_weak"] == 4 and split["a_weak"] == pytest.approx(-2.0) and split["a_strong"] == pytest.approx(2.0)
    assert split["p_weak_over_p"] + split["p_strong_over_p"] == pytest.approx(1.0)
    assert split["q_weak_over_p"] == pytest.approx(-1 / 3) and split["q_strong_over_p"] == pytest.approx(2 / 3)


def test_fig9_curve_on_a_random_network():
    net = random_network(n=100, seed=1)
    net = net.with_forces(np.array(net.meta["r0"]))
    c = shear_contribution(net)
    assert np.all(np.diff(c.p_below) >= -1e-12)
    assert c.q_below[-1] == pytest.approx(c.q_over_p)
    assert c.fabric_below[-1] == pytest.approx(fabric_split(net)["aniso"])
    assert c.n_below[-1] == net.n_contacts


def test_equal_forces_q_over_p_is_a_step_at_the_mean():
    net = random_network(n=49, seed=8)
    net = net.with_forces(np.ones((net.n_contacts, 1)))
    c = shear_contribution(net)
    st = stress_state(net)
    assert c.q_over_p == pytest.approx(st.q_over_p)
    below = c.xi < 1.0
    assert np.all(c.q_below[below] == 0) and np.all(c.p_below[below] == 0)
    assert c.q_below[-1] == pytest.approx(st.q_over_p) and c.message == ""
    split = fabric_split(net)
    assert split["n_weak"] == 0 and np.isnan(split["aniso_weak"]) and "weak network is empty" in split["message"]


def test_bad_input_messages():
    net = random_network(n=9)
    with pytest.raises(ContactoptError, match="carries no contact forces"):
        stress_tensor(net)
    with pytest.raises(ContactoptError, match="r must be"):
        stress_tensor(net, r=np.ones(net.n_contacts + 1))
    with pytest.raises(ContactoptError, match="volume must be positive"):
        stress_tensor(net, r=np.ones(net.n_contacts), volume=-1.0)
