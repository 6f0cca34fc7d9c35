"""Which particles make a load impossible?
=======================================

The mechanism behind an infeasible static problem.

A small Fig. 8 lattice with every contact between two rows removed cannot carry its top load: the side
walls are frictionless and only push horizontally. contactopt reports the problem as infeasible and
returns the certificate: a virtual velocity v, compatible with every contact (H^T v in the dual cone),
along which the loads do positive work (F.v > 0). The figure shows the particles that move in it.

Run: ``python examples/infeasible_mechanism.py [--out DIR]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import contactopt as co
from contactopt import plotting
from contactopt.library import hole_in_load_path


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument("--out", default="examples_output")
    args = parser.parse_args()

    net = hole_in_load_path(nx=10, ny=8)
    res = co.solve_static(net, formulation="feasibility", method="highs")
    print(res)
    mech = res.mechanism
    assert mech is not None, "expected an infeasible problem"
    H = co.equilibrium_matrix(net)
    u = H.T @ mech.v
    print(f"load power F.v = {co.load_vector(net) @ mech.v:.4g} (> 0), min H^T v = {u.min():.2e} (>= 0)")
    print(f"{mech.moving_particles.size} of {net.n_particles} particles move: {mech.moving_particles.tolist()}")

    # draw the network and colour the moving particles
    carrying = net.with_forces(np.ones((net.n_contacts, 1)))
    ax = plotting.plot_force_chains(carrying, width=0.1, outlines=True, title="mechanism (red: moving particles)")
    x = net.positions[mech.moving_particles]
    ax.scatter(x[:, 0], x[:, 1], s=40, c="tab:red", zorder=3)
    out = Path(args.out)
    print("wrote", plotting.save_figure(ax, out / "mechanism.png"))


if __name__ == "__main__":
    main()
