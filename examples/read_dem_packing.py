"""Read a LAMMPS packing: how static are its forces?
=================================================

Check how static the forces of a DEM export are, and re-solve them.

The sample is a 2D periodic packing of 500 disks relaxed by LAMMPS (``pair gran/hooke/history``). Its
forces are near-static, not exact: contactopt measures the per-body imbalance, finds the nearest
admissible force set, and solves the static problem afresh (the default load is the mean stress of the
file's forces on the periodic cell). The minimum-compliance solution with the file's contact
stiffnesses (k_n and k_t from its params.json) differs from the file's forces by a self-stress,
which is measured here. The counting report gives the force indeterminacy h = n_c m - rank(H):
the dimension of the set of self-stresses by which any two admissible force sets differ.

Run: ``python examples/read_dem_packing.py [FOLDER] [--out DIR]`` (default: the sample in
tests/data; a 2D sample's force chains are drawn to ``DIR/dem_force_chains.png``). Any
export folder works, e.g. ``tests/data/liggghts_walls_3d`` (LIGGGHTS spheres in a box of mesh walls
under gravity: walls, loaded top plate and gravity come from its params.json).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

import contactopt as co

# the sample shipped in the checkout's tests/data (found from the package: the docs gallery runs this
# script without __file__)
SAMPLE = Path(co.__file__).resolve().parent.parent / "tests" / "data" / "lammps_2d_N500"


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument("folder", nargs="?", default=str(SAMPLE), help="DEM export folder or file")
    parser.add_argument("--out", default="examples_output")
    args = parser.parse_args()
    net = co.read(Path(args.folder))
    print(net)
    s = co.structure(net)
    print(f"indeterminacy ({'frictional' if s.m > 1 else 'frictionless'}): n_c m = {s.n_contacts * s.m} "
          f"unknowns, rank(H) = {s.rank}, h = {s.h} self-stresses, k = {s.k} mechanisms, "
          f"{s.rattlers.size} rattlers")
    imb = co.static_imbalance(net)
    print(f"file forces: largest per-body imbalance {imb.max:.2e} <N> (<N> = {imb.mean_normal_force:.4g} N); "
          f"worst: {imb.worst[0][0]}")
    near = co.nearest_admissible(net, friction=True)
    print(f"nearest admissible forces ({near['status']}): relative distance {near['distance']:.2e}, "
          f"largest normal change {near['max_normal_change']:.2e} <N>")
    res = co.solve_static(net, formulation="nnls", method="clarabel", friction=True)
    print(res)
    params = net.meta.get("params", {})
    kn = params.get("kn")
    if kn:
        mc = co.solve_static(net, formulation="min_compliance", method="clarabel", friction=True,
                             options={"stiffness": kn, "tangential_stiffness": params.get("kt", kn)})
        diff = np.abs(mc.normal - net.normal_forces)
        print(f"min-compliance vs file forces: max |dN| = {diff.max() / net.normal_forces.mean():.3f} <N>"
              f" (a self-stress; {mc.status.value})")
    if net.dim == 2:
        from contactopt import plotting

        ax = plotting.plot_force_chains(net, title=f"{Path(args.folder).name}: the file's forces")
        print("wrote", plotting.save_figure(ax, Path(args.out) / "dem_force_chains.png"))


if __name__ == "__main__":
    main()
