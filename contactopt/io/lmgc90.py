"""LMGC90-style CSV tables of a 2D disk packing in a box of rigid walls.

Expected files
--------------
``particles.csv``
    ``body,kind,x,y,theta,radius,vx,vy,omega,mass,n_active_contacts``: disks
    (``kind = disk``) numbered 1..N, then the walls (``kind = wall_<name>``,
    e.g. ``wall_bottom``), each a rigid segment ("JONC") of half-thickness
    ``radius`` centred at ``(x, y)`` with axis angle ``theta``.
``contacts.csv``
    ``contact,type,cd_body,an_body,cx,cy,nx,ny,tx,ty,branch_x,branch_y,fn,ft,
    vn,vt,gap,status``; ``type`` is ``DKDKx`` (disk--disk) or ``DKJCx``
    (disk--wall). Rows with status ``noctc`` are near-contacts carrying no
    force (kept, with zero force).
``summary.json`` (optional)
    The run's parameters: ``params.mu`` (disk--disk), ``params.mu_wall``,
    ``params.load`` (the loaded wall), kept in ``meta["summary"]``.

LMGC90's frames and signs (LMGC90 user manual): ``n`` points from the
antagonist body (``an``) to the candidate (``cd``), ``t = (n_y, -n_x)``, and
``(fn, ft)`` is the reaction on the candidate, ``fn n + ft t``. With ``i = an``
and ``j = cd``, contactopt's tangent is ``(-n_y, n_x) = -t``, so the local
reaction is ``r = (fn, -ft)``; the pair is then ordered as contactopt wants
(``i < j``, wall first), which leaves a 2D reaction unchanged. The file's
``fn`` and ``ft`` are kept exactly, in contactopt's frame built on the line of
centres (LMGC90 computes its normals at the theta-method's intermediate
configuration, off the final line of centres by ~1e-5). Gaps and contact
points are the file's. Forces are per metre of thickness; masses likewise.

Walls and load
--------------
Each wall becomes a :class:`~contactopt.Wall` on its inner surface (centre +
half-thickness along the inward normal, the normal of the axis that points to
the disks). Which walls are loaded comes from ``loaded=`` (wall names), or else
from ``summary.json``'s ``params.load``; every other wall is fixed. A loaded
wall's DOF along its normal is ``loaded`` (its tangential DOF fixed), with the
file's mass, and carries the file's total reaction on it: the sum of the
forces it exerts on the disks, so that the file's forces balance it. Never all
walls: their reactions do not sum exactly to zero.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..bodies import Wall
from ..errors import FormatError
from ..network import ContactNetwork
from ._dem import build_network, check_pairs, index_ids
from ._table import csv_header, read_table

__all__ = ["read_lmgc90", "sniff", "PARTICLE_COLUMNS", "CONTACT_COLUMNS"]

PARTICLE_COLUMNS = ("body", "kind", "x", "y", "theta", "radius", "vx", "vy", "omega", "mass")
PARTICLE_OPTIONAL = ("n_active_contacts",)
CONTACT_COLUMNS = ("type", "cd_body", "an_body", "fn", "ft", "gap")
CONTACT_OPTIONAL = ("contact", "cx", "cy", "nx", "ny", "tx", "ty", "branch_x", "branch_y", "vn", "vt", "status")
CONTACT_TYPES = ("DKDKx", "DKJCx")


def sniff(path: Path, head: str) -> str | None:
    """``"lmgc90"`` for the two tables (by their header)."""
    cols = csv_header(head) if path.suffix.lower() == ".csv" else []
    if cols[:2] == ["body", "kind"] or ("cd_body" in cols and "an_body" in cols):
        return "lmgc90"
    return None


def _roles(paths: list[Path]) -> tuple[Path, Path, Path | None]:
    parts, conts, summary = [], [], None
    for p in paths:
        if p.name == "summary.json":
            summary = p
            continue
        if p.suffix.lower() != ".csv":
            continue
        with open(p, encoding="utf-8", errors="replace") as fh:
            cols = csv_header(fh.read(4096))
        if cols[:2] == ["body", "kind"]:
            parts.append(p)
        elif "cd_body" in cols:
            conts.append(p)
    if len(parts) != 1 or len(conts) != 1:
        raise FormatError(f"lmgc90: expected one body table (header body,kind,...) and one contact table (header "
                          f"...,cd_body,an_body,...), got {len(parts)} and {len(conts)} among {[str(p) for p in paths]}")
    return parts[0], conts[0], summary


def read_lmgc90(
    paths: list[Path],
    *,
    loaded: str | Sequence[str] | None = None,
    mu: float | None = None,
    mu_wall: float | None = None,
) -> ContactNetwork:
    """Read an LMGC90-style packing (module docstring).

    Parameters
    ----------
    paths : list of Path
        ``particles.csv``, ``contacts.csv`` and optionally ``summary.json``.
    loaded : str or sequence of str, optional
        Names of the loaded walls (``"top"`` for ``wall_top``); default
        ``summary.json``'s ``params.load``; ``()`` fixes every wall.
    mu, mu_wall : float, optional
        Friction coefficients disk--disk and disk--wall (default from
        ``summary.json``, else 0).

    Raises
    ------
    FormatError
        Missing/unknown columns, NaN, truncated rows, unknown body numbers or
        contact types, an unknown wall name in ``loaded``.
    """
    ppath, cpath, spath = _roles(paths)
    summary: dict[str, Any] = {}
    if spath is not None:
        try:
            summary = dict(json.loads(spath.read_text(encoding="utf-8")))
        except (ValueError, TypeError) as exc:
            raise FormatError(f"{spath}: not a valid JSON summary: {exc}") from None
    params = dict(summary.get("params") or {})
    pt = read_table(ppath, PARTICLE_COLUMNS, PARTICLE_OPTIONAL, text=("kind",), what="LMGC90 body table")
    ct = read_table(cpath, CONTACT_COLUMNS, CONTACT_OPTIONAL, text=("type", "status"), what="LMGC90 contact table")
    kind = pt.text["kind"]
    body = pt.ints("body")
    disk = np.array([k == "disk" for k in kind])
    wall = np.array([k.startswith("wall_") for k in kind])
    other = np.flatnonzero(~disk & ~wall)
    if other.size:
        raise FormatError(f"{ppath}: line {int(pt.lines[other[0]])}, column 'kind': {kind[other[0]]!r}; expected "
                          "'disk' or 'wall_<name>'")
    x = np.column_stack([pt.get("x"), pt.get("y")])
    radius, mass, theta = pt.get("radius"), pt.get("mass"), pt.get("theta")
    names = [kind[k][len("wall_"):] for k in np.flatnonzero(wall)]
    load_names = loaded if loaded is not None else params.get("load", ())
    load_set = {load_names} if isinstance(load_names, str) else set(load_names)
    unknown = sorted(load_set - set(names))
    if unknown:
        raise FormatError(f"loaded: wall(s) {unknown} not in {ppath}; its walls are {names}")
    centroid = x[disk].mean(axis=0)
    walls = []
    for k, name in zip(np.flatnonzero(wall), names):
        n = np.array([-np.sin(theta[k]), np.cos(theta[k])])
        if (centroid - x[k]) @ n < 0:
            n = -n
        dofs = ["fixed", "fixed"]
        if name in load_set:
            dofs[int(np.argmax(np.abs(n)))] = "loaded"
        walls.append(Wall(x[k] + radius[k] * n, n, dofs=dofs, mass=float(mass[k]), name=name))
    disk_rows = np.flatnonzero(disk)
    all_ids = np.r_[body[disk_rows], body[wall]]
    ctype = ct.text["type"]
    bad = [a for a, t in enumerate(ctype) if t not in CONTACT_TYPES]
    if bad:
        raise FormatError(f"{cpath}: line {int(ct.lines[bad[0]])}, column 'type': {ctype[bad[0]]!r}; expected one "
                          f"of {CONTACT_TYPES}")
    lines = ct.lines
    an = index_ids(all_ids, ct.ints("an_body"), str(cpath), lines, "an_body", str(ppath))
    cd = index_ids(all_ids, ct.ints("cd_body"), str(cpath), lines, "cd_body", str(ppath))
    n_p = disk_rows.size
    for a, t in enumerate(ctype):
        want_wall = t == "DKJCx"
        if cd[a] >= n_p or (an[a] >= n_p) != want_wall:
            raise FormatError(f"{cpath}: line {int(lines[a])}: a {t} contact between bodies "
                              f"{int(all_ids[cd[a]])} (cd) and {int(all_ids[an[a]])} (an); expected cd a disk and an "
                              f"{'a wall' if want_wall else 'a disk'}")
    pairs = np.column_stack([an, cd])
    check_pairs(pairs, None, str(cpath), lines)
    is_wall = an >= n_p
    mu_d = mu if mu is not None else float(params.get("mu", 0.0))
    mu_w = mu_wall if mu_wall is not None else float(params.get("mu_wall", mu_d))
    points = np.column_stack([ct.get("cx"), ct.get("cy")]) if ct.has("cx") and ct.has("cy") else None
    status = ct.text.get("status")
    meta: dict[str, Any] = {
        "format": "lmgc90", "files": [str(ppath), str(cpath)] + ([str(spath)] if spath else []),
        "loaded_walls": sorted(load_set),
        "load_source": "argument" if loaded is not None else ("summary.json" if "load" in params else "none"),
        "mu_source": "argument" if mu is not None else ("summary.json" if "mu" in params else "default 0"),
        "conventions": "n from an to cd, t_lmgc = (n_y, -n_x): r = (fn, -ft) with i = an, j = cd",
        "force_unit": "N/m",  # LMGC90 2D: forces per unit thickness
    }
    if status is not None:
        vals, counts = np.unique(status, return_counts=True)
        meta["contact_status"] = {str(v): int(c) for v, c in zip(vals, counts)}
    if summary:
        meta["summary"] = summary
    return build_network(
        f"{ppath} + {cpath}", positions=x[disk_rows], radii=radius[disk_rows], ids=body[disk_rows], pairs=pairs,
        lines=lines, normal_force=ct.get("fn"), tangential=-ct.get("ft")[:, None], tangential_frame="local",
        masses=mass[disk_rows], inertia=None,
        velocities=np.column_stack([pt.get("vx"), pt.get("vy")])[disk_rows], spins=pt.get("omega")[disk_rows, None],
        boundaries=walls, gaps=ct.get("gap"), points=points, mu=np.where(is_wall, mu_w, mu_d), meta=meta,
    )
