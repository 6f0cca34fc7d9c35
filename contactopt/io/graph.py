"""networkx graphs of contact networks, and their node-link JSON and GraphML files.

The graph
---------
:func:`to_networkx` returns an undirected :class:`networkx.Graph` (a
:class:`networkx.MultiGraph` when a periodic cell is so small that one body
pair touches through two images). Node ``b`` is body ``b`` of the network.

Node attributes
    * every node: ``kind`` (``"particle"`` or ``"wall"`` / ``"cylinder"``),
      ``wall`` (bool: True for boundary bodies);
    * particles: ``position`` (list of d floats), ``radius``, ``mass``,
      ``inertia``, ``velocity`` (d), ``spin`` (1 | 3), ``user_id`` (the id of the source file),
      ``load`` (d), ``torque`` (1 | 3);
    * boundary bodies: ``boundary``, the body's record
      (:meth:`contactopt.Wall.to_dict`: geometry, DOF kinds, load, velocity,
      mass, name) and ``name``.

Edge attributes (one edge per contact)
    ``contact`` (index in the network's contact order), ``i`` and ``j`` (the
    ordered pair: the graph is undirected but the normal points from i to j),
    ``normal``, ``point``, ``gap``, ``mu``, ``shift`` (periodic image, d
    ints), ``forces`` (local reaction ``(r_n, r_t...)``, absent when the network
    carries no forces) and ``normal_force`` (r_n, for graph algorithms).

Graph attributes
    ``contactopt`` (format tag and version), ``dim``, ``cell``
    (:meth:`contactopt.PeriodicCell.to_dict` or None), ``meta``,
    ``has_forces``.

Files
-----
* node-link JSON (:func:`write_node_link` / :func:`read_node_link`):
  :func:`networkx.node_link_data` with ``edges="links"``, floats written
  exactly, infinities tagged as in :mod:`contactopt.io._files`;
* GraphML (:func:`write_graphml` / :func:`read_graphml`): GraphML only holds
  scalars, so every list- or dict-valued attribute (``position``, ``normal``,
  ``boundary``, the graph's ``cell`` and ``meta``...) is stored as a JSON
  string; scalars stay typed GraphML values (floats exact, ``repr``).
"""

from __future__ import annotations

from pathlib import Path
from typing import IO, Any

import networkx as nx
import numpy as np
from numpy.typing import NDArray

from ..bodies import boundary_from_dict
from ..errors import FormatError, NetworkError
from ..network import ContactNetwork, PeriodicCell
from ._files import PathLike, atomic_path, atomic_write, from_json, to_json

__all__ = [
    "to_networkx",
    "from_networkx",
    "write_node_link",
    "read_node_link",
    "write_graphml",
    "read_graphml",
    "GRAPH_TAG",
]

GRAPH_TAG = "contactopt-network-graph/1"


def to_networkx(network: ContactNetwork) -> nx.Graph:
    """The contact network as a networkx graph (attributes in the module docstring).

    Parameters
    ----------
    network : ContactNetwork

    Returns
    -------
    networkx.Graph or networkx.MultiGraph
        A MultiGraph only when some body pair has several contacts (distinct
        periodic images).
    """
    keys = network.pairs[:, 0] * network.n_bodies + network.pairs[:, 1]
    multi = np.unique(keys).size != keys.size
    G: nx.Graph = nx.MultiGraph() if multi else nx.Graph()
    G.graph.update(
        contactopt=GRAPH_TAG,
        dim=network.dim,
        cell=None if network.cell is None else network.cell.to_dict(),
        meta=network.meta,
        has_forces=network.forces is not None,
    )
    for p in range(network.n_particles):
        G.add_node(
            p, kind="particle", wall=False,
            position=network.positions[p].tolist(), radius=float(network.radii[p]),
            mass=float(network.masses[p]), inertia=float(network.inertia[p]),
            velocity=network.velocities[p].tolist(), spin=network.spins[p].tolist(),
            user_id=int(network.ids[p]), load=network.loads[p].tolist(), torque=network.torques[p].tolist(),
        )
    for k, b in enumerate(network.boundaries):
        rec = b.to_dict()
        G.add_node(network.n_particles + k, kind=rec["type"], wall=True, boundary=rec, name=b.name)
    for a in range(network.n_contacts):
        i, j = (int(v) for v in network.pairs[a])
        attrs: dict[str, Any] = dict(
            contact=a, i=i, j=j, normal=network.normals[a].tolist(), point=network.points[a].tolist(),
            gap=float(network.gaps[a]), mu=float(network.mu[a]), shift=network.shifts[a].tolist(),
        )
        if network.forces is not None:
            attrs["forces"] = network.forces[a].tolist()
            attrs["normal_force"] = float(network.forces[a, 0])
        G.add_edge(i, j, **attrs)
    return G


def _need(attrs: dict[str, Any], key: str, what: str, source: str) -> Any:
    if key not in attrs:
        raise FormatError(f"{source}: {what} has no attribute {key!r}; expected a graph made by to_networkx")
    return attrs[key]


def from_networkx(G: nx.Graph, source: str = "graph") -> ContactNetwork:
    """Rebuild a network from a graph made by :func:`to_networkx`.

    Parameters
    ----------
    G : networkx.Graph or networkx.MultiGraph
    source : str
        Name used in error messages (e.g. the file the graph came from).

    Raises
    ------
    FormatError
        If the graph lacks the attributes of the module docstring, or its
        nodes are not the bodies ``0 .. n_bodies-1``.
    """
    if G.graph.get("contactopt") != GRAPH_TAG:
        raise FormatError(
            f"{source}: not a contactopt graph (graph attribute 'contactopt' is "
            f"{G.graph.get('contactopt')!r}, expected {GRAPH_TAG!r})"
        )
    d = int(_need(G.graph, "dim", "the graph", source))
    nodes = sorted(G.nodes)
    if nodes != list(range(len(nodes))):
        raise FormatError(f"{source}: nodes must be the body indices 0..{len(nodes) - 1}, got {nodes[:5]}...")
    walls = [n for n in nodes if _need(G.nodes[n], "wall", f"node {n}", source)]
    n_p = len(nodes) - len(walls)
    if walls and walls != list(range(n_p, len(nodes))):
        raise FormatError(f"{source}: boundary nodes must come after the particles (got walls at {walls})")
    fields: dict[str, list[Any]] = {k: [] for k in ("position", "radius", "mass", "inertia", "velocity",
                                                    "spin", "user_id", "load", "torque")}
    for n in range(n_p):
        attrs = G.nodes[n]
        for k, lst in fields.items():
            lst.append(_need(attrs, k, f"particle node {n}", source))
    n_rot = 1 if d == 2 else 3

    def table(values: list[Any], width: int) -> NDArray[np.float64]:
        return np.asarray(values, dtype=float).reshape(len(values), width)

    edges = list(G.edges(data=True))
    n_c = len(edges)
    pairs = np.zeros((n_c, 2), dtype=np.int64)
    normals, points, shifts = np.zeros((n_c, d)), np.zeros((n_c, d)), np.zeros((n_c, d), dtype=np.int64)
    gaps, mu = np.zeros(n_c), np.zeros(n_c)
    has_forces = bool(G.graph.get("has_forces", False))
    forces = np.zeros((n_c, d)) if has_forces else None
    seen = np.zeros(n_c, dtype=bool)
    for _u, _v, attrs in edges:
        a = int(_need(attrs, "contact", "an edge", source))
        if not 0 <= a < n_c or seen[a]:
            raise FormatError(f"{source}: edge contact index {a} is out of range 0..{n_c - 1} or repeated")
        seen[a] = True
        pairs[a] = (int(_need(attrs, "i", f"edge {a}", source)), int(_need(attrs, "j", f"edge {a}", source)))
        normals[a] = _need(attrs, "normal", f"edge {a}", source)
        points[a] = _need(attrs, "point", f"edge {a}", source)
        shifts[a] = _need(attrs, "shift", f"edge {a}", source)
        gaps[a] = _need(attrs, "gap", f"edge {a}", source)
        mu[a] = _need(attrs, "mu", f"edge {a}", source)
        if forces is not None:
            forces[a] = _need(attrs, "forces", f"edge {a}", source)
    try:
        boundaries = [boundary_from_dict(_need(G.nodes[n], "boundary", f"wall node {n}", source)) for n in walls]
        cell_rec = G.graph.get("cell")
        cell = None if cell_rec is None else PeriodicCell(cell_rec["lo"], cell_rec["hi"], cell_rec["periodic"],
                                                          cell_rec["stress"])
        return ContactNetwork(
            table(fields["position"], d), np.asarray(fields["radius"], dtype=float), pairs,
            masses=np.asarray(fields["mass"], dtype=float), inertia=np.asarray(fields["inertia"], dtype=float),
            velocities=table(fields["velocity"], d), spins=table(fields["spin"], n_rot),
            ids=np.asarray(fields["user_id"], dtype=np.int64), boundaries=boundaries,
            normals=normals, points=points, gaps=gaps, mu=mu, forces=forces, shifts=shifts,
            loads=table(fields["load"], d), torques=table(fields["torque"], n_rot),
            cell=cell, meta=dict(G.graph.get("meta") or {}),
        )
    except (KeyError, TypeError, ValueError) as exc:
        if isinstance(exc, FormatError):
            raise
        raise FormatError(f"{source}: the graph does not describe a valid network: {exc}") from exc


# ------------------------------------------------------------- node-link JSON
def write_node_link(network: ContactNetwork, path: PathLike) -> Path:
    """Save the graph of ``network`` as node-link JSON, atomically."""
    data = nx.node_link_data(to_networkx(network), edges="links")
    text = to_json(data)

    def write(fh: IO[Any]) -> None:
        fh.write(text)
        fh.write("\n")

    return atomic_write(path, write)


def read_node_link(path: PathLike) -> ContactNetwork:
    """Load a node-link JSON file written by :func:`write_node_link`."""
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FormatError(f"{source}: no such file") from None
    data = from_json(text, source)
    if not isinstance(data, dict) or "nodes" not in data or "links" not in data:
        raise FormatError(f"{source}: not a node-link graph (expected keys 'nodes' and 'links')")
    try:
        G = nx.node_link_graph(data, edges="links")
    except (KeyError, TypeError, nx.NetworkXError) as exc:
        raise FormatError(f"{source}: malformed node-link data: {exc}") from None
    return from_networkx(G, source)


# -------------------------------------------------------------------- GraphML
_SCALAR = (bool, int, float, str)


def _flatten(attrs: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in attrs.items():
        if v is None or not isinstance(v, _SCALAR) or (isinstance(v, float) and not np.isfinite(v)):
            out[f"{k}__json"] = to_json(v)
        else:
            out[k] = v
    return out


def _unflatten(attrs: dict[str, Any], source: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for k, v in attrs.items():
        if k.endswith("__json"):
            out[k[: -len("__json")]] = from_json(v, f"{source} (attribute {k})")
        else:
            out[k] = v
    return out


def write_graphml(network: ContactNetwork, path: PathLike) -> Path:
    """Save the graph of ``network`` as GraphML, atomically (vector and record
    attributes as JSON strings, see the module docstring)."""
    G = to_networkx(network)
    H = G.__class__()
    H.graph.update(_flatten(G.graph))
    for n, attrs in G.nodes(data=True):
        H.add_node(n, **_flatten(attrs))
    for u, v, attrs in G.edges(data=True):
        H.add_edge(u, v, **_flatten(attrs))
    with atomic_path(path) as tmp:
        nx.write_graphml(H, tmp, named_key_ids=True)
    return Path(path)


def read_graphml(path: PathLike) -> ContactNetwork:
    """Load a GraphML file written by :func:`write_graphml`."""
    source = str(path)
    if not Path(path).is_file():
        raise FormatError(f"{source}: no such file")
    try:
        H = nx.read_graphml(path, node_type=int)
    except Exception as exc:  # xml.etree.ParseError, NetworkXError, ValueError, ...
        raise FormatError(f"{source}: cannot be read as GraphML ({type(exc).__name__}: {exc}); "
                          "the file is truncated or not GraphML") from None
    G = H.__class__()
    G.graph.update(_unflatten(H.graph, source))
    for n, attrs in H.nodes(data=True):
        G.add_node(n, **_unflatten(attrs, source))
    for u, v, attrs in H.edges(data=True):
        G.add_edge(u, v, **_unflatten(attrs, source))
    try:
        return from_networkx(G, source)
    except NetworkError as exc:
        raise FormatError(f"{source}: {exc}") from exc
