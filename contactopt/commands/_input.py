"""The input arguments shared by the commands that read a network.

``FILE...`` is one or more files or a folder (a DEM export), read by
:func:`contactopt.io.read`; ``--from FORMAT`` forces the format and
``--option KEY=VALUE`` (repeatable) passes reader options, the value parsed
as JSON when it parses (``--option timestep=1000``,
``--option loaded='["top"]'``, ``--option gravity='[0, 0, -9.81]'``).
"""

from __future__ import annotations

import argparse
import json
from typing import Any

from ..network import ContactNetwork

__all__ = ["add_input_arguments", "parse_options", "read_input"]


def add_input_arguments(p: argparse.ArgumentParser, help: str, optional: bool = False) -> None:
    """Add ``files`` (positional), ``--from`` and ``--option`` to ``p``."""
    p.add_argument("files", nargs="*" if optional else "+", metavar="FILE", help=help)
    p.add_argument("--from", dest="format_in", default=None, help="input format (default: inferred from the files)")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="reader option, value as JSON when it parses (repeatable)")


def parse_options(items: list[str]) -> dict[str, Any]:
    """``["k=v", ...]`` -> ``{k: json(v) or v}``; ``ignore_columns`` lists become tuples."""
    from ..errors import OptionError

    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise OptionError(f"--option: expected KEY=VALUE, got {item!r}")
        try:
            out[key] = json.loads(value)
        except ValueError:
            out[key] = value
    if isinstance(out.get("ignore_columns"), list):
        out["ignore_columns"] = tuple(out["ignore_columns"])
    return out


def read_input(files: list[str], format_in: str | None, options: list[str]) -> ContactNetwork:
    """Read the network the input arguments name (errors: ContactoptError)."""
    from .. import io as cio

    return cio.read(files if len(files) > 1 else files[0], format=format_in, **parse_options(options))
