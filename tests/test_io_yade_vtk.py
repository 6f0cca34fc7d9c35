"""YADE VTKExporter files (format yade-vtk) and the legacy ASCII VTK parser.

The sample (tests/data/yade_vtk_3d, made by its make_sample.py in YADE 2023.02a)
holds one relaxed periodic packing written three ways: VTKExporter files with
ids (vtk/), without ids (vtk_plain/), and the tables of the yade reader
(tables/). The files' numbers are parsed here by plain line splitting.
"""

from __future__ import annotations

import json
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest

import contactopt.io as cio
from contactopt.assembly import body_residuals, dof_map, equilibrium_matrix, load_vector
from contactopt.errors import FormatError
from contactopt.io import read, sniff, static_imbalance
from contactopt.io._vtk_legacy import read_legacy_vtk
from contactopt.io.yade_vtk import read_yade_vtk
from contactopt.library import square_packing
from contactopt.network import ContactNetwork, PeriodicCell

DATA = Path(__file__).parent / "data" / "yade_vtk_3d"
SPHERES = "packing-spheres-00000000.vtk"
INTRS = "packing-intrs-00000000.vtk"
CELL = "packing-periCell-00000001.vtk"


def _block(path: Path, header: str) -> tuple[int, np.ndarray]:
    """(1-based line of the header, rows) of a VTKExporter array, by plain splitting:
    ``POINTS n`` rows follow the header; ``SCALARS name`` rows follow its
    LOOKUP_TABLE line; ``VECTORS name`` rows follow the header. The row count is
    the POINTS/POINT_DATA/CELL_DATA count declared before it."""
    lines = path.read_text().splitlines()
    k = next(i for i, line in enumerate(lines) if line.startswith(header + " ") or line == header)
    n = 0
    for line in lines[:k + 1]:
        if line.split()[:1] in (["POINTS"], ["POINT_DATA"], ["CELL_DATA"]):
            n = int(line.split()[1])
    skip = 2 if header.startswith("SCALARS") else 1
    rows = np.array([[float(v) for v in line.split()] for line in lines[k + skip:k + skip + n]])
    return k + 1, rows


def _line_of(path: Path, header: str) -> int:
    """1-based line of the first line starting with ``header``."""
    return next(k + 1 for k, line in enumerate(path.read_text().splitlines()) if line.startswith(header))


def _cell_size() -> list[float]:
    return json.loads((DATA / "tables" / "cell.json").read_text())["size"]


def _copy(sub: str, tmp_path: Path) -> Path:
    dest = tmp_path / sub
    shutil.copytree(DATA / sub, dest)
    return dest


def _edit(path: Path, line: int, text: str) -> None:
    """Replace 1-based line ``line`` of ``path`` by ``text``."""
    lines = path.read_text().splitlines()
    lines[line - 1] = text
    path.write_text("\n".join(lines) + "\n")


def _pair_lookup(net: ContactNetwork) -> dict[tuple[int, int], tuple[int, bool]]:
    """(id_a, id_b) -> (contact index, whether the network's j is id_b)."""
    out = {}
    for a, (i, j) in enumerate(net.pairs):
        out[(int(net.ids[i]), int(net.ids[j]))] = (a, True)
        out[(int(net.ids[j]), int(net.ids[i]))] = (a, False)
    return out


@pytest.fixture(scope="module")
def net() -> ContactNetwork:
    return read(DATA / "vtk")


@pytest.fixture(scope="module")
def tables() -> ContactNetwork:
    return read(DATA / "tables")


# ------------------------------------------------------------ against the files
def test_spheres_against_raw_file(net: ContactNetwork) -> None:
    path = DATA / "vtk" / SPHERES
    _, x = _block(path, "POINTS")
    _, r = _block(path, "SCALARS radius")
    _, ids = _block(path, "SCALARS id")
    _, m = _block(path, "SCALARS mass")
    _, v = _block(path, "VECTORS vel")
    _, w = _block(path, "VECTORS angVel")
    assert net.meta["format"] == "yade-vtk"
    assert net.n_particles == x.shape[0] == 200
    assert np.array_equal(net.positions, x)
    assert np.array_equal(net.radii, r[:, 0])
    assert np.array_equal(net.ids, ids[:, 0].astype(int))
    assert np.array_equal(net.masses, m[:, 0])
    assert np.array_equal(net.velocities, v) and np.array_equal(net.spins, w)
    assert 3.7e-3 <= net.radii.min() and net.radii.max() <= 7.5e-3
    # the periodic cell from the periCell file: corner 2 is hSize * (1, 1, 1)
    corner = np.array([float(c) for c in (DATA / "vtk" / CELL).read_text().splitlines()[8].split()])
    assert net.cell is not None and np.all(net.cell.periodic)
    assert np.array_equal(net.cell.lo, np.zeros(3)) and np.array_equal(net.cell.hi, corner)
    assert np.allclose(corner, _cell_size(), rtol=5e-6, atol=0)
    assert net.meta["params"]["mu"] == 0.4
    assert "6 significant digits" in net.meta["precision"]


def test_interactions_against_raw_file(net: ContactNetwork) -> None:
    path = DATA / "vtk" / INTRS
    _, ends = _block(path, "POINTS")
    _, id1 = _block(path, "SCALARS id1")
    _, id2 = _block(path, "SCALARS id2")
    _, fn = _block(path, "SCALARS fn")
    _, ft = _block(path, "VECTORS ft")
    _, cp = _block(path, "VECTORS cp")
    _, mu = _block(path, "SCALARS mu")
    assert net.n_contacts == fn.shape[0] == ends.shape[0] // 2 == 401
    lookup = _pair_lookup(net)
    found = [lookup[(int(u), int(w))] for u, w in zip(id1[:, 0], id2[:, 0])]
    a = np.array([f[0] for f in found])
    j_is_2 = np.array([f[1] for f in found])
    assert sorted(a.tolist()) == list(range(net.n_contacts))  # each contact once
    assert np.array_equal(net.forces[a, 0], fn[:, 0])
    assert np.array_equal(net.mu[a], mu[:, 0]) and np.all(mu == 0.4)
    # tangential force on j: -ft on id2, +ft when the network's j is id1 (ft is
    # perpendicular to n up to the %g rounding, which the projection drops)
    f_t = np.einsum("akl,ak->al", net.basis[a, 1:], net.forces[a, 1:])
    expected = np.where(j_is_2[:, None], -ft, ft)
    assert np.allclose(f_t, expected, rtol=0, atol=2e-5 * np.abs(ft).max())
    # the second end point is id2 at the image the network uses, seen from id1's end point
    assert net.cell is not None
    L = net.cell.lengths
    b_file = ends[1::2] - ends[0::2]
    b_net = np.where(j_is_2[:, None], 1.0, -1.0) * net.branch_vectors[a]
    assert np.allclose(b_file, b_net, rtol=0, atol=1e-6)
    assert np.count_nonzero(np.any(net.shifts != 0, axis=1)) > 50  # many contacts cross the cell
    # contact points: the file's, moved by whole cell periods
    periods = (cp - net.points[a]) / L
    assert np.allclose(periods, np.round(periods), rtol=0, atol=1e-5)
    mid = net.positions[net.pairs[:, 1]] + net.shifts * L - (net.radii[net.pairs[:, 1]] + net.gaps / 2)[:, None] * net.normals
    assert np.abs(net.points - mid).max() < 1e-6


def test_imbalance_reported_and_independent(net: ContactNetwork) -> None:
    """meta reports the static imbalance; the per-particle net force equals the
    sum of the file's forces (fn n + shearForce on id2, the opposite on id1)."""
    path = DATA / "vtk" / INTRS
    _, ends = _block(path, "POINTS")
    _, id1 = _block(path, "SCALARS id1")
    _, id2 = _block(path, "SCALARS id2")
    _, fn = _block(path, "SCALARS fn")
    _, ft = _block(path, "VECTORS ft")
    n = ends[1::2] - ends[0::2]
    n /= np.linalg.norm(n, axis=1)[:, None]
    f2 = fn * n - ft
    tangential = f2 - np.einsum("ak,ak->a", f2, n)[:, None] * n
    f2 = fn * n + tangential  # the projection on the tangent plane drops ft's rounding residue
    index = {int(i): k for k, i in enumerate(net.ids)}
    total = np.zeros((net.n_particles, 3))
    np.add.at(total, [index[int(u)] for u in id2[:, 0]], f2)
    np.add.at(total, [index[int(u)] for u in id1[:, 0]], -f2)
    g = body_residuals(net, net.forces, friction=True)
    rows = dof_map(net, True).particle_translation
    assert np.allclose(g[rows], total, rtol=0, atol=1e-4 * fn.mean())
    imb = static_imbalance(net)
    reported = net.meta["static_imbalance"]
    assert reported["max"] == pytest.approx(imb.max)
    assert reported["max"] == pytest.approx(np.abs(total).max() / fn.mean(), rel=0.05)
    assert 1e-5 < imb.max < 1e-2  # relaxed to an unbalanced force of 1e-4 (params.json)
    assert net.meta["params"]["unbalanced"] < 1e-4


def test_vtk_and_tables_agree(net: ContactNetwork, tables: ContactNetwork) -> None:
    """Same state read from the VTK files (%g) and the tables (repr)."""
    assert tables.meta["format"] == "yade"
    assert np.array_equal(net.ids + 1, tables.ids)  # the tables' ids are YADE ids + 1
    assert np.allclose(net.positions, tables.positions, rtol=5e-6, atol=1e-12)
    assert np.allclose(net.radii, tables.radii, rtol=5e-6, atol=0)
    assert np.allclose(net.masses, tables.masses, rtol=5e-6, atol=0)
    assert np.array_equal(net.pairs, tables.pairs) and np.array_equal(net.shifts, tables.shifts)
    scale = np.linalg.norm(tables.forces, axis=1)[:, None]
    assert np.all(np.abs(net.forces - tables.forces) <= 1e-5 * scale)
    assert net.cell is not None and tables.cell is not None
    assert np.allclose(net.cell.lengths, tables.cell.lengths, rtol=5e-6, atol=0)
    assert np.allclose(net.cell.stress, tables.cell.stress, rtol=0, atol=1e-5 * np.abs(tables.cell.stress).max())
    p = np.trace(net.cell.stress) / 3
    assert abs(p - 1e5) < 1e3  # compressed to 1e5 Pa
    assert net.meta["static_imbalance"]["max"] == pytest.approx(tables.meta["static_imbalance"]["max"], rel=0.1)


def test_matching_by_position(net: ContactNetwork) -> None:
    """No ids in vtk_plain: the end points are matched to the spheres by position
    modulo the cell given as cell=; force vectors are projected on the normals."""
    plain = read(DATA / "vtk_plain", cell=_cell_size())
    assert plain.meta["format"] == "yade-vtk"
    assert "matched by position" in plain.meta["ids"] and "modulo the periodic cell" in plain.meta["ids"]
    assert plain.meta["cell_source"] == "argument"
    assert plain.meta["normal_force_field"] == "normalForce" and plain.meta["tangential_field"] == "shearForce"
    assert np.array_equal(plain.ids, np.arange(200))
    assert np.array_equal(plain.pairs, net.pairs) and np.array_equal(plain.shifts, net.shifts)
    assert np.array_equal(plain.positions, net.positions)
    scale = np.linalg.norm(net.forces, axis=1)[:, None]
    assert np.all(np.abs(plain.forces - net.forces) <= 1e-5 * scale)
    _, nf = _block(DATA / "vtk_plain" / INTRS, "VECTORS normalForce")
    assert np.allclose(np.sort(plain.forces[:, 0]), np.sort(np.linalg.norm(nf, axis=1)), rtol=1e-5, atol=0)
    assert plain.meta["mu_source"] == "default (no mu given)" and np.all(plain.mu == 0)
    # without the cell the unwrapped end points match no sphere
    with pytest.raises(FormatError, match=r"packing-intrs-00000000.vtk: line \d+: first end point .* matches no "
                                          r"sphere: .* a periodic packing needs the periCell file or cell="):
        read(DATA / "vtk_plain")
    # the %g rounding (~1e-7 m here) is larger than 1e-9 radii
    with pytest.raises(FormatError, match=r"more than tol=1e-09 times its radius"):
        read(DATA / "vtk_plain", cell=_cell_size(), tol=1e-9)
    with pytest.raises(FormatError, match=r"is within tol=3 radii of two spheres .* export the ids"):
        read(DATA / "vtk_plain", cell=_cell_size(), tol=3.0)


def test_sniff_and_folders(tmp_path: Path) -> None:
    for name in (SPHERES, INTRS, CELL):
        assert sniff(DATA / "vtk" / name) == "yade-vtk"
    assert sniff(DATA / "vtk" / "params.json") == "aux"
    assert sniff(DATA / "tables" / "contacts_raw.csv") == "yade"
    assert read(DATA / "tables").meta["format"] == "yade"
    own = cio.write(square_packing(2), tmp_path / "own.vtk")
    assert sniff(own) == "vtk"
    cps = tmp_path / "packing-cps-00000000.vtk"
    cps.write_text("# vtk DataFile Version 3.0.\ncomment\nASCII\n\nDATASET POLYDATA\nPOINTS 1 double\n0 0 0\n")
    assert sniff(cps) == "aux"
    d = _copy("vtk", tmp_path)
    shutil.copy(cps, d)
    back = read(d)
    assert back.meta["ignored_files"] == [str(d / cps.name)]
    assert back.n_contacts == 401
    assert cio.FORMATS["yade-vtk"].writer is None


def test_snapshots(tmp_path: Path, net: ContactNetwork) -> None:
    """A series of exports in one folder: spheres and interactions paired by
    number (default the last), the periCell numbered N + 1 (else N)."""
    d = _copy("vtk", tmp_path)
    assert read(d).meta["snapshot"] == 0
    line = _line_of(d / INTRS, "SCALARS fn") + 2
    for name in (SPHERES, INTRS):
        shutil.copy(d / name, d / name.replace("00000000", "00000001"))
    _edit(d / INTRS.replace("00000000", "00000001"), line, "123.5")  # snapshot 1 differs in its first force
    cell2 = d / CELL.replace("00000001", "00000002")
    shutil.copy(d / CELL, cell2)
    last = read(d)
    assert last.meta["snapshot"] == 1 and last.meta["files"][2] == str(cell2)
    assert str(d / SPHERES) in last.meta["ignored_files"] and str(d / CELL) in last.meta["ignored_files"]
    # a wrong cell for snapshot 1 shows in the end points
    lines = cell2.read_text().splitlines()
    cell2.write_text("\n".join(lines[:6] + [" ".join(repr(2 * float(v)) for v in row.split()) for row in lines[6:14]]
                               + lines[14:]) + "\n")
    with pytest.raises(FormatError, match=r"packing-intrs-00000001.vtk: line \d+: first end point .* the spheres and "
                                          "interactions files are not of the same state"):
        read(d)
    first = read(d, snapshot=0)
    assert first.meta["files"] == [str(d / SPHERES), str(d / INTRS), str(d / CELL)]
    assert first.forces[0, 0] != 123.5 and 123.5 in last.forces[:, 0]
    with pytest.raises(FormatError, match=r"snapshot: no spheres and interactions files numbered 7; available: \[0, 1\]"):
        read(d, snapshot=7)
    shutil.copy(d / SPHERES, d / "other-spheres-00000001.vtk")
    with pytest.raises(FormatError, match=r"two spheres files numbered 1: .* pass the files of one export"):
        read(d)


def test_cell_argument_checked_against_file(tmp_path: Path) -> None:
    L = np.array(_cell_size())
    assert read(DATA / "vtk", cell=L).meta["cell_source"] == "argument"
    with pytest.raises(FormatError, match=r"cell: \[.*\] disagrees with the periodic-cell file .* 6 significant"):
        read(DATA / "vtk", cell=L * 1.001)
    d = _copy("vtk", tmp_path)
    _edit(d / CELL, 12, "0.01 0.0648902 0")  # hSize * (0, 1, 0) with a shear
    with pytest.raises(FormatError, match=r"hSize .* is not a positive diagonal matrix; only rectangular"):
        read(d)


@pytest.mark.parametrize("friction", [False, True])
def test_read_packing_is_a_static_problem(net: ContactNetwork, friction: bool,
                                          record_property: pytest.RecordProperty) -> None:
    """solve_static on the read network: a feasible solution that satisfies
    equilibrium, or infeasible with a certificate checked here (H^T v >= 0 on
    the frictionless normals, F . v > 0)."""
    from contactopt.static import solve_static

    res = solve_static(net, formulation="feasibility", friction=friction)
    if res.status == "infeasible":
        assert res.mechanism is not None and not friction
        H, F = equilibrium_matrix(net, False), load_vector(net, False)
        u = H.T @ res.mechanism.v
        assert u.min() >= -1e-9 * np.abs(u).max()
        assert F @ res.mechanism.v > 0
    else:
        assert res.status == "solved"
        assert res.equilibrium_residual() < 1e-6
        H, F = equilibrium_matrix(net, friction), load_vector(net, friction)
        assert np.abs(H @ res.r[:, : 3 if friction else 1].ravel() + F).max() < 1e-6 * net.forces[:, 0].mean()
        assert np.all(res.r[:, 0] >= -1e-9 * net.forces[:, 0].mean())
    record_property("status", res.status)
    if friction:
        near = cio.nearest_admissible(net, friction=True)
        assert near["status"] == "solved" and near["equilibrium_residual"] < 1e-6
        record_property("nearest_distance", near["distance"])


def test_swapped_interactions(tmp_path: Path, net: ContactNetwork) -> None:
    """YADE lists id1 < id2; the same interactions listed the other way round
    (end points, ids swapped, ft on the other body) give the same network:
    the pair order, the tangential sign and the contact points' frame follow."""
    d = _copy("vtk", tmp_path)
    lines = (d / INTRS).read_text().splitlines()
    first = _line_of(d / INTRS, "POINTS")  # rows first+1 .. first+802
    for k in range(first, first + 802, 2):
        lines[k], lines[k + 1] = lines[k + 1], lines[k]
    i1, i2 = lines.index("SCALARS id1 double 1"), lines.index("SCALARS id2 double 1")
    lines[i1], lines[i2] = "SCALARS id2 double 1", "SCALARS id1 double 1"
    ft = lines.index("VECTORS ft double")
    for k in range(ft + 1, ft + 402):
        lines[k] = " ".join(v[1:] if v.startswith("-") else "-" + v for v in lines[k].split())
    (d / INTRS).write_text("\n".join(lines) + "\n")
    back = read(d)
    for name in ("pairs", "shifts", "normals", "gaps", "forces", "mu"):
        assert np.array_equal(getattr(back, name), getattr(net, name)), name
    assert np.allclose(back.points, net.points, rtol=0, atol=1e-12)


def test_other_field_names(tmp_path: Path, net: ContactNetwork) -> None:
    """forceN (|normalForce|) for the normal force, no tangential array, mu= over the file's mu."""
    d = _copy("vtk", tmp_path)
    _edit(d / INTRS, _line_of(d / INTRS, "SCALARS fn"), "SCALARS forceN double 1")
    _edit(d / INTRS, _line_of(d / INTRS, "VECTORS ft"), "VECTORS ftx double")
    other = read(d, mu=0.3)
    assert other.meta["normal_force_field"] == "forceN" and "taken as repulsive" in other.meta["conventions"]
    assert other.meta["tangential_field"] is None and "ftx" in other.meta["unused_fields"]
    assert np.array_equal(other.forces[:, 0], net.forces[:, 0]) and not np.any(other.forces[:, 1:])
    assert other.meta["mu_source"] == "argument" and np.all(other.mu == 0.3)
    assert net.meta["mu_source"].endswith("array 'mu'")


# ------------------------------------------------------------------ bad files
def test_truncated_points(tmp_path: Path) -> None:
    d = _copy("vtk", tmp_path)
    lines = (d / SPHERES).read_text().splitlines()
    del lines[200:205]  # five sphere centres gone, POINTS still says 200
    (d / SPHERES).write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError, match=r"packing-spheres-00000000.vtk: line 6: POINTS: expected 600 values, found "
                                          r"only 585 before POINT_DATA on line 203 \(truncated array"):
        read(d)
    d2 = _copy("vtk_plain", tmp_path / "b")
    text = (d2 / INTRS).read_text().splitlines()
    (d2 / INTRS).write_text("\n".join(text[:1500]) + "\n")  # cut inside the normal forces
    with pytest.raises(FormatError, match=r"line 1214: CELL_DATA VECTORS 'normalForce': expected 1203 values, the "
                                          r"file ends after 858 \(truncated file"):
        read(d2, cell=_cell_size())


def test_count_mismatch(tmp_path: Path) -> None:
    d = _copy("vtk", tmp_path)
    _edit(d / SPHERES, _line_of(d / SPHERES, "POINT_DATA"), "POINT_DATA 199")
    with pytest.raises(FormatError, match=r"line 208: POINT_DATA 199, but POINTS \(line 6\) declares 200 points"):
        read(d)
    d = _copy("vtk", tmp_path / "b")
    _edit(d / INTRS, 1212, "CELL_DATA 400")
    with pytest.raises(FormatError, match=r"line 1212: CELL_DATA 400, but the file has 401 cells \(LINES 401 on line "
                                          "809\\)"):
        read(d)
    d = _copy("vtk", tmp_path / "c")
    _edit(d / INTRS, 809, "LINES 401 1202")
    with pytest.raises(FormatError, match=r"line 1210: LINES: more values than the 1202 declared on line 809"):
        read(d)


def test_binary_file(tmp_path: Path) -> None:
    d = _copy("vtk", tmp_path)
    body = struct.pack(">3d", 0.01, 0.02, 0.03) + b"\xff\xfe"
    (d / SPHERES).write_bytes(b"# vtk DataFile Version 3.0\nbinary\nBINARY\nDATASET POLYDATA\nPOINTS 1 double\n" + body)
    with pytest.raises(FormatError, match=r"packing-spheres-00000000.vtk: line 3: BINARY legacy VTK file; only ASCII "
                                          "legacy files are read"):
        read_yade_vtk(sorted(d.iterdir()))
    assert sniff(d / SPHERES) is None


def test_unknown_id(tmp_path: Path) -> None:
    d = _copy("vtk", tmp_path)
    line, _ = _block(d / INTRS, "SCALARS id2")
    _edit(d / INTRS, line + 2 + 7, "999")  # interaction 7
    with pytest.raises(FormatError, match=rf"packing-intrs-00000000.vtk: line {line + 9}, column 'id2': id 999 is not "
                                          r"in the particle table .*packing-spheres-00000000.vtk"):
        read(d)


def test_ids_and_positions_must_agree(tmp_path: Path) -> None:
    d = _copy("vtk", tmp_path)
    _edit(d / SPHERES, 7, "0.01 0.01 0.01")  # sphere id 0 moved
    with pytest.raises(FormatError, match=r"end point .* from the centre of sphere id 0 .* the spheres and "
                                          "interactions files are not of the same state"):
        read(d)
    d = _copy("vtk", tmp_path / "b")
    _edit(d / INTRS, _line_of(d / INTRS, "SCALARS id1"), "SCALARS idA double 1")
    line = _line_of(d / INTRS, "SCALARS id2")
    with pytest.raises(FormatError, match=rf"line {line}: array 'id2' without its partner; export both id1 and id2"):
        read(d)


def test_large_ids(tmp_path: Path) -> None:
    d = _copy("vtk", tmp_path)
    line = _line_of(d / SPHERES, "SCALARS id") + 2 + 4  # sphere 4
    _edit(d / SPHERES, line, "1.23457e+06")
    with pytest.raises(FormatError, match=rf"line {line}, array 'id': id 1234570 is above 999999, which VTKExporter's "
                                          "%g rounds; export without ids"):
        read(d)


def test_missing_radius(tmp_path: Path) -> None:
    d = _copy("vtk", tmp_path)
    line, _ = _block(d / SPHERES, "SCALARS radius")
    _edit(d / SPHERES, line, "SCALARS size double 1")
    with pytest.raises(FormatError, match=r"packing-spheres-00000000.vtk: line 6: a spheres file without a 'radius' "
                                          r"array \(POINT_DATA arrays \['size', 'id', 'mass', 'vel', 'angVel'\]\)"):
        read_yade_vtk(sorted(d.iterdir()))


def test_nan(tmp_path: Path) -> None:
    d = _copy("vtk", tmp_path)
    line, _ = _block(d / INTRS, "SCALARS fn")
    _edit(d / INTRS, line + 5, "nan")
    with pytest.raises(FormatError, match=rf"packing-intrs-00000000.vtk: line {line + 5}: CELL_DATA SCALARS 'fn': "
                                          r"non-finite value 'nan'; expected finite numbers"):
        read(d)


def test_no_normal_force(tmp_path: Path) -> None:
    d = _copy("vtk", tmp_path)
    line, _ = _block(d / INTRS, "SCALARS fn")
    _edit(d / INTRS, line, "SCALARS kn double 1")
    with pytest.raises(FormatError, match=r"expected a spheres file .* and an interactions file .* a normal force array "
                                          r"fn/normalForce/forceN\), got 1 spheres, 0 intrs, 1 periCell"):
        read_yade_vtk(sorted(d.iterdir()))


# --------------------------------------------------------------- the parser
def test_legacy_parser_layouts(tmp_path: Path) -> None:
    """Free-format values, VTK 5 offsets, FIELD, TENSORS, NORMALS, lookup and
    colour tables, METADATA; lines recorded per tuple."""
    text = """# vtk DataFile Version 5.1
layouts
ASCII
DATASET POLYDATA
POINTS 4 float
0 0 0 1 0 0
0 1 0
1 1 1
METADATA
INFORMATION 0

LINES 3 4
OFFSETS vtktypeint64
0 2 4
CONNECTIVITY vtktypeint64
0 1 2 3
POINT_DATA 4
SCALARS s double 2
LOOKUP_TABLE default
1 2 3 4 5 6 7 8
NORMALS n float
1 0 0 0 1 0 0 0 1 1 0 0
COLOR_SCALARS c 1
0.1 0.2 0.3 0.4
CELL_DATA 2
TENSORS t double
1 2 3 4 5 6 7 8 9
9 8 7 6 5 4 3 2 1
FIELD extra 2
a 1 2 int
5 6
b 3 2 double
1 2 3
4 5 6
LOOKUP_TABLE lut 1
0 0 0 1
"""
    p = tmp_path / "x.vtk"
    p.write_text(text)
    v = read_legacy_vtk(p)
    assert v.version == "5.1" and v.dataset == "POLYDATA" and v.n_points == 4 and v.n_cells == 2
    assert np.array_equal(v.points[3], [1, 1, 1]) and v.point_lines.tolist() == [6, 6, 7, 8]
    lines = v.cells["LINES"]
    assert lines.sizes.tolist() == [2, 2] and lines.connectivity.tolist() == [0, 1, 2, 3]
    assert np.array_equal(v.point_data["s"].values, np.arange(1, 9).reshape(4, 2))
    assert v.point_data["n"].kind == "NORMALS" and v.point_data["c"].values.shape == (4, 1)
    assert np.array_equal(v.cell_data["t"].values[1], np.arange(9, 0, -1))
    assert v.cell_data["a"].dtype == "int" and v.cell_data["a"].values[:, 0].tolist() == [5, 6]
    assert v.cell_data["b"].lines.tolist() == [33, 34]
    assert v.lookup_tables["lut"].shape == (1, 4)
    bad = tmp_path / "bad.vtk"
    bad.write_text(text.replace("9 8 7", "9 x 7"))
    with pytest.raises(FormatError, match=r"bad.vtk: line 28: CELL_DATA TENSORS 't': 'x' is not a number"):
        read_legacy_vtk(bad)
    bad.write_text(text.replace("0 1 2 3\n", "0 1 2 7\n"))
    with pytest.raises(FormatError, match=r"line 16: LINES: cell 1 refers to point 7; expected 0..3 \(4 points\)"):
        read_legacy_vtk(bad)
    bad.write_text(text.replace("DATASET POLYDATA", "DATASET STRUCTURED_POINTS"))
    with pytest.raises(FormatError, match=r"line 4: DATASET STRUCTURED_POINTS is not read; expected one of "
                                          r"\['POLYDATA', 'UNSTRUCTURED_GRID'\]"):
        read_legacy_vtk(bad)
    bad.write_text("# not vtk\n")
    with pytest.raises(FormatError, match=r"line 1: expected '# vtk DataFile Version x.y'"):
        read_legacy_vtk(bad)


def test_legacy_parser_reads_contactopt_vtk(tmp_path: Path) -> None:
    """contactopt's own writer's file parses: points, lines and arrays as written."""
    from contactopt.library import random_network

    src = random_network(n=27, dim=3, seed=8, boundary="periodic")
    path = cio.write(src, tmp_path / "own.vtk")
    v = read_legacy_vtk(path)
    assert v.n_points >= src.n_particles and len(v.cells["LINES"]) == src.n_contacts
    assert np.array_equal(v.points[: src.n_particles], src.positions)
    assert np.array_equal(v.point_data["radius"].values[: src.n_particles, 0], src.radii)
    assert np.array_equal(v.cell_data["i"].values[:, 0], src.pairs[:, 0])


# ------------------------------------------------- contactopt's own .vtk read back
def test_own_vtk_round_trip_periodic(tmp_path: Path) -> None:
    """network -> write_vtk -> read_vtk keeps what the file holds: particles
    (positions, radii, ids, velocities) and contacts (pairs, normals, gaps, mu,
    shifts, points, forces); the cell comes back from cell=."""
    from test_io_native import _periodic_2d

    src = _periodic_2d()
    path = cio.write(src, tmp_path / "p.vtk")
    assert sniff(path) == "vtk"
    with pytest.raises(FormatError, match=r"p.vtk: line \d+: contact \d+ ends at a periodic image of body \d+; the VTK "
                                          r"file holds no cell: pass cell=PeriodicCell"):
        read(path)
    back = read(path, cell=src.cell)
    assert back.meta["format"] == "vtk" and back.dim == 2
    for name in ("positions", "radii", "ids", "velocities", "pairs", "normals", "gaps", "mu", "shifts", "points"):
        assert np.array_equal(getattr(back, name), getattr(src, name)), name
    assert np.any(back.shifts != 0)
    assert back.forces is not None and src.forces is not None
    assert np.array_equal(back.forces[:, 0], src.forces[:, 0])
    assert np.allclose(back.forces, src.forces, rtol=0, atol=1e-14 * np.abs(src.forces).max())
    assert "masses" in back.meta["not_in_file"] and "cell (given as cell=)" in back.meta["not_in_file"]
    with pytest.raises(FormatError, match=r"every image of body \d+ in the cell"):
        read(path, cell=PeriodicCell(src.cell.lo, src.cell.hi * 1.01, src.cell.periodic))  # type: ignore[union-attr]


def test_own_vtk_round_trip_walls(tmp_path: Path) -> None:
    """Walls come back as fixed planar walls on the same planes."""
    from test_io_native import _walls_3d

    src = _walls_3d()
    cio.write(src, tmp_path / "w.vtk")
    back = read(tmp_path)  # the folder holds one contactopt .vtk
    assert back.dim == 3 and back.n_boundaries == src.n_boundaries
    for name in ("positions", "radii", "ids", "velocities", "pairs", "normals", "gaps", "mu", "points"):
        assert np.array_equal(getattr(back, name), getattr(src, name)), name
    for w_back, w_src in zip(back.boundaries, src.boundaries):
        assert np.array_equal(w_back.normal, w_src.normal)
        assert abs(float(np.dot(w_back.point - w_src.point, w_src.normal))) < 1e-12
        assert w_back.dofs == ("fixed",) * 3
    assert np.allclose(back.forces, src.forces, rtol=0, atol=1e-14 * np.abs(src.forces).max())
    # a wall whose contacts disagree on the normal is not a plane
    sq = cio.write(square_packing(3), tmp_path / "square.vtk")  # 3 contacts per wall
    assert read(sq).n_boundaries == 4 and read(sq).forces is None
    v = read_legacy_vtk(sq)
    first_wall = np.flatnonzero(v.cell_data["wall"].values[:, 0] == 1)[0]
    body = v.cell_data["i"].values[:, 0]
    a = int(np.flatnonzero(body == body[first_wall])[1])  # the wall's second contact
    _edit(sq, int(v.cell_data["normal"].lines[a]), "0.6 0.8 0.0")
    with pytest.raises(FormatError, match=r"boundary body \d+'s contacts have different normals \(a cylinder\?\); the "
                                          "VTK file holds no boundary geometry"):
        read(sq)


def test_own_vtk_keeps_the_force_unit(tmp_path: Path) -> None:
    """The title line holds the force unit (LMGC90 2D forces are per unit thickness, N/m); a file written
    without it reads in N, and says so."""
    src = read(DATA.parent / "lmgc90_2d_N1000")
    assert src.force_unit == "N/m"
    path = cio.write(src, tmp_path / "unit.vtk")
    back = read(path)
    assert back.force_unit == "N/m"
    assert not any("force unit" in item for item in back.meta["not_in_file"])
    text = path.read_text().split("\n")
    text[1] = text[1].replace("forces in N/m, ", "")
    old = tmp_path / "old.vtk"
    old.write_text("\n".join(text))
    legacy = read(old)
    assert legacy.force_unit == "N" and "force unit (N assumed)" in legacy.meta["not_in_file"]
