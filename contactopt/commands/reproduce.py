"""``contactopt reproduce FIG``: run one figure of the paper (or ``all``) and write its report.

``FIG`` is ``fig1`` ... ``fig9``, ``eq89`` (Eqs. 8-9 on every static packing)
or ``all``. Writes into ``--out`` (default ``reproduce_output``) the figures
(PNG), the raw networks (``networks/*.npz``, with a JSON of each run),
``checkpoints/``, ``report.md`` and ``report.json``; prints the report's rows.
``--size small`` (default) runs in minutes, ``--size paper`` at the paper's
sizes (hours by contact dynamics); ``--resume`` reads back the finished runs of
``--out`` and continues an interrupted one from its checkpoint; ``--workers N``
makes N runs at a time, one process each (default: the machine's cores). Ctrl-C stops
cleanly (exit status 130) with the checkpoint written.

JSON keys of ``report.json``: ``paper``, ``size``, ``sizes`` (:class:`contactopt.reproduce.Sizes`), ``seed``, ``seconds``,
``runs`` (per run: ``key``, ``protocol``, ``engine``, ``status``, ``steps``,
``seconds``, ``resumed``, ``n_particles``, ``n_contacts``, ``check``,
``warnings``, ``parameters``) and ``sections`` (per figure: ``figure``,
``title``, ``rows``, ``figures``, ``networks``, ``notes``, ``tables``,
``seconds``); a row has ``quantity``, ``system``, ``value``, ``error``,
``error_kind``, ``paper``, ``accept``, ``agrees``, ``fit_range``, ``n``,
``note``. NaN and infinite values are null. Exit status 0 whether or not the
rows agree with the paper (the report says which do not).
"""

from __future__ import annotations

import argparse
import sys

HELP = "run a figure of the paper (fig1..fig9, eq89, all) and write its figure, networks and report"


def add_arguments(p: argparse.ArgumentParser) -> None:
    # names are checked by contactopt.reproduce (a one-line error lists them); importing it here
    # would load matplotlib for every command's --help
    p.add_argument("figure", metavar="FIG", help="fig1 ... fig9, eq89 (Eqs. 8-9) or all")
    p.add_argument("--size", default="small", help="small (default; minutes) or paper (the paper's sizes; hours)")
    p.add_argument("--out", default="reproduce_output", help="output folder (default reproduce_output)")
    p.add_argument("--seed", type=int, default=0, help="seed of every protocol (default 0)")
    p.add_argument("--resume", action="store_true",
                   help="read back finished runs in --out and continue interrupted ones")
    p.add_argument("--workers", type=int, default=None,
                   help="runs made at the same time, one process each (default: the machine's cores)")


def run(args: argparse.Namespace) -> int:
    from ..reproduce import Interrupted, reproduce
    from ..reproduce.report import markdown

    def log(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    try:
        rep = reproduce(args.figure, size=args.size, out=args.out, seed=args.seed, resume=args.resume, log=log,
                        workers=args.workers)
    except Interrupted as exc:
        print(f"contactopt reproduce: {exc}", file=sys.stderr)
        return 130
    print(markdown(rep))
    return 0
