"""Anderson-accelerated NSGS against plain NSGS on contact-dynamics step problems.

Problems
--------
* generated: :meth:`ContactProblem.from_network` (dt 1e-4) of the Fig. 8
  lattice (frictionless) and of random packings (2D and 3D, mu 0.5) of
  several sizes, i.e. a dense step from rest;
* the FCLIB files of ``tests/data/fclib``;
* every ``*.hdf5`` of the folders given on the command line, e.g. the steps a
  contact-dynamics run dumped::

      contactopt generate biaxial --engine cd --n 1000 --dump-steps /tmp/steps --dump-every 250
      python benchmarks/nsgs_anderson.py /tmp/steps

Timing
------
Each problem is solved from r = 0 to ``--tol`` (Siconos-scaled error) with
``acceleration="none"`` and with Anderson at each ``--memory``, in the same
run, problem after problem, best of ``--repeat`` solves
(``result.solve_time``; kernels compiled before). Reported per problem:
contacts, m, sweeps and seconds of each, the status, and the ratio
``plain seconds / anderson seconds``; over all problems: the ratio of the
total times, the median of the per-problem ratios and the number of
problems each variant solved within the cap. Results to
``benchmarks/results/nsgs_anderson.json``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "nsgs_anderson.json"
FCLIB = HERE.parent / "tests" / "data" / "fclib"


def problems(folders: list[str]) -> list[tuple[str, Any]]:
    """(name, ContactProblem) of the generated networks, the test FCLIB files and the folders given."""
    from contactopt import read_fclib
    from contactopt.contact import ContactProblem
    from contactopt.library import fig8_network, random_network

    out: list[tuple[str, Any]] = []
    for nx, ny in ((30, 20), (60, 40)):
        out.append((f"fig8_{nx}x{ny}", ContactProblem.from_network(fig8_network(nx=nx, ny=ny), 1e-4, False)))
    for dim, sizes in ((2, (300, 1000)), (3, (200, 500))):
        for n in sizes:
            net = random_network(n=n, dim=dim, seed=0, mu=0.5, load="consistent", friction_load=True)
            out.append((f"random{dim}d_mu0.5_n{n}", ContactProblem.from_network(net, 1e-4, True)))
    for folder in [str(FCLIB), *folders]:
        for path in sorted(Path(folder).glob("*.hdf5")):
            try:
                out.append((f"{Path(folder).name}/{path.stem}", read_fclib(path)))
            except Exception as exc:  # a file the reader refuses is listed, not fatal
                print(f"  skipped {path}: {exc}", flush=True)
    return out


def best(prob: Any, tol: float, cap: int, options: dict[str, Any], repeat: int) -> dict[str, Any]:
    """The fastest of ``repeat`` solves from zero: status, sweeps, seconds, error."""
    from contactopt.contact import solve_contact

    runs = [solve_contact(prob, "nsgs", tol=tol, max_iter=cap, options=options) for _ in range(repeat)]
    res = min(runs, key=lambda r: r.solve_time)
    return {"status": res.status.value, "sweeps": int(res.iterations), "seconds": float(res.solve_time),
            "error": float(res.error_siconos)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="*", help="folders of FCLIB step problems to add")
    ap.add_argument("--tol", type=float, default=1e-6)
    ap.add_argument("--cap", type=int, default=50_000, help="sweep cap of every solve")
    ap.add_argument("--memory", default="3,5,10", help="Anderson memories, comma-separated")
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--out", default=str(RESULTS))
    args = ap.parse_args(argv)
    from contactopt.contact import solve_contact
    from contactopt.contact._kernels import kernels

    kernels("auto")
    memories = [int(x) for x in args.memory.split(",")]
    variants = {"plain": {"acceleration": "none"}, **{f"anderson{k}": {"memory": k} for k in memories}}
    rows = []
    for name, prob in problems(args.folders):
        solve_contact(prob, "nsgs", tol=1.0)  # any set-up outside the timings
        row: dict[str, Any] = {"problem": name, "contacts": int(prob.n_contacts), "m": int(prob.m)}
        for label, opts in variants.items():
            row[label] = best(prob, args.tol, args.cap, opts, args.repeat)
        rows.append(row)
        cells = "  ".join(f"{k} {row[k]['sweeps']:6d} sw {row[k]['seconds']:.4f} s" for k in variants)
        ratio = row["plain"]["seconds"] / max(row[f"anderson{memories[0]}"]["seconds"], 1e-12)
        print(f"{name:48s} {prob.n_contacts:6d} c  {cells}  plain/anderson{memories[0]} {ratio:.2f}", flush=True)
    summary: dict[str, Any] = {}
    for label in variants:
        if label == "plain":
            continue
        ratios = [r["plain"]["seconds"] / max(r[label]["seconds"], 1e-12) for r in rows]
        summary[label] = {
            "total_time_ratio": sum(r["plain"]["seconds"] for r in rows) / sum(r[label]["seconds"] for r in rows),
            "median_ratio": statistics.median(ratios), "min_ratio": min(ratios), "max_ratio": max(ratios),
            "solved": sum(r[label]["status"] == "solved" for r in rows)}
    summary["plain"] = {"solved": sum(r["plain"]["status"] == "solved" for r in rows)}
    print(f"\nplain solved {summary['plain']['solved']} of {len(rows)}")
    for label, s in summary.items():
        if label != "plain":
            print(f"{label}: plain / {label} total time {s['total_time_ratio']:.2f}, median {s['median_ratio']:.2f} "
                  f"[{s['min_ratio']:.2f}, {s['max_ratio']:.2f}], solved {s['solved']} of {len(rows)}")
    out = {"tol": args.tol, "cap": args.cap, "repeat": args.repeat, "rows": rows, "summary": summary,
           "command": "python benchmarks/nsgs_anderson.py " + " ".join(argv if argv is not None else sys.argv[1:])}
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(args.out).with_suffix(".tmp")
    tmp.write_text(json.dumps(out, indent=1))
    tmp.replace(args.out)
    print(f"results -> {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
