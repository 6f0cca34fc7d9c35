"""Built-in contact networks: the paper's Fig. 8 lattice, seeded random
networks, and textbook cases with hand-derived counts.

Every textbook case carries ``meta["expected"]``: whether its load admits a
static solution (``feasible``), whether the admissible force set is bounded
(``bounded``), and the hand counts ``h``/``k`` for the frictionless
(``h0``, ``k0``) and frictional (``h1``, ``k1``) equilibrium matrices. The
derivation of each count is in the function's Notes. Lengths are in units of
the disk radius and forces in units of the particle weight unless stated.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray

from .assembly import equilibrium_matrix
from .bodies import Wall
from .detect import detect_pairs
from .errors import NetworkError
from .network import ContactNetwork, PeriodicCell

__all__ = [
    "fig8_network",
    "fcc_network",
    "random_network",
    "disk_in_corner",
    "disk_four_walls",
    "three_disks_in_box",
    "square_packing",
    "sphere_in_corner",
    "sphere_pyramid",
    "disk_on_slope",
    "one_sided_support",
    "hole_in_load_path",
    "TEXTBOOK_CASES",
]

FIG8_DEFAULTS: dict[str, Any] = {
    "nx": 150,
    "ny": 100,
    "removal": 0.10,
    "radius": 0.005,
    "density": 2600.0,
    "force_per_disk": 1.0,
}
"""The Fig. 8 protocol defaults of docs/design.md section 6 (pinned here): lattice rows
parallel to the loaded wall, 150 x 100 equal disks, bottom/left/right walls
fixed, top wall free to move vertically under a constant downward force
(``force_per_disk`` newtons per disk of the top row), 10 % of the
particle--particle contacts removed at random."""


def _meta(name: str, **expected: Any) -> dict[str, Any]:
    return {"name": name, "expected": expected}


def fig8_network(
    nx: int = FIG8_DEFAULTS["nx"],
    ny: int = FIG8_DEFAULTS["ny"],
    removal: float = FIG8_DEFAULTS["removal"],
    seed: int = 0,
    radius: float = FIG8_DEFAULTS["radius"],
    density: float = FIG8_DEFAULTS["density"],
    force_per_disk: float = FIG8_DEFAULTS["force_per_disk"],
) -> ContactNetwork:
    """The paper's Fig. 8 network: equal disks on a triangular contact network.

    Rows of ``nx`` disks, parallel to the loaded top wall; even rows touch the
    left wall, odd rows the right wall (box width ``(2 nx + 1) R``). A fraction
    ``removal`` of the particle--particle contacts is removed at random
    ("substitutional disorder": a removed contact carries zero force). The
    bottom, left and right walls are fixed; the top wall is loaded vertically
    with ``-nx * force_per_disk`` and fixed horizontally. No gravity.

    Parameters
    ----------
    nx, ny : int
        Disks per row and number of rows.
    removal : float
        Fraction of particle--particle contacts removed, in [0, 1).
    seed : int
        Seed of the removal.
    radius, density : float
        Disk radius (m) and density (kg/m^3, per unit thickness).
    force_per_disk : float
        Top load per disk of the top row (N).

    References
    ----------
    Radjai, Roux & Moreau, Chaos 9, 544 (1999), Fig. 8, doi:10.1063/1.166428.
    """
    if nx < 2 or ny < 2:
        raise NetworkError(f"fig8_network: need nx, ny >= 2, got nx={nx}, ny={ny}")
    if not 0 <= removal < 1:
        raise NetworkError(f"fig8_network: removal must be in [0, 1), got {removal}")
    R = radius
    k, i = np.divmod(np.arange(nx * ny), nx)
    x = R + 2 * R * i + R * (k % 2)
    y = R + np.sqrt(3.0) * R * k
    pos = np.column_stack([x, y])
    width = (2 * nx + 1) * R
    top = float(y.max() + R)
    mass_row = density * np.pi * R**2 * nx
    walls = [
        Wall([0.0, 0.0], [0.0, 1.0], name="bottom"),
        Wall([0.0, top], [0.0, -1.0], dofs=("fixed", "loaded"), load=[0.0, -nx * force_per_disk],
             mass=mass_row, name="top"),
        Wall([0.0, 0.0], [1.0, 0.0], name="left"),
        Wall([width, 0.0], [-1.0, 0.0], name="right"),
    ]
    rad = np.full(nx * ny, R)
    pairs, _ = detect_pairs(pos, rad, walls, tol=1e-9 * R)
    pp = np.flatnonzero(pairs[:, 0] < nx * ny)
    rng = np.random.default_rng(seed)
    removed = rng.choice(pp, size=int(round(removal * pp.size)), replace=False)
    keep = np.ones(pairs.shape[0], dtype=bool)
    keep[removed] = False
    meta = {"name": "fig8", "protocol": dict(nx=nx, ny=ny, removal=removal, seed=seed, radius=R,
                                             density=density, force_per_disk=force_per_disk),
            "n_removed": int(removed.size)}
    return ContactNetwork(pos, rad, pairs[keep], density=density, boundaries=walls, meta=meta)


def fcc_network(
    nx: int = 20,
    ny: int = 20,
    nz: int = 20,
    removal: float = FIG8_DEFAULTS["removal"],
    seed: int = 0,
    radius: float = FIG8_DEFAULTS["radius"],
    density: float = FIG8_DEFAULTS["density"],
    force_per_sphere: float = FIG8_DEFAULTS["force_per_disk"],
    mu: float = 0.0,
) -> ContactNetwork:
    """The 3D analogue of :func:`fig8_network`: equal spheres on a face-centred cubic lattice in a box.

    ``nz`` close-packed (triangular) layers parallel to the loaded lid, each of
    ``ny`` rows of ``nx`` spheres of radius R, stacked ABC. In layer ``k`` the
    sphere ``(i, j)`` sits at

        x = R + 2 R i + R ((j + k mod 3) mod 2),
        y = R + sqrt(3) R j + (k mod 3) R / sqrt(3),
        z = R + 2 sqrt(2/3) R k,

    so that every layer lies in the hollows of the one below (an ABC stacking
    of triangular layers is the FCC lattice, {111} planes horizontal).
    Touching neighbours (centre distance 2R) are in contact: 6 in the same
    layer and 3 in each adjacent layer, coordination 12 in the bulk. A
    fraction ``removal`` of the particle--particle contacts is removed at
    random ("substitutional disorder": a removed contact carries zero force).

    Walls: a fixed floor under layer 0; fixed side walls at ``x = 0``, ``x =
    (2 nx + 1) R`` (every row touches one of them, as in Fig. 8) and ``y = 0``,
    ``y = max(y) + R`` (the layers whose rows come closest touch them); a lid
    on the top layer, fixed horizontally and loaded vertically with ``-nx ny
    force_per_sphere``. No gravity. The full lattice has ``nx ny nz``
    spheres and about ``6 nx ny nz`` particle--particle contacts
    (``meta["n_pp_full"]`` gives the exact count; ``meta["n_removed"]`` how
    many were removed); 10^6 contacts are about 185 000 spheres (e.g. 60 x 60 x 52).

    Parameters
    ----------
    nx, ny, nz : int
        Spheres per row, rows per layer and number of layers (each >= 2).
    removal : float
        Fraction of particle--particle contacts removed, in [0, 1).
    seed : int
        Seed of the removal.
    radius, density : float
        Sphere radius (m) and density (kg/m^3).
    force_per_sphere : float
        Lid load per sphere of the top layer (N).
    mu : float
        Friction coefficient of every contact (0: frictionless; a positive
        value makes :func:`~contactopt.solve_static` use Coulomb cones).

    Returns
    -------
    ContactNetwork
        3D network; ``meta["protocol"]`` records the arguments.
    """
    if min(nx, ny, nz) < 2:
        raise NetworkError(f"fcc_network: need nx, ny, nz >= 2, got nx={nx}, ny={ny}, nz={nz}")
    if not 0 <= removal < 1:
        raise NetworkError(f"fcc_network: removal must be in [0, 1), got {removal}")
    if not mu >= 0:
        raise NetworkError(f"fcc_network: mu must be >= 0, got {mu}")
    R = radius
    n = nx * ny * nz
    k, rest = np.divmod(np.arange(n), nx * ny)
    j, i = np.divmod(rest, nx)
    s = k % 3
    pos = np.column_stack([
        R + 2 * R * i + R * ((j + s) % 2),
        R + np.sqrt(3.0) * R * j + s * R / np.sqrt(3.0),
        R + 2 * np.sqrt(2.0 / 3.0) * R * k,
    ])
    hi = pos.max(axis=0) + R
    load = nx * ny * force_per_sphere
    walls = [
        Wall([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], name="bottom"),
        Wall([0.0, 0.0, hi[2]], [0.0, 0.0, -1.0], dofs=("fixed", "fixed", "loaded"), load=[0.0, 0.0, -load],
             mass=density * 4.0 / 3.0 * np.pi * R**3 * nx * ny, name="top"),
        Wall([0.0, 0.0, 0.0], [1.0, 0.0, 0.0], name="left"),
        Wall([(2 * nx + 1) * R, 0.0, 0.0], [-1.0, 0.0, 0.0], name="right"),
        Wall([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], name="front"),
        Wall([0.0, hi[1], 0.0], [0.0, -1.0, 0.0], name="back"),
    ]
    rad = np.full(n, R)
    pairs, _ = detect_pairs(pos, rad, walls, tol=1e-9 * R)
    pp = np.flatnonzero(pairs[:, 0] < n)
    rng = np.random.default_rng(seed)
    removed = rng.choice(pp, size=int(round(removal * pp.size)), replace=False)
    keep = np.ones(pairs.shape[0], dtype=bool)
    keep[removed] = False
    meta = {"name": "fcc", "protocol": dict(nx=nx, ny=ny, nz=nz, removal=removal, seed=seed, radius=R,
                                            density=density, force_per_sphere=force_per_sphere, mu=mu),
            "n_pp_full": int(pp.size), "n_removed": int(removed.size)}
    return ContactNetwork(pos, rad, pairs[keep], density=density, boundaries=walls, mu=mu, meta=meta)


def random_network(
    n: int = 30,
    dim: int = 2,
    seed: int = 0,
    boundary: Literal["walls", "periodic"] = "walls",
    mu: float = 0.0,
    load: Literal["consistent", "gravity", "random"] = "consistent",
    friction_load: bool = False,
) -> ContactNetwork:
    """A seeded random disordered network for property tests.

    Particles sit on a jittered square/cubic lattice of spacing 1 (as close to
    ``n`` particles as a full lattice allows) with radii uniform in [0.5,
    0.62], so that most neighbours overlap slightly; contacts are detected
    (gap <= 0). ``boundary="walls"``: fixed walls touching the outermost
    particles, except the top one, which is loaded vertically.
    ``boundary="periodic"``: a fully periodic cell with a prescribed isotropic
    stress.

    Loads: ``"consistent"`` draws positive forces ``r0`` (normal in [0.5, 1.5],
    and with ``friction_load`` tangential ones inside the cone) and sets every
    load to ``-H r0``, so the problem is feasible by construction (``r0`` is
    one solution, stored in ``meta["r0"]``); ``"gravity"`` applies unit weights
    downwards; ``"random"`` draws Gaussian particle loads (feasibility
    unknown).
    """
    rng = np.random.default_rng(seed)
    side = max(2, int(round(n ** (1.0 / dim))))
    grid = np.stack(np.meshgrid(*[np.arange(side)] * dim, indexing="ij"), axis=-1).reshape(-1, dim).astype(float)
    pos = grid + rng.uniform(-0.08, 0.08, grid.shape) + 0.7
    rad = rng.uniform(0.5, 0.62, grid.shape[0])
    n_p = pos.shape[0]
    cell = None
    walls: list[Wall] = []
    if boundary == "periodic":
        L = float(side)
        cell = PeriodicCell(np.zeros(dim), np.full(dim, L), np.ones(dim, bool), stress=np.eye(dim))
    elif boundary == "walls":
        lo = (pos - rad[:, None]).min(axis=0)
        hi = (pos + rad[:, None]).max(axis=0)
        for ax in range(dim):
            e = np.zeros(dim)
            e[ax] = 1.0
            walls.append(Wall(lo[ax] * e, e, name=f"lo{ax}"))
            if ax == dim - 1:
                dofs = ["fixed"] * dim
                dofs[ax] = "loaded"
                walls.append(Wall(hi[ax] * e, -e, dofs=dofs, mass=1.0, name=f"hi{ax}"))
            else:
                walls.append(Wall(hi[ax] * e, -e, name=f"hi{ax}"))
        # make the outermost particles touch their walls exactly
    else:
        raise NetworkError(f"random_network: boundary must be 'walls' or 'periodic', got {boundary!r}")
    pairs, shifts = detect_pairs(pos, rad, walls, cell, tol=1e-12)
    net = ContactNetwork(pos, rad, pairs, masses=np.ones(n_p), boundaries=walls, cell=cell, mu=mu,
                         shifts=shifts if cell is not None else None,
                         meta={"name": f"random_{dim}d_{boundary}", "seed": seed})
    if load == "gravity":
        g = np.zeros(dim)
        g[-1] = -1.0
        return net.with_gravity(g)
    if load == "random":
        return net.replace(loads=rng.normal(size=(n_p, dim)))
    if load != "consistent":
        raise NetworkError(f"random_network: load must be 'consistent', 'gravity' or 'random', got {load!r}")
    fr = friction_load
    m = dim if fr else 1
    r0 = np.zeros((net.n_contacts, dim))
    r0[:, 0] = rng.uniform(0.5, 1.5, net.n_contacts)
    if fr and mu > 0:
        t = rng.normal(size=(net.n_contacts, dim - 1))
        t *= (rng.uniform(0, 0.9, net.n_contacts) * mu * r0[:, 0] / np.linalg.norm(t, axis=1))[:, None]
        r0[:, 1:] = t
    F = -(equilibrium_matrix(net, fr) @ r0[:, :m].ravel())
    return _with_dof_loads(net, F, fr).replace(meta={**net.meta, "r0": r0[:, :m].tolist()})


def _with_dof_loads(net: ContactNetwork, F: NDArray[np.float64], friction: bool) -> ContactNetwork:
    """Put a load vector on the DOFs of :func:`dof_map` back onto the network."""
    from .assembly import dof_map

    dofs = dof_map(net, friction)
    loads = F[dofs.particle_translation]
    torques = F[dofs.particle_rotation] if dofs.particle_rotation is not None else None
    bnd = list(net.boundaries)
    for k, b in enumerate(bnd):
        rows = np.flatnonzero((dofs.body == net.n_particles + k) & (dofs.kind == 0))
        if rows.size:
            ld = np.zeros(net.dim)
            ld[dofs.component[rows]] = F[rows]
            bnd[k] = Wall(b.point, b.normal, b.dofs, ld, b.velocity, b.mass, b.name)  # type: ignore[union-attr]
    cell = net.cell
    if cell is not None and cell.stress is not None:
        rows = np.flatnonzero(dofs.kind == 2)
        s = np.zeros((net.dim, net.dim))
        for c, (al, be) in enumerate(cell.strain_components()):
            s[al, be] = s[be, al] = -F[rows[c]] / cell.volume
        cell = PeriodicCell(cell.lo, cell.hi, cell.periodic, s)
    kw: dict[str, Any] = {"loads": loads, "boundaries": bnd, "cell": cell,
                          "normals": net.normals, "points": net.points, "gaps": net.gaps, "shifts": net.shifts}
    if torques is not None:
        kw["torques"] = torques
    return net.replace(**kw)


# ---------------------------------------------------------------- textbook
def disk_in_corner(mu: float = 0.5) -> ContactNetwork:
    """A unit disk resting in a symmetric 90-degree V corner under its weight.

    Notes
    -----
    Walls through the origin with inward normals (+-1, 1)/sqrt(2); the disk at
    (0, sqrt(2)) touches both. Frictionless: 2 DOFs, 2 independent normal
    columns: rank 2, h = 2 - 2 = 0, k = 0; N = 1/sqrt(2) on each wall.
    Frictional: 3 DOFs (x, y, theta), 4 unknowns; two fixed contact points pin
    the disk (k = 0), rank 3, h = 4 - 3 = 1 (the pair of opposite tangential
    forces with the matching normal change).
    """
    s = 1.0 / np.sqrt(2.0)
    walls = [Wall([0, 0], [s, s], name="left"), Wall([0, 0], [-s, s], name="right")]
    return ContactNetwork([[0.0, np.sqrt(2.0)]], [1.0], [[1, 0], [2, 0]], masses=[1.0], boundaries=walls,
                          mu=mu, loads=[[0.0, -1.0]],
                          meta=_meta("disk_in_corner", feasible=True, bounded=True, h0=0, k0=0, h1=1, k1=0))


def disk_four_walls(mu: float = 0.5) -> ContactNetwork:
    """A unit disk touching four fixed walls (a square box of side 2), weight 1.

    Notes
    -----
    Frictionless: 2 DOFs, 4 normal columns (+-x, +-y) of rank 2: h = 2, k = 0.
    The self-stresses (equal forces on opposite walls) are >= 0, so the
    admissible set is unbounded above. Frictional: 3 DOFs, 8 unknowns, rank 3:
    h = 5, k = 0.
    """
    walls = [Wall([0, -1], [0, 1], name="bottom"), Wall([0, 1], [0, -1], name="top"),
             Wall([-1, 0], [1, 0], name="left"), Wall([1, 0], [-1, 0], name="right")]
    pairs = [[1, 0], [2, 0], [3, 0], [4, 0]]
    return ContactNetwork([[0.0, 0.0]], [1.0], pairs, masses=[1.0], boundaries=walls, mu=mu, loads=[[0.0, -1.0]],
                          meta=_meta("disk_four_walls", feasible=True, bounded=False, h0=2, k0=0, h1=5, k1=0))


def three_disks_in_box(mu: float = 0.5) -> ContactNetwork:
    """Two unit disks on the floor of a box of width 4, a third on top of them.

    Notes
    -----
    Contacts: each bottom disk with the floor and its side wall, the bottom
    disks with each other, the top disk with both bottom disks (7). No contact
    with a top wall. Frictionless: 6 DOFs; the top disk's 2 contacts fix its
    forces, each bottom disk has 4 contacts; the only self-stress is the
    horizontal chain left wall -- disk -- disk -- right wall: rank 6, h = 1,
    k = 0, and that self-stress is compressive, so the set is unbounded.
    Frictional: 9 DOFs, 14 unknowns; each disk has two contact points with
    fixed bodies (k = 0): rank 9, h = 5.
    """
    pos = [[1.0, 1.0], [3.0, 1.0], [2.0, 1.0 + np.sqrt(3.0)]]
    walls = [Wall([0, 0], [0, 1], name="floor"), Wall([0, 0], [1, 0], name="left"),
             Wall([4, 0], [-1, 0], name="right")]
    pairs = [[0, 1], [0, 2], [1, 2], [3, 0], [3, 1], [4, 0], [5, 1]]
    return ContactNetwork(pos, [1.0] * 3, pairs, masses=[1.0] * 3, boundaries=walls, mu=mu,
                          loads=[[0.0, -1.0]] * 3,
                          meta=_meta("three_disks_in_box", feasible=True, bounded=False, h0=1, k0=0, h1=5, k1=0))


def square_packing(n: int = 2, mu: float = 0.5) -> ContactNetwork:
    """An n x n square packing of unit disks in a fixed box of side 2n, weight 1 each.

    Notes
    -----
    Contacts: 2 n (n - 1) disk--disk and 4 n disk--wall. Frictionless: x and y
    equilibrium decouple into 2 n lines of n disks and n + 1 contacts, each of
    rank n: rank 2 n^2 = n_dof, k = 0, h = 2 n (n-1) + 4 n - 2 n^2 = 2 n
    (n = 2: 4; n = 3: 6); each line's self-stress is compressive: unbounded.
    Frictional: 3 n^2 DOFs, 4 n (n + 1) unknowns; corner disks touch two walls,
    and every other disk touches two already-fixed bodies, so k = 0 and
    h = 4 n (n + 1) - 3 n^2 (n = 2: 12; n = 3: 21).
    """
    if n < 1:
        raise NetworkError(f"square_packing: n must be >= 1, got {n}")
    c = 1.0 + 2.0 * np.arange(n)
    pos = np.stack(np.meshgrid(c, c, indexing="ij"), axis=-1).reshape(-1, 2)
    L = 2.0 * n
    walls = [Wall([0, 0], [0, 1], name="bottom"), Wall([0, L], [0, -1], name="top"),
             Wall([0, 0], [1, 0], name="left"), Wall([L, 0], [-1, 0], name="right")]
    pairs, _ = detect_pairs(pos, np.ones(n * n), walls, tol=1e-9)
    return ContactNetwork(pos, np.ones(n * n), pairs, masses=np.ones(n * n), boundaries=walls, mu=mu,
                          loads=np.tile([0.0, -1.0], (n * n, 1)),
                          meta=_meta(f"square_packing_{n}", feasible=True, bounded=False, h0=2 * n, k0=0,
                                     h1=4 * n * (n + 1) - 3 * n * n, k1=0))


def _rotation_to_z(v: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrix taking unit vector v to e_z (Rodrigues)."""
    z = np.array([0.0, 0.0, 1.0])
    axis = np.cross(v, z)
    s, c = np.linalg.norm(axis), float(v @ z)
    if s < 1e-15:
        return np.eye(3)
    k = axis / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * K @ K


def sphere_in_corner(mu: float = 0.5) -> ContactNetwork:
    """A unit sphere resting in a trihedral corner (a cube corner standing on its
    vertex, the diagonal vertical) under its weight.

    Notes
    -----
    Three mutually orthogonal fixed walls, each normal at arccos(1/sqrt(3)) from
    the vertical. Frictionless: 3 DOFs, 3 independent normals: h = 0, k = 0,
    N = 1/sqrt(3) each. Frictional: 6 DOFs, 9 unknowns, three non-collinear
    fixed contact points pin the sphere: rank 6, h = 3, k = 0.
    """
    Rz = _rotation_to_z(np.ones(3) / np.sqrt(3.0))
    walls = [Wall([0, 0, 0], Rz @ e, name=f"wall{k}") for k, e in enumerate(np.eye(3))]
    centre = Rz @ np.ones(3)
    return ContactNetwork([centre], [1.0], [[1, 0], [2, 0], [3, 0]], masses=[1.0], boundaries=walls, mu=mu,
                          loads=[[0.0, 0.0, -1.0]],
                          meta=_meta("sphere_in_corner", feasible=True, bounded=True, h0=0, k0=0, h1=3, k1=0))


def sphere_pyramid(mu: float = 0.5, mu_floor: float | None = None) -> ContactNetwork:
    """Four unit spheres: three touching on a floor, one on top, under weight.

    ``mu_floor=0`` gives the frictionless-floor case, which has no equilibrium:
    the top sphere wedges the bottom ones apart and nothing holds them. Too
    little friction has none either (see Notes for the thresholds).

    Notes
    -----
    9 contacts (3 floor, 3 bottom--bottom, 3 top--bottom). Frictionless: 12
    DOFs; no self-stress (the top sphere's three upward normals are
    independent, and a bottom sphere's two in-plane normals at 60 degrees are
    too): rank 9, h = 0, k = 3 -- the rigid horizontal translations and the
    rigid rotation about the vertical, along which the frictionless loads do no
    work; the load is infeasible (the outward push on the bottom spheres is
    resisted by nothing: moving them apart while the top one sinks is a
    mechanism with positive work). Frictional (mu = mu_floor > 0): 24 DOFs, 27
    unknowns; each bottom sphere is pinned at its floor point, leaving
    rotations about it, which the sticking contacts with the two other bottom
    spheres and with the top sphere block (the vertical spins alternate round
    an odd cycle, so they vanish): k = 0, rank 24, h = 3.

    Feasible iff ``mu >= tan(theta/2)`` (0.318) and ``mu_floor >= tan(theta/2)/4``
    (0.0795), theta = arcsin(1/sqrt(3)) the angle of a top--bottom line of centres
    from the vertical. With the bottom--bottom contacts idle, a bottom sphere
    carries its weight (through its centre and floor point P) and the floor and
    top forces; the three must meet, so the top force acts along the chord from
    the top contact Q to P, which makes the angle theta/2 with the normal at Q:
    tangential/normal = tan(theta/2). Its horizontal part tan(theta/2) W/3 (each
    top contact carries W/3 vertically) is balanced by floor friction under the
    normal force 4 W/3. Both thresholds are what a cone program finds.
    """
    muf = mu if mu_floor is None else mu_floor
    a = 2.0 / np.sqrt(3.0)  # circumradius of the bottom triangle of side 2
    ang = 2 * np.pi * np.arange(3) / 3
    bottom = np.column_stack([a * np.cos(ang), a * np.sin(ang), np.ones(3)])
    top = np.array([[0.0, 0.0, 1.0 + np.sqrt(4.0 - a * a)]])
    pos = np.vstack([bottom, top])
    floor = [Wall([0, 0, 0], [0, 0, 1], name="floor")]
    pairs = [[0, 1], [0, 2], [1, 2], [0, 3], [1, 3], [2, 3], [4, 0], [4, 1], [4, 2]]
    mus = [mu] * 6 + [muf] * 3
    half = 0.5 * np.arcsin(a / 2.0)
    feasible = mu >= np.tan(half) and muf >= np.tan(half) / 4.0
    return ContactNetwork(pos, np.ones(4), pairs, masses=np.ones(4), boundaries=floor, mu=mus,
                          loads=np.tile([0.0, 0.0, -1.0], (4, 1)),
                          meta=_meta("sphere_pyramid", feasible=bool(feasible), feasible_frictionless=False,
                                     bounded=True, h0=0, k0=3, h1=3, k1=0))


def disk_on_slope(angle_deg: float = 20.0, mu: float = 0.0) -> ContactNetwork:
    """A unit disk on a plane inclined by ``angle_deg``, under its weight.

    Notes
    -----
    One contact. Frictionless: 2 DOFs, rank 1: h = 0, k = 1 (sliding along the
    slope), and the weight does positive work along it: infeasible. Frictional:
    3 DOFs, 2 unknowns, rank 2, k = 1 (rolling); statically, the tangential
    force needed is tan(angle) * N and its torque about the centre is not
    balanced by anything, so a disk on a slope has no static solution either
    (it rolls) unless angle = 0.
    """
    t = np.deg2rad(angle_deg)
    n = np.array([-np.sin(t), np.cos(t)])
    wall = [Wall([0, 0], n, name="slope")]
    return ContactNetwork([n * 1.0], [1.0], [[1, 0]], masses=[1.0], boundaries=wall, mu=mu, loads=[[0.0, -1.0]],
                          meta=_meta("disk_on_slope", feasible=bool(angle_deg == 0), bounded=True,
                                     h0=0, k0=1, h1=0, k1=1))


def one_sided_support() -> ContactNetwork:
    """A unit disk against a wall on its left, pulled to the right (away from it).

    Notes
    -----
    One contact, normal +x. Frictionless: 2 DOFs, rank 1, h = 0, k = 1; the
    load (1, 0) needs N = -1 < 0: infeasible; the mechanism is the separation
    v = (1, 0), with H^T v = 1 >= 0 and F.v = 1 > 0.
    """
    wall = [Wall([0, 0], [1, 0], name="left")]
    return ContactNetwork([[1.0, 0.0]], [1.0], [[1, 0]], masses=[1.0], boundaries=wall, loads=[[1.0, 0.0]],
                          meta=_meta("one_sided_support", feasible=False, bounded=True, h0=0, k0=1, h1=0, k1=1))


def hole_in_load_path(nx: int = 6, ny: int = 6) -> ContactNetwork:
    """A small Fig. 8 lattice with every contact between rows ny/2-1 and ny/2 removed.

    Notes
    -----
    The top load cannot reach the floor: the side walls are frictionless and
    only push horizontally, so the upper block and the top wall sink together:
    a mechanism with positive work, infeasible.
    """
    base = fig8_network(nx=nx, ny=ny, removal=0.0, radius=1.0, density=1.0 / np.pi)
    row = np.arange(base.n_particles) // nx
    i, j = base.pairs[:, 0], base.pairs[:, 1]
    pp = i < base.n_particles
    cut = pp & (np.minimum(row[np.where(pp, i, 0)], row[j]) == ny // 2 - 1) & (
        np.maximum(row[np.where(pp, i, 0)], row[j]) == ny // 2)
    net = base.subset_contacts(~cut)
    return net.replace(meta=_meta("hole_in_load_path", feasible=False, bounded=True))


TEXTBOOK_CASES = {
    "disk_in_corner": disk_in_corner,
    "disk_four_walls": disk_four_walls,
    "three_disks_in_box": three_disks_in_box,
    "square_packing_2": lambda mu=0.5: square_packing(2, mu),
    "square_packing_3": lambda mu=0.5: square_packing(3, mu),
    "sphere_in_corner": sphere_in_corner,
    "sphere_pyramid": sphere_pyramid,
}
"""Feasible-or-labelled textbook cases by name (each takes ``mu``)."""
