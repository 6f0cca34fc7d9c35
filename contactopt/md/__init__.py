"""Molecular dynamics of soft disks and spheres (docs/design.md section 5).

The paper's MD side: soft particles with a repulsive contact law and
(regularised) Coulomb friction, used to build static and sheared packings
whose contact networks are then analysed and re-solved.

Conventions (docs/design.md section 2)
--------------------------------------
* Arrays: positions ``x`` and velocities ``v`` (n, d); spins ``w`` (n, 1) in
  2D, (n, 3) in 3D; the Verlet list ``pairs`` (n_pairs, 2) with i < j.
* A contact's normal points from i to j (from a wall into the particle);
  the overlap ``delta = R_i + R_j - |x_j - x_i| > 0``; the force is that on j
  and its normal part ``f_n >= 0`` is compressive.
* Exported networks (:func:`to_network`) carry the local reactions
  ``r = (r_n, r_t...)`` of :mod:`contactopt.frames` in ``network.forces``.

Parts (each a module, with the state passed in and returned):

* :mod:`.contact_law` -- linear / Hertz normal laws with damping from e_n,
  Cundall--Strack tangential spring or viscous-regularised Coulomb law;
* :mod:`.neighbors` -- cKDTree Verlet list with a skin, history kept across rebuilds;
* :mod:`.kernels` -- the pair-force loop (numpy path and numba kernel);
* :mod:`.forces` -- total forces on particles and walls;
* :mod:`.integrators` -- velocity Verlet and Gear's fifth-order predictor--corrector;
* :mod:`.boundaries` -- fixed / driven / loaded walls, cylinder, periodic box, Lees--Edwards, gravity;
* :mod:`.state` -- the state dataclass and atomic, bit-identical checkpoints;
* :mod:`.simulation` -- :func:`new_state` (time step from the contact time) and :func:`run`;
* :mod:`.equilibrium` -- the stopping rule for static equilibrium;
* :mod:`.export` -- the :class:`contactopt.ContactNetwork` of a state;
* :mod:`.protocols` -- the paper's protocols with their defaults pinned, and :func:`generate`.

Examples
--------
>>> import numpy as np
>>> from contactopt.md import ContactLaw, new_state, run
>>> law = ContactLaw("linear", k_n=1e6, e_n=0.5, mu=0.0, tangential="none")
>>> st = new_state([[0.0, 0.0], [2.1e-3, 0.0]], [1e-3, 1e-3], law_pp=law,
...                velocities=[[0.5, 0.0], [-0.5, 0.0]], box=([-1, -1], [1, 1]))
>>> res = run(st, 2000, until=lambda s: bool(s.overlap[0] < 0 and s.v[0, 0] < 0), check_every=1,
...           progress_every=0)
>>> res.status, round(float(st.v[1, 0] - st.v[0, 0]), 2)
('until', 0.51)
"""

from .boundaries import CylinderWall, PlaneWall, box_walls, set_wall
from .contact_law import ContactLaw, contact_time, hertz_damping, linear_damping_ratio
from .equilibrium import StaticCheck, static_check
from .export import to_network
from .protocols import (
    PROTOCOLS,
    SHEAR_SYSTEMS,
    BiaxialCompression,
    BiaxialShear,
    IsotropicCompression,
    ProtocolResult,
    SimpleShear,
    UniaxialCompression,
    generate,
)
from .simulation import Progress, RunResult, check_time_step, default_time_step, new_state, run
from .state import MDState, load_checkpoint, save_checkpoint

__all__ = [
    "ContactLaw",
    "contact_time",
    "hertz_damping",
    "linear_damping_ratio",
    "PlaneWall",
    "CylinderWall",
    "box_walls",
    "set_wall",
    "MDState",
    "save_checkpoint",
    "load_checkpoint",
    "new_state",
    "run",
    "default_time_step",
    "check_time_step",
    "Progress",
    "RunResult",
    "StaticCheck",
    "static_check",
    "to_network",
    "BiaxialCompression",
    "UniaxialCompression",
    "BiaxialShear",
    "SimpleShear",
    "IsotropicCompression",
    "SHEAR_SYSTEMS",
    "PROTOCOLS",
    "ProtocolResult",
    "generate",
]
