"""Weak and strong networks of a sheared packing
==============================================

Which forces carry the shear? The weak/strong split of the paper's Sec. VI on a small sheared packing.

A few hundred disks (the paper's 2D material, mu = 0.4) are compressed in a periodic cell and sheared
for one period of Lees--Edwards simple shear by molecular dynamics (``contactopt.md.protocols``,
protocol ``SimpleShear``, the paper's Fig. 9 at a small size). Its contact forces are split at the mean
normal force <N>: the *weak* contacts (N < <N>) are the majority, carry a small share of the pressure p
and almost none of the deviatoric stress q, while the *strong* ones (N >= <N>) carry the shear. The
curve is Fig. 9's: the contribution of the forces below xi to p and to q/p as the threshold xi grows.
The paper's shear curve is the average over a long steady state of 4000 disks; one small snapshot is
noisier but shows the same split.

Run: ``python examples/weak_strong_sheared.py [--out DIR] [--n N]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import contactopt as co
from contactopt import plotting
from contactopt.md.protocols import SimpleShear, generate


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument("--out", default="examples_output")
    parser.add_argument("--n", type=int, default=300, help="number of disks (default 300: about 10 s)")
    args = parser.parse_args()

    result = generate(SimpleShear(n=args.n, periods=1), seed=1, progress_every=0)
    net = result.network
    print(f"sheared packing: {net}")
    lx, ly = net.cell.hi - net.cell.lo
    print(f"  {result.status}: one Lees-Edwards period, shear strain L_x / L_y = {lx / ly:.2f}")

    sample = co.force_sample(net)
    alpha = co.fit_power_law(sample).params["alpha"]
    beta = co.fit_exponential_tail(sample).params["beta"]
    ws = co.weak_strong(sample, xi=1.0, alpha=alpha, beta=beta)
    print(f"weak network (N < <N>): {ws.n_weak} of {ws.n_weak + ws.n_strong} contacts ({ws.weak_fraction:.0%}), "
          f"carrying {ws.pressure_share:.0%} of sum N (two-branch prediction from alpha = {alpha:.2f}, "
          f"beta = {beta:.2f}: {ws.predicted_general:.0%})")

    split = co.fabric_split(net, xi=1.0)
    print(f"share of the stress: weak p {split['p_weak_over_p']:.2f}, q {split['q_weak_over_p']:.3f} p; "
          f"strong p {split['p_strong_over_p']:.2f}, q {split['q_strong_over_p']:.3f} p")

    curve = co.shear_contribution(net)
    at1 = curve.at(1.0)
    print(f"shear contribution: total q/p = {curve.q_over_p:.3f}; forces below <N>: p(1)/p = "
          f"{at1['p_below']:.2f}, q(1)/p = {at1['q_below']:.3f}")

    ax = plotting.plot_shear_contribution(curve, title=f"simple shear, {net.n_particles} disks: "
                                                       "contribution of the forces below ξ")
    print("wrote", plotting.save_figure(ax, Path(args.out) / "weak_strong_sheared.png"))
    ax = plotting.plot_force_chains(net, title="force chains after one period of shear")
    print("wrote", plotting.save_figure(ax, Path(args.out) / "weak_strong_chains.png"))


if __name__ == "__main__":
    main()
