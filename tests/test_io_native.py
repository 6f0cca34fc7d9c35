"""contactopt's own files (npz, JSON) and networkx graphs keep every field."""

from __future__ import annotations

import json
from pathlib import Path

import networkx as nx
import numpy as np
import pytest

from contactopt.bodies import Cylinder, Wall
from contactopt.errors import FormatError, OptionError
from contactopt.io import graph, native, read, sniff, write
from contactopt.library import random_network
from contactopt.network import ContactNetwork, PeriodicCell


def _decorate(net: ContactNetwork, seed: int) -> ContactNetwork:
    """Give every optional field a distinct, non-default value."""
    rng = np.random.default_rng(seed)
    n_p, n_c, d = net.n_particles, net.n_contacts, net.dim
    n_rot = 1 if d == 2 else 3
    forces = np.column_stack([rng.uniform(0.1, 2.0, n_c), rng.normal(size=(n_c, d - 1)) * 0.1])
    return net.replace(
        masses=rng.uniform(1.0, 2.0, n_p),
        inertia=rng.uniform(0.1, 0.2, n_p),
        velocities=rng.normal(size=(n_p, d)),
        spins=rng.normal(size=(n_p, n_rot)),
        ids=rng.permutation(np.arange(100, 100 + 3 * n_p))[:n_p],
        loads=rng.normal(size=(n_p, d)),
        torques=rng.normal(size=(n_p, n_rot)),
        mu=rng.uniform(0.0, 0.5, n_c),
        forces=forces,
        meta={"name": "decorated", "seed": seed, "nested": {"values": [1.5, -2.0], "bound": float("inf")},
              "flag": True, "nothing": None},
    )


def _periodic_2d() -> ContactNetwork:
    net = random_network(n=25, dim=2, seed=3, boundary="periodic")
    stress = np.array([[1.5, 0.25], [0.25, 0.75]])
    assert net.cell is not None
    cell = PeriodicCell(net.cell.lo, net.cell.hi, net.cell.periodic, stress)
    return _decorate(net.replace(cell=cell), 3)


def _walls_3d() -> ContactNetwork:
    return _decorate(random_network(n=27, dim=3, seed=4, boundary="walls"), 4)


def _cylinder_3d() -> ContactNetwork:
    pos = np.array([[0.0, 0.0, 0.5], [0.0, 0.0, 1.5], [0.55, 0.0, 1.0]])
    rad = np.array([0.5, 0.5, 0.45])
    cyl = Cylinder([0, 0, 0], [0, 0, 1], 1.0, dofs=("fixed", "fixed", "loaded"), load=[0, 0, -3.0],
                   mass=7.0, name="drum")
    floor = Wall([0, 0, 0], [0, 0, 1], dofs="driven", velocity=[0, 0, 0.1], name="floor")
    net = ContactNetwork(pos, rad, [[0, 1], [3, 2], [4, 0]], boundaries=[cyl, floor],
                         normals=None, meta={"case": "cylinder"})
    return _decorate(net, 5)


def _mixed_2d() -> ContactNetwork:
    """Periodic in x, walls in y, no prescribed stress, no forces."""
    pos = np.array([[0.5, 0.5], [1.45, 0.55], [3.6, 0.5]])
    rad = np.full(3, 0.5)
    cell = PeriodicCell([0.0, 0.0], [4.0, 2.0], [True, False])
    walls = [Wall([0, 0], [0, 1], name="bottom"),
             Wall([0, 2.0], [0, -1], dofs=("fixed", "loaded"), load=[0, -1.0], mass=2.0, name="top")]
    return ContactNetwork(pos, rad, [[0, 1], [0, 2], [3, 0], [3, 1]], boundaries=walls, cell=cell)


NETWORKS = {"periodic_2d": _periodic_2d, "walls_3d": _walls_3d, "cylinder_3d": _cylinder_3d, "mixed_2d": _mixed_2d}

FIELDS = ("positions", "radii", "masses", "inertia", "velocities", "spins", "ids", "loads", "torques",
          "pairs", "normals", "points", "gaps", "mu", "shifts")


def assert_same_network(a: ContactNetwork, b: ContactNetwork) -> None:
    """Every field equal, bit for bit."""
    assert a.dim == b.dim
    for name in FIELDS:
        x, y = getattr(a, name), getattr(b, name)
        assert x.shape == y.shape, name
        assert x.dtype.kind == y.dtype.kind, name
        assert np.array_equal(x, y), name
    assert (a.forces is None) == (b.forces is None)
    if a.forces is not None:
        assert np.array_equal(a.forces, b.forces)
    assert [w.to_dict() for w in a.boundaries] == [w.to_dict() for w in b.boundaries]
    assert (a.cell is None) == (b.cell is None)
    if a.cell is not None:
        assert a.cell.to_dict() == b.cell.to_dict()
    assert a.meta == b.meta


@pytest.mark.parametrize("case", sorted(NETWORKS))
@pytest.mark.parametrize("suffix", [".npz", ".json", ".graph.json", ".graphml"])
def test_round_trip_keeps_every_field(tmp_path: Path, case: str, suffix: str) -> None:
    net = NETWORKS[case]()
    path = tmp_path / f"net{suffix}"
    write(net, path)
    back = read(path)
    assert_same_network(net, back)


@pytest.mark.parametrize("case", sorted(NETWORKS))
def test_networkx_round_trip(case: str) -> None:
    net = NETWORKS[case]()
    G = graph.to_networkx(net)
    assert_same_network(net, graph.from_networkx(G))


def test_networkx_attributes() -> None:
    net = _walls_3d()
    G = graph.to_networkx(net)
    assert G.number_of_nodes() == net.n_bodies
    assert G.number_of_edges() == net.n_contacts
    p = 5
    assert G.nodes[p]["position"] == net.positions[p].tolist()
    assert G.nodes[p]["radius"] == net.radii[p]
    assert G.nodes[p]["mass"] == net.masses[p]
    assert G.nodes[p]["wall"] is False
    walls = [n for n, w in G.nodes(data="wall") if w]
    assert walls == list(range(net.n_particles, net.n_bodies))
    top = G.nodes[net.n_bodies - 1]
    assert top["boundary"]["dofs"] == ["fixed", "fixed", "loaded"] and top["name"] == "hi2"
    a = 7
    i, j = net.pairs[a]
    e = G.edges[int(i), int(j)]
    assert e["normal"] == net.normals[a].tolist()
    assert e["forces"] == net.forces[a].tolist()
    assert e["normal_force"] == net.forces[a, 0]
    # the degree of a particle is its number of contacts
    assert G.degree[p] == int(np.sum(net.pairs == p))


def test_periodic_multigraph_for_two_images() -> None:
    # in a cell 2.2 wide, disks of radius 0.6 one apart touch through two images
    pos = np.array([[0.5, 1.0], [1.6, 1.0]])
    cell = PeriodicCell([0, 0], [2.2, 5.0], [True, False])
    net = ContactNetwork(pos, [0.6, 0.6], [[0, 1], [0, 1]], shifts=[[0, 0], [-1, 0]], cell=cell)
    G = graph.to_networkx(net)
    assert isinstance(G, nx.MultiGraph) and G.number_of_edges() == 2
    assert_same_network(net, graph.from_networkx(G))


def test_npz_layout(tmp_path: Path) -> None:
    """The archive holds the documented entries with the network's values."""
    net = _periodic_2d()
    write(net, tmp_path / "p.npz")
    with np.load(tmp_path / "p.npz", allow_pickle=False) as data:
        assert str(data["format"]) == "contactopt-network"
        assert int(data["version"]) == 1
        assert data["positions"].shape == (net.n_particles, 2)
        assert np.array_equal(data["cell_stress"], [[1.5, 0.25], [0.25, 0.75]])
        assert data["pairs"].dtype == np.int64
        assert json.loads(str(data["meta"]))["nested"]["bound"] == {"$float": "inf"}
        assert np.array_equal(data["forces"], net.forces)


def test_json_layout_is_strict(tmp_path: Path) -> None:
    net = _walls_3d()
    write(net, tmp_path / "w.json")
    text = (tmp_path / "w.json").read_text()
    assert "Infinity" not in text  # strict JSON: fixed walls' infinite mass is tagged
    doc = json.loads(text)
    assert doc["format"] == "contactopt-network" and doc["dim"] == 3
    assert doc["boundaries"][0]["mass"] == {"$float": "inf"}
    assert doc["contacts"]["pairs"] == net.pairs.tolist()
    assert len(doc["particles"]["radii"]) == net.n_particles


def test_writes_are_atomic(tmp_path: Path) -> None:
    net = _mixed_2d()
    path = tmp_path / "keep.json"
    write(net, path)
    before = path.read_bytes()
    bad = net.replace(meta={"obj": object()})
    with pytest.raises(FormatError, match="cannot store a value of type object"):
        write(bad, path)
    assert path.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.json"]


def test_sniff(tmp_path: Path) -> None:
    net = _mixed_2d()
    for name, fmt in (("a.npz", "npz"), ("a.json", "json"), ("a.graph.json", "node-link"), ("a.graphml", "graphml")):
        write(net, tmp_path / name)
        assert sniff(tmp_path / name) == fmt
    # a node-link file is recognised by content, whatever its name
    (tmp_path / "other.json").write_text((tmp_path / "a.graph.json").read_text())
    assert sniff(tmp_path / "other.json") == "node-link"


def test_truncated_npz(tmp_path: Path) -> None:
    path = tmp_path / "t.npz"
    write(_periodic_2d(), path)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(FormatError, match=r"t\.npz: cannot be read as a \.npz archive.*truncated"):
        read(path)


def test_foreign_npz(tmp_path: Path) -> None:
    path = tmp_path / "f.npz"
    np.savez(path, x=np.arange(3))
    with pytest.raises(FormatError, match=r"f\.npz: not a contactopt network file \(no 'format' entry"):
        native.read_npz(path)


def test_npz_missing_entry(tmp_path: Path) -> None:
    path = tmp_path / "m.npz"
    write(_mixed_2d(), path)
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files if k != "radii"}
    np.savez(path, **arrays)
    with pytest.raises(FormatError, match=r"entries \['radii'\] are missing"):
        read(path)


def test_npz_inconsistent_content(tmp_path: Path) -> None:
    path = tmp_path / "c.npz"
    write(_mixed_2d(), path)
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    arrays["radii"] = -arrays["radii"]
    np.savez(path, **arrays)
    with pytest.raises(FormatError, match=r"c\.npz: the stored network is inconsistent: radii: particle 0"):
        read(path)


def test_truncated_json(tmp_path: Path) -> None:
    path = tmp_path / "t.json"
    write(_mixed_2d(), path)
    text = path.read_text()
    path.write_text(text[: len(text) - 40])
    with pytest.raises(FormatError, match=r"t\.json: not valid JSON at line 1, column \d+"):
        native.read_json(path)


def test_foreign_json(tmp_path: Path) -> None:
    path = tmp_path / "f.json"
    path.write_text('{"size": [1, 2, 3]}')
    with pytest.raises(FormatError, match=r"f\.json: not a contactopt network file \(no 'format' key"):
        native.read_json(path)
    with pytest.raises(FormatError, match=r"cannot infer the format.*f\.json: aux"):
        read(path)


def test_json_wrong_version(tmp_path: Path) -> None:
    path = tmp_path / "v.json"
    write(_mixed_2d(), path)
    doc = json.loads(path.read_text())
    doc["version"] = 99
    path.write_text(json.dumps(doc))
    with pytest.raises(FormatError, match="unsupported contactopt file version 99"):
        read(path)


def test_truncated_graphml(tmp_path: Path) -> None:
    path = tmp_path / "t.graphml"
    write(_mixed_2d(), path)
    text = path.read_text()
    path.write_text(text[: len(text) // 2])
    with pytest.raises(FormatError, match=r"t\.graphml: cannot be read as GraphML"):
        read(path)


def test_foreign_graph() -> None:
    G = nx.path_graph(3)
    with pytest.raises(FormatError, match="not a contactopt graph"):
        graph.from_networkx(G)


def test_front_door_errors(tmp_path: Path) -> None:
    net = _mixed_2d()
    with pytest.raises(FormatError, match=r"cannot infer the format of 'x\.xyz' from its suffix"):
        write(net, "x.xyz")
    with pytest.raises(OptionError, match=r"unknown format 'nope'; available: \["):
        write(net, tmp_path / "x.npz", format="nope")
    with pytest.raises(FormatError, match="no such file or folder"):
        read(tmp_path / "missing.npz")
    (tmp_path / "notes.txt").write_text("hello\n")
    with pytest.raises(FormatError, match=r"no known format; notes\.txt: unknown"):
        read(tmp_path / "notes.txt")
    with pytest.raises(FormatError, match="folder .* does not exist"):
        write(net, tmp_path / "nowhere" / "x.npz")


def test_read_folder(tmp_path: Path) -> None:
    net = _periodic_2d()
    write(net, tmp_path / "net.npz")
    (tmp_path / "params.json").write_text('{"kn": 1}')
    assert_same_network(net, read(tmp_path))
