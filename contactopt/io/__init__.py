"""Reading and writing contact networks: one front door, one module per format.

:func:`read` takes a file, a list of files, or a folder holding a format's
files, infers the format from the files themselves (extension, header line,
format tag) unless ``format=`` is given, and passes its keyword options to
that format's reader. :func:`write` infers the format from the destination's
suffix. When the format cannot be inferred, the error lists what was found
and the formats available.

=================  =====  =====  ==========================================================
format             read   write  files (module)
=================  =====  =====  ==========================================================
``npz``            yes    yes    ``*.npz`` (:mod:`.native`)
``json``           yes    yes    ``*.json`` with a contactopt format tag (:mod:`.native`)
``node-link``      yes    yes    ``*.graph.json``, networkx node-link (:mod:`.graph`)
``graphml``        yes    yes    ``*.graphml`` (:mod:`.graph`)
``csv``            yes    yes    folder: particles.csv, contacts.csv, system.json (:mod:`.csv_`)
``lammps``         yes    yes    atom dump + local dump of pair/local (:mod:`.lammps`); folder
``liggghts``       yes    no     atom dump + local dump of pair/gran/local (:mod:`.liggghts`)
``lmgc90``         yes    no     particles.csv, contacts.csv, summary.json (:mod:`.lmgc90`)
``yade``           yes    no     particles_raw.csv, contacts_raw.csv, cell.json (:mod:`.yade`)
``yade-vtk``       yes    no     YADE VTKExporter ``*-spheres-*.vtk``, ``*-intrs-*.vtk``,
                                 ``*-periCell-*.vtk`` (:mod:`.yade_vtk`)
``vtk``            yes    yes    ``*.vtk`` legacy poly-data for ParaView (:mod:`.vtk`)
``vtp``            no     yes    ``*.vtp`` XML poly-data for ParaView (:mod:`.vtk`)
``lammps-data``    yes    yes    ``*.data`` LAMMPS read_data file of the particles
                                 (:mod:`.lammps_data`)
``fclib``          yes    yes    ``*.hdf5``, ``*.h5`` FCLIB frictional contact problem; reads and
                                 writes a :class:`~contactopt.contact.ContactProblem`, not a
                                 network (:mod:`.fclib`)
=================  =====  =====  ==========================================================

Readers of DEM exports (lammps, liggghts, lmgc90, yade) convert each code's
sign and frame conventions to contactopt's (docs/design.md section 2; each module
docstring says how), keep the file's normal and tangential forces in
``network.forces``, and set the default load that makes the packing a static
problem: a periodic cell gets the mean stress of the file's forces, a loaded
wall the file's total reaction on it. ``meta["static_imbalance"]`` reports how
far the file's forces are from equilibrium (:func:`static_imbalance`).

Formats register themselves in :data:`FORMATS`.
"""

from __future__ import annotations

import inspect
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..errors import FormatError, OptionError
from ..network import ContactNetwork
from . import csv_, fclib, graph, lammps, lammps_data, liggghts, lmgc90, native, vtk, yade, yade_vtk
from ._files import PathLike
from .quality import Imbalance, nearest_admissible, static_imbalance

if TYPE_CHECKING:
    from ..contact.problem import ContactProblem

__all__ = ["read", "write", "write_format", "FORMATS", "Format", "sniff", "static_imbalance", "Imbalance", "nearest_admissible"]


@dataclass(frozen=True)
class Format:
    """A file format: how to read it, how to write it, which files are its own.

    Attributes
    ----------
    name : str
        The ``format=`` value.
    description : str
        One line for messages and docs.
    reader : callable or None
        ``reader(paths, **options) -> ContactNetwork`` (a ContactProblem for
        ``fclib``); ``paths`` is the list of the files (main files and sidecars)
        given to :func:`read`.
    writer : callable or None
        ``writer(network, path, **options) -> Path | list[Path]`` (``fclib``:
        ``writer(problem, path, **options)``).
    suffixes : tuple of str
        Destination suffixes that select this format in :func:`write`.
    """

    name: str
    description: str
    reader: Callable[..., ContactNetwork | ContactProblem] | None
    writer: Callable[..., Any] | None
    suffixes: tuple[str, ...] = ()


def _single(fn: Callable[..., Any], name: str) -> Callable[..., Any]:
    def reader(paths: Sequence[Path], **options: Any) -> Any:
        main = [p for p in paths if sniff(p) == name]
        if len(main) != 1:
            raise FormatError(f"{name}: expected exactly one {name} file, got {[str(p) for p in paths]}")
        return fn(main[0], **options)

    reader.__wrapped__ = fn  # type: ignore[attr-defined]
    return reader


FORMATS: dict[str, Format] = {
    "npz": Format("npz", "contactopt .npz archive", _single(native.read_npz, "npz"), native.write_npz, (".npz",)),
    "json": Format("json", "contactopt JSON document", _single(native.read_json, "json"), native.write_json,
                   (".json",)),
    "node-link": Format("node-link", "networkx node-link JSON", _single(graph.read_node_link, "node-link"),
                        graph.write_node_link, (".graph.json",)),
    "graphml": Format("graphml", "networkx GraphML", _single(graph.read_graphml, "graphml"), graph.write_graphml,
                      (".graphml",)),
    "lammps": Format("lammps", "LAMMPS dump custom atoms + dump local of pair/local contacts", lammps.read_lammps,
                     lammps.write_lammps),
    "liggghts": Format("liggghts", "LIGGGHTS dump custom atoms + dump local of pair/gran/local",
                       liggghts.read_liggghts, None),
    "lmgc90": Format("lmgc90", "LMGC90-style CSV tables of bodies and contacts (2D disks, walls)",
                     lmgc90.read_lmgc90, None),
    "yade": Format("yade", "YADE tables of O.bodies and O.interactions (+ cell.json)", yade.read_yade, None),
    "yade-vtk": Format("yade-vtk", "YADE VTKExporter legacy VTK files: spheres + interactions (+ periCell)",
                       yade_vtk.read_yade_vtk, None),
    "csv": Format("csv", "contactopt CSV tables (particles.csv, contacts.csv, system.json)", csv_.read_csv,
                  csv_.write_csv),
    "vtk": Format("vtk", "legacy ASCII VTK poly-data for ParaView", _single(vtk.read_vtk, "vtk"), vtk.write_vtk,
                  (".vtk",)),
    "vtp": Format("vtp", "VTK XML poly-data for ParaView", None, vtk.write_vtp, (".vtp",)),
    "lammps-data": Format("lammps-data", "LAMMPS read_data file of the particles (atom_style sphere)",
                          _single(lammps_data.read_lammps_data, "lammps-data"), lammps_data.write_lammps_data,
                          (".data",)),
    "fclib": Format("fclib", "FCLIB HDF5 frictional contact problem (a ContactProblem, not a network)",
                    _single(fclib.read_fclib, "fclib"), fclib.write_fclib, (".hdf5", ".h5")),
}

SNIFFERS: list[Callable[[Path, str], str | None]] = [csv_.sniff, lammps.sniff, lammps_data.sniff, lmgc90.sniff, yade.sniff,
                                                    yade_vtk.sniff, vtk.sniff]
"""Format modules add ``sniffer(path, head) -> format name | "aux" | None``;
``head`` is the file's first 4 kB decoded as text (empty for binary files)."""


def _head(path: Path) -> tuple[bytes, str]:
    with open(path, "rb") as fh:
        raw = fh.read(4096)
    try:
        return raw, raw.decode("utf-8")
    except UnicodeDecodeError:
        # a 4 kB cut may split a multi-byte character
        return raw, raw[:-4].decode("utf-8", errors="replace") if len(raw) == 4096 else ""


def sniff(path: PathLike) -> str | None:
    """The format of one file, ``"aux"`` for a recognised sidecar (parameters,
    summaries), or None when unknown."""
    p = Path(path)
    raw, head = _head(p)
    name = p.name.lower()
    if raw.startswith(b"PK") and name.endswith(".npz"):
        return "npz"
    if raw.startswith(fclib.HDF5_SIGNATURE) or name.endswith((".hdf5", ".h5")):
        return "fclib"
    if name.endswith(".graphml") or (head.lstrip().startswith("<?xml") and "<graphml" in head):
        return "graphml"
    for sniffer in SNIFFERS:
        found = sniffer(p, head)
        if found is not None:
            return found
    if name.endswith(".json") or head.lstrip().startswith("{"):
        compact = head.replace(" ", "")
        if f'"format":"{native.FORMAT_NAME}"' in compact:
            return "json"
        if f'"contactopt":"{graph.GRAPH_TAG}"' in compact or '"links":[' in compact:
            return "node-link"
        if name.endswith(".json"):
            return "aux"
    return None


def _expand(path_or_paths: PathLike | Sequence[PathLike]) -> list[Path]:
    items = [path_or_paths] if isinstance(path_or_paths, (str, os.PathLike)) else list(path_or_paths)
    if not items:
        raise FormatError("read: no file given")
    out: list[Path] = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            files = sorted(q for q in p.iterdir() if q.is_file() and not q.name.startswith("."))
            if not files:
                raise FormatError(f"{p}: the folder holds no files")
            out.extend(files)
        elif p.is_file():
            out.append(p)
        else:
            raise FormatError(f"{p}: no such file or folder")
    return out


def _readable() -> list[str]:
    return sorted(k for k, f in FORMATS.items() if f.reader is not None)


def _writable() -> list[str]:
    return sorted(k for k, f in FORMATS.items() if f.writer is not None)


def _lookup(format: str, names: list[str], flag: str) -> Format:
    if format not in FORMATS:
        raise OptionError(f"format: unknown format {format!r}; available: {names} (command line: {flag} FORMAT)")
    return FORMATS[format]


def _check_options(fn: Callable[..., Any], options: dict[str, Any], what: str) -> None:
    params = list(inspect.signature(fn).parameters.values())[1:]
    valid = [p.name for p in params if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)]
    unknown = sorted(set(options) - set(valid))
    if unknown:
        raise OptionError(f"{what}: unknown option(s) {unknown}; valid options: {valid or 'none'} "
                          "(command line: --option KEY=VALUE)")


def read(path_or_paths: PathLike | Sequence[PathLike], format: str | None = None,
         **options: Any) -> ContactNetwork | ContactProblem:
    """Read a contact network from a file, a list of files, or a folder.

    An FCLIB file (``*.hdf5``, format ``fclib``) holds one per-step contact
    problem, not a network: for it ``read`` returns a
    :class:`~contactopt.contact.ContactProblem` (:func:`contactopt.read_fclib`).

    Parameters
    ----------
    path_or_paths : path, sequence of paths, or folder
        The file(s) of one packing. A folder stands for all the files in it
        (sidecars such as ``params.json`` included).
    format : str, optional
        One of :data:`FORMATS`; inferred from the files when omitted.
    **options
        Passed to the format's reader (see each format module).

    Returns
    -------
    ContactNetwork, or ContactProblem for the ``fclib`` format

    Raises
    ------
    FormatError
        If the format cannot be inferred (the message lists what each file
        looked like) or the files are malformed.
    OptionError
        For an unknown ``format`` or reader option.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from contactopt.library import disk_in_corner
    >>> net = disk_in_corner()
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> _ = write(net, folder / "corner.npz")
    >>> back = read(folder / "corner.npz")
    >>> back.n_contacts, back.boundaries[0].name == net.boundaries[0].name
    (2, True)
    """
    paths = _expand(path_or_paths)
    if format is None:
        kinds = {p: sniff(p) for p in paths}
        found = sorted({k for k in kinds.values() if k not in (None, "aux", "dump-atoms")})
        if not found and "dump-atoms" in kinds.values():
            found = ["lammps"]
        if len(found) != 1:
            seen = ", ".join(f"{p.name}: {k or 'unknown'}" for p, k in kinds.items())
            what = "no known format" if not found else f"several formats {found}"
            raise FormatError(
                f"read: cannot infer the format of {[str(p) for p in paths]} ({what}; {seen}); "
                f"pass format= one of {_readable()} (command line: --from FORMAT)"
            )
        format = found[0]
    fmt = _lookup(format, _readable(), "--from")
    if fmt.reader is None:
        raise OptionError(f"format {format!r} can be written but not read; readable: {_readable()} "
                          "(command line: --from FORMAT)")
    _check_options(fmt.reader, options, f"read (format {format!r})")
    return fmt.reader(paths, **options)


def write_format(path: PathLike) -> str:
    """The format :func:`write` infers from a destination's suffix (the longest
    matching suffix wins, so ``x.graph.json`` is node-link JSON and ``x.json``
    contactopt JSON); FormatError when none matches."""
    name = Path(path).name.lower()
    matches = [(len(s), f.name) for f in FORMATS.values() if f.writer is not None for s in f.suffixes
               if name.endswith(s)]
    if not matches:
        suffixes = sorted({s for f in FORMATS.values() if f.writer is not None for s in f.suffixes})
        raise FormatError(f"write: cannot infer the format of {str(path)!r} from its suffix; "
                          f"known suffixes {suffixes}, or pass format= one of {_writable()} "
                          "(command line: --to FORMAT)")
    return max(matches)[1]


def write(network: ContactNetwork | ContactProblem, path: PathLike, format: str | None = None, **options: Any) -> Any:
    """Write ``network`` to ``path``, atomically.

    A :class:`~contactopt.contact.ContactProblem` can be written only as FCLIB
    (``*.hdf5``, :func:`contactopt.write_fclib`); FCLIB holds nothing else.

    Parameters
    ----------
    network : ContactNetwork, or ContactProblem for the ``fclib`` format
    path : path
        Destination file (or folder, for formats made of several files).
    format : str, optional
        One of :data:`FORMATS`; inferred from the suffix of ``path`` when
        omitted (the longest matching suffix wins, so ``x.graph.json`` is
        node-link JSON and ``x.json`` contactopt JSON).
    **options
        Passed to the format's writer.

    Returns
    -------
    Path or list of Path
        What was written.

    Raises
    ------
    FormatError
        If the format cannot be inferred from the suffix, or the network cannot
        be expressed in it (e.g. wall contacts in a LAMMPS pair dump).
    OptionError
        For an unknown ``format`` or writer option.

    Examples
    --------
    >>> import pathlib, tempfile
    >>> from contactopt.library import square_packing
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> write(square_packing(2), folder / "square.vtk").name
    'square.vtk'
    >>> [p.name for p in write(square_packing(2), folder / "tables", format="csv")]
    ['particles.csv', 'contacts.csv', 'system.json']
    """
    fmt = _lookup(write_format(path) if format is None else format, _writable(), "--to")
    format = fmt.name
    if fmt.writer is None:
        raise OptionError(f"format {format!r} can be read but not written; writable: {_writable()} "
                          "(command line: --to FORMAT)")
    from ..contact.problem import ContactProblem

    if isinstance(network, ContactProblem) != (format == "fclib"):
        what = type(network).__name__
        raise FormatError(f"write: format {format!r} cannot hold a {what}; "
                          + ("a ContactProblem is written as FCLIB (*.hdf5)" if format != "fclib"
                             else "FCLIB files hold a per-step ContactProblem"))
    params = list(inspect.signature(fmt.writer).parameters)[2:]
    unknown = sorted(set(options) - set(params))
    if unknown:
        raise OptionError(f"write (format {format!r}): unknown option(s) {unknown}; valid options: {params or 'none'}")
    return fmt.writer(network, path, **options)
