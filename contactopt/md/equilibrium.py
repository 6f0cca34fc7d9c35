"""The stopping rule for "static equilibrium" of an MD packing.

Two measures, both dimensionless:

* ``ke_ratio = E_k / E_el``: kinetic energy over the elastic energy stored in
  the contacts (the same ratio per particle). ``E_k`` (translation and
  rotation) counts the particles with at least ``d`` touching contacts (``d``
  = 2 for disks, 3 for spheres): a particle with fewer has a rigid motion that
  keeps every contact point in place -- a rattler free in its cage or sliding
  along a frictionless wall, a disk rolling on its one contact, a sphere
  spinning about the line through its two contacts -- which no contact force
  resists or damps: it goes on for a long time (a spin for ever) without
  changing any force. With ``d`` contacts (not on one line) no rigid motion
  keeps them all in place, and the particle counts. (Counting spheres held
  by two contacts, a periodic 3D packing of 1000 spheres compressed to its
  pressure kept ``E_k / E_el`` at 5e-5 for 2 million steps, all of it in the
  spins of such spheres; counting from three, it met 1e-6 after 107 000.) In a
  cylinder with frictionless walls, the rigid rotation of the whole packing
  about the axis is a free mode that no contact damps (its angular momentum
  is conserved) and that changes no force: it is subtracted first
  (``Omega = L_axis / I_axis`` over the held particles);
* ``residual = max_b max(|F_b|, |tau_b| / R_b) / <N>``: the largest
  per-particle force-balance residual (net force, torque over radius; for a
  loaded wall its net force along its normal) relative to the mean normal
  force of the touching contacts.

The state counts as static when ``ke_ratio <= ke_tol`` and
``residual <= force_tol``; :class:`StaticCheck` says which of the two held.
Defaults (``STATIC_KE_TOL``, ``STATIC_FORCE_TOL``) are pinned here.

A state can meet both and still be no packing: spheres pinched between two
walls with no contact between them (a sub-monolayer) are at rest and
balanced. :class:`StaticCheck` counts the touching contacts, and its
``warning`` (repeated by :meth:`StaticCheck.describe`) says so when there are
fewer than :data:`contactopt.distribution.MIN_NETWORK_Z` = 1 touching
particle--particle contacts per particle (``z = 2 n_pp / n``): the forces are
then wall reactions, not a force network. Without any touching contact the
ratios are undefined (``inf``) and the rule is not met.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from ..distribution import MIN_NETWORK_Z
from .forces import elastic_energy
from .state import WALL_KINDS, MDState

__all__ = ["StaticCheck", "static_check", "STATIC_KE_TOL", "STATIC_FORCE_TOL"]

STATIC_KE_TOL = 1e-6
"""Default bound on ``E_k / E_el``."""
STATIC_FORCE_TOL = 1e-3
"""Default bound on the per-particle residual relative to ``<N>``."""


@dataclass(frozen=True)
class StaticCheck:
    """Result of :func:`static_check`.

    Attributes
    ----------
    ke_ratio, residual, mean_force : float
    ke_met, force_met : bool
        Whether each criterion held.
    ke_tol, force_tol : float
    n_contacts, n_wall_contacts : int
        Touching particle--particle and particle--wall contacts.
    z : float
        ``2 n_contacts / n``, touching particle--particle contacts per particle.
    """

    ke_ratio: float
    residual: float
    mean_force: float
    ke_met: bool
    force_met: bool
    ke_tol: float
    force_tol: float
    n_contacts: int
    n_wall_contacts: int
    z: float

    @property
    def met(self) -> bool:
        """Both criteria held."""
        return self.ke_met and self.force_met

    @property
    def warning(self) -> str:
        """Why a state that meets the rule is still no packing (module docstring); empty if none."""
        if self.n_contacts + self.n_wall_contacts == 0:
            return "no touching contact: nothing carries a force"
        if self.z < MIN_NETWORK_Z:
            return (f"no force network: {self.n_contacts} particle-particle contact(s), z = {self.z:.3g} < "
                    f"{MIN_NETWORK_Z:g} per particle ({self.n_wall_contacts} wall contacts); too few particles "
                    "for the container?")
        return ""

    def describe(self) -> str:
        """One line naming the values, the thresholds and which were met, and the warning if any."""
        line = (f"E_k/E_el = {self.ke_ratio:.3g} ({'met' if self.ke_met else 'not met'}, tol {self.ke_tol:g}); "
                f"max residual/<N> = {self.residual:.3g} ({'met' if self.force_met else 'not met'}, "
                f"tol {self.force_tol:g}); z = {self.z:.3g}")
        return f"{line}; WARNING: {self.warning}" if self.warning else line


def _without_axial_rotation(state: MDState, held: NDArray[np.bool_]) -> tuple[NDArray[np.float64],
                                                                           NDArray[np.float64]]:
    """Velocities and spins of the ``held`` particles less the rigid rotation about the cylinder axis."""
    a = state.cyl_axis
    rel = state.x[held] - state.cyl_point
    perp = rel - np.outer(rel @ a, a)
    m, inertia = state.mass[held], state.inertia[held]
    ang = np.sum(m * (np.cross(perp, state.v[held]) @ a)) + np.sum(inertia * (state.w[held] @ a))
    moment = np.sum(m * np.sum(perp**2, axis=1)) + np.sum(inertia)
    omega = ang / moment
    return state.v[held] - omega * np.cross(a, perp), state.w[held] - omega * a


def static_check(state: MDState, ke_tol: float = STATIC_KE_TOL, force_tol: float = STATIC_FORCE_TOL) -> StaticCheck:
    """Evaluate the stopping rule of the module docstring on the last force evaluation of ``state``."""
    e_el = elastic_energy(state)
    z = np.bincount(state.pairs[state.overlap > 0].ravel(), minlength=state.n)
    z += np.bincount(state.wall_pairs[state.wall_overlap > 0, 1], minlength=state.n)
    held = z >= state.dim  # fewer contacts leave a free rigid motion (module docstring)
    v, w = state.v[held], state.w[held]
    if state.cyl_radius > 0 and state.law_pw.mu == 0.0 and np.any(held):
        v, w = _without_axial_rotation(state, held)
    e_k = float(0.5 * np.sum(state.mass[held, None] * v**2) + 0.5 * np.sum(state.inertia[held, None] * w**2))
    ke_ratio = e_k / e_el if e_el > 0 else np.inf
    fn = np.concatenate([state.fn[state.overlap > 0], state.wall_fn[state.wall_overlap > 0]])
    mean_n = float(np.mean(fn)) if fn.size else 0.0
    res_f = np.sqrt(np.sum(state.force**2, axis=1))
    res_t = np.sqrt(np.sum(state.torque**2, axis=1)) / state.radius
    worst = float(np.max(np.maximum(res_f, res_t), initial=0.0))
    ld = state.wall_kind == WALL_KINDS.index("loaded")
    if np.any(ld):
        worst = max(worst, float(np.max(np.abs(state.wall_load[ld] + state.wall_force[ld]))))
    residual = worst / mean_n if mean_n > 0 else np.inf
    n_pp, n_w = int(np.count_nonzero(state.overlap > 0)), int(np.count_nonzero(state.wall_overlap > 0))
    return StaticCheck(float(ke_ratio), float(residual), mean_n, bool(ke_ratio <= ke_tol),
                       bool(residual <= force_tol), ke_tol, force_tol, n_pp, n_w, 2.0 * n_pp / max(state.n, 1))
