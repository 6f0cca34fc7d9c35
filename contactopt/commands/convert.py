"""``contactopt convert IN... OUT``: read a network in one format, write it in another.

``IN`` is one or more files, or a folder (a DEM export), read by
:func:`contactopt.io.read`; ``OUT`` is written by :func:`contactopt.io.write`,
the format inferred from its suffix unless ``--to`` is given (folders for the
multi-file formats ``csv`` and ``lammps``). ``--from`` forces the input format;
``--option KEY=VALUE`` passes reader options (values parsed as JSON when they
parse, e.g. ``--option timestep=1000 --option loaded='["top"]'``).

Prints one line per written file and, for a network carrying forces, the
static imbalance of those forces (largest per-body residual over <N>);
``--json`` prints one object with the keys ``input`` (list of str),
``output`` (list of str), ``format_in``, ``format_out``, ``force_unit``, ``network``
(``n_particles``, ``n_boundaries``, ``n_contacts``, ``dim``, ``periodic``) and
``static_imbalance`` (:meth:`contactopt.io.Imbalance.as_dict`, or null).
An FCLIB file (``*.hdf5``) holds one contact problem, not a network: it
converts to FCLIB only, e.g. to change the sparse storage (``--storage csc |
csr | triplet``); ``--json`` then prints ``input``, ``output``, ``storage`` and
``problem`` (``n_contacts``, ``m``, ``global``).
Exit status 0 on success, 2 on a bad file or option (the message on stderr).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ._format import num
from ._input import add_input_arguments, read_input

HELP = "convert a network file (or a DEM export folder) to another format"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from ..io import FORMATS

    writable = ", ".join(sorted(k for k, f in FORMATS.items() if f.writer is not None))
    add_input_arguments(p, "input file(s) or folder, then the output path")
    p.add_argument("--to", dest="format_out", default=None, metavar="FORMAT",
                   help=f"output format, one of {writable} (default: from OUT's suffix)")
    p.add_argument("--storage", default="csc", choices=("csc", "csr", "triplet"),
                   help="sparse storage of an FCLIB output (default csc)")
    p.add_argument("--json", action="store_true", help="print one JSON object (keys in the module docs)")


def run(args: argparse.Namespace) -> int:
    from .. import io as cio
    from ..errors import OptionError

    if len(args.files) < 2:
        raise OptionError("give at least one input and the output path (contactopt convert IN OUT)")
    *inputs, output = args.files
    if len(inputs) == 1 and (args.format_in == "fclib" or (
            args.format_in is None and Path(inputs[0]).is_file() and cio.sniff(inputs[0]) == "fclib")):
        return _convert_fclib(inputs[0], output, args)
    net = read_input(inputs, args.format_in, args.option)
    written = cio.write(net, output, format=args.format_out)
    files = [str(p) for p in (written if isinstance(written, list) else [written])]
    imb = None if net.forces is None else cio.static_imbalance(net).as_dict()
    if args.json:
        print(json.dumps({
            "input": inputs, "output": files, "format_in": args.format_in or net.meta.get("format"),
            "format_out": args.format_out or cio.write_format(output), "force_unit": net.force_unit,
            "network": {"n_particles": net.n_particles, "n_boundaries": net.n_boundaries,
                        "n_contacts": net.n_contacts, "dim": net.dim,
                        "periodic": None if net.cell is None else net.cell.periodic.tolist()},
            "static_imbalance": imb,
        }))
        return 0
    print(f"read {net!r}")
    for f in files:
        print(f"wrote {f}")
    if imb is not None:
        print(f"file forces: static imbalance max {imb['max']:.3g} <N>, median {imb['median']:.3g} <N> "
              f"(<N> = {num(imb['mean_normal_force'], '.6g')} {net.force_unit})")
    return 0


def _convert_fclib(source: str, output: str, args: argparse.Namespace) -> int:
    """FCLIB to FCLIB (the only target a contact problem has), in the chosen sparse storage."""
    from .. import io as cio
    from ..errors import FormatError, OptionError

    if (args.format_out or cio.write_format(output)) != "fclib":
        raise OptionError(f"{source}: an FCLIB file holds a contact problem, not a network; it converts to FCLIB "
                          "(*.hdf5) only")
    try:
        problem = cio.fclib.read_fclib(source)
    except FormatError as exc:
        raise FormatError(f"{source}: {exc}") from exc
    written = cio.write(problem, output, format="fclib", storage=args.storage)
    form = problem.H is not None
    if args.json:
        print(json.dumps({"input": [source], "output": [str(written)], "storage": args.storage,
                          "problem": {"n_contacts": problem.n_contacts, "m": problem.m, "global": form}}))
    else:
        print(f"read {problem!r}")
        print(f"wrote {written} ({args.storage} storage)")
    return 0
