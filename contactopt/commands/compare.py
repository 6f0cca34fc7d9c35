"""``contactopt compare [FILE...]``: every static method on one network, side by side.

For each (method, formulation) pair that can solve the network, the status,
contactopt's own residual and cone violation, time and iterations, and how far
its forces are from the first solved result, ``max_a |N_a - N_a^ref| / <N>``:
on a hyperstatic network the methods pick different admissible force sets.
Without FILE the network is a small Fig. 8 lattice (``--nx``, ``--ny``,
``--seed``).

JSON keys (``--json``): ``network`` (``n_particles``, ``n_contacts``,
``dim``), ``rows``: a list of objects with ``method``, ``formulation``,
``status``, ``equilibrium_residual``, ``cone_violation``, ``solve_time``,
``iterations``, ``spread`` (null for the reference row or a failed solve),
``error`` (null, or why the method could not run). ``--max-iter`` caps every
method's iterations (default: each method's own cap).
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from ..errors import OptionError
from ._input import add_input_arguments, read_input

HELP = "compare every static method on one network (status, residual, time, force spread)"

PAIRS = (
    ("transfer", "nnls"),
    ("transfer_accel", "nnls"),
    ("clarabel", "nnls"),
    ("osqp", "nnls"),
    ("scipy_nnls", "nnls"),
    ("highs", "feasibility"),
    ("clarabel", "feasibility"),
    ("clarabel", "min_norm"),
    ("osqp", "min_norm"),
    ("cvxpy", "min_norm"),
)


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_input_arguments(p, "network file(s) or DEM export folder (default: a small Fig. 8 lattice)", optional=True)
    p.add_argument("--nx", type=int, default=20)
    p.add_argument("--ny", type=int, default=14)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--friction", action="store_true")
    p.add_argument("--tol", type=float, default=1e-6)
    p.add_argument("--max-iter", type=int, default=None,
                   help="iteration cap of every method (default each method's own; the plain relaxation's is 1e5 "
                        "sweeps, minutes on a 3D frictional packing)")
    p.add_argument("--json", action="store_true")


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
                               "iterations": None, "spread": None}
        try:
            res = solve_static(problem, formulation=form, method=method, tol=tol, max_iter=max_iter)
        except (OptionError, ImportError) as exc:
            row["error"] = str(exc)
            rows.append(row)
            continue
        row.update(status=res.status.value, equilibrium_residual=res.equilibrium_residual(),
                   cone_violation=res.cone_violation(), solve_time=res.solve_time, iterations=res.iterations)
        if res.success:
            if ref is None:
                ref = res
            else:
                row["spread"] = float(np.max(np.abs(res.normal - ref.normal)) / ref.mean_normal)
        rows.append(row)
    return rows


def run(args: argparse.Namespace) -> int:
    if args.files:
        from ..errors import ContactoptError

        try:
            net = read_input(args.files, args.format_in, args.option)
        except ContactoptError as exc:
            print(f"contactopt compare: {' '.join(args.files)}: {exc}", file=sys.stderr)
            return 2
    else:
        from ..library import fig8_network

        net = fig8_network(nx=args.nx, ny=args.ny, seed=args.seed)
    rows = compare(net, args.friction, args.tol, args.max_iter)
    if args.json:
        json.dump({"network": {"n_particles": net.n_particles, "n_contacts": net.n_contacts, "dim": net.dim},
                   "rows": rows}, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return 0
    print(net)
    head = f"{'method':15s} {'formulation':12s} {'status':11s} {'residual/<N>':>12s} {'cone':>9s} " \
           f"{'time s':>8s} {'iter':>7s} {'spread/<N>':>10s}"
    print(head)
    print("-" * len(head))
    for r in rows:
        if r["error"] is not None:
            print(f"{r['method']:15s} {r['formulation']:12s} n/a         ({r['error'][:70]})")
            continue
        spread = "ref" if r["spread"] is None and r["status"] == "solved" else (
            "-" if r["spread"] is None else f"{r['spread']:.3g}")
        print(f"{r['method']:15s} {r['formulation']:12s} {r['status']:11s} {r['equilibrium_residual']:12.2e} "
              f"{r['cone_violation']:9.1e} {r['solve_time']:8.3f} {r['iterations']:7d} {spread:>10s}")
    return 0
