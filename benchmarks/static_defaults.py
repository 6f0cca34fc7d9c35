"""Default method per static formulation, measured: every method on every benchmark problem at tol=1e-6.

The rule (issue 10, item 3): for each formulation, at the default
``tol=1e-6``, the default method is the one with the least total time over
the benchmark set among the methods that reach the tolerance on all of its
problems.

Benchmark set
-------------
* the full Fig. 8 network (``contactopt.library.fig8_network()``, 150 x 100
  disks), frictionless only (its mu is 0);
* every DEM sample of ``tests/data`` (the samples of
  ``benchmarks/static_dem.py``), read by :func:`contactopt.read` as it is,
  frictionless (``friction=False``) and frictional (``friction=True``, the
  file's mu).

Formulations ``nnls``, ``feasibility``, ``min_norm``, ``min_compliance``
(``options={"stiffness": k_n, "tangential_stiffness": k_t}`` with the
sample's ``kn`` / ``kt`` from ``params.json``, YADE's ``kn_mean_pair`` and
``ks_over_kn``; 1.0 where the file gives none: Fig. 8 and the rigid LMGC90
sample) and ``nearest`` (the network's own forces; not on Fig. 8, which has
none). Methods ``transfer``, ``transfer_accel``, ``clarabel``, ``osqp``,
``highs``, ``cvxpy``, ``scipy_nnls``: a method that does not take a
formulation or problem makes :func:`contactopt.solve_static` raise
OptionError, recorded as ``unsupported``; ``scipy_nnls`` (dense H) is not run
above :data:`DENSE_MAX_CONTACTS` contacts or :data:`DENSE_MAX_ENTRIES`
entries of H (``too large``). Friction and method are always passed
explicitly.

Verdict
-------
"Reaches the tolerance" means the right verdict verified by contactopt:
status ``solved`` (contactopt's own residual and cone violation <= tol) where
a static solution exists, ``infeasible`` (a verified mechanism) where none
exists. The reference verdict of each problem is Clarabel's feasibility solve
at ``tol=1e-8``: ``solved`` or ``infeasible`` as it says; a 1e-8 result that
is ``inaccurate`` with residual and cone violation <= tol / 10 (Clarabel's
``AlmostSolved`` on 3D cones, cone violation ~7e-8) counts as ``solved``.
Any other status (``inaccurate``, ``max_iter``, ``numerical_error``,
``timeout``, ``error``) or the wrong verdict fails the problem.

Timing
------
Each solve runs in a child forked from the driver (numba kernels compiled and
solver modules imported by a warm-up on small networks before any fork, one
BLAS/OpenMP thread): the time is the wall time of ``solve_static`` (problem
build + solve + contactopt's checks), and a child still running after the
budget (``--budget``, default 180 s) is killed and recorded as ``timeout``
(a failure). The budget exceeds the chosen default's total time over the
whole set (checked and printed), so a run cut at the budget could not have
been the default. The iterating methods are also capped by ``--max-iter``
(default 20 000 sweeps, as ``static_dem.py``; a capped run fails). A run
that reaches the verdict is repeated and the least time kept (3 runs below
2 s, 2 below 30 s; ``--repeat`` caps this). When the two fastest eligible
methods of a formulation are within :data:`CONFIRM_RATIO` of each other, both
and the Clarabel feasibility reference are re-timed, alternating, on the
problems over 1 s (:func:`confirm`; ``--confirm-only`` does it on an existing
results file). Every time is also given as a ratio to Clarabel's feasibility
time (tol 1e-6) on the same problem in the same run.

Member of the admissible set
----------------------------
For ``nnls`` and ``feasibility`` (and Clarabel ``feasibility`` at 1e-8 and ``min_norm``, for comparison)
on ``fig8_network(nx=60, ny=40, removal=0.1, seed=1)``, frictionless, each
method's forces at tol=1e-6: the fraction of contacts with zero force
(``r_n <= 1e-9 <N>``, <N> the mean normal force over all contacts) and the
exponential tail ``beta`` (:func:`contactopt.fit_exponential_tail` of
:func:`contactopt.force_sample`, x > 1, bootstrap standard error).

Results: ``benchmarks/results/static_defaults.json`` (written atomically
after every problem, so an interrupted run keeps what it measured).

Usage::

    python benchmarks/static_defaults.py                 # full set, tens of minutes
    python benchmarks/static_defaults.py --quick         # small Fig. 8 + two samples, to check the script
    python benchmarks/static_defaults.py --report benchmarks/results/static_defaults.json   # tables only
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import os
import sys
import tempfile
import time
import traceback
from pathlib import Path
from typing import Any

from dem_samples import DATA, SAMPLES

RESULTS = Path(__file__).resolve().parent / "results" / "static_defaults.json"
QUICK_SAMPLES = ("lammps_2d_N500", "yade_vtk_3d")
FORMULATIONS = ("nnls", "feasibility", "min_norm", "min_compliance", "nearest")
METHODS = ("transfer", "transfer_accel", "clarabel", "osqp", "highs", "cvxpy", "scipy_nnls")
ITERATIVE = {"transfer", "transfer_accel"}
TOL = 1e-6
REF_TOL = 1e-8
DENSE_MAX_CONTACTS = 2000
"""scipy_nnls is not run above this many contacts (the library's own limit: dense active set)."""
DENSE_MAX_ENTRIES = 4_000_000
"""... nor above this many entries of the dense H (n_dof x n_contacts)."""
ZERO = 1e-9
"""A contact carries no force when r_n <= ZERO <N>."""
REACHED = {"solved", "infeasible"}
CONFIRM_RATIO = 1.5
"""Two eligible methods whose totals are closer than this are re-timed (:func:`confirm`)."""
CONFIRM_MIN_SECONDS = 1.0
CONFIRM_ROUNDS = 3


# ------------------------------------------------------------------ problems
def stiffness(name: str) -> tuple[float, float | None, str]:
    """k_n, k_t and where they came from, for a sample of :data:`SAMPLES` (1.0 when the files give none)."""
    path = DATA / SAMPLES[name] / "params.json" if name in SAMPLES else None
    if path is not None and path.is_file():
        params = json.loads(path.read_text())
        if "kn" in params:
            return float(params["kn"]), (float(params["kt"]) if "kt" in params else None), "params.json kn, kt"
        if "kn_mean_pair" in params:
            kn = float(params["kn_mean_pair"])
            kt = kn * float(params["ks_over_kn"]) if "ks_over_kn" in params else None
            return kn, kt, "params.json kn_mean_pair, ks_over_kn"
    return 1.0, None, "none in the files: 1.0"


def load(name: str, quick: bool) -> Any:
    """The network of a problem name ('fig8' or a sample)."""
    import contactopt as co
    from contactopt.library import fig8_network

    if name == "fig8":
        return fig8_network(nx=30, ny=20) if quick else fig8_network()
    return co.read(DATA / SAMPLES[name])


def problems(samples: list[str], fig8: bool) -> list[tuple[str, bool]]:
    """(network name, friction) of the benchmark set: Fig. 8 frictionless only."""
    out = [("fig8", False)] if fig8 else []
    for s in samples:
        out += [(s, False), (s, True)]
    return out


# ------------------------------------------------------------------ one timed solve
def _solve_child(conn: Any, net: Any, formulation: str, method: str, friction: bool, tol: float,
                 max_iter: int | None, options: dict[str, Any]) -> None:
    """Run in a forked child: one ``solve_static``, its figures sent back through ``conn``."""
    import contactopt as co
    from contactopt.errors import OptionError

    out: dict[str, Any]
    try:
        t0 = time.perf_counter()
        res = co.solve_static(net, formulation, method=method, friction=friction, tol=tol, max_iter=max_iter,
                              options=options)
        t = time.perf_counter() - t0
        out = {"status": res.status.value, "seconds": t, "build_seconds": res.build_time,
               "iterations": int(res.iterations), "residual": float(res.equilibrium_residual()),
               "cone_violation": float(res.cone_violation()), "message": res.message[:300]}
        if res.mechanism is not None:
            out["mechanism_particles"] = int(res.mechanism.moving_particles.size)
        if formulation in ("nnls", "feasibility") and not friction:
            out["r_n"] = [float(x) for x in res.r[:, 0]]
    except OptionError as exc:
        out = {"status": "unsupported", "message": str(exc)[:300]}
    except Exception as exc:  # noqa: BLE001 - a crashing backend is a result of the benchmark
        out = {"status": "error", "message": f"{type(exc).__name__}: {exc}"[:300],
               "traceback": traceback.format_exc()[-1500:]}
    conn.send(out)
    conn.close()


def timed(net: Any, formulation: str, method: str, friction: bool, tol: float, max_iter: int | None,
          options: dict[str, Any], budget: float) -> dict[str, Any]:
    """One solve in a forked child, killed after ``budget`` seconds (status ``timeout``)."""
    ctx = mp.get_context("fork")
    recv, send = ctx.Pipe(duplex=False)
    proc = ctx.Process(target=_solve_child, args=(send, net, formulation, method, friction, tol, max_iter, options))
    t0 = time.perf_counter()
    proc.start()
    send.close()
    out: dict[str, Any]
    if recv.poll(budget):
        try:
            out = recv.recv()
        except EOFError:
            out = {"status": "error", "message": f"worker died (exit code {proc.exitcode})"}
    else:
        out = {"status": "timeout", "message": f"killed after the {budget:g} s budget",
               "seconds": time.perf_counter() - t0}
    proc.join(5)
    if proc.is_alive():
        proc.kill()
        proc.join()
    recv.close()
    return out


def repeats(seconds: float, scale: int) -> int:
    """Extra runs of a solve that reached the verdict: 3 runs in all below 2 s, 2 below 30 s."""
    n = 3 if seconds < 2.0 else 2 if seconds < 30.0 else 1
    return max(1, min(n, scale)) - 1


# ------------------------------------------------------------------ reference verdict
def verdict(rec: dict[str, Any], tol: float) -> str:
    """The reference verdict of a Clarabel 1e-8 record (module docstring)."""
    st = rec.get("status")
    if st in REACHED:
        return str(st)
    if st == "inaccurate" and rec.get("residual", math.inf) <= tol / 10 and rec.get("cone_violation",
                                                                                     math.inf) <= tol / 10:
        return "solved"
    return "unknown"


# ------------------------------------------------------------------ driver
def run_problem(name: str, friction: bool, args: argparse.Namespace, methods: list[str],
                formulations: list[str]) -> dict[str, Any]:
    """Reference verdict, then every (formulation, method) of one problem."""
    net = load(name, args.quick)
    kn, kt, ksrc = stiffness(name)
    info: dict[str, Any] = {"problem": name, "friction": friction, "dim": int(net.dim),
                            "n_particles": int(net.n_particles), "n_contacts": int(net.n_contacts),
                            "stiffness": kn, "tangential_stiffness": kt, "stiffness_source": ksrc,
                            "has_forces": net.forces is not None}
    tag = f"{name}/{'mu' if friction else 'mu0'}"
    ref = timed(net, "feasibility", "clarabel", friction, REF_TOL, None, {}, args.budget)
    ref.pop("r_n", None)
    ref_nnls = timed(net, "nnls", "clarabel", friction, REF_TOL, None, {}, args.budget)
    ref_nnls.pop("r_n", None)
    info["reference"] = {"feasibility": ref, "nnls": ref_nnls}
    info["verdict"] = verdict(ref, TOL)
    v2 = verdict(ref_nnls, TOL)
    if v2 != info["verdict"]:
        print(f"  WARNING {tag}: Clarabel 1e-8 feasibility says {info['verdict']}, nnls says {v2}", flush=True)
    print(f"{tag}: {net.n_contacts} contacts, dim {net.dim}; reference verdict (Clarabel feasibility, tol "
          f"{REF_TOL:g}): {info['verdict']} [{ref.get('status')}, residual {_fmt(ref.get('residual'))}, cone "
          f"{_fmt(ref.get('cone_violation'))}, {_fmt(ref.get('seconds'))} s]", flush=True)
    dof = 0
    if "scipy_nnls" in methods:
        import contactopt as co

        dof = int(co.equilibrium_matrix(net, friction=friction).shape[0])
    recs: list[dict[str, Any]] = []
    for form in formulations:
        for method in methods:
            rec: dict[str, Any] = {"problem": name, "friction": friction, "formulation": form, "method": method}
            recs.append(rec)
            if form == "nearest" and net.forces is None:
                rec.update(status="n/a", message="the network carries no forces (no reference for 'nearest')")
                continue
            if method == "scipy_nnls" and form == "nnls" and not friction and (
                    net.n_contacts > DENSE_MAX_CONTACTS or dof * net.n_contacts > DENSE_MAX_ENTRIES):
                rec.update(status="too large", message=f"{net.n_contacts} contacts, {dof} DOFs: dense H not tried "
                           f"above {DENSE_MAX_CONTACTS} contacts or {DENSE_MAX_ENTRIES:.0e} entries")
                print(f"  {tag:24s} {form:14s} {method:15s} too large", flush=True)
                continue
            opts: dict[str, Any] = {}
            if form == "min_compliance":
                opts["stiffness"] = kn
                if kt is not None and friction:
                    opts["tangential_stiffness"] = kt
            cap = args.max_iter if method in ITERATIVE else None
            out = timed(net, form, method, friction, TOL, cap, opts, args.budget)
            r_n = out.pop("r_n", None)
            rec.update(out)
            rec["options"] = opts
            rec["max_iter"] = cap
            rec["reached"] = out["status"] in REACHED and out["status"] == info["verdict"]
            if rec["reached"]:
                times = [out["seconds"]]
                for _ in range(repeats(out["seconds"], args.repeat)):
                    again = timed(net, form, method, friction, TOL, cap, opts, args.budget)
                    if again.get("status") == out["status"] and "seconds" in again:
                        times.append(again["seconds"])
                rec["times"] = times
                rec["seconds"] = min(times)
            if r_n is not None and name == "fig8":
                rec["zero_fraction"] = zero_fraction(r_n)
            if out["status"] == "unsupported":
                print(f"  {tag:24s} {form:14s} {method:15s} unsupported", flush=True)
                continue
            print(f"  {tag:24s} {form:14s} {method:15s} {out['status']:15s} {'ok ' if rec['reached'] else 'FAIL'} "
                  f"{_fmt(rec.get('seconds')):>8s} s  it {_fmt(out.get('iterations')):>6s}  resid "
                  f"{_fmt(out.get('residual')):>8s}  cone {_fmt(out.get('cone_violation')):>8s}", flush=True)
    info["records"] = recs
    ratios(info)
    return info


def zero_fraction(r_n: list[float]) -> float:
    import numpy as np

    x = np.asarray(r_n, dtype=float)
    mean = float(np.mean(x))
    return float(np.mean(x <= ZERO * mean))


def member_of_set(args: argparse.Namespace, methods: list[str]) -> list[dict[str, Any]]:
    """Zero-force fraction and tail beta of each method's forces on the 60 x 40 Fig. 8 network."""
    import numpy as np

    import contactopt as co
    from contactopt.errors import OptionError
    from contactopt.library import fig8_network

    net = fig8_network(nx=60, ny=40, removal=0.1, seed=1)
    rows: list[dict[str, Any]] = []
    runs = ([(f, m, TOL) for f in ("nnls", "feasibility") for m in methods]
            + [("feasibility", "clarabel", REF_TOL), ("min_norm", "clarabel", TOL)])
    print(f"member of the admissible set: fig8_network(nx=60, ny=40, removal=0.1, seed=1), {net.n_contacts} contacts, "
          f"frictionless, tol {TOL:g}", flush=True)
    for form, method, tol in runs:
        if method not in methods:
            continue
        row: dict[str, Any] = {"formulation": form, "method": method, "tol": tol}
        cap = args.max_iter if method in ITERATIVE else None
        try:
            t0 = time.perf_counter()
            res = co.solve_static(net, form, method=method, friction=False, tol=tol, max_iter=cap)
            row["seconds"] = time.perf_counter() - t0
        except OptionError:
            continue
        r_n = res.r[:, 0]
        row.update(status=res.status.value, residual=float(res.equilibrium_residual()),
                   iterations=int(res.iterations), zero_fraction=zero_fraction([float(x) for x in r_n]),
                   mean_force=float(np.mean(r_n)))
        try:
            fit = co.fit_exponential_tail(co.force_sample(net, res.r))
            row.update(beta=float(fit.params["beta"]), beta_stderr=float(fit.stderr["beta"]),
                       fit_range=list(fit.fit_range), n_tail=int(fit.n_used))
        except Exception as exc:  # noqa: BLE001 - an undefined fit is reported, not fatal
            row["beta_error"] = str(exc)[:200]
        rows.append(row)
        print(f"  {form:12s} {method:15s} {tol:5.0e} {row['status']:10s} resid {_fmt(row['residual']):>8s}  zero "
              f"{100 * row['zero_fraction']:5.1f} %  beta {_fmt(row.get('beta'))} +- {_fmt(row.get('beta_stderr'))}"
              f"  ({_fmt(row['seconds'])} s)", flush=True)
    return rows


# ------------------------------------------------------------------ the rule
def apply_rule(data: dict[str, Any]) -> dict[str, Any]:
    """Per formulation: eligible methods with total time and max ratio, the default, why the others are out."""
    records = [r for p in data["problems"] for r in p["records"]]
    out: dict[str, Any] = {}
    for form in FORMULATIONS:
        rows = [r for r in records if r["formulation"] == form and r.get("status") != "n/a"]
        if not rows:
            continue
        keys = sorted({(r["problem"], r["friction"]) for r in rows})
        table: dict[str, Any] = {}
        for method in METHODS:
            mine = [r for r in rows if r["method"] == method]
            if not mine:
                continue
            reached = [r for r in mine if r.get("reached")]
            failed = [r for r in mine if not r.get("reached")]
            ratios = [r["ratio_to_clarabel_feasibility"] for r in reached if r.get("ratio_to_clarabel_feasibility")]
            entry: dict[str, Any] = {
                "problems": len(keys), "reached": len(reached),
                "total_seconds": sum(r["seconds"] for r in reached) if not failed else None,
                "seconds_where_reached": sum(r["seconds"] for r in reached),
                "max_ratio": max(ratios) if ratios else None,
                "failed": [f"{r['problem']}/{'mu' if r['friction'] else 'mu0'}: {r.get('status')}" for r in failed],
            }
            table[method] = entry
        eligible = {m: e for m, e in table.items() if e["total_seconds"] is not None and e["reached"] == len(keys)}
        chosen = min(eligible, key=lambda m: eligible[m]["total_seconds"]) if eligible else None
        out[form] = {"default": chosen, "methods": table, "problems": [f"{p}/{'mu' if f else 'mu0'}" for p, f in keys]}
    return out


def ratios(info: dict[str, Any]) -> None:
    """Each record's time over Clarabel's feasibility time on the same problem (records that reached only)."""
    recs = info["records"]
    base = next((r.get("seconds") for r in recs if r["formulation"] == "feasibility" and r["method"] == "clarabel"
                 and r.get("reached")), None)
    info["clarabel_feasibility_seconds"] = base
    for r in recs:
        r["ratio_to_clarabel_feasibility"] = (r["seconds"] / base if base and r.get("reached") and r.get("seconds")
                                              else None)


def confirm(data: dict[str, Any], args: argparse.Namespace, out: Path) -> None:
    """Re-time the two fastest eligible methods of a formulation when their totals are within CONFIRM_RATIO.

    On every problem where either took more than CONFIRM_MIN_SECONDS, both (and the ratios' reference,
    Clarabel feasibility) are run CONFIRM_ROUNDS more times, alternating, and the least time of all runs is
    kept (shorter solves already are the least of 3).
    """
    nets: dict[str, Any] = {}
    done: list[dict[str, Any]] = data.setdefault("confirmed", [])
    for form, r in apply_rule(data).items():
        elig = sorted((m for m, e in r["methods"].items() if e["total_seconds"] is not None),
                      key=lambda m: r["methods"][m]["total_seconds"])
        if len(elig) < 2:
            continue
        a, b = elig[:2]
        ta, tb = r["methods"][a]["total_seconds"], r["methods"][b]["total_seconds"]
        if tb / ta >= CONFIRM_RATIO:
            continue
        print(f"confirm {form}: {a} {ta:.2f} s vs {b} {tb:.2f} s (within {CONFIRM_RATIO:g}x): re-timing", flush=True)
        for info in data["problems"]:
            pair = [x for x in info["records"] if x["formulation"] == form and x["method"] in (a, b)]
            if len(pair) < 2 or max(x.get("seconds") or 0.0 for x in pair) <= CONFIRM_MIN_SECONDS:
                continue
            ref = [x for x in info["records"] if x["formulation"] == "feasibility" and x["method"] == "clarabel"
                   and x.get("reached") and x not in pair]  # the ratios' reference, re-timed in the same rounds
            if info["problem"] not in nets:
                nets[info["problem"]] = load(info["problem"], bool(data.get("quick")))
            net = nets[info["problem"]]
            for _ in range(CONFIRM_ROUNDS):
                for x in pair + ref:
                    again = timed(net, form, x["method"], x["friction"], TOL, x.get("max_iter"), x.get("options") or {},
                                  args.budget)
                    if again.get("status") == x["status"] and "seconds" in again:
                        x.setdefault("times", [x["seconds"]]).append(again["seconds"])
                        x["seconds"] = min(x["times"])
            ratios(info)
            tag = f"{info['problem']}/{'mu' if info['friction'] else 'mu0'}"
            print("  " + "  ".join(f"{tag} {form} {x['method']}: {_fmt(x['seconds'])} s of {len(x['times'])} runs"
                                   for x in pair), flush=True)
        r2 = apply_rule(data)[form]["methods"]
        done.append({"formulation": form, "methods": [a, b], "before": [ta, tb],
                     "after": [r2[a]["total_seconds"], r2[b]["total_seconds"]]})
        data["rule"] = apply_rule(data)
        write_atomic(out, data)


def _fmt(x: Any) -> str:
    return "-" if x is None else (f"{x:.3g}" if isinstance(x, float) else str(x))


def _why(entry: dict[str, Any]) -> str:
    fails = entry["failed"]
    kinds: dict[str, int] = {}
    for f in fails:
        kinds[f.split(": ")[-1]] = kinds.get(f.split(": ")[-1], 0) + 1
    return ", ".join(f"{k} on {n}" for k, n in sorted(kinds.items()))


def report(data: dict[str, Any]) -> str:
    rule = apply_rule(data)
    lines: list[str] = []
    budget = data.get("budget_s")
    for form, r in rule.items():
        lines.append(f"\n{form}: default {r['default']} ({len(r['problems'])} problems)")
        for method, e in sorted(r["methods"].items(),
                                key=lambda kv: (kv[1]["total_seconds"] is None, kv[1]["total_seconds"] or 0.0)):
            if e["total_seconds"] is not None:
                lines.append(f"  {method:15s} eligible  total {e['total_seconds']:8.2f} s  max ratio "
                             f"{_fmt(e['max_ratio'])}")
            elif e["reached"] == 0 and all(f.endswith("unsupported") for f in e["failed"]):
                lines.append(f"  {method:15s} out: does not take '{form}'")
            else:
                lines.append(f"  {method:15s} out: reached {e['reached']}/{e['problems']}; {_why(e)}"
                             f"  (time where reached {e['seconds_where_reached']:.2f} s)")
        d = r["default"]
        if d and budget:
            tot = r["methods"][d]["total_seconds"]
            lines.append(f"  budget {budget:g} s per solve {'>' if budget > tot else '<='} the default's total "
                         f"{tot:.2f} s" + ("" if budget > tot else "  (a timed-out method might have won)"))
    lines.append("\nmarkdown (total time s / problems reached / max ratio to Clarabel feasibility):")
    lines.append("| formulation | method | total time (s) | reached | max ratio | out because |")
    lines.append("|---|---|---|---|---|---|")
    for form, r in rule.items():
        for method, e in r["methods"].items():
            if e["reached"] == 0 and all(f.endswith("unsupported") for f in e["failed"]):
                continue
            name = f"**{method}**" if method == r["default"] else method
            tot = f"{e['total_seconds']:.2f}" if e["total_seconds"] is not None else (
                f"({e['seconds_where_reached']:.2f})")
            lines.append(f"| {form} | {name} | {tot} | {e['reached']}/{e['problems']} | {_fmt(e['max_ratio'])} | "
                         f"{_why(e) or '-'} |")
    mos = data.get("member_of_set") or []
    if mos:
        lines.append("\nmember of the admissible set (fig8 60 x 40, frictionless):")
        lines.append("| formulation | method | tol | status | zero-force contacts | beta (x > 1) |")
        lines.append("|---|---|---|---|---|---|")
        for m in mos:
            beta = f"{m['beta']:.2f} +- {m['beta_stderr']:.2f}" if "beta" in m else "-"
            lines.append(f"| {m['formulation']} | {m['method']} | {m.get('tol', TOL):g} | {m['status']} | {100 * m['zero_fraction']:.1f} % | "
                         f"{beta} |")
    return "\n".join(lines)


def write_atomic(path: Path, data: Any) -> None:
    """The results file, written atomically by contactopt's own file helper."""
    from contactopt.io._files import atomic_write

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda fh: json.dump(data, fh, indent=1, default=str))


def warm_up(methods: list[str]) -> None:
    """Numba kernels and solver imports, in the driver before any fork."""
    import contactopt as co
    from contactopt.errors import OptionError
    from contactopt.library import fig8_network, random_network

    nets = [(fig8_network(nx=6, ny=6), False),
            (random_network(n=12, dim=2, seed=0, mu=0.5, load="consistent", friction_load=True), True),
            (random_network(n=12, dim=3, seed=0, mu=0.5, load="consistent", friction_load=True), True),
            (random_network(n=12, dim=3, seed=0, mu=0.5, load="consistent", friction_load=True), False)]
    for net, fr in nets:
        for method in methods:
            for form in FORMULATIONS[:4]:
                try:
                    co.solve_static(net, form, method=method, friction=fr, tol=1e-3, max_iter=50 if method in
                                    ITERATIVE else None, options={"stiffness": 1.0} if form == "min_compliance" else None)
                except OptionError:
                    pass


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help=f"30 x 20 Fig. 8 and {', '.join(QUICK_SAMPLES)}, 2000 sweeps, 30 s budget (a check)")
    ap.add_argument("--samples", default=None, help=f"comma-separated, of {', '.join(SAMPLES)}")
    ap.add_argument("--no-fig8", action="store_true", help="leave out the Fig. 8 network")
    ap.add_argument("--no-member", action="store_true", help="leave out the member-of-set measurement")
    ap.add_argument("--methods", default=",".join(METHODS), help="comma-separated")
    ap.add_argument("--formulations", default=",".join(FORMULATIONS), help="comma-separated")
    ap.add_argument("--max-iter", type=int, default=None, help="sweep cap of the transfer methods (default 20000)")
    ap.add_argument("--budget", type=float, default=None, help="wall-clock budget per solve, s (default 180)")
    ap.add_argument("--repeat", type=int, default=3, help="most runs of a timing that reached (1 = no repeat)")
    ap.add_argument("--out", default=None, help="JSON output file")
    ap.add_argument("--report", default=None, help="print the tables of a results file and exit")
    ap.add_argument("--confirm-only", action="store_true",
                    help="only re-time close pairs (see confirm) of the results in --out, updating it")
    ap.add_argument("--member-only", action="store_true",
                    help="measure only the member of the admissible set, replacing it in --out")
    args = ap.parse_args(argv)
    if args.report:
        print(report(json.loads(Path(args.report).read_text())))
        return 0
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMBA_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    args.max_iter = args.max_iter or (2000 if args.quick else 20000)
    args.budget = args.budget or (30.0 if args.quick else 180.0)
    out = Path(args.out) if args.out else (Path(tempfile.gettempdir()) / "static_defaults_quick.json" if args.quick
                                           else RESULTS)
    samples = [s for s in (args.samples.split(",") if args.samples else
                           (QUICK_SAMPLES if args.quick else SAMPLES)) if s]
    methods = [m for m in args.methods.split(",") if m]
    formulations = [f for f in args.formulations.split(",") if f]
    for bad, known, what in ((samples, SAMPLES, "sample"), (methods, METHODS, "method"),
                             (formulations, FORMULATIONS, "formulation")):
        unknown = sorted(set(bad) - set(known))
        if unknown:
            ap.error(f"unknown {what}(s) {unknown}; known: {', '.join(known)}")
    t_start = time.perf_counter()
    warm_up(methods)
    data: dict[str, Any] = {
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "python": sys.version.split()[0],
        "quick": args.quick, "tol": TOL, "reference_tol": REF_TOL, "max_iter": args.max_iter,
        "budget_s": args.budget, "dense_max_contacts": DENSE_MAX_CONTACTS, "dense_max_entries": DENSE_MAX_ENTRIES,
        "loadavg_start": os.getloadavg()[0], "member_of_set": [], "problems": [], "complete": False,
    }
    if args.member_only:
        old = json.loads(out.read_text()) if out.is_file() else data
        old["member_of_set"] = member_of_set(args, methods)
        old["member_of_set_created"] = time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
        write_atomic(out, old)
        print(report(old))
        return 0
    if args.confirm_only:
        old = json.loads(out.read_text())
        confirm(old, args, out)
        print(report(old))
        return 0
    if not args.no_member:
        data["member_of_set"] = member_of_set(args, methods)
        write_atomic(out, data)
    for name, friction in problems(samples, not args.no_fig8):
        t0 = time.perf_counter()
        data["problems"].append(run_problem(name, friction, args, methods, formulations))
        data["rule"] = apply_rule(data)
        data["loadavg_last"] = os.getloadavg()[0]
        write_atomic(out, data)
        print(f"{name}/{'mu' if friction else 'mu0'}: done in {time.perf_counter() - t0:.1f} s "
              f"(total {time.perf_counter() - t_start:.0f} s, load {os.getloadavg()[0]:.2f})", flush=True)
    confirm(data, args, out)
    data["complete"] = True
    data["wall_seconds"] = time.perf_counter() - t_start
    write_atomic(out, data)
    print(report(data))
    print(f"\nwrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
