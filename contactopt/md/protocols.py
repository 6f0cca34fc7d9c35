"""The paper's MD protocols, seeded and restartable, with their defaults pinned here.

Every protocol is a frozen dataclass whose field defaults are the pinned
values (docs/design.md section 6 lists what the paper leaves open); its docstring
says where each comes from. :func:`generate` runs one from a seed, or resumes
it from a checkpoint, and returns a :class:`ProtocolResult` with the final
:class:`contactopt.ContactNetwork` (forces, boundary kinds and loads), the
stopping-rule check and the networks recorded along the way.

Units are SI; in 2D masses and forces are per unit thickness (density in
kg/m^2, pressure and stiffness in N/m). Scales shared by all protocols:

* stiffness ``k_n = kappa * p * d^(d-2)`` with ``kappa = STIFFNESS_LEVEL`` =
  1000 (``d`` the mean diameter in 3D), so that overlaps are about
  ``d / kappa``, stiff enough for the forces to be those of nearly rigid grains;
* wall speeds from an inertial number ``I = eps_dot d sqrt(rho / p)``: the
  compression speed is ``V = I L / (d sqrt(rho / p))`` with ``L`` the box
  length along the motion;
* a loaded wall has the mass of ``sqrt(n)`` mean particles and the drag
  ``load / V``, so that in the loose phase it approaches at most at the
  compression speed; drag vanishes at rest;
* the initial state is a lattice (hexagonal in 2D, cubic in 3D) of pitch
  ``2 R_max (1 + LATTICE_GAP)`` with the radii drawn uniformly and assigned at
  random (seeded), at rest;
* static equilibrium by :func:`contactopt.md.equilibrium.static_check` with
  the thresholds ``ke_tol``, ``force_tol`` of the protocol.
"""

from __future__ import annotations

import json
import math
import os
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from ..errors import OptionError
from ..network import ContactNetwork
from ..structure import coordination, force_carrying
from .boundaries import CylinderWall, PlaneWall, set_wall, wall_index
from .contact_law import ContactLaw
from .equilibrium import STATIC_FORCE_TOL, STATIC_KE_TOL, StaticCheck, static_check
from .export import LE_EXPORT_TOL, to_network
from .kernels import check_threads
from .simulation import Progress, new_state, run
from .state import MDState, load_checkpoint

__all__ = [
    "BiaxialCompression",
    "UniaxialCompression",
    "BiaxialShear",
    "SimpleShear",
    "IsotropicCompression",
    "cell_pressure",
    "SHEAR_SYSTEMS",
    "ProtocolResult",
    "generate",
    "PROTOCOLS",
    "ENGINES",
]

STIFFNESS_LEVEL = 1000.0
"""``kappa``: normal stiffness over the pressure scale (module docstring)."""
LATTICE_GAP = 0.02
"""Relative gap between neighbouring sites of the initial lattice."""
COMPRESSION_INERTIAL = 1e-2
"""Inertial number of the compression (sets the wall speed)."""
SUPPORTED_FRACTION = 0.5
"""Biaxial compression stops only while the packing carries at least this
fraction of the top wall's load (so that a collision in the loose phase
cannot end it)."""
HALTED_SPEED = 0.1
"""... and while the top wall advances at less than this fraction of the compression speed."""
STATIC_CHECK_EVERY = 200
"""Steps between two evaluations of the stopping rule."""
UNIAXIAL_WIDTH_DIAMETERS = 20.0
"""Cylinder diameter of :class:`UniaxialCompression` at ``UNIAXIAL_REFERENCE_N``, in mean particle diameters."""
UNIAXIAL_REFERENCE_N = 4000
"""The paper's number of spheres, at which the cylinder is ``UNIAXIAL_WIDTH_DIAMETERS`` wide; the
width scales as ``n^(1/3)`` (docs/design.md section 6)."""


@dataclass(frozen=True)
class _Phase:
    name: str
    max_steps: int
    enter: Callable[[MDState], None]
    until: Callable[[MDState], bool] | None = None
    check_every: int = STATIC_CHECK_EVERY
    block: int = 0
    after_block: Callable[[MDState], None] | None = None


@dataclass
class ProtocolResult:
    """Outcome of :func:`generate`.

    Attributes
    ----------
    network : ContactNetwork
        Final packing with its MD forces and boundary kinds/loads.
    state : MDState
    status : str
        ``"static"`` (stopping rule met), ``"max_steps"`` (a phase ran out of
        steps; the check says what was reached), ``"stopped"`` or ``"interrupted"``.
    check : StaticCheck
    records : list of ContactNetwork
        Networks recorded along the way (shear protocols; ``record_every``).
    warnings : list of str
        Why the result may not be the packing asked for, e.g. a ``"static"``
        state without a force network (:attr:`StaticCheck.warning`); each was
        also emitted as a :class:`UserWarning`.
    """

    network: ContactNetwork
    state: MDState
    status: str
    check: StaticCheck
    records: list[ContactNetwork] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def _lattice(n: int, d: int, pitch: float, shape: Sequence[int], inside: Callable[[np.ndarray], np.ndarray] | None,
             rng: np.random.Generator) -> np.ndarray:
    if d == 2:
        nx, ny = shape
        ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
        pts = np.column_stack([(ii + 0.5 * (jj % 2)).ravel() * pitch, jj.ravel() * pitch * math.sqrt(3) / 2])
    else:
        grids = np.meshgrid(*[np.arange(s) for s in shape], indexing="ij")
        pts = np.column_stack([g.ravel() for g in grids]).astype(float) * pitch
    if inside is not None:
        pts = pts[inside(pts)]
    if pts.shape[0] < n:
        raise OptionError(f"lattice: only {pts.shape[0]} sites for {n} particles")
    pts = pts[np.lexsort(pts.T[::-1])][:n] if d == 3 else pts[:n]
    jitter = 1e-3 * pitch * rng.uniform(-1.0, 1.0, pts.shape)
    return pts + jitter


def _mean_diameter(r_min: float, r_max: float) -> float:
    return r_min + r_max


def _cd_dt(integrator: str, diameter: float, density: float, pressure: float) -> float | None:
    """The contact-dynamics time step of a protocol (None for MD, whose step comes from the contact time)."""
    if integrator != "moreau_jean":
        return None
    from ..contact.engine import cd_time_step

    return cd_time_step(diameter, density, pressure)


@dataclass(frozen=True)
class BiaxialCompression:
    """2D biaxial compression (paper Sec. II, Figs. 1-2).

    4000 disks with radii uniform in [3.7, 7.5] mm, mu_pp = 0.4, mu_pw = 0,
    e_n = 0.2, no gravity, in a rectangular box (paper). Pinned here: walls
    ``x-`` and ``y-`` fixed, ``y+`` loaded by the constant force ``p W0`` (W0 the
    initial width), ``x+`` driven inwards at the speed of inertial number
    ``inertial``; the compression stops when the stress on ``x+`` reaches that
    on ``y+`` (``|F_x+| / H >= |F_y+| / W``) while the packing carries at
    least ``SUPPORTED_FRACTION`` of the top load and the top wall advances at
    less than ``HALTED_SPEED`` times the compression speed (a jammed packing, not
    a compaction front), then ``x+`` is held fixed and the
    packing relaxes until the stopping rule holds. Exported: ``y+`` loaded,
    ``x+`` as loaded by its final reaction (``hold_as_loaded``), the others fixed.
    Pressure ``p = 1000`` N/m, density 2600 kg/m^2, linear law with
    ``k_n = kappa p``; aspect ratio H0/W0 = 1 of the initial lattice.
    """

    n: int = 4000
    r_min: float = 3.7e-3
    r_max: float = 7.5e-3
    density: float = 2600.0
    mu_pp: float = 0.4
    mu_pw: float = 0.0
    e_n: float = 0.2
    normal: str = "linear"
    pressure: float = 1000.0
    stiffness_level: float = STIFFNESS_LEVEL
    inertial: float = COMPRESSION_INERTIAL
    aspect: float = 1.0
    ke_tol: float = STATIC_KE_TOL
    force_tol: float = STATIC_FORCE_TOL
    max_compress_steps: int = 400_000
    max_relax_steps: int = 400_000
    hold_as_loaded: tuple[str, ...] = ("x+",)

    def laws(self) -> tuple[ContactLaw, ContactLaw]:
        k_n = self.stiffness_level * self.pressure
        return (ContactLaw(self.normal, k_n, self.e_n, self.mu_pp),
                ContactLaw(self.normal, k_n, self.e_n, self.mu_pw, tangential="spring" if self.mu_pw else "none"))

    def speed_scale(self, length: float) -> float:
        d = _mean_diameter(self.r_min, self.r_max)
        return self.inertial * length / (d * math.sqrt(self.density / self.pressure))

    def initial_state(self, seed: int, kernel: str = "auto", integrator: str = "verlet") -> MDState:
        rng = np.random.default_rng(seed)
        radii = rng.uniform(self.r_min, self.r_max, self.n)
        pitch = 2.0 * self.r_max * (1.0 + LATTICE_GAP)
        nx = max(2, int(math.ceil(math.sqrt(self.n / (self.aspect * math.sqrt(3) / 2)))))
        ny = int(math.ceil(self.n / nx))
        x = _lattice(self.n, 2, pitch, (nx, ny), None, rng) + self.r_max * (1.0 + LATTICE_GAP)
        w0 = (nx + 0.5) * pitch
        h0 = float(x[:, 1].max()) + pitch / 2
        load = self.pressure * w0
        v = self.speed_scale(w0)
        m_wall = math.sqrt(self.n) * float(np.mean(self.density * np.pi * radii**2))
        walls = [
            PlaneWall((0.0, 0.5 * h0), (1.0, 0.0), name="x-"),
            PlaneWall((w0, 0.5 * h0), (-1.0, 0.0), kind="driven", velocity=v, name="x+"),
            PlaneWall((0.5 * w0, 0.0), (0.0, 1.0), name="y-"),
            PlaneWall((0.5 * w0, h0), (0.0, -1.0), kind="loaded", load=load, mass=m_wall, drag=load / v, name="y+"),
        ]
        law_pp, law_pw = self.laws()
        return new_state(x, radii, law_pp=law_pp, law_pw=law_pw, density=self.density, box=((0.0, 0.0), (w0, h0)),
                         walls=walls, kernel=kernel, integrator=integrator,
                         dt=_cd_dt(integrator, _mean_diameter(self.r_min, self.r_max), self.density, self.pressure),
                         meta={"protocol": "biaxial", "params": asdict(self), "seed": seed})

    def phases(self) -> list[_Phase]:
        def balanced(s: MDState) -> bool:
            kx, ky = wall_index(s, "x+"), wall_index(s, "y+")
            p = s.wall_points()
            width = p[kx, 0] - p[wall_index(s, "x-"), 0]
            height = p[ky, 1] - p[wall_index(s, "y-"), 1]
            # the top wall must rest on a jammed packing: carried, and no longer advancing
            supported = -s.wall_force[ky] >= SUPPORTED_FRACTION * s.wall_load[ky]
            halted = s.wall_v[ky] <= HALTED_SPEED * s.wall_drive_v[kx]
            return bool(supported and halted and -s.wall_force[kx] / height >= s.wall_load[ky] / width)

        return [
            _Phase("compress", self.max_compress_steps, lambda s: None, balanced, 50),
            _Phase("relax", self.max_relax_steps, lambda s: set_wall(s, "x+", "fixed"),
                   lambda s: static_check(s, self.ke_tol, self.force_tol).met),
        ]


@dataclass(frozen=True)
class UniaxialCompression:
    """3D uniaxial compression in a cylinder (paper Figs. 3-5).

    4000 spheres, mu = 0.4 (or 0.1), constant load on the upper lid (paper).
    Pinned here (docs/design.md section 6): the cylinder is
    ``UNIAXIAL_WIDTH_DIAMETERS`` = 20 mean diameters wide at ``n = 4000``
    (``UNIAXIAL_REFERENCE_N``) and ``20 (n / 4000)^(1/3)`` wide for other ``n``
    (:meth:`width`), so that every ``n`` fills the same shape, a packing
    about half as high as it is wide (5.8 diameters and some 3 layers for
    ``n = 100``), instead of a sub-monolayer; ``width_diameters`` overrides
    the rule. e_n = 0.2, wall friction 0, no gravity; radii uniform in [3.7, 7.5] mm as in 2D;
    pressure on the lid 1e4 Pa, density 2600 kg/m^3, linear law with
    ``k_n = kappa p d``; bottom ``z-`` fixed, lid ``z+`` loaded by ``p pi R_c^2``
    and approaching at most at the speed of inertial number ``inertial``; one
    phase, until the stopping rule holds.
    """

    n: int = 4000
    mu: float = 0.4
    r_min: float = 3.7e-3
    r_max: float = 7.5e-3
    density: float = 2600.0
    mu_pw: float = 0.0
    e_n: float = 0.2
    normal: str = "linear"
    pressure: float = 1.0e4
    width_diameters: float | None = None
    stiffness_level: float = STIFFNESS_LEVEL
    inertial: float = COMPRESSION_INERTIAL
    ke_tol: float = STATIC_KE_TOL
    force_tol: float = STATIC_FORCE_TOL
    max_steps: int = 600_000
    hold_as_loaded: tuple[str, ...] = ()

    def laws(self) -> tuple[ContactLaw, ContactLaw]:
        d = _mean_diameter(self.r_min, self.r_max)
        k_n = self.stiffness_level * self.pressure * d
        return (ContactLaw(self.normal, k_n, self.e_n, self.mu),
                ContactLaw(self.normal, k_n, self.e_n, self.mu_pw, tangential="spring" if self.mu_pw else "none"))

    def width(self) -> float:
        """Cylinder diameter in mean particle diameters: ``width_diameters`` if
        given, else ``UNIAXIAL_WIDTH_DIAMETERS (n / UNIAXIAL_REFERENCE_N)^(1/3)``."""
        if self.width_diameters is not None:
            return float(self.width_diameters)
        return UNIAXIAL_WIDTH_DIAMETERS * (self.n / UNIAXIAL_REFERENCE_N) ** (1.0 / 3.0)

    def initial_state(self, seed: int, kernel: str = "auto", integrator: str = "verlet") -> MDState:
        rng = np.random.default_rng(seed)
        radii = rng.uniform(self.r_min, self.r_max, self.n)
        d = _mean_diameter(self.r_min, self.r_max)
        rc = 0.5 * self.width() * d
        pitch = 2.0 * self.r_max * (1.0 + LATTICE_GAP)
        m = int(math.ceil(2 * rc / pitch)) + 1
        reach = rc - self.r_max * (1.0 + LATTICE_GAP)

        def inside(p: np.ndarray) -> np.ndarray:
            return np.hypot(p[:, 0] - (m - 1) * pitch / 2, p[:, 1] - (m - 1) * pitch / 2) <= reach

        per_layer = int(np.count_nonzero(inside(_lattice(m * m, 3, pitch, (m, m, 1), None, rng))))
        layers = int(math.ceil(self.n / max(per_layer, 1)))
        x = _lattice(self.n, 3, pitch, (m, m, layers), inside, rng)
        x[:, :2] -= (m - 1) * pitch / 2
        x[:, 2] += self.r_max * (1.0 + LATTICE_GAP)
        h0 = float(x[:, 2].max()) + pitch / 2
        load = self.pressure * math.pi * rc**2
        v = self.inertial * h0 / (d * math.sqrt(self.density / self.pressure))
        m_wall = math.sqrt(self.n) * float(np.mean(self.density * 4.0 / 3.0 * np.pi * radii**3))
        walls = [
            PlaneWall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), name="z-"),
            PlaneWall((0.0, 0.0, h0), (0.0, 0.0, -1.0), kind="loaded", load=load, mass=m_wall, drag=load / v,
                      name="z+"),
        ]
        law_pp, law_pw = self.laws()
        return new_state(x, radii, law_pp=law_pp, law_pw=law_pw, density=self.density,
                         box=((-rc, -rc, 0.0), (rc, rc, h0)), walls=walls,
                         cylinder=CylinderWall((0.0, 0.0, 0.0), (0.0, 0.0, 1.0), rc), kernel=kernel,
                         integrator=integrator, dt=_cd_dt(integrator, d, self.density, self.pressure),
                         meta={"protocol": "uniaxial", "params": asdict(self), "seed": seed,
                               "cylinder_width_diameters": self.width()})

    def phases(self) -> list[_Phase]:
        return [_Phase("settle", self.max_steps, lambda s: None,
                       lambda s: static_check(s, self.ke_tol, self.force_tol).met)]


SHEAR_SYSTEMS = {"A": 500.0, "B": 300.0, "C": 60.0}
"""Confining pressures [N/m] of the paper's systems A, B, C (same strain rate).

Calibrated so that the force-carrying coordination ``z`` (``meta["z_force_carrying"]``
of the recorded networks: particle--particle contacts with ``r_n > FORCE_FLOOR <N>``,
``2 n_c / n`` over all particles) comes out near the paper's 2.4 / 2.1 / 1.6 late
in the shear of :class:`BiaxialShear` at its defaults (``strain_rate = 2`` /s,
``max_strain = 0.4``). Measured with ``n = 3000``, seed 0, ``z`` averaged over the
records at strains 0.30-0.40 (the shear is a transient: ``z`` first rises to
about 3.7 at strain 0.1 as the wall compacts the packing, then falls as the top
wall lifts; at 140 N/m it rises again beyond strain 0.45):

* A: ``p = 500``, ``I = eps_dot d sqrt(rho/p) = 0.051``, ``z = 2.36``;
* B: ``p = 300``, ``I = 0.066``, ``z = 2.05``;
* C: ``p = 60``, ``I = 0.147``, ``z = 1.62``.

(Same average over a sparser record, every 600 steps: 1000 N/m about 2.9, 400 N/m
about 2.3, 140 N/m about 1.9.) The standard deviation between the 12 records is
0.12 (A, B) and 0.18 (C); at ``n = 500``-1000 the fall comes earlier
(strain 0.1-0.2) and goes lower, so these values belong to ``n = 3000``."""


@dataclass(frozen=True)
class BiaxialShear:
    """2D biaxial shear by fast motion of a wall (paper Figs. 6-7, systems A/B/C).

    3000 disks (paper), otherwise the material of :class:`BiaxialCompression`.
    Pinned here: the packing is first prepared by :class:`BiaxialCompression`
    at the confining pressure of the system (``SHEAR_SYSTEMS``), then ``x+``
    is driven inwards at the strain rate ``strain_rate`` (the same for A, B,
    C) while ``y+`` stays loaded, its drag now ``load / (strain_rate W_0)``
    (``W_0`` the width when the shear starts: the drag of the module docstring at
    the shear's speed scale, so that the top wall can lift as the packing
    dilates), up to the strain ``max_strain``; a network is recorded every
    ``record_every`` steps. The stiffness is ``k_n = kappa * 1000 N/m`` for all
    three: only the pressure differs. ``strain_rate`` and the pressures are
    calibrated together on the force-carrying ``z`` (``SHEAR_SYSTEMS``).
    """

    system: str = "B"
    n: int = 3000
    strain_rate: float = 2.0
    max_strain: float = 0.4
    record_every: int = 250
    prepare: BiaxialCompression = field(default_factory=lambda: BiaxialCompression(n=3000, ke_tol=1e-4,
                                                                                   force_tol=1e-2))
    hold_as_loaded: tuple[str, ...] = ("x+",)

    def __post_init__(self) -> None:
        if self.system not in SHEAR_SYSTEMS:
            raise OptionError(f"system: unknown shear system {self.system!r}; expected one of {list(SHEAR_SYSTEMS)}")

    def _prep(self) -> BiaxialCompression:
        p = SHEAR_SYSTEMS[self.system]
        return replace(self.prepare, n=self.n, pressure=p, stiffness_level=STIFFNESS_LEVEL * 1000.0 / p)

    def initial_state(self, seed: int, kernel: str = "auto", integrator: str = "verlet") -> MDState:
        st = self._prep().initial_state(seed, kernel, integrator)
        st.meta.update({"protocol": "shear", "system": self.system, "shear_params": asdict(self)})
        return st

    def phases(self) -> list[_Phase]:
        prep = self._prep().phases()

        def start(s: MDState) -> None:
            p = s.wall_points()
            width = p[wall_index(s, "x+"), 0] - p[wall_index(s, "x-"), 0]
            s.meta["shear_width0"] = float(width)
            set_wall(s, "x+", "driven", velocity=self.strain_rate * width)
            # the top wall's drag follows the shear speed (module docstring: drag = load / V)
            set_wall(s, "y+", "loaded", drag=float(s.wall_load[wall_index(s, "y+")]) / (self.strain_rate * width))

        def strained(s: MDState) -> bool:
            p = s.wall_points()
            width = p[wall_index(s, "x+"), 0] - p[wall_index(s, "x-"), 0]
            return bool(1.0 - width / s.meta["shear_width0"] >= self.max_strain)

        return prep + [_Phase("shear", 10**9, start, strained, 10)]


@dataclass(frozen=True)
class SimpleShear:
    """2D simple shear with Lees--Edwards periodic boundaries (paper Fig. 9).

    Pinned here: ``n`` disks of the 2D material (radii [3.7, 7.5] mm, mu =
    0.4, e_n = 0.2) in a square periodic cell, compressed isotropically by
    affine shrinking of the cell (strain rate ``compress_rate``, applied every
    ``block`` steps) to the packing fraction ``phi``, then sheared at the rate
    ``shear_rate`` with the initial linear profile. The time step is trimmed so
    that the Lees--Edwards offset returns to a multiple of the cell length
    every ``steps_per_period`` steps; networks are recorded there (strain
    ``L_0 / L_1 = 1`` apart) up to ``periods`` of them.
    """

    n: int = 1000
    r_min: float = 3.7e-3
    r_max: float = 7.5e-3
    density: float = 2600.0
    mu: float = 0.4
    e_n: float = 0.2
    k_n: float = 1.0e6
    phi: float = 0.84
    compress_rate: float = 1.0
    block: int = 20
    shear_rate: float = 1.0
    periods: int = 2
    hold_as_loaded: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if not self.shear_rate > 0:
            raise OptionError(f"shear_rate: must be positive (flow along +x for y increasing), got {self.shear_rate}")

    def initial_state(self, seed: int, kernel: str = "auto", integrator: str = "verlet") -> MDState:
        if integrator == "moreau_jean":
            raise OptionError("simple_shear: an MD protocol (paper Fig. 9); contact dynamics cannot run it: the "
                              "affine shrinking of the cell would interpenetrate rigid particles and Lees-Edwards "
                              "cells are MD only")
        rng = np.random.default_rng(seed)
        radii = rng.uniform(self.r_min, self.r_max, self.n)
        pitch = 2.0 * self.r_max * (1.0 + LATTICE_GAP)
        nx = int(math.ceil(math.sqrt(self.n / (math.sqrt(3) / 2))))
        ny = int(math.ceil(self.n / nx))
        ny += ny % 2
        x = _lattice(self.n, 2, pitch, (nx, ny), None, rng) + pitch / 4
        box = ((0.0, 0.0), (nx * pitch, ny * pitch * math.sqrt(3) / 2))
        law = ContactLaw("linear", self.k_n, self.e_n, self.mu)
        return new_state(x, radii, law_pp=law, law_pw=law, density=self.density, box=box, periodic=(True, True),
                         kernel=kernel, integrator=integrator,
                         meta={"protocol": "simple_shear", "params": asdict(self), "seed": seed})

    def phases(self) -> list[_Phase]:
        area = float(np.pi * (self.r_max**3 - self.r_min**3) / (3 * (self.r_max - self.r_min)) * self.n)

        def shrink(s: MDState) -> None:
            f = 1.0 - self.compress_rate * s.dt * self.block
            s.x[:] = s.box_lo + (s.x - s.box_lo) * f
            s.box_hi[:] = s.box_lo + s.box_lengths * f

        def dense(s: MDState) -> bool:
            return bool(area / float(np.prod(s.box_lengths)) >= self.phi)

        def start(s: MDState) -> None:
            L = s.box_lengths
            period = L[0] / (self.shear_rate * L[1])
            steps = int(math.ceil(period / s.dt))
            s.dt = period / steps
            s.meta["steps_per_period"] = steps
            s.shear_rate = self.shear_rate
            s.le_offset = 0.0
            s.v[:, 0] += self.shear_rate * (s.x[:, 1] - s.box_lo[1] - 0.5 * L[1])

        def enough(s: MDState) -> bool:
            return s.phase_step >= self.periods * int(s.meta["steps_per_period"])

        return [_Phase("compress", 10**7, lambda s: None, dense, self.block, self.block, shrink),
                _Phase("shear", 10**9, start, enough, 1)]


def cell_pressure(state: MDState) -> float:
    """Mean contact pressure of a periodic cell, ``p = sum_c f_n,c |l_c| / (d V)``.

    The trace over ``d`` of the Love--Weber stress ``V^-1 sum_c f_c (x) l_c``
    (``l_c`` the minimum-image branch vector, along the normal, so that
    ``f_c . l_c = f_n,c |l_c|``), from the last force evaluation.
    """
    from .kernels import pair_geometry

    on = state.overlap > 0
    if not np.any(on):
        return 0.0
    pr = state.pairs[on]
    delta, _, _ = pair_geometry(state.x, pr[:, 0], pr[:, 1], state.box_lengths, state.periodic, state.le_offset,
                                state.shear_rate * state.box_lengths[1], state.lees_edwards)
    dist = np.sqrt(np.sum(delta * delta, axis=1))
    return float(np.sum(state.fn[on] * dist) / (state.dim * np.prod(state.box_lengths)))


@dataclass(frozen=True)
class IsotropicCompression:
    """Isotropic compression of a periodic cell to a target pressure (3D, or 2D with ``dim = 2``).

    Pinned here: ``n`` particles of the paper's material (radii uniform in
    [3.7, 7.5] mm, mu = 0.4, e_n = 0.2, density 2600, linear law with
    ``k_n = kappa p d^(d-2)``), no gravity, no walls, the cell periodic in
    every direction. Initial state: a cubic (3D) or hexagonal (2D) lattice of
    pitch ``2 R_max (1 + LATTICE_GAP)`` filling the cell. Every ``block``
    steps the cell and the positions shrink affinely by the factor
    ``1 - eps' dt block`` with the servo-controlled strain rate
    ``eps' = eps'_0 clip(1 - p / p_target, -1, 1)``, ``eps'_0`` that of the
    inertial number ``inertial`` (module docstring) and ``p`` the contact
    pressure (:func:`cell_pressure`): full speed in the loose phase, slower near
    the target, expansion above it. Stopping rule: ``|p / p_target - 1| <=
    pressure_tol`` and the static check (``ke_tol``, ``force_tol``). Pressure
    ``p_target = 1e4`` Pa (N/m in 2D), as the uniaxial lid.
    """

    n: int = 4000
    dim: int = 3
    r_min: float = 3.7e-3
    r_max: float = 7.5e-3
    density: float = 2600.0
    mu: float = 0.4
    e_n: float = 0.2
    normal: str = "linear"
    pressure: float = 1.0e4
    stiffness_level: float = STIFFNESS_LEVEL
    inertial: float = COMPRESSION_INERTIAL
    block: int = 20
    pressure_tol: float = 0.01
    ke_tol: float = STATIC_KE_TOL
    force_tol: float = STATIC_FORCE_TOL
    max_steps: int = 2_000_000
    hold_as_loaded: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.dim not in (2, 3):
            raise OptionError(f"isotropic.dim: must be 2 or 3, got {self.dim}")
        if not (self.pressure > 0 and self.pressure_tol > 0 and self.block >= 1):
            raise OptionError(f"isotropic: pressure, pressure_tol must be positive and block >= 1, got "
                              f"{self.pressure}, {self.pressure_tol}, {self.block}")

    def law(self) -> ContactLaw:
        d = _mean_diameter(self.r_min, self.r_max)
        return ContactLaw(self.normal, self.stiffness_level * self.pressure * d ** (self.dim - 2), self.e_n, self.mu)

    def strain_rate(self) -> float:
        """``eps'_0 = I / (d sqrt(rho / p))``, the full compression rate."""
        return self.inertial / (_mean_diameter(self.r_min, self.r_max) * math.sqrt(self.density / self.pressure))

    def initial_state(self, seed: int, kernel: str = "auto", integrator: str = "verlet") -> MDState:
        if integrator == "moreau_jean":
            raise OptionError("isotropic: an MD protocol; contact dynamics cannot run it (the affine shrinking of "
                              "the cell would interpenetrate rigid particles)")
        rng = np.random.default_rng(seed)
        radii = rng.uniform(self.r_min, self.r_max, self.n)
        pitch = 2.0 * self.r_max * (1.0 + LATTICE_GAP)
        if self.dim == 2:
            nx = int(math.ceil(math.sqrt(self.n / (math.sqrt(3) / 2))))
            ny = int(math.ceil(self.n / nx))
            ny += ny % 2
            shape: tuple[int, ...] = (nx, ny)
            hi: tuple[float, ...] = (nx * pitch, ny * pitch * math.sqrt(3) / 2)
        else:
            m = int(math.ceil(self.n ** (1.0 / 3.0) - 1e-9))
            shape = (m, m, m)
            hi = (m * pitch,) * 3
        x = _lattice(self.n, self.dim, pitch, shape, None, rng) + pitch / 4
        return new_state(x, radii, law_pp=self.law(), density=self.density, box=((0.0,) * self.dim, hi),
                         periodic=(True,) * self.dim, kernel=kernel, integrator=integrator,
                         meta={"protocol": "isotropic", "params": asdict(self), "seed": seed})

    def phases(self) -> list[_Phase]:
        rate0 = self.strain_rate()

        def shrink(s: MDState) -> None:
            rate = rate0 * min(1.0, max(-1.0, 1.0 - cell_pressure(s) / self.pressure))
            f = 1.0 - rate * s.dt * self.block
            s.x[:] = s.box_lo + (s.x - s.box_lo) * f
            s.box_hi[:] = s.box_lo + s.box_lengths * f

        def done(s: MDState) -> bool:
            if abs(cell_pressure(s) / self.pressure - 1.0) > self.pressure_tol:
                return False
            return static_check(s, self.ke_tol, self.force_tol).met

        return [_Phase("compress", self.max_steps, lambda s: None, done, self.block, self.block, shrink)]


PROTOCOLS: dict[str, type] = {"biaxial": BiaxialCompression, "uniaxial": UniaxialCompression,
                              "shear": BiaxialShear, "simple_shear": SimpleShear, "isotropic": IsotropicCompression}
"""Protocol names of ``contactopt generate``."""

Protocol = BiaxialCompression | UniaxialCompression | BiaxialShear | SimpleShear | IsotropicCompression


def _record(state: MDState, protocol: Protocol) -> ContactNetwork:
    net = to_network(state, protocol.hold_as_loaded)
    net.meta["z_force_carrying"] = coordination(net, force_carrying(net))["z"]
    net.meta["phase"], net.meta["phase_step"] = state.phase, int(state.phase_step)
    if "shear_width0" in state.meta:  # BiaxialShear: the wall strain 1 - W / W_0
        p = state.wall_points()
        width = p[wall_index(state, "x+"), 0] - p[wall_index(state, "x-"), 0]
        net.meta["strain"] = float(1.0 - width / state.meta["shear_width0"])
    return net


def _final(state: MDState, protocol: Protocol, records: list[ContactNetwork]) -> ContactNetwork:
    """The network to return: the state's, or under Lees--Edwards the last one recorded at a whole offset."""
    if state.lees_edwards:
        if records:
            return records[-1]
        frac = state.le_offset / state.box_lengths[0]
        if min(frac, 1.0 - frac) > LE_EXPORT_TOL:
            return to_network(_without_shear(state), protocol.hold_as_loaded)
    return _record(state, protocol)


def _without_shear(state: MDState) -> MDState:
    """A copy of ``state`` seen as a plain periodic packing (used before the first whole period)."""
    from copy import deepcopy

    st = deepcopy(state)
    st.shear_rate = 0.0
    st.le_offset = 0.0
    return st


ENGINES = ("md", "cd")
"""``md``: soft particles (springs, :mod:`contactopt.md`); ``cd``: rigid particles by contact
dynamics (:mod:`contactopt.contact.engine`)."""


def generate(
    protocol: Protocol,
    seed: int = 0,
    *,
    engine: str = "md",
    kernel: str = "auto",
    threads: int | None = None,
    integrator: str = "verlet",
    cd_method: str = "nsgs",
    cd_tol: float | None = None,
    cd_theta: float = 0.5,
    cd_max_iter: int | None = None,
    cd_e_n: float | None = None,
    dt: float | None = None,
    dump_steps: str | os.PathLike[str] | None = None,
    dump_every: int = 1,
    checkpoint: str | os.PathLike[str] | None = None,
    checkpoint_every: int = 0,
    resume: bool = False,
    callback: Callable[[Progress], None] | None = None,
    progress_every: int = 1000,
    snapshot_every: int = 0,
    on_snapshot: Callable[[MDState], None] | None = None,
    record: bool = True,
    on_record: Callable[[ContactNetwork], None] | None = None,
) -> ProtocolResult:
    """Run (or resume) an MD protocol and return its final network.

    Parameters
    ----------
    protocol : BiaxialCompression, UniaxialCompression, BiaxialShear, SimpleShear or IsotropicCompression
        The protocol and its parameters (defaults pinned in this module).
    seed : int
        Seed of the initial radii, lattice jitter and assignment.
    engine : {"md", "cd"}
        ``"md"``: the MD laws of the protocol; ``"cd"``: the same system with
        rigid particles by contact dynamics (Moreau--Jean, integrator
        ``"moreau_jean"``, :mod:`contactopt.contact.engine`: Newton restitution
        ``e_n`` of the protocol, its friction, the same walls, phases and
        stopping rule; not :class:`SimpleShear`).
    kernel, integrator
        See :func:`contactopt.md.simulation.new_state` (MD only).
    threads : int, optional
        Threads of the compiled pair loop (MD only; :mod:`contactopt.md.kernels`,
        "Threads"); default 1, or on ``resume`` the count the checkpoint was
        written with (the continuation is bit-identical only at that count).
    cd_method, cd_tol, cd_theta, cd_max_iter, cd_e_n
        Contact dynamics: the step solver (:func:`contactopt.contact.solve_contact`), its
        tolerance (Siconos error; default ``CD_TOL`` of :mod:`contactopt.md.state`), theta of
        the theta-method, the sweep cap (default ``CD_MAX_ITER``) and Newton's restitution
        (default the protocol's ``e_n``; 0 is allowed).
    dt : float, optional
        Contact dynamics: the time step (default
        :func:`contactopt.contact.engine.cd_time_step` of the protocol's material and pressure).
    dump_steps, dump_every
        Contact dynamics: write the step problem of every ``dump_every``-th step
        as an FCLIB file ``dump_steps/step_NNNNNNNN.hdf5`` (global form).
    checkpoint, checkpoint_every
        Checkpoint path, written every ``checkpoint_every`` steps, at the end
        of every phase and on interrupt.
    resume : bool
        Continue from ``checkpoint`` (which must exist) instead of starting anew;
        the continuation is bit-identical to an uninterrupted run.
    callback, progress_every
        Progress reports (:func:`contactopt.md.simulation.run`).
    snapshot_every, on_snapshot
        ``on_snapshot(state)`` every ``snapshot_every`` steps.
    record : bool
        Record networks during shear phases (every ``record_every`` steps of a
        :class:`BiaxialShear`, every period of a :class:`SimpleShear`). Networks
        recorded before an interruption are not in the checkpoint: write them
        from ``on_record`` to keep them.
    on_record : callable, optional
        Called with every network recorded (``record``), as it is recorded, e.g. to
        write it to a file so that a resumed run still has the records made before
        an interruption.

    Raises
    ------
    OptionError
        On ``resume`` without a checkpoint, or with a checkpoint written by
        a protocol with other parameters.

    Warns
    -----
    UserWarning
        When the final state has no force network (:attr:`StaticCheck.warning`),
        also kept in ``ProtocolResult.warnings`` and in ``describe()`` of the check.
    """
    from .state import CD_MAX_ITER, CD_TOL, save_checkpoint

    if engine not in ENGINES:
        raise OptionError(f"engine: unknown engine {engine!r}; expected one of {ENGINES}")
    if resume:
        if checkpoint is None or not os.path.exists(checkpoint):
            raise OptionError(f"resume: checkpoint {checkpoint!r} does not exist")
        state = load_checkpoint(checkpoint)
        key = "shear_params" if isinstance(protocol, BiaxialShear) else "params"
        saved = json.dumps(state.meta.get(key), sort_keys=True)
        if saved != json.dumps(asdict(protocol), sort_keys=True):
            raise OptionError(
                f"resume: checkpoint {checkpoint} was written by a {state.meta.get('protocol')!r} run with other "
                f"parameters ({saved}); resume with the same protocol and parameters"
            )
        if (state.integrator == "moreau_jean") != (engine == "cd"):
            raise OptionError(f"resume: checkpoint {checkpoint} was written by the "
                              f"{'cd' if state.integrator == 'moreau_jean' else 'md'} engine; resume with that engine")
    else:
        state = protocol.initial_state(seed, kernel, "moreau_jean" if engine == "cd" else integrator)
        if engine == "cd":
            state.cd_method, state.cd_theta = cd_method, float(cd_theta)
            state.cd_tol = CD_TOL if cd_tol is None else float(cd_tol)
            state.cd_max_iter = CD_MAX_ITER if cd_max_iter is None else int(cd_max_iter)
            state.cd_e_n = cd_e_n
            state.meta["engine"] = "cd"
            if dt is not None:
                if not (math.isfinite(dt) and dt > 0):
                    raise OptionError(f"dt: must be a positive number, got {dt}")
                state.dt = float(dt)
    if threads is not None:
        if engine == "cd" and threads != 1:
            raise OptionError("threads: the cd engine has no threaded loop; threads is for md")
        state.threads = check_threads(threads, state.kernel)
    if dt is not None and engine != "cd":
        raise OptionError("dt: the MD step comes from the contact time (contactopt.md.simulation); dt is for cd")
    if dump_steps is not None:
        if engine != "cd":
            raise OptionError("dump_steps: only the cd engine has step problems to write")
        if dump_every < 1:
            raise OptionError(f"dump_every: must be >= 1, got {dump_every}")
        state.meta["cd_dump"] = {"dir": os.fspath(dump_steps), "every": int(dump_every)}
    tol = (getattr(protocol, "ke_tol", STATIC_KE_TOL), getattr(protocol, "force_tol", STATIC_FORCE_TOL))
    phases = protocol.phases()
    names = [p.name for p in phases]
    start = names.index(state.phase) if state.phase in names else 0
    records: list[ContactNetwork] = []
    status = "static"
    for phase in phases[start:]:
        if state.phase != phase.name:
            state.phase = phase.name
            state.phase_step = 0
            phase.enter(state)
        every = 0
        if record and phase.name == "shear":
            every = int(state.meta.get("steps_per_period", getattr(protocol, "record_every", 0)))

        def snap(s: MDState, every: int = every) -> None:
            if on_snapshot is not None and snapshot_every and s.step % snapshot_every == 0:
                on_snapshot(s)
            if every and s.phase_step % every == 0:
                records.append(_record(s, protocol))
                if on_record is not None:
                    on_record(records[-1])

        while True:
            remaining = phase.max_steps - state.phase_step
            if phase.block:
                remaining = min(remaining, phase.block - state.phase_step % phase.block)
            try:
                # snap acts on records (phase_step multiples) or on snapshot_every multiples only
                snap_every = 1 if every else (snapshot_every if on_snapshot is not None else 0)
                res = run(state, remaining, until=phase.until, check_every=phase.check_every, callback=callback,
                          progress_every=progress_every, snapshot_every=snap_every, on_snapshot=snap,
                          checkpoint=checkpoint, checkpoint_every=checkpoint_every)
                stop = res.status
                if stop not in ("stopped", "interrupted"):
                    if res.status == "until" or state.phase_step >= phase.max_steps:
                        if res.status != "until":
                            status = "max_steps"
                        break
                    if phase.after_block is not None:
                        phase.after_block(state)
            except KeyboardInterrupt:  # between two runs: the state is whole, keep it
                stop = "interrupted"
                if checkpoint is not None:
                    save_checkpoint(state, checkpoint)
            if stop in ("stopped", "interrupted"):
                return ProtocolResult(_final(state, protocol, records), state, stop, static_check(state, *tol),
                                      records)
        if checkpoint is not None:
            save_checkpoint(state, checkpoint)
    check = static_check(state, *tol)
    net = _final(state, protocol, records)
    if isinstance(protocol, (BiaxialShear, SimpleShear)):
        status = "sheared"
    net.meta["static_check"] = check.describe()
    notes = [f"{status} state: {check.warning}"] if check.warning else []
    for note in notes:
        warnings.warn(f"generate: {note}", UserWarning, stacklevel=2)
    return ProtocolResult(net, state, status, check, records, notes)
