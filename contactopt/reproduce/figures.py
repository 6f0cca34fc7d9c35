"""One function per figure of the paper: its runs, its picture, its measured rows.

The engine and the force source are fixed per figure, as in the paper
(docs/design.md section 6):

========  =====================================================================
fig1      CD biaxial compression to rest: force-chain picture
fig2      P(N/<N>) of the CD and MD packings of the same protocol on one plot
fig3      P(N/<N>) of two 3D CD packings in a cylinder, mu = 0.1 and 0.4
fig4      forces in a thin layer of the mu = 0.4 packing
fig5      the Mueth et al. fit a (1 - b e^{-N^2}) e^{-beta N} of the mu = 0.4 packing
fig6      force chains of the CD biaxial shear (system A)
fig7      P(N/<N>) log-log of the CD shear systems A, B, C: z, beta, alpha, Eq. 5
fig8      the transfer relaxation from zero forces on the pinned lattice, to 1e-3 <N>,
          and beta of every member of the admissible set a method selects
fig9      MD simple shear: the share of q/p carried by the forces below xi
eq89      Eqs. 8-9 (p from <l N>, p_w/p measured and predicted) on every static packing
========  =====================================================================

Each returns a :class:`~contactopt.reproduce.report.Section`. Rows judge a
measured value against the paper's stated value with an explicit acceptance
range (``ACCEPT``); the ranges are those the project's acceptance criteria
name (beta within 0.3 of 1.4, a weak-force fraction in [0.5, 0.7]) or, where
the paper gives only a trend, a range stated beside the row.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from .. import plotting as cp
from ..contact.engine import cd_time_step
from ..distribution import (
    FitResult,
    fit_exponential_tail,
    fit_mueth,
    fit_power_law,
    fit_two_branch,
    force_sample,
    normalised,
    two_branch_pressure_share,
    two_branch_weak_moment,
    weak_strong,
)
from ..errors import OptionError
from ..io.native import write_npz
from ..library import fig8_network
from ..md.protocols import SHEAR_SYSTEMS, BiaxialCompression, BiaxialShear, SimpleShear, UniaxialCompression
from ..network import ContactNetwork
from ..static import solve_static
from ..static.bounds import force_bounds
from ..stress import ShearCurve, pressure_from_mean_force, shear_contribution
from ..structure import coordination, force_carrying
from .report import Row, Section
from .runs import Run, Runs, RunSpec, Sizes

__all__ = ["FIGURES", "FIGURE_RUNS", "ACCEPT", "Context"]

ACCEPT: dict[str, tuple[float, float]] = {
    "beta": (1.1, 1.7),
    "weak_fraction": (0.5, 0.7),
    "alpha_static": (-0.3, 0.3),
    "mueth_b": (0.3, 0.9),
    "mueth_beta": (1.05, 1.65),
    "eq8": (-0.05, 0.05),
    "pw_over_p": (0.2, 0.4),
    "weak_q_share": (-0.15, 0.15),
    "z": (-0.3, 0.3),
}
"""Acceptance ranges: beta within 0.3 of the paper's 1.4 (Mueth's 1.35 for Fig. 5), weak fraction
in [0.5, 0.7] (paper: ~60 %), static weak branch nearly uniform (|alpha| <= 0.3), Mueth's b within
0.3 of 0.6, Eq. 8 to 5 %, p_w/p within 0.1 of the paper's 0.29, the weak forces' share of q/p within
0.15 of zero (Fig. 9: "no shear stress"), the force-carrying z of A/B/C within 0.3 of 2.4/2.1/1.6."""

SHEAR_Z = {"A": 2.4, "B": 2.1, "C": 1.6}
"""The paper's force-carrying coordination numbers of the shear systems."""
SHEAR_WINDOW = (0.3, 0.4)
"""Strains over which the shear records are pooled (``SHEAR_SYSTEMS`` is calibrated there)."""
FIG8_PRECISION = 1e-3
"""The paper's precision of the Fig. 8 relaxation, in units of <N>."""


class Context:
    """What every figure function gets: the runs, the sizes, the output folder and a log."""

    def __init__(self, runs: Runs, sizes: Sizes, out: Path, log: Callable[[str], None]) -> None:
        self.runs, self.sizes, self.out, self.log = runs, sizes, out, log

    # --- the packings, each made once per folder -------------------------------------------------
    def spec(self, key: str) -> RunSpec:
        """The run ``key`` of :data:`FIGURE_RUNS` at this context's sizes."""
        n, cd = self.sizes, ({} if self.sizes.cd_tol is None else {"cd_tol": self.sizes.cd_tol})
        if key == "biaxial_md":
            return RunSpec(key, BiaxialCompression(n=n.biaxial), "md", 20_000, 20_000)
        if key == "biaxial_cd":
            return RunSpec(key, BiaxialCompression(n=n.biaxial), "cd", 200, 250, cd)
        if key.startswith("uniaxial_cd_mu"):
            mu = float(key.removeprefix("uniaxial_cd_mu"))
            return RunSpec(key, UniaxialCompression(n=n.uniaxial, mu=mu), "cd", 200, 250, cd)
        if key.startswith("shear_cd_"):
            system = key.removeprefix("shear_cd_")
            # records every 0.01 of strain: the CD step is the protocol's (contactopt.contact.engine.cd_time_step)
            proto = BiaxialShear(system=system, n=n.shear)
            prep = proto.prepare
            dt = cd_time_step(prep.r_min + prep.r_max, prep.density, SHEAR_SYSTEMS[system])
            proto = replace(proto, record_every=max(1, int(round(0.01 / (proto.strain_rate * dt)))))
            return RunSpec(key, proto, "cd", 200, 250, cd)
        if key == "simple_shear_md":
            return RunSpec(key, SimpleShear(n=n.simple_shear, periods=n.periods), "md", 50_000, 50_000)
        raise OptionError(f"reproduce: unknown run {key!r}")

    def biaxial(self, engine: str) -> Run:
        return self.runs.get(self.spec(f"biaxial_{engine}"))

    def uniaxial(self, mu: float) -> Run:
        return self.runs.get(self.spec(f"uniaxial_cd_mu{mu:g}"))

    def shear(self, system: str) -> Run:
        return self.runs.get(self.spec(f"shear_cd_{system}"))

    def simple_shear(self) -> Run:
        return self.runs.get(self.spec("simple_shear_md"))

    def figure(self, name: str) -> Path:
        return self.out / f"{name}.png"


# --- measured rows ---------------------------------------------------------------------------------
def _err(fit: FitResult, key: str) -> float:
    return float(fit.stderr.get(key, math.nan))


def _stderr(v: np.ndarray) -> float:
    """Standard error of the mean over records (NaN for one record)."""
    return float(np.std(v, ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan


def _tail_note(fit: FitResult) -> str:
    if not fit.defined:
        return fit.message
    return "; ".join(fit.warnings) if fit.warnings else f"{fit.n_used} contacts above <N>"


def distribution_rows(x: Any, system: str, paper_beta: str = "~1.4", static: bool = True
                      ) -> tuple[list[Row], list[FitResult]]:
    """beta of the exponential tail, the weak-force fraction and (static) the weak branch's alpha."""
    tail = fit_exponential_tail(x)
    weak = fit_power_law(x)
    ws = weak_strong(x, 1.0, alpha=weak.params.get("alpha"), beta=tail.params.get("beta"))
    n = normalised(x).size
    p_w = ws.weak_fraction
    rows = [
        Row("beta (exponential tail, N > <N>)", system, tail["beta"], _err(tail, "beta"), paper_beta,
            ACCEPT["beta"], tail.fit_range, tail.n_used, _tail_note(tail), "bootstrap"),
        Row("weak fraction (N < <N>)", system, p_w, math.sqrt(p_w * (1 - p_w) / n) if n else math.nan, "~0.6",
            ACCEPT["weak_fraction"], (0.0, 1.0), n, "", "counting"),
    ]
    if static:
        rows.append(Row("alpha (weak branch N^-alpha; 0 = uniform)", system, weak["alpha"], _err(weak, "alpha"),
                        "~0 (nearly uniform)", ACCEPT["alpha_static"], weak.fit_range, weak.n_used,
                        weak.message, "bootstrap"))
    return rows, [f for f in (tail, weak) if f.defined]


def _static_rows(run: Run, system: str) -> list[Row]:
    check = run.info.get("check", "")
    status = run.info.get("status", "")
    net = run.network
    z = coordination(net, force_carrying(net))["z"]
    return [Row("force-carrying z", system, float(z), n=net.n_particles,
                note=f"{status}: {check}" if check else str(status))]


def _chains(net: ContactNetwork, path: Path, title: str) -> str:
    big = net.n_particles > 2000
    ax = cp.plot_force_chains(net, ax=cp.new_axes((11.0, 8.0) if big else cp.FIGSIZE), outlines=not big,
                              title=title)
    return str(cp.save_figure(ax, path))


def _pdf(samples: dict[str, Any], fits: dict[str, list[FitResult]], path: Path, scale: str, title: str) -> str:
    ax = cp.plot_distribution(samples, scale=scale, fits=fits, title=title)
    return str(cp.save_figure(ax, path))


# --- the figures -----------------------------------------------------------------------------------
def fig1(ctx: Context) -> Section:
    run = ctx.biaxial("cd")
    sec = Section("fig1", f"Normal forces in a packing of {run.network.n_particles} disks compressed biaxially (CD)")
    sec.rows += _static_rows(run, "CD biaxial")
    sec.figures.append(_chains(run.network, ctx.figure("fig1_force_chains"),
                               f"CD biaxial compression, {run.network.n_particles} disks"))
    sec.networks.append(str(ctx.runs.out / "networks" / "biaxial_cd.npz"))
    return sec


def fig2(ctx: Context) -> Section:
    runs = {"CD": ctx.biaxial("cd"), "MD": ctx.biaxial("md")}
    n = runs["CD"].network.n_particles
    sec = Section("fig2", f"P(N/<N>) of a 2D packing of {n} disks at static equilibrium, CD and MD")
    samples, fits = {}, {}
    for label, run in runs.items():
        smp = force_sample(run.network)
        rows, f = distribution_rows(smp, f"{label} biaxial")
        sec.rows += _static_rows(run, f"{label} biaxial") + rows
        samples[label], fits[label] = smp, [f[0]] if f else []
        sec.networks.append(str(ctx.runs.out / "networks" / f"biaxial_{label.lower()}.npz"))
    for scale in ("linlog", "loglog"):
        sec.figures.append(_pdf(samples, fits, ctx.figure(f"fig2_distribution_{scale}"), scale,
                                f"2D biaxial compression, {n} disks, CD and MD"))
    return sec


def fig3(ctx: Context) -> Section:
    runs = {mu: ctx.uniaxial(mu) for mu in (0.1, 0.4)}
    n = runs[0.4].network.n_particles
    sec = Section("fig3", f"P(N/<N>) of two 3D packings of {n} spheres in a cylinder, mu = 0.1 and 0.4 (CD)")
    samples, fits = {}, {}
    for mu, run in runs.items():
        smp = force_sample(run.network)
        rows, f = distribution_rows(smp, f"CD 3D mu = {mu:g}")
        sec.rows += _static_rows(run, f"CD 3D mu = {mu:g}") + rows
        samples[f"mu = {mu:g}"], fits[f"mu = {mu:g}"] = smp, [f[0]] if f else []
        sec.networks.append(str(ctx.runs.out / "networks" / f"uniaxial_cd_mu{mu:g}.npz"))
    sec.figures.append(_pdf(samples, fits, ctx.figure("fig3_distribution"), "linlog",
                            f"3D uniaxial compression in a cylinder, {n} spheres"))
    return sec


def fig4(ctx: Context) -> Section:
    run = ctx.uniaxial(0.4)
    net = run.network
    sec = Section("fig4", "Normal forces in a thin layer inside a 3D packing (CD, mu = 0.4)")
    ax = cp.plot_force_layer(net, ax=cp.new_axes((8.0, 8.0)), title=f"{net.n_particles} spheres, mu = 0.4")
    sec.figures.append(str(cp.save_figure(ax, ctx.figure("fig4_force_layer"))))
    sec.rows += _static_rows(run, "CD 3D mu = 0.4")
    return sec


def fig5(ctx: Context) -> Section:
    run = ctx.uniaxial(0.4)
    smp = force_sample(run.network)
    fit = fit_mueth(smp)
    sec = Section("fig5", "P(N/<N>) of a 3D packing fitted by a (1 - b e^{-N^2}) e^{-beta N} (Mueth et al.)")
    sys_ = "CD 3D mu = 0.4"
    sec.rows += [
        Row("Mueth b", sys_, fit["b"], _err(fit, "b"), "0.6", ACCEPT["mueth_b"], fit.fit_range, fit.n_used,
            fit.message, "bootstrap"),
        Row("Mueth beta", sys_, fit["beta"], _err(fit, "beta"), "1.35", ACCEPT["mueth_beta"], fit.fit_range,
            fit.n_used, fit.message, "bootstrap"),
        Row("Mueth a", sys_, fit["a"], _err(fit, "a"), "-", None, fit.fit_range, fit.n_used, "", "bootstrap"),
    ]
    sec.figures.append(_pdf({"mu = 0.4": smp}, {"mu = 0.4": [fit] if fit.defined else []},
                            ctx.figure("fig5_mueth"), "linlog", "3D packing, mu = 0.4, Mueth et al. fit"))
    return sec


def _shear_pool(run: Run) -> tuple[list[ContactNetwork], np.ndarray, list[float]]:
    recs = [r for r in run.records if SHEAR_WINDOW[0] <= float(r.meta.get("strain", -1.0)) <= SHEAR_WINDOW[1]]
    x = [force_sample(r).x for r in recs]
    z = [float(r.meta["z_force_carrying"]) for r in recs]
    return recs, (np.concatenate(x) if x else np.empty(0)), z


def fig6(ctx: Context) -> Section:
    run = ctx.shear("A")
    recs, _, _ = _shear_pool(run)
    net = recs[-1] if recs else run.network
    sec = Section("fig6", f"Normal forces in a system of {net.n_particles} disks biaxially sheared (CD, system A)")
    sec.figures.append(_chains(net, ctx.figure("fig6_force_chains"),
                               f"CD biaxial shear A, strain {float(net.meta.get('strain', math.nan)):.2f}"))
    return sec


def fig7(ctx: Context) -> Section:
    n = ctx.sizes.shear
    sec = Section("fig7", f"P(N/<N>) of three 2D packings of {n} disks out of equilibrium by fast shearing (CD)")
    samples: dict[str, Any] = {}
    fits: dict[str, list[FitResult]] = {}
    table = []
    for system in ("A", "B", "C"):
        run = ctx.shear(system)
        recs, x, z = _shear_pool(run)
        label = f"{system} (p = {SHEAR_SYSTEMS[system]:g} N/m)"
        if not recs:
            sec.notes.append(f"system {system}: no network recorded at strains {SHEAR_WINDOW}; "
                             f"the run ended at strain {float(run.network.meta.get('strain', math.nan)):.3f}")
            continue
        zm, ze = float(np.mean(z)), _stderr(np.asarray(z))
        lo, hi = ACCEPT["z"]
        sec.rows.append(Row("force-carrying z", f"CD shear {system}", zm, ze, f"{SHEAR_Z[system]}",
                            (SHEAR_Z[system] + lo, SHEAR_Z[system] + hi), SHEAR_WINDOW, len(recs),
                            f"mean over {len(recs)} records at strains {SHEAR_WINDOW[0]}-{SHEAR_WINDOW[1]}",
                            "records"))
        tail = fit_exponential_tail(x)
        weak = fit_power_law(x)
        two = fit_two_branch(x)
        paper_beta = {"A": "1.4", "B": "between 1.4 and 1", "C": "1"}[system]
        accept_beta = (1.1, 1.7) if system == "A" else ((0.7, 1.3) if system == "C" else (0.7, 1.7))
        sec.rows += [
            Row("beta (exponential tail)", f"CD shear {system}", tail["beta"], _err(tail, "beta"), paper_beta,
                accept_beta, tail.fit_range, tail.n_used, _tail_note(tail), "bootstrap"),
            Row("alpha (weak forces N^-alpha)", f"CD shear {system}", weak["alpha"], _err(weak, "alpha"),
                "> 0, growing A -> C", None, weak.fit_range, weak.n_used, weak.message, "bootstrap"),
        ]
        if two.defined:
            table.append({"system": system, "alpha (joint)": two["alpha"], "beta (joint)": two["beta"],
                          "beta^2": two["beta"] ** 2, "(1-alpha)(2-alpha)": two.derived.get("eq5_rhs", math.nan),
                          "Eq. 5 relative residual": two.derived.get("eq5_relative_residual", math.nan)})
        samples[label], fits[label] = x, [f for f in (tail, weak) if f.defined]
    if table:
        sec.tables["Eq. 5, beta^2 = (1 - alpha)(2 - alpha), from the joint two-branch fit (Eqs. 3-4)"] = table
    if samples:
        sec.figures.append(_pdf(samples, fits, ctx.figure("fig7_distribution_loglog"), "loglog",
                                f"CD biaxial shear, {n} disks, strains {SHEAR_WINDOW[0]}-{SHEAR_WINDOW[1]}"))
        sec.figures.append(_pdf(samples, {k: v[:1] for k, v in fits.items()},
                                ctx.figure("fig7_distribution_linlog"), "linlog",
                                f"CD biaxial shear, {n} disks"))
    off = [r.system[-1] for r in sec.rows if r.quantity == "force-carrying z" and r.agrees is False]
    if off:
        sec.notes.append(f"z of {', '.join(off)} outside the paper's: the pressures of A, B, C "
                         f"({', '.join(f'{k} {v:g} N/m' for k, v in SHEAR_SYSTEMS.items())}, "
                         "contactopt.md.protocols.SHEAR_SYSTEMS) were calibrated on the force-carrying z of MD "
                         "runs of 3000 disks, where z falls later and less than in smaller systems; by contact "
                         f"dynamics (rigid disks) at {n} disks the same pressures give the z above, and beta "
                         "follows z (the paper's trend: beta falls as z falls)")
    a = [r.value for r in sec.rows if r.quantity.startswith("alpha")]
    if len(a) == 3:
        sec.notes.append("alpha A -> C: " + ", ".join(f"{v:.2f}" for v in a)
                         + (" (grows, as in the paper)" if a[0] < a[1] < a[2] else " (does not grow monotonically "
                                                                                     "as in the paper)"))
    return sec


def fig8(ctx: Context) -> Section:
    nx, ny = ctx.sizes.lattice
    net = fig8_network(nx=nx, ny=ny, seed=ctx.runs.seed)
    sec = Section("fig8", f"Normal forces in {net.n_particles} equal disks on a triangular contact network, "
                          "by the transfer relaxation")
    t0 = time.perf_counter()
    relax = solve_static(net, formulation="nnls", method="transfer", tol=FIG8_PRECISION)
    sec.notes.append(f"transfer relaxation from zero forces to {FIG8_PRECISION:g} <N>: {relax.status.value}, "
                     f"{relax.iterations} sweeps, {time.perf_counter() - t0:.1f} s "
                     f"(paper: 'not more than half an hour' for 15 000 disks), equilibrium residual "
                     f"{relax.equilibrium_residual():.2e} <N>")
    selections = {
        "transfer (from zero forces)": relax,
        "clarabel feasibility (interior point)": solve_static(net, formulation="feasibility", method="clarabel"),
        "min_norm (unique)": solve_static(net, formulation="min_norm", method="clarabel"),
        "highs feasibility (LP vertex)": solve_static(net, formulation="feasibility", method="highs"),
    }
    table: list[dict[str, Any]] = []
    betas: list[float] = []
    samples, fits = {}, {}
    for name, res in selections.items():
        solved = res.status.value in ("solved", "inaccurate")
        if not solved:
            sec.notes.append(f"{name}: {res.status.value}")
            continue
        smp = force_sample(net, res.r)
        rows, f = distribution_rows(smp, name)
        sec.rows += rows
        tail = f[0] if f else None
        table.append({"selection": name, "status": res.status.value, "residual / <N>": res.equilibrium_residual(),
                      "beta": tail["beta"] if tail else math.nan,
                      "beta stderr": _err(tail, "beta") if tail else math.nan,
                      "weak fraction": rows[1].value, "contacts with N > 0": smp.x.size})
        samples[name.split(" (")[0]], fits[name.split(" (")[0]] = smp, f[:1]
        if tail is not None:
            betas.append(tail["beta"])
    if betas:
        sec.rows.append(Row("beta spread over the selections (max - min)", "Fig. 8 lattice",
                            max(betas) - min(betas), n=len(betas),
                            note="which member of the admissible set is taken changes the tail", error_kind="set"))
    sec.tables["beta of each member of the admissible set a method selects"] = table
    rng = np.random.default_rng(ctx.runs.seed)
    pp = np.flatnonzero(net.pairs[:, 1] < net.n_particles)
    pick = np.sort(rng.choice(pp, size=min(ctx.sizes.bounds_sample, pp.size), replace=False))
    t0 = time.perf_counter()
    last = [t0]

    def show(p: dict[str, Any]) -> None:  # a line every 30 s: 2 LPs per contact take minutes at the paper's size
        if time.perf_counter() - last[0] >= 30.0:
            last[0] = time.perf_counter()
            left = "?" if p["remaining"] is None else f"{p['remaining']:.0f} s"
            ctx.log(f"fig8: force bounds {p['done']}/{p['total']} contacts, {p['elapsed']:.0f} s, ~{left} left")

    fb = force_bounds(net, contacts=pick, progress=show)
    mean_n = float(np.mean(selections["min_norm (unique)"].r[:, 0]))
    width = (fb.hi[pick] - fb.lo[pick]) / mean_n
    finite = np.isfinite(width)
    sec.rows.append(Row("force range over the admissible set (hi - lo) / <N> (min_norm's <N>), mean over "
                        "sampled contacts",
                        "Fig. 8 lattice", float(np.mean(width[finite])) if finite.any() else math.nan,
                        float(np.std(width[finite])) if finite.any() else math.nan, n=int(finite.sum()),
                        note=f"{pick.size} particle contacts drawn with seed {ctx.runs.seed}, "
                             f"{int((~finite).sum())} unbounded, {time.perf_counter() - t0:.1f} s", error_kind="set"))
    path = ctx.runs.out / "networks" / "fig8_transfer.npz"
    path.parent.mkdir(parents=True, exist_ok=True)
    sec.networks.append(str(write_npz(relax.network(), path)))
    sec.figures.append(_chains(relax.network(), ctx.figure("fig8_force_chains"),
                               f"transfer relaxation, {net.n_particles} disks"))
    sec.figures.append(_pdf(samples, fits, ctx.figure("fig8_distribution"), "linlog",
                            f"Fig. 8 lattice, {net.n_particles} disks: members of the admissible set"))
    return sec


def fig9(ctx: Context) -> Section:
    run = ctx.simple_shear()
    recs = run.records or [run.network]
    sec = Section("fig9", f"Contribution of the forces below xi to q/p in MD simple shear ({recs[0].n_particles} "
                          f"disks, Lees-Edwards, {len(recs)} recorded networks)")
    top = min(float(force_sample(r).x.max()) for r in recs)
    grid = np.linspace(0.0, top, 201)
    curves = [shear_contribution(r, xi=grid) for r in recs]
    mean = {k: np.nanmean([getattr(c, k) for c in curves], axis=0) for k in ("p_below", "q_below", "fabric_below")}
    qp = float(np.mean([c.q_over_p for c in curves]))
    avg = ShearCurve(grid, mean["p_below"], mean["q_below"], mean["fabric_below"],
                     np.rint(np.mean([c.n_below for c in curves], axis=0)).astype(np.int64), qp)
    at1 = [c.at(1.0) for c in curves]
    share = np.array([a["q_below"] / c.q_over_p for a, c in zip(at1, curves)])
    pw = np.array([a["p_below"] for a in at1])
    sec.rows += [
        Row("q/p", "MD simple shear", qp, _stderr(np.array([c.q_over_p for c in curves])), "-", n=len(recs),
            error_kind="records"),
        Row("share of q/p carried by N < <N>: q(1)/q", "MD simple shear", float(share.mean()), _stderr(share),
            "~0 (weak forces carry no shear stress)", ACCEPT["weak_q_share"], (0.0, 1.0), len(recs),
            "", "records"),
        Row("share of p carried by N < <N>: p(1)/p", "MD simple shear", float(pw.mean()), _stderr(pw), "-",
            n=len(recs), error_kind="records"),
    ]
    ax = cp.plot_shear_contribution(avg, title=f"MD simple shear, mean of {len(recs)} networks")
    sec.figures.append(str(cp.save_figure(ax, ctx.figure("fig9_q_over_p"))))
    return sec


def eq89(ctx: Context) -> Section:
    sec = Section("eq89", "Eqs. 8-9 on every static packing: p = n_c <l N>/d and p_w/p")
    packings: dict[str, ContactNetwork] = {"CD biaxial": ctx.biaxial("cd").network,
                                           "MD biaxial": ctx.biaxial("md").network}
    for mu in (0.1, 0.4):
        packings[f"CD 3D mu = {mu:g}"] = ctx.uniaxial(mu).network
    for name, net in packings.items():
        smp = force_sample(net)
        e8 = pressure_from_mean_force(net, sample=smp)
        sec.rows.append(Row("Eq. 8: p_eq8 / p - 1", name, e8["relative_error_eq8"], paper="0",
                            accept=ACCEPT["eq8"], n=smp.x.size,
                            note=f"<lN>/(<l><N>) - 1 = {e8['lN_correlation']:.3f} (the paper's n_c <l><N> drops it)"))
        tail, weak = fit_exponential_tail(smp), fit_power_law(smp)
        a, b = weak["alpha"], tail["beta"]
        ws = weak_strong(smp, 1.0)
        sec.rows += [
            Row("p_w/p measured (sum of N below <N>)", name, ws.pressure_share, paper="~0.29",
                accept=ACCEPT["pw_over_p"], n=smp.x.size),
            Row("p_w/p predicted, general (alpha, beta fitted)", name, two_branch_pressure_share(a, b),
                paper="~0.29", accept=ACCEPT["pw_over_p"], n=smp.x.size, note=f"alpha {a:.2f}, beta {b:.2f}"),
            Row("p_w/p predicted, Eq. 9", name, two_branch_weak_moment(a, b), paper="~0.29",
                accept=ACCEPT["pw_over_p"], n=smp.x.size, note="holds on the curve of Eq. 5"),
        ]
    return sec


FIGURES: dict[str, Callable[[Context], Section]] = {
    "fig1": fig1, "fig2": fig2, "fig3": fig3, "fig4": fig4, "fig5": fig5, "fig6": fig6, "fig7": fig7,
    "fig8": fig8, "fig9": fig9, "eq89": eq89,
}
"""The figures ``contactopt reproduce`` knows, in the paper's order."""

_STATIC = ["biaxial_cd", "biaxial_md", "uniaxial_cd_mu0.1", "uniaxial_cd_mu0.4"]
FIGURE_RUNS: dict[str, list[str]] = {
    "fig1": ["biaxial_cd"], "fig2": ["biaxial_cd", "biaxial_md"], "fig3": _STATIC[2:], "fig4": _STATIC[3:],
    "fig5": _STATIC[3:], "fig6": ["shear_cd_A"], "fig7": ["shear_cd_A", "shear_cd_B", "shear_cd_C"], "fig8": [],
    "fig9": ["simple_shear_md"], "eq89": _STATIC,
}
"""The runs (:meth:`Context.spec` keys) each figure reads, so that they can be made first, in parallel."""
