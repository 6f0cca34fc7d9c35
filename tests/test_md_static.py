"""Packings relaxed to rest: exported forces are in equilibrium; comparison with minimum-compliance forces."""

import math

import numpy as np
import pytest

import contactopt
from contactopt.assembly import body_residuals, dof_map, equilibrium_matrix
from contactopt.md.contact_law import ContactLaw
from contactopt.md.export import to_network
from contactopt.md.protocols import BiaxialCompression, UniaxialCompression, generate
from contactopt.md.simulation import new_state, run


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
