"""``contactopt solve FILE...``: static forces on a network file (or DEM export).

Prints the status, contactopt's own residuals, the times, the indeterminacy
counts and (``--bounds``) the per-contact force-bound summary; ``--out`` writes
the network with the computed forces (any format :func:`contactopt.io.write`
knows, by extension).

JSON keys (``--json``): ``file``, ``network`` (``n_particles``,
``n_contacts``, ``dim``), ``result`` (:meth:`StaticResult.summary`: ``status``,
``message``, ``method``, ``formulation``, ``friction``, ``iterations``,
``build_time``, ``solve_time``, ``tol``, ``equilibrium_residual`` (max per-body
max(|f|, |tau|/R) / <N>), ``equilibrium_residual_abs`` (N), ``residual_norm``
(N), ``cone_violation``, ``complementarity_gap``, ``mean_normal_force``,
``mechanism`` when infeasible), ``structure`` (``n_dof``, ``rank``, ``h``,
``k``, ``rank_method``, ``rank_tol``, ``n_rattlers``, coordination numbers),
``bounds`` with ``--bounds`` (``n_unbounded``, ``mean_width`` over bounded
contacts in N, ``max_width``), ``out`` (the written path or null).

``--progress`` prints the iteration and residual to stderr every 2 s while an
iterating method (transfer) runs; Ctrl-C then stops it after the current sweep
(status ``stopped``: the iterate is reported, and written with ``--out``); a
second Ctrl-C aborts. Exit status: 0 solved or infeasible (with its
certificate), 130 stopped, 1 otherwise, 2 on a bad input file or option.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from typing import Any

import numpy as np

from ._input import add_input_arguments, read_input

HELP = "solve for static contact forces on a network file"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_input_arguments(p, "network file(s) or DEM export folder (any format contactopt.read knows)")
    p.add_argument("--formulation", default="nnls", help="nnls, feasibility, min_norm, min_compliance, nearest")
    p.add_argument("--method", default=None, help="transfer, transfer_accel, clarabel, osqp, highs, cvxpy, scipy_nnls")
    p.add_argument("--friction", action="store_true", help="Coulomb friction with the network's mu")
    p.add_argument("--tol", type=float, default=1e-6, help="target per-body residual / <N> (default 1e-6)")
    p.add_argument("--max-iter", type=int, default=None)
    p.add_argument("--stiffness", type=float, default=None, help="k_n (N/m) for min_compliance")
    p.add_argument("--tangential-stiffness", type=float, default=None,
                   help="k_t (N/m) for min_compliance with --friction (default k_n)")
    p.add_argument("--bounds", action="store_true", help="also compute per-contact normal-force bounds")
    p.add_argument("--json", action="store_true", help="print one JSON object (keys in the module docs)")
    p.add_argument("--out", default=None, help="write the network with the computed forces here")
    p.add_argument("--progress", action="store_true",
                   help="a line on stderr every 2 s while an iterating method runs; Ctrl-C then stops it after the "
                        "current sweep and reports the iterate (twice: abort)")


class _Progress:
    """``solve_static`` callback of ``--progress``: a line on stderr every
    ``every`` seconds, and a stop (``StopIteration``) after the first Ctrl-C."""

    def __init__(self, every: float = 2.0) -> None:
        self.every = every
        self.last = time.perf_counter()
        self.interrupted = False

    def interrupt(self, signum: int, frame: Any) -> None:
        self.interrupted = True
        signal.signal(signal.SIGINT, signal.default_int_handler)  # a second Ctrl-C aborts
        print("contactopt solve: interrupted; stopping after this sweep (Ctrl-C again to abort)", file=sys.stderr)

    def __call__(self, info: dict[str, Any]) -> None:
        if self.interrupted:
            raise StopIteration
        now = time.perf_counter()
        if now - self.last >= self.every:
            self.last = now
            print(f"  iteration {info['iteration']}: residual {info['residual']:.3e} <N>", file=sys.stderr, flush=True)


def run(args: argparse.Namespace) -> int:
    from .. import io as cio
    from ..errors import ContactoptError
    from ..static import solve_static
    from ..structure import structure

    name = " ".join(args.files)
    try:
        net = read_input(args.files, args.format_in, args.option)
    except ContactoptError as exc:
        print(f"contactopt solve: {name}: {exc}", file=sys.stderr)
        return 2
    options: dict[str, Any] = {}
    if args.stiffness is not None:
        options["stiffness"] = args.stiffness
    if args.tangential_stiffness is not None:
        options["tangential_stiffness"] = args.tangential_stiffness
    progress = _Progress() if args.progress else None
    previous = None if progress is None else signal.signal(signal.SIGINT, progress.interrupt)
    try:
        res = solve_static(net, formulation=args.formulation, method=args.method, friction=args.friction,
                           tol=args.tol, max_iter=args.max_iter, callback=progress, options=options or None)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    st = structure(net, friction=args.friction)
    out: dict[str, Any] = {
        "file": name,
        "network": {"n_particles": net.n_particles, "n_contacts": net.n_contacts, "dim": net.dim},
        "result": res.summary(),
        "structure": st.as_dict(),
        "out": None,
    }
    if args.bounds:
        from ..static.bounds import force_bounds

        lo, hi = force_bounds(net, friction=args.friction)
        fin = np.isfinite(hi)
        width = hi[fin] - lo[fin]
        out["bounds"] = {
            "n_unbounded": int((~fin).sum()),
            "mean_width": float(width.mean()) if width.size else None,
            "max_width": float(width.max()) if width.size else None,
        }
    if args.out:
        cio.write(res.network(), args.out)
        out["out"] = args.out
    if args.json:
        json.dump(out, sys.stdout, indent=2, default=float)
        sys.stdout.write("\n")
    else:
        print(f"{name}: {net}")
        print(res)
        print(f"  residual {res.equilibrium_residual():.3e} <N> ({res.equilibrium_residual(relative=False):.3e} N), "
              f"||H r + F|| = {res.residual_norm():.3e} N, cone violation {res.cone_violation():.2e}")
        print(f"  build {res.build_time:.3f} s, solve {res.solve_time:.3f} s, <N> = {res.mean_normal:.4g} N")
        print("  " + str(st).replace("\n", "\n  "))
        if "bounds" in out:
            b = out["bounds"]
            print(f"  force bounds: {b['n_unbounded']} contacts unbounded above; mean width {b['mean_width']}")
        if args.out:
            print(f"  forces written to {args.out}")
    return 0 if res.status.value in ("solved", "infeasible") else (130 if res.status.value == "stopped" else 1)
