"""Rank of H: contactopt's scipy route against dense SVD and SuiteSparseQR, as ratios to a Clarabel solve.

For each network (the full Fig. 8 lattice ``fig8_network()``, a 300 x 200
lattice ``fig8_network(nx=300, ny=200)`` of about 160 000 contacts, every
DEM sample of ``tests/data``, and two periodic random networks of 4000
particles, ``random_network(n=4000, dim=2|3, seed=1, boundary="periodic")``,
whose cell rows are dense) the script times, in one process:

* the reference: ``solve_static(net, formulation="feasibility",
  method="clarabel", friction=False)`` (the yardstick: the rank should cost
  no more than this solve of the same network, measured in the same run);
* for the frictionless and the frictional H (``equilibrium_matrix(net,
  friction)``), each rank method:

  - ``sparse``: :func:`contactopt.structure.rank_report` (``"sparse"``, the
    ``"auto"`` route for large H; scipy only);
  - ``svd``: dense SVD (skipped above ``--svd-limit`` entries);
  - ``spqr``: SuiteSparseQR of ``H^T`` through ``sparseqr`` (needs the system
    library; skipped when not importable);
  - ``pyspqr``: SuiteSparseQR from the ``pyspqr`` wheel (GPL), rank read from
    R's diagonal with SPQR's default tolerance ``20 (m + n) eps max_j
    ||A_:j||`` (the rank pyspqr prints is not used), its CHOLMOD statistics
    silenced at the file descriptor.

Every rank is compared with the sparse one (and with the SVD where it ran);
ratios are times divided by the Clarabel time of the same network. BLAS runs
on one thread (``OMP/OPENBLAS/MKL_NUM_THREADS=1``) as in the other
benchmarks; timings on a shared machine are noisy: ``--repeat N`` keeps the
best of N runs and records all of them with the 1-minute load average.

Results: ``benchmarks/results/rank.json`` (written atomically).

Usage::

    python benchmarks/rank.py                      # every network
    python benchmarks/rank.py --nets fig8,lammps_2d_N500 --repeat 3
    python benchmarks/rank.py --nets periodic_2d_4000,periodic_3d_4000 --methods sparse,svd \\
        --out benchmarks/results/rank_periodic.json
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import importlib.util  # noqa: E402
import json  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable  # noqa: E402
from pathlib import Path  # noqa: E402
from typing import Any  # noqa: E402

import numpy as np  # noqa: E402
import scipy.sparse as sp  # noqa: E402

RESULTS = Path(__file__).resolve().parent / "results" / "rank.json"
DATA = Path(__file__).resolve().parent.parent / "tests" / "data"
DEM = ("lammps_2d_N500", "lammps_3d_N500", "liggghts_3d_N500", "liggghts_walls_3d", "lmgc90_2d_N1000",
       "yade_3d_N500")
PERIODIC = ("periodic_2d_4000", "periodic_3d_4000")
NETS = ("fig8", "fig8_300x200", *DEM, *PERIODIC)


def network(name: str) -> Any:
    """The network called ``name`` (see :data:`NETS`)."""
    import contactopt
    from contactopt.library import fig8_network, random_network

    if name in PERIODIC:
        return random_network(n=4000, dim=2 if "2d" in name else 3, seed=1, boundary="periodic")
    if name == "fig8":
        return fig8_network()
    if name == "fig8_300x200":
        return fig8_network(nx=300, ny=200)
    return contactopt.read(str(DATA / name))


def rank_sparse(H: sp.csr_matrix) -> dict[str, Any]:
    from contactopt.structure import rank_report

    rep = rank_report(H, "sparse")
    return {"rank": rep.rank, "detail": rep.as_dict()}


def rank_svd(H: sp.csr_matrix) -> dict[str, Any]:
    from contactopt.structure import rank_report

    return {"rank": rank_report(H, "svd").rank}


def rank_spqr(H: sp.csr_matrix) -> dict[str, Any]:
    from contactopt.structure import rank_report

    return {"rank": rank_report(H, "spqr").rank}


def rank_pyspqr(H: sp.csr_matrix) -> dict[str, Any]:
    """SuiteSparseQR from the pyspqr wheel on ``A = H^T``; rank = #{|R_kk| > 20 (m + n) eps max_j ||A_:j||}."""
    import pyspqr

    from contactopt.structure import _quiet_fd

    A = sp.csc_matrix(H.T)
    tol = 20.0 * (A.shape[0] + A.shape[1]) * np.finfo(float).eps * float(sp.linalg.norm(A, axis=0).max())
    with _quiet_fd():
        R = pyspqr.qr(A)[1]
    return {"rank": int(np.sum(np.abs(R.diagonal()) > tol)), "tol": tol}


METHODS: dict[str, Callable[[sp.csr_matrix], dict[str, Any]]] = {
    "sparse": rank_sparse, "svd": rank_svd, "spqr": rank_spqr, "pyspqr": rank_pyspqr}
AVAILABLE = {"sparse": True, "svd": True, "spqr": importlib.util.find_spec("sparseqr") is not None,
             "pyspqr": importlib.util.find_spec("pyspqr") is not None}


def best_of(fn: Callable[[], Any], repeat: int) -> tuple[float, list[float], Any]:
    """Best wall time of ``repeat`` calls, all times, and the last result."""
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return min(times), times, out


def measure(name: str, repeat: int, svd_limit: float, methods: list[str]) -> list[dict[str, Any]]:
    """Records of one network: the Clarabel reference, then every rank method on both H."""
    import contactopt

    net = network(name)
    t_ref, ref_times, res = best_of(lambda: contactopt.solve_static(
        net, formulation="feasibility", method="clarabel", friction=False), repeat)
    print(f"{name}: {net.n_particles} particles, {net.n_contacts} contacts; Clarabel feasibility "
          f"{t_ref:.3g} s ({res.status.value})", flush=True)
    records = []
    for friction in (False, True):
        H = sp.csr_matrix(contactopt.equilibrium_matrix(net, friction=friction))
        ranks: dict[str, int] = {}
        for method in methods:
            rec: dict[str, Any] = {"network": name, "friction": friction, "method": method, "shape": list(H.shape),
                                   "n_contacts": net.n_contacts, "clarabel_time": t_ref,
                                   "clarabel_times": ref_times, "clarabel_status": res.status.value}
            if not AVAILABLE[method]:
                rec["skipped"] = "module not installed"
            elif method == "svd" and H.shape[0] * H.shape[1] > svd_limit:
                rec["skipped"] = f"{H.shape[0] * H.shape[1]:.3g} entries > --svd-limit {svd_limit:.3g}"
            if "skipped" in rec:
                records.append(rec)
                continue
            t, times, out = best_of(lambda: METHODS[method](H), repeat)  # noqa: B023
            ranks[method] = out["rank"]
            rec.update(out, time=t, times=times, ratio=t / t_ref, loadavg_1min=os.getloadavg()[0])
            records.append(rec)
            print(f"  friction={friction!s:5s} {method:8s} rank {out['rank']:6d} of {H.shape[0]:6d} rows "
                  f"{t:8.3g} s  x{t / t_ref:6.2f} Clarabel", flush=True)
        for rec in records:
            if rec["friction"] == friction and "rank" in rec:
                rec["agrees_with_sparse"] = rec["rank"] == ranks.get("sparse")
                if "svd" in ranks:
                    rec["agrees_with_svd"] = rec["rank"] == ranks["svd"]
    return records


def table(records: list[dict[str, Any]]) -> str:
    methods = list(dict.fromkeys(r["method"] for r in records))
    head = f"{'network':18s} {'fr':>2s} {'rows':>6s} {'clarabel s':>10s} " + " ".join(
        f"{m + ' s':>10s} {'/clar':>6s}" for m in methods) + "  rank"
    lines = [head, "-" * len(head)]
    keys = list(dict.fromkeys((r["network"], r["friction"]) for r in records))
    for net, fr in keys:
        rows = [r for r in records if r["network"] == net and r["friction"] == fr]
        by = {r["method"]: r for r in rows}
        cells = [f"{net:18s} {'y' if fr else 'n':>2s} {rows[0]['shape'][0]:6d} {rows[0]['clarabel_time']:10.3g}"]
        for m in methods:
            r = by.get(m, {})
            if "time" in r:
                mark = "" if r.get("agrees_with_sparse", True) else "!"
                cells.append(f"{r['time']:9.3g}{mark:1s} {r['ratio']:6.2f}")
            else:
                cells.append(f"{'-':>10s} {'-':>6s}")
        sparse = by.get("sparse", {})
        cells.append(f"  {sparse.get('rank', '-')}")
        lines.append(" ".join(cells))
    lines.append("! = rank differs from the sparse route's")
    return "\n".join(lines)


def write_atomic(path: Path, data: Any) -> None:
    """The results file, written atomically by contactopt's own file helper."""
    from contactopt.io._files import atomic_write

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda fh: json.dump(data, fh, indent=1, default=str))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--nets", default=",".join(NETS), help="comma-separated networks (default: all)")
    ap.add_argument("--methods", default=",".join(METHODS), help="comma-separated rank methods (default: all)")
    ap.add_argument("--repeat", type=int, default=1, help="runs per timing; the best is kept (all are recorded)")
    ap.add_argument("--svd-limit", type=float, default=5e6, help="largest H (entries) given to the dense SVD")
    ap.add_argument("--out", default=str(RESULTS), help="JSON output file")
    args = ap.parse_args(argv)
    import contactopt
    from contactopt.library import fig8_network

    # warm-up: solver imports, numba caches
    contactopt.solve_static(fig8_network(nx=6, ny=6), formulation="feasibility", method="clarabel", friction=False)
    methods = [m for m in args.methods.split(",") if m]
    records: list[dict[str, Any]] = []
    for name in [n for n in args.nets.split(",") if n]:
        records += measure(name, args.repeat, args.svd_limit, methods)
    print()
    print(table(records))
    write_atomic(Path(args.out), {"created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                                  "repeat": args.repeat, "svd_limit": args.svd_limit, "records": records})
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
