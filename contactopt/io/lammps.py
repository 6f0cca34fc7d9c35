"""LAMMPS text dumps: atoms (``dump custom``) plus contacts (``dump local``).

Reading
-------
Two files of one packing: a ``dump custom`` of the atoms and a ``dump local``
of the contacts from ``compute pair/local`` (granular pair styles) and
``compute property/local patom1 patom2``, e.g.::

    compute pl all pair/local dist force p1 p2 p3 cutoff radius
    compute pr all property/local patom1 patom2 cutoff radius
    dump    da all custom 1000 particles.dump id x y z radius mass vx vy vz
    dump    dc all local 1000 contacts.dump c_pr[1] c_pr[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4] c_pl[5]

Columns are found by name. Atom columns: ``id``, positions (``x y z``, or
unwrapped ``xu yu zu``, or scaled ``xs ys zs``), ``radius`` or ``diameter``,
optionally ``mass`` (else a ``density`` column, else the ``density``
argument, times the sphere volume), ``vx vy vz``,
``omegax omegay omegaz``; other standard per-atom columns (``type``, ``ix``,
``fx``, ...) are accepted and ignored. A local dump names its columns
``c_ID[k]``: value k of compute ``ID``. ``computes={ID: "keywords"}`` says what
each compute outputs (default: the two computes above, ``{"pr": "patom1
patom2", "pl": "dist force p1 p2 p3"}``). Columns literally named after a
quantity (``patom1``, ``force``, ...) need no description.

Quantities (LAMMPS manual, ``compute pair/local`` and ``pair gran/*``):
``patom1 patom2`` the atom ids, ``dist`` the centre distance, ``force`` the
normal force (repulsive positive), ``p1 p2 p3`` the x, y, z components of the
tangential (shear) force acting on atom 1. Hence the force on atom 2 is
``force * n - p`` with ``n`` from atom 1 to atom 2; contactopt keeps
``r_n = force`` and projects ``-p`` (or ``p`` when the pair is swapped to
``i < j``) on its tangent basis. Gaps are ``dist - R_1 - R_2``; the file's
``dist`` must agree with the positions (minimum image) to 1e-6 of the radii.

Box and boundaries come from the dump header (``pp`` directions periodic);
``dimension 2`` is recognised from a constant ``z`` (and zero ``vz``), or
forced with ``dim=``. In 2D, LAMMPS gives *sphere* masses: they are kept as
they are (forces are in newtons, not per metre of thickness) with the sphere
moment of inertia ``2/5 m R^2``; ``meta["mass_model"]`` says so.

Multi-snapshot files: ``timestep=`` picks one (default: the last); both files
must hold the same timestep.

Writing
-------
:func:`write_lammps` writes the same two files (``particles.dump``,
``contacts.dump``) into a folder, with the default compute layout above, so
that :func:`read_lammps` reads them back.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from ..errors import FormatError
from ..network import ContactNetwork, PeriodicCell
from ._dem import build_network, check_pairs, index_ids
from ._dump import DumpSnapshot, dump_kind, expand_columns, read_dump
from ._files import PathLike, atomic_write

__all__ = ["read_lammps", "write_lammps", "DEFAULT_COMPUTES", "ATOM_COLUMNS", "read_atoms", "sniff"]

DEFAULT_COMPUTES = {"pr": "patom1 patom2", "pl": "dist force p1 p2 p3"}
"""What ``c_pr[k]`` and ``c_pl[k]`` hold by default (the recipe in the module docstring)."""

ATOM_COLUMNS = frozenset(
    "id type mol proc element x y z xu yu zu xs ys zs xsu ysu zsu ix iy iz radius diameter mass density q "
    "vx vy vz omegax omegay omegaz angmomx angmomy angmomz fx fy fz tqx tqy tqz".split()
)
"""Per-atom columns the atom reader knows (the unused ones are ignored)."""

LOCAL_QUANTITIES = frozenset("patom1 patom2 dist force p1 p2 p3".split())


def sniff(path: Path, head: str) -> str | None:
    """``"dump-atoms"`` for an atom dump (LAMMPS or LIGGGHTS: the contact dump
    decides), ``"liggghts"`` / ``"lammps"`` for a local dump of contacts."""
    kind = dump_kind(head)
    if kind is None:
        return None
    if kind == "ATOMS":
        return "dump-atoms"
    return "liggghts" if _looks_liggghts(head) else "lammps"


def _looks_liggghts(head: str) -> bool:
    """A local dump of one compute's columns, or named LIGGGHTS columns. A
    LAMMPS contact dump needs two computes (``pair/local`` has no atom ids:
    they come from ``property/local``); LIGGGHTS' ``pair/gran/local`` and
    ``wall/gran/local`` hold ids and forces in one."""
    for line in head.splitlines():
        if line.startswith("ITEM: ENTRIES"):
            cols = line.split()[2:]
            stems = {c.partition("[")[0] for c in cols}
            return (len(stems) == 1 and all(c.startswith("c_") for c in cols)) or "delta" in cols
    return False


def _sidecar(paths: list[Path]) -> dict[str, Any]:
    """Parameters from a ``params.json`` next to the dumps (empty if none)."""
    for p in paths:
        if p.name == "params.json":
            try:
                return dict(json.loads(p.read_text(encoding="utf-8")))
            except (ValueError, TypeError) as exc:
                raise FormatError(f"{p}: not a valid JSON parameter file: {exc}") from None
    return {}


def split_dumps(paths: list[Path], name: str) -> tuple[Path, Path]:
    """The atom dump and the local dump among ``paths``."""
    heads: dict[Path, str | None] = {}
    for p in paths:
        with open(p, "rb") as fh:
            heads[p] = dump_kind(fh.read(4096).decode("utf-8", errors="replace"))
    atoms = [p for p, k in heads.items() if k == "ATOMS"]
    local = [p for p, k in heads.items() if k == "ENTRIES"]
    if len(atoms) != 1 or len(local) != 1:
        raise FormatError(
            f"{name}: expected one atom dump (ITEM: ATOMS) and one local dump of contacts (ITEM: ENTRIES), "
            f"got {len(atoms)} and {len(local)} among {[str(p) for p in paths]}"
        )
    return atoms[0], local[0]


def pick_snapshots(atoms_path: Path, local_path: Path, timestep: int | None) -> tuple[DumpSnapshot, DumpSnapshot]:
    """Matching snapshots of the atom and local dumps (same timestep, same box)."""
    atoms = read_dump(atoms_path, timestep)
    local = read_dump(local_path, timestep)
    if atoms.timestep != local.timestep:
        raise FormatError(
            f"mismatched snapshots: {atoms_path} (last timestep {atoms.timestep}) and {local_path} (last timestep "
            f"{local.timestep}); pass timestep= one of {sorted(set(atoms.timesteps) & set(local.timesteps))}"
        )
    check_same_box(atoms, local)
    return atoms, local


def check_same_box(atoms: DumpSnapshot, local: DumpSnapshot) -> None:
    """Two snapshots of one timestep must have the same box (to 1e-9 of its size)."""
    if not (np.allclose(atoms.lo, local.lo, rtol=0, atol=1e-9 * np.abs(atoms.lo).max(initial=1.0))
            and np.allclose(atoms.hi, local.hi, rtol=0, atol=1e-9 * np.abs(atoms.hi).max(initial=1.0))):
        raise FormatError(f"mismatched snapshots: {atoms.path} and {local.path} have different boxes at timestep "
                          f"{atoms.timestep} ({atoms.lo}..{atoms.hi} vs {local.lo}..{local.hi})")


def read_atoms(snap: DumpSnapshot, dim: int | None, density: float | None,
               ignore_columns: tuple[str, ...]) -> dict[str, Any]:
    """Particle arrays of an atom snapshot: ids, positions, radii, masses,
    inertia, velocities, spins, dim, cell."""
    path, line = snap.path, snap.first_line - 1
    cols = snap.columns
    unknown = [c for c in cols if c not in ATOM_COLUMNS and c not in ignore_columns]
    if unknown:
        raise FormatError(f"{path}: line {line}: unknown atom column {unknown[0]!r}; known columns: "
                          f"{' '.join(sorted(ATOM_COLUMNS))}; pass ignore_columns=({unknown[0]!r},) to skip it")
    if "id" not in cols:
        raise FormatError(f"{path}: line {line}: column 'id' is missing; the header has {' '.join(cols)}")
    for trio in (("x", "y", "z"), ("xu", "yu", "zu"), ("xs", "ys", "zs")):
        if all(c in cols for c in trio[:2]):
            break
    else:
        raise FormatError(f"{path}: line {line}: no position columns; expected 'x y z' (or 'xu yu zu', 'xs ys zs'), "
                          f"the header has {' '.join(cols)}")
    if "radius" not in cols and "diameter" not in cols:
        raise FormatError(f"{path}: line {line}: column 'radius' (or 'diameter') is missing; the header has "
                          f"{' '.join(cols)}")
    L = snap.hi - snap.lo
    x = np.column_stack([snap.column(c) if c in cols else np.zeros(snap.data.shape[0]) for c in trio])
    if trio[0] == "xs":
        x = snap.lo + x * L
    z_const = bool(np.ptp(x[:, 2]) == 0) if x.shape[0] else True
    vz = snap.column("vz") if "vz" in cols else np.zeros(x.shape[0])
    if dim is None:
        dim = 2 if (z_const and not np.any(vz)) else 3
    if dim not in (2, 3):
        raise FormatError(f"dim: expected 2 or 3, got {dim}")
    if dim == 2:
        for name, values in ((trio[2], x[:, 2]), ("vz", vz)):
            if np.ptp(values) > 0 or (name == "vz" and np.any(values)):
                r = int(np.argmax(np.abs(values - values[0])))
                raise FormatError(
                    f"{path}: line {snap.line_of(r)}, column {name!r}: value {float(values[r])!r} differs from the first "
                    f"row's {float(values[0])!r}; a 2D dump has the same z and zero vz for every atom (a 3D file read as 2D?)"
                )
    ids_f = snap.column("id")
    ids = ids_f.astype(np.int64)
    if np.any(ids != ids_f):
        r = int(np.flatnonzero(ids != ids_f)[0])
        raise FormatError(f"{path}: line {snap.line_of(r)}, column 'id': {float(ids_f[r])!r} is not an integer id")
    vals, counts = np.unique(ids, return_counts=True)
    if np.any(counts > 1):
        dup = int(vals[counts > 1][0])
        rows = np.flatnonzero(ids == dup)
        raise FormatError(f"{path}: lines {snap.line_of(int(rows[0]))} and {snap.line_of(int(rows[1]))}: atom id "
                          f"{dup} appears twice")
    R = snap.column("radius") if "radius" in cols else 0.5 * snap.column("diameter")
    if "mass" in cols:
        m = snap.column("mass")
    elif "density" in cols:
        m = snap.column("density") * 4.0 / 3.0 * np.pi * R**3
    elif density is not None:
        m = density * 4.0 / 3.0 * np.pi * R**3
    else:
        raise FormatError(f"{path}: line {line}: columns 'mass' and 'density' are missing; pass density= (kg/m^3) "
                          "or add mass to the dump")
    for name, arr in (("radius" if "radius" in cols else "diameter", R), ("mass", m)):
        bad = np.flatnonzero(arr <= 0)
        if bad.size:
            raise FormatError(f"{path}: line {snap.line_of(int(bad[0]))}, column {name!r}: {float(arr[bad[0]])!r}; "
                              "expected a positive value")
    v = np.column_stack([snap.column(c) if c in cols else np.zeros(x.shape[0]) for c in ("vx", "vy", "vz")])
    w = np.column_stack([snap.column(c) if c in cols else np.zeros(x.shape[0])
                         for c in ("omegax", "omegay", "omegaz")])
    periodic = snap.periodic[:dim]
    cell = PeriodicCell(snap.lo[:dim], snap.hi[:dim], periodic) if np.any(periodic) else None
    return {
        "ids": ids, "positions": x[:, :dim], "radii": R, "masses": m, "inertia": 0.4 * m * R**2,
        "velocities": v[:, :dim], "spins": w[:, 2:] if dim == 2 else w, "dim": dim, "cell": cell,
        "box": (snap.lo, snap.hi, snap.boundary),
    }


def _min_image_dist(x: NDArray[np.float64], i: NDArray[np.int64], j: NDArray[np.int64],
                    cell: PeriodicCell | None) -> NDArray[np.float64]:
    delta = x[j] - x[i]
    if cell is not None:
        delta = delta + cell.minimum_image(delta) * cell.lengths
    return np.asarray(np.linalg.norm(delta, axis=1))


def read_lammps(
    paths: list[Path],
    *,
    timestep: int | None = None,
    dim: int | None = None,
    computes: dict[str, str] | None = None,
    ignore_columns: tuple[str, ...] = (),
    mu: float | None = None,
    density: float | None = None,
) -> ContactNetwork:
    """Read a LAMMPS atom dump and contact dump (module docstring).

    Parameters
    ----------
    paths : list of Path
        The two dumps, in any order (plus an optional ``params.json`` whose
        ``mu`` and ``rho`` are used when ``mu`` / ``density`` are not given,
        and which is kept in ``meta["params"]``).
    timestep : int, optional
        Snapshot to read; default the last (both files must hold it).
    dim : {2, 3}, optional
        Force the dimension; inferred from ``z`` when omitted.
    computes : dict, optional
        ``{compute ID: "keywords"}`` describing the local dump's ``c_ID[k]``
        columns; default :data:`DEFAULT_COMPUTES`.
    ignore_columns : tuple of str
        Columns to skip instead of rejecting as unknown.
    mu : float, optional
        Friction coefficient of every contact (default ``params.json``'s
        ``mu``, else 0, recorded in ``meta["mu_source"]``).
    density : float, optional
        Used when the atom dump has no ``mass`` column.

    Returns
    -------
    ContactNetwork
        With the file's forces, the box as periodic cell, and the default load
        of :mod:`contactopt.io._dem`.
    """
    params = _sidecar(paths)
    atoms_path, local_path = split_dumps(paths, "lammps")
    atoms, local = pick_snapshots(atoms_path, local_path, timestep)
    dens = density if density is not None else params.get("rho")
    parts = read_atoms(atoms, dim, dens, ignore_columns)
    d = parts["dim"]
    qmap = expand_columns(local.columns, DEFAULT_COMPUTES if computes is None else computes,
                          set(LOCAL_QUANTITIES), local.path, local.first_line - 1, ignore_columns)
    for need in ("patom1", "patom2", "force"):
        if need not in qmap:
            raise FormatError(f"{local.path}: line {local.first_line - 1}: no column gives {need!r}; columns "
                              f"{' '.join(local.columns)} give {sorted(qmap)}; describe the computes with computes=")
    lines = local.first_line + np.arange(local.data.shape[0])

    def q(name: str) -> NDArray[np.float64]:
        return local.data[:, qmap[name]]

    i = index_ids(parts["ids"], q("patom1").astype(np.int64), str(local.path), lines, local.columns[qmap["patom1"]],
                  str(atoms.path))
    j = index_ids(parts["ids"], q("patom2").astype(np.int64), str(local.path), lines, local.columns[qmap["patom2"]],
                  str(atoms.path))
    pairs = np.column_stack([i, j])
    check_pairs(pairs, None, str(local.path), lines)
    radii, x, cell = parts["radii"], parts["positions"], parts["cell"]
    gaps = None
    if "dist" in qmap:
        dist = q("dist")
        geo = _min_image_dist(x, i, j, cell)
        off = np.abs(dist - geo) > 1e-6 * (radii[i] + radii[j])
        if np.any(off):
            k = int(np.flatnonzero(off)[0])
            raise FormatError(
                f"{local.path}: line {int(lines[k])}, column {local.columns[qmap['dist']]!r}: distance {float(dist[k])!r} "
                f"but the atom positions give {float(geo[k])!r}; the contact dump does not match the atom dump "
                f"{atoms.path} (or computes= describes the columns wrongly)"
            )
        gaps = dist - radii[i] - radii[j]
    tang = None
    names = ("p1", "p2", "p3")
    if any(p in qmap for p in names):
        missing = [p for p in names[:d] if p not in qmap]
        if missing:
            raise FormatError(f"{local.path}: line {local.first_line - 1}: tangential force components {missing} "
                              "are missing")
        p = np.column_stack([q(c) if c in qmap else np.zeros(len(i)) for c in names])
        if d == 2 and np.any(p[:, 2] != 0):
            k = int(np.flatnonzero(p[:, 2])[0])
            raise FormatError(f"{local.path}: line {int(lines[k])}, column {local.columns[qmap['p3']]!r}: "
                              f"{float(p[k, 2])!r}; a 2D dump has zero z components (a 3D file read as 2D?)")
        tang = -p[:, :d]  # tangential force on atom 2
    mu_val, mu_src = (mu, "argument") if mu is not None else (
        (float(params["mu"]), "params.json") if "mu" in params else (0.0, "default (no mu given)"))
    lo, hi, boundary = parts["box"]
    meta: dict[str, Any] = {
        "format": "lammps", "timestep": atoms.timestep, "files": [str(atoms.path), str(local.path)],
        "box": {"lo": lo.tolist(), "hi": hi.tolist(), "boundary": list(boundary)},
        "mu_source": mu_src,
        "mass_model": "sphere masses and 2/5 m R^2 (LAMMPS atom_style sphere)",
        "conventions": "r_n = force; r_t from -(p1, p2, p3), the tangential force on atom 2",
    }
    if params:
        meta["params"] = params
    return build_network(
        f"{atoms.path} + {local.path}", positions=x, radii=radii, ids=parts["ids"], pairs=pairs, lines=lines,
        normal_force=q("force"), tangential=tang, masses=parts["masses"], inertia=parts["inertia"],
        velocities=parts["velocities"], spins=parts["spins"], gaps=gaps, cell=cell, mu=mu_val, meta=meta,
    )


# -------------------------------------------------------------------- writer
def _box(network: ContactNetwork) -> tuple[NDArray[np.float64], NDArray[np.float64], list[str]]:
    d = network.dim
    if network.cell is not None:
        lo, hi = network.cell.lo.copy(), network.cell.hi.copy()
        flags = ["pp" if p else "ff" for p in network.cell.periodic]
    else:
        lo = (network.positions - network.radii[:, None]).min(axis=0)
        hi = (network.positions + network.radii[:, None]).max(axis=0)
        flags = ["ff"] * d
    if d == 2:
        rmax = float(network.radii.max())
        lo, hi, flags = np.r_[lo, -rmax], np.r_[hi, rmax], flags + ["pp"]
    return lo, hi, flags


def _xyz(values: NDArray[np.float64]) -> NDArray[np.float64]:
    return values if values.shape[1] == 3 else np.column_stack([values, np.zeros(values.shape[0])])


def lammps_ids(network: ContactNetwork) -> tuple[NDArray[np.int64], str]:
    """Atom ids for a LAMMPS file, which must be positive: the network's ids
    when they all are, else ``1..n`` in particle order; and a note saying which."""
    if np.all(network.ids > 0):
        return network.ids, "network ids"
    return np.arange(1, network.n_particles + 1), "ids 1..n in particle order (network ids include <= 0)"


def write_dump_header(fh: IO[Any], timestep: int, what: str, n: int, lo: NDArray[np.float64],
                      hi: NDArray[np.float64], flags: list[str], columns: str) -> None:
    fh.write(f"ITEM: TIMESTEP\n{timestep}\nITEM: NUMBER OF {what}\n{n}\nITEM: BOX BOUNDS {' '.join(flags)}\n")
    for a in range(3):
        fh.write(f"{float(lo[a])!r} {float(hi[a])!r}\n")
    fh.write(f"ITEM: {'ATOMS' if what == 'ATOMS' else 'ENTRIES'} {columns}\n")


def _write_rows(fh: IO[Any], ints: NDArray[np.int64], floats: NDArray[np.float64], chunk: int = 1 << 16) -> None:
    """Rows of integer columns then float columns, floats as ``repr`` (exact round trip), ``chunk`` rows at a time."""
    for start in range(0, ints.shape[0], chunk):
        rows = zip(ints[start:start + chunk].tolist(), floats[start:start + chunk].tolist())
        fh.write("".join(" ".join(map(str, a)) + " " + " ".join(map(repr, b)) + "\n" for a, b in rows))


def write_lammps(network: ContactNetwork, path: PathLike, timestep: int = 0) -> list[Path]:
    """Write ``particles.dump`` and ``contacts.dump`` into the folder ``path``.

    The contact dump uses the default compute layout (:data:`DEFAULT_COMPUTES`):
    ``c_pr[1] c_pr[2]`` = atom ids, ``c_pl[1..5]`` = dist, force (``r_n``),
    and the tangential force on atom 1. Only particle--particle contacts can
    be written (``compute pair/local`` has no walls). Atom ids are the
    network's when all are positive, else ``1..n`` in particle order
    (:func:`lammps_ids`; LAMMPS rejects ids <= 0). External loads are not
    written: a dump holds no loads.

    Raises
    ------
    FormatError
        If the network has wall contacts or no forces.
    """
    if network.forces is None:
        raise FormatError("write_lammps: the network carries no forces; a contact dump needs them")
    if np.any(network.is_wall_contact):
        raise FormatError(f"write_lammps: {int(network.is_wall_contact.sum())} wall contact(s); LAMMPS pair/local "
                          "dumps hold particle pairs only (use npz/json, or subset_contacts to drop them)")
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    lo, hi, flags = _box(network)
    x, v = _xyz(network.positions), _xyz(network.velocities)
    w = network.spins if network.dim == 3 else np.column_stack([np.zeros((network.n_particles, 2)), network.spins])
    ids, _ = lammps_ids(network)

    def atoms(fh: IO[Any]) -> None:
        write_dump_header(fh, timestep, "ATOMS", network.n_particles, lo, hi, flags,
                          "id x y z radius mass vx vy vz omegax omegay omegaz")
        _write_rows(fh, ids[:, None], np.column_stack([x, network.radii, network.masses, v, w]))

    r = network.forces
    f_on_j = np.einsum("akl,ak->al", network.basis[:, 1:], r[:, 1:])
    p1 = _xyz(-f_on_j)  # tangential force on atom 1 (= i)
    dist = network.radii[network.pairs[:, 0]] + network.radii[network.pairs[:, 1]] + network.gaps  # keeps the gaps

    def contacts(fh: IO[Any]) -> None:
        write_dump_header(fh, timestep, "ENTRIES", network.n_contacts, lo, hi, flags,
                          "c_pr[1] c_pr[2] c_pl[1] c_pl[2] c_pl[3] c_pl[4] c_pl[5]")
        _write_rows(fh, ids[network.pairs], np.column_stack([dist, r[:, 0], p1]))

    return [atomic_write(folder / "particles.dump", atoms), atomic_write(folder / "contacts.dump", contacts)]
