"""Command line: ``contactopt COMMAND ...`` (``contactopt --help`` lists them).

Each command lives in :mod:`contactopt.commands` as a module with ``HELP`` (one
line), ``add_arguments(parser)`` and ``run(args) -> int``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from types import ModuleType

__all__ = ["main"]

COMMANDS = ("demo", "solve", "analyse", "convert", "generate", "compare")


def _load(name: str) -> ModuleType | None:
    try:
        return importlib.import_module(f"contactopt.commands.{name}")
    except ModuleNotFoundError as exc:
        if exc.name == f"contactopt.commands.{name}":
            return None
        raise


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="contactopt",
        description="Contact forces in granular packings (Radjai, Roux & Moreau, Chaos 9, 544 (1999)).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        mod = _load(name)
        if mod is None:
            continue
        p = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "command", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args))
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
