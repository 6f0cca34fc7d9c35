"""How far can one contact force go?
==================================

Bounds on one contact's normal force over every static solution.

A packing is hyperstatic: many force sets r satisfy H r + F = 0 with every r_a in its cone, and any two
of them differ by a self-stress. ``force_bounds(net, contacts=[a])`` solves two linear programs for the
chosen contact a,

.. math:: lo_a = \\min r_{a,n}, \\qquad hi_a = \\max r_{a,n}
          \\qquad \\text{subject to} \\quad H r + F = 0,\\; r \\in K,

and, with ``keep_solutions=True``, keeps the admissible force sets that attain them. The network is a
small lattice of the paper's Fig. 8 (a loaded top wall, so the admissible set is bounded) and the
contact is the particle--particle contact nearest the centre. The figure shows the two extreme force
sets with the chosen contact in red: the forces around it rearrange while the loads stay balanced, and
the difference of the two sets is a self-stress (H d = 0). The minimum-norm solution, one named member
of the set, lies inside the range.

Run: ``python examples/contact_force_bounds.py [--out DIR]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

import contactopt as co
from contactopt import plotting
from contactopt.library import fig8_network


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument("--out", default="examples_output")
    args = parser.parse_args()

    net = fig8_network(nx=8, ny=7, removal=0.1, seed=2)
    s = co.structure(net, friction=False)
    print(f"{net.n_particles} disks, {net.n_contacts} contacts, h = {s.h} self-stresses (frictionless)")

    # the particle-particle contact nearest the centre of the packing
    inner = np.flatnonzero(~net.is_wall_contact)
    a = int(inner[np.argmin(np.linalg.norm(net.points[inner] - net.positions.mean(axis=0), axis=1))])
    i, j = (int(k) for k in net.pairs[a])

    bounds = co.force_bounds(net, contacts=[a], friction=False, keep_solutions=True)
    rep = bounds.report
    lo, hi = float(bounds.lo[a]), float(bounds.hi[a])
    unit = net.force_unit
    print(rep)
    print(f"contact {a} (particles {i}-{j}): {lo:.4g} <= N <= {hi:.4g} {unit} ({rep.lo_status[a]} / {rep.hi_status[a]})")

    # the force sets attaining the two bounds (a lo = 0 shortcut keeps its witness instead)
    r_min = rep.solutions.get((a, "min"), rep.witnesses.get((a, "min")))
    r_max = rep.solutions[(a, "max")]
    assert r_min is not None
    H, F = co.equilibrium_matrix(net, friction=False), co.load_vector(net, friction=False)
    for name, r in (("min", r_min), ("max", r_max)):
        res = np.abs(H @ r.ravel() + F).max() / r.mean()
        print(f"  {name}: N_a = {r[a, 0]:.4g} {unit}, max |H r + F| = {res:.1e} <N>, "
              f"{int(np.sum(r[:, 0] <= 1e-9 * r.mean()))} contacts at zero force")
    d = r_max.ravel() - r_min.ravel()
    print(f"  their difference is a self-stress: max |H d| / max |d| = {np.abs(H @ d).max() / np.abs(d).max():.1e}")

    mn = co.solve_static(net, formulation="min_norm", friction=False)
    print(f"min_norm solution: N_a = {mn.normal[a]:.4g} {unit} ({mn.status.value}), inside [{lo:.4g}, {hi:.4g}]")
    assert lo - 1e-6 * hi <= mn.normal[a] <= hi * (1 + 1e-6)

    fig, axes = plt.subplots(1, 2, figsize=(13, 5.2))
    fig.subplots_adjust(left=0.06, right=0.9, wspace=0.5)
    for ax, name, r in zip(axes, ("minimum", "maximum"), (r_min, r_max)):
        plotting.plot_force_chains(net, r, ax=ax, outlines=True, title=f"{name}: N_a = {r[a, 0]:.3g} {unit}")
        ax.plot(*net.positions[[i, j]].T, color="tab:red", lw=3, zorder=4)
    fig.suptitle(f"contact {a}: every admissible force lies in [{lo:.3g}, {hi:.3g}] {unit}")
    print("wrote", plotting.save_figure(fig, Path(args.out) / "contact_force_bounds.png"))


if __name__ == "__main__":
    main()
