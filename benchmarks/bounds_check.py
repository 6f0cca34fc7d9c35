"""Force bounds checked by contactopt: how many bound solves pass, the worst residual, the time.

For each DEM sample of ``tests/data`` (read as it is by :func:`contactopt.read`),
frictional and frictionless, the script runs :func:`contactopt.force_bounds`
on ``--contacts`` contacts spread evenly over the file order (default 30; 0 for
all) and records every answer the backend gives (the engine's ``run`` is
wrapped, so the feasibility solve, the group zero-lower-bound solves, the
per-contact ones and any retries are all seen). Each optimiser ``r`` the
backend calls optimal is checked by contactopt's own measures,
:meth:`StaticProblem.equilibrium_residual` and
:meth:`StaticProblem.cone_violation` (both relative to ``<N>``), against
``--check-tol`` (default 1e-6, force_bounds' ``check_tol``).

Per sample it prints: the engine, the backend solves, how many optimisers pass
the check (``pass``), the worst residual and cone violation among them all
(``worst``), the bounds returned as numbers although their own solve failed
the check (``silent``: what the check exists to prevent), the bounds returned
nan and flagged (``flagged``), the report's status and the wall time of
``force_bounds``.

The wrapper takes any ``run`` signature, so the same script measures an older
checkout (``PYTHONPATH=<old tree> python benchmarks/bounds_check.py --label
before``). Results: ``benchmarks/results/bounds_check.json`` (one entry per
label, the others kept; written atomically).

Usage::

    python benchmarks/bounds_check.py --label after          # ~4 min on 2 cores
    python benchmarks/bounds_check.py --samples liggghts_walls_3d --contacts 10 --label quick
    python benchmarks/bounds_check.py --report               # the tables of the JSON file again
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from dem_samples import DATA, SAMPLES

RESULTS = Path(__file__).resolve().parent / "results" / "bounds_check.json"


def run_case(name: str, friction: bool, n_contacts: int, check_tol: float) -> dict[str, Any]:
    """force_bounds on one sample, every backend answer recorded and checked."""
    import contactopt as co
    from contactopt.static import bounds as B
    from contactopt.static.problem import StaticProblem

    net = co.read(DATA / SAMPLES[name])
    problem = StaticProblem.from_network(net, friction)
    n_c = problem.n_contacts
    sel = (np.arange(n_c) if n_contacts <= 0 or n_contacts >= n_c
           else np.unique(np.linspace(0, n_c - 1, n_contacts).round().astype(np.int64)))
    answers: list[dict[str, Any]] = []
    saved = {cls: cls.run for cls in (B._HighsBounds, B._ClarabelBounds)}

    def wrap(orig: Any) -> Any:
        def run(self: Any, cols: Any, sign: float, *args: Any, **kw: Any) -> Any:
            out = orig(self, cols, sign, *args, **kw)
            kind, x = out[0], out[1]
            rec: dict[str, Any] = {"kind": kind, "single": int(len(cols)) == 1,
                                   "contact": int(cols[0]) // problem.m if len(cols) == 1 else None,
                                   "sign": float(sign)}
            if kind == "optimal" and x is not None:
                rec["residual"] = float(problem.equilibrium_residual(x))
                rec["cone_violation"] = float(problem.cone_violation(x))
                rec["passed"] = bool(rec["residual"] <= check_tol and rec["cone_violation"] <= check_tol)
            answers.append(rec)
            return out
        return run

    for cls, orig in saved.items():
        cls.run = wrap(orig)  # type: ignore[method-assign]
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            t0 = time.perf_counter()
            fb = B.force_bounds(problem, contacts=sel)
            seconds = time.perf_counter() - t0
    finally:
        for cls, orig in saved.items():
            cls.run = orig  # type: ignore[method-assign]
    rep = fb.report
    lo, hi = np.asarray(fb.lo)[sel], np.asarray(fb.hi)[sel]
    opt = [a for a in answers if "passed" in a]
    # a bound returned as a number from its own per-contact solve whose every answer failed the check
    per_bound: dict[tuple[int, float], list[bool]] = {}
    for a in answers:
        if a["single"] and a["kind"] == "optimal":
            per_bound.setdefault((a["contact"], a["sign"]), []).append(a["passed"])
    silent = 0
    for (c, sign), passed in per_bound.items():
        value = (hi if sign < 0 else lo)[np.searchsorted(sel, c)]
        if np.isfinite(value) and not any(passed):
            silent += 1
    n_bounds = 2 * sel.size
    n_nan = int(np.isnan(lo).sum() + np.isnan(hi).sum())
    return {
        "sample": name, "friction": friction, "n_contacts": n_c, "contacts_bounded": int(sel.size),
        "method": rep.method, "status": rep.status.value, "seconds": seconds,
        "backend_solves": len(answers), "optimisers": len(opt), "passed": sum(a["passed"] for a in opt),
        "worst_residual": max((a["residual"] for a in opt), default=None),
        "worst_cone_violation": max((a["cone_violation"] for a in opt), default=None),
        "worst_residual_passed": max((a["residual"] for a in opt if a["passed"]), default=None),
        "worst_cone_passed": max((a["cone_violation"] for a in opt if a["passed"]), default=None),
        "kinds": {k: sum(a["kind"] == k for a in answers) for k in sorted({a["kind"] for a in answers})},
        "bounds": n_bounds, "bounds_nan": n_nan, "silent": silent,
        "flagged": int(getattr(rep, "unverified", np.zeros(0)).size),
        "scale": float(getattr(rep, "scale", 1.0)),
        "retried": int(getattr(rep, "n_retried", 0)),
        "iterations": int(rep.iterations),
        # what the returned bounds rest on: the checked answers, or (no check) every optimal answer
        "accepted_residual": (float(rep.max_residual) if hasattr(rep, "max_residual")
                              else max((a["residual"] for a in opt), default=None)),
        "accepted_cone_violation": (float(rep.max_cone_violation) if hasattr(rep, "max_cone_violation")
                                    else max((a["cone_violation"] for a in opt), default=None)),
        "report_solves": int(rep.n_solves),
        "warnings": [str(w.message)[:200] for w in caught],
        "message": rep.message,
    }


def _fmt(v: Any) -> str:
    return "-" if v is None else f"{v:.1e}"


def table(rows: list[dict[str, Any]], label: str) -> str:
    out = [f"## {label}", "",
           "| sample | friction | engine | solves | pass | worst residual | worst cone | accepted residual | "
           "accepted cone | silent | nan | status | iterations | time (s) |",
           "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        out.append(f"| {r['sample']} | {'yes' if r['friction'] else 'no'} | {r['method']} | {r['backend_solves']} "
                   f"| {r['passed']}/{r['optimisers']} | {_fmt(r['worst_residual'])} | "
                   f"{_fmt(r['worst_cone_violation'])} | {_fmt(r.get('accepted_residual') if r['passed'] else None)} | "
                   f"{_fmt(r.get('accepted_cone_violation') if r['passed'] else None)} | {r['silent']} | {r['bounds_nan']}/{r['bounds']} | "
                   f"{r['status']} | {r.get('iterations', '-')} | {r['seconds']:.1f} |")
    tot = sum(r["seconds"] for r in rows)
    npass = sum(r["passed"] for r in rows)
    nopt = sum(r["optimisers"] for r in rows)
    out.append(f"| total | | | {sum(r['backend_solves'] for r in rows)} | {npass}/{nopt} | | | | | "
               f"{sum(r['silent'] for r in rows)} | {sum(r['bounds_nan'] for r in rows)}/"
               f"{sum(r['bounds'] for r in rows)} | | {sum(r.get('iterations', 0) for r in rows)} | {tot:.1f} |")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", default=",".join(SAMPLES))
    ap.add_argument("--contacts", type=int, default=30, help="contacts per sample, evenly spread (0: all)")
    ap.add_argument("--friction", default="both", choices=("both", "yes", "no"))
    ap.add_argument("--check-tol", type=float, default=1e-6)
    ap.add_argument("--label", default="after")
    ap.add_argument("--out", default=str(RESULTS))
    ap.add_argument("--report", action="store_true", help="print the tables of --out and stop")
    args = ap.parse_args(argv)
    path = Path(args.out)
    stored: dict[str, Any] = json.loads(path.read_text()) if path.exists() else {}
    if args.report:
        for label, entry in stored.items():
            print(table(entry["rows"], f"{label} ({entry['created']}, {entry['contacts']} contacts per sample)"))
            print()
        return 0
    frictions = {"both": (True, False), "yes": (True,), "no": (False,)}[args.friction]
    rows = []
    for name in args.samples.split(","):
        for fr in frictions:
            row = run_case(name, fr, args.contacts, args.check_tol)
            rows.append(row)
            print(f"{name:18s} friction={fr!s:5s} {row['method']:8s} solves {row['backend_solves']:3d} "
                  f"pass {row['passed']}/{row['optimisers']} worst res {_fmt(row['worst_residual'])} "
                  f"cone {_fmt(row['worst_cone_violation'])} silent {row['silent']} nan {row['bounds_nan']}/"
                  f"{row['bounds']} {row['status']} {row['seconds']:.1f} s", flush=True)
    stored[args.label] = {"created": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()),
                          "contacts": args.contacts, "check_tol": args.check_tol,
                          "load_average": os.getloadavg()[0], "rows": rows}
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(stored, indent=1))
    tmp.replace(path)
    print()
    print(table(rows, args.label))
    return 0


if __name__ == "__main__":
    sys.exit(main())
