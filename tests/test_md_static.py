"""Packings relaxed to rest: exported forces are in equilibrium; comparison with minimum-compliance forces."""

import math
from dataclasses import replace

import numpy as np
import pytest

import contactopt
from contactopt.assembly import body_residuals, dof_map, equilibrium_matrix
from contactopt.distribution import fit_exponential_tail, force_sample
from contactopt.md.contact_law import ContactLaw
from contactopt.md.export import to_network
from contactopt.md.protocols import BiaxialCompression, UniaxialCompression, generate
from contactopt.md.simulation import new_state, run
from contactopt.structure import coordination, force_carrying


@pytest.fixture(scope="module")
def biaxial():
    return generate(BiaxialCompression(n=60), seed=2, progress_every=0)


def test_biaxial_reaches_rest_and_exports_equilibrium(biaxial):
    res = biaxial
    assert res.status == "static", res.check.describe()
    assert res.check.met and res.check.ke_met and res.check.force_met
    net = res.network
    assert net.forces is not None and net.forces.shape == (net.n_contacts, 2)
    mean_n = float(np.mean(net.forces[:, 0]))
    assert np.all(net.forces[:, 0] > -1e-6 * mean_n)
    # every body, loaded walls included, is balanced by the exported forces
    resid = body_residuals(net, net.forces)
    assert np.max(np.abs(resid)) / mean_n < 5e-3
    # frictional law respected, frictionless walls carry no tangential force
    assert np.all(np.abs(net.forces[:, 1]) <= net.mu * net.forces[:, 0] + 1e-9 * mean_n)
    wall = net.is_wall_contact
    assert np.all(net.forces[wall, 1] == 0.0)
    kinds = {b.name: b.dofs for b in net.boundaries}
    assert kinds["y+"] == ("fixed", "loaded") and kinds["x+"] == ("loaded", "fixed")
    assert kinds["x-"] == ("fixed", "fixed")
    top = [b for b in net.boundaries if b.name == "y+"][0]
    assert top.load[1] == pytest.approx(-res.state.wall_load[3])


def test_uniaxial_cylinder_reaches_rest():
    res = generate(UniaxialCompression(n=60, mu=0.1, width_diameters=4.0, inertial=0.1), seed=4,
                   progress_every=0)
    assert res.status == "static", res.check.describe()
    net = res.network
    names = [b.name for b in net.boundaries]
    assert names == ["z-", "z+", "cylinder"]
    cyl = net.pairs[:, 0] == net.n_particles + 2
    assert np.any(cyl)  # spheres press on the cylinder wall
    mean_n = float(np.mean(net.forces[:, 0]))
    assert np.max(np.abs(body_residuals(net, net.forces))) / mean_n < 5e-3
    lid = net.boundaries[1]
    assert lid.dofs[2] == "loaded" and lid.load[2] < 0


def test_uniaxial_width_scales_as_cube_root_of_n():
    assert UniaxialCompression().width() == 20.0  # 20 mean diameters at the paper's n = 4000
    assert UniaxialCompression(n=100).width() == pytest.approx(20.0 * (100 / 4000) ** (1 / 3))
    # the command line builds its protocol by replace(): the width follows the new n
    assert replace(UniaxialCompression(), n=500).width() == pytest.approx(10.0)
    assert UniaxialCompression(n=100, width_diameters=4.0).width() == 4.0


def test_uniaxial_small_n_is_several_layers_deep():
    res = generate(UniaxialCompression(n=100, inertial=0.05, ke_tol=1e-4, force_tol=1e-2), seed=0, progress_every=0)
    assert res.status == "static", res.check.describe()
    assert res.warnings == [] and res.check.warning == ""
    net = res.network
    assert net.meta["cylinder_width_diameters"] == pytest.approx(5.85, abs=0.01)
    d = 2.0 * float(net.radii.mean())
    assert np.ptp(net.positions[:, 2]) > 2.5 * d  # centres span more than 2.5 diameters: 3 layers or more
    z = coordination(net, force_carrying(net))
    assert z["z"] > 2.5 and z["n_contacts_pp"] > z["n_contacts_wall"]


def test_sub_monolayer_is_static_with_a_warning():
    # the old default: 30 spheres in a cylinder 20 diameters wide make no force network
    with pytest.warns(UserWarning, match="static state: no force network: 0 particle-particle contact"):
        res = generate(UniaxialCompression(n=30, width_diameters=20.0, inertial=0.1), seed=0, progress_every=0)
    assert res.status == "static" and res.check.met
    assert res.check.n_contacts == 0 and res.check.n_wall_contacts > 0 and res.check.z == 0.0
    assert len(res.warnings) == 1 and "WARNING: no force network" in res.check.describe()
    assert "WARNING: no force network" in res.network.meta["static_check"]
    # the statistics of its forces say so too
    smp = force_sample(res.network)
    assert smp.z_force_carrying == 0.0 and "no load-bearing network" in smp.warnings[0]
    with pytest.warns(UserWarning) as caught:
        tail = fit_exponential_tail(smp, n_boot=10)
    assert [str(w.message) for w in caught] == [f"exponential_tail fit: {w}" for w in tail.warnings]
    assert "no load-bearing network" in tail.warnings[0] and "(fewer than 50)" in tail.warnings[1]


@pytest.mark.parametrize("dim", [2, 3])
def test_the_kinetic_energy_counts_particles_held_by_d_contacts(dim):
    """A row of three pressed particles: the middle one has two contacts, the ends one each. Spun about
    the row, the middle sphere keeps its contact points in place (a free mode that changes no force) and
    is left out in 3D; a disk with two contacts has no such motion and counts in 2D."""
    from contactopt.md.equilibrium import static_check
    from contactopt.md.forces import evaluate

    R = 1e-3
    x = np.zeros((3, dim))
    x[:, 0] = [0.0, 1.99 * R, 3.98 * R]
    st = new_state(x, np.full(3, R), law_pp=ContactLaw("linear", 1e4, 0.2, 0.4), kernel="numpy")
    evaluate(st)  # at rest: only the normal springs are loaded
    st.w[1, 0] = 10.0  # 2D: the spin of the disk; 3D: the spin about the row
    check = static_check(st)
    assert check.n_contacts == 2
    if dim == 3:
        assert check.ke_ratio == 0.0
    else:
        e_el = 2 * 0.5 * 1e4 * (0.01 * R) ** 2
        assert check.ke_ratio == pytest.approx(0.5 * st.inertia[1] * 100.0 / e_el, rel=1e-9)
        assert not check.ke_met


def triangular_lattice(n_side: int, strain: tuple[float, float]):
    """Equal disks on a periodic triangular lattice, compressed affinely by ``strain`` (eps_x, eps_y)."""
    R = 1e-3
    a = 2 * R
    i, j = np.meshgrid(np.arange(n_side), np.arange(n_side), indexing="xy")
    x = np.column_stack([(i + 0.5 * (j % 2)).ravel() * a, j.ravel() * a * math.sqrt(3) / 2])
    L = np.array([n_side * a, n_side * a * math.sqrt(3) / 2])
    f = 1.0 - np.asarray(strain)
    return x * f, np.full(x.shape[0], R), L * f


def test_affine_lattice_matches_min_compliance():
    k_n = 1e4
    x, radii, L = triangular_lattice(6, (2e-3, 5e-4))
    law = ContactLaw("linear", k_n, 0.3, mu=0.0, tangential="none")
    st = new_state(x, radii, law_pp=law, box=(np.zeros(2), L), periodic=(True, True))
    run(st, 200, progress_every=0)  # stays at rest: the affine state is balanced
    net = to_network(st)
    r_md = net.forces[:, 0]
    assert np.ptp(r_md) > 0.1 * r_md.mean()  # the anisotropic strain makes unequal forces
    res = contactopt.solve_static(net, formulation="min_compliance", method="clarabel", friction=False,
                                  options={"stiffness": k_n})
    assert np.allclose(res.r[:, 0], r_md, rtol=1e-4, atol=1e-6 * r_md.mean())


def test_disordered_packing_differs_by_a_self_stress(biaxial):
    net = biaxial.network
    k_n = biaxial.state.law_pp.k_n
    res = contactopt.solve_static(net, formulation="min_compliance", method="clarabel", friction=True,
                                  options={"stiffness": k_n})
    assert res.status == "solved"
    diff = (net.forces - res.r).ravel()
    # split the difference with an SVD of the scaled H (computed here, not by contactopt): its component in
    # the row space of H is what unbalances bodies, its component in the null space is a self-stress
    dofs = dof_map(net, friction=True)
    Hs = equilibrium_matrix(net, friction=True).toarray() / dofs.scale[:, None]
    _, sv, vt = np.linalg.svd(Hs)
    rank = int(np.sum(sv > sv[0] * max(Hs.shape) * np.finfo(float).eps))
    assert rank < Hs.shape[1]  # hyperstatic: a self-stress space exists
    row = vt[:rank].T @ (vt[:rank] @ diff)
    self_stress = diff - row
    size = np.linalg.norm(net.forces)
    # not the same forces: they differ by a self-stress of more than 1 % of the forces ...
    assert np.linalg.norm(self_stress) > 1e-2 * size
    # ... and the difference is that self-stress, up to the MD's residual (the rest is < 1 % of it)
    assert np.linalg.norm(row) < 1e-2 * np.linalg.norm(self_stress)
