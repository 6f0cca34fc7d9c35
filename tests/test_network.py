"""ContactNetwork: derived geometry, validation errors (asserted on their text), repair."""

from __future__ import annotations

import re

import numpy as np
import pytest

from contactopt import ContactNetwork, Cylinder, NetworkError, PeriodicCell, Wall
from contactopt.frames import local_basis

# Three unit disks in a row on a floor y = -1: bodies 0, 1, 2 and the floor 3.
X = np.array([[0.0, 0.0], [2.0, 0.0], [4.0, 0.0]])
R = np.ones(3)
PAIRS = [[0, 1], [1, 2], [3, 0], [3, 1], [3, 2]]


def floor() -> Wall:
    return Wall([0.0, -1.0], [0.0, 1.0], name="floor")


def base(**kw) -> ContactNetwork:
    args = dict(positions=X, radii=R, pairs=PAIRS, boundaries=[floor()])
    args.update(kw)
    return ContactNetwork(**args)


def nan_at(shape, index, value=np.nan):
    a = np.ones(shape)
    a[index] = value
    return a


# --------------------------------------------------------------- geometry


def test_geometry_is_derived_from_the_centres():
    x = np.array([[0.0, 0.0], [1.5, 2.0]])  # distance 2.5
    net = ContactNetwork(x, [1.0, 1.2], [[0, 1], [2, 0]], boundaries=[Wall([0, -0.9], [0, 1])])
    np.testing.assert_allclose(net.normals[0], [0.6, 0.8])
    np.testing.assert_allclose(net.gaps, [2.5 - 2.2, 0.9 - 1.0])
    # contact point on the line of centres dividing the overlap equally: c = x_j - (R_j + gap/2) n
    np.testing.assert_allclose(net.points[0], x[1] - (1.2 + 0.15) * np.array([0.6, 0.8]))
    np.testing.assert_allclose(net.points[1], [0.0, -0.95])
    np.testing.assert_allclose(net.normals[1], [0.0, 1.0])
    assert net.is_wall_contact.tolist() == [False, True]
    np.testing.assert_allclose(net.branch_vectors[0], [1.5, 2.0])
    np.testing.assert_allclose(net.branch_vectors[1], [0.0, 0.9])  # (R_j + gap) n: centre to wall
    l_i, l_j = net.lever_arms()
    np.testing.assert_allclose(l_i[0], (1.0 + 0.15) * np.array([0.6, 0.8]))
    np.testing.assert_allclose(l_i[1], 0.0)  # walls do not rotate
    np.testing.assert_allclose(l_j[1], [0.0, -0.95])
    assert net.body_name(2) == "boundary 0 (wall)" and net.body_name(1) == "particle 1 (id 1)"


@pytest.mark.parametrize("dim", [2, 3])
def test_masses_and_inertia_from_density(dim):
    x = np.array([[0.0] * dim, [3.0] + [0.0] * (dim - 1)])
    rad = np.array([0.5, 1.0])
    net = ContactNetwork(x, rad, density=2.0)
    vol = np.pi * rad**2 if dim == 2 else 4.0 / 3.0 * np.pi * rad**3
    np.testing.assert_allclose(net.masses, 2.0 * vol)
    np.testing.assert_allclose(net.inertia, (0.5 if dim == 2 else 0.4) * net.masses * rad**2)
    assert net.spins.shape == (2, 1 if dim == 2 else 3)


def test_periodic_geometry_uses_the_minimum_image():
    cell = PeriodicCell([0.0, 0.0], [10.0, 10.0], [True, False])
    net = ContactNetwork([[0.5, 5.0], [9.3, 5.0]], [0.6, 0.6], [[0, 1]], cell=cell)
    assert net.shifts.tolist() == [[-1, 0]]
    np.testing.assert_allclose(net.normals, [[-1.0, 0.0]])
    np.testing.assert_allclose(net.gaps, [1.2 - 1.2], atol=1e-12)
    np.testing.assert_allclose(net.branch_vectors, [[-1.2, 0.0]], atol=1e-12)
    # the contact point lies between i and j's image, near i
    np.testing.assert_allclose(net.points, [[-0.1, 5.0]], atol=1e-12)


def test_arrays_are_read_only_and_do_not_alias_the_inputs():
    x = X.copy()
    nrm = np.array([[1.0, 0.0], [1.0, 0.0], [0, 1.0], [0, 1.0], [0, 1.0]])
    net = base(positions=x, normals=nrm)
    x[0, 0] = 5.0  # the caller may keep using its arrays
    nrm[0, 0] = 3.0
    assert net.positions[0, 0] == 0.0 and net.normals[0, 0] == 1.0
    with pytest.raises(ValueError, match="read-only"):
        net.positions[0, 0] = 1.0


def test_replace_recomputes_geometry_and_helpers():
    net = base(forces=np.ones((5, 2)))
    moved = net.replace(positions=X + [[0.0, 0.0], [0.1, 0.0], [0.0, 0.0]])
    np.testing.assert_allclose(moved.gaps[:2], [0.1, -0.1])
    np.testing.assert_allclose(moved.forces, net.forces)
    sub = net.subset_contacts([0, 2])
    assert sub.pairs.tolist() == [[0, 1], [3, 0]] and sub.forces.shape == (2, 2)
    g = net.with_gravity([0.0, -9.81])
    np.testing.assert_allclose(g.loads[:, 1], -9.81 * net.masses)
    assert base().with_forces(np.arange(5.0)).forces.tolist() == [[a, 0.0] for a in range(5)]
    with pytest.raises(NetworkError, match=r"this network carries no contact forces"):
        _ = base().normal_forces


# ------------------------------------------------------- validation errors

NONFINITE = [
    ("positions", lambda: dict(positions=nan_at((3, 2), (1, 0))),
     r"positions: 1 NaN/inf value\(s\), first at index \(1, 0\) \(value nan\); every entry must be finite"),
    ("positions inf", lambda: dict(positions=np.where([[0, 0], [0, 0], [0, 1]], np.inf, X)),
     r"positions: 1 NaN/inf value\(s\), first at index \(2, 1\) \(value inf\)"),
    ("radii", lambda: dict(radii=[1.0, np.nan, 1.0]), r"radii: 1 NaN/inf value\(s\), first at index \(1,\)"),
    ("masses", lambda: dict(masses=[1.0, 1.0, np.inf]), r"masses: 1 NaN/inf value\(s\), first at index \(2,\)"),
    ("inertia", lambda: dict(inertia=[np.nan, 1.0, 1.0]), r"inertia: 1 NaN/inf value\(s\)"),
    ("velocities", lambda: dict(velocities=nan_at((3, 2), (0, 1))), r"velocities: 1 NaN/inf value\(s\)"),
    ("spins", lambda: dict(spins=nan_at((3, 1), (2, 0), -np.inf)), r"spins: 1 NaN/inf value\(s\)"),
    ("loads", lambda: dict(loads=nan_at((3, 2), (1, 1), np.inf)), r"loads: 1 NaN/inf value\(s\), first at index \(1, 1\)"),
    ("torques", lambda: dict(torques=nan_at((3, 1), (0, 0))), r"torques: 1 NaN/inf value\(s\)"),
    ("normals", lambda: dict(normals=nan_at((5, 2), (3, 0))), r"normals: 1 NaN/inf value\(s\), first at index \(3, 0\)"),
    ("points", lambda: dict(points=nan_at((5, 2), (4, 1))), r"points: 1 NaN/inf value\(s\)"),
    ("gaps", lambda: dict(gaps=[0, 0, np.nan, 0, 0]), r"gaps: 1 NaN/inf value\(s\), first at index \(2,\)"),
    ("forces", lambda: dict(forces=nan_at((5, 2), (0, 1))), r"forces: 1 NaN/inf value\(s\), first at index \(0, 1\)"),
    ("mu array", lambda: dict(mu=[0.1, np.nan, 0, 0, 0]), r"mu: 1 NaN/inf value\(s\)"),
    ("mu scalar", lambda: dict(mu=np.inf), r"mu: contact 0 has friction coefficient inf; expected >= 0"),
    ("ids", lambda: dict(ids=[0.0, np.nan, 2.0]), r"ids: 1 NaN/inf value\(s\), first at index \(1,\)"),
    ("pairs", lambda: dict(pairs=[[0, np.nan]]), r"pairs: body indices must be integers"),
    ("density", lambda: dict(density=np.nan), r"density: must be positive and finite, got nan"),
    ("cell lo", lambda: dict(pairs=None, boundaries=[], cell=PeriodicCell([np.nan, 0], [9, 9], [True, True])),
     r"cell.lo: 1 NaN/inf value\(s\)"),
    ("cell stress", lambda: dict(cell=PeriodicCell([0, 0], [9, 9], [True, True], stress=[[1, np.inf], [0, 1]])),
     r"cell.stress: 1 NaN/inf value\(s\), first at index \(0, 1\)"),
    ("wall point", lambda: dict(boundaries=[Wall([0, np.nan], [0, 1], name="floor")]),
     r"floor.point: contains NaN or inf: \[0.0, nan\]"),
    ("wall load", lambda: dict(boundaries=[Wall([0, -1], [0, 1], dofs="loaded", mass=1.0, load=[0, np.inf],
                                               name="floor")]), r"floor.load: contains NaN or inf"),
    ("wall velocity", lambda: dict(boundaries=[Wall([0, -1], [0, 1], velocity=[np.nan, 0], name="floor")]),
     r"floor.velocity: contains NaN or inf"),
    ("cylinder radius", lambda: dict(boundaries=[Cylinder([0, 0, 0], [0, 0, 1], np.nan)]),
     r"cylinder.radius: must be positive and finite, got nan"),
]


@pytest.mark.parametrize("label,kw,msg", NONFINITE, ids=[c[0] for c in NONFINITE])
def test_nonfinite_values_are_rejected(label, kw, msg):
    with pytest.raises(NetworkError, match=msg):
        base(**kw())


NONPOSITIVE = [
    ("radius 0", dict(radii=[1.0, 0.0, 1.0]), r"radii: particle 1 has radius 0.0; radii must be > 0 \(1 bad value\(s\)\)"),
    ("radius <0", dict(radii=[-1.0, -2.0, 1.0]), r"radii: particle 0 has radius -1.0; radii must be > 0 \(2 bad"),
    ("mass 0", dict(masses=[1.0, 1.0, 0.0]), r"masses: particle 2 has mass 0.0; masses must be > 0"),
    ("mass <0", dict(masses=[-3.0, 1.0, 1.0]), r"masses: particle 0 has mass -3.0; masses must be > 0"),
    ("density", dict(density=-1.0), r"density: must be positive and finite, got -1.0"),
    ("inertia", dict(inertia=[1.0, 0.0, 1.0]), r"inertia: particle 1 has 0.0; must be > 0"),
    ("mu", dict(mu=[0.0, -0.1, 0.0, 0.0, 0.0]), r"mu: contact 1 has friction coefficient -0.1; expected >= 0"),
]


@pytest.mark.parametrize("label,kw,msg", NONPOSITIVE, ids=[c[0] for c in NONPOSITIVE])
def test_nonpositive_radius_mass_and_friction_are_rejected(label, kw, msg):
    with pytest.raises(NetworkError, match=msg):
        base(**kw)


@pytest.mark.parametrize("mass,got", [(0.0, "0.0"), (np.inf, "inf"), (-1.0, "-1.0")])
def test_loaded_boundary_dof_needs_a_positive_finite_mass(mass, got):
    with pytest.raises(NetworkError, match=f"lid: a loaded DOF needs a positive finite mass, got {got}"):
        Wall([0, 1], [0, -1], dofs=("fixed", "loaded"), mass=mass, name="lid")


SHAPES = [
    ("positions 1-D", dict(positions=np.zeros(3)), r"positions: expected shape \(any, any\), got \(3,\)"),
    ("positions 4 columns", dict(positions=np.zeros((3, 4)), pairs=None, boundaries=[]),
     r"positions: dimension must be 2 or 3, got shape \(3, 4\)"),
    ("radii", dict(radii=[1.0, 1.0]), r"radii: expected shape \(3\), got \(2,\)"),
    ("masses", dict(masses=np.ones((3, 1))), r"masses: expected shape \(3\), got \(3, 1\)"),
    ("pairs 3 columns", dict(pairs=[[0, 1, 2]]), r"pairs: expected shape \(n_c, 2\), got \(1, 3\)"),
    ("pairs 1-D", dict(pairs=[0, 1]), r"pairs: expected shape \(n_c, 2\), got \(2,\)"),
    ("normals", dict(normals=np.ones((4, 2))), r"normals: expected shape \(5, 2\), got \(4, 2\)"),
    ("points", dict(points=np.ones((5, 3))), r"points: expected shape \(5, 2\), got \(5, 3\)"),
    ("gaps", dict(gaps=np.zeros(6)), r"gaps: expected shape \(5\), got \(6,\)"),
    ("forces", dict(forces=np.ones((5, 3))), r"forces: expected shape \(5, 1..2\), got \(5, 3\)"),
    ("forces rows", dict(forces=np.ones((4, 1))), r"forces: expected shape \(5, 1..2\), got \(4, 1\)"),
    ("mu", dict(mu=[0.1, 0.2]), r"mu: expected shape \(5\), got \(2,\)"),
    ("loads", dict(loads=np.zeros((3, 3))), r"loads: expected shape \(3, 2\), got \(3, 3\)"),
    ("velocities", dict(velocities=np.zeros((2, 2))), r"velocities: expected shape \(3, 2\), got \(2, 2\)"),
    ("spins", dict(spins=np.zeros((3, 2))), r"spins: expected shape \(3, 1\), got \(3, 2\)"),
    ("torques", dict(torques=np.zeros((3, 3))), r"torques: expected shape \(3, 1\), got \(3, 3\)"),
    ("ids", dict(ids=[0, 1]), r"ids: expected shape \(3\), got \(2,\)"),
    ("shifts", dict(shifts=np.zeros((5, 3), dtype=int)), r"shifts: expected shape \(5, 2\), got \(5, 3\)"),
    ("boundary type", dict(boundaries=["floor"]), r"boundaries\[0\]: expected Wall or Cylinder, got str"),
]


@pytest.mark.parametrize("label,kw,msg", SHAPES, ids=[c[0] for c in SHAPES])
def test_wrong_shapes_are_rejected(label, kw, msg):
    with pytest.raises(NetworkError, match=msg):
        base(**kw)


def test_wrong_shapes_of_boundaries_and_cells():
    with pytest.raises(NetworkError, match=r"top.normal: expected shape \(2,\), got \(3,\)"):
        Wall([0, 1], [0, 0, 1], name="top")
    with pytest.raises(NetworkError, match=r"top.dofs: expected 2 DOF kinds, got 3"):
        Wall([0, 1], [0, -1], dofs=("fixed", "fixed", "fixed"), name="top")
    with pytest.raises(NetworkError, match=r"top.dofs: unknown DOF kind 'free'; expected one of"):
        Wall([0, 1], [0, -1], dofs=("fixed", "free"), name="top")
    with pytest.raises(NetworkError, match=r"top: load\[0\] = 2.0 on a fixed DOF; only loaded DOFs carry"):
        Wall([0, 1], [0, -1], dofs=("fixed", "loaded"), load=[2.0, 0.0], mass=1.0, name="top")
    with pytest.raises(NetworkError, match=r"top.normal: must be a unit vector, \|n\| = 2"):
        Wall([0, 1], [0, -2], name="top")
    with pytest.raises(NetworkError, match=r"cylinder.axis: must be a unit vector"):
        Cylinder([0, 0, 0], [0, 0, 2], 1.0)
    with pytest.raises(NetworkError, match=r"cylinder.point: expected shape \(3,\), got \(2,\)"):
        Cylinder([0, 0], [0, 0, 1], 1.0)
    with pytest.raises(NetworkError, match=r"cell.hi: expected shape \(2\), got \(3,\)"):
        PeriodicCell([0, 0], [1, 1, 1], [True, True])
    with pytest.raises(NetworkError, match=r"cell.periodic: expected shape \(2,\), got \(3,\)"):
        PeriodicCell([0, 0], [1, 1], [True, True, False])
    with pytest.raises(NetworkError, match=r"cell.stress: expected shape \(2, 2\), got \(3, 3\)"):
        PeriodicCell([0, 0], [1, 1], [True, True], stress=np.eye(3))
    with pytest.raises(NetworkError, match=r"cell: hi must exceed lo in every direction"):
        PeriodicCell([0, 0], [1, 0], [True, True])


@pytest.mark.parametrize(
    "kw,msg",
    [
        (dict(boundaries=[Wall([0, 0, -1], [0, 0, 1], name="floor3")]),
         r"boundaries\[0\] \(floor3\): is 3D but the particles are 2D"),
        (dict(boundaries=[Cylinder([0, 0, 0], [0, 0, 1], 5.0)]),
         r"boundaries\[0\] \(cylinder\): is 3D but the particles are 2D"),
        (dict(pairs=PAIRS[:2], boundaries=[], cell=PeriodicCell([0, 0, 0], [9, 9, 9], [True] * 3)),
         r"cell: is 3D but the particles are 2D"),
        (dict(loads=np.zeros((3, 3))), r"loads: expected shape \(3, 2\)"),
        (dict(normals=np.tile([1.0, 0.0, 0.0], (5, 1))), r"normals: expected shape \(5, 2\)"),
    ],
    ids=["3d-wall", "cylinder-in-2d", "3d-cell", "3d-loads", "3d-normals"],
)
def test_dimension_mismatch_is_rejected(kw, msg):
    with pytest.raises(NetworkError, match=msg):
        base(**kw)


def test_dimension_mismatch_2d_wall_in_3d():
    with pytest.raises(NetworkError, match=r"boundaries\[0\] \(floor\): is 2D but the particles are 3D"):
        ContactNetwork([[0.0, 0.0, 0.0]], [1.0], boundaries=[floor()])


PAIR_ERRORS = [
    ("self particle", [[0, 1], [1, 1]],
     r"pairs: contact 1 joins body 1 to itself; drop it or check the pair list"),
    ("self boundary", [[3, 3]], r"pairs: contact 0 joins body 3 to itself"),
    ("duplicate", [[0, 1], [1, 2], [0, 1]],
     r"pairs: contact 2 \(0, 1\) duplicates contact 0 \(0, 1\); each body pair may appear once \(in either order\)"),
    ("duplicate reversed", [[0, 1], [1, 0]], r"pairs: contact 1 \(1, 0\) duplicates contact 0 \(0, 1\)"),
    ("duplicate wall reversed", [[3, 2], [1, 2], [2, 3]], r"pairs: contact 2 \(2, 3\) duplicates contact 0 \(3, 2\)"),
    ("missing body", [[0, 1], [2, 7]],
     r"pairs: contact 1 refers to body 7, which does not exist \(valid: 0..2 particles, 3..3 boundary bodies\)"),
    ("negative body", [[-1, 1]], r"pairs: contact 0 refers to body -1, which does not exist"),
    ("non-integer", [[0, 1.5]], r"pairs: body indices must be integers"),
    ("wrong order", [[0, 1], [2, 1]],
     r"pairs: contact 1 is \(2, 1\); particle pairs must have i < j and a boundary body must come first "
     r"\(pass repair=True to swap and flip the normal\)"),
    ("boundary second", [[0, 3]], r"pairs: contact 0 is \(0, 3\); particle pairs must have i < j"),
]


@pytest.mark.parametrize("label,pairs,msg", PAIR_ERRORS, ids=[c[0] for c in PAIR_ERRORS])
def test_bad_pairs_are_rejected(label, pairs, msg):
    with pytest.raises(NetworkError, match=msg):
        base(pairs=pairs)


def test_more_pair_errors():
    walls = [floor(), Wall([0, 1], [0, -1], name="top")]
    with pytest.raises(NetworkError, match=r"pairs: contact 0 joins two boundary bodies \(3, 4\); contacts must"):
        base(pairs=[[3, 4]], boundaries=walls)
    with pytest.raises(NetworkError, match=r"pairs: contact 0 joins particles 0 and 1 with coincident centres"):
        ContactNetwork([[1.0, 1.0], [1.0, 1.0]], [1.0, 1.0], [[0, 1]])
    with pytest.raises(NetworkError, match=r"shifts: nonzero periodic images given but the network has no periodic"):
        base(shifts=[[0, 0], [1, 0], [0, 0], [0, 0], [0, 0]])
    with pytest.raises(NetworkError, match=r"ids: particle id 7 is used more than once"):
        base(ids=[7, 3, 7])
    with pytest.raises(NetworkError, match=r"ids: entry \(1,\) is 1.5; expected integers"):
        base(ids=[0, 1.5, 2])
    assert base(ids=np.array([2**60 + 1, 0, 5])).ids[0] == 2**60 + 1  # integer ids stay exact
    cell = PeriodicCell([-5, -5], [9, 9], [True, True])
    with pytest.raises(NetworkError, match=r"shifts: entry \(1, 0\) is 0.5; expected integers"):
        base(pairs=PAIRS[:2], boundaries=[], cell=cell, shifts=[[0, 0], [0.5, 0]])
    with pytest.raises(NetworkError, match=r"shifts: 1 NaN/inf value\(s\), first at index \(0, 1\)"):
        base(pairs=PAIRS[:2], boundaries=[], cell=cell, shifts=[[0, np.nan], [0, 0]])
    with pytest.raises(NetworkError, match=r"gravity: expected a \(2,\) vector, got shape \(3,\)"):
        base().with_gravity([0, 0, -1])


def test_distinct_periodic_images_are_distinct_contacts_but_repeats_are_not():
    cell = PeriodicCell([0, 0], [4.0, 20.0], [True, False])
    x = [[0.5, 5.0], [2.5, 5.0]]  # j touches i directly and through the image one cell to the left
    net = ContactNetwork(x, [1.0, 1.0], [[0, 1], [0, 1]], cell=cell, shifts=[[0, 0], [-1, 0]])
    assert net.n_contacts == 2
    np.testing.assert_allclose(net.normals, [[1.0, 0.0], [-1.0, 0.0]])
    with pytest.raises(NetworkError, match=r"pairs: contact 2 \(0, 1\) duplicates contact 1 \(0, 1\)"):
        ContactNetwork(x, [1.0, 1.0], [[0, 1], [0, 1], [0, 1]], cell=cell, shifts=[[0, 0], [-1, 0], [-1, 0]])
    with pytest.raises(NetworkError, match=r"pairs: contact 1 \(1, 0\) duplicates contact 0 \(0, 1\)"):
        # the reversed pair seen from the other side is the same image
        ContactNetwork(x, [1.0, 1.0], [[0, 1], [1, 0]], cell=cell, shifts=[[-1, 0], [1, 0]])


def test_normal_not_unit_and_not_matching_the_centres():
    good = base().normals
    bad = good.copy()
    bad[2] *= 1.1
    with pytest.raises(NetworkError, match=r"normals: contact 2 has \|n\| = 1.1; normals must be unit vectors "
                                           r"\(tolerance 1e-06; 1 contact\(s\) off\)"):
        base(normals=bad)
    # within the tolerance it is accepted (and kept unit)
    ok = good.copy()
    ok[2] *= 1 + 1e-8
    assert abs(np.linalg.norm(base(normals=ok).normals[2]) - 1.0) < 1e-15
    wrong = good.copy()
    wrong[0] = [0.0, 1.0]
    with pytest.raises(NetworkError, match=re.escape(
            "normals: contact 0 (0, 1) has normal [0.0, 1.0] but the centres give [1.0, 0.0]")
            + r" \(\|difference\| = 1.41 > 1e-05\); normals point from i to j along the line of centres"):
        base(normals=wrong)
    flipped = good.copy()
    flipped[3] = [0.0, -1.0]  # a wall contact's normal must be the wall's
    with pytest.raises(NetworkError, match=r"normals: contact 3 \(3, 1\) has normal \[0.0, -1.0\] but the centres"):
        base(normals=flipped)


# ------------------------------------------------------------------ repair


def test_repair_swaps_wrong_order_2d_and_equals_the_network_built_right():
    r = np.array([[1.0, 0.2], [2.0, -0.3], [3.0, 0.1], [4.0, 0.0], [5.0, 0.5]])
    right = base(forces=r, normals=base().normals)
    pairs = [[1, 0], [1, 2], [0, 3], [3, 1], [3, 2]]
    normals = right.normals.copy()
    normals[[0, 2]] *= -1
    # in 2D, n -> -n turns t -> -t; the force on the new j is minus the old one: local components unchanged
    given_pairs, given_normals, given_forces = np.array(pairs), normals.copy(), r.copy()
    fixed = base(pairs=pairs, normals=normals, forces=r, repair=True)
    assert fixed.repairs == ["swapped contact 0 to (0, 1) and flipped its normal",
                             "swapped contact 2 to (3, 0) and flipped its normal"]
    assert_same_network(fixed, right)
    # the caller's arrays are untouched
    np.testing.assert_array_equal(normals, given_normals)
    np.testing.assert_array_equal(r, given_forces)
    assert np.array_equal(np.array(pairs), given_pairs)
    assert right.repairs == []


def test_repair_wrong_order_3d_flips_only_the_second_tangential_component():
    x = np.array([[0.0, 0.0, 0.0], [1.2, 1.1, 0.9], [2.0, -0.5, 0.4]])
    rad = np.full(3, 1.0)
    rng = np.random.default_rng(0)
    r = rng.normal(size=(2, 3))
    right = ContactNetwork(x, rad, [[0, 1], [0, 2]], forces=r)
    # the same contacts given as (j, i): the force on the new i's partner, in the frame of -n
    f_on_j = np.einsum("akl,ak->al", right.basis, r)
    rev_basis = local_basis(-right.normals)
    r_rev = np.einsum("akl,al->ak", rev_basis, -f_on_j)
    fixed = ContactNetwork(x, rad, [[1, 0], [2, 0]], forces=r_rev, normals=-right.normals, repair=True)
    assert len(fixed.repairs) == 2
    np.testing.assert_allclose(r_rev[:, :2], r[:, :2])  # r_n and r_t1 keep their values...
    np.testing.assert_allclose(r_rev[:, 2], -r[:, 2])  # ...r_t2 changes sign
    assert_same_network(fixed, right)


def test_repair_wrong_order_flips_periodic_shifts():
    cell = PeriodicCell([0, 0], [10.0, 10.0], [True, True])
    x = [[0.5, 5.0], [9.3, 5.0], [0.5, 6.1]]
    right = ContactNetwork(x, [0.6, 0.6, 0.55], [[0, 1], [0, 2]], cell=cell)
    assert right.shifts.tolist() == [[-1, 0], [0, 0]]
    fixed = ContactNetwork(x, [0.6, 0.6, 0.55], [[1, 0], [0, 2]], cell=cell, shifts=[[1, 0], [0, 0]], repair=True)
    assert fixed.repairs == ["swapped contact 0 to (0, 1) and flipped its normal"]
    assert_same_network(fixed, right)


def test_repair_drops_self_contacts_and_duplicates_keeping_the_first():
    r = np.arange(14.0).reshape(7, 2)
    pairs = [[0, 1], [1, 1], [1, 2], [1, 0], [3, 0], [3, 1], [3, 2]]
    fixed = base(pairs=pairs, forces=r, repair=True)
    assert fixed.repairs == [
        "dropped contact 1: joins body 1 to itself",
        "swapped contact 3 to (0, 1) and flipped its normal",
        "dropped contact 3: duplicate of body pair (0, 1)",
    ]
    right = base(forces=r[[0, 2, 4, 5, 6]])
    assert_same_network(fixed, right)


def test_repair_renormalises_normals_and_reports_input_indices():
    nrm = base().normals.copy()
    nrm[4] *= 1.5
    pairs = [[0, 0]] + PAIRS  # the dropped self-contact shifts the indices by one
    fixed = base(pairs=pairs, normals=np.vstack([[1.0, 0.0], nrm]), repair=True)
    assert fixed.repairs == ["dropped contact 0: joins body 0 to itself",
                             "renormalised the normal of contact 5 (|n| was 1.5)"]
    assert_same_network(fixed, base())
    # a normal that disagrees with the centres is not "repaired"
    wrong = base().normals.copy()
    wrong[0] = [0.0, 1.0]
    with pytest.raises(NetworkError, match=r"normals: contact 0 \(0, 1\) has normal"):
        base(normals=wrong, repair=True)


def assert_same_network(a: ContactNetwork, b: ContactNetwork) -> None:
    for name in ("positions", "radii", "masses", "inertia", "pairs", "normals", "points", "gaps", "mu",
                 "shifts", "loads", "torques"):
        np.testing.assert_allclose(getattr(a, name), getattr(b, name), atol=1e-14, err_msg=name)
    if b.forces is None:
        assert a.forces is None
    else:
        np.testing.assert_allclose(a.forces, b.forces, atol=1e-14)


# ---------------------------------------------------------------- friction source and units
DATA = __import__("pathlib").Path(__file__).parent / "data"


def test_friction_follows_where_mu_came_from(tmp_path):
    import shutil

    import contactopt as co
    from contactopt.errors import OptionError

    with_params = co.read(DATA / "lammps_2d_N500")
    assert with_params.friction_source == "params.json"
    assert with_params.resolve_friction(None, "t") is True
    assert with_params.resolve_friction(False, "t") is False
    folder = tmp_path / "dump"
    folder.mkdir()
    for name in ("particles.dump", "contacts.dump"):
        shutil.copy(DATA / "lammps_2d_N500" / name, folder / name)
    bare = co.read(folder)
    assert bare.friction_source is None
    assert bare.resolve_friction(None, "t") is False
    with pytest.raises(OptionError, match=r"t: friction=True .*contacts\.dump.*mu=0\.4.*--option mu="):
        bare.resolve_friction(True, "t")
    given = co.read(folder, mu=0.4)
    assert given.friction_source == "argument"
    assert given.resolve_friction(None, "t") is True


def test_friction_of_networks_built_in_python():
    net = ContactNetwork([[0.0, 0.0], [2.0, 0.0]], [1.0, 1.0], [[0, 1]], mu=0.3)
    assert net.friction_source == "argument" and net.resolve_friction(None, "t")
    assert net.replace(mu=0.0).friction_source is None


def test_force_and_stress_units_follow_the_source():
    import contactopt as co

    lammps2d = co.read(DATA / "lammps_2d_N500")
    assert (lammps2d.force_unit, lammps2d.stress_unit) == ("N", "N/m")
    lmgc = co.read(DATA / "lmgc90_2d_N1000")
    assert (lmgc.force_unit, lmgc.stress_unit) == ("N/m", "Pa")
    yade = co.read(DATA / "yade_3d_N500")
    assert (yade.force_unit, yade.stress_unit) == ("N", "Pa")
