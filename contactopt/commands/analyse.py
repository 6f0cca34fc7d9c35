"""``contactopt analyse FILE``: force-network statistics of a network file with forces.

Prints a table (or, with ``--json``, one JSON object) of everything
:mod:`contactopt.distribution` and :mod:`contactopt.stress` measure, and with
``--figures DIR`` writes the figures of :mod:`contactopt.plotting` there.
NaN and infinite values are written as ``null`` in JSON. Forces and stresses
carry the network's units (``force_unit``, ``stress_unit``: LMGC90 2D forces
are per unit thickness, N/m, and their stresses Pa).

``--friction`` / ``--no-friction`` choose the rattler rule of the coordination
numbers (default: as the input says, friction when its mu > 0 came from a
source). ``--detect`` finds the contacts from the positions (for a file of
particles only, e.g. a LAMMPS data file) and solves their forces with
:func:`contactopt.solve_static`'s defaults (``nnls``, tol 1e-6) before
analysing them; for other solver choices use ``contactopt solve --detect
--out FILE`` and analyse FILE. A network without forces, or whose solve on
the detected contacts does not succeed, exits with status 2.

JSON keys
---------
``file``
    The path given.
``network``
    ``dim``, ``n_particles``, ``n_boundaries``, ``n_contacts``, ``periodic``.
``force_unit``, ``stress_unit``
    Units of the forces (``mean_force``, ...) and stresses (``sigma``, ``p``,
    ``q``, ...) below.
``friction``
    ``enabled``, ``requested`` (true, false, or null: as the input says),
    ``mu_source``, ``mu_min``, ``mu_max``, ``reason``.
``detected``
    Whether ``--detect`` found the contacts (the forces are then solved:
    ``solve``, :meth:`StaticResult.summary`; null otherwise).
``options``
    ``xi``, ``exclude_walls``, ``floor``, ``x_min``, ``n_boot``, ``seed``, ``volume``.
``sample``
    Which contacts enter ``<N>`` (:class:`contactopt.distribution.ForceSample`):
    ``n_used``, ``mean_force`` (force unit), ``n_contacts``, ``n_wall_excluded``,
    ``n_below_floor``, ``n_negative``, ``floor``, ``exclude_walls``.
``coordination``
    ``geometric`` and ``force_carrying``, each
    :func:`contactopt.structure.coordination` (``z``, ``z_nonrattler``,
    ``n_contacts_pp``, ``n_contacts_wall``, ``n_rattlers``).
``histograms``
    ``linear`` and ``log``: ``edges``, ``centres``, ``counts``, ``density``,
    ``density_err``, ``n``, ``scale`` (of ``N/<N>``).
``fits``
    ``exponential_tail`` (Eq. 1, ``beta``), ``power_law`` (``alpha`` below 1),
    ``mueth`` (Eq. 2: ``a``, ``b``, ``beta``), ``two_branch`` (Eqs. 3-4:
    ``alpha``, ``beta``, ``k``; ``derived``: ``k_eq4``, ``eq5_beta_squared``,
    ``eq5_rhs``, ``eq5_relative_residual``, ``eq5_beta``, with bootstrap
    spreads in ``derived_stderr``), ``exponential``;
    each with ``params``, ``stderr`` (seeded bootstrap), ``ci``,
    ``fit_range``, ``n_used``, ``n_boot``, ``seed``, ``log_likelihood``,
    ``aic``, ``n_params``, ``defined``, ``message``.
``model_comparison``
    ``criterion``, ``aic``, ``delta_aic``, ``best``, ``indistinguishable``, ``message``.
``weak_strong``
    :class:`contactopt.distribution.WeakStrong` at ``xi`` with alpha from
    ``power_law`` and beta from ``exponential_tail``: ``xi``, ``n_weak``,
    ``n_strong``, ``weak_fraction``, ``pressure_share`` (measured sum of N),
    ``predicted_eq9``, ``predicted_general``, ``alpha``, ``beta``, ``message``;
    plus ``predicted_eq9_two_branch`` and ``predicted_general_two_branch``
    from the joint fit.
``strong_network``
    :func:`contactopt.distribution.strong_network`.
``stress``
    :class:`contactopt.stress.StressState`: ``sigma``, ``asymmetry``, ``p``,
    ``q``, ``q_over_p``, ``principal_values``, ``principal_directions``,
    ``major_angle_deg``, ``volume``, ``volume_method``.
``eq8``
    :func:`contactopt.stress.pressure_from_mean_force`.
``fabric``
    :func:`contactopt.stress.fabric_split` at ``xi``.
``shear_contribution``
    ``q_over_p``, ``at_xi`` (:meth:`ShearCurve.at`), ``message``, and
    ``curve`` (``xi``, ``p_below``, ``q_below``, ``fabric_below``, ``n_below``).
``backbone``
    With ``--backbone``: :meth:`contactopt.Backbone.summary` of the
    load-bearing backbone (:func:`contactopt.backbone`, friction as above;
    null otherwise). Its ``statistics`` give P(N/<N>) and the weak fraction
    with the removed part (the file's forces) and without it (the backbone's
    solved forces); ``--figures`` then also writes ``backbone.png``, the
    force picture with the removed particles marked.
``figures``
    Paths written (empty without ``--figures``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np

from ..distribution import (
    X_MIN,
    compare_models,
    fit_exponential_tail,
    fit_power_law,
    force_sample,
    histogram,
    strong_network,
    two_branch_pressure_share,
    two_branch_weak_moment,
    weak_strong,
)
from ..errors import NetworkError
from ..io._files import strict_json
from ..network import ContactNetwork
from ..stress import fabric_split, pressure_from_mean_force, shear_contribution, stress_state
from ..structure import FORCE_FLOOR, coordination, force_carrying, geometric_contacts
from ._format import num
from ._input import (
    add_detect_arguments,
    add_friction_argument,
    add_input_arguments,
    describe_friction,
    detect,
    read_input,
    require_contacts,
    require_load,
    resolve_friction,
)

__all__ = ["HELP", "add_arguments", "run", "analyse_network", "format_report", "write_figures"]

HELP = "force-network statistics (P(N/<N>), fits, weak/strong, stress, q/p) of a network file"


def add_arguments(p: argparse.ArgumentParser) -> None:
    add_input_arguments(p, "network file(s) or DEM export folder, with forces (any format contactopt.read knows)")
    p.add_argument("--json", action="store_true", help="print one JSON object (keys in the module docs)")
    add_friction_argument(p)
    add_detect_arguments(p)
    p.add_argument("--figures", metavar="DIR", default=None, help="write the figures into DIR")
    p.add_argument("--figure-format", choices=("png", "pdf"), default="png", help="figure file type (default png)")
    p.add_argument("--xi", type=float, default=1.0, help="weak/strong threshold in units of <N> (default 1)")
    p.add_argument("--exclude-walls", action="store_true", help="leave wall contacts out of P(N) and <N>")
    p.add_argument("--floor", type=float, default=FORCE_FLOOR,
                   help=f"forces <= floor * <N+> are left out (reported; default {FORCE_FLOOR:g})")
    p.add_argument("--x-min", type=float, default=X_MIN, help=f"lower end of the fit ranges (default {X_MIN:g})")
    p.add_argument("--n-boot", type=int, default=200, help="bootstrap resamples per fit (default 200)")
    p.add_argument("--seed", type=int, default=0, help="bootstrap seed (default 0)")
    p.add_argument("--backbone", action="store_true",
                   help="also find the load-bearing backbone (contactopt solve --backbone) and report it")
    p.add_argument("--volume", default="auto",
                   help="stress volume: auto, cell, cylinder, box, hull or a number (default auto)")


def _volume(spec: str) -> str | float:
    try:
        return float(spec)
    except ValueError:
        return spec


def analyse_network(
    network: ContactNetwork,
    xi: float = 1.0,
    exclude_walls: bool = False,
    floor: float = FORCE_FLOOR,
    x_min: float = X_MIN,
    n_boot: int = 200,
    seed: int = 0,
    volume: str | float = "auto",
    friction: bool | None = None,
) -> dict[str, Any]:
    """Every statistic of ``contactopt analyse`` as a dict (keys in the module docstring, without
    ``file``, ``friction``, ``detected``, ``solve`` and ``figures``; values may be NaN, which :func:`run`
    writes as null).

    ``friction`` selects the rattler rule of the coordination numbers
    (:meth:`ContactNetwork.resolve_friction`: None is as the network says).
    """
    fr = network.resolve_friction(friction, "analyse_network")
    smp = force_sample(network, exclude_walls=exclude_walls, floor=floor)
    tail = fit_exponential_tail(smp, n_boot=n_boot, seed=seed)
    weak = fit_power_law(smp, x_min=x_min, n_boot=n_boot, seed=seed)
    cmp = compare_models(smp, x_min=x_min, n_boot=n_boot, seed=seed)
    two = cmp.fits["two_branch"]
    ws = weak_strong(smp, xi, alpha=weak.params.get("alpha"), beta=tail.params.get("beta"))
    ws_d = ws.as_dict()
    a2, b2 = two.params.get("alpha", math.nan), two.params.get("beta", math.nan)
    ws_d["predicted_eq9_two_branch"] = two_branch_weak_moment(a2, b2) if xi == 1.0 and two.defined else math.nan
    ws_d["predicted_general_two_branch"] = two_branch_pressure_share(a2, b2, xi) if two.defined else math.nan
    curve = shear_contribution(network, xi=None, volume=volume, exclude_walls=exclude_walls, floor=floor)
    return {
        "network": {"dim": network.dim, "n_particles": network.n_particles, "n_boundaries": network.n_boundaries,
                    "n_contacts": network.n_contacts, "periodic": network.cell is not None},
        "force_unit": network.force_unit,
        "stress_unit": network.stress_unit,
        "options": {"xi": xi, "exclude_walls": exclude_walls, "floor": floor, "x_min": x_min, "n_boot": n_boot,
                    "seed": seed, "volume": volume},
        "sample": smp.as_dict(),
        "coordination": {
            "geometric": coordination(network, geometric_contacts(network), friction=fr),
            "force_carrying": coordination(network, force_carrying(network, floor=floor), friction=fr),
        },
        "histograms": {"linear": histogram(smp, scale="linear").as_dict(), "log": histogram(smp, scale="log").as_dict()},
        "fits": {"exponential_tail": tail.as_dict(), "power_law": weak.as_dict(),
                 **{k: f.as_dict() for k, f in cmp.fits.items()}},
        "model_comparison": cmp.as_dict(),
        "weak_strong": ws_d,
        "strong_network": strong_network(network, smp, xi),
        "stress": stress_state(network, volume=volume).as_dict(),
        "eq8": pressure_from_mean_force(network, volume=volume, sample=smp),
        "fabric": fabric_split(network, xi=xi, exclude_walls=exclude_walls, floor=floor, volume=volume),
        "shear_contribution": {"q_over_p": curve.q_over_p, "at_xi": curve.at(xi), "message": curve.message,
                               "curve": {k: v.tolist() for k, v in (("xi", curve.xi), ("p_below", curve.p_below),
                                                                    ("q_below", curve.q_below),
                                                                    ("fabric_below", curve.fabric_below),
                                                                    ("n_below", curve.n_below))}},
    }


def write_figures(network: ContactNetwork, report: dict[str, Any], folder: str | Path, fmt: str = "png"
                  ) -> list[str]:
    """Write the force picture, P(N/<N>) (lin-log, log-log), q/p vs xi and the fabric rose into ``folder``."""
    from .. import plotting as cp
    from ..distribution import FitResult

    opts = report["options"]
    out = Path(folder)
    smp = force_sample(network, exclude_walls=opts["exclude_walls"], floor=opts["floor"])
    paths = []
    big = network.n_particles > 2000
    size = (11.0, 8.0) if big else cp.FIGSIZE
    if network.dim == 2:
        ax = cp.plot_force_chains(network, ax=cp.new_axes(size), outlines=not big, floor=opts["floor"])
        paths.append(cp.save_figure(ax, out / f"force_chains.{fmt}"))
    else:
        ax = cp.plot_force_layer(network, ax=cp.new_axes(size), floor=opts["floor"])
        paths.append(cp.save_figure(ax, out / f"force_layer.{fmt}"))
    fits = [FitResult(**_fit_kwargs(report["fits"][k])) for k in ("exponential_tail", "power_law", "two_branch")]
    fits = [f for f in fits if f.defined]
    for scale in ("linlog", "loglog"):
        ax = cp.plot_distribution({"contacts": smp}, scale=scale, fits={"contacts": fits},
                                  title=f"P(N/⟨N⟩), ⟨N⟩ = {num(smp.mean_force)} {network.force_unit}")
        paths.append(cp.save_figure(ax, out / f"distribution_{scale}.{fmt}"))
    curve = shear_contribution(network, volume=opts["volume"], exclude_walls=opts["exclude_walls"],
                               floor=opts["floor"])
    paths.append(cp.save_figure(cp.plot_shear_contribution(curve), out / f"q_over_p.{fmt}"))
    plane = (0, 1) if network.dim == 2 else (0, 2)
    ax = cp.plot_fabric_rose(network, xi=opts["xi"], plane=plane, floor=opts["floor"])
    paths.append(cp.save_figure(ax, out / f"fabric_rose.{fmt}"))
    return [str(p) for p in paths]


def _fit_kwargs(d: dict[str, Any]) -> dict[str, Any]:
    kw = dict(d)
    kw["ci"] = {k: tuple(v) for k, v in kw["ci"].items()}
    kw["fit_range"] = tuple(kw["fit_range"])
    return kw


def _pm(fit: dict[str, Any], key: str) -> str:
    if not fit["defined"]:
        return "undefined"
    return f"{num(fit['params'][key])} ± {num(fit['stderr'].get(key))}"


def format_report(rep: dict[str, Any]) -> str:
    """The readable table printed by ``contactopt analyse``."""
    s, f, ws, st, e8, fab, sc = (rep["sample"], rep["fits"], rep["weak_strong"], rep["stress"], rep["eq8"],
                                 rep["fabric"], rep["shear_contribution"])
    net, cg, cf, sn = rep["network"], rep["coordination"]["geometric"], rep["coordination"]["force_carrying"], \
        rep["strong_network"]
    fu, su = rep["force_unit"], rep["stress_unit"]
    L: list[str] = []

    def row(name: str, value: str) -> None:
        L.append(f"  {name:<38} {value}")

    L.append(f"network: {net['dim']}D, {net['n_particles']} particles, {net['n_boundaries']} boundary bodies, "
             f"{net['n_contacts']} contacts{' (periodic)' if net['periodic'] else ''}")
    if "friction" in rep:
        L.append(describe_friction(rep["friction"]))
    if rep.get("solve"):
        sv = rep["solve"]
        L.append(f"forces solved on the detected contacts: {sv['method']}/{sv['formulation']} {sv['status']}, "
                 f"residual {num(sv['equilibrium_residual'], '.2e')} <N>")
    L.append("contacts in the statistics")
    row("used (force-carrying)", f"{s['n_used']} of {s['n_contacts']}")
    row("below the floor", f"{s['n_below_floor']} (floor {s['floor']:g} <N+>, {s['n_negative']} negative)")
    row("wall contacts excluded", f"{s['n_wall_excluded']}")
    row("<N>", f"{num(s['mean_force'])} {fu}")
    L.append("coordination (particle-particle)")
    row("z geometric / non-rattlers", f"{num(cg['z'], '.3f')} / {num(cg['z_nonrattler'], '.3f')} "
        f"({int(cg['n_rattlers'])} rattlers)")
    row("z force-carrying / non-rattlers", f"{num(cf['z'], '.3f')} / {num(cf['z_nonrattler'], '.3f')} "
        f"({int(cf['n_rattlers'])} rattlers)")
    L.append("fits of P(N/<N>) (value ± bootstrap s.d.; range of N/<N>)")
    t, w, m, tb = f["exponential_tail"], f["power_law"], f["mueth"], f["two_branch"]
    row("Eq. 1 tail beta", f"{_pm(t, 'beta')}  [{t['fit_range'][0]:g}, inf)  n={t['n_used']}")
    row("weak power law alpha", f"{_pm(w, 'alpha')}  [{w['fit_range'][0]:g}, {w['fit_range'][1]:g})  n={w['n_used']}")
    row("Eq. 2 Mueth b, beta", f"{_pm(m, 'b')}, {_pm(m, 'beta')}")
    row("Eqs. 3-4 alpha, beta", f"{_pm(tb, 'alpha')}, {_pm(tb, 'beta')}")
    if tb["defined"]:
        d = tb["derived"]
        row("Eq. 4 k (fit / formula)", f"{num(tb['params']['k'])} / {num(d['k_eq4'])}")
        de = tb["derived_stderr"].get("eq5_relative_residual")
        row("Eq. 5 beta^2 vs (1-alpha)(2-alpha)", f"{num(d['eq5_beta_squared'])} vs {num(d['eq5_rhs'])} "
            f"({num(100 * d['eq5_relative_residual'], '.2g')} ± {num(None if de is None else 100 * de, '.2g')} %)")
    for name in ("exponential_tail", "power_law", "mueth", "two_branch"):
        if f[name]["message"]:
            row(f"  note ({name})", f[name]["message"])
    for msg in dict.fromkeys([*s.get("warnings", []), *(w for fit in f.values() for w in fit.get("warnings", []))]):
        L.append(f"  WARNING: {msg}")
    mc = rep["model_comparison"]
    row("model comparison", f"{mc['message']}  [{mc['criterion']}]")
    row("  delta AIC", ", ".join(f"{k} {num(v, '.1f')}" for k, v in mc["delta_aic"].items()))
    L.append(f"weak / strong at xi = {ws['xi']:g} <N>")
    row("weak fraction", f"{num(ws['weak_fraction'], '.3f')} ({ws['n_weak']} weak, {ws['n_strong']} strong)")
    row("p_w/p measured (sum N)", num(ws["pressure_share"], ".3f"))
    row("p_w/p Eq. 9 / general (separate fits)", f"{num(ws['predicted_eq9'], '.3f')} / "
        f"{num(ws['predicted_general'], '.3f')}")
    row("p_w/p Eq. 9 / general (joint fit)", f"{num(ws['predicted_eq9_two_branch'], '.3f')} / "
        f"{num(ws['predicted_general_two_branch'], '.3f')}")
    if ws["message"]:
        row("  note", ws["message"])
    row("strong network components", f"{sn['n_components']} (largest: {sn['largest_particles']} particles, "
        f"{sn['largest_contacts']} contacts, walls {sn['largest_walls'] or 'none'})")
    row("longest strong chain (contacts)", f"{sn['largest_chain_length']} (diameter of the largest component)")
    L.append(f"stress (Love-Weber, V = {num(st['volume'])} m^{net['dim']} from {st['volume_method']})")
    sig = np.asarray(st["sigma"])
    row(f"sigma ({su}, compression > 0)", "; ".join(" ".join(num(v, '.4g') for v in r) for r in sig))
    row(f"p, q ({su}), q/p", f"{num(st['p'])}, {num(st['q'])}, {num(st['q_over_p'], '.4f')}")
    row(f"principal values ({su})", ", ".join(num(v) for v in st["principal_values"]))
    row("major direction (deg)", num(st["major_angle_deg"], ".1f") + (" from x" if net["dim"] == 2 else " from z"))
    row("Eq. 8 p = n_c <l N>/d", f"{num(e8['p_eq8'])} {su} (error {num(e8['relative_error_eq8'], '.2e')})")
    row("n_c <l><N>/d, l-N correlation", f"{num(e8['p_uncorrelated'])} {su}, {num(e8['lN_correlation'], '.3e')}")
    row("paper's n_c <l><N> (no 1/d)", f"{num(e8['paper_form'])} {su}")
    L.append(f"weak/strong split of stress and fabric at xi = {ws['xi']:g} <N>")
    row("p_w/p, q_w/p (stress)", f"{num(fab.get('p_weak_over_p'), '.3f')}, {num(fab.get('q_weak_over_p'), '.3f')}")
    row("p_s/p, q_s/p (stress)", f"{num(fab.get('p_strong_over_p'), '.3f')}, "
        f"{num(fab.get('q_strong_over_p'), '.3f')}")
    row("fabric anisotropy all / weak / strong", f"{num(fab['aniso'], '.3f')} / {num(fab['aniso_weak'], '.3f')} / "
        f"{num(fab['aniso_strong'], '.3f')}  (q_phi/p_phi, signed on the stress frame)")
    if fab["message"]:
        row("  note", fab["message"])
    row("q(xi)/p at xi, total q/p", f"{num(sc['at_xi']['q_below'], '.4f')}, {num(sc['q_over_p'], '.4f')}")
    if sc["message"]:
        row("  note", sc["message"])
    if rep.get("backbone"):
        bb = rep["backbone"]
        L.append(f"backbone ({bb['method']}, {bb['status']})")
        row("particles kept / removed", f"{bb['n_kept']} / {bb['n_removed']} of {bb['n_particles']}")
        row("contacts kept / removed", f"{bb['n_contacts_kept']} / {bb['n_contacts_removed']}")
        row("reasons", ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in bb["reason_counts"].items() if v)
            or "none")
        row("share of sum N on removed contacts", num(bb["load_share_removed"], ".4f"))
        for key in ("with", "without"):
            st = bb["statistics"].get(key)
            if st:
                row(f"weak fraction {key} the removed part", f"{num(st['weak_fraction'], '.3f')} "
                    f"({st['n']} contacts, <N> = {num(st['mean_force'])} {fu})")
    if rep.get("figures"):
        L.append("figures")
        L.extend(f"  {p}" for p in rep["figures"])
    return "\n".join(L)


def run(args: argparse.Namespace) -> int:
    from ..static import solve_static

    name = " ".join(args.files)
    net = read_input(args.files, args.format_in, args.option)
    solved: dict[str, Any] | None = None
    if args.detect:
        net = detect(net, args.detect_gap)
        require_contacts(net)
    friction, fric = resolve_friction(net, args.friction, args.option)
    if args.detect:
        require_load(net, friction)
        res = solve_static(net, friction=friction)
        solved = res.summary()
        if not res.success:
            raise NetworkError(f"{name}: the forces of the detected contacts could not be solved "
                               f"({res.status.value}: {res.message}); see contactopt solve {name} --detect")
        net = res.network()
    elif net.forces is None:
        raise NetworkError(f"{name}: the network carries no contact forces to analyse; compute them with "
                           f"contactopt solve {name} --out FORCES.npz and analyse FORCES.npz"
                           + ("" if net.n_contacts else ", or pass --detect to find the contacts and solve them"))
    with warnings.catch_warnings():  # the fits' warnings are recorded in the report and printed with it
        warnings.simplefilter("ignore", UserWarning)
        rep = analyse_network(net, xi=args.xi, exclude_walls=args.exclude_walls, floor=args.floor,
                              x_min=args.x_min, n_boot=args.n_boot, seed=args.seed, volume=_volume(args.volume),
                              friction=friction)
    rep = {"file": name, "friction": fric, "detected": bool(args.detect), "solve": solved, **rep}
    bb = None
    rep["backbone"] = None
    if args.backbone:
        from ..static.backbone import backbone

        bb = backbone(net, friction=friction)
        rep["backbone"] = bb.summary()
    rep["figures"] = write_figures(net, rep, args.figures, args.figure_format) if args.figures else []
    if bb is not None and args.figures:
        from .. import plotting as cp

        rep["figures"].append(str(cp.save_figure(cp.plot_backbone(bb), Path(args.figures) /
                                                 f"backbone.{args.figure_format}")))
    if args.json:
        json.dump(strict_json(rep), sys.stdout, indent=1, allow_nan=False)
        sys.stdout.write("\n")
    else:
        print(name)
        print(format_report(rep))
    return 0
