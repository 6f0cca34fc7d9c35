"""Static forces on real DEM packings: each method on each sample, ratio to Clarabel.

The samples are the exports in ``tests/data`` (LAMMPS 2D/3D, LIGGGHTS periodic
and in a box of mesh walls under gravity, YADE tables and VTKExporter files,
LMGC90), read as they are by :func:`contactopt.read`: their default load makes
each a static problem (docs/formats.md). The problem is the frictional one
(Coulomb cones with the file's mu; 2D cones are polyhedral, 3D ones are
second-order cones). For every (method, formulation) of :data:`RUNS` that
accepts the problem, the script times ``solve_static(..., tol=1e-6)`` and
prints contactopt's own figures of the result (status, per-body residual /
<N>, cone violation), the time, the iterations, and the time as a ratio to
Clarabel's feasibility solve of the same network in the same run. Iterative
methods are capped (``--max-iter``, default 20 000 sweeps): a capped run is
reported with its status ``max_iter`` and its residual, never dropped. Numba
kernels are warmed up on a small network before timing.

Results: ``benchmarks/results/static_dem.json`` (written atomically).

Usage::

    python benchmarks/static_dem.py                  # every sample, every run
    python benchmarks/static_dem.py --samples lammps_2d_N500,liggghts_walls_3d --max-iter 5000
    contactopt generate isotropic --n 3000 --seed 0 --out iso3000.npz   # a periodic random packing
    python benchmarks/static_dem.py --runs clarabel:min_norm,newton_amg:min_norm --files iso3000.npz \
        --out benchmarks/results/static_dem_newton_amg.json
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from typing import Any

from dem_samples import DATA, SAMPLES

RESULTS = Path(__file__).resolve().parent / "results" / "static_dem.json"
RUNS = (
    ("clarabel", "feasibility"),  # the reference
    ("clarabel", "nnls"),
    ("cvxpy", "feasibility"),
    ("highs", "feasibility"),
    ("transfer_accel", "nnls"),
    ("transfer", "nnls"),
    ("clarabel", "min_norm"),
    ("newton_amg", "min_norm"),
)
ITERATIVE = {"transfer", "transfer_accel"}
TOL = 1e-6


def run_sample(name: str, net: Any, max_iter: int, runs: tuple[tuple[str, str], ...] = RUNS
               ) -> list[dict[str, Any]]:
    """The reference and every other run of ``runs`` on one network; one record each."""
    import contactopt as co
    from contactopt.errors import OptionError

    rows: list[dict[str, Any]] = []
    for method, form in (RUNS[0], *(run for run in runs if run != RUNS[0])):
        row: dict[str, Any] = {"sample": name, "method": method, "formulation": form, "n_particles": net.n_particles,
                               "n_contacts": net.n_contacts, "dim": net.dim}
        t0 = time.perf_counter()
        try:
            res = co.solve_static(net, form, method=method, friction=True, tol=TOL,
                                  max_iter=max_iter if method in ITERATIVE else None)
        except OptionError as exc:  # the method does not take this problem (e.g. HiGHS and 3D cones)
            row["skipped"] = str(exc)
            rows.append(row)
            continue
        row.update(seconds=time.perf_counter() - t0, status=res.status.value, iterations=res.iterations,
                   residual=res.equilibrium_residual(), cone_violation=res.cone_violation())
        rows.append(row)
    ref = rows[0].get("seconds") if rows[0].get("status") == "solved" else None
    for row in rows:
        row["ratio_to_clarabel"] = row["seconds"] / ref if ref and "seconds" in row else None
    return rows


def table(rows: list[dict[str, Any]]) -> str:
    head = (f"{'sample':18s} {'n_c':>5s} {'method':15s} {'form':12s} {'status':9s} {'resid/<N>':>10s} {'cone':>8s} "
            f"{'iter':>6s} {'s':>8s} {'/Clarabel':>9s}")
    lines = [head, "-" * len(head)]
    for r in rows:
        if "skipped" in r:
            lines.append(f"{r['sample']:18s} {r['n_contacts']:5d} {r['method']:15s} {r['formulation']:12s} skipped "
                         f"({r['skipped'][:60]})")
            continue
        ratio = "ref" if r["method"] == "clarabel" and r["formulation"] == "feasibility" else (
            "-" if r["ratio_to_clarabel"] is None else f"{r['ratio_to_clarabel']:.3g}")
        lines.append(f"{r['sample']:18s} {r['n_contacts']:5d} {r['method']:15s} {r['formulation']:12s} "
                     f"{r['status']:9s} {r['residual']:10.2e} {r['cone_violation']:8.1e} {r['iterations']:6d} "
                     f"{r['seconds']:8.3f} {ratio:>9s}")
    return "\n".join(lines)


def write_atomic(path: Path, data: Any) -> None:
    """The results file, written atomically by contactopt's own file helper."""
    from contactopt.io._files import atomic_write

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda fh: json.dump(data, fh, indent=1, default=str))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", default=",".join(SAMPLES), help=f"comma-separated, of {', '.join(SAMPLES)}")
    ap.add_argument("--max-iter", type=int, default=20000, help="sweep cap of the iterative methods")
    ap.add_argument("--out", default=str(RESULTS), help="JSON output file")
    ap.add_argument("--runs", default="", help="comma-separated METHOD:FORMULATION of the runs (default all: "
                    + ", ".join(f"{m}:{f}" for m, f in RUNS) + "); the reference clarabel:feasibility always runs")
    ap.add_argument("--files", default="", help="comma-separated packing files to run beside the samples "
                    "(e.g. a protocol's network from contactopt generate)")
    args = ap.parse_args(argv)
    names = [s for s in args.samples.split(",") if s]
    unknown = sorted(set(names) - set(SAMPLES))
    if unknown:
        ap.error(f"unknown sample(s) {unknown}; known: {', '.join(SAMPLES)}")
    runs = RUNS
    if args.runs:
        runs = tuple(tuple(r.split(":", 1)) for r in args.runs.split(",") if r)  # type: ignore[misc]
        bad = [f"{m}:{f}" for m, f in runs if (m, f) not in RUNS]
        if bad:
            ap.error(f"unknown run(s) {bad}; known: {', '.join(f'{m}:{f}' for m, f in RUNS)}")
    import contactopt as co
    from contactopt.library import random_network

    warm = random_network(n=12, dim=3, seed=0, mu=0.5, load="consistent", friction_load=True)
    for method in ("transfer", "transfer_accel", "clarabel"):  # numba compile / cache load, solver imports
        co.solve_static(warm, "nnls", method=method, friction=True, max_iter=50)
    rows: list[dict[str, Any]] = []
    networks = [(name, DATA / SAMPLES[name]) for name in names]
    networks += [(Path(f).stem, Path(f)) for f in args.files.split(",") if f]
    for name, path in networks:
        t0 = time.perf_counter()
        rows.extend(run_sample(name, co.read(path), args.max_iter, runs))
        print(f"{name}: done in {time.perf_counter() - t0:.1f} s", file=sys.stderr, flush=True)
    print(table(rows))
    write_atomic(Path(args.out), {"created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                                  "python": sys.version.split()[0], "tol": TOL, "max_iter": args.max_iter,
                                  "rows": rows})
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
