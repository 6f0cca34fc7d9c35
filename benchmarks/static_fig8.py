"""Static forces on the paper's Fig. 8 network: every method, time to 1e-3 <N> and 1e-8, ratio to Clarabel.

The system (``contactopt.library.fig8_network()``): 150 x 100 equal disks on
a triangular contact network, 10 % of the particle--particle contacts
removed, bottom/left/right walls fixed, the top wall loaded. For every method
of :data:`contactopt.static.solve.METHODS` and every formulation it accepts
(``"nnls"``, ``"feasibility"``; a method that raises OptionError is skipped
with its reason), the script times ``solve_static(..., tol=1e-3)`` (the
paper's precision, "not more than half an hour" in 1999) and ``tol=1e-8``,
each in a fresh worker process with a wall-clock budget (a run over budget is
reported as such, never silently dropped), and prints every time as a ratio
to Clarabel's time to 1e-8 in the same run (the faster of its ``nnls`` and
``feasibility`` formulations). Numba kernels are warmed up (compiled or
loaded from cache) in each worker before timing. No callback is passed (the
transfer relaxation's callback protocol computes the residual after every
sweep, which would more than double its time): a run over budget is killed
and reported as ``timeout``.

Timings on a shared machine are noisy (CPU steal from neighbouring jobs
can triple a run; the 1-minute load average of each run is recorded):
``--repeat N`` keeps the best of N runs and records all of them.

A size sweep follows (``--sizes``, number of disks; default 1000 and 4000,
the paper's 15 000 being the main table; 60 000 is possible with
``--sizes 1000,4000,15000,60000``), printing each method's time and its
growth exponent between consecutive sizes.

Results: ``benchmarks/results/static_fig8.json``, one record per method,
formulation and size (written atomically).

Usage::

    python benchmarks/static_fig8.py                 # main table + default sweep
    python benchmarks/static_fig8.py --sizes 1000,4000,15000,60000 --budget 300
    python benchmarks/static_fig8.py --no-main --sizes 1000
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

TOLS = (1e-3, 1e-8)
FORMULATIONS = ("nnls", "feasibility")
RESULTS = Path(__file__).resolve().parent / "results" / "static_fig8.json"


def grid(n_disks: int) -> tuple[int, int]:
    """Rows parallel to the loaded wall, aspect 3:2 like the paper's 150 x 100."""
    nx = max(2, round((1.5 * n_disks) ** 0.5))
    return nx, max(2, round(n_disks / nx))


# ------------------------------------------------------------------ worker
def worker(method: str, formulation: str, nx: int, ny: int, tol: float) -> dict[str, Any]:
    """One timed solve (run in a subprocess); returns the record fields."""
    from contactopt.library import fig8_network
    from contactopt.static import StaticProblem, solve_static

    net = fig8_network(nx=nx, ny=ny)
    # warm-up on a small lattice: numba compilation / cache load, solver imports
    solve_static(fig8_network(nx=6, ny=6), formulation=formulation, method=method, tol=1e-3)
    problem = StaticProblem.from_network(net)
    t0 = time.perf_counter()
    res = solve_static(problem, formulation=formulation, method=method, tol=tol)
    elapsed = time.perf_counter() - t0
    return {
        "time": elapsed, "solve_time": res.solve_time, "iterations": res.iterations, "status": res.status.value,
        "residual": res.equilibrium_residual(), "cone_violation": res.cone_violation(),
        "n_contacts": net.n_contacts, "n_disks": net.n_particles, "message": res.message[:200],
        "loadavg_1min": os.getloadavg()[0],
    }


def run_worker(method: str, formulation: str, nx: int, ny: int, tol: float, budget: float) -> dict[str, Any]:
    """Run :func:`worker` in a fresh process, killed after ``budget`` (+ start-up slack)."""
    cmd = [sys.executable, __file__, "--worker", method, formulation, str(nx), str(ny), repr(tol)]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=budget + 30, env=env)
    except subprocess.TimeoutExpired:
        return {"status": "timeout", "time": None, "message": f"killed after the {budget:g} s budget"}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode != 0 or not lines:
        tail = (out.stderr or out.stdout).strip().splitlines()[-1:] or ["no output"]
        return {"status": "error", "time": None, "message": tail[0][:200]}
    rec: dict[str, Any] = json.loads(lines[-1])
    return rec


def candidates(nx: int, ny: int) -> list[tuple[str, str, str | None]]:
    """(method, formulation, reason-or-None) for every method and formulation."""
    from contactopt.errors import OptionError
    from contactopt.library import fig8_network
    from contactopt.static import StaticProblem
    from contactopt.static.solve import METHODS, _backend

    problem = StaticProblem.from_network(fig8_network(nx=nx, ny=ny))
    out = []
    for method in METHODS:
        for form in FORMULATIONS:
            try:
                backend = _backend(method)
                reason = backend.unsupported(problem, form, method)
            except (OptionError, ImportError) as exc:
                reason = str(exc)
            out.append((method, form, reason))
    return out


# ------------------------------------------------------------------ driver
def measure(n_disks: int, budget: float, methods: list[str] | None, repeat: int = 1) -> list[dict[str, Any]]:
    """Records of every method and formulation at one size (best time of ``repeat`` runs)."""
    nx, ny = grid(n_disks) if n_disks != 15000 else (150, 100)
    records = []
    for method, form, reason in candidates(nx, ny):
        if methods and method not in methods:
            continue
        rec: dict[str, Any] = {"method": method, "formulation": form, "nx": nx, "ny": ny, "n_disks": nx * ny}
        if reason is not None:
            rec["skipped"] = reason
            records.append(rec)
            print(f"  {method:15s} {form:12s} skipped: {reason[:90]}", flush=True)
            continue
        for tol in TOLS:
            tries = [run_worker(method, form, nx, ny, tol, budget) for _ in range(repeat)]
            timed = [t for t in tries if t.get("time") is not None]
            r = min(timed, key=lambda t: t["time"]) if timed else tries[0]
            key = f"{tol:g}"
            rec[f"times_{key}"] = [t.get("time") for t in tries]
            rec[f"time_{key}"] = r.get("time")
            rec[f"iterations_{key}"] = r.get("iterations")
            rec[f"status_{key}"] = r.get("status")
            rec[f"residual_{key}"] = r.get("residual")
            rec[f"message_{key}"] = r.get("message")
            rec[f"loadavg_{key}"] = r.get("loadavg_1min")
            rec["n_contacts"] = r.get("n_contacts", rec.get("n_contacts"))
            reached = r.get("status") == "solved" and r.get("residual") is not None and r["residual"] <= tol
            rec[f"reached_{key}"] = bool(reached)
            print(f"  {method:15s} {form:12s} tol {key:5s}: {r.get('status'):9s} "
                  f"{_fmt(r.get('time'))} s, {r.get('iterations')} it, residual {_fmt(r.get('residual'))}, "
                  f"load {_fmt(r.get('loadavg_1min'))}", flush=True)
            if tol == TOLS[0] and not reached and r.get("status") in ("timeout", "stopped"):
                rec["time_1e-08"] = None
                rec["status_1e-08"] = "skipped (1e-3 not reached in budget)"
                rec["reached_1e-08"] = False
                break
        records.append(rec)
    ref = [rec["time_1e-08"] for rec in records
           if rec["method"] == "clarabel" and rec.get("reached_1e-08") and rec.get("time_1e-08")]
    t_ref = min(ref) if ref else None
    for rec in records:
        rec["clarabel_1e-8_time"] = t_ref
        for tol in TOLS:
            key = f"{tol:g}"
            t = rec.get(f"time_{key}")
            rec[f"ratio_{key}"] = (t / t_ref) if (t_ref and t and rec.get(f"reached_{key}")) else None
    return records


def _fmt(x: Any) -> str:
    return "-" if x is None else (f"{x:.3g}" if isinstance(x, float) else str(x))


def table(records: list[dict[str, Any]]) -> str:
    head = (f"{'method':15s} {'form':12s} {'t(1e-3) s':>10s} {'it':>7s} {'/clar':>7s} "
            f"{'t(1e-8) s':>10s} {'it':>7s} {'/clar':>7s}")
    lines = [head, "-" * len(head)]
    for r in records:
        if "skipped" in r:
            continue
        cells = [f"{r['method']:15s} {r['formulation']:12s}"]
        for tol in TOLS:
            key = f"{tol:g}"
            t = r.get(f"time_{key}") if r.get(f"reached_{key}") else None
            st = r.get(f"status_{key}") or "-"
            tcell = _fmt(t) if t is not None else str(st)[:10]
            cells.append(f"{tcell:>10s} {_fmt(r.get(f'iterations_{key}')):>7s} {_fmt(r.get(f'ratio_{key}')):>7s}")
        lines.append(" ".join(cells))
    return "\n".join(lines)


def targets(records: list[dict[str, Any]]) -> str:
    """The issue's targets, as ratios in this run."""
    def get(method: str, key: str) -> float | None:
        for r in records:
            if r["method"] == method and r["formulation"] == "nnls" and r.get(f"reached_{key}"):
                return float(r[f"time_{key}"])
        return None

    t_ref = next((r["clarabel_1e-8_time"] for r in records if r.get("clarabel_1e-8_time")), None)
    plain, accel = get("transfer", "0.001"), get("transfer_accel", "0.001")
    out = [f"Clarabel reference (1e-8): {_fmt(t_ref)} s"]
    if t_ref and plain:
        out.append(f"transfer to 1e-3 / Clarabel 1e-8 = {plain / t_ref:.2f}  (target <= 8)")
    if plain and accel:
        out.append(f"transfer / transfer_accel at 1e-3 = {plain / accel:.1f}x  (target >= 10)")
    if t_ref and accel:
        out.append(f"transfer_accel to 1e-3 / Clarabel 1e-8 = {accel / t_ref:.2f}  (target < 1)")
    return "\n".join(out)


def growth(sweep: dict[int, list[dict[str, Any]]]) -> str:
    sizes = sorted(sweep)
    lines = [f"{'method':15s} {'form':12s} " + " ".join(f"{n:>9d}" for n in sizes) + "   exponents (t ~ N^p)"]
    keys = [(r["method"], r["formulation"]) for r in sweep[sizes[0]] if "skipped" not in r]
    for m, f in keys:
        ts = []
        for n in sizes:
            rec = next((r for r in sweep[n] if r["method"] == m and r["formulation"] == f), None)
            ts.append(rec.get("time_0.001") if rec and rec.get("reached_0.001") else None)
        exps = []
        import math
        for (n0, t0), (n1, t1) in zip(zip(sizes, ts), zip(sizes[1:], ts[1:])):
            exps.append(f"{math.log(t1 / t0) / math.log(n1 / n0):.2f}" if t0 and t1 else "-")
        lines.append(f"{m:15s} {f:12s} " + " ".join(f"{_fmt(t):>9s}" for t in ts) + "   " + " ".join(exps))
    return "\n".join(lines)


def write_atomic(path: Path, data: Any) -> None:
    """The results file, written atomically by contactopt's own file helper."""
    from contactopt.io._files import atomic_write

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda fh: json.dump(data, fh, indent=1, default=str))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="1000,4000", help="comma-separated disk counts of the size sweep ('' for none)")
    ap.add_argument("--budget", type=float, default=120.0, help="wall-clock budget per timed solve (s)")
    ap.add_argument("--methods", default="", help="comma-separated methods (default: all)")
    ap.add_argument("--no-main", action="store_true", help="skip the full 15 000-disk table")
    ap.add_argument("--repeat", type=int, default=1, help="runs per timing; the best is kept (all are recorded)")
    ap.add_argument("--out", default=str(RESULTS), help="JSON output file")
    ap.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        m, f, nx, ny, tol = args.worker
        print(json.dumps(worker(m, f, int(nx), int(ny), float(tol))))
        return 0
    methods = [m for m in args.methods.split(",") if m] or None
    records: list[dict[str, Any]] = []
    if not args.no_main:
        print("Fig. 8 system, 150 x 100 disks:", flush=True)
        main_recs = measure(15000, args.budget, methods, args.repeat)
        for r in main_recs:
            r["table"] = "main"
        records += main_recs
        print()
        print(table(main_recs))
        print(targets(main_recs))
    sizes = [int(s) for s in args.sizes.split(",") if s]
    sweep: dict[int, list[dict[str, Any]]] = {}
    for n in sizes:
        print(f"\nsize sweep: {n} disks", flush=True)
        sweep[n] = measure(n, args.budget, methods, args.repeat)
        for r in sweep[n]:
            r["table"] = "sweep"
        records += sweep[n]
    if not args.no_main and 15000 not in sweep:
        sweep[15000] = [r for r in records if r.get("table") == "main"]
    if len(sweep) > 1:
        print("\ntime to 1e-3 <N> (s) by number of disks")
        print(growth(sweep))
    write_atomic(Path(args.out), {"created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                                  "budget_s": args.budget, "records": records})
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
