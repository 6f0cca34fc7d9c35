"""``contactopt compare [FILE...]``: every static method on one network, side by side.

For each (method, formulation) pair that can solve the network, the status,
contactopt's own residual and cone violation, time and iterations, and how far
its forces are from the first solved result, ``max_a |N_a - N_a^ref| / <N>``:
on a hyperstatic network the methods pick different admissible force sets.
Without FILE the network is a small Fig. 8 lattice (``--nx``, ``--ny``,
``--seed``).

``--friction`` / ``--no-friction``: Coulomb cones or none (default: as the
input says, friction when its mu > 0 came from a source; the built-in lattice
is frictionless). Methods that cannot solve the problem (OSQP on 3D cones, a
missing optional solver) get a row saying why.

JSON keys (``--json``): ``network`` (``n_particles``, ``n_contacts``,
``dim``), ``force_unit``, ``friction`` (``enabled``, ``requested``,
``mu_source``, ``mu_min``, ``mu_max``, ``reason``), ``rows``: a list of
objects with ``method``, ``formulation``, ``status``,
``equilibrium_residual``, ``cone_violation``, ``solve_time``,
``iterations``, ``mean_normal_force`` (force unit), ``spread`` (null for the
reference row or a failed solve), ``error`` (null, or why the method could
not run). ``--max-iter`` caps every method's iterations (default: each
method's own cap).

``contactopt compare --suite NAME|FILE... [--out DIR] [--json] [--methods M...] [--tol T]``:
every method on every problem of a suite (:mod:`contactopt.suite`: the named
suites ``small``, ``static``, ``contact``, ``all``, and network or FCLIB
files), each answer checked by contactopt's own residuals. Progress lines go to
stderr; the table (or, with ``--json``, the JSON of
:meth:`contactopt.suite.SuiteRun.to_json`, keys listed in that module's
docstring) to stdout; ``--out DIR`` writes ``DIR/compare.md``,
``DIR/compare.json`` (the same keys, plus ``figures``) and the figures
``time_KIND.png``, ``profile_KIND.png``, ``residual_KIND.png`` (KIND
``static``, ``contact``). Output that solver libraries print from compiled
code goes to stderr during the run. Ctrl-C stops the suite, writes the problems finished
so far and exits with status 130. A bad suite name or file, method or
tolerance is a one-line error, exit status 2.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from typing import Any

import numpy as np

from ..errors import OptionError
from ..suite import STATIC_PAIRS
from ._format import num, table
from ._input import (
    add_friction_argument,
    add_input_arguments,
    describe_friction,
    read_input,
    require_contacts,
    require_load,
    resolve_friction,
)

HELP = ("compare every static method on one network (status, residual, time, force spread), or every method on a "
        "suite of problems (--suite)")

PAIRS = STATIC_PAIRS
"""The (method, formulation) pairs of one network (those of the suites)."""


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_input_arguments(p, "network file(s) or DEM export folder (default: a small Fig. 8 lattice)", optional=True)
    p.add_argument("--nx", type=int, default=20)
    p.add_argument("--ny", type=int, default=14)
    p.add_argument("--seed", type=int, default=0)
    add_friction_argument(p)
    p.add_argument("--tol", type=float, default=None,
                   help="tolerance (default 1e-6; with --suite: 1e-6 static, 1e-8 contact problems)")
    p.add_argument("--max-iter", type=int, default=None,
                   help="iteration cap of every method (default each method's own; the plain relaxation's is 1e5 "
                        "sweeps, minutes on a 3D frictional packing)")
    p.add_argument("--json", action="store_true")
    p.add_argument("--suite", nargs="+", default=None, metavar="NAME|FILE",
                   help="compare over a suite: small, static, contact, all, and/or network or FCLIB files "
                        "(see contactopt.suite)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="with --suite: write DIR/compare.md, DIR/compare.json and the figures")
    p.add_argument("--methods", nargs="+", default=None, metavar="METHOD",
                   help="with --suite: only these methods (a name, or a static pair such as clarabel/min_norm)")


def compare(network: Any, friction: bool = False, tol: float = 1e-6,
            max_iter: int | None = None) -> list[dict[str, Any]]:
    """Run every pair of :data:`PAIRS` on ``network`` (each capped at
    ``max_iter`` iterations when given); one dict per pair."""
    from ..static import StaticProblem, solve_static

    problem = StaticProblem.from_network(network, friction)
    rows: list[dict[str, Any]] = []
    ref = None
    for method, form in PAIRS:
        row: dict[str, Any] = {"method": method, "formulation": form, "status": None, "error": None,
                               "equilibrium_residual": None, "cone_violation": None, "solve_time": None,
                               "iterations": None, "mean_normal_force": None, "spread": None}
        try:
            res = solve_static(problem, formulation=form, method=method, tol=tol, max_iter=max_iter)
        except (OptionError, ImportError) as exc:
            row["error"] = str(exc)
            rows.append(row)
            continue
        row.update(status=res.status.value, equilibrium_residual=res.equilibrium_residual(),
                   cone_violation=res.cone_violation(), solve_time=res.solve_time, iterations=res.iterations,
                   mean_normal_force=res.mean_normal)
        if res.success:
            if ref is None:
                ref = res
            else:
                row["spread"] = float(np.max(np.abs(res.normal - ref.normal)) / ref.mean_normal)
        rows.append(row)
    return rows


def run(args: argparse.Namespace) -> int:
    if args.suite is not None:
        return run_suite(args)
    for flag, value in (("--out", args.out), ("--methods", args.methods)):
        if value is not None:
            raise OptionError(f"{flag} applies to a suite (--suite NAME|FILE...), not to one network")
    if args.tol is None:
        args.tol = 1e-6
    if args.files:
        net = read_input(args.files, args.format_in, args.option)
    else:
        from ..library import fig8_network

        net = fig8_network(nx=args.nx, ny=args.ny, seed=args.seed)
    require_contacts(net)
    friction, fric = resolve_friction(net, args.friction, args.option)
    require_load(net, friction)
    rows = compare(net, friction, args.tol, args.max_iter)
    fu = net.force_unit
    if args.json:
        json.dump({"network": {"n_particles": net.n_particles, "n_contacts": net.n_contacts, "dim": net.dim},
                   "force_unit": fu, "friction": fric, "rows": rows}, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print(net)
    print(describe_friction(fric))
    cells = []
    for r in rows:
        if r["error"] is not None:
            cells.append([r["method"], r["formulation"], "n/a"] + ["-"] * 6 + [r["error"]])
            continue
        spread = "ref" if r["spread"] is None and r["status"] == "solved" else (
            "-" if r["spread"] is None else num(r["spread"], ".3g"))
        cells.append([r["method"], r["formulation"], r["status"], num(r["equilibrium_residual"], ".2e"),
                      num(r["cone_violation"], ".1e"), num(r["solve_time"], ".3f"), str(r["iterations"]),
                      num(r["mean_normal_force"], ".4g"), spread, ""])
    print(table(["method", "formulation", "status", "residual/<N>", "cone", "time s", "iter", f"<N> {fu}",
                 "spread/<N>", "note"], cells, right=[False, False, False] + [True] * 6 + [False]))
    return 0


def run_suite(args: argparse.Namespace) -> int:
    """``--suite``: every method on every problem, the table, and with ``--out`` the files (module docstring)."""
    from .. import suite as cs

    if args.files:
        raise OptionError(f"give FILE or --suite, not both (got FILE {' '.join(args.files)}); "
                          "list the files after --suite")
    if args.friction is not None or args.option or args.format_in:
        raise OptionError("--friction, --option and --from apply to one network; a suite's problems say their own "
                          "friction (pass such files one at a time without --suite)")
    cs.check_options(args.methods, args.tol)  # before any problem is built

    def progress(line: str) -> None:
        print(line, file=sys.stderr, flush=True)

    # solver libraries that print from compiled code (OSQP's polishing note) write to file descriptor 1: send it
    # to stderr for the run, so that stdout holds only the table or the JSON
    sys.stdout.flush()
    saved = os.dup(1)
    os.dup2(2, 1)
    try:
        problems = cs.suite_problems(args.suite, progress)
        result = cs.run_suite(problems, args.suite, args.methods, args.tol, args.max_iter, progress)
    finally:
        sys.stdout.flush()
        os.dup2(saved, 1)
        os.close(saved)
    files = cs.write_outputs(result, args.out) if args.out else []
    if args.json:
        json.dump(result.to_json(), sys.stdout, indent=1)
        sys.stdout.write("\n")
    else:
        print(cs.markdown(result))
        for f in files:
            print(f"wrote {f}")
    return 0 if result.complete else 130
