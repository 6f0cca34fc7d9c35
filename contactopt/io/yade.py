"""YADE packings: the plain tables a YADE script writes from ``O.bodies`` and ``O.interactions``.

Expected files
--------------
``particles_raw.csv``
    header ``id,x,y,z,radius,mass`` (required: ``id,x,y,z,radius``;
    optional: ``mass``, ``vx,vy,vz``, ``wx,wy,wz``). Ids are YADE body ids +
    1; positions may be wrapped into the periodic cell.
``contacts_raw.csv``
    header ``id1,id2,fn,ftx,fty,ftz`` (optional: ``cpx,cpy,cpz``, the
    contact point). ``fn = normalForce . normal`` (> 0 repulsive, normal from
    id1 to id2) and ``ft = -shearForce``, the tangential force acting on id1.
``cell.json`` (optional)
    ``{"size": [Lx, Ly, Lz], ...}``: a periodic cell ``[0, L]``; without it the
    packing is not periodic. The whole object is kept in ``meta["cell_json"]``.

The lines of YADE Python that write them (at the end of a periodic run)::

    import json
    with open("particles_raw.csv", "w") as f:
        f.write("id,x,y,z,radius,mass\\n")
        for b in O.bodies:
            if isinstance(b.shape, Sphere):
                p = O.cell.wrap(b.state.pos)
                f.write("%d,%r,%r,%r,%r,%r\\n" % (b.id + 1, p[0], p[1], p[2], b.shape.radius, b.state.mass))
    with open("contacts_raw.csv", "w") as f:
        f.write("id1,id2,fn,ftx,fty,ftz\\n")
        for i in O.interactions:
            if not i.isReal:
                continue
            fn = i.phys.normalForce.dot(i.geom.normal)
            ft = -i.phys.shearForce
            f.write("%d,%d,%r,%r,%r,%r\\n" % (i.id1 + 1, i.id2 + 1, fn, ft[0], ft[1], ft[2]))
    json.dump({"size": list(O.cell.size), "iter": O.iter}, open("cell.json", "w"))

Conventions: YADE applies ``-(normalForce + shearForce)`` to id1 and the
opposite to id2, so the force on id2 is ``fn n - ft``. contactopt keeps
``r_n = fn`` and projects ``-ft`` (``+ft`` when the pair is swapped to
``i < j``) on its tangent basis. Normals, gaps and contact points come from
the centres (minimum image in the cell). ``mu`` comes from a ``params.json``
sidecar (key ``mu``) or the ``mu`` argument; masses, when absent, from
``density`` (default 2600 kg/m^3 or ``params.json``'s ``rho``).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import FormatError
from ..network import ContactNetwork, PeriodicCell
from ._dem import build_network, check_pairs, index_ids
from ._table import csv_header, read_table
from .lammps import _sidecar

__all__ = ["read_yade", "sniff", "PARTICLE_COLUMNS", "CONTACT_COLUMNS"]

PARTICLE_COLUMNS = ("id", "x", "y", "z", "radius")
PARTICLE_OPTIONAL = ("mass", "vx", "vy", "vz", "wx", "wy", "wz")
CONTACT_COLUMNS = ("id1", "id2", "fn", "ftx", "fty", "ftz")
CONTACT_OPTIONAL = ("cpx", "cpy", "cpz")


def sniff(path: Path, head: str) -> str | None:
    """``"yade"`` for the two tables (by their header)."""
    cols = csv_header(head) if path.suffix.lower() in (".csv", ".txt", "") else []
    if cols[:3] == ["id1", "id2", "fn"] or (cols[:5] == list(PARTICLE_COLUMNS) and "kind" not in cols):
        return "yade"
    return None


def _roles(paths: list[Path]) -> tuple[Path, Path, Path | None]:
    parts, conts, cell = [], [], None
    for p in paths:
        if p.name == "cell.json":
            cell = p
            continue
        if p.suffix.lower() == ".json":
            continue
        with open(p, encoding="utf-8", errors="replace") as fh:
            cols = csv_header(fh.read(4096))
        if cols[:3] == ["id1", "id2", "fn"]:
            conts.append(p)
        elif cols[:5] == list(PARTICLE_COLUMNS):
            parts.append(p)
    if len(parts) != 1 or len(conts) != 1:
        raise FormatError(f"yade: expected one particle table (header {','.join(PARTICLE_COLUMNS)},...) and one "
                          f"contact table (header {','.join(CONTACT_COLUMNS)}), got {len(parts)} and {len(conts)} "
                          f"among {[str(p) for p in paths]}")
    return parts[0], conts[0], cell


def read_yade(paths: list[Path], *, mu: float | None = None, density: float | None = None) -> ContactNetwork:
    """Read a YADE packing (module docstring).

    Parameters
    ----------
    paths : list of Path
        The particle and contact tables, and optionally ``cell.json`` and
        ``params.json``.
    mu : float, optional
        Friction coefficient (default ``params.json``'s ``mu``, else 0).
    density : float, optional
        For particles without a ``mass`` column.
    """
    params = _sidecar(paths)
    ppath, cpath, cell_path = _roles(paths)
    pt = read_table(ppath, PARTICLE_COLUMNS, PARTICLE_OPTIONAL, what="YADE particle table")
    ct = read_table(cpath, CONTACT_COLUMNS, CONTACT_OPTIONAL, what="YADE contact table")
    ids = pt.ints("id")
    vals, counts = np.unique(ids, return_counts=True)
    if np.any(counts > 1):
        dup = int(vals[counts > 1][0])
        rows = pt.lines[ids == dup]
        raise FormatError(f"{ppath}: lines {int(rows[0])} and {int(rows[1])}: particle id {dup} appears twice")
    x = np.column_stack([pt.get(c) for c in "xyz"])
    radii = pt.get("radius")
    bad = np.flatnonzero(radii <= 0)
    if bad.size:
        raise FormatError(f"{ppath}: line {int(pt.lines[bad[0]])}, column 'radius': {float(radii[bad[0]])!r}; expected > 0")
    rho = density if density is not None else float(params.get("rho", 2600.0))
    masses = pt.get("mass") if pt.has("mass") else rho * 4.0 / 3.0 * np.pi * radii**3
    vel = np.column_stack([pt.get(c) for c in ("vx", "vy", "vz")]) if pt.has("vx") else None
    spin = np.column_stack([pt.get(c) for c in ("wx", "wy", "wz")]) if pt.has("wx") else None
    cell = None
    cell_meta: Any = None
    if cell_path is not None:
        try:
            cell_meta = json.loads(cell_path.read_text(encoding="utf-8"))
            size = np.asarray(cell_meta["size"], dtype=float)
        except (ValueError, KeyError, TypeError) as exc:
            raise FormatError(f"{cell_path}: expected a JSON object with 'size': [Lx, Ly, Lz] ({exc})") from None
        if size.shape != (3,) or not np.all(np.isfinite(size)) or np.any(size <= 0):
            raise FormatError(f"{cell_path}: 'size' must be three positive lengths, got {cell_meta['size']!r}")
        cell = PeriodicCell(np.zeros(3), size, np.ones(3, dtype=bool))
    lines = ct.lines
    i = index_ids(ids, ct.ints("id1"), str(cpath), lines, "id1", str(ppath))
    j = index_ids(ids, ct.ints("id2"), str(cpath), lines, "id2", str(ppath))
    pairs = np.column_stack([i, j])
    check_pairs(pairs, None, str(cpath), lines)
    ft = np.column_stack([ct.get(c) for c in ("ftx", "fty", "ftz")])
    points = np.column_stack([ct.get(c) for c in CONTACT_OPTIONAL]) if ct.has("cpx") else None
    mu_val, mu_src = (mu, "argument") if mu is not None else (
        (float(params["mu"]), "params.json") if "mu" in params else (0.0, "default (no mu given)"))
    meta: dict[str, Any] = {
        "format": "yade", "files": [str(ppath), str(cpath)] + ([str(cell_path)] if cell_path else []),
        "mu_source": mu_src, "cell_json": cell_meta,
        "conventions": "fn = normalForce . normal (id1 -> id2), ft = -shearForce on id1: force on id2 = fn n - ft",
    }
    if params:
        meta["params"] = params
    return build_network(
        f"{ppath} + {cpath}", positions=x, radii=radii, ids=ids, pairs=pairs, lines=lines,
        normal_force=ct.get("fn"), tangential=-ft, masses=masses, velocities=vel, spins=spin,
        points=points, cell=cell, mu=mu_val, meta=meta,
    )
