"""Read a LAMMPS packing, check how static its forces are, and re-solve them.

The sample is a 2D periodic packing of 500 disks relaxed by LAMMPS (``pair gran/hooke/history``). Its
forces are near-static, not exact: contactopt measures the per-body imbalance, finds the nearest
admissible force set, and solves the static problem afresh (the default load is the mean stress of the
file's forces on the periodic cell). The minimum-compliance solution with the file's contact
stiffnesses (k_n and k_t from its params.json) differs from the file's forces by a self-stress,
which is measured here.

Run: ``python examples/read_dem_packing.py [FOLDER]`` (default: the sample in tests/data). Any
export folder works, e.g. ``tests/data/liggghts_walls_3d`` (LIGGGHTS spheres in a box of mesh walls
under gravity: walls, loaded top plate and gravity come from its params.json).
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

import contactopt as co

SAMPLE = Path(__file__).resolve().parent.parent / "tests" / "data" / "lammps_2d_N500"


def main() -> None:
    folder = Path(sys.argv[1]) if len(sys.argv) > 1 else SAMPLE
    net = co.read(folder)
    print(net)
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


if __name__ == "__main__":
    main()
