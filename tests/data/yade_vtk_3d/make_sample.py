# YADE 2023.02a script that made this folder's files (provenance; the tests do not run it).
#
#     cd tests/data/yade_vtk_3d && yade -n -x make_sample.py
#
# 200 spheres, radii uniform in [3.7, 7.5] mm, density 2600 kg/m^3, mu = 0.4 (FrictMat, FrictPhys,
# Law2_ScGeom_FrictPhys_CundallStrack: linear normal and tangential springs, Coulomb slip; numerical
# damping 0.2 in NewtonIntegrator, no viscosity), periodic cell. Random loose start in a cube (phi = 0.3,
# seeded), isotropic compression by PeriTriaxController to 1e5 Pa (each side controlled on its own, so the
# final cell is nearly, not exactly, cubic), held there until the unbalanced force is below 1e-4.
# The final state is then written three ways, with no step in between:
#   vtk/        VTKExporter spheres (what: id, mass, vel, angVel), interactions (what: id1, id2, fn, ft,
#               cp, mu), periodic cell, + params.json        -> contactopt.read(... "vtk")
#   vtk_plain/  VTKExporter spheres (no what) and interactions with only the force vectors
#               normalForce, shearForce (no ids: the reader matches the end points by position)
#   tables/     particles_raw.csv, contacts_raw.csv, cell.json (contactopt.io.yade's docstring lines),
#               + params.json                               -> contactopt.read(... "tables")
# YADE runs it with its own globals (O, Vector3, sphere, the engines), hence F821; the tables use the
# %-formatting of contactopt.io.yade's docstring, hence UP031.
# ruff: noqa: F821, UP031
import json
import math
import os
import random

from yade import export

SEED = 1
N = 200
R_MIN, R_MAX = 3.7e-3, 7.5e-3
RHO = 2600.0
MU = 0.4
YOUNG = 9.0e8      # FrictPhys: kn = 2 E R1 R2 / (R1 + R2), ~5e6 N/m for a mean pair (peers' samples: 5e6)
KS_KN = 2.0 / 7.0  # FrictMat.poisson is ks/kn for FrictPhys
P_TARGET = 1.0e5
PHI0 = 0.3
DAMPING = 0.2
UNBALANCED = 1.0e-4

rng = random.Random(SEED)
radii = [rng.uniform(R_MIN, R_MAX) for _ in range(N)]
radii.sort(reverse=True)  # place the large ones first
L = (sum(4.0 / 3.0 * math.pi * r**3 for r in radii) / PHI0) ** (1.0 / 3.0)
O.periodic = True
O.cell.hSize = Matrix3(L, 0, 0, 0, L, 0, 0, 0, L)
mat = O.materials.append(FrictMat(young=YOUNG, poisson=KS_KN, frictionAngle=math.atan(MU), density=RHO))
placed = []
for r in radii:
    while True:
        c = Vector3(rng.uniform(0, L), rng.uniform(0, L), rng.uniform(0, L))
        ok = True
        for q, rq in placed:
            d = c - q
            d = Vector3(*[v - L * round(v / L) for v in d])
            if d.norm() < r + rq:
                ok = False
                break
        if ok:
            placed.append((c, r))
            break
for c, r in placed:
    O.bodies.append(sphere(c, r, material=mat))

state = {"done": False}


def compressed():
    state["done"] = True
    O.pause()


O.engines = [
    ForceResetter(),
    InsertionSortCollider([Bo1_Sphere_Aabb()]),
    InteractionLoop([Ig2_Sphere_Sphere_ScGeom()], [Ip2_FrictMat_FrictMat_FrictPhys()],
                    [Law2_ScGeom_FrictPhys_CundallStrack()]),
    PeriTriaxController(label="triax", goal=(-P_TARGET, -P_TARGET, -P_TARGET), stressMask=7, dynCell=True,
                        maxStrainRate=(1.0, 1.0, 1.0), maxUnbalanced=UNBALANCED, relStressTol=1e-3,
                        doneHook="compressed()"),
    NewtonIntegrator(damping=DAMPING),
]
O.dt = 0.5 * PWaveTimeStep()
O.run(3000000, True)
assert state["done"], "the compression did not finish"
size = O.cell.size
print("iter", O.iter, "unbalanced", unbalancedForce(), "stress", triax.stress, "cell", size,
      "interactions", sum(1 for i in O.interactions if i.isReal))

params = {"n": N, "seed": SEED, "r_min": R_MIN, "r_max": R_MAX, "rho": RHO, "mu": MU, "young": YOUNG,
          "ks_over_kn": KS_KN, "kn_mean_pair": YOUNG * (R_MIN + R_MAX) / 2, "damping": DAMPING,
          "p_target": P_TARGET, "phi0": PHI0, "dt": O.dt, "iter": O.iter, "unbalanced": unbalancedForce(),
          "stress": list(triax.stress), "law": "Law2_ScGeom_FrictPhys_CundallStrack"}
for sub in ("vtk", "vtk_plain", "tables"):
    os.makedirs(sub, exist_ok=True)
for sub in ("vtk", "tables"):
    with open(os.path.join(sub, "params.json"), "w") as f:
        json.dump(params, f, indent=1)

# VTKExporter, with the what= names contactopt.io.yade_vtk reads
vtk = export.VTKExporter("vtk/packing")
vtk.exportSpheres(what=dict(id="b.id", mass="b.state.mass", vel="b.state.vel", angVel="b.state.angVel"))
vtk.exportInteractions(what=dict(id1="i.id1", id2="i.id2", fn="i.phys.normalForce.dot(i.geom.normal)",
                                 ft="-i.phys.shearForce", cp="i.geom.contactPoint",
                                 mu="i.phys.tangensOfFrictionAngle"))
vtk.exportPeriodicCell()
plain = export.VTKExporter("vtk_plain/packing")
plain.exportSpheres()
plain.exportInteractions(what=dict(normalForce="i.phys.normalForce", shearForce="i.phys.shearForce"))

# the plain tables of contactopt.io.yade (its docstring's lines)
with open("tables/particles_raw.csv", "w") as f:
    f.write("id,x,y,z,radius,mass\n")
    for b in O.bodies:
        if isinstance(b.shape, Sphere):
            p = O.cell.wrap(b.state.pos)
            f.write("%d,%r,%r,%r,%r,%r\n" % (b.id + 1, p[0], p[1], p[2], b.shape.radius, b.state.mass))
with open("tables/contacts_raw.csv", "w") as f:
    f.write("id1,id2,fn,ftx,fty,ftz\n")
    for i in O.interactions:
        if not i.isReal:
            continue
        fn = i.phys.normalForce.dot(i.geom.normal)
        ft = -i.phys.shearForce
        f.write("%d,%d,%r,%r,%r,%r\n" % (i.id1 + 1, i.id2 + 1, fn, ft[0], ft[1], ft[2]))
json.dump({"size": list(O.cell.size), "iter": O.iter, "press": -sum(triax.stress) / 3}, open("tables/cell.json", "w"))
O.exitNoBacktrace()
