"""contactopt's CSV tables: ``particles.csv``, ``contacts.csv`` and ``system.json`` in a folder.

For spreadsheets and scripts in any language. SI units throughout: lengths in
m, masses in kg (2D: per metre of thickness), inertia in kg m^2, velocities
in m/s, angular velocities in rad/s, forces in N (2D: N/m), torques in N m.
Each CSV starts with a ``#`` comment line naming the table and the units.

``particles.csv`` (one row per particle, in contactopt's particle order)
    ``id`` (user id), ``x y [z]`` centre, ``radius``, ``mass``, ``inertia``,
    ``vx vy [vz]`` velocity, ``w`` (2D) or ``wx wy wz`` angular velocity,
    ``fx fy [fz]`` external force, ``tz`` (2D) or ``tx ty tz`` external torque.
``contacts.csv`` (one row per contact)
    ``i j`` body indices (particles ``0..n_p-1`` in the row order of
    ``particles.csv``, then boundary bodies in the order of ``system.json``;
    particle pairs ``i < j``, the boundary first), ``nx ny [nz]`` unit normal
    from i to j, ``cx cy [cz]`` contact point, ``gap`` (negative: overlap),
    ``mu``, ``sx sy [sz]`` periodic image of j, and, when the network carries
    forces, ``rn rt`` (2D) or ``rn rt1 rt2`` (3D): the local reaction, force on
    j ``= rn n + rt t`` in the tangent basis of :mod:`contactopt.frames`.
``system.json``
    ``{"format": "contactopt-csv", "version": 1, "dim", "boundaries", "cell",
    "meta", "units"}`` (boundary records as :meth:`contactopt.Wall.to_dict`).

Floats are written with ``repr``: a network comes back bit for bit.
"""

from __future__ import annotations

from pathlib import Path
from typing import IO, Any

import numpy as np

from ..bodies import boundary_from_dict
from ..errors import FormatError, NetworkError
from ..network import ContactNetwork, PeriodicCell
from ._files import PathLike, atomic_write, from_json, to_json
from ._table import read_table

__all__ = ["write_csv", "read_csv", "particle_columns", "contact_columns", "sniff", "UNITS"]

FORMAT_NAME = "contactopt-csv"
PARTICLE_TAG = "# contactopt particles"
CONTACT_TAG = "# contactopt contacts"
UNITS = {"length": "m", "mass": "kg (2D: kg/m)", "inertia": "kg m^2 (2D: kg m)", "velocity": "m/s",
         "angular velocity": "rad/s", "force": "N (2D: N/m)", "torque": "N m (2D: N)"}


def particle_columns(d: int) -> list[str]:
    """Column names of ``particles.csv`` in dimension ``d``."""
    ax = "xyz"[:d]
    rot = ["w"] if d == 2 else ["wx", "wy", "wz"]
    tq = ["tz"] if d == 2 else ["tx", "ty", "tz"]
    return ["id", *ax, "radius", "mass", "inertia", *(f"v{a}" for a in ax), *rot, *(f"f{a}" for a in ax), *tq]


def contact_columns(d: int, forces: bool) -> list[str]:
    """Column names of ``contacts.csv`` in dimension ``d``."""
    ax = "xyz"[:d]
    cols = ["i", "j", *(f"n{a}" for a in ax), *(f"c{a}" for a in ax), "gap", "mu", *(f"s{a}" for a in ax)]
    if forces:
        cols += ["rn", "rt"] if d == 2 else ["rn", "rt1", "rt2"]
    return cols


def sniff(path: Path, head: str) -> str | None:
    """``"csv"`` for contactopt's tables and ``system.json``."""
    if head.startswith(PARTICLE_TAG) or head.startswith(CONTACT_TAG):
        return "csv"
    if path.suffix.lower() == ".json" and f'"format": "{FORMAT_NAME}"' in head:
        return "csv"
    return None


def _fmt(row: Any) -> str:
    return ",".join(repr(int(v)) if isinstance(v, (int, np.integer)) else repr(float(v)) for v in row)


def write_csv(network: ContactNetwork, path: PathLike) -> list[Path]:
    """Write ``particles.csv``, ``contacts.csv`` and ``system.json`` into folder ``path``.

    Returns
    -------
    list of Path
        The three files.
    """
    folder = Path(path)
    folder.mkdir(parents=True, exist_ok=True)
    d = network.dim
    pcols = particle_columns(d)
    ccols = contact_columns(d, network.forces is not None)
    pdata = np.column_stack([network.radii, network.masses, network.inertia, network.velocities, network.spins,
                             network.loads, network.torques])

    def particles(fh: IO[Any]) -> None:
        fh.write(f"{PARTICLE_TAG} (SI units: m, kg, kg m^2, m/s, rad/s, N, N m; 2D per metre of thickness)\n")
        fh.write(",".join(pcols) + "\n")
        for p in range(network.n_particles):
            fh.write(f"{int(network.ids[p])},{_fmt(network.positions[p])},{_fmt(pdata[p])}\n")

    def contacts(fh: IO[Any]) -> None:
        fh.write(f"{CONTACT_TAG} (i, j body indices; n from i to j; r local reaction in N, 2D N/m)\n")
        fh.write(",".join(ccols) + "\n")
        for a in range(network.n_contacts):
            row = f"{int(network.pairs[a, 0])},{int(network.pairs[a, 1])},{_fmt(network.normals[a])}," \
                  f"{_fmt(network.points[a])},{float(network.gaps[a])!r},{float(network.mu[a])!r}," \
                  f"{_fmt(network.shifts[a])}"
            if network.forces is not None:
                row += "," + _fmt(network.forces[a])
            fh.write(row + "\n")

    system = {"format": FORMAT_NAME, "version": 1, "dim": d,
              "boundaries": [b.to_dict() for b in network.boundaries],
              "cell": None if network.cell is None else network.cell.to_dict(), "meta": network.meta, "units": UNITS}
    text = to_json(system, indent=1)

    def sysfile(fh: IO[Any]) -> None:
        fh.write(text + "\n")

    return [atomic_write(folder / "particles.csv", particles), atomic_write(folder / "contacts.csv", contacts),
            atomic_write(folder / "system.json", sysfile)]


def read_csv(paths: list[Path]) -> ContactNetwork:
    """Read the three files written by :func:`write_csv` (module docstring)."""
    roles: dict[str, Path] = {}
    for p in paths:
        with open(p, encoding="utf-8", errors="replace") as fh:
            head = fh.read(4096)
        if head.startswith(PARTICLE_TAG):
            roles.setdefault("particles", p)
        elif head.startswith(CONTACT_TAG):
            roles.setdefault("contacts", p)
        elif p.suffix.lower() == ".json" and FORMAT_NAME in head:
            roles.setdefault("system", p)
    missing = [r for r in ("particles", "contacts", "system") if r not in roles]
    if missing:
        raise FormatError(f"csv: missing {missing} among {[str(p) for p in paths]}; expected particles.csv, "
                          "contacts.csv and system.json written by contactopt")
    spath = roles["system"]
    system = from_json(spath.read_text(encoding="utf-8"), str(spath))
    if not isinstance(system, dict) or system.get("format") != FORMAT_NAME or system.get("version") != 1:
        raise FormatError(f"{spath}: expected format {FORMAT_NAME!r} version 1")
    d = int(system["dim"])
    pt = read_table(roles["particles"], particle_columns(d), what="particle table")
    cpath = roles["contacts"]
    with open(cpath, encoding="utf-8") as fh:
        has_forces = "rn" in fh.read(4096).splitlines()[1].split(",")
    ct = read_table(cpath, contact_columns(d, has_forces), what="contact table")
    ax = "xyz"[:d]

    def cols(table: Any, names: list[str]) -> Any:
        return np.column_stack([table.get(c) for c in names]).reshape(len(table), len(names))

    rot = ["w"] if d == 2 else ["wx", "wy", "wz"]
    tq = ["tz"] if d == 2 else ["tx", "ty", "tz"]
    try:
        cell = system["cell"]
        return ContactNetwork(
            cols(pt, list(ax)), pt.get("radius"), np.column_stack([ct.ints("i"), ct.ints("j")]).reshape(-1, 2),
            masses=pt.get("mass"), inertia=pt.get("inertia"), velocities=cols(pt, [f"v{a}" for a in ax]),
            spins=cols(pt, rot), ids=pt.ints("id"),
            boundaries=[boundary_from_dict(b) for b in system["boundaries"]],
            normals=cols(ct, [f"n{a}" for a in ax]), points=cols(ct, [f"c{a}" for a in ax]), gaps=ct.get("gap"),
            mu=ct.get("mu"), forces=cols(ct, contact_columns(d, True)[-d:]) if has_forces else None,
            shifts=np.column_stack([ct.ints(f"s{a}") for a in ax]).reshape(-1, d),
            loads=cols(pt, [f"f{a}" for a in ax]), torques=cols(pt, tq),
            cell=None if cell is None else PeriodicCell(cell["lo"], cell["hi"], cell["periodic"], cell["stress"]),
            meta=system.get("meta") or {},
        )
    except (NetworkError, KeyError, TypeError) as exc:
        raise FormatError(f"{roles['particles']} + {cpath}: the tables do not describe a valid network: {exc}") from exc
