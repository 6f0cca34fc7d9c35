"""DEM exports (LAMMPS, LIGGGHTS, YADE, LMGC90) read into networks, checked
against the raw files parsed independently here; writers round-tripped."""

from __future__ import annotations

import json
import shutil
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import contactopt.io as cio
from contactopt.assembly import body_residuals, dof_map
from contactopt.errors import FormatError
from contactopt.io import read, static_imbalance, write
from contactopt.network import ContactNetwork

DATA = Path(__file__).parent / "data"


def _dump(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Rows, box lo, box hi of a single-snapshot dump (9 header lines)."""
    rows = np.loadtxt(path, skiprows=9, ndmin=2)
    box = np.loadtxt(path, skiprows=5, max_rows=3)
    return rows, box[:, 0], box[:, 1]


def _pair_index(net: ContactNetwork, id1: np.ndarray, id2: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Contact index of each (id1, id2) row, and whether the network's j is id2."""
    lookup = {}
    for a, (i, j) in enumerate(net.pairs):
        lookup[(int(net.ids[i]), int(net.ids[j]))] = (a, True)
        lookup[(int(net.ids[j]), int(net.ids[i]))] = (a, False)
    found = [lookup[(int(u), int(v))] for u, v in zip(id1, id2)]
    return np.array([f[0] for f in found]), np.array([f[1] for f in found])


def _min_image(delta: np.ndarray, L: np.ndarray) -> np.ndarray:
    return delta - L * np.round(delta / L)


def _global_forces(net: ContactNetwork) -> np.ndarray:
    """Force on j of every contact, from the network's local reactions."""
    return np.einsum("akl,ak->al", net.basis, net.forces)


def _love_weber(f2: np.ndarray, b: np.ndarray, volume: float) -> np.ndarray:
    s = np.einsum("ak,al->kl", f2, b) / volume
    return 0.5 * (s + s.T)


# ------------------------------------------------------------------- LAMMPS
@pytest.mark.parametrize("case,dim", [("lammps_2d_N500", 2), ("lammps_3d_N500", 3)])
def test_lammps_against_raw_file(case: str, dim: int) -> None:
    atoms, lo, hi = _dump(DATA / case / "particles.dump")
    cont, _, _ = _dump(DATA / case / "contacts.dump")
    net = read(DATA / case)
    assert net.meta["format"] == "lammps"
    assert net.dim == dim
    assert net.n_particles == atoms.shape[0] == 500
    assert net.n_contacts == cont.shape[0]
    assert np.array_equal(net.ids, atoms[:, 0].astype(int))
    assert np.array_equal(net.positions, atoms[:, 1:1 + dim])
    assert np.array_equal(net.radii, atoms[:, 4])
    assert np.array_equal(net.masses, atoms[:, 5])  # sphere masses, kept
    assert np.allclose(net.inertia, 0.4 * atoms[:, 5] * atoms[:, 4] ** 2, rtol=1e-14)
    assert np.array_equal(net.velocities, atoms[:, 6:6 + dim])
    assert net.cell is not None and np.all(net.cell.periodic)
    assert np.array_equal(net.cell.lo, lo[:dim]) and np.array_equal(net.cell.hi, hi[:dim])
    assert net.meta["params"]["mu"] == 0.4 and np.all(net.mu == 0.4)
    # forces: r_n is the file's force, the tangential force on j is -p on atom 2 (+p on atom 1)
    a, j_is_2 = _pair_index(net, cont[:, 0], cont[:, 1])
    assert np.array_equal(net.forces[a, 0], cont[:, 3])
    f_j = _global_forces(net)[a]
    p = cont[:, 4:4 + dim]
    x = atoms[:, 1:1 + dim]
    index = {int(v): k for k, v in enumerate(atoms[:, 0])}
    i1 = np.array([index[int(v)] for v in cont[:, 0]])
    i2 = np.array([index[int(v)] for v in cont[:, 1]])
    b12 = _min_image(x[i2] - x[i1], (hi - lo)[:dim])
    n12 = b12 / np.linalg.norm(b12, axis=1)[:, None]
    f_on_2 = cont[:, 3, None] * n12 - p
    expected = np.where(j_is_2[:, None], f_on_2, -f_on_2)
    assert np.allclose(f_j, expected, rtol=0, atol=1e-9 * cont[:, 3].max())
    # gaps from the file's distance column
    assert np.allclose(net.gaps[a], cont[:, 2] - atoms[i1, 4] - atoms[i2, 4], rtol=0, atol=1e-15)
    # default load: the cell carries the Love-Weber stress of the file's forces, particles nothing
    V = float(np.prod((hi - lo)[:dim]))
    assert np.allclose(net.cell.stress, _love_weber(f_on_2, b12, V), rtol=1e-10)
    assert not np.any(net.loads)


def test_lammps_2d_pressure_and_imbalance() -> None:
    """The 2D sample was compressed to p = 1e3 N/m; README: largest imbalance ~0.1 % of <N>."""
    net = read(DATA / "lammps_2d_N500")
    assert net.cell is not None
    p = np.trace(net.cell.stress) / 2
    assert abs(p - net.meta["params"]["p_target"]) / net.meta["params"]["p_target"] < 0.1
    imb = static_imbalance(net)
    assert 3e-4 < imb.max < 2e-3
    assert net.meta["static_imbalance"]["max"] == pytest.approx(imb.max)


@pytest.mark.parametrize("case,readme", [("lammps_3d_N500", 0.036), ("liggghts_3d_N500", 0.096),
                                          ("yade_3d_N500", 0.43), ("lmgc90_2d_N1000", None)])
def test_imbalance_matches_independent_sum(case: str, readme: float | None) -> None:
    """Per-particle net force from the network equals the sum over its contacts
    of the global forces, and the cell/wall rows are balanced by the default load."""
    net = read(DATA / case)
    f = _global_forces(net)
    net_force = np.zeros((net.n_bodies, net.dim))
    np.add.at(net_force, net.pairs[:, 1], f)
    np.add.at(net_force, net.pairs[:, 0], -f)
    g = body_residuals(net, net.forces, friction=True)
    dofs = dof_map(net, True)
    rows = dofs.particle_translation
    assert np.allclose(g[rows], net_force[: net.n_particles], rtol=0, atol=1e-9 * np.abs(f).max())
    cell_rows = dofs.body < 0
    assert np.all(np.abs(g[cell_rows]) < 1e-9 * np.abs(f).max())
    imb = static_imbalance(net)
    if readme is not None:  # the samples' README quotes the largest imbalance
        assert readme * 0.8 < imb.max < readme * 1.2


# ----------------------------------------------------------------- LIGGGHTS
def test_liggghts_against_raw_file() -> None:
    atoms, lo, hi = _dump(DATA / "liggghts_3d_N500" / "particles.dump")
    cont, _, _ = _dump(DATA / "liggghts_3d_N500" / "contacts.dump")
    net = read(DATA / "liggghts_3d_N500")
    assert net.meta["format"] == "liggghts"
    assert (net.n_particles, net.n_contacts) == (atoms.shape[0], cont.shape[0])
    assert np.array_equal(net.positions, atoms[:, 1:4])
    assert np.array_equal(net.ids, atoms[:, 0].astype(int))
    a, j_is_2 = _pair_index(net, cont[:, 6], cont[:, 7])
    fn, ft, delta = cont[:, 9:12], cont[:, 12:15], cont[:, 15]
    assert np.allclose(net.forces[a, 0], np.linalg.norm(fn, axis=1), rtol=1e-15)
    assert np.array_equal(net.gaps[a], -delta)  # overlaps from delta, not from the 7-digit box
    # tangential force on j: -ft on atom 2, +ft when j is atom 1 (up to the projection on t)
    f_t = np.einsum("akl,ak->al", net.basis[a, 1:], net.forces[a, 1:])
    expected = np.where(j_is_2[:, None], -ft, ft)
    assert np.allclose(f_t, expected, rtol=0, atol=2e-4 * np.abs(ft).max())
    # periodic flag <-> minimum-image shift
    assert np.array_equal(np.any(net.shifts[a] != 0, axis=1), cont[:, 8] == 1)


def test_liggghts_box_refinement() -> None:
    """The 7-digit header box is refined from the contacts crossing the boundary:
    the normals from the centres then agree with the file's normal forces."""
    cont, lo, hi = _dump(DATA / "liggghts_3d_N500" / "contacts.dump")
    fn_dir = -cont[:, 9:12] / np.linalg.norm(cont[:, 9:12], axis=1)[:, None]  # from atom 1 to atom 2
    refined = read(DATA / "liggghts_3d_N500")
    header = read(DATA / "liggghts_3d_N500", refine_box=False)
    info = refined.meta["box_refinement"]
    assert info["used"] and info["header_lengths"] == pytest.approx((hi - lo).tolist(), rel=1e-12)
    assert refined.cell is not None and np.allclose(refined.cell.lengths, hi - lo, rtol=1e-5)
    for net, worst in ((refined, 1e-8), (header, None)):
        a, j_is_2 = _pair_index(net, cont[:, 6], cont[:, 7])
        n = np.where(j_is_2[:, None], net.normals[a], -net.normals[a])
        miss = np.linalg.norm(n - fn_dir, axis=1)
        if worst is None:
            assert miss.max() > 1e-6  # the header box misplaces periodic images
        else:
            assert miss.max() < worst


# --------------------------------------------------------------------- YADE
def test_yade_against_raw_file() -> None:
    folder = DATA / "yade_3d_N500"
    parts = np.loadtxt(folder / "particles_raw.csv", delimiter=",", skiprows=1)
    cont = np.loadtxt(folder / "contacts_raw.csv", delimiter=",", skiprows=1)
    size = np.array(json.loads((folder / "cell.json").read_text())["size"])
    net = read(folder)
    assert net.meta["format"] == "yade"
    assert (net.n_particles, net.n_contacts) == (500, cont.shape[0])
    assert np.array_equal(net.positions, parts[:, 1:4])
    assert np.array_equal(net.masses, parts[:, 5])
    assert net.cell is not None and np.array_equal(net.cell.hi, size)
    a, j_is_2 = _pair_index(net, cont[:, 0], cont[:, 1])
    assert np.array_equal(net.forces[a, 0], cont[:, 2])
    index = {int(v): k for k, v in enumerate(parts[:, 0])}
    i1 = np.array([index[int(v)] for v in cont[:, 0]])
    i2 = np.array([index[int(v)] for v in cont[:, 1]])
    b12 = _min_image(parts[i2, 1:4] - parts[i1, 1:4], size)
    n12 = b12 / np.linalg.norm(b12, axis=1)[:, None]
    ft = cont[:, 3:6]
    ft_perp = ft - np.einsum("ak,ak->a", ft, n12)[:, None] * n12  # the file's ft . n ~ 2e-5 N
    f_on_2 = cont[:, 2, None] * n12 - ft_perp
    f_j = _global_forces(net)[a]
    assert np.allclose(f_j, np.where(j_is_2[:, None], f_on_2, -f_on_2), rtol=0, atol=1e-9 * cont[:, 2].max())
    assert np.allclose(net.cell.stress, _love_weber(f_on_2, b12, float(np.prod(size))), rtol=1e-8)


# ------------------------------------------------------------------- LMGC90
def _lmgc_rows(name: str) -> list[dict[str, str]]:
    import csv

    with open(DATA / "lmgc90_2d_N1000" / name) as fh:
        return list(csv.DictReader(fh))


def test_lmgc90_against_raw_file() -> None:
    bodies = _lmgc_rows("particles.csv")
    rows = _lmgc_rows("contacts.csv")
    net = read(DATA / "lmgc90_2d_N1000")
    disks = [b for b in bodies if b["kind"] == "disk"]
    assert (net.n_particles, net.n_boundaries, net.n_contacts) == (len(disks), 4, len(rows))
    assert [w.name for w in net.boundaries] == ["bottom", "top", "left", "right"]
    assert np.array_equal(net.positions[:, 0], [float(b["x"]) for b in disks])
    assert np.array_equal(net.ids, [int(b["body"]) for b in disks])
    # loaded wall from summary.json: only the top one, along y, with the file's reaction on it
    kinds = {w.name: w.dofs for w in net.boundaries}
    assert kinds == {"bottom": ("fixed", "fixed"), "top": ("fixed", "loaded"), "left": ("fixed", "fixed"),
                     "right": ("fixed", "fixed")}
    top_id = next(b["body"] for b in bodies if b["kind"] == "wall_top")
    reaction = np.zeros(2)
    for r in rows:
        if r["an_body"] == top_id:
            n = np.array([float(r["nx"]), float(r["ny"])])
            t = np.array([float(r["tx"]), float(r["ty"])])
            reaction += float(r["fn"]) * n + float(r["ft"]) * t  # on the disk (candidate)
    top = net.boundaries[1]
    assert top.load[1] == pytest.approx(reaction[1], rel=1e-9)
    assert top.load[0] == 0.0
    assert top.load[1] < 0  # pushes down on the packing
    # forces: r = (fn, -ft) since LMGC90's t = (n_y, -n_x) is minus ours
    fn = np.array([float(r["fn"]) for r in rows])
    ft = np.array([float(r["ft"]) for r in rows])
    cd = np.array([int(r["cd_body"]) for r in rows])
    an = np.array([int(r["an_body"]) for r in rows])
    body_id = np.r_[net.ids, [int(b["body"]) for b in bodies if b["kind"] != "disk"]]
    pair_ids = body_id[net.pairs]
    order = {frozenset((int(u), int(v))): a for a, (u, v) in enumerate(pair_ids)}
    a = np.array([order[frozenset((int(u), int(v)))] for u, v in zip(cd, an)])
    assert np.array_equal(net.forces[a, 0], fn)
    assert np.array_equal(net.forces[a, 1], -ft)
    # the global force on the candidate agrees with the file's (fn n + ft t), frames differ by ~1e-5
    f_j = _global_forces(net)[a]
    nl = np.array([[float(r["nx"]), float(r["ny"])] for r in rows])
    tl = np.array([[float(r["tx"]), float(r["ty"])] for r in rows])
    f_file = fn[:, None] * nl + ft[:, None] * tl
    sign = np.where(body_id[net.pairs[a, 1]] == cd, 1.0, -1.0)
    assert np.allclose(f_j, sign[:, None] * f_file, rtol=0, atol=1e-4 * fn.max())
    # friction: disks 0.4, walls 0 (summary.json)
    assert np.all(net.mu[net.is_wall_contact] == 0.0) and np.all(net.mu[~net.is_wall_contact] == 0.4)
    assert net.meta["contact_status"]["noctc"] == sum(r["status"] == "noctc" for r in rows)


def test_lmgc90_loaded_argument(tmp_path: Path) -> None:
    net = read(DATA / "lmgc90_2d_N1000", loaded=["right"])
    kinds = {w.name: w.dofs for w in net.boundaries}
    assert kinds["right"] == ("loaded", "fixed") and kinds["top"] == ("fixed", "fixed")
    assert net.boundaries[3].load[0] < 0
    fixed = read(DATA / "lmgc90_2d_N1000", loaded=())
    assert all(w.dofs == ("fixed", "fixed") for w in fixed.boundaries)
    # without summary.json nothing says which wall is loaded: every wall fixed, recorded
    for name in ("particles.csv", "contacts.csv"):
        shutil.copy(DATA / "lmgc90_2d_N1000" / name, tmp_path / name)
    bare = read(tmp_path)
    assert bare.meta["load_source"] == "none" and all(w.dofs == ("fixed", "fixed") for w in bare.boundaries)


# -------------------------------------------------------------- snapshots
def test_multi_snapshot_dump(tmp_path: Path) -> None:
    src = DATA / "lammps_3d_N500"
    for name in ("particles.dump", "contacts.dump"):
        text = (src / name).read_text()
        first = text.replace("ITEM: TIMESTEP\n46802\n", "ITEM: TIMESTEP\n100\n", 1)
        if name == "particles.dump":  # the early snapshot has other velocities
            lines = first.splitlines()
            lines[9] = " ".join(lines[9].split()[:6] + ["1.0", "2.0", "3.0"])
            first = "\n".join(lines) + "\n"
        (tmp_path / name).write_text(first + text)
    last = read(tmp_path)
    assert last.meta["timestep"] == 46802
    early = read(tmp_path, timestep=100)
    assert early.meta["timestep"] == 100
    assert np.array_equal(early.velocities[0], [1.0, 2.0, 3.0])
    assert not np.array_equal(last.velocities[0], [1.0, 2.0, 3.0])


# ------------------------------------------------------------- round trips
def test_lammps_dump_round_trip(tmp_path: Path) -> None:
    net = read(DATA / "lammps_3d_N500")
    write(net, tmp_path / "out", format="lammps")
    back = read(tmp_path / "out", mu=0.4)
    assert np.array_equal(back.positions, net.positions)
    assert np.array_equal(back.radii, net.radii) and np.array_equal(back.masses, net.masses)
    assert np.array_equal(back.ids, net.ids) and np.array_equal(back.pairs, net.pairs)
    assert np.allclose(back.forces, net.forces, rtol=0, atol=1e-12 * np.abs(net.forces).max())
    assert np.allclose(back.gaps, net.gaps, rtol=0, atol=1e-15)
    assert back.cell is not None and net.cell is not None
    assert np.allclose(back.cell.stress, net.cell.stress, rtol=1e-12)


def test_lammps_dump_round_trip_2d(tmp_path: Path) -> None:
    net = read(DATA / "lammps_2d_N500")
    write(net, tmp_path / "out", format="lammps")
    back = read(tmp_path / "out")
    assert back.dim == 2
    assert np.array_equal(back.positions, net.positions)
    assert np.allclose(back.forces, net.forces, rtol=0, atol=1e-12 * np.abs(net.forces).max())


def test_lammps_dump_ids_are_positive(tmp_path: Path) -> None:
    """A network with ids 0..n-1 is written with LAMMPS ids 1..n (LAMMPS rejects 0)."""
    net = read(DATA / "lammps_2d_N500")
    zero_based = net.replace(ids=np.arange(net.n_particles))
    write(zero_based, tmp_path / "out", format="lammps")
    atoms, _, _ = _dump(tmp_path / "out" / "particles.dump")
    contacts, _, _ = _dump(tmp_path / "out" / "contacts.dump")
    assert atoms[:, 0].min() == 1 and np.array_equal(atoms[:, 0], np.arange(1, net.n_particles + 1))
    assert np.array_equal(contacts[:, :2] - 1, zero_based.pairs)
    back = read(tmp_path / "out")
    assert np.array_equal(back.pairs, net.pairs) and np.array_equal(back.ids, zero_based.ids + 1)


@pytest.mark.parametrize("case", ["lmgc90_2d_N1000", "yade_3d_N500"])
@pytest.mark.parametrize("fmt,name", [("csv", "tables"), (None, "p.npz"), (None, "p.json"), (None, "p.graphml")])
def test_exact_formats_keep_dem_networks(tmp_path: Path, case: str, fmt: str | None, name: str) -> None:
    from test_io_native import assert_same_network

    net = read(DATA / case)
    write(net, tmp_path / name, format=fmt)
    assert_same_network(net, read(tmp_path / name))


def test_csv_layout(tmp_path: Path) -> None:
    net = read(DATA / "lmgc90_2d_N1000")
    write(net, tmp_path, format="csv")
    parts = np.loadtxt(tmp_path / "particles.csv", delimiter=",", skiprows=2)
    assert parts.shape == (1000, 12)  # id x y radius mass inertia vx vy w fx fy tz
    head = (tmp_path / "contacts.csv").read_text().splitlines()[1]
    assert head == "i,j,nx,ny,cx,cy,gap,mu,sx,sy,rn,rt"
    cont = np.loadtxt(tmp_path / "contacts.csv", delimiter=",", skiprows=2)
    assert np.array_equal(cont[:, 10], net.forces[:, 0])
    assert np.array_equal(cont[:, :2].astype(int), net.pairs)


def test_vtk_legacy(tmp_path: Path) -> None:
    net = read(DATA / "lmgc90_2d_N1000")
    write(net, tmp_path / "n.vtk")
    lines = (tmp_path / "n.vtk").read_text().splitlines()
    assert lines[0].startswith("# vtk DataFile Version") and lines[3] == "DATASET POLYDATA"
    n_pts = int(lines[4].split()[1])
    n_wall = int(net.is_wall_contact.sum())
    assert n_pts == net.n_particles + n_wall  # wall contacts end at their contact point
    pts = np.array([[float(v) for v in ln.split()] for ln in lines[5:5 + n_pts]])
    assert np.array_equal(pts[: net.n_particles, :2], net.positions) and not np.any(pts[:, 2])
    k = 5 + n_pts
    assert lines[k] == f"LINES {net.n_contacts} {3 * net.n_contacts}"
    conn = np.array([[int(v) for v in ln.split()] for ln in lines[k + 1:k + 1 + net.n_contacts]])
    assert np.all(conn[:, 0] == 2)
    pp = ~net.is_wall_contact
    assert np.array_equal(conn[pp, 1:], net.pairs[pp])
    start = lines.index("SCALARS normal_force double 1") + 2
    fn = np.array([float(v) for v in lines[start:start + net.n_contacts]])
    assert np.array_equal(fn, net.forces[:, 0])
    start = lines.index("SCALARS radius double 1") + 2
    rad = np.array([float(v) for v in lines[start:start + n_pts]])
    assert np.array_equal(rad[: net.n_particles], net.radii) and not np.any(rad[net.n_particles:])


def test_vtp_xml_periodic(tmp_path: Path) -> None:
    net = read(DATA / "lammps_3d_N500")
    write(net, tmp_path / "n.vtp")
    root = ET.parse(tmp_path / "n.vtp").getroot()
    piece = root.find("PolyData/Piece")
    assert piece is not None
    n_shift = int(np.any(net.shifts != 0, axis=1).sum())
    assert int(piece.get("NumberOfPoints")) == net.n_particles + n_shift
    assert int(piece.get("NumberOfLines")) == net.n_contacts

    def array(section: str, name: str) -> np.ndarray:
        node = piece.find(f"{section}/DataArray[@Name='{name}']")
        assert node is not None and node.text is not None
        return np.array(node.text.split(), dtype=float)

    pts = array("Points", "Points").reshape(-1, 3)
    assert np.array_equal(pts[: net.n_particles], net.positions)
    conn = array("Lines", "connectivity").astype(int).reshape(-1, 2)
    # no line crosses the cell: every line is as long as the minimum-image branch vector
    length = np.linalg.norm(pts[conn[:, 1]] - pts[conn[:, 0]], axis=1)
    assert np.allclose(length, np.linalg.norm(net.branch_vectors, axis=1), rtol=1e-12)
    force = array("CellData", "force").reshape(-1, 3)
    assert np.allclose(force, _global_forces(net), rtol=0, atol=1e-12)


def test_lammps_data_file(tmp_path: Path) -> None:
    net = read(DATA / "yade_3d_N500")
    write(net, tmp_path / "p.data")
    text = (tmp_path / "p.data").read_text().splitlines()
    assert "500 atoms" in text and "1 atom types" in text
    start = text.index("Atoms # sphere") + 2
    atoms = np.array([ln.split() for ln in text[start:start + 500]], dtype=float)
    assert np.array_equal(atoms[:, 0].astype(int), net.ids)
    assert np.array_equal(atoms[:, 2], 2 * net.radii)
    assert np.allclose(atoms[:, 3] * 4 / 3 * np.pi * (atoms[:, 2] / 2) ** 3, net.masses, rtol=1e-14)
    assert np.array_equal(atoms[:, 4:7], net.positions)
    box = [ln.split() for ln in text if ln.endswith("xlo xhi")][0]
    assert float(box[1]) - float(box[0]) == pytest.approx(net.cell.lengths[0])
    assert "Velocities" in text


def test_convert_command(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from contactopt.cli import main

    out = tmp_path / "y.npz"
    assert main(["convert", str(DATA / "yade_3d_N500"), str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["format_in"] == "yade" and doc["network"]["n_contacts"] == 948
    assert doc["static_imbalance"]["max"] > 0.3 and doc["format_out"] == "npz"
    assert cio.read(out).n_contacts == 948
    assert main(["convert", str(out), str(tmp_path / "y.graph.json"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["format_out"] == "node-link"  # the longest suffix, not ".json"
    assert main(["convert", str(DATA / "lmgc90_2d_N1000"), str(tmp_path / "l.npz"), "--option",
                 'loaded=["left"]']) == 0
    assert cio.read(tmp_path / "l.npz").boundaries[2].dofs == ("loaded", "fixed")
    assert main(["convert", str(DATA / "yade_3d_N500"), str(tmp_path / "y.xyz")]) == 2
    assert "cannot infer the format" in capsys.readouterr().err


# ------------------------------------------------------- static problems
SAMPLES = ["lammps_2d_N500", "lammps_3d_N500", "liggghts_3d_N500", "yade_3d_N500", "lmgc90_2d_N1000"]


@pytest.mark.parametrize("case", SAMPLES)
def test_fresh_dem_packing_is_a_static_problem(case: str, record_property: pytest.RecordProperty) -> None:
    """Read as is, each sample is a well-posed static problem: frictionless it is
    infeasible with a certificate checked here (H^T v >= 0, F.v > 0); with
    friction the nearest admissible forces exist, satisfy equilibrium, and
    their distance to the file's forces is measured."""
    from contactopt.assembly import equilibrium_matrix, load_vector
    from contactopt.static import solve_static

    net = read(DATA / case)
    res = solve_static(net, formulation="feasibility", friction=False)
    if res.status == "infeasible":
        assert res.mechanism is not None
        H, F = equilibrium_matrix(net, False), load_vector(net, False)
        u = H.T @ res.mechanism.v
        assert u.min() >= -1e-9 * np.abs(u).max()
        assert F @ res.mechanism.v > 0
    else:
        assert res.status == "solved" and res.equilibrium_residual() < 1e-6
    near = cio.nearest_admissible(net, friction=True)
    assert near["status"] == "solved"
    assert near["equilibrium_residual"] < 1e-6
    record_property("nearest_distance", near["distance"])
    record_property("nearest_max_normal_change", near["max_normal_change"])
    print(f"{case}: frictionless {res.status}; nearest admissible forces at relative distance "
          f"{near['distance']:.3g}, max |dN| = {near['max_normal_change']:.3g} <N>")


@pytest.mark.parametrize("case", ["lammps_2d_N500", "liggghts_3d_N500", "yade_3d_N500"])
def test_min_compliance_against_file_forces(case: str, record_property: pytest.RecordProperty) -> None:
    """Minimum-compliance forces with the DEM stiffness k_n (params.json) are in
    equilibrium; they differ from the file's forces by a self-stress (docs/design.md
    section 3), whose size is measured and reported, not asserted away."""
    from contactopt.assembly import equilibrium_matrix, load_vector
    from contactopt.static import solve_static

    net = read(DATA / case)
    kn, kt = net.meta["params"]["kn"], net.meta["params"]["kt"]  # the DEM springs
    res = solve_static(net, formulation="min_compliance", friction=True,
                       options={"stiffness": kn, "tangential_stiffness": kt})
    assert res.status == "solved"
    assert res.equilibrium_residual() < 1e-6
    H, F = equilibrium_matrix(net, True), load_vector(net, True)
    r_mc = res.r
    assert np.abs(H @ r_mc.ravel() + F).max() < 1e-6 * net.forces[:, 0].mean()
    diff = r_mc[:, 0] - net.forces[:, 0]
    rel = float(np.linalg.norm(diff) / np.linalg.norm(net.forces[:, 0]))
    record_property("min_compliance_relative_difference", rel)
    print(f"{case}: |N_min_compliance - N_file| / |N_file| = {rel:.3g}, max {np.abs(diff).max() / net.forces[:, 0].mean():.3g} <N>")
    assert np.isfinite(rel)


def test_lammps_data_round_trip(tmp_path: Path) -> None:
    """read_data files come back: positions, radii, ids, velocities, spins exactly,
    masses to round-off (through the density), the periodic box from the header."""
    from test_io_native import _decorate

    from contactopt.library import random_network

    net = _decorate(random_network(n=27, dim=3, seed=8, boundary="periodic"), 8)
    write(net, tmp_path / "p.data")
    back = read(tmp_path / "p.data")
    assert back.meta["format"] == "lammps-data" and back.n_contacts == 0
    for name in ("positions", "radii", "ids", "velocities", "spins"):
        assert np.array_equal(getattr(back, name), getattr(net, name)), name
    assert np.allclose(back.masses, net.masses, rtol=1e-15)
    assert back.cell is not None and net.cell is not None
    assert np.array_equal(back.cell.lo, net.cell.lo) and np.array_equal(back.cell.hi, net.cell.hi)
    flat = _decorate(random_network(n=16, dim=2, seed=9, boundary="walls"), 9)
    write(flat, tmp_path / "f.data")
    back2 = read(tmp_path / "f.data")
    assert back2.dim == 2 and back2.cell is None
    assert np.array_equal(back2.positions, flat.positions) and np.array_equal(back2.spins, flat.spins)
    with pytest.raises(FormatError, match="3D file read as 2D"):
        read(tmp_path / "p.data", dim=2)


def test_lammps_density_column_and_diameter(tmp_path: Path) -> None:
    """Atom dumps with 'diameter' and 'density' instead of 'radius' and 'mass',
    columns in another order: found by name."""
    atoms, _, _ = _dump(DATA / "lammps_3d_N500" / "particles.dump")
    src = (DATA / "lammps_3d_N500" / "particles.dump").read_text().splitlines()
    rho = atoms[:, 5] / (4 / 3 * np.pi * atoms[:, 4] ** 3)
    out = src[:8] + ["ITEM: ATOMS x y z density diameter id"]
    out += [f"{r[1]:.17g} {r[2]:.17g} {r[3]:.17g} {q:.17g} {2 * r[4]:.17g} {int(r[0])}" for r, q in zip(atoms, rho)]
    (tmp_path / "particles.dump").write_text("\n".join(out) + "\n")
    shutil.copy(DATA / "lammps_3d_N500" / "contacts.dump", tmp_path / "contacts.dump")
    net = read(tmp_path, mu=0.4)
    ref = read(DATA / "lammps_3d_N500")
    assert np.array_equal(net.positions, ref.positions) and np.array_equal(net.ids, ref.ids)
    assert np.allclose(net.radii, ref.radii, rtol=1e-15) and np.allclose(net.masses, ref.masses, rtol=1e-13)
    assert np.array_equal(net.forces[:, 0], ref.forces[:, 0])
    assert net.meta["mu_source"] == "argument"
