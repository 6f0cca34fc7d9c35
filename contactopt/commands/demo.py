"""``contactopt demo``: the main job, end to end on built-in defaults.

Builds the paper's Fig. 8 network (equal disks on a triangular contact
network, 10 % of the contacts removed, top wall loaded) at a size that runs in
about a minute, counts its indeterminacy, solves it by the paper's transfer
relaxation (to the paper's precision, 1e-3 <N>), by its accelerated variant,
exactly by Clarabel (feasibility: an interior point of the admissible set) and
as the minimum-norm member of that set, bounds a sample of contact forces over
all static solutions, measures P(N/<N>), the exponential tail and the weak
network of each, and writes into ``--out``:

* ``force_chains.png`` -- the force-chain picture (line thickness ~ N, Fig. 8);
* ``distribution.png`` -- P(N/<N>) of the relaxation, Clarabel and min_norm, lin-log,
  with the fitted exponential tail (Fig. 2's axes);
* ``report.md`` and ``report.json`` -- every number below, computed in this run
  (forces in ``force_unit``, stresses in ``stress_unit``: the network's own);
* ``network.npz`` -- the network with the relaxation's forces
  (:func:`contactopt.io.read` reads it back).
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path
from typing import Any

import numpy as np

from ._format import num

HELP = "run the main job: the paper's Fig. 8 network, solved, measured and drawn (figures + report)"

log = logging.getLogger("contactopt.demo")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("--out", default="demo_output", help="output folder (default demo_output)")
    p.add_argument("--nx", type=int, default=90, help="disks per row (paper: 150)")
    p.add_argument("--ny", type=int, default=60, help="rows (paper: 100)")
    p.add_argument("--removal", type=float, default=0.10, help="fraction of contacts removed")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--bounds-sample", type=int, default=20, help="contacts whose force range is computed")


_LEGEND = {"transfer": "transfer relaxation", "clarabel": "interior point (Clarabel)",
           "min_norm": "minimum-norm forces"}
"""Figure legend entries of the runs."""


def _row(name: str, res: Any) -> dict[str, Any]:
    return {
        "method": name,
        "formulation": res.formulation,
        "status": res.status.value,
        "iterations": res.iterations,
        "solve_time": res.solve_time,
        "equilibrium_residual": res.equilibrium_residual(),
        "cone_violation": res.cone_violation(),
        "step": res.info.get("step"),
    }


def run_demo(out: Path, nx: int, ny: int, removal: float, seed: int, bounds_sample: int) -> dict[str, Any]:
    """Run the demo and return the report dict (also written to ``out``)."""
    from .. import io as cio
    from .. import plotting
    from ..distribution import fit_exponential_tail, force_sample, weak_strong
    from ..io._files import atomic_write
    from ..library import fig8_network
    from ..static import solve_static
    from ..static.bounds import force_bounds
    from ..structure import structure

    out.mkdir(parents=True, exist_ok=True)
    t_all = time.perf_counter()
    log.info("building the Fig. 8 network: %d x %d disks, %.0f %% of contacts removed, seed %d",
             nx, ny, 100 * removal, seed)
    net = fig8_network(nx=nx, ny=ny, removal=removal, seed=seed)
    st = structure(net)
    log.info("%s; rank(H) = %d, h = %d, k = %d", net, st.rank, st.h, st.k)

    runs: dict[str, Any] = {}
    log.info("transfer relaxation to 1e-3 <N> (the paper's precision) ...")
    runs["transfer"] = solve_static(net, "nnls", "transfer", tol=1e-3)
    log.info("  %s", runs["transfer"])
    log.info("accelerated relaxation to 1e-6 <N> ...")
    runs["transfer_accel"] = solve_static(net, "nnls", "transfer_accel", tol=1e-6)
    log.info("  %s", runs["transfer_accel"])
    log.info("Clarabel (interior point), feasibility to 1e-8 <N> ...")
    runs["clarabel"] = solve_static(net, "feasibility", "clarabel", tol=1e-8)
    log.info("  %s", runs["clarabel"])
    log.info("minimum-norm forces (a unique, named member of the admissible set) to 1e-8 <N> ...")
    runs["min_norm"] = solve_static(net, "min_norm", "clarabel", tol=1e-8)
    log.info("  %s", runs["min_norm"])

    ref = runs["clarabel"]
    tr = runs["transfer"]
    spread = float(np.max(np.abs(tr.normal - ref.normal)) / ref.mean_normal)

    rng = np.random.default_rng(seed)
    sample = np.sort(rng.choice(net.n_contacts, size=min(bounds_sample, net.n_contacts), replace=False))
    log.info("force bounds of %d sampled contacts over all static solutions ...", sample.size)
    t0 = time.perf_counter()
    lo_all, hi_all = force_bounds(net, contacts=sample)
    lo, hi = lo_all[sample], hi_all[sample]
    t_bounds = time.perf_counter() - t0
    mean_n = ref.mean_normal
    finite = np.isfinite(hi)
    width = (hi[finite] - lo[finite]) / mean_n
    # inside the bounds up to the solution's own accuracy: 1e-6 <N> plus 10x its residual
    inside = {}
    for name, res in runs.items():
        slack = (1e-6 + 10.0 * res.equilibrium_residual()) * mean_n
        ok = (res.normal[sample] >= lo - slack) & (res.normal[sample] <= hi + slack)
        inside[name] = float(np.mean(ok))

    stats: dict[str, Any] = {}
    samples = {}
    fits = {}
    for name in ("transfer", "clarabel", "min_norm"):
        fs = force_sample(runs[name].network())
        tail = fit_exponential_tail(fs, seed=seed)
        ws = weak_strong(fs)
        # legend entries name the method in words; residuals are in the report's "runs"
        samples[_LEGEND[name]] = fs
        fits[_LEGEND[name]] = tail
        stats[name] = {
            "n_force_carrying": fs.n,
            "mean_force": fs.mean_force,
            "beta": tail.params.get("beta"),
            "beta_err": tail.stderr.get("beta"),
            "beta_fit_range": list(tail.fit_range),
            "weak_fraction": ws.weak_fraction,
            "weak_force_share": ws.pressure_share,
        }

    log.info("drawing figures ...")
    aspect = (ny * np.sqrt(3.0) + 2.0) / (2.0 * nx + 1.0)
    ax = plotting.new_axes(figsize=(12.0, 12.0 * aspect + 1.2))
    plotting.plot_force_chains(tr.network(), ax=ax, width=0.7,
                               title=f"Fig. 8 network, {nx} x {ny} disks: transfer relaxation (thickness ~ N)")
    plotting.save_figure(ax, out / "force_chains.png", dpi=150)
    ax = plotting.plot_distribution(samples, fits=fits, scale="linlog", title="P(N/⟨N⟩), Fig. 8 network")
    plotting.save_figure(ax, out / "distribution.png")
    cio.write(tr.network(), out / "network.npz")

    report: dict[str, Any] = {
        "network": {"nx": nx, "ny": ny, "removal": removal, "seed": seed, "n_particles": net.n_particles,
                    "n_contacts": net.n_contacts, "n_removed": net.meta.get("n_removed")},
        "force_unit": net.force_unit,
        "stress_unit": net.stress_unit,
        "structure": st.as_dict(),
        "runs": [_row(k, v) for k, v in runs.items()],
        "max_force_difference_transfer_vs_clarabel": spread,
        "bounds": {"n_contacts": int(sample.size), "seconds": t_bounds, "n_unbounded": int((~finite).sum()),
                   "mean_width": float(width.mean()) if width.size else None,
                   "max_width": float(width.max()) if width.size else None, "fraction_inside": inside},
        "statistics": stats,
        "total_seconds": time.perf_counter() - t_all,
    }
    text = json.dumps(report, indent=2, default=float) + "\n"
    atomic_write(out / "report.json", lambda fh: fh.write(text))
    atomic_write(out / "report.md", lambda fh: fh.write(_markdown(report)))
    log.info("wrote %s (%.1f s)", out, report["total_seconds"])
    return report


def _fmt(v: Any, spec: str = ".3g") -> str:
    return "-" if v is None else num(v, spec)


def _markdown(rep: dict[str, Any]) -> str:
    n, s = rep["network"], rep["structure"]
    lines = [
        "# contactopt demo: the Fig. 8 network of Radjai, Roux & Moreau (1999)",
        "",
        f"{n['n_particles']} equal disks ({n['nx']} x {n['ny']}) on a triangular contact network, "
        f"{n['n_removed']} particle contacts removed at random ({100 * n['removal']:.0f} %, seed {n['seed']}), "
        f"top wall loaded, bottom/left/right walls fixed, no gravity: {n['n_contacts']} contacts.",
        "",
        "## Indeterminacy",
        "",
        f"n_dof = {s['n_dof']}, rank(H) = {s['rank']} ({s['rank_method']}, tol {s['rank_tol']:.2g}): "
        f"force indeterminacy h = {s['h']}, mechanisms k = {s['k']}, rattlers {s['n_rattlers']}.",
        "",
        "## Solvers (residual = max per-body |H r + F| / <N>, recomputed by contactopt)",
        "",
        "| method | formulation | status | iterations | time (s) | residual | cone violation | last step / <N> |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rep["runs"]:
        lines.append(f"| {r['method']} | {r['formulation']} | {r['status']} | {r['iterations']} | "
                     f"{r['solve_time']:.2f} | {r['equilibrium_residual']:.2e} | {r['cone_violation']:.1e} | "
                     f"{_fmt(r['step'], '.1e')} |")
    b = rep["bounds"]
    lines += [
        "",
        f"The relaxation and Clarabel pick different static solutions: their normal forces differ by up to "
        f"{rep['max_force_difference_transfer_vs_clarabel']:.3g} <N>.",
        f"Over all static solutions, the normal forces of {b['n_contacts']} sampled contacts range over "
        f"{_fmt(b['mean_width'])} <N> on average (at most {_fmt(b['max_width'])} <N>; "
        f"{b['n_unbounded']} unbounded; {b['seconds']:.1f} s); fraction of each solution inside the bounds "
        f"(up to 1e-6 <N> plus 10 times its residual): "
        + ", ".join(f"{k} {v:.3f}" for k, v in b["fraction_inside"].items()) + ".",
        "",
        "## Force distribution (force-carrying contacts)",
        "",
        f"| solution | contacts | <N> ({rep['force_unit']}) | beta (N > <N>) | fit range | weak fraction | "
        "weak share of sum N |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, st in rep["statistics"].items():
        lines.append(f"| {name} | {st['n_force_carrying']} | {st['mean_force']:.4g} | {_fmt(st['beta'], '.2f')} ± "
                     f"{_fmt(st['beta_err'], '.2g')} | {st['beta_fit_range'][0]:.3g}–{st['beta_fit_range'][1]:.3g} | "
                     f"{st['weak_fraction']:.3f} | {st['weak_force_share']:.3f} |")
    lines += [
        "",
        "The paper reports beta ~ 1.4 and ~60 % weak contacts for static packings. The admissible set of this "
        "hyperstatic network is large, and which member a method returns changes the tail (transfer: the limit of "
        "the relaxation from zero forces; clarabel feasibility: an interior point); min_norm is the unique "
        "minimum-norm member, the one to compare across methods.",
        "",
        "Figures: `force_chains.png` (line thickness proportional to N), `distribution.png` (P(N/<N>)).",
        f"Total time {rep['total_seconds']:.1f} s.",
        "",
    ]
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s", datefmt="%H:%M:%S")
    run_demo(Path(args.out), args.nx, args.ny, args.removal, args.seed, args.bounds_sample)
    return 0
