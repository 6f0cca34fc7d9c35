"""Static solves from 10^3 to 10^6 contacts: time, iterations, residual and peak RSS per method, growth exponents.

Networks: the 2D Fig. 8 lattice (``contactopt.library.fig8_network``, rows
parallel to the lid, aspect 3:2) and its 3D analogue
(``contactopt.library.fcc_network``, about cubic), both with 10 % of the
particle--particle contacts removed; frictionless, and frictional (Coulomb,
``--mu``, default 0.3). Methods: ``clarabel``, ``transfer_accel``,
``transfer`` and ``osqp`` (formulation ``"nnls"``), ``newton_amg`` (the
``"min_norm"`` selection, a stricter problem than NNLS: one particular
member of the admissible set) and ``highs`` (its
feasibility LP) up to 10^4 contacts (``--cap`` sets any method's largest
size); a method a backend declines
(e.g. OSQP or HiGHS on 3D cones) is recorded as skipped with its reason.

Every solve runs in a fresh subprocess (numba kernels and solver imports
warmed up on a small network of the same kind first) that builds the
network, assembles the static problem (:meth:`StaticProblem.from_network`)
and solves to ``--tol`` (default 1e-6 <N>). A solve reaches the tolerance
when contactopt's own :meth:`StaticResult.equilibrium_residual` and
:meth:`StaticResult.cone_violation` are both <= tol, whatever the backend's
status says. Memory: the subprocess's peak resident set size
(``resource.getrusage(RUSAGE_SELF).ru_maxrss``, a high-water mark) read
after the build, after the assembly and after the solve; the assembly's and
the solve's own memory are the increments of that mark. A solve over
``--budget`` seconds is killed and recorded as ``timeout`` (one that
finishes over it, before the kill, as ``over budget``); after a solve
that does not reach the tolerance (timeout, iteration cap, inaccurate) the
method is not run at larger sizes of that network and friction.

The issue's reference is measured in the same run, before and after the
sweep: Clarabel (``nnls``, same tolerance) on the 15 000-disk Fig. 8 network
``fig8_network(150, 100)``; every time is also given as a ratio to the mean
of the two. Growth exponents p (time ~ contacts^p) are least-squares fits on
log-log over the sizes reached, over all of them and over those >= 10^4.
The 1-minute load average is recorded with every solve (the machine may be
shared: compare ratios and exponents within one run).

Results: ``benchmarks/results/static_scaling.json`` (rewritten atomically
after every solve, so a long run that is stopped keeps what it measured).

Usage::

    python benchmarks/static_scaling.py                         # 1e3 .. 1e6 contacts, every method
    python benchmarks/static_scaling.py --max-contacts 3e5 --budget 200
    python benchmarks/static_scaling.py --networks fcc --friction on --methods clarabel,transfer_accel
    python benchmarks/static_scaling.py --networks packing.npz --methods newton_amg,clarabel   # one file, its size
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parent / "results" / "static_scaling.json"
SIZES = (1e3, 3e3, 1e4, 3e4, 1e5, 3e5, 1e6)
METHODS = ("clarabel", "newton_amg", "transfer_accel", "transfer", "osqp", "highs")
FORMULATION = {"highs": "feasibility", "newton_amg": "min_norm"}
NETWORKS = ("fig8", "fcc")
FIG8_CONTACTS_PER_DISK = 2.7
FCC_CONTACTS_PER_SPHERE = 5.4


def is_file(network: str) -> bool:
    """A network given as a file (a packing written by ``contactopt generate`` or any file ``contactopt.read``
    takes): solved once, at its own size."""
    return network not in NETWORKS


def shape(network: str, contacts: float) -> tuple[int, ...]:
    """Lattice dimensions giving about ``contacts`` contacts (the record holds the exact count); () for a file."""
    if is_file(network):
        if not Path(network).exists():
            raise SystemExit(f"static_scaling: no network {network!r} (choose from {', '.join(NETWORKS)}, or a file)")
        return ()
    if network == "fig8":
        n = contacts / FIG8_CONTACTS_PER_DISK
        nx = max(2, round((1.5 * n) ** 0.5))
        return nx, max(2, round(n / nx))
    if network == "fcc":
        side = max(2, round((contacts / FCC_CONTACTS_PER_SPHERE) ** (1 / 3)))
        return side, side, max(2, round(contacts / FCC_CONTACTS_PER_SPHERE / side**2))
    raise AssertionError(network)


def _peak_mib() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


# ------------------------------------------------------------------ worker
def build(network: str, dims: tuple[int, ...], mu: float) -> Any:
    from contactopt.library import fcc_network, fig8_network

    if is_file(network):  # its own contact graph; mu > 0 on every contact with friction, none without
        from contactopt import read

        net = read(network)
        return net.replace(mu=mu) if mu > 0 else net
    if network == "fig8":
        net = fig8_network(*dims)
        return net.replace(mu=mu) if mu > 0 else net
    return fcc_network(*dims, mu=mu)


def _small(network: str) -> tuple[str, tuple[int, ...]]:
    """A small lattice of the network's kind (a file: of its dimension), for warm-ups and backend checks."""
    if is_file(network):
        from contactopt import read

        network = "fig8" if read(network).dim == 2 else "fcc"
    return network, ((6, 6) if network == "fig8" else (4, 4, 4))


def worker(method: str, network: str, dims: tuple[int, ...], mu: float, tol: float) -> dict[str, Any]:
    """One measured build, assembly and solve (run in a fresh subprocess)."""
    from contactopt.static import StaticProblem, solve_static

    form = FORMULATION.get(method, "nnls")
    friction = mu > 0
    kind, small = _small(network)
    solve_static(build(kind, small, mu), formulation=form, method=method, friction=friction, tol=1e-3)
    rss0 = _peak_mib()
    t0 = time.perf_counter()
    net = build(network, dims, mu)
    t_build = time.perf_counter() - t0
    rss_build = _peak_mib()
    t0 = time.perf_counter()
    problem = StaticProblem.from_network(net, friction=friction)
    t_asm = time.perf_counter() - t0
    rss_asm = _peak_mib()
    t0 = time.perf_counter()
    res = solve_static(problem, formulation=form, method=method, tol=tol)
    t_solve = time.perf_counter() - t0
    rss_solve = _peak_mib()
    t0 = time.perf_counter()
    residual, cone = res.equilibrium_residual(), res.cone_violation()
    t_check = time.perf_counter() - t0
    return {
        "n_contacts": net.n_contacts, "n_particles": net.n_particles, "n_unknowns": problem.n_contacts * problem.m,
        "n_dof": problem.n_dof, "formulation": form,
        "build_time": t_build, "assembly_time": t_asm, "time": t_solve, "check_time": t_check,
        "iterations": res.iterations, "status": res.status.value, "residual": residual, "cone_violation": cone,
        "reached": bool(residual <= tol and cone <= tol), "message": res.message[:200],
        "rss_start_mib": rss0, "rss_build_mib": rss_build, "rss_assembly_mib": rss_asm, "rss_peak_mib": rss_solve,
        "assembly_mib": rss_asm - rss_build, "solve_mib": rss_solve - rss_asm,
        "loadavg_1min": os.getloadavg()[0],
    }


def run_worker(method: str, network: str, dims: tuple[int, ...], mu: float, tol: float,
               budget: float) -> dict[str, Any]:
    """:func:`worker` in a fresh single-threaded process, killed after ``budget`` (+ slack for build and warm-up)."""
    cmd = [sys.executable, __file__, "--worker", method, network, ",".join(map(str, dims)), repr(mu), repr(tol)]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
           "RAYON_NUM_THREADS": "1"}
    load = os.getloadavg()[0]
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=budget + 60, env=env)
    except subprocess.TimeoutExpired:
        return {"status": "timeout", "time": None, "reached": False, "loadavg_1min": load,
                "message": f"killed after the {budget:g} s budget (+60 s for build and warm-up)"}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode != 0 or not lines:
        tail = (out.stderr or out.stdout).strip().splitlines()[-1:] or ["no output"]
        return {"status": "error", "time": None, "reached": False, "message": tail[0][:200], "loadavg_1min": load}
    rec: dict[str, Any] = json.loads(lines[-1])
    if rec["time"] > budget:
        rec.update(reached=False, status="over budget", message=f"solve took {rec['time']:.1f} s > {budget:g} s")
    return rec


def declined(method: str, network: str, mu: float) -> str | None:
    """The backend's reason for not taking this kind of problem, or None."""
    from contactopt.errors import OptionError
    from contactopt.static import StaticProblem
    from contactopt.static.solve import _backend

    kind, small = _small(network)
    problem = StaticProblem.from_network(build(kind, small, mu), friction=mu > 0)
    try:
        reason: str | None = _backend(method).unsupported(problem, FORMULATION.get(method, "nnls"), method)
    except (OptionError, ImportError) as exc:
        reason = str(exc)
    return reason


def _timers(text: str) -> dict[str, float]:
    """Clarabel's ``print_timers`` lines (``name : 1.23ms``) as seconds by name (the first of each name)."""
    units = {"ns": 1e-9, "µs": 1e-6, "us": 1e-6, "ms": 1e-3, "s": 1.0}
    out: dict[str, float] = {}
    for m in re.finditer(r"^\s*([a-zA-Z][\w \-]*?)\s*:\s*([0-9.]+)\s*(ns|µs|us|ms|s)\s*$", text, re.M):
        out.setdefault(m.group(1), float(m.group(2)) * units[m.group(3)])
    return out


def probe(network: str, dims: tuple[int, ...], mu: float, solve: str) -> dict[str, Any]:
    """Build, assembly and result-check costs, Clarabel's KKT fill-in, and optionally a timed Clarabel solve.

    ``solve``: ``"none"`` (Clarabel's setup only: equilibration, KKT
    assembly, ordering and symbolic LDL factorisation, which gives nnz(L)),
    ``"skip"`` (no Clarabel at all), or a Clarabel direct solver (``"qdldl"``, ``"faer"``) for a full solve
    whose timers Clarabel prints to stdout (:func:`run_probe` reads them; the
    numeric factorisations are "kkt update").
    """
    import clarabel
    import numpy as np

    from contactopt.static import StaticProblem
    from contactopt.static.clarabel_ import _assemble, _settings

    rec: dict[str, Any] = {"rss_start_mib": _peak_mib()}
    t0 = time.perf_counter()
    net = build(network, dims, mu)
    rec.update(build_time=time.perf_counter() - t0, rss_build_mib=_peak_mib(), n_contacts=net.n_contacts)
    t0 = time.perf_counter()
    problem = StaticProblem.from_network(net, friction=mu > 0)
    rec.update(assembly_time=time.perf_counter() - t0, rss_assembly_mib=_peak_mib())
    r = np.random.default_rng(0).uniform(0.5, 1.5, problem.n_contacts * problem.m)
    if problem.m > 1:
        r.reshape(-1, problem.m)[:, 1:] *= 0.1
    t0 = time.perf_counter()
    rec["check_value"] = problem.equilibrium_residual(r) + problem.cone_violation(r)
    rec.update(check_time=time.perf_counter() - t0, rss_check_mib=_peak_mib())
    if solve == "skip":
        return {**rec, "rss_peak_mib": _peak_mib(), "loadavg_1min": os.getloadavg()[0]}
    P, q, A, b, cones, _ = _assemble(problem, "nnls", {})
    st = _settings(1e-6, None, {})
    st.direct_solve_method = "qdldl" if solve == "none" else solve
    t0 = time.perf_counter()
    solver = clarabel.DefaultSolver(P, q, A, b, cones, st)
    rec.update(setup_time=time.perf_counter() - t0, rss_setup_mib=_peak_mib())
    if solve != "none":
        t0 = time.perf_counter()
        sol = solver.solve()
        rec.update(solve_time=time.perf_counter() - t0, iterations=sol.iterations, status=str(sol.status))
        solver.print_timers()  # to stdout, parsed by run_probe
        x = np.asarray(sol.x)[: problem.n_contacts * problem.m]
        rec["residual"] = problem.equilibrium_residual(x)
    info = solver.get_info().linsolver
    rec.update(solver=str(info.name), nnzA=int(info.nnzA), nnzL=int(info.nnzL), rss_peak_mib=_peak_mib(),
               loadavg_1min=os.getloadavg()[0])
    return rec


def run_probe(network: str, dims: tuple[int, ...], mu: float, solve: str, budget: float) -> dict[str, Any]:
    """:func:`probe` in a fresh single-threaded process."""
    cmd = [sys.executable, __file__, "--probe", network, ",".join(map(str, dims)), repr(mu), solve]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "RAYON_NUM_THREADS": "1"}
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=budget, env=env)
    except subprocess.TimeoutExpired:
        return {"status": "timeout", "message": f"killed after {budget:g} s"}
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode != 0 or not lines:
        tail = (out.stderr or out.stdout).strip().splitlines()[-1:] or ["no output"]
        return {"status": "error", "message": tail[0][:200]}
    rec: dict[str, Any] = json.loads(lines[-1])
    if solve != "none":
        rec["timers"] = _timers(out.stdout)
    return rec


def profile_fits(recs: list[dict[str, Any]]) -> dict[str, dict[str, float | None]]:
    """Growth exponents from 1e4 contacts of the profile's build, assembly and check times, nnz(L), and the
    memory of build, assembly and check (peak RSS before Clarabel minus the interpreter's at start)."""
    fits = {}
    for network, fr in dict.fromkeys((r["network"], r["friction"]) for r in recs if r.get("kind") == "setup"):
        pts = [r for r in recs if r.get("kind") == "setup" and (r["network"], r["friction"]) == (network, fr)
               and "build_time" in r and r.get("target_contacts", r["n_contacts"]) >= 1e4]
        for r in pts:
            r["rss_own_mib"] = r["rss_check_mib"] - r["rss_start_mib"]
        fits[f"{network}_{fr}"] = {
            key: fit_exponent([(r["n_contacts"], r[col]) for r in pts if col in r])
            for key, col in (("p_nnzL", "nnzL"), ("p_assembly", "assembly_time"), ("p_check", "check_time"),
                             ("p_build", "build_time"), ("p_rss", "rss_own_mib"))}
    return fits


def profile(args: argparse.Namespace, networks: list[str], sizes: list[float]) -> int:
    """``--profile``: fill-in and linear-cost checks over all sizes, and Clarabel's timers at ``--profile-solve``.

    Merged into ``--out``: its records replace those of an earlier profile with the same network, friction,
    dimensions and LDL solver, and keep the others.
    """
    path = Path(args.out)
    data = json.loads(path.read_text()) if path.exists() else {}
    old = data.get("profile", {}).get("records", [])
    recs: list[dict[str, Any]] = []

    def key(r: dict[str, Any]) -> tuple[Any, ...]:
        return r.get("kind"), r.get("network"), r.get("friction"), tuple(r.get("dims", ())), r.get("ldl")

    def save() -> None:
        """Write the profile into --out; records of an earlier profile that this one did not redo are kept."""
        new = {key(r) for r in recs}
        kept = [r for r in old if key(r) not in new]
        data["profile"] = {"created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "records": kept + recs,
                           "exponents": profile_fits(kept + recs), "setup_mem_gib": args.setup_mem}
        write_atomic(path, data)

    print(f"{'net':5s} {'fric':5s} {'contacts':>8s} {'build s':>8s} {'asm s':>7s} {'check s':>8s} {'setup s':>8s} "
          f"{'nnzA':>9s} {'nnzL':>10s} {'L/A':>5s} {'RSS MiB':>8s} {'load':>5s}", flush=True)
    for network in networks:
        for mu in ([0.0, args.mu] if args.friction == "both" else [0.0] if args.friction == "off" else [args.mu]):
            for size in sizes:
                if mu > 0 and size > (args.max_contacts_friction or args.max_contacts):
                    break
                dims = shape(network, size)
                fr = "on" if mu > 0 else "off"
                # the LDL factor of the next size, extrapolated on log-log from the last two (16 bytes an entry)
                done = [r for r in recs if (r["network"], r["friction"]) == (network, fr) and "nnzL" in r][-2:]
                guess = None
                if len(done) == 2:
                    p = fit_exponent([(r["n_contacts"], r["nnzL"]) for r in done]) or 1.0
                    guess = done[1]["nnzL"] * (size / done[1]["target_contacts"]) ** p
                big = guess is not None and 16 * guess > args.setup_mem * 2**30
                r = run_probe(network, dims, mu, "skip" if big else "none", args.budget)
                r.update(kind="setup", network=network, friction=fr, dims=list(dims), target_contacts=size)
                if big:
                    r["setup_skipped"] = (f"predicted nnz(L) {guess:.2e} ({16 * guess / 2**30:.1f} GiB) "
                                          f"> --setup-mem {args.setup_mem:g} GiB")
                recs.append(r)
                save()
                if "build_time" not in r:
                    print(f"{network:5s} {fr:5s} {dims}: {r.get('status')} {r.get('message')}", flush=True)
                    break
                if big:
                    print(f"{network:5s} {fr:5s} {r['n_contacts']:8d} {r['build_time']:8.2f} "
                          f"{r['assembly_time']:7.2f} {r['check_time']:8.3f}  Clarabel setup skipped: "
                          f"{r['setup_skipped']}; RSS {r['rss_peak_mib']:.0f} MiB", flush=True)
                    continue
                print(f"{network:5s} {r['friction']:5s} {r['n_contacts']:8d} {r['build_time']:8.2f} "
                      f"{r['assembly_time']:7.2f} {r['check_time']:8.3f} {r['setup_time']:8.2f} {r['nnzA']:9d} "
                      f"{r['nnzL']:10d} {r['nnzL'] / r['nnzA']:5.1f} {r['rss_peak_mib']:8.0f} "
                      f"{r['loadavg_1min']:5.1f}", flush=True)
    for network in networks:
        dims = shape(network, args.profile_solve)
        for method in ("qdldl", "faer"):
            r = run_probe(network, dims, 0.0, method, args.budget)
            r.update(kind="solve", network=network, friction="off", dims=list(dims), ldl=method)
            recs.append(r)
            save()
            tm = r.get("timers", {})
            print(f"{network} {dims} clarabel/{method}: solve {_fmt(r.get('solve_time'))} s, "
                  f"{r.get('iterations')} it, kkt update (factorisations) {_fmt(tm.get('kkt update'))} s, "
                  f"kkt solve {_fmt(tm.get('kkt solve'))} s, setup {_fmt(r.get('setup_time'))} s, "
                  f"nnzL {r.get('nnzL')}, residual {_fmt(r.get('residual'), '.1e')}, "
                  f"load {_fmt(r.get('loadavg_1min'), '.1f')}", flush=True)
    for name, fit in profile_fits(recs).items():
        print(f"{name:10s} exponents from 1e4: " + ", ".join(f"{k} {_fmt(v, '.2f')}" for k, v in fit.items()),
              flush=True)
    save()
    print(f"\nwrote profile to {args.out}")
    return 0


# ------------------------------------------------------------------ analysis
def fit_exponent(points: list[tuple[float, float]]) -> float | None:
    """Least-squares slope of log(time) against log(contacts), or None with fewer than two sizes."""
    if len({n for n, _ in points}) < 2:
        return None
    xs = [math.log(n) for n, _ in points]
    ys = [math.log(t) for _, t in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx


def exponents(records: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Per network, friction and method: the growth exponents of solve and assembly time."""
    out = []
    keys = sorted({(r["network"], r["friction"], r["method"]) for r in records if r.get("table") == "sweep"})
    for net, fr, m in keys:
        rows = [r for r in records if (r.get("network"), r.get("friction"), r.get("method")) == (net, fr, m)
                and r.get("table") == "sweep" and r.get("reached") and r.get("target_contacts") is not None]
        if not rows:  # not reached, or a file: one size, no exponent
            continue
        pts = [(r["n_contacts"], r["time"]) for r in rows]
        big = [r for r in rows if r["target_contacts"] >= 1e4]  # the target sizes from 1e4 on
        out.append({"network": net, "friction": fr, "method": m, "sizes": [n for n, _ in pts],
                    "p_all": fit_exponent(pts), "p_from_1e4": fit_exponent([(r["n_contacts"], r["time"]) for r in big]),
                    "p_iterations_from_1e4": fit_exponent([(r["n_contacts"], r["iterations"]) for r in big
                                                           if r.get("iterations")]),
                    "p_assembly_from_1e4": fit_exponent([(r["n_contacts"], r["assembly_time"]) for r in big]),
                    "ns_per_iteration_contact": [1e9 * r["time"] / (r["iterations"] * r["n_contacts"])
                                                 for r in rows if r.get("iterations")]})
    return out


def _fmt(x: Any, spec: str = ".3g") -> str:
    return "-" if x is None else (format(x, spec) if isinstance(x, float) else str(x))


def row(r: dict[str, Any]) -> str:
    t = _fmt(r.get("time")) if r.get("reached") else str(r.get("status", "-"))[:9]
    return (f"{r['network']:5s} {r['friction']:5s} {r['method']:15s} {_fmt(r.get('n_contacts')):>8s} {t:>9s} "
            f"{_fmt(r.get('iterations')):>7s} {_fmt(r.get('residual'), '.1e'):>8s} {_fmt(r.get('ratio'), '.2f'):>7s} "
            f"{_fmt(r.get('assembly_time')):>7s} {_fmt(r.get('rss_peak_mib'), '.0f'):>7s} "
            f"{_fmt(r.get('assembly_mib'), '.0f'):>6s} {_fmt(r.get('loadavg_1min'), '.1f'):>5s}")


HEAD = (f"{'net':5s} {'fric':5s} {'method':15s} {'contacts':>8s} {'time s':>9s} {'iter':>7s} {'resid':>8s} "
        f"{'/ref':>7s} {'asm s':>7s} {'RSS MiB':>7s} {'asmMiB':>6s} {'load':>5s}")


def markdown(data: dict[str, Any]) -> str:
    """The docs tables of a results file: solve times by size, exponents, and the profile's costs."""
    recs = [r for r in data.get("records", []) if r.get("table") == "sweep" and "skipped" not in r]
    sizes = data.get("sizes", [])
    refs = [r for r in data.get("records", []) if str(r.get("table", "")).startswith("reference")]
    t_ref = data.get("reference_time") or next((r["time"] for r in refs if r.get("reached")), None)
    out = [f"Reference (Clarabel, `fig8_network(150, 100)`, {refs[0].get('n_contacts') if refs else '-'} contacts): "
           + ", ".join(f"{r['table'][10:]} {_fmt(r.get('time'))} s (load {_fmt(r.get('loadavg_1min'), '.1f')})"
                       for r in refs) + f"; ratios to {_fmt(t_ref)} s.", ""]
    head = ("| network | friction | method | " + " | ".join(f"{s:.0e}" for s in sizes)
            + " | p (all) | p (>= 1e4) | p iterations (>= 1e4) | ns / (iteration contact) |")
    out += [head, "|" + "---|" * (head.count("|") - 1)]
    exps = {(e["network"], e["friction"], e["method"]): e for e in exponents(data.get("records", []))}
    keys = list(dict.fromkeys((r["network"], r["friction"], r["method"]) for r in recs))
    for key in keys:
        cells = []
        for size in sizes:
            r = next((q for q in recs if (q["network"], q["friction"], q["method"]) == key
                      and q.get("target_contacts") == size), None)
            if r is None:
                cells.append("")
            elif r.get("reached"):
                cells.append(f"{r['time']:.3g} s / {r['iterations']} it")
            elif r.get("status") == "over budget":
                cells.append(f"over budget ({r['time']:.0f} s / {r['iterations']} it)")
            else:
                cells.append(str(r.get("status")))
        e = exps.get(key, {})
        out.append(f"| {' | '.join(key)} | " + " | ".join(cells)
                   + f" | {_fmt(e.get('p_all'), '.2f')} | {_fmt(e.get('p_from_1e4'), '.2f')} "
                   f"| {_fmt(e.get('p_iterations_from_1e4'), '.2f')} "
                   f"| {', '.join(f'{v:.0f}' for v in e.get('ns_per_iteration_contact', [])[-3:])} |")
    big = [r for r in recs if r.get("reached")]
    out += ["", "| network | friction | method | contacts | time (s) | / reference | iterations | residual "
            "| assembly (s) | peak RSS (MiB) | load |", "|" + "---|" * 11]
    for key in keys:
        rows = [r for r in big if (r["network"], r["friction"], r["method"]) == key]
        if rows:
            r = max(rows, key=lambda q: q["n_contacts"])
            out.append(f"| {' | '.join(key)} | {r['n_contacts']} | {r['time']:.3g} | {_fmt(r.get('ratio'), '.2f')} "
                       f"| {r['iterations']} | {r['residual']:.1e} | {r['assembly_time']:.3g} "
                       f"| {r['rss_peak_mib']:.0f} | {r['loadavg_1min']:.1f} |")
    prof = data.get("profile")
    if prof:
        out += ["", "| network | friction | contacts | build (s) | assembly (s) | check (s) | Clarabel setup (s) "
                "| nnz(KKT) | nnz(L) | RSS before Clarabel (MiB) | peak RSS (MiB) | load |", "|" + "---|" * 12]
        for r in prof["records"]:
            if r.get("kind") == "setup" and "setup_skipped" in r:
                out.append(f"| {r['network']} | {r['friction']} | {r['n_contacts']} | {r['build_time']:.2f} "
                           f"| {r['assembly_time']:.2f} | {r['check_time']:.3f} | skipped: {r['setup_skipped']} "
                           f"| | | {r['rss_check_mib']:.0f} | {r['rss_peak_mib']:.0f} | {r['loadavg_1min']:.1f} |")
            elif r.get("kind") == "setup" and "nnzL" in r:
                out.append(f"| {r['network']} | {r['friction']} | {r['n_contacts']} | {r['build_time']:.2f} "
                           f"| {r['assembly_time']:.2f} | {r['check_time']:.3f} | {r['setup_time']:.2f} "
                           f"| {r['nnzA']} | {r['nnzL']} | {r['rss_check_mib']:.0f} | {r['rss_peak_mib']:.0f} "
                           f"| {r['loadavg_1min']:.1f} |")
        out += ["", "| network_friction | " + " | ".join(f"p {k[2:]}" for k in ("p_build", "p_assembly", "p_check",
                                                                             "p_nnzL", "p_rss")) + " |",
                "|" + "---|" * 6]
        for key, fit in profile_fits(prof["records"]).items():
            out.append(f"| {key} | " + " | ".join(_fmt(fit[k], ".2f") for k in ("p_build", "p_assembly", "p_check",
                                                                            "p_nnzL", "p_rss")) + " |")
        out += ["", "| network | contacts | LDL | solve (s) | iterations | factorisations (s) | KKT solves (s) "
                "| setup (s) | nnz(L) | load |", "|" + "---|" * 10]
        for r in prof["records"]:
            if r.get("kind") == "solve" and "timers" not in r:
                out.append(f"| {r['network']} | {r['dims']} | {r.get('ldl', '-')} | {r.get('status')}: "
                           f"{r.get('message')} | | | | | | |")
            elif r.get("kind") == "solve":
                tm = r["timers"]
                out.append(f"| {r['network']} | {r['n_contacts']} | {r['solver']} | {r['solve_time']:.3g} "
                           f"| {r['iterations']} | {_fmt(tm.get('kkt update'))} | {_fmt(tm.get('kkt solve'))} "
                           f"| {r['setup_time']:.3g} | {r['nnzL']} | {r['loadavg_1min']:.1f} |")
    return "\n".join(out)


def write_atomic(path: Path, data: Any) -> None:
    """The results file, written atomically by contactopt's own file helper."""
    from contactopt.io._files import atomic_write

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda fh: json.dump(data, fh, indent=1, default=str))


# ------------------------------------------------------------------ driver
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--max-contacts", type=float, default=1e6, help="largest target size (contacts)")
    ap.add_argument("--min-contacts", type=float, default=1e3, help="smallest target size (contacts)")
    ap.add_argument("--max-contacts-friction", type=float, default=None,
                    help="largest target size of the frictional runs (default --max-contacts)")
    ap.add_argument("--cap", default="", help="per-method largest sizes, e.g. 'transfer=3e4,osqp=1e4'")
    ap.add_argument("--networks", default="fig8,fcc", help="comma-separated: fig8, fcc")
    ap.add_argument("--friction", choices=("off", "on", "both"), default="both")
    ap.add_argument("--mu", type=float, default=0.3, help="Coulomb coefficient of the frictional runs")
    ap.add_argument("--methods", default=",".join(METHODS), help="comma-separated methods")
    ap.add_argument("--tol", type=float, default=1e-6, help="target residual, relative to <N>")
    ap.add_argument("--budget", type=float, default=300.0, help="wall-clock budget per solve (s)")
    ap.add_argument("--out", default=str(RESULTS), help="JSON output file")
    ap.add_argument("--profile", action="store_true",
                    help="instead of the sweep: build/assembly/check costs and Clarabel's nnz(L) at every size, "
                         "and Clarabel's timers (qdldl and faer) at --profile-solve contacts; added to --out")
    ap.add_argument("--profile-solve", type=float, default=1e5, help="size of the profiled Clarabel solves")
    ap.add_argument("--setup-mem", type=float, default=8.0,
                    help="--profile skips Clarabel's setup where the extrapolated LDL factor exceeds this (GiB)")
    ap.add_argument("--markdown", action="store_true", help="print the docs tables of --out and exit")
    ap.add_argument("--worker", nargs=5, help=argparse.SUPPRESS)
    ap.add_argument("--probe", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        m, net, dims, mu, tol = args.worker
        print(json.dumps(worker(m, net, tuple(int(d) for d in dims.split(",") if d), float(mu), float(tol))))
        return 0
    if args.markdown:
        print(markdown(json.loads(Path(args.out).read_text())))
        return 0
    if args.probe:
        net, dims, mu, solve = args.probe
        print(json.dumps(probe(net, tuple(int(d) for d in dims.split(",")), float(mu), solve)))
        return 0
    if not 0 < args.mu:
        raise SystemExit(f"static_scaling: --mu must be > 0, got {args.mu}")
    methods = [m for m in args.methods.split(",") if m]
    unknown = sorted(set(methods) - set(METHODS))
    if unknown:
        raise SystemExit(f"static_scaling: unknown methods {unknown} (choose from {', '.join(METHODS)})")
    networks = [n for n in args.networks.split(",") if n]
    for n in networks:
        shape(n, 1e3)
    caps = {"highs": 1e4}
    for item in (c for c in args.cap.split(",") if c):
        name, _, val = item.partition("=")
        if name not in METHODS or not val:
            raise SystemExit(f"static_scaling: --cap wants method=contacts with a method of {', '.join(METHODS)}, "
                             f"got {item!r}")
        caps[name] = float(val)
    max_fr = args.max_contacts if args.max_contacts_friction is None else args.max_contacts_friction
    mus = {"off": [0.0], "on": [args.mu], "both": [0.0, args.mu]}[args.friction]
    sizes = [s for s in SIZES if args.min_contacts <= s <= args.max_contacts]
    if args.profile:
        return profile(args, networks, sizes)
    meta = {"created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "tol": args.tol, "mu": args.mu,
            "budget_s": args.budget, "caps": caps, "max_contacts_friction": max_fr, "cpus": os.cpu_count(), "sizes": sizes,
            "memory": "peak RSS of the solve's subprocess, resource.getrusage(RUSAGE_SELF).ru_maxrss"}
    records: list[dict[str, Any]] = []

    def save() -> None:
        write_atomic(Path(args.out), {**meta, "records": records, "exponents": exponents(records)})

    def reference(when: str) -> float | None:
        r = run_worker("clarabel", "fig8", (150, 100), 0.0, args.tol, args.budget)
        r.update(network="fig8", friction="off", method="clarabel", table=f"reference_{when}", dims=[150, 100])
        records.append(r)
        print(f"reference ({when}): Clarabel on fig8_network(150, 100): {_fmt(r.get('time'))} s, "
              f"residual {_fmt(r.get('residual'), '.1e')}, load {_fmt(r.get('loadavg_1min'), '.1f')}", flush=True)
        save()
        return float(r["time"]) if r.get("reached") else None

    t_before = reference("before")
    print(HEAD, flush=True)
    for network in networks:
        # a file is recorded by its name, with its path beside it
        name, source = (Path(network).stem, {"file": network}) if is_file(network) else (network, {})
        for mu in mus:
            fr = "on" if mu > 0 else "off"
            for method in methods:
                reason = declined(method, network, mu)
                if reason is not None:
                    records.append({"network": name, **source, "friction": fr, "method": method, "table": "sweep",
                                    "skipped": reason})
                    print(f"{network:5s} {fr:5s} {method:15s} skipped: {reason[:80]}", flush=True)
                    continue
                for size in ([None] if is_file(network) else sizes):
                    if size is not None and (size > caps.get(method, math.inf) or (mu > 0 and size > max_fr)):
                        break
                    dims = shape(network, size)
                    r = run_worker(method, network, dims, mu, args.tol, args.budget)
                    r.update(network=name, **source, friction=fr, method=method, table="sweep", dims=list(dims),
                             target_contacts=size, mu=mu)
                    r["ratio"] = r["time"] / t_before if (t_before and r.get("reached")) else None
                    records.append(r)
                    print(row(r), flush=True)
                    save()
                    if not r.get("reached"):  # larger sizes would not reach it in the budget either
                        break
    t_after = reference("after")
    ts = [t for t in (t_before, t_after) if t]
    t_ref = sum(ts) / len(ts) if ts else None
    meta["reference_time"] = t_ref
    for r in records:
        if r.get("table") == "sweep":
            r["ratio"] = r["time"] / t_ref if (t_ref and r.get("reached")) else None
    save()
    print(f"\nreference: mean of {[round(t, 3) for t in ts]} = {_fmt(t_ref)} s\n")
    print(HEAD)
    for r in records:
        if r.get("table") == "sweep" and "skipped" not in r:
            print(row(r))
    print("\ngrowth exponents (time ~ contacts^p; least squares on log-log over the sizes reached)")
    for e in exponents(records):
        print(f"{e['network']:5s} {e['friction']:5s} {e['method']:15s} sizes {len(e['sizes'])}: "
              f"p = {_fmt(e['p_all'], '.2f')}, from 1e4: {_fmt(e['p_from_1e4'], '.2f')}, "
              f"iterations from 1e4: {_fmt(e['p_iterations_from_1e4'], '.2f')}, "
              f"assembly from 1e4: {_fmt(e['p_assembly_from_1e4'], '.2f')}")
    print(f"\nwrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
