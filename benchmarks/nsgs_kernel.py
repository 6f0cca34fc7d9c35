"""NSGS kernel benchmark: contactopt's 3D nsgs against Siconos's sparse fc3d NSGS, per contact-sweep.

Problems
--------
Every 3D ``*.hdf5`` of the folders given (default: ``/tmp/kernel_steps`` and
``/tmp/kernel_steps_1000``, the dumped steps of two 3D cylinder
contact-dynamics runs, see below; then ``../shared/data/fclib`` beside the
repository and ``tests/data/fclib``); files equal by sha256 are listed once,
in the first folder holding one (:func:`cd_fclib.discover`); files with fewer
than ``--min-contacts`` contacts are skipped.

The step sets are made once by::

    python -c "from contactopt.md.protocols import UniaxialCompression, generate; \\
        generate(UniaxialCompression(n=300, max_steps=5000), 0, engine='cd', \\
        dump_steps='/tmp/kernel_steps', dump_every=50)"
    python -c "from contactopt.md.protocols import UniaxialCompression, generate; \\
        generate(UniaxialCompression(n=1000, max_steps=3000), 0, engine='cd', \\
        dump_steps='/tmp/kernel_steps_1000', dump_every=100)"

(100 steps of 1 to 167 contacts; 29 steps of 7 to 255 contacts.)

Timing
------
Both from r = 0 to the Siconos-scaled error 1e-8, in the same run, problem
after problem: contactopt by :func:`cd_fclib.run_contactopt` (``method="nsgs"``,
``result.solve_time``, i.e. the whole of ``nsgs.solve`` with its set-up; the
kernels compiled by a warm-up solve before), Siconos by
:func:`cd_fclib.run_siconos` (``SICONOS_FRICTION_3D_NSGS``, the time of the
``fc3d_driver`` call in a subprocess), each the best of up to ``--repeat``
runs (the driver's cap: 3 below 2 s). Reported per problem: contacts, sweeps
of each, seconds, ``ratio = contactopt / Siconos`` and the ns per
contact-sweep ``seconds / (contacts * sweeps)`` of each; per folder and over
all: the ratio of the total times. Both errors are recomputed by
:meth:`ContactProblem.error`.

Usage::

    python benchmarks/nsgs_kernel.py                       # the default folders
    python benchmarks/nsgs_kernel.py DIR [DIR ...] --out results.json
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import cd_fclib  # noqa: E402

RESULTS = HERE / "results" / "nsgs_kernel.json"
DEFAULT_DIRS = (Path("/tmp/kernel_steps"), Path("/tmp/kernel_steps_1000"), cd_fclib.SHARED_DATA, cd_fclib.TEST_DATA)
MAX_ITER = 20000


def ns_per_contact_sweep(seconds: float, contacts: int, sweeps: int) -> float | None:
    """Nanoseconds per contact visit, ``seconds / (contacts * sweeps)``."""
    return 1e9 * seconds / (contacts * sweeps) if contacts and sweeps else None


def totals(rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Total seconds and contact-sweeps of both solvers over ``rows`` (those both timed), and their ratio."""
    both = [r for r in rows if r.get("contactopt_s") is not None and r.get("siconos_s") is not None]
    t_co = sum(r["contactopt_s"] for r in both)
    t_si = sum(r["siconos_s"] for r in both)
    cs_co = sum(r["contacts"] * r["contactopt_sweeps"] for r in both)
    cs_si = sum(r["contacts"] * r["siconos_sweeps"] for r in both)
    return {"problems": len(both), "contactopt_s": t_co, "siconos_s": t_si,
            "ratio": t_co / t_si if t_si > 0 else None, "speedup": t_si / t_co if t_co > 0 else None,
            "contactopt_ns_per_contact_sweep": 1e9 * t_co / cs_co if cs_co else None,
            "siconos_ns_per_contact_sweep": 1e9 * t_si / cs_si if cs_si else None,
            "all_errors_met": all(r["contactopt_error"] <= max(cd_fclib.TOL, r["siconos_error"]) for r in both),
            "errors_not_met": [{"file": r["file"], "contactopt_error": r["contactopt_error"],
                                "siconos_error": r["siconos_error"], "contactopt_status": r["contactopt_status"],
                                "siconos_status": r["siconos_status"]}
                               for r in both if not r["contactopt_error"] <= max(cd_fclib.TOL, r["siconos_error"])]}


def run(dirs: list[Path], repeat: int, min_contacts: int, budget: float) -> dict[str, Any]:
    """Time both solvers on every 3D file of ``dirs`` (module docstring)."""
    import contactopt as co

    have, why = cd_fclib.siconos_available()
    out: dict[str, Any] = {"created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                           "python": sys.version.split()[0], "loadavg_start": os.getloadavg()[0],
                           "siconos": why, "tol": cd_fclib.TOL, "repeat": repeat, "folders": {}}
    warm = None
    with tempfile.TemporaryDirectory(prefix="nsgs_kernel_") as tmpdir:
        tmp = Path(tmpdir)
        driver = tmp / "driver.py"
        driver.write_text(cd_fclib.DRIVER)
        entries = cd_fclib.discover(dirs)  # files equal by sha256 once, in the first folder holding one
        for d in dirs:
            rows: list[dict[str, Any]] = []
            for entry in (e for e in entries if Path(e["path"]).parent == d):
                try:
                    prob = co.read_fclib(entry["path"])
                except Exception as exc:  # noqa: BLE001 - a file the reader refuses is recorded
                    rows.append({"file": entry["file"], "skipped": f"{type(exc).__name__}: {str(exc)[:200]}"})
                    continue
                if prob.m != 3 or prob.n_contacts < min_contacts:
                    continue
                if warm is None:  # compile the kernels outside any timing
                    warm = co.solve_contact(prob, method="nsgs", tol=cd_fclib.TOL, max_iter=5)
                c = cd_fclib.run_contactopt(prob, "nsgs", MAX_ITER, repeat)
                s = (cd_fclib.run_siconos(prob, "NSGS", MAX_ITER, repeat, budget, tmp, driver) if have else {})
                nc = prob.n_contacts
                row = {"file": entry["file"], "contacts": nc,
                       "contactopt_sweeps": c.get("iterations"), "contactopt_s": c.get("seconds"),
                       "contactopt_times": c.get("times"), "contactopt_error": c.get("error_siconos"),
                       "contactopt_status": c.get("status"),
                       "siconos_sweeps": s.get("iterations"), "siconos_s": s.get("seconds"),
                       "siconos_times": s.get("times"), "siconos_error": s.get("error_siconos"),
                       "siconos_status": s.get("status")}
                row["ratio"] = (row["contactopt_s"] / row["siconos_s"]
                                if row["contactopt_s"] and row["siconos_s"] else None)
                row["contactopt_ns_per_contact_sweep"] = ns_per_contact_sweep(row["contactopt_s"] or 0.0, nc,
                                                                              row["contactopt_sweeps"] or 0)
                row["siconos_ns_per_contact_sweep"] = ns_per_contact_sweep(row["siconos_s"] or 0.0, nc,
                                                                           row["siconos_sweeps"] or 0)
                rows.append(row)
                print(f"  {entry['file']}: {nc} contacts, sweeps {row['contactopt_sweeps']} / {row['siconos_sweeps']}"
                      f", {row['contactopt_s'] or float('nan'):.4g} s / {row['siconos_s'] or float('nan'):.4g} s"
                      f", ratio {row['ratio'] or float('nan'):.3f}, ns/contact-sweep "
                      f"{row['contactopt_ns_per_contact_sweep'] or float('nan'):.0f} / "
                      f"{row['siconos_ns_per_contact_sweep'] or float('nan'):.0f}", flush=True)
            if rows:
                out["folders"][str(d)] = {"rows": rows, "total": totals([r for r in rows if "skipped" not in r])}
                print(f"{d}: {json.dumps(out['folders'][str(d)]['total'], default=float)}", flush=True)
    every = [r for f in out["folders"].values() for r in f["rows"] if "skipped" not in r]
    out["total"] = totals(every)
    out["loadavg_end"] = os.getloadavg()[0]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("dirs", nargs="*", type=Path, help="folders of FCLIB files (default: the step set and FCLIB data)")
    ap.add_argument("--repeat", type=int, default=3, help="most runs of a timing (the best is kept)")
    ap.add_argument("--min-contacts", type=int, default=1, help="skip problems with fewer contacts")
    ap.add_argument("--budget", type=float, default=600.0, help="seconds before a Siconos run is killed")
    ap.add_argument("--out", default=str(RESULTS))
    args = ap.parse_args(argv)
    dirs = list(args.dirs) or [d for d in DEFAULT_DIRS if d.is_dir()]
    data = run(dirs, args.repeat, args.min_contacts, args.budget)
    print(json.dumps(data["total"], indent=1, default=float))
    from contactopt.io._files import atomic_write

    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out, lambda fh: fh.write(json.dumps(data, indent=1, default=float)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
