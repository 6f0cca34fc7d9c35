"""FCLIB benchmark: every contactopt contact method, and Siconos's NSGS, PROX and ADMM, on every FCLIB file.

Problems
--------
Every ``*.hdf5`` of ``--data`` (default ``../shared/data/fclib`` beside the
repository, when present) and of ``tests/data/fclib``; a file whose bytes
(sha256) equal those of a file already listed is recorded once, with its other
paths in ``also_at``. Each is read by :func:`contactopt.read_fclib`; a file it
refuses (the rolling-friction chute: ``FormatError``) is recorded with the
message.

contactopt
----------
``solve_contact(problem, method, tol=1e-8, max_iter=MAX_ITER[method])`` for
every method of :data:`contactopt.contact.METHODS`; a method that cannot take
the problem raises ``OptionError``, recorded as ``unsupported`` with the
message. The nsgs kernels (also used by newton's error check) are compiled by a warm-up solve before any
timing.
Time: ``result.solve_time`` (the solve; not reading the file, not the kernel
set-up), best of up to 3 runs (3 below 2 s, 2 below 20 s, 1 above).

Siconos
-------
When ``/usr/bin/python3`` imports ``siconos.numerics`` (Debian's
``python3-siconos``; that interpreter has no contactopt and no FCLIB reader),
W (scipy CSC, 64-bit indices, which Siconos takes as its ``NM_SPARSE``
storage without a conversion), q and mu go to it through a temporary .npz:
the driver (:data:`DRIVER`, run in a subprocess per problem and solver, killed
after ``--budget`` seconds) builds ``FrictionContactProblem(3, W, q, mu)``
(fc2d would need a dense W; there is no 2D file) and runs ``fc3d_driver`` with
``SICONOS_FRICTION_3D_NSGS``, ``_PROX`` and ``_ADMM``, their default options
except ``dparam[SICONOS_DPARAM_TOL] = 1e-8`` and
``iparam[SICONOS_IPARAM_MAX_ITER] = SICONOS_MAX_ITER[solver]``, from r = u = 0,
best of up to 3 runs as above; it reports Siconos's own error
(``dparam[SICONOS_DPARAM_RESIDU]``), iterations and the time of the
``fc3d_driver`` call, and returns r, whose error contactopt recomputes with
:meth:`ContactProblem.error` (both scalings): every solver is judged by that
one measure.

Targets (issue 11)
------------------
* error: per problem, ``target = max(1e-8, e_S)`` with ``e_S`` the least
  contactopt-recomputed Siconos-scaled error of Siconos's three solvers; met
  when a contactopt method's recomputed error is <= target;
* time: per problem, Siconos's best time is the least time of its solvers
  that reach the target, contactopt's the least time of its methods that do
  (nsgs's time, flagged, where none does); the suite target is
  ``sum(contactopt) <= sum(Siconos best)``. Without Siconos the error target is
  1e-8 and there is no time target.

Results: ``benchmarks/results/cd_fclib.json`` (written atomically after every
problem).

Usage::

    python benchmarks/cd_fclib.py                   # every file, about 1.5 minutes
    python benchmarks/cd_fclib.py --quick           # tests/data/fclib only, low caps, no repeats
    python benchmarks/cd_fclib.py --data DIR        # another folder of FCLIB files
    python benchmarks/cd_fclib.py --report benchmarks/results/cd_fclib.json   # the table only
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import hashlib  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
TEST_DATA = ROOT / "tests" / "data" / "fclib"
SHARED_DATA = ROOT.parent.parent / "shared" / "data" / "fclib"
RESULTS = Path(__file__).resolve().parent / "results" / "cd_fclib.json"
TOL = 1e-8
METHODS = ("nsgs", "newton", "clarabel", "osqp", "lemke")
MAX_ITER: dict[str, int | None] = {"nsgs": 20000, "newton": 1000, "clarabel": 100, "osqp": 100, "lemke": None}
"""Caps: sweeps (nsgs), Newton steps (newton), fixed-point convex solves (clarabel, osqp); lemke: its default
50 n + 100 pivots."""
QUICK_MAX_ITER: dict[str, int | None] = {"nsgs": 2000, "newton": 200, "clarabel": 30, "osqp": 30, "lemke": None}
SICONOS_PYTHON = "/usr/bin/python3"
SICONOS_SOLVERS = ("NSGS", "PROX", "ADMM")
SICONOS_MAX_ITER = {"NSGS": 20000, "PROX": 1000, "ADMM": 20000}
"""Caps: NSGS sweeps, PROX proximal (outer) iterations, ADMM iterations."""
QUICK_SICONOS_MAX_ITER = {"NSGS": 2000, "PROX": 100, "ADMM": 2000}

DRIVER = r'''
import json, sys, time, warnings
import numpy as np
import scipy.sparse as sp
warnings.simplefilter("ignore")
import siconos.numerics as sn

src, solver, out, tol, max_iter, repeat = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4]), int(sys.argv[5]), int(sys.argv[6])
z = np.load(src)
m = int(z["m"])
W = sp.csc_matrix((z["data"], z["indices"], z["indptr"]), shape=tuple(z["shape"]))
W.indices = W.indices.astype(np.int64)
W.indptr = W.indptr.astype(np.int64)
q, mu = np.ascontiguousarray(z["q"], dtype=float), np.ascontiguousarray(z["mu"], dtype=float)
times, rec = [], {}
for k in range(repeat):
    problem = sn.FrictionContactProblem(m, W, q, mu)
    opts = sn.SolverOptions(getattr(sn, "SICONOS_FRICTION_3D_" + solver))
    opts.dparam[sn.SICONOS_DPARAM_TOL] = tol
    opts.iparam[sn.SICONOS_IPARAM_MAX_ITER] = max_iter
    r, u = np.zeros(q.size), np.zeros(q.size)
    t0 = time.perf_counter()
    info = sn.fc3d_driver(problem, r, u, opts)
    times.append(time.perf_counter() - t0)
    rec = {"info": int(info), "iterations": int(opts.iparam[sn.SICONOS_IPARAM_ITER_DONE]),
           "error_own": float(opts.dparam[sn.SICONOS_DPARAM_RESIDU]), "storage": int(problem.M.storageType)}
    if k == 0:
        np.save(out, r)
    if k + 1 >= min(repeat, 3 if times[0] < 2.0 else 2 if times[0] < 20.0 else 1):
        break
rec["times"] = times
rec["seconds"] = min(times)
print(json.dumps(rec))
'''


# ------------------------------------------------------------------ problems
def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def discover(dirs: list[Path]) -> list[dict[str, Any]]:
    """One entry per distinct file (by sha256) of the given folders, in folder then name order."""
    out: list[dict[str, Any]] = []
    seen: dict[str, dict[str, Any]] = {}
    for d in dirs:
        if not d.is_dir():
            continue
        for p in sorted(d.glob("*.hdf5")):
            h = sha256(p)
            if h in seen:
                seen[h]["also_at"].append(str(p))
                continue
            seen[h] = {"file": p.name, "path": str(p), "sha256": h, "bytes": p.stat().st_size, "also_at": []}
            out.append(seen[h])
    return out


def n_repeats(seconds: float, cap: int) -> int:
    """Runs in all of a timing: 3 below 2 s, 2 below 20 s, 1 above (at most ``cap``)."""
    return max(1, min(cap, 3 if seconds < 2.0 else 2 if seconds < 20.0 else 1))


# ------------------------------------------------------------------ contactopt
def run_contactopt(problem: Any, method: str, cap: int | None, repeat: int) -> dict[str, Any]:
    """One contactopt method on one problem, best time of up to ``repeat`` runs."""
    import contactopt as co
    from contactopt.errors import OptionError

    rec: dict[str, Any] = {"solver": f"contactopt.{method}", "method": method, "max_iter": cap}
    try:
        res = co.solve_contact(problem, method=method, tol=TOL, max_iter=cap)
    except OptionError as exc:
        rec.update(status="unsupported", message=str(exc)[:300])
        return rec
    times = [res.solve_time]
    for _ in range(n_repeats(res.solve_time, repeat) - 1):
        times.append(co.solve_contact(problem, method=method, tol=TOL, max_iter=cap).solve_time)
    rec.update(status=res.status.value, iterations=int(res.iterations), seconds=min(times), times=times,
               setup_seconds=res.setup_time, error_siconos=float(problem.error(res.r, "siconos")),
               error_fclib=float(problem.error(res.r, "fclib")), cone_violation=float(problem.cone_violation(res.r)),
               max_abs_r=float(np.abs(res.r).max(initial=0.0)), message=res.message[:300])
    return rec


# ------------------------------------------------------------------ Siconos
def siconos_available() -> tuple[bool, str]:
    """Whether Debian's Python imports siconos.numerics (and its version), or why not."""
    if not Path(SICONOS_PYTHON).is_file():
        return False, f"{SICONOS_PYTHON} does not exist"
    try:
        out = subprocess.run([SICONOS_PYTHON, "-c", "import siconos.numerics, scipy"],
                             capture_output=True, text=True, timeout=120)
    except (OSError, subprocess.TimeoutExpired) as exc:
        return False, f"{SICONOS_PYTHON} failed: {exc}"
    if out.returncode != 0:
        return False, f"{SICONOS_PYTHON} cannot import siconos.numerics: {out.stderr.strip().splitlines()[-1:]}"
    dpkg = subprocess.run(["dpkg-query", "-W", "-f=${Version}", "python3-siconos"], capture_output=True, text=True)
    return True, f"python3-siconos {dpkg.stdout.strip() or '(version unknown)'}"


def run_siconos(problem: Any, solver: str, cap: int, repeat: int, budget: float, tmp: Path,
                driver: Path) -> dict[str, Any]:
    """One Siconos solver on one problem in a subprocess; errors of its r recomputed by contactopt."""
    rec: dict[str, Any] = {"solver": f"siconos.{solver}", "method": solver, "max_iter": cap}
    W = sp.csc_matrix(problem.W)
    src, out = tmp / "problem.npz", tmp / "r.npy"
    np.savez(src, data=W.data, indices=W.indices, indptr=W.indptr, shape=np.array(W.shape), q=problem.q,
             mu=problem.mu, m=problem.m)
    out.unlink(missing_ok=True)
    cmd = [SICONOS_PYTHON, str(driver), str(src), solver, str(out), repr(TOL), str(cap), str(repeat)]
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=budget)
    except subprocess.TimeoutExpired:
        rec.update(status="timeout", message=f"killed after the {budget:g} s budget")
        return rec
    if proc.returncode != 0 or not out.is_file():
        rec.update(status="error", message=f"exit {proc.returncode}: {proc.stderr.strip()[-300:]}")
        return rec
    got = json.loads(proc.stdout.strip().splitlines()[-1])
    r = np.load(out)
    ok = np.all(np.isfinite(r))
    e_s = float(problem.error(r, "siconos")) if ok else math.inf
    rec.update(got, status="solved" if got["info"] == 0 else "not converged", error_siconos=e_s,
               error_fclib=float(problem.error(r, "fclib")) if ok else math.inf,
               cone_violation=float(problem.cone_violation(r)) if ok else math.inf,
               max_abs_r=float(np.abs(r).max(initial=0.0)))
    return rec


# ------------------------------------------------------------------ targets
def targets(info: dict[str, Any]) -> None:
    """Error and time targets of one problem (module docstring), in ``info['target']``."""
    recs = [r for r in info["records"] if "error_siconos" in r]
    co_recs = [r for r in recs if r["solver"].startswith("contactopt.")]
    si_recs = [r for r in recs if r["solver"].startswith("siconos.")]
    if not co_recs:
        return
    e_s = min((r["error_siconos"] for r in si_recs), default=None)
    target = max(TOL, e_s) if e_s is not None else TOL
    meets = [r for r in co_recs if r["error_siconos"] <= target]
    si_meet = [r for r in si_recs if r["error_siconos"] <= target]
    best_co = min(meets, key=lambda r: r["seconds"]) if meets else next(r for r in co_recs if r["method"] == "nsgs")
    best_si = min(si_meet, key=lambda r: r["seconds"]) if si_meet else None
    info["target"] = {
        "siconos_best_error": e_s, "error_target": target, "error_met": bool(meets),
        "contactopt_best": best_co["solver"], "contactopt_error": best_co["error_siconos"],
        "contactopt_seconds": best_co["seconds"], "contactopt_time_counts_unmet": not meets,
        "siconos_best": best_si["solver"] if best_si else None,
        "siconos_seconds": best_si["seconds"] if best_si else None,
        "siconos_error": best_si["error_siconos"] if best_si else None,
        "time_ratio": best_co["seconds"] / best_si["seconds"] if best_si and best_si["seconds"] > 0 else None,
    }


def suite(data: dict[str, Any]) -> dict[str, Any]:
    """Suite totals: problems meeting the error target, contactopt's and Siconos's total times."""
    tg = [p["target"] for p in data["problems"] if "target" in p]
    out: dict[str, Any] = {"problems": len(tg), "error_met": sum(t["error_met"] for t in tg),
                           "contactopt_total_seconds": sum(t["contactopt_seconds"] for t in tg)}
    nsgs = [r for p in data["problems"] for r in p.get("records", []) if r["solver"] == "contactopt.nsgs"
            and "seconds" in r]
    out["nsgs_total_seconds"] = sum(r["seconds"] for r in nsgs)
    if data.get("siconos", {}).get("available"):
        with_si = [t for t in tg if t["siconos_seconds"] is not None]
        out["siconos_best_total_seconds"] = sum(t["siconos_seconds"] for t in with_si)
        out["contactopt_total_seconds_same_problems"] = sum(t["contactopt_seconds"] for t in with_si)
        out["time_met"] = out["contactopt_total_seconds_same_problems"] <= out["siconos_best_total_seconds"]
        out["time_ratio"] = (out["contactopt_total_seconds_same_problems"] / out["siconos_best_total_seconds"]
                             if out["siconos_best_total_seconds"] > 0 else None)
    return out


# ------------------------------------------------------------------ report
def _e(x: Any) -> str:
    return "–" if x is None else f"{x:.1e}" if isinstance(x, (int, float)) and math.isfinite(x) else str(x)


def _t(x: Any) -> str:
    return "–" if x is None else f"{x:.3g}"


def _per_sweep(rec: dict[str, Any], problem: dict[str, Any]) -> float:
    """Microseconds per contact and sweep of an NSGS record."""
    return 1e6 * float(rec["seconds"]) / (max(1, int(rec["iterations"])) * int(problem["n_contacts"]))


def _nsgs_pair(problem: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]] | None:
    """contactopt's nsgs and Siconos's NSGS records of a problem, when both ran."""
    by = {r["solver"]: r for r in problem.get("records", []) if "seconds" in r and r.get("iterations")}
    a, b = by.get("contactopt.nsgs"), by.get("siconos.NSGS")
    return (a, b) if a is not None and b is not None else None


def report(data: dict[str, Any]) -> str:
    """Markdown table of a results dict: one row per file and solver."""
    head = "| file | contacts | m | form | solver | status | iterations | error_siconos | error_fclib | time (s) |"
    lines = [head, "|---" * 10 + "|"]
    for p in data["problems"]:
        first = f"| {p['file']} | {p.get('n_contacts', '–')} | {p.get('m', '–')} | {p.get('form', '–')} "
        if "read_error" in p:
            lines.append(first + f"| – | FormatError: {p['read_error'].split(': ', 1)[-1]} | | | | |")
            continue
        for i, r in enumerate(p["records"]):
            lead = first if i == 0 else "| | | | "
            if r["status"] in ("unsupported", "timeout", "error"):
                lines.append(lead + f"| {r['solver']} | {r['status']} | | | | |")
                continue
            lines.append(lead + f"| {r['solver']} | {r['status']} | {r.get('iterations', '–')} | "
                         f"{_e(r.get('error_siconos'))} | {_e(r.get('error_fclib'))} | {_t(r.get('seconds'))} |")
    lines += ["", "| file | Siconos best error | target | met | contactopt best | error | time (s) | Siconos best "
              "(at target) | time (s) | ratio |", "|---|---|---|---|---|---|---|---|---|---|"]
    for p in data["problems"]:
        t = p.get("target")
        if t is None:
            continue
        ratio = "–" if t["time_ratio"] is None else f"{t['time_ratio']:.2f}"
        lines.append(f"| {p['file']} | {_e(t['siconos_best_error'])} | {_e(t['error_target'])} | "
                     f"{'yes' if t['error_met'] else 'no'} | {t['contactopt_best']} | {_e(t['contactopt_error'])} | "
                     f"{_t(t['contactopt_seconds'])}{' (unmet)' if t['contactopt_time_counts_unmet'] else ''} | "
                     f"{t['siconos_best'] or '–'} | {_t(t['siconos_seconds'])} | "
                     f"{ratio} |")
    sweeps = [(p, *pair) for p in data["problems"] if (pair := _nsgs_pair(p)) is not None]
    if sweeps:
        lines += ["", "| file | contactopt.nsgs sweeps | us / contact-sweep | siconos.NSGS sweeps | us / contact-sweep "
                  "| ratio |", "|---|---|---|---|---|---|"]
        for p, a, b in sweeps:
            ua, ub = _per_sweep(a, p), _per_sweep(b, p)
            lines.append(f"| {p['file']} | {a['iterations']} | {ua:.3g} | {b['iterations']} | {ub:.3g} | "
                         f"{ua / ub:.1f} |")
    s = data.get("suite", {})
    if s:
        lines.append("")
        lines.append(f"Error target met on {s['error_met']} of {s['problems']} problems; contactopt total "
                     f"{s['contactopt_total_seconds']:.3f} s (nsgs alone {s['nsgs_total_seconds']:.3f} s)"
                     + (f", Siconos best total {s['siconos_best_total_seconds']:.3f} s, ratio "
                        f"{s['time_ratio']:.2f}: time target {'met' if s['time_met'] else 'not met'}."
                        if "siconos_best_total_seconds" in s else "; Siconos not measured."))
    return "\n".join(lines)


def write_atomic(path: Path, data: Any) -> None:
    """The results file, written atomically by contactopt's own file helper."""
    from contactopt.io._files import atomic_write

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda fh: json.dump(data, fh, indent=1, default=str))


# ------------------------------------------------------------------ driver
def warm_up() -> None:
    """Compile (or load) the nsgs kernels and import the convex backends before any timing."""
    import contactopt as co
    from contactopt.contact import ContactProblem

    p = ContactProblem(W=sp.csr_matrix(np.eye(3) * 2.0), q=np.array([-1.0, 0.1, 0.0]), mu=np.array([0.5]), m=3)
    for method in ("nsgs", "newton", "clarabel"):
        co.solve_contact(p, method=method)
    p1 = ContactProblem(W=sp.csr_matrix([[2.0]]), q=np.array([-1.0]), mu=np.array([0.0]), m=1)
    for method in ("osqp", "lemke"):
        co.solve_contact(p1, method=method)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--data", default=None, help=f"folder of FCLIB files (default {SHARED_DATA}, when present)")
    ap.add_argument("--quick", action="store_true", help="tests/data/fclib only, low caps, no repeats (a check)")
    ap.add_argument("--methods", default=",".join(METHODS), help="comma-separated contactopt methods")
    ap.add_argument("--no-siconos", action="store_true", help="contactopt alone")
    ap.add_argument("--repeat", type=int, default=3, help="most runs of a timing (the best is kept)")
    ap.add_argument("--budget", type=float, default=600.0, help="wall-clock budget of a Siconos subprocess, s")
    ap.add_argument("--out", default=None, help="JSON output file")
    ap.add_argument("--report", default=None, help="print the tables of a results file and exit")
    args = ap.parse_args(argv)
    if args.report:
        print(report(json.loads(Path(args.report).read_text())))
        return 0
    import contactopt as co
    from contactopt.errors import FormatError

    repeat = 1 if args.quick else args.repeat
    caps = QUICK_MAX_ITER if args.quick else MAX_ITER
    si_caps = QUICK_SICONOS_MAX_ITER if args.quick else SICONOS_MAX_ITER
    methods = [m for m in args.methods.split(",") if m]
    dirs = [TEST_DATA] if args.quick else [Path(args.data) if args.data else SHARED_DATA, TEST_DATA]
    out = Path(args.out) if args.out else (Path(tempfile.gettempdir()) / "cd_fclib_quick.json" if args.quick
                                           else RESULTS)
    if args.no_siconos:
        have, why = False, "not run (--no-siconos)"
    else:
        have, why = siconos_available()
    print(f"Siconos: {why}", flush=True)
    files = discover(dirs)
    print(f"{len(files)} distinct files in {', '.join(str(d) for d in dirs if d.is_dir())}", flush=True)
    t_start = time.perf_counter()
    warm_up()
    data: dict[str, Any] = {
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "python": sys.version.split()[0],
        "quick": args.quick, "tol": TOL, "max_iter": caps, "siconos_max_iter": si_caps, "repeat": repeat,
        "folders": [str(d) for d in dirs if d.is_dir()], "loadavg_start": os.getloadavg()[0],
        "siconos": {"available": have, "detail": why, "python": SICONOS_PYTHON,
                    "storage": "W as scipy CSC with int64 indices (Siconos NM_SPARSE)"},
        "problems": [], "complete": False,
    }
    with tempfile.TemporaryDirectory(prefix="cd_fclib_") as tmpdir:
        tmp = Path(tmpdir)
        driver = tmp / "siconos_driver.py"
        driver.write_text(DRIVER)
        for entry in files:
            info: dict[str, Any] = dict(entry)
            data["problems"].append(info)
            try:
                problem = co.read_fclib(entry["path"])
            except FormatError as exc:
                info["read_error"] = str(exc)
                info["form"] = "global rolling" if "rolling" in str(exc) else "–"
                print(f"{entry['file']}: FormatError: {exc}", flush=True)
                write_atomic(out, data)
                continue
            info.update(n_contacts=problem.n_contacts, m=problem.m, n=problem.n, nnz_W=int(problem.W.nnz),
                        form="global" if problem.H is not None else "local",
                        q_norm=float(np.linalg.norm(problem.q)), mu_min=float(problem.mu.min(initial=0.0)),
                        mu_max=float(problem.mu.max(initial=0.0)), records=[])
            print(f"{entry['file']}: {problem.n_contacts} contacts, m {problem.m}, {info['form']}", flush=True)
            for method in methods:
                rec = run_contactopt(problem, method, caps[method], repeat)
                info["records"].append(rec)
                print(f"  {rec['solver']:20s} {rec['status']:14s} it {rec.get('iterations', '-')!s:>6s}  err "
                      f"{_e(rec.get('error_siconos')):>8s} (fclib {_e(rec.get('error_fclib')):>8s})  "
                      f"{_t(rec.get('seconds')):>8s} s", flush=True)
            if have:
                for solver in SICONOS_SOLVERS:
                    if problem.m != 3:
                        info["records"].append({"solver": f"siconos.{solver}", "status": "unsupported",
                                                "message": "only fc3d is driven here (fc2d needs a dense W)"})
                        continue
                    rec = run_siconos(problem, solver, si_caps[solver], repeat, args.budget, tmp, driver)
                    info["records"].append(rec)
                    print(f"  {rec['solver']:20s} {rec['status']:14s} it {rec.get('iterations', '-')!s:>6s}  err "
                          f"{_e(rec.get('error_siconos')):>8s} (own {_e(rec.get('error_own')):>8s})  "
                          f"{_t(rec.get('seconds')):>8s} s", flush=True)
            targets(info)
            data["suite"] = suite(data)
            data["loadavg_last"] = os.getloadavg()[0]
            write_atomic(out, data)
    data["complete"] = True
    data["wall_seconds"] = time.perf_counter() - t_start
    write_atomic(out, data)
    print()
    print(report(data))
    print(f"\nwrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
