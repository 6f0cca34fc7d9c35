"""LIGGGHTS wall contacts (``compute wall/gran/local``): a real LIGGGHTS export of
spheres in a box of plane meshes under gravity (tests/data/liggghts_walls_3d),
read and checked against the raw dumps and the STL geometry of the run."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from contactopt.bodies import Wall
from contactopt.errors import FormatError
from contactopt.io import read, static_imbalance

CASE = Path(__file__).parent / "data" / "liggghts_walls_3d"
NAMES = ["bottom", "xlo", "xhi", "ylo", "yhi", "top"]


def _rows(path: Path) -> np.ndarray:
    return np.loadtxt(path, skiprows=9, ndmin=2)


def _stl_plane(name: str) -> tuple[np.ndarray, np.ndarray]:
    """A point and the unit normal of a planar STL of the run (``move`` of the top plate ignored)."""
    verts = np.array([[float(v) for v in line.split()[1:]] for line in
                      (CASE / "input" / f"{name}.stl").read_text().splitlines() if line.strip().startswith("vertex")])
    n = np.cross(verts[1] - verts[0], verts[2] - verts[0])
    return verts[0], n / np.linalg.norm(n)


@pytest.fixture(scope="module")
def net():  # type: ignore[no-untyped-def]
    return read(CASE)


def _copy(tmp_path: Path) -> Path:
    d = tmp_path / "case"
    shutil.copytree(CASE, d, ignore=shutil.ignore_patterns("input"))
    return d


def test_wall_contacts_against_raw_dump(net) -> None:  # type: ignore[no-untyped-def]
    pairs_raw, walls_raw = _rows(CASE / "contacts.dump"), _rows(CASE / "walls.dump")
    atoms = _rows(CASE / "particles.dump")
    assert net.meta["format"] == "liggghts" and net.n_boundaries == 6
    assert (net.n_particles, net.n_contacts) == (atoms.shape[0], pairs_raw.shape[0] + walls_raw.shape[0])
    wall = net.is_wall_contact
    assert wall.sum() == walls_raw.shape[0]
    # wall rows keep the file's order after the pair rows
    a = np.flatnonzero(wall)
    idx = {int(u): k for k, u in enumerate(net.ids)}
    assert np.array_equal(net.pairs[a, 1], [idx[int(p)] for p in walls_raw[:, 8]])
    assert np.array_equal(net.pairs[a, 0] - net.n_particles, walls_raw[:, 6].astype(int))
    cp, x, fn, ft, delta = walls_raw[:, 0:3], walls_raw[:, 3:6], walls_raw[:, 9:12], walls_raw[:, 12:15], walls_raw[:, 15]
    assert np.array_equal(net.points[a], cp)
    assert np.array_equal(net.gaps[a], -delta)
    n = (x - cp) / np.linalg.norm(x - cp, axis=1)[:, None]
    assert np.allclose(net.normals[a], n, rtol=0, atol=1e-9)
    assert np.allclose(net.forces[a, 0], np.einsum("ak,ak->a", fn, n), rtol=0, atol=1e-12)
    # the global force on the particle is the file's force_normal + force_tangential
    f_on_p = np.einsum("akl,ak->al", net.basis[a], net.forces[a])
    assert np.allclose(f_on_p, fn + ft, rtol=0, atol=1e-9 * np.abs(fn).max())
    assert net.forces[a, 0].min() > 0  # every wall contact repulsive


def test_walls_inferred_from_contact_points_match_the_stl_geometry(net) -> None:  # type: ignore[no-untyped-def]
    assert [b.name for b in net.boundaries] == NAMES
    centre = net.positions.mean(axis=0)
    for k, b in enumerate(net.boundaries[:5]):  # the fixed meshes were never moved
        p, n = _stl_plane(NAMES[k])
        assert abs(abs(b.normal @ n) - 1.0) < 1e-12
        assert abs((b.point - p) @ n) < 1e-12
        assert (centre - b.point) @ b.normal > 0  # normals point into the box
        assert b.dofs == ("fixed",) * 3
    top = net.boundaries[5]
    assert np.allclose(top.normal, [0, 0, -1], atol=1e-12)
    rows = net.pairs[:, 0] == net.n_particles + 5
    assert np.allclose((net.points[rows] - top.point) @ top.normal, 0.0, atol=1e-12)
    assert {w["name"]: w["n_contacts"] for w in net.meta["walls"]} == {
        NAMES[m]: int((_rows(CASE / "walls.dump")[:, 6] == m).sum()) for m in range(6)}


def test_loaded_top_carries_the_file_reaction_and_gravity_loads_the_particles(net) -> None:  # type: ignore[no-untyped-def]
    walls_raw = _rows(CASE / "walls.dump")
    top = net.boundaries[5]
    assert top.dofs == ("fixed", "fixed", "loaded")
    on_top = walls_raw[:, 6] == 5
    reaction_z = float((walls_raw[on_top, 11] + walls_raw[on_top, 14]).sum())  # force of the plate on its particles
    assert top.load[2] == pytest.approx(reaction_z, rel=1e-12)
    assert reaction_z < 0  # the plate pushes down
    assert np.allclose(net.loads, net.masses[:, None] * np.array([0.0, 0.0, -9.81]), rtol=1e-15)
    # gravity matters: without it the file's forces are far out of balance
    flat = read(CASE, gravity=[0.0, 0.0, 0.0])
    with_g, without_g = static_imbalance(net), static_imbalance(flat)
    assert without_g.median > 10 * with_g.median
    print(f"liggghts walls: imbalance median {with_g.median:.2e} / max {with_g.max:.2e} <N> with gravity, "
          f"median {without_g.median:.2e} without; top plate load {top.load[2]:.4g} N")


def test_fresh_packing_with_walls_is_a_static_problem(net) -> None:  # type: ignore[no-untyped-def]
    from contactopt.assembly import equilibrium_matrix, load_vector
    from contactopt.io import nearest_admissible
    from contactopt.static import solve_static

    res = solve_static(net, formulation="feasibility", friction=False)
    assert res.status == "infeasible" and res.mechanism is not None  # a frictional pile under gravity
    H, F = equilibrium_matrix(net, False), load_vector(net, False)
    u = H.T @ res.mechanism.v
    assert u.min() >= -1e-9 * np.abs(u).max() and F @ res.mechanism.v > 0
    fr = solve_static(net, formulation="feasibility", friction=True)
    assert fr.status == "solved" and fr.equilibrium_residual() < 1e-6 and fr.cone_violation() < 1e-6
    near = nearest_admissible(net, friction=True)
    assert near["status"] == "solved" and near["equilibrium_residual"] < 1e-6
    kn, kt = net.meta["params"]["kn"], net.meta["params"]["kt"]  # the DEM springs
    mc = solve_static(net, formulation="min_compliance", friction=True,
                      options={"stiffness": kn, "tangential_stiffness": kt})
    assert mc.status == "solved" and mc.equilibrium_residual() < 1e-6
    rel = float(np.linalg.norm(mc.r[:, 0] - net.forces[:, 0]) / np.linalg.norm(net.forces[:, 0]))
    print(f"liggghts walls: nearest admissible at relative distance {near['distance']:.3g}; "
          f"|N_min_compliance - N_file| / |N_file| = {rel:.3g}")
    assert np.isfinite(rel)


def test_loaded_by_index_or_name_and_explicit_walls(net) -> None:  # type: ignore[no-untyped-def]
    by_index = read(CASE, loaded=[5])
    assert by_index.boundaries[5].load[2] == net.boundaries[5].load[2]
    none = read(CASE, loaded=[])
    assert all(b.dofs == ("fixed",) * 3 for b in none.boundaries)
    p, n = _stl_plane("bottom")
    given = read(CASE, walls={0: Wall(p, n, name="floor")})
    assert given.boundaries[0].name == "floor" and given.meta["walls"][0]["source"] == "argument"
    assert np.array_equal(given.forces, net.forces)
    with pytest.raises(FormatError, match=r"walls\.dump: line \d+: the contact point of mesh 0 \(bottom\) is not on"):
        read(CASE, walls={"bottom": Wall(p + [0, 0, 1e-3], n)})
    with pytest.raises(FormatError, match=r"line \d+: the contact of mesh 0 \(bottom\) pushes along .* the wall given "
                                          r"for it has the normal \[-?0\.0, -?0\.0, -1\.0\]"):
        read(CASE, walls={0: Wall(p, -n)})
    with pytest.raises(FormatError, match=r"loaded: mesh\(es\) \[7\] have no contact"):
        read(CASE, loaded=[7])
    with pytest.raises(FormatError, match=r"loaded: unknown mesh 'lid'"):
        read(CASE, loaded=["lid"])
    with pytest.raises(FormatError, match=r"gravity: expected 3 finite components .* got \[0, -9\.81\]"):
        read(CASE, gravity=[0, -9.81])


def test_bent_mesh_becomes_one_wall_per_plane_unless_loaded(tmp_path: Path) -> None:
    """Relabel the xlo contacts as mesh 0: mesh 0 is then an L of two planes."""
    d = _copy(tmp_path)
    lines = (d / "walls.dump").read_text().splitlines(keepends=True)
    out = []
    for line in lines[:9]:
        out.append(line)
    for line in lines[9:]:
        v = line.split()
        if v[6] == "1":
            v[6] = "0"
        out.append(" ".join(v) + "\n")
    (d / "walls.dump").write_text("".join(out))
    net = read(d, loaded=[])
    names = [b.name for b in net.boundaries]
    assert "bottom:1" in names and "bottom:2" in names and "xlo" not in names
    normals = {b.name: tuple(np.round(b.normal, 12)) for b in net.boundaries}
    assert {normals["bottom:1"], normals["bottom:2"]} == {(0.0, 0.0, 1.0), (1.0, 0.0, 0.0)}
    with pytest.raises(FormatError, match=r"loaded mesh 0 \(bottom\): its contacts lie on 2 planes"):
        read(d, loaded=["bottom"])


def test_bad_wall_dumps(tmp_path: Path) -> None:
    d = _copy(tmp_path)
    text = (d / "walls.dump").read_text()
    lines = text.splitlines(keepends=True)
    v = lines[12].split()
    v[8] = "9999"
    (d / "walls.dump").write_text("".join(lines[:12]) + " ".join(v) + "\n" + "".join(lines[13:]))
    with pytest.raises(FormatError, match=r"walls\.dump: line 13, column 'c_wgl\[9\]': id 9999 is not in the particle"):
        read(d)
    (d / "walls.dump").write_text(text.replace("ITEM: TIMESTEP\n", "ITEM: TIMESTEP\n1", 1))
    with pytest.raises(FormatError, match=r"walls\.dump.*timestep"):
        read(d)
    box = [ln for ln in text.splitlines() if ln.startswith("-0.001 0.041")][0]
    (d / "walls.dump").write_text(text.replace(box, "-0.002 0.041", 1))
    with pytest.raises(FormatError, match=r"mismatched snapshots: .*particles\.dump and .*walls\.dump have different "
                                          r"boxes"):
        read(d)
    (d / "walls.dump").write_text(text)
    with pytest.raises(FormatError, match=r"wall_computes\['wgl'\]: unknown wall/gran/local keyword 'forces'"):
        read(d, wall_computes={"wgl": "pos id forces"})
    with pytest.raises(FormatError, match=r"no column gives 'fnx'"):
        read(d, wall_computes={"wgl": "pos id force_tangential force delta"})


def test_cli_reads_the_export_folder_with_options(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from contactopt.cli import main

    assert main(["solve", str(CASE), "--friction", "--formulation", "feasibility", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["result"]["status"] == "solved" and doc["network"]["n_contacts"] > 0
    files = [str(CASE / f) for f in ("particles.dump", "contacts.dump", "walls.dump")]  # no params.json
    assert main(["analyse", *files, "--option", "gravity=[0, 0, -9.81]", "--option", "loaded=[5]", "--json",
                 "--n-boot", "5"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["network"]["n_boundaries"] == 6
    out = tmp_path / "walls.npz"
    assert main(["convert", *files, str(out), "--option", 'wall_names=["b", "w", "e", "s", "n", "lid"]',
                 "--option", 'loaded=["lid"]']) == 0
    back = read(out)
    assert back.boundaries[5].name == "lid" and back.boundaries[5].dofs == ("fixed", "fixed", "loaded")
    assert back.meta["gravity"] is None and np.all(back.loads == 0)
    assert main(["solve", str(CASE), "--option", "loaded=[\"lid\"]"]) == 2
    assert "unknown mesh 'lid'" in capsys.readouterr().err
    assert main(["compare", str(CASE), "--from", "lammps"]) == 2  # a wall dump is no LAMMPS pair dump
    assert "contactopt compare" in capsys.readouterr().err


def test_wall_dump_with_fewer_keywords_is_still_liggghts(tmp_path: Path) -> None:
    """A wall compute without force_tangential (13 columns, not 16) is recognised by its
    single compute, and its contacts carry no tangential force."""
    d = _copy(tmp_path)
    lines = (d / "walls.dump").read_text().splitlines()
    head = lines[:8] + ["ITEM: ENTRIES " + " ".join(f"c_wgl[{k}]" for k in range(1, 14))]
    rows = [" ".join(v[:12] + v[15:16]) for v in (ln.split() for ln in lines[9:])]
    (d / "walls.dump").write_text("\n".join(head + rows) + "\n")
    net = read(d, wall_computes={"wgl": "pos id force_normal delta"})
    full = read(CASE)
    wall = net.is_wall_contact
    assert net.meta["format"] == "liggghts" and wall.sum() == full.is_wall_contact.sum()
    assert np.all(net.forces[wall, 1:] == 0)
    assert np.array_equal(net.forces[wall, 0], full.forces[full.is_wall_contact, 0])
