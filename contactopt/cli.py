"""Command line: ``contactopt COMMAND ...`` (``contactopt --help`` lists them).

Each command lives in :mod:`contactopt.commands` as a module with ``HELP`` (one
line), ``add_arguments(parser)`` and ``run(args) -> int``.

Errors never end in a traceback: a bad input file, option, method or
formulation, a missing optional dependency or an unreadable path prints one
line on stderr, ``contactopt COMMAND: <cause and fix>``, and exits with status
2; any other exception prints one line naming it and exits with status 1. The
global ``--debug`` shows the traceback instead. ``--version`` prints the
installed version.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
from types import ModuleType

from .commands._format import USER_ERRORS, error_line

__all__ = ["main", "build_parser", "version"]

COMMANDS = ("demo", "solve", "analyse", "convert", "generate", "reproduce", "compare", "sweep")


def version() -> str:
    """The installed distribution's version, else ``contactopt.__version__``."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as dist_version

    try:
        return dist_version("contactopt")
    except PackageNotFoundError:
        import contactopt

        return str(getattr(contactopt, "__version__", "unknown"))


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
    parser.add_argument("--version", action="version", version=f"contactopt {version()}")
    parser.add_argument("--debug", action="store_true", help="show the traceback of an error")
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
    """Run ``contactopt`` with ``argv`` (default ``sys.argv[1:]``); return the exit status."""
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
    except BrokenPipeError:
        # the reader of stdout went away (``| head``): stop quietly, and keep Python's
        # final flush of stdout from failing again
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1
    except Exception as exc:
        if args.debug:
            raise
        if isinstance(exc, USER_ERRORS):
            print(f"contactopt {args.command}: {error_line(exc)}", file=sys.stderr)
            return 2
        print(f"contactopt {args.command}: internal error ({type(exc).__name__}: {error_line(exc)}); "
              "run with --debug for the traceback", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
