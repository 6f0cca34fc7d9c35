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
(:mod:`contactopt.io.lammps`). Wall contacts (``compute wall/gran/local``,
mesh walls) are not read.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import FormatError
from ..network import ContactNetwork, PeriodicCell
from ._dem import build_network, check_pairs, index_ids
from ._dump import expand_columns
from .lammps import _sidecar, pick_snapshots, read_atoms, split_dumps

__all__ = ["read_liggghts", "KEYWORDS", "DEFAULT_COMPUTES"]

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

DEFAULT_COMPUTES = {"pgl": "pos id force_normal force_tangential delta"}


def _expand(computes: dict[str, str]) -> dict[str, str]:
    out = {}
    for cid, words in computes.items():
        vals = []
        for w in words.split():
            if w not in KEYWORDS:
                raise FormatError(f"computes[{cid!r}]: unknown pair/gran/local keyword {w!r}; known: {sorted(KEYWORDS)}")
            vals.append(KEYWORDS[w])
        out[cid] = " ".join(vals)
    return out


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


def read_liggghts(
    paths: list[Path],
    *,
    timestep: int | None = None,
    dim: int | None = None,
    computes: dict[str, str] | None = None,
    ignore_columns: tuple[str, ...] = (),
    mu: float | None = None,
    density: float | None = None,
    refine_box: bool = True,
) -> ContactNetwork:
    """Read a LIGGGHTS atom dump and ``pair/gran/local`` dump (module docstring).

    Parameters are those of :func:`contactopt.io.lammps.read_lammps`;
    ``computes`` lists ``pair/gran/local`` keywords per compute ID;
    ``refine_box`` recovers the periodic lengths beyond the header's 7 digits.
    """
    params = _sidecar(paths)
    atoms_path, local_path = split_dumps(paths, "liggghts")
    atoms, local = pick_snapshots(atoms_path, local_path, timestep)
    dens = density if density is not None else params.get("rho")
    parts = read_atoms(atoms, dim, dens, ignore_columns)
    d = parts["dim"]
    direct = {v for vals in KEYWORDS.values() for v in vals.split()}
    qmap = expand_columns(local.columns, _expand(DEFAULT_COMPUTES if computes is None else computes), direct,
                          local.path, local.first_line - 1, ignore_columns)
    head = local.first_line - 1
    for need in ("id1", "id2"):
        if need not in qmap:
            raise FormatError(f"{local.path}: line {head}: no column gives {need!r} (keyword 'id'); columns give "
                              f"{sorted(qmap)}")
    lines = local.first_line + np.arange(local.data.shape[0])

    def vec(names: str) -> NDArray[np.float64] | None:
        keys = names.split()
        if not any(k in qmap for k in keys):
            return None
        missing = [k for k in keys if k not in qmap]
        if missing:
            raise FormatError(f"{local.path}: line {head}: components {missing} are missing")
        return local.data[:, [qmap[k] for k in keys]]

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
    lo, hi, boundary = parts["box"]
    meta: dict[str, Any] = {
        "format": "liggghts", "timestep": atoms.timestep, "files": [str(atoms.path), str(local.path)],
        "box": {"lo": lo.tolist(), "hi": hi.tolist(), "boundary": list(boundary)},
        "mu_source": mu_src, "gap_source": gap_source, "box_refinement": refinement,
        "mass_model": "sphere masses and 2/5 m R^2",
        "conventions": "forces on atom 1: r_n = |force_normal|, r_t from -force_tangential (force on atom 2)",
    }
    if params:
        meta["params"] = params
    return build_network(
        f"{atoms.path} + {local.path}", positions=x, radii=radii, ids=parts["ids"], pairs=pairs, lines=lines,
        normal_force=r_n, tangential=tang, masses=parts["masses"], inertia=parts["inertia"],
        velocities=parts["velocities"], spins=parts["spins"], gaps=gaps,
        points=None if cp is None else cp[:, :d], cell=cell, mu=mu_val, meta=meta,
    )
