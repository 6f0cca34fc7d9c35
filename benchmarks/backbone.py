"""Backbone heuristics against the exact mixed-integer program: particles kept, time, gap.

For each case, :func:`contactopt.backbone` runs with every method of :data:`RUNS`
-- the group-sparse slack program with and without the add-back pass, peeling
by mechanisms with and without it, and the exact MILP (``scipy.optimize.milp``,
HiGHS, time limit ``--time-limit``; in 3D with inscribed pyramids for the kept
set and circumscribed ones for the bound). It prints, per run, the status, the
particles and contacts kept, the time and, for the MILP, its dual bound; then
per case the gap of each heuristic to the best proven count (the MILP optimum
when HiGHS proved it, else its bound: then the gap is an upper bound on the
true gap).

Cases: the hand cases of ``tests/test_backbone.py``, the DEM samples of
``tests/data`` that have no static solution (frictionless or with a lowered
mu), the feasible LIGGGHTS box, a load path with a hole. ``--settling DIR``
adds more snapshots of the settling LIGGGHTS run
(``tests/data/liggghts_settling_3d/input/in.settle`` run in DIR, which writes a
dump every 2000 steps) at the steps of ``--steps``.

Results: ``benchmarks/results/backbone.json`` (written atomically).

Usage::

    python benchmarks/backbone.py                      # ~2 min
    python benchmarks/backbone.py --settling /tmp/run --steps 60000,80000 --time-limit 60
"""

from __future__ import annotations

import argparse
import functools
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "tests" / "data"
RESULTS = Path(__file__).resolve().parent / "results" / "backbone.json"
RUNS: tuple[tuple[str, str, dict[str, Any]], ...] = (
    ("slack", "slack", {"refine": False}),
    ("slack+refine", "slack", {"refine": True}),
    ("peel", "peel", {"refine": False}),
    ("peel+refine", "peel", {"refine": True}),
    ("milp", "milp", {}),
)


def _cases(settling: str | None, steps: list[int]) -> list[tuple[str, Callable[[], Any], bool | None]]:
    import contactopt as co
    from contactopt import library

    sys.path.insert(0, str(ROOT / "tests"))
    from test_backbone import _corner, _hanging, _pile_and_slope

    def lowered(name: str, mu: float) -> Callable[[], Any]:
        def make() -> Any:
            net: Any = co.read(DATA / name)
            return net.replace(mu=np.full(net.n_contacts, mu))
        return make

    cases: list[tuple[str, Callable[[], Any], bool | None]] = [
        ("pile_and_slope", _pile_and_slope, False),
        ("hanging", _hanging, False),
        ("corner_mu0.3", lambda: _corner(0.3), True),
        ("hole_in_load_path", library.hole_in_load_path, False),
        ("random_gravity_n36_2d", lambda: library.random_network(n=36, dim=2, seed=2, mu=0.3, load="gravity"), True),
        ("lammps_2d_N500 frictionless", lambda: co.read(DATA / "lammps_2d_N500"), False),
        ("lammps_2d_N500 mu=0.1", lowered("lammps_2d_N500", 0.1), True),
        ("liggghts_settling_3d", lambda: co.read(DATA / "liggghts_settling_3d"), None),
        ("liggghts_settling_3d frictionless", lambda: co.read(DATA / "liggghts_settling_3d"), False),
        ("liggghts_walls_3d", lambda: co.read(DATA / "liggghts_walls_3d"), None),
    ]
    if settling:
        d = Path(settling)
        for step in steps:
            files = [d / f"particles.{step}.dump", d / f"contacts.{step}.dump", d / f"walls.{step}.dump",
                     d / "params.json"]
            cases.append((f"settling step {step}", functools.partial(co.read, files), None))
    return cases


def run_case(name: str, make: Callable[[], Any], friction: bool | None, time_limit: float) -> dict[str, Any]:
    import contactopt as co

    net = make()
    fr = net.resolve_friction(friction, "benchmark")
    t0 = time.perf_counter()
    ref = co.solve_static(net, "feasibility", friction=fr)
    rec: dict[str, Any] = {
        "case": name, "n_particles": net.n_particles, "n_contacts": net.n_contacts, "dim": net.dim,
        "friction": fr, "solve_status": ref.status.value, "solve_time": time.perf_counter() - t0,
        "mechanism_particles": None if ref.mechanism is None else int(ref.mechanism.moving_particles.size),
        "runs": {},
    }
    print(f"{name}: {net.n_particles} particles, {net.n_contacts} contacts, friction {fr}; solve_static "
          f"{ref.status.value}" + (f" (mechanism of {rec['mechanism_particles']} particles)"
                                   if ref.mechanism is not None else ""), flush=True)
    for label, method, kw in RUNS:
        opts = dict(kw)
        if method == "milp":
            opts["time_limit"] = time_limit
        t = time.perf_counter()
        bb = co.backbone(net, friction=fr, method=method, **opts)
        dt = time.perf_counter() - t
        r = {"status": bb.status.value, "n_kept": bb.n_kept, "n_contacts_kept": int(bb.kept_contacts.sum()),
             "time": dt, "upper_bound": bb.upper_bound, "reason_counts": bb.reason_counts(),
             "load_share_removed": bb.load_share(), "info": {k: v for k, v in bb.info.items()
                                                             if isinstance(v, (int, float, str, bool)) or v is None}}
        rec["runs"][label] = r
        ub = "" if bb.upper_bound is None else f", bound {bb.upper_bound}"
        print(f"  {label:<13} {bb.status.value:<11} kept {bb.n_kept:>4} particles, {r['n_contacts_kept']:>4} "
              f"contacts, {dt:7.2f} s{ub}", flush=True)
    m = rec["runs"]["milp"]
    proven = m["status"] == "solved" and m["info"].get("milp_gap") == 0.0 and m["upper_bound"] == m["n_kept"]
    best = m["n_kept"] if proven else m["upper_bound"]
    rec["milp_proven_optimal"] = bool(proven)
    rec["best_bound"] = best
    rec["gap"] = {k: (None if best is None else int(best) - v["n_kept"]) for k, v in rec["runs"].items()
                  if k != "milp"}
    print(f"  gap to {'the optimum' if proven else 'the bound'} {best}: "
          + ", ".join(f"{k} {v}" for k, v in rec["gap"].items()), flush=True)
    return rec


def write_atomic(path: Path, data: Any) -> None:
    """The results file, written atomically by contactopt's own file helper."""
    from contactopt.io._files import atomic_write

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda fh: json.dump(data, fh, indent=1, default=str))


def main(argv: list[str] | None = None) -> int:
    import warnings

    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--time-limit", type=float, default=120.0, help="MILP time limit per solve, s (default 120)")
    p.add_argument("--settling", default=None, help="folder of a run of in.settle (more snapshots)")
    p.add_argument("--steps", default="60000,80000", help="steps of --settling (default 60000,80000)")
    p.add_argument("--cases", default=None, help="comma-separated case names (default all)")
    p.add_argument("--out", default=str(RESULTS))
    args = p.parse_args(argv)
    warnings.simplefilter("ignore")
    steps = [int(s) for s in args.steps.split(",") if s]
    cases = _cases(args.settling, steps)
    if args.cases:
        want = set(args.cases.split(","))
        cases = [c for c in cases if c[0] in want]
    records = [run_case(n, mk, fr, args.time_limit) for n, mk, fr in cases]
    write_atomic(Path(args.out), {"created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                                  "time_limit_s": args.time_limit, "records": records})
    print(f"results: {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
