"""How indeterminate are the forces?
=================================

Self-stresses, per-contact bounds and the force-network ensemble.

A 2x2 square packing of disks between fixed walls is hyperstatic (h = 4 frictionless): every method
picks a different admissible force set. ``force_bounds`` gives, for each contact, the range of normal
forces over all static solutions (infinite where fixed walls on opposite sides allow an arbitrarily
large self-stress); loading the top wall instead of fixing it makes the set bounded, and the
force-network ensemble then samples it uniformly.

Run: ``python examples/hyperstatic_bounds.py``
"""

from __future__ import annotations

import numpy as np

import contactopt as co
from contactopt.library import fig8_network, square_packing


def main() -> None:
    net = square_packing(2)
    print(co.structure(net))
    for method, form in [("clarabel", "min_norm"), ("highs", "feasibility"), ("clarabel", "nnls")]:
        res = co.solve_static(net, formulation=form, method=method)
        print(f"{method:9s} {form:12s} {res.status.value:8s} N = {np.round(res.normal, 3).tolist()}")
    lo, hi = co.force_bounds(net)
    print("bounds (fixed walls):", [f"[{a:.2f}, {b:.2f}]" for a, b in zip(lo, hi)])

    # a bounded set: the Fig. 8 lattice has a loaded top wall
    small = fig8_network(nx=6, ny=5, removal=0.1, seed=3)
    lo, hi = co.force_bounds(small)
    print(f"Fig. 8 6x5: {np.isfinite(hi).sum()} of {small.n_contacts} contacts bounded; "
          f"mean range {np.mean(hi - lo):.3f} N")
    ens = co.sample_forces(small, n_samples=2000, seed=0)
    print("ensemble:", {k: round(v, 3) for k, v in ens.summary().items()})
    spread = ens.normal.std(axis=0)
    print(f"std of N over the ensemble: median {np.median(spread):.3f} N, max {spread.max():.3f} N")


if __name__ == "__main__":
    main()
