"""Counting: rank of H (dense SVD, the sparse scipy route, SuiteSparseQR), h, k on textbook cases, rattlers, coordination."""

from __future__ import annotations

import importlib.util
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sp

import contactopt
from contactopt import ContactNetwork, Wall, equilibrium_matrix
from contactopt.library import (
    TEXTBOOK_CASES,
    disk_four_walls,
    disk_in_corner,
    disk_on_slope,
    fig8_network,
    one_sided_support,
    random_network,
    square_packing,
)
from contactopt.structure import (
    RANK_GAP,
    RankGapError,
    coordination,
    force_carrying,
    geometric_contacts,
    numerical_rank,
    rank_report,
    rattlers,
    self_stress_basis,
    structure,
)

STRUCTURE = sys.modules["contactopt.structure"]
DATA = Path(__file__).resolve().parent / "data"
DEM = ["lammps_2d_N500", "lammps_3d_N500", "liggghts_3d_N500", "liggghts_walls_3d", "lmgc90_2d_N1000",
       "yade_3d_N500"]

HAVE_SPQR = importlib.util.find_spec("sparseqr") is not None
needs_spqr = pytest.mark.skipif(
    not HAVE_SPQR, reason="sparseqr (SuiteSparseQR binding, extra 'contactopt[sparse]') is not installed")


@pytest.fixture(params=["installed", "hidden"])
def spqr(request, monkeypatch):
    """True: sparseqr importable; False: hidden (``sys.modules['sparseqr'] = None``), as on a fresh machine."""
    if request.param == "installed":
        if not HAVE_SPQR:
            pytest.skip("sparseqr (SuiteSparseQR binding, extra 'contactopt[sparse]') is not installed")
        return True
    monkeypatch.setitem(sys.modules, "sparseqr", None)
    return False


def spqr_rank(A, spqr: bool) -> tuple[int, str, float]:
    """SuiteSparseQR's rank when installed; hidden: the clear ImportError, then the scipy route."""
    if spqr:
        return numerical_rank(A, "spqr")
    with pytest.raises(ImportError, match=r"rank_method='auto'\) \(scipy only\)"):
        numerical_rank(A, "spqr")
    return numerical_rank(A, "sparse")

# ------------------------------------------------------------ hand counts


@pytest.mark.parametrize("name", sorted(TEXTBOOK_CASES))
@pytest.mark.parametrize("friction", [False, True])
def test_textbook_cases_report_the_hand_counts(name, friction):
    net = TEXTBOOK_CASES[name]()
    exp = net.meta["expected"]
    h, k = (exp["h1"], exp["k1"]) if friction else (exp["h0"], exp["k0"])
    s = structure(net, friction)
    m = net.dim if friction else 1
    n_rot = (1 if net.dim == 2 else 3) if friction else 0
    n_loaded = sum(b.loaded_dofs.size for b in net.boundaries)
    assert s.n_dof == net.n_particles * (net.dim + n_rot) + n_loaded
    assert s.m == m and s.n_unknowns == net.n_contacts * m
    assert (s.h, s.k) == (h, k)
    assert s.rank == s.n_unknowns - h == s.n_dof - k
    assert s.rank_method == "dense SVD"


@pytest.mark.parametrize("make", [disk_on_slope, one_sided_support])
def test_single_contact_cases(make):
    net = make()
    exp = net.meta["expected"]
    for friction, (h, k) in ((False, (exp["h0"], exp["k0"])), (True, (exp["h1"], exp["k1"]))):
        s = structure(net, friction)
        assert (s.h, s.k) == (h, k)


def test_hand_counts_rederived():
    # Disk in a 90-degree corner, frictional. Unknowns: 2 contacts x (N, T) = 4. DOFs: x, y, theta = 3.
    # With l = -R n the contact columns are (n, 0) for N and (t, -R) for T (the torque of T t at -R n is
    # (-R n) x t = -R). Walls n1 = (1, 1)/sqrt2, n2 = (-1, 1)/sqrt2 give t1 = (-1, 1)/sqrt2 = n2 and
    # t2 = (-1, -1)/sqrt2 = -n1, so the columns n1, (n2, -R), n2, (-n1, -R) span R^3: rank 3, k = 0,
    # h = 4 - 3 = 1. The self-stress z solves: torque -z_T1 - z_T2 = 0; x: z_N1 - z_N2 = 0 (the t's
    # contribute -z_T1 - z_T2 = 0); y: z_N1 + z_N2 + z_T1 - z_T2 = 0, so (N1, T1, N2, T2) = (1, -1, 1, 1).
    net = disk_in_corner(mu=0.5)
    H = equilibrium_matrix(net, friction=True).toarray()
    s2 = 1 / np.sqrt(2)
    np.testing.assert_allclose(H, [[s2, -s2, -s2, -s2], [s2, s2, s2, -s2], [0, -1, 0, -1]], atol=1e-15)
    z = self_stress_basis(H)
    assert z.shape == (4, 1)
    np.testing.assert_allclose(H @ z, 0.0, atol=1e-14)
    # equal normal forces on both walls, tangential forces turning the disk in opposite senses
    z = z[:, 0] / z[0, 0]
    np.testing.assert_allclose(z, [1.0, -1.0, 1.0, 1.0], atol=1e-12)
    # Disk touching four fixed walls, frictionless: 4 columns (+-e_x, +-e_y) in R^2, rank 2, h = 4 - 2 = 2:
    # the self-stresses are equal pushes from opposite walls, both >= 0, hence the unbounded force set.
    net = disk_four_walls()
    z = self_stress_basis(equilibrium_matrix(net))
    assert z.shape == (4, 2)
    # 2 x 2 square packing between walls, frictionless: x and y decouple into 4 lines of 2 disks and
    # 3 contacts; each line's 2 x 3 block has rank 2, so rank 8 = n_dof (k = 0) and h = 12 - 8 = 4.
    s = structure(square_packing(2), friction=False)
    assert (s.n_dof, s.n_contacts, s.rank, s.h, s.k) == (8, 12, 8, 4, 0)


@pytest.mark.parametrize("nx,ny", [(4, 3), (6, 5)])
def test_full_fig8_lattice_is_rigid(nx, ny):
    # With no contact removed the triangulated lattice between fixed walls has no mechanism: rank = n_dof
    # (2 n + 1: the lid's vertical DOF), h = n_c - n_dof frictionless and d n_c - (3 n + 1) frictional.
    net = fig8_network(nx=nx, ny=ny, removal=0.0)
    n = nx * ny
    n_c = ny * (nx - 1) + (ny - 1) * (2 * nx - 1) + 2 * nx + ny
    assert net.n_contacts == n_c
    s0, s1 = structure(net, False), structure(net, True)
    assert (s0.rank, s0.h, s0.k) == (2 * n + 1, n_c - 2 * n - 1, 0)
    assert (s1.rank, s1.h, s1.k) == (3 * n + 1, 2 * n_c - 3 * n - 1, 0)


def test_structure_report_fields():
    net = random_network(n=16, dim=2, seed=1, load="gravity")
    s = structure(net)
    d = s.as_dict()
    for key in ("n_dof", "n_contacts", "m", "n_unknowns", "rank", "h", "k", "rank_method", "rank_tol",
                "rank_seconds", "n_rattlers", "coordination", "coordination_force"):
        assert key in d
    assert d["coordination_force"] is None
    text = str(s)
    assert f"rank(H) = {s.rank} (dense SVD, tol" in text and f"h = {s.h}, mechanisms k = {s.k}" in text
    assert s.rank_tol > 0
    with_forces = net.with_forces(np.ones(net.n_contacts))
    assert structure(with_forces).coordination_force is not None


# ---------------------------------------------------------- numerical rank


def rank_deficient(m: int, n: int, r: int, seed: int) -> sp.csr_matrix:
    """A sparse m x n matrix of rank r: r sparse independent columns, the others combinations of two."""
    rng = np.random.default_rng(seed)
    B = sp.random(m, r, density=0.05, random_state=rng, format="csc") + sp.eye(m, r, format="csc")
    cols = [B[:, k] for k in range(r)]
    for _ in range(n - r):
        a, b = rng.choice(r, size=2, replace=False)
        cols.append(rng.normal() * B[:, a] + rng.normal() * B[:, b])
    A = sp.hstack(cols).tocsc()
    return A[:, rng.permutation(n)].tocsr()


@pytest.mark.parametrize("m,n,r,seed", [(60, 90, 40, 0), (120, 80, 55, 1), (200, 260, 150, 2)])
def test_dense_svd_rank_of_rank_deficient_matrices(m, n, r, seed):
    A = rank_deficient(m, n, r, seed)
    rank, method, tol = numerical_rank(A, "svd")
    assert (rank, method) == (r, "dense SVD")
    s = np.linalg.svd(A.toarray(), compute_uv=False)
    assert tol == pytest.approx(max(m, n) * np.finfo(float).eps * s[0])
    assert rank == np.linalg.matrix_rank(A.toarray())
    assert numerical_rank(A.toarray(), "svd")[0] == r  # dense input too


@pytest.mark.parametrize("m,n,r,seed", [(60, 90, 40, 0), (120, 80, 55, 1), (200, 260, 150, 2), (300, 500, 120, 3)])
def test_spqr_and_dense_svd_agree(m, n, r, seed, spqr):
    A = rank_deficient(m, n, r, seed)
    rank_q, method, tol = spqr_rank(A, spqr)
    assert (method == "SuiteSparseQR") if spqr else method in ("sparse shift-invert", "dense SVD")  # small blocks
    assert tol > 0
    assert rank_q == numerical_rank(A, "svd")[0] == r
    assert spqr_rank(A.T.tocsr(), spqr)[0] == r


@pytest.mark.parametrize("friction", [False, True])
def test_spqr_and_dense_svd_agree_on_equilibrium_matrices(friction, spqr):
    for net in (fig8_network(nx=8, ny=6, seed=2), random_network(n=27, dim=3, seed=3, load="gravity"),
                random_network(n=25, dim=2, seed=4, boundary="periodic")):
        H = equilibrium_matrix(net, friction)
        assert spqr_rank(H, spqr)[0] == numerical_rank(H, "svd")[0]


# ------------------------------------------- the sparse route (scipy only)


def _equilibrium_matrices():
    for net in (fig8_network(nx=8, ny=6, seed=2), random_network(n=27, dim=3, seed=3, load="gravity"),
                random_network(n=25, dim=2, seed=4, boundary="periodic"),
                random_network(n=27, dim=3, seed=5, boundary="periodic"), *(f() for f in TEXTBOOK_CASES.values())):
        for friction in (False, True):
            yield equilibrium_matrix(net, friction)


@pytest.mark.parametrize("block_svd_limit", [250_000, 0])
def test_sparse_route_and_dense_svd_agree(monkeypatch, block_svd_limit):
    # 0: every block goes through the Gram null-space search, however small
    monkeypatch.setattr(STRUCTURE, "DENSE_RANK_LIMIT", block_svd_limit)
    for m, n, r, seed in [(60, 90, 40, 0), (120, 80, 55, 1), (200, 260, 150, 2), (300, 500, 120, 3)]:
        A = rank_deficient(m, n, r, seed)
        assert rank_report(A, "sparse").rank == r
        assert rank_report(A.T.tocsr(), "sparse").rank == r
    for H in _equilibrium_matrices():
        rep, ref = rank_report(H, "sparse"), rank_report(H, "svd")
        assert rep.rank == ref.rank, H.shape
        assert rep.tol == pytest.approx(ref.tol, rel=1e-5)  # same tolerance rule, s_max by Lanczos
        assert rep.fallback_blocks == 0


# the dense SVD of the frictional H of the 3D samples and of LMGC90 (> 4e6 entries) takes 5-10 s each
SLOW_SVD = {"lammps_3d_N500", "liggghts_3d_N500", "yade_3d_N500", "lmgc90_2d_N1000"}


@pytest.mark.parametrize("name,friction", [
    pytest.param(name, fr, marks=[pytest.mark.slow] if fr and name in SLOW_SVD else [])
    for name in DEM for fr in (False, True)])
def test_sparse_route_and_dense_svd_agree_on_dem_samples(name, friction):
    net = contactopt.read(str(DATA / name))
    H = equilibrium_matrix(net, friction=friction)
    rep = rank_report(H, "sparse")
    assert rep.fallback_blocks == 0 and rep.sparse_blocks >= 1
    assert rep.rank == rank_report(H, "svd").rank
    if rep.zero_max is not None:  # the gap test held: zero and nonzero singular values far apart
        assert rep.zero_max <= rep.tol < RANK_GAP * rep.tol <= rep.nonzero_min


def test_full_fig8_rank():
    # issue 10: 29 988 (13 mechanisms), as SuiteSparseQR and 13 zero eigenvalues of H H^T by eigsh give
    t0 = time.perf_counter()
    s = structure(fig8_network())
    assert (s.friction, s.n_dof, s.rank, s.k) == (False, 30001, 29988, 13)
    assert s.rank_method == "sparse shift-invert" and s.extra["rank"]["fallback_blocks"] == 0
    assert time.perf_counter() - t0 < 60


def test_large_full_lattice_hand_count_without_spqr(monkeypatch):
    # the full 100 x 75 lattice (22 426 contacts): rank = n_dof (2 n + 1; 3 n + 1 frictional), no sparseqr
    monkeypatch.setitem(sys.modules, "sparseqr", None)
    net = fig8_network(nx=100, ny=75, removal=0.0)
    n = 7500
    s = structure(net, friction=False)
    assert (s.rank, s.k, s.h) == (2 * n + 1, 0, net.n_contacts - 2 * n - 1)
    assert s.rank_method == "sparse shift-invert"
    s1 = structure(net, friction=True)
    assert (s1.rank, s1.k) == (3 * n + 1, 0)


def _near_dependent(delta: float) -> sp.csr_matrix:
    """H of a small lattice plus one row = (row 0 + row 1) + delta e_0: one singular value ~ delta."""
    H = sp.csr_matrix(equilibrium_matrix(fig8_network(nx=8, ny=6, seed=2)))
    extra = H[0] + H[1] + delta * sp.csr_matrix(([1.0], ([0], [int(H[0].indices[0])])), shape=(1, H.shape[1]))
    return sp.vstack([H, extra]).tocsr()


def test_gap_test_falls_back_to_dense_svd_or_raises(monkeypatch):
    monkeypatch.setattr(STRUCTURE, "DENSE_RANK_LIMIT", 0)
    clean = rank_report(_near_dependent(0.0), "sparse")
    assert clean.fallback_blocks == 0 and clean.rank == rank_report(_near_dependent(0.0), "svd").rank
    A = _near_dependent(clean.tol * 30)
    s = np.linalg.svd(A.toarray(), compute_uv=False)
    tol = max(A.shape) * np.finfo(float).eps * s[0]
    assert np.any((s > tol) & (s < RANK_GAP * tol))  # a singular value inside the gap
    rep = rank_report(A, "sparse")
    assert rep.fallback_blocks == 1 and rep.rank == int(np.sum(s > tol)) == clean.rank + 1
    monkeypatch.setattr(STRUCTURE, "DENSE_FALLBACK_LIMIT", 0)
    with pytest.raises(RankGapError, match=r"lies in the gap|did not settle outside the gap"):
        rank_report(A, "sparse")


def test_spqr_hidden_gives_a_clear_error_and_auto_needs_no_spqr(monkeypatch):
    monkeypatch.setitem(sys.modules, "sparseqr", None)
    H = equilibrium_matrix(fig8_network(nx=30, ny=20, seed=1))
    assert H.shape[0] * H.shape[1] > STRUCTURE.DENSE_RANK_LIMIT
    with pytest.raises(ImportError, match=r"rank_method='auto'") as err:
        numerical_rank(H, "spqr")
    assert "method='svd'" not in str(err.value)
    rank, method, tol = numerical_rank(H)
    assert method == "sparse shift-invert" and tol > 0
    assert rank == numerical_rank(H, "svd")[0]


def test_numerical_rank_edge_cases():
    assert numerical_rank(sp.csr_matrix((0, 5))) == (0, "dense SVD", 0.0)
    assert numerical_rank(sp.csr_matrix((5, 0)), "spqr") == (0, "SuiteSparseQR", 0.0)
    assert numerical_rank(sp.csr_matrix((4, 0)), "sparse") == (0, "sparse shift-invert", 0.0)
    assert numerical_rank(np.zeros((3, 4)), "svd")[0] == 0
    assert numerical_rank(sp.csr_matrix((3, 4)), "sparse")[0] == 0  # all rows zero
    assert numerical_rank(np.eye(4))[1] == "dense SVD"  # auto picks the SVD for small problems
    with pytest.raises(ValueError, match=r"numerical_rank: unknown method 'lu'; expected 'auto', 'svd', 'sparse' "
                       r"or 'spqr'"):
        numerical_rank(np.eye(2), "lu")
    with pytest.raises(ValueError, match=r"unknown method .lu."):
        numerical_rank(np.zeros((0, 2)), "lu")


@needs_spqr
@pytest.mark.slow
def test_rank_of_a_20000_contact_network_with_spqr():
    # the full 100 x 75 lattice (22 426 contacts) has the hand count rank = n_dof, h = n_c - n_dof
    net = fig8_network(nx=100, ny=75, removal=0.0)
    t0 = time.perf_counter()
    s = structure(net, friction=False, rank_method="spqr")
    n = 7500
    assert (s.rank, s.k, s.h) == (2 * n + 1, 0, net.n_contacts - 2 * n - 1)
    s1 = structure(net, friction=True, rank_method="spqr")
    assert (s1.rank, s1.k) == (3 * n + 1, 0)
    # with 10 % of the contacts removed (20 211 contacts): the rank is the same seen from H and H^T
    net = fig8_network(nx=100, ny=75, seed=1)
    assert net.n_contacts > 20_000
    H = equilibrium_matrix(net)
    rank = numerical_rank(H, "spqr")[0]
    assert rank == numerical_rank(H.T.tocsr(), "spqr")[0]
    assert 0 < net.n_contacts - rank and rank <= H.shape[0]
    print(f"spqr rank of 20 000-contact networks: {time.perf_counter() - t0:.2f} s in all")


# --------------------------------------------------- rattlers, coordination


def test_rattlers_and_coordination_by_hand():
    # a 2 x 2 square packing in its box plus a fifth disk touching only disk 3 (no load on it): a rattler
    pos = [[1.0, 1.0], [1.0, 3.0], [3.0, 1.0], [3.0, 3.0], [3.0, 5.0]]
    walls = [Wall([0, 0], [0, 1], name="bottom"), Wall([0, 0], [1, 0], name="left"),
             Wall([4, 0], [-1, 0], name="right"), Wall([0, 6], [0, -1], name="top")]
    pairs = [[0, 1], [0, 2], [1, 3], [2, 3], [3, 4], [5, 0], [5, 2], [6, 0], [6, 1], [7, 2], [7, 3]]
    net = ContactNetwork(pos, np.ones(5), pairs, boundaries=walls)
    # frictionless z_min = d + 1 = 3: disk 4 has 1 contact -> rattler; then disk 3 keeps 1, 2, right wall (3)
    assert rattlers(net, friction=False).tolist() == [4]
    c = coordination(net)
    assert c["n_contacts_pp"] == 5 and c["n_contacts_wall"] == 6
    assert c["z"] == pytest.approx(2 * 5 / 5)
    assert c["z_nonrattler"] == pytest.approx(2 * 4 / 4)
    assert c["n_rattlers"] == 1
    # a load on disk 4 balanced by its single contact keeps it
    loaded = net.replace(loads=np.r_[np.zeros((4, 2)), [[0.0, -1.0]]])
    assert rattlers(loaded, friction=False).tolist() == []
    # near-contacts with a positive gap do not count
    apart = net.replace(positions=np.r_[np.array(pos[:4]), [[3.0, 5.1]]], pairs=pairs)
    assert geometric_contacts(apart).tolist() == [True] * 4 + [False] + [True] * 6
    # frictional z_min = 2: disk 4 with one contact is still a rattler, the others are not
    assert rattlers(net, friction=True).tolist() == [4]


def test_force_carrying_threshold():
    net = random_network(n=9, dim=2, seed=0, load="gravity")
    r = np.ones(net.n_contacts)
    r[0] = 0.0
    r[1] = 1e-12  # below FORCE_FLOOR * <N>
    r[2] = -1.0
    mask = force_carrying(net, r)
    assert mask.tolist() == [False, False, False] + [True] * (net.n_contacts - 3)
    assert not force_carrying(net, np.zeros(net.n_contacts)).any()
    # rattlers follow the force-carrying contacts once forces are known
    with_f = net.with_forces(r)
    s = structure(with_f)
    assert s.coordination_force["n_contacts_pp"] + s.coordination_force["n_contacts_wall"] == net.n_contacts - 3


def test_structure_uses_one_rattler_rule():
    # mu > 0 but a frictionless count: the report's rattlers and its coordination use the same z_min
    net = fig8_network(nx=8, ny=6, removal=0.3, seed=1).replace(mu=0.4)
    for friction in (False, True):
        s = structure(net, friction)
        assert s.coordination["n_rattlers"] == s.rattlers.size
        assert s.rattlers.tolist() == rattlers(net, friction=friction).tolist()
    assert structure(net, False).rattlers.size > structure(net, True).rattlers.size


def test_friction_none_is_as_the_network_says():
    dem = contactopt.read(str(DATA / "lammps_2d_N500"))  # mu 0.4 from params.json
    assert dem.friction_source is not None
    s = structure(dem)
    assert s.friction and s.m == 2 and s.as_dict()["friction"] is True
    assert s.rank == structure(dem, friction=True).rank != structure(dem, friction=False).rank
    lattice = fig8_network(nx=6, ny=5)  # mu 0, no source
    s0 = structure(lattice)
    assert not s0.friction and s0.m == 1 and s0.as_dict()["friction"] is False
    assert "frictionless" in str(s0)


@pytest.mark.parametrize("friction", [False, True])
def test_one_rattler_rule_with_forces(friction):
    net = contactopt.read(str(DATA / "lmgc90_2d_N1000"))  # 12 of its 1434 touching contacts carry no force
    s = structure(net, friction=friction)
    expected = rattlers(net, force_carrying(net), friction=friction)
    assert s.rattlers.tolist() == expected.tolist()
    assert s.coordination["n_rattlers"] == s.coordination_force["n_rattlers"] == s.rattlers.size
    # the geometric report counts geometric contacts among the same non-rattlers
    alive = np.ones(net.n_particles, dtype=bool)
    alive[s.rattlers] = False
    i, j = net.pairs[:, 0], net.pairs[:, 1]
    pp = ~net.is_wall_contact
    live = geometric_contacts(net) & pp & alive[j] & alive[np.where(pp, i, 0)]
    assert s.coordination["z_nonrattler"] == pytest.approx(2 * live.sum() / max(alive.sum(), 1))
    # frictional packing: z_min = 3 frictionless removes every particle, z_min = 2 keeps most
    assert (s.rattlers.size == net.n_particles) != friction
    # the force rule differs from the geometric one here: zero-force contacts exist in the file
    assert not np.array_equal(force_carrying(net), geometric_contacts(net))


@pytest.mark.parametrize("block_svd_limit", [250_000, 0])
@pytest.mark.parametrize("name", ["lammps_2d_N500", "yade_3d_N500"])
def test_periodic_cell_rows_are_split_off(monkeypatch, name, block_svd_limit):
    # frictionless periodic H has fewer contacts than DOFs: the d(d+1)/2 strain rows, which touch every
    # contact, would make H^T H dense; they are split off and the rank still equals the dense SVD's
    monkeypatch.setattr(STRUCTURE, "DENSE_RANK_LIMIT", block_svd_limit)
    net = contactopt.read(str(DATA / name))
    H = equilibrium_matrix(net, friction=False)
    assert H.shape[1] < H.shape[0]
    rep = rank_report(H, "sparse")
    d = net.dim
    assert rep.dense_rows == d * (d + 1) // 2
    assert rep.rank == rank_report(H, "svd").rank
    assert rep.tol == pytest.approx(rank_report(H, "svd").tol, rel=1e-5)
    if block_svd_limit == 0:
        assert rep.sparse_blocks >= 1 and rep.fallback_blocks == 0
