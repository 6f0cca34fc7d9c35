"""contactopt's own files: ``.npz`` (numpy archive) and ``.json``.

Both hold every field of a :class:`~contactopt.ContactNetwork` exactly
(float64 values bit for bit), so ``load(save(net))`` rebuilds the same network.

The ``.npz`` format (version 1)
-------------------------------
A zip archive of ``.npy`` arrays written by :func:`numpy.savez_compressed`,
read with ``allow_pickle=False``:

===================  ===========  ==============================================
key                  shape/dtype  meaning
===================  ===========  ==============================================
``format``           () str       ``"contactopt-network"`` (identifies the file)
``version``          () int       ``1``
``positions``        (n_p, d) f8  particle centres
``radii``            (n_p,) f8    radii
``masses``           (n_p,) f8    masses (2D: per unit thickness unless the
                                  source says otherwise, see ``meta``)
``inertia``          (n_p,) f8    moments of inertia
``velocities``       (n_p, d) f8  translational velocities
``spins``            (n_p, 1|3)   angular velocities
``ids``              (n_p,) i8    user ids
``loads``            (n_p, d) f8  external forces on particles
``torques``          (n_p, 1|3)   external torques on particles
``pairs``            (n_c, 2) i8  body indices (i, j) of each contact
``normals``          (n_c, d) f8  unit normals from i to j
``points``           (n_c, d) f8  contact points
``gaps``             (n_c,) f8    gaps (negative: overlap)
``mu``               (n_c,) f8    friction coefficients
``shifts``           (n_c, d) i8  periodic image of j seen from i
``forces``           (n_c, d) f8  local reactions (absent: no forces)
``cell_lo``          (d,) f8      periodic cell (all four absent: no cell)
``cell_hi``          (d,) f8
``cell_periodic``    (d,) bool
``cell_stress``      (d, d) f8    prescribed mean stress (absent: none)
``boundaries``       () str       JSON list of boundary bodies
                                  (:meth:`contactopt.Wall.to_dict`)
``meta``             () str       JSON object, the network's ``meta``
===================  ===========  ==============================================

The JSON format (version 1)
---------------------------
One object ``{"format": "contactopt-network", "version": 1, "dim": d,
"particles": {...}, "contacts": {...}, "boundaries": [...], "cell": {...} |
null, "meta": {...}}``. ``particles`` holds the lists ``positions, radii,
masses, inertia, velocities, spins, ids, loads, torques``; ``contacts`` the
lists ``pairs, normals, points, gaps, mu, shifts`` and ``forces`` (``null``
when the network has none); ``cell`` is :meth:`contactopt.PeriodicCell.to_dict`.
Floats are written with ``repr`` (exact); infinities (e.g. the mass of a fixed
wall) as ``{"$float": "inf"}`` so that the file is strict JSON.
"""

from __future__ import annotations

import io
import zipfile
from pathlib import Path
from typing import IO, Any

import numpy as np
from numpy.typing import NDArray

from ..bodies import boundary_from_dict
from ..errors import FormatError, NetworkError
from ..network import ContactNetwork, PeriodicCell
from ._files import PathLike, atomic_write, from_json, to_json

__all__ = ["FORMAT_NAME", "VERSION", "write_npz", "read_npz", "write_json", "read_json", "network_to_dict",
           "network_from_dict"]

FORMAT_NAME = "contactopt-network"
VERSION = 1

PARTICLE_FIELDS = ("positions", "radii", "masses", "inertia", "velocities", "spins", "ids", "loads", "torques")
CONTACT_FIELDS = ("pairs", "normals", "points", "gaps", "mu", "shifts")
INT_FIELDS = ("ids", "pairs", "shifts")


def _build(kw: dict[str, Any], source: str) -> ContactNetwork:
    try:
        return ContactNetwork(**kw)
    except NetworkError as exc:
        raise FormatError(f"{source}: the stored network is inconsistent: {exc}") from exc


def _check_header(fmt: Any, version: Any, source: str) -> None:
    if fmt != FORMAT_NAME:
        raise FormatError(f"{source}: not a contactopt network file (format tag {fmt!r}, expected {FORMAT_NAME!r})")
    if version != VERSION:
        raise FormatError(f"{source}: unsupported contactopt file version {version!r}; this reader knows {VERSION}")


# ----------------------------------------------------------------------- npz
def write_npz(network: ContactNetwork, path: PathLike) -> Path:
    """Save ``network`` to a ``.npz`` file (format in the module docstring), atomically.

    Parameters
    ----------
    network : ContactNetwork
    path : str or os.PathLike
        Destination; written as given (no suffix is added).

    Returns
    -------
    Path
        The file written.
    """
    arrays: dict[str, NDArray[Any]] = {
        "format": np.array(FORMAT_NAME),
        "version": np.array(VERSION),
    }
    for name in PARTICLE_FIELDS + CONTACT_FIELDS:
        arrays[name] = np.asarray(getattr(network, name))
    if network.forces is not None:
        arrays["forces"] = np.asarray(network.forces)
    cell = network.cell
    if cell is not None:
        arrays["cell_lo"], arrays["cell_hi"], arrays["cell_periodic"] = cell.lo, cell.hi, cell.periodic
        if cell.stress is not None:
            arrays["cell_stress"] = cell.stress
    arrays["boundaries"] = np.array(to_json([b.to_dict() for b in network.boundaries]))
    arrays["meta"] = np.array(to_json(network.meta))
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)  # type: ignore[arg-type]

    def write(fh: IO[Any]) -> None:
        fh.write(buffer.getvalue())

    return atomic_write(path, write, binary=True)


def read_npz(path: PathLike) -> ContactNetwork:
    """Load a network saved by :func:`write_npz`.

    Raises
    ------
    FormatError
        If the file is not a zip archive (truncated, foreign), is not a
        contactopt network, or lacks a field.
    """
    source = str(path)
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {k: data[k] for k in data.files}
    except FileNotFoundError:
        raise FormatError(f"{source}: no such file") from None
    except (zipfile.BadZipFile, EOFError, OSError, ValueError) as exc:
        raise FormatError(
            f"{source}: cannot be read as a .npz archive ({type(exc).__name__}: {exc}); "
            "the file is truncated or not a contactopt .npz file"
        ) from None
    if not isinstance(arrays, dict) or "format" not in arrays:
        raise FormatError(f"{source}: not a contactopt network file (no 'format' entry; a foreign .npz archive?)")
    _check_header(str(arrays["format"]), int(arrays.get("version", -1)), source)
    missing = [k for k in PARTICLE_FIELDS + CONTACT_FIELDS + ("boundaries", "meta") if k not in arrays]
    if missing:
        raise FormatError(f"{source}: entries {missing} are missing; a contactopt .npz holds {list(PARTICLE_FIELDS + CONTACT_FIELDS)}")
    kw: dict[str, Any] = {k: arrays[k] for k in PARTICLE_FIELDS + CONTACT_FIELDS}
    kw["forces"] = arrays.get("forces")
    if "cell_lo" in arrays:
        try:
            kw["cell"] = PeriodicCell(arrays["cell_lo"], arrays["cell_hi"], arrays["cell_periodic"],
                                      arrays.get("cell_stress"))
        except (KeyError, NetworkError) as exc:
            raise FormatError(f"{source}: bad periodic cell: {exc}") from None
    boundaries = from_json(str(arrays["boundaries"]), f"{source} (entry 'boundaries')")
    try:
        kw["boundaries"] = [boundary_from_dict(b) for b in boundaries]
    except (KeyError, TypeError, NetworkError) as exc:
        raise FormatError(f"{source}: bad boundary body record: {exc}") from None
    kw["meta"] = from_json(str(arrays["meta"]), f"{source} (entry 'meta')")
    return _build(kw, source)


# ---------------------------------------------------------------------- JSON
def network_to_dict(network: ContactNetwork) -> dict[str, Any]:
    """The JSON document of ``network`` (module docstring), as Python objects."""
    return {
        "format": FORMAT_NAME,
        "version": VERSION,
        "dim": network.dim,
        "particles": {k: np.asarray(getattr(network, k)).tolist() for k in PARTICLE_FIELDS},
        "contacts": {
            **{k: np.asarray(getattr(network, k)).tolist() for k in CONTACT_FIELDS},
            "forces": None if network.forces is None else network.forces.tolist(),
        },
        "boundaries": [b.to_dict() for b in network.boundaries],
        "cell": None if network.cell is None else network.cell.to_dict(),
        "meta": network.meta,
    }


def _shaped(values: Any, name: str, n: int, width: int | None, source: str, dtype: Any = float) -> NDArray[Any]:
    """Lists from JSON to an array; an empty list keeps the expected width."""
    arr = np.asarray(values, dtype=dtype)
    if arr.size == 0 and width is not None:
        arr = arr.reshape(0, width)
    if arr.shape[0] != n:
        raise FormatError(f"{source}: '{name}' has {arr.shape[0]} rows, expected {n}")
    return arr


def network_from_dict(doc: Any, source: str) -> ContactNetwork:
    """Rebuild a network from :func:`network_to_dict` output."""
    if not isinstance(doc, dict) or "format" not in doc:
        raise FormatError(f"{source}: not a contactopt network file (no 'format' key; a foreign JSON file?)")
    _check_header(doc.get("format"), doc.get("version"), source)
    for key in ("dim", "particles", "contacts", "boundaries", "cell", "meta"):
        if key not in doc:
            raise FormatError(f"{source}: key {key!r} is missing; expected a contactopt network document")
    d = int(doc["dim"])
    parts, cons = doc["particles"], doc["contacts"]
    for name, group, fields in (("particles", parts, PARTICLE_FIELDS), ("contacts", cons, CONTACT_FIELDS)):
        missing = [k for k in fields if k not in group]
        if missing:
            raise FormatError(f"{source}: '{name}' lacks {missing}")
    n_p, n_c = len(parts["radii"]), len(cons["pairs"])
    n_rot = 1 if d == 2 else 3
    widths = {"positions": d, "velocities": d, "loads": d, "spins": n_rot, "torques": n_rot,
              "radii": None, "masses": None, "inertia": None, "ids": None,
              "pairs": 2, "normals": d, "points": d, "gaps": None, "mu": None, "shifts": d}
    kw: dict[str, Any] = {}
    try:
        for k in PARTICLE_FIELDS:
            kw[k] = _shaped(parts[k], k, n_p, widths[k], source, np.int64 if k in INT_FIELDS else float)
        for k in CONTACT_FIELDS:
            kw[k] = _shaped(cons[k], k, n_c, widths[k], source, np.int64 if k in INT_FIELDS else float)
        forces = cons.get("forces")
        kw["forces"] = None if forces is None else _shaped(forces, "forces", n_c, d, source)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, FormatError):
            raise
        raise FormatError(f"{source}: a particle or contact field is not a numeric table: {exc}") from None
    try:
        kw["boundaries"] = [boundary_from_dict(b) for b in doc["boundaries"]]
        cell = doc["cell"]
        kw["cell"] = None if cell is None else PeriodicCell(cell["lo"], cell["hi"], cell["periodic"], cell["stress"])
    except (KeyError, TypeError, NetworkError) as exc:
        raise FormatError(f"{source}: bad boundary or cell record: {exc}") from None
    kw["meta"] = doc["meta"]
    return _build(kw, source)


def write_json(network: ContactNetwork, path: PathLike, indent: int | None = None) -> Path:
    """Save ``network`` as a JSON document (module docstring), atomically."""
    text = to_json(network_to_dict(network), indent=indent)

    def write(fh: IO[Any]) -> None:
        fh.write(text)
        fh.write("\n")

    return atomic_write(path, write)


def read_json(path: PathLike) -> ContactNetwork:
    """Load a network saved by :func:`write_json`.

    Raises
    ------
    FormatError
        On invalid or truncated JSON (with line and column), a foreign
        document, or missing fields.
    """
    source = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FormatError(f"{source}: no such file") from None
    except UnicodeDecodeError:
        raise FormatError(f"{source}: not a UTF-8 text file; expected a contactopt JSON network") from None
    return network_from_dict(from_json(text, source), source)
