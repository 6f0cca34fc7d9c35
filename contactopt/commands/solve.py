"""``contactopt solve FILE...``: static forces on a network file (or DEM export).

Prints the friction used and why, the status, contactopt's own residuals, the
times, then writes ``--out`` (the network with the computed forces, any format
:func:`contactopt.io.write` knows, by extension), then the optional reports:
the indeterminacy counts (skipped with ``--no-structure``) and, with
``--bounds``, the per-contact force-bound summary. A report that cannot be
computed (a missing optional module, too large a problem) reads
"unavailable (why)"; the forces are written by then. Forces are in the
network's unit (``N``, or ``N/m`` for the per-unit-thickness forces of LMGC90
2D), printed with every force.

``--friction`` / ``--no-friction`` choose Coulomb cones or none; the default
is the input's own: friction when its mu > 0 came from a source (the file, a
parameter file, ``--option mu=VALUE``). ``--friction`` on an input with no
friction coefficient is an error naming ``--option mu=``.

A network without contacts (a LAMMPS data file, say) has nothing to solve
(exit 2); ``--detect`` finds its contacts from the positions first (surface
gap at most ``--detect-gap`` mean radii), replacing the file's contacts.

JSON keys (``--json``): ``file``, ``network`` (``n_particles``,
``n_contacts``, ``dim``), ``force_unit``, ``stress_unit``, ``friction``
(``enabled``, ``requested``: true, false or null for "as the input says",
``mu_source``, ``mu_min``, ``mu_max``, ``reason``), ``detected`` (true when
``--detect`` found the contacts), ``result``
(:meth:`StaticResult.summary`: ``status``, ``message``, ``method``,
``formulation``, ``friction``, ``iterations``, ``build_time``,
``solve_time``, ``tol``, ``equilibrium_residual`` (max per-body
max(|f|, |tau|/R) / <N>), ``equilibrium_residual_abs`` (force unit),
``residual_norm`` (force unit), ``cone_violation``, ``complementarity_gap``,
``mean_normal_force`` (force unit), ``mechanism`` when infeasible),
``structure`` (``n_dof``, ``rank``, ``h``, ``k``, ``rank_method``,
``rank_tol``, ``n_rattlers``, coordination numbers; ``{"unavailable": why}``
when it cannot be computed, null with ``--no-structure``), ``bounds`` with
``--bounds`` (``n_contacts``, ``n_computed``, ``interrupted`` (Ctrl-C: the
bounds done so far), ``n_unbounded``, ``mean_width`` over bounded contacts and
``max_width``, in the force unit; or ``{"unavailable": why}``), ``out`` (the
written path or null).

``--backbone`` also finds the load-bearing backbone
(:func:`contactopt.backbone`, method ``--backbone-method``, default
``slack``): the largest set of particles with a static solution, printed
with the counts kept and removed, the removed particles' reasons and ids, the
share of the input forces' sum N on the removed contacts, and P(N/<N>)'s
weak fraction with and without them; ``--backbone-out FILE`` writes the
backbone network with its forces, ``--backbone-figure FILE`` the force picture
with the removed particles marked. JSON key ``backbone``:
:meth:`Backbone.summary` (``method``, ``status``, ``message``, ``n_kept``,
``n_removed``, ``n_contacts_kept``, ``n_contacts_removed``, ``removed``,
``removed_ids``, ``reasons``, ``reason_counts``, ``load_share_removed``,
``upper_bound``, ``time``, ``result``, ``statistics``, ``info``), plus
``out`` and ``figure``.

``--progress`` prints the iteration and residual to stderr every 2 s while an
iterating method (transfer) runs; Ctrl-C then stops it after the current sweep
(status ``stopped``: the iterate is reported, and written with ``--out``); a
second Ctrl-C aborts. ``--bounds`` prints its progress on stderr every ~2 s
when stderr is a terminal or ``--progress`` is given. Exit status: 0 solved
or infeasible (with its certificate), 130 stopped, 1 otherwise (not
converged, or an internal error), 2 on a bad input file or option, a missing
optional module, or nothing to solve.
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from ._format import error_line, num
from ._input import (
    add_detect_arguments,
    add_friction_argument,
    add_input_arguments,
    describe_friction,
    detect,
    read_input,
    require_contacts,
    require_load,
    resolve_friction,
)

if TYPE_CHECKING:
    from ..static.bounds import ForceBounds

HELP = "solve for static contact forces on a network file"

T = TypeVar("T")


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_input_arguments(p, "network file(s) or DEM export folder (any format contactopt.read knows)")
    p.add_argument("--formulation", default="nnls", help="nnls, feasibility, min_norm, min_compliance, nearest")
    p.add_argument("--method", default=None, help="transfer, transfer_accel, clarabel, osqp, highs, cvxpy, scipy_nnls")
    add_friction_argument(p)
    add_detect_arguments(p)
    p.add_argument("--tol", type=float, default=1e-6, help="target per-body residual / <N> (default 1e-6)")
    p.add_argument("--max-iter", type=int, default=None)
    p.add_argument("--stiffness", type=float, default=None, help="k_n (N/m) for min_compliance")
    p.add_argument("--tangential-stiffness", type=float, default=None,
                   help="k_t (N/m) for min_compliance with --friction (default k_n)")
    p.add_argument("--bounds", action="store_true",
                   help="also compute per-contact normal-force bounds (progress on stderr when it is a terminal, "
                        "or with --progress)")
    p.add_argument("--no-structure", dest="structure", action="store_false",
                   help="skip the indeterminacy report (rank of H, h, k, rattlers)")
    p.add_argument("--json", action="store_true", help="print one JSON object (keys in the module docs)")
    p.add_argument("--out", default=None, help="write the network with the computed forces here")
    p.add_argument("--backbone", action="store_true",
                   help="also find the load-bearing backbone: the largest sub-network with a static solution, "
                        "and why each removed particle is removed")
    p.add_argument("--backbone-method", default="slack", help="slack (default), peel or milp")
    p.add_argument("--backbone-out", default=None, help="write the backbone network with its forces here")
    p.add_argument("--backbone-figure", default=None,
                   help="write the force picture with the removed particles marked here (.png or .pdf)")
    p.add_argument("--progress", action="store_true",
                   help="a line on stderr every 2 s while an iterating method or --bounds runs; Ctrl-C then stops "
                        "the method after the current sweep and reports the iterate (twice: abort)")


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


OPTIONAL_ERRORS = (ValueError, ImportError, MemoryError, ArithmeticError, RuntimeError)
"""What an optional report may raise: it then reads "unavailable (why)"."""


def _optional(compute: Callable[[], T]) -> tuple[T | None, str | None]:
    """``(compute(), None)``, or ``(None, why)`` when it raises one of :data:`OPTIONAL_ERRORS`."""
    try:
        return compute(), None
    except OPTIONAL_ERRORS as exc:
        return None, error_line(exc)


def _bounds_summary(bounds: ForceBounds) -> dict[str, Any]:
    lo, hi, rep = bounds.lo, bounds.hi, bounds.report
    fin = np.isfinite(hi) & np.isfinite(lo)
    width = hi[fin] - lo[fin]
    return {"n_unbounded": int(np.isposinf(hi).sum()),
            "n_computed": int((np.isfinite(lo) & ~np.isnan(hi)).sum()), "n_contacts": int(lo.size),
            "interrupted": bool(rep.interrupted),
            "mean_width": float(width.mean()) if width.size else None,
            "max_width": float(width.max()) if width.size else None}


def _backbone_report(net: Any, friction: bool, args: argparse.Namespace, text: bool) -> dict[str, Any]:
    """``--backbone``: find it, print it, write its network and figure; the JSON ``backbone`` object."""
    from .. import io as cio
    from ..static.backbone import backbone

    bb = backbone(net, friction=friction, method=args.backbone_method, tol=args.tol)
    rep = bb.summary()
    rep["out"] = rep["figure"] = None
    if text:
        print(backbone_text(bb), flush=True)
    if args.backbone_out and bb.result is not None:
        cio.write(bb.subnetwork, args.backbone_out)
        rep["out"] = args.backbone_out
        if text:
            print(f"  backbone written to {args.backbone_out}")
    if args.backbone_figure:
        from .. import plotting as cp

        ax = cp.plot_backbone(bb)
        rep["figure"] = str(cp.save_figure(ax, args.backbone_figure))
        if text:
            print(f"  backbone figure written to {rep['figure']}")
    return rep


def backbone_text(bb: Any, limit: int = 20) -> str:
    """The lines ``--backbone`` prints: the counts, the reasons, the removed ids, statistics with and without."""
    lines = [f"  {bb}"]
    ids = bb.network.ids
    by: dict[str, list[int]] = {}
    for p, why in bb.reasons.items():
        by.setdefault(why, []).append(int(ids[p]))
    for why, got in by.items():
        more = f" ... (+{len(got) - limit})" if len(got) > limit else ""
        lines.append(f"    {why.replace('_', ' ')}: {len(got)} (ids {', '.join(map(str, got[:limit]))}{more})")
    st = bb.statistics()
    for key in ("with", "without"):
        if key in st:
            lines.append(f"    P(N/<N>) {key} the removed part: {st[key]['n']} contacts, <N> = "
                         f"{num(st[key]['mean_force'])} {bb.network.force_unit}, weak fraction "
                         f"{num(st[key]['weak_fraction'], '.3f')}, weak share of sum N "
                         f"{num(st[key]['pressure_share'], '.3f')}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from .. import io as cio
    from ..static import solve_static
    from ..static.bounds import force_bounds
    from ..structure import structure

    name = " ".join(args.files)
    net = read_input(args.files, args.format_in, args.option)
    if args.detect:
        net = detect(net, args.detect_gap)
    require_contacts(net)
    friction, fric = resolve_friction(net, args.friction, args.option)
    require_load(net, friction)
    fu = net.force_unit
    options: dict[str, Any] = {}
    if args.stiffness is not None:
        options["stiffness"] = args.stiffness
    if args.tangential_stiffness is not None:
        options["tangential_stiffness"] = args.tangential_stiffness
    progress = _Progress() if args.progress else None
    previous = None if progress is None else signal.signal(signal.SIGINT, progress.interrupt)
    try:
        res = solve_static(net, formulation=args.formulation, method=args.method, friction=friction,
                           tol=args.tol, max_iter=args.max_iter, callback=progress, options=options or None)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
    out: dict[str, Any] = {
        "file": name,
        "network": {"n_particles": net.n_particles, "n_contacts": net.n_contacts, "dim": net.dim},
        "force_unit": fu,
        "stress_unit": net.stress_unit,
        "friction": fric,
        "detected": bool(args.detect),
        "result": res.summary(),
        "structure": None,
        "out": None,
    }
    text = not args.json
    if text:
        print(f"{name}: {net}")
        print(f"  {describe_friction(fric)}")
        print(res)
        print(f"  residual {res.equilibrium_residual():.3e} <N> ({res.equilibrium_residual(relative=False):.3e} {fu}), "
              f"||H r + F|| = {res.residual_norm():.3e} {fu}, cone violation {res.cone_violation():.2e}")
        print(f"  build {res.build_time:.3f} s, solve {res.solve_time:.3f} s, <N> = {num(res.mean_normal)} {fu}",
              flush=True)
    if args.out:
        cio.write(res.network(), args.out)
        out["out"] = args.out
        if text:
            print(f"  forces written to {args.out}", flush=True)
    if args.structure:
        st, why = _optional(lambda: structure(net, friction=friction))
        out["structure"] = {"unavailable": why} if st is None else st.as_dict()
        if text:
            print(f"  structure: unavailable ({why})" if st is None else "  " + str(st).replace("\n", "\n  "),
                  flush=True)
    elif text:
        print("  structure: skipped (--no-structure)")
    if args.bounds:
        show = args.progress or sys.stderr.isatty()
        bounds, why = _optional(lambda: force_bounds(net, friction=friction, progress=show))
        out["bounds"] = b = {"unavailable": why} if bounds is None else _bounds_summary(bounds)
        if text:
            print(f"  force bounds: unavailable ({why})" if bounds is None else
                  f"  force bounds{' (interrupted)' if b['interrupted'] else ''}: {b['n_computed']} of "
                  f"{b['n_contacts']} contacts, {b['n_unbounded']} unbounded above; mean width "
                  f"{num(b['mean_width'])} {fu}, max {num(b['max_width'])} {fu}")
    if args.backbone or args.backbone_out or args.backbone_figure:
        out["backbone"] = _backbone_report(net, friction, args, text)
    if args.json:
        json.dump(out, sys.stdout, indent=2, default=float)
        sys.stdout.write("\n")
    return 0 if res.status.value in ("solved", "infeasible") else (130 if res.status.value == "stopped" else 1)
