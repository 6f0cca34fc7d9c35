"""LIGGGHTS text dumps: atoms (``dump custom``) plus ``compute pair/gran/local``.

The contact dump of a LIGGGHTS run, e.g.::

    compute pgl all pair/gran/local pos id force_normal force_tangential delta
    dump    dc all local 1000 contacts.dump c_pgl[1] c_pgl[2] ... c_pgl[16]

has, per contact, the values of each keyword in turn (LIGGGHTS manual,
``compute pair/gran/local``): ``pos`` 6 (both centres ``x1 y1 z1 x2 y2
z2``), ``vel`` 6, ``id`` 3 (both atom ids and a periodicity flag), ``force``
3, ``force_normal`` 3, ``force_tangential`` 3, ``torque`` 3, ``history`` 3,
``contactArea`` 1, ``contactPoint`` 3, ``delta`` 1 (the overlap),
``heatFlux`` 1. ``computes={ID: "keywords"}`` says which keywords the compute
had (default ``{"pgl": "pos id force_normal force_tangential delta"}``).

Conventions (checked on the sample files: ``force_normal . n < 0`` for every
contact with ``n`` from atom 1 to atom 2): the force vectors are those acting
on atom 1. contactopt keeps ``r_n = |force_normal|`` (its sign: repulsive
positive) and projects the tangential force on atom 2, ``-force_tangential``
(sign reversed again when the pair is swapped to ``i < j``), on its tangent
basis. With only ``force``, its normal part along the centre line is split off.

LIGGGHTS prints the box bounds with 7 significant digits, so distances
rebuilt across a periodic boundary are off by up to ~4e-7 m: gaps are taken
from ``delta`` (``gap = -delta``), and when ``delta`` is absent the rebuilt
gaps are used and ``meta["gap_source"]`` says so. With ``refine_box=True``
(default) the periodic lengths are recovered from the contacts that cross the
boundary, whose true branch vector is ``(R_1 + R_2 - delta) n`` with ``n``
along ``-force_normal``: ``L_k = (b_k - (x_2 - x_1)_k) / s_k`` for each contact
with image shift ``s_k != 0``, the median over them. The estimate is used only
when the estimates agree to 1e-9 L and lie within the header's rounding
(1e-5 L); ``meta["box_refinement"]`` records the lengths and the outcome. Atoms, box, periodicity,
snapshots and the default load are read as for LAMMPS
(:mod:`contactopt.io.lammps`).

Wall contacts
-------------
A third dump, of ``compute wall/gran/local`` (which reports the contacts of
the last ``fix wall/gran`` with mesh walls; primitive walls are not
reported by LIGGGHTS), e.g.::

    compute wgl all wall/gran/local pos id force_normal force_tangential delta
    dump    dw all local 1000 walls.dump c_wgl[1] c_wgl[2] ... c_wgl[16]

is read when given (its columns name a compute of ``wall_computes``,
default ``{"wgl": ...}`` with the keywords above). Per contact LIGGGHTS
writes (``compute_pair_gran_local.cpp``, ``add_wall_1/2``): ``pos`` = the
contact point on the mesh, then the particle centre; ``id`` = the mesh's
index in the fix's mesh list (0-based), the triangle id, the particle id;
``force_normal`` / ``force_tangential`` = the force *on the particle* split
along the direction from the particle to the contact point; ``delta`` =
``R - |x - c|``. Each wall contact becomes a contact (wall body, particle)
with the normal ``n = (x - c) / |x - c|`` (from the wall into the
particle), ``r_n = force_normal . n`` and the tangential force on the
particle projected on its tangent basis; ``gap = -delta``, contact point
``c``.

The dump holds no wall geometry. Unless ``walls={mesh index: Wall}`` gives
it, each mesh's contacts are grouped by their tangent plane (normal within
1e-6 rad, offset within 1e-9 of the box size) and every plane becomes a
planar :class:`~contactopt.bodies.Wall` through the contact points: one wall
per planar mesh, several (``name:1``, ``name:2``, ...) for a bent or curved
fixed mesh, each exact at its contacts. The mesh names come from
``wall_names`` (or ``params.json``'s ``"walls"``, in the fix's order), else
``mesh0``, ``mesh1``, .... Walls are fixed; ``loaded`` (mesh indices or
names, default ``params.json``'s ``"loaded_walls"``) makes a planar mesh's
translation along its (axis-aligned) normal a loaded DOF that carries the
file's total reaction on it, as for every reader
(:mod:`contactopt.io._dem`); its mass is set to 1 kg (statics needs it
finite only; the dump does not hold it). A given ``Wall`` keeps its own DOF kinds; the
file's contact points must lie on it. ``gravity`` (default
``params.json``'s ``"gravity"``) loads the particles with ``m g``.
``meta["walls"]`` records, per mesh, the planes found and their contact
counts.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..bodies import Wall
from ..errors import FormatError
from ..network import ContactNetwork, PeriodicCell
from ._dem import build_network, check_pairs, index_ids
from ._dump import DumpSnapshot, dump_kind, expand_columns, read_dump
from .lammps import _sidecar, check_same_box, pick_snapshots, read_atoms

__all__ = ["read_liggghts", "KEYWORDS", "WALL_KEYWORDS", "DEFAULT_COMPUTES", "DEFAULT_WALL_COMPUTES"]

KEYWORDS: dict[str, str] = {
    "pos": "x1 y1 z1 x2 y2 z2",
    "vel": "vx1 vy1 vz1 vx2 vy2 vz2",
    "id": "id1 id2 periodic",
    "force": "fx fy fz",
    "force_normal": "fnx fny fnz",
    "force_tangential": "ftx fty ftz",
    "torque": "tqx tqy tqz",
    "history": "h1 h2 h3",
    "contactArea": "area",
    "contactPoint": "cpx cpy cpz",
    "delta": "delta",
    "heatFlux": "heatflux",
}
"""Values of each ``compute pair/gran/local`` keyword, in output order."""

WALL_KEYWORDS: dict[str, str] = dict(KEYWORDS, pos="wpx wpy wpz x2 y2 z2", vel="wvx wvy wvz vx2 vy2 vz2",
                                     id="mesh tri id2")
"""Values of each ``compute wall/gran/local`` keyword: ``pos`` is the contact
point on the wall then the particle centre, ``id`` the mesh index, the
triangle id and the particle id."""

DEFAULT_COMPUTES = {"pgl": "pos id force_normal force_tangential delta"}
DEFAULT_WALL_COMPUTES = {"wgl": "pos id force_normal force_tangential delta"}

_ANGLE_TOL = 1e-6
_OFFSET_TOL = 1e-9


def _expand(computes: dict[str, str], keywords: dict[str, str], what: str) -> dict[str, str]:
    kind = "wall/gran/local" if keywords is WALL_KEYWORDS else "pair/gran/local"
    out = {}
    for cid, words in computes.items():
        vals = []
        for w in words.split():
            if w not in keywords:
                raise FormatError(f"{what}[{cid!r}]: unknown {kind} keyword {w!r}; known: {sorted(keywords)}")
            vals.append(keywords[w])
        out[cid] = " ".join(vals)
    return out


def _local_computes(path: Path) -> set[str]:
    """Compute IDs named by the ``ITEM: ENTRIES`` columns of a local dump."""
    with open(path, encoding="utf-8", errors="replace") as fh:
        for line in fh:
            if line.startswith("ITEM: ENTRIES"):
                return {c[2:].partition("[")[0] for c in line.split()[2:] if c.startswith("c_")}
    return set()


def _split(paths: list[Path], wall_ids: set[str]) -> tuple[Path, Path, Path | None]:
    """The atom dump, the pair dump and the optional wall dump among ``paths``."""
    atoms: list[Path] = []
    pair: list[Path] = []
    wall: list[Path] = []
    for p in paths:
        with open(p, "rb") as fh:
            kind = dump_kind(fh.read(4096).decode("utf-8", errors="replace"))
        if kind == "ATOMS":
            atoms.append(p)
        elif kind == "ENTRIES":
            (wall if _local_computes(p) & wall_ids else pair).append(p)
    if len(atoms) != 1 or len(pair) != 1 or len(wall) > 1:
        raise FormatError(
            f"liggghts: expected one atom dump (ITEM: ATOMS), one local dump of pair/gran/local and at most one of "
            f"wall/gran/local (columns of a compute in wall_computes: {sorted(wall_ids)}), got {len(atoms)}, "
            f"{len(pair)} and {len(wall)} among {[str(p) for p in paths]}"
        )
    return atoms[0], pair[0], (wall[0] if wall else None)


def _columns(snap: DumpSnapshot, qmap: dict[str, int]) -> Any:
    """``vec("a b c")``: the columns of those quantities, None when none is there."""
    head = snap.first_line - 1

    def vec(names: str) -> NDArray[np.float64] | None:
        keys = names.split()
        if not any(k in qmap for k in keys):
            return None
        missing = [k for k in keys if k not in qmap]
        if missing:
            raise FormatError(f"{snap.path}: line {head}: components {missing} are missing")
        return snap.data[:, [qmap[k] for k in keys]]

    return vec


def _refine_cell(cell: PeriodicCell, raw: NDArray[np.float64], dist: NDArray[np.float64],
                 fn: NDArray[np.float64]) -> tuple[PeriodicCell, dict[str, Any]]:
    """Periodic lengths from the contacts crossing the boundary (module docstring)."""
    L = cell.lengths
    shifts = cell.minimum_image(raw)
    norm = np.linalg.norm(fn, axis=1)
    ok = norm > 0
    b_true = dist[:, None] * (-fn / np.where(ok, norm, 1.0)[:, None])
    lengths = L.copy()
    info: dict[str, Any] = {"header_lengths": L.tolist(), "used": False}
    for k in np.flatnonzero(cell.periodic):
        sel = ok & (shifts[:, k] != 0)
        if not np.any(sel):
            info["reason"] = f"no contact crosses the boundary along axis {k}"
            return cell, info
        est = (b_true[sel, k] - raw[sel, k]) / shifts[sel, k]
        value = float(np.median(est))
        if np.ptp(est) > 1e-9 * L[k] or abs(value - L[k]) > 1e-5 * L[k]:
            info["reason"] = (f"axis {k}: estimates spread {float(np.ptp(est)):.3g} m around {value!r}, header "
                              f"length {float(L[k])!r}; kept the header box")
            return cell, info
        lengths[k] = value
    info.update(used=True, lengths=lengths.tolist(), reason="lengths from the contacts crossing the boundary")
    return PeriodicCell(cell.lo, cell.lo + lengths, cell.periodic), info


def _planes(normals: NDArray[np.float64], points: NDArray[np.float64],
            scale: float) -> list[NDArray[np.int64]]:
    """Group contacts by tangent plane: rows whose normals agree within
    ``_ANGLE_TOL`` rad and whose offsets ``n . c`` agree within
    ``_OFFSET_TOL * scale``; largest group first."""
    left = np.arange(normals.shape[0])
    groups = []
    while left.size:
        n0, c0 = normals[left[0]], points[left[0]]
        same = (np.linalg.norm(normals[left] - n0, axis=1) < _ANGLE_TOL) & (
            np.abs((points[left] - c0) @ n0) < _OFFSET_TOL * scale)
        groups.append(left[same])
        left = left[~same]
    return sorted(groups, key=lambda g: -g.size)


def _mesh_key(key: Any, names: Sequence[str], what: str) -> int:
    """A mesh given by index (int or digit string) or by name."""
    if isinstance(key, str) and key in names:
        return list(names).index(key)
    try:
        return int(key)
    except (TypeError, ValueError):
        raise FormatError(f"{what}: unknown mesh {key!r}; meshes are given by index or by name {list(names)}") from None


def _wall_rows(
    snap: DumpSnapshot, qmap: dict[str, int], parts: dict[str, Any], walls: Mapping[Any, Wall] | None,
    loaded: Sequence[Any], names: Sequence[str], atoms_path: Path, n_p: int,
) -> tuple[list[Wall], dict[str, NDArray[Any]], list[dict[str, Any]]]:
    """Boundary bodies and contact rows of a ``wall/gran/local`` snapshot (module docstring)."""
    head, d = snap.first_line - 1, parts["dim"]
    for need in ("mesh", "id2", "wpx", "fnx"):
        if need not in qmap:
            raise FormatError(f"{snap.path}: line {head}: no column gives {need!r}; a wall dump needs the keywords "
                              f"pos, id and force_normal (columns give {sorted(qmap)})")
    vec = _columns(snap, qmap)
    lines = snap.first_line + np.arange(snap.data.shape[0])
    mesh = snap.data[:, qmap["mesh"]].astype(np.int64)
    pid = index_ids(parts["ids"], snap.data[:, qmap["id2"]].astype(np.int64), str(snap.path), lines,
                    snap.columns[qmap["id2"]], str(atoms_path))
    cp = vec("wpx wpy wpz")[:, :d]
    x = parts["positions"][pid]
    branch = x - cp
    length = np.linalg.norm(branch, axis=1)
    if np.any(length <= 0):
        k = int(np.flatnonzero(length <= 0)[0])
        raise FormatError(f"{snap.path}: line {int(lines[k])}: the contact point is the particle centre")
    n = branch / length[:, None]
    names = list(names) + [f"mesh{k}" for k in range(len(names), int(mesh.max(initial=-1)) + 1)]
    given = {_mesh_key(k, names, "walls"): w for k, w in (walls or {}).items()}
    load_set = {_mesh_key(k, names, "loaded") for k in loaded}
    scale = float(np.ptp(parts["positions"], axis=0).max(initial=0.0)) or 1.0
    bodies: list[Wall] = []
    body = np.empty(mesh.size, dtype=np.int64)
    info = []
    for m in np.unique(mesh):
        rows = np.flatnonzero(mesh == m)
        name = names[m] if m >= 0 else f"mesh{m}"
        if m in given:
            w = given[m]
            off = np.abs((cp[rows] - w.point) @ w.normal)
            if w.dim != d or np.any(off > 1e-6 * scale):
                k = rows[int(np.argmax(off))] if w.dim == d else rows[0]
                raise FormatError(f"{snap.path}: line {int(lines[k])}: the contact point of mesh {m} ({name}) is not on "
                                  f"the wall given for it (distance {float(off.max()) if w.dim == d else 'n/a'} m)")
            align = n[rows] @ w.normal
            if np.any(align < 1.0 - _ANGLE_TOL):
                k = rows[int(np.argmin(align))]
                raise FormatError(f"{snap.path}: line {int(lines[k])}: the contact of mesh {m} ({name}) pushes along "
                                  f"{n[k].tolist()}, but the wall given for it has the normal {w.normal.tolist()}; a "
                                  "wall's normal points from the wall into its particles")
            body[rows] = n_p + len(bodies)
            bodies.append(w)
            info.append({"mesh": int(m), "name": w.name, "source": "argument", "n_contacts": int(rows.size)})
            continue
        groups = _planes(n[rows], cp[rows], scale)
        if m in load_set and len(groups) > 1:
            raise FormatError(f"{snap.path}: loaded mesh {m} ({name}): its contacts lie on {len(groups)} planes; a "
                              "loaded mesh must be planar here, or pass walls={" + str(int(m)) + ": Wall(...)}")
        for g, grp in enumerate(groups):
            r = rows[grp]
            normal = n[r].mean(axis=0)
            normal /= np.linalg.norm(normal)
            dofs = ["fixed"] * d
            mass = np.inf
            if m in load_set:
                axis = int(np.argmax(np.abs(normal)))
                if abs(abs(normal[axis]) - 1.0) > _ANGLE_TOL:
                    raise FormatError(f"{snap.path}: loaded mesh {m} ({name}) has normal {normal.tolist()}, not along an "
                                      "axis; pass walls={" + str(int(m)) + ": Wall(..., dofs=...)} for a tilted loaded wall")
                dofs[axis], mass = "loaded", 1.0
            wname = name if len(groups) == 1 else f"{name}:{g + 1}"
            body[r] = n_p + len(bodies)
            bodies.append(Wall(cp[r].mean(axis=0), normal, dofs=dofs, mass=mass, name=wname))
            info.append({"mesh": int(m), "name": wname, "source": "contact points", "normal": normal.tolist(),
                         "loaded": m in load_set, "n_contacts": int(r.size)})
    unknown = sorted(load_set - set(int(m) for m in np.unique(mesh)))
    if unknown:
        raise FormatError(f"loaded: mesh(es) {unknown} have no contact in {snap.path} (meshes with contacts: "
                          f"{sorted(set(mesh.tolist()))})")
    fn_vec = vec("fnx fny fnz")[:, :d]
    ft_vec = vec("ftx fty ftz")
    rows_out = {
        "pairs": np.column_stack([body, pid]), "lines": lines, "r_n": np.einsum("ak,ak->a", fn_vec, n),
        "tangential": np.zeros((mesh.size, d)) if ft_vec is None else ft_vec[:, :d], "points": cp,
        "gaps": -snap.data[:, qmap["delta"]] if "delta" in qmap else length - parts["radii"][pid],
    }
    return bodies, rows_out, info


def read_liggghts(
    paths: list[Path],
    *,
    timestep: int | None = None,
    dim: int | None = None,
    computes: dict[str, str] | None = None,
    wall_computes: dict[str, str] | None = None,
    walls: Mapping[Any, Wall] | None = None,
    wall_names: Sequence[str] | None = None,
    loaded: Sequence[Any] | None = None,
    gravity: Sequence[float] | None = None,
    ignore_columns: tuple[str, ...] = (),
    mu: float | None = None,
    density: float | None = None,
    refine_box: bool = True,
) -> ContactNetwork:
    """Read LIGGGHTS atom, ``pair/gran/local`` and ``wall/gran/local`` dumps (module docstring).

    Parameters are those of :func:`contactopt.io.lammps.read_lammps`, and

    computes, wall_computes : dict, optional
        ``{compute ID: "keywords"}`` of the ``pair/gran/local`` and
        ``wall/gran/local`` computes whose columns the dumps hold.
    walls : dict, optional
        ``{mesh index or name: Wall}``: the geometry and DOF kinds of meshes
        (default: planes through the contact points, fixed).
    wall_names : sequence of str, optional
        Mesh names in the order of the ``fix wall/gran`` mesh list (default
        ``params.json``'s ``"walls"``).
    loaded : sequence, optional
        Meshes (index or name) whose normal translation is loaded with the
        file's reaction (default ``params.json``'s ``"loaded_walls"``, else none).
    gravity : (d,) float, optional
        Gravity vector for the particle loads ``m g`` (default
        ``params.json``'s ``"gravity"``, else no particle loads).
    refine_box : bool
        Recover the periodic lengths beyond the header's 7 digits.
    """
    params = _sidecar(paths)
    wall_cmp = DEFAULT_WALL_COMPUTES if wall_computes is None else wall_computes
    atoms_path, local_path, wall_path = _split(paths, set(wall_cmp))
    atoms, local = pick_snapshots(atoms_path, local_path, timestep)
    dens = density if density is not None else params.get("rho")
    parts = read_atoms(atoms, dim, dens, ignore_columns)
    d, n_p = parts["dim"], parts["positions"].shape[0]
    direct = {v for vals in KEYWORDS.values() for v in vals.split()}
    qmap = expand_columns(local.columns, _expand(DEFAULT_COMPUTES if computes is None else computes, KEYWORDS,
                                                 "computes"), direct, local.path, local.first_line - 1, ignore_columns)
    head = local.first_line - 1
    for need in ("id1", "id2"):
        if need not in qmap:
            raise FormatError(f"{local.path}: line {head}: no column gives {need!r} (keyword 'id'); columns give "
                              f"{sorted(qmap)}")
    lines = local.first_line + np.arange(local.data.shape[0])
    vec = _columns(local, qmap)
    i = index_ids(parts["ids"], local.data[:, qmap["id1"]].astype(np.int64), str(local.path), lines,
                  local.columns[qmap["id1"]], str(atoms.path))
    j = index_ids(parts["ids"], local.data[:, qmap["id2"]].astype(np.int64), str(local.path), lines,
                  local.columns[qmap["id2"]], str(atoms.path))
    pairs = np.column_stack([i, j])
    check_pairs(pairs, None, str(local.path), lines)
    x, radii, cell = parts["positions"], parts["radii"], parts["cell"]
    fn_raw = vec("fnx fny fnz")
    refinement: dict[str, Any] = {"used": False, "reason": "refine_box=False"}
    if refine_box and cell is not None:
        if fn_raw is None or "delta" not in qmap:
            refinement["reason"] = "needs the force_normal and delta keywords"
        else:
            cell, refinement = _refine_cell(cell, x[j] - x[i], radii[i] + radii[j] - local.data[:, qmap["delta"]],
                                            fn_raw[:, :d])
    delta_b = x[j] - x[i]
    if cell is not None:
        delta_b = delta_b + cell.minimum_image(delta_b) * cell.lengths
    n = delta_b / np.linalg.norm(delta_b, axis=1)[:, None]
    fn_vec, ft_vec, f_vec = vec("fnx fny fnz"), vec("ftx fty ftz"), vec("fx fy fz")
    if fn_vec is None:
        if f_vec is None:
            raise FormatError(f"{local.path}: line {head}: no force columns; expected the keywords force_normal and "
                              "force_tangential (or force)")
        fn_vec = np.einsum("ak,ak->a", f_vec[:, :d], n)[:, None] * n
        ft_vec = f_vec[:, :d] - fn_vec
    else:
        fn_vec = fn_vec[:, :d]
        ft_vec = None if ft_vec is None else ft_vec[:, :d]
    # forces act on atom 1: repulsion points from 2 to 1, i.e. along -n
    r_n = np.linalg.norm(fn_vec, axis=1) * np.where(np.einsum("ak,ak->a", fn_vec, n) <= 0, 1.0, -1.0)
    tang = None if ft_vec is None else -ft_vec
    gaps, gap_source = None, "rebuilt from the header box (no delta column)"
    if "delta" in qmap:
        gaps, gap_source = -local.data[:, qmap["delta"]], "delta column"
    cp = vec("cpx cpy cpz")
    mu_val, mu_src = (mu, "argument") if mu is not None else (
        (float(params["mu"]), "params.json") if "mu" in params else (0.0, "default (no mu given)"))
    g = gravity if gravity is not None else params.get("gravity")
    grav = None
    if g is not None:
        try:
            grav = np.asarray(g, dtype=float).reshape(-1)
        except (TypeError, ValueError):
            grav = np.empty(0)
        if grav.shape[0] not in (d, 3) or not np.all(np.isfinite(grav)) or (grav.shape[0] == 3 and d == 2
                                                                             and grav[2] != 0):
            raise FormatError(f"gravity: expected {d} finite components (or 3 with g_z = 0 in 2D), got {g!r}"
                              + ("" if gravity is not None else " from params.json"))
        grav = grav[:d]
    lo, hi, boundary = parts["box"]
    meta: dict[str, Any] = {
        "format": "liggghts", "timestep": atoms.timestep, "files": [str(atoms.path), str(local.path)],
        "box": {"lo": lo.tolist(), "hi": hi.tolist(), "boundary": list(boundary)},
        "mu_source": mu_src, "gap_source": gap_source, "box_refinement": refinement,
        "mass_model": "sphere masses and 2/5 m R^2",
        "conventions": "forces on atom 1: r_n = |force_normal|, r_t from -force_tangential (force on atom 2)",
        "gravity": None if grav is None else grav.tolist(),
    }
    if params:
        meta["params"] = params
    bodies: list[Wall] = []
    source = f"{atoms.path} + {local.path}"
    if wall_path is not None:
        wsnap = read_dump(wall_path, atoms.timestep)
        check_same_box(atoms, wsnap)
        wdirect = {v for vals in WALL_KEYWORDS.values() for v in vals.split()}
        wq = expand_columns(wsnap.columns, _expand(wall_cmp, WALL_KEYWORDS, "wall_computes"), wdirect, wsnap.path,
                            wsnap.first_line - 1, ignore_columns)
        names = wall_names if wall_names is not None else params.get("walls", [])
        load = loaded if loaded is not None else params.get("loaded_walls", [])
        bodies, w, meta["walls"] = _wall_rows(wsnap, wq, parts, walls, [load] if isinstance(load, (str, int)) else load,
                                              names, atoms.path, n_p)
        if gaps is None:
            gaps = np.linalg.norm(delta_b, axis=1) - radii[i] - radii[j]
        if cp is None:
            cp = x[j] - (radii[j] + 0.5 * gaps)[:, None] * n
        tang = (np.zeros((pairs.shape[0], d)) if tang is None else tang)
        pairs, lines = np.vstack([pairs, w["pairs"]]), np.r_[lines, w["lines"]]
        r_n, tang = np.r_[r_n, w["r_n"]], np.vstack([tang, w["tangential"]])
        gaps, cp = np.r_[gaps, w["gaps"]], np.vstack([cp[:, :d], w["points"]])
        meta["files"].append(str(wall_path))
        meta["conventions"] += "; wall contacts: (wall, particle), n from the contact point to the centre"
        source += f" + {wall_path}"
    return build_network(
        source, positions=x, radii=radii, ids=parts["ids"], pairs=pairs, lines=lines,
        normal_force=r_n, tangential=tang, masses=parts["masses"], inertia=parts["inertia"],
        velocities=parts["velocities"], spins=parts["spins"], boundaries=bodies, gaps=gaps,
        points=None if cp is None else cp[:, :d], cell=cell, mu=mu_val, gravity=grav, meta=meta,
    )
