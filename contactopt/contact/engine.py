"""Contact dynamics on an MD state: the ``"moreau_jean"`` integrator of :mod:`contactopt.md`.

The protocols of :mod:`contactopt.md.protocols` (walls fixed, driven and
loaded, the cylinder, gravity, the phases and their stopping rules) run
unchanged with rigid particles when the state's integrator is
``"moreau_jean"``: every step is a :func:`~contactopt.contact.cd_step` of the
state's network, and the result is written back into the same
:class:`~contactopt.md.state.MDState` arrays the MD side fills, so progress
lines, checkpoints (bit-for-bit resume), the stopping rule and the export
(:func:`~contactopt.md.export.to_network`) are those of MD.

What the MD arrays hold under contact dynamics
----------------------------------------------
* ``pairs`` / ``wall_pairs``: the step's active contacts; ``fn``, ``ft``,
  ``wall_fn``, ``wall_ft``: their mean forces over the step, ``r / h``
  (normal value, tangential vector); ``xi`` zero (no springs).
* ``overlap`` / ``wall_overlap``: the **equivalent overlap**, the overlap the
  protocol's MD law would need to carry ``fn`` (``fn / k_n`` linear,
  ``(fn / k)^(2/3)`` Hertz), zero for a contact without force. So "touching"
  means "carrying a force", and the elastic energy of the stopping rule
  (:func:`~contactopt.md.equilibrium.static_check`, ``E_k / E_el``) is the
  energy the same forces would store in the MD law: the same rule and
  thresholds as MD.
* ``force``, ``torque``: the net force over the step, ``m (v^+ - v^-) / h``
  (contacts plus gravity), so the rule's force residual is that of MD.
* ``wall_force``: the contact force on each plane wall along its normal.
* ``cd_pairs``, ``cd_impulse``: the impulses that warm-start the next step.

Loaded walls keep their mass and drag; the drag is integrated implicitly
(backward Euler: the wall's mass is ``m + h c`` and its load ``F - c v^-`` in
the step problem, so ``v^+ = (m v^- + h F + impulse) / (m + h c)``).

Time step
---------
Rigid particles have no contact time. The default step is
``d sqrt(rho / p) / CD_STEPS_PER_INERTIAL_TIME`` (:func:`cd_time_step`), the
inertial time of the protocol's pressure over 100: for the paper's 2D
material at ``p = 1000`` N/m this is 1.8e-4 s, where a wall moving at the
compression speed (inertial number 1e-2) advances 6e-3 mean diameters per step.
"""

from __future__ import annotations

import dataclasses
import math
import os

import numpy as np
from numpy.typing import NDArray

from ..errors import OptionError
from ..frames import local_basis
from ..io.fclib import write_fclib
from ..md.boundaries import to_boundaries
from ..md.contact_law import P_KN, P_NORMAL
from ..md.state import WALL_KINDS, MDState
from ..network import ContactNetwork, PeriodicCell
from .stepping import StepResult, cd_step

__all__ = ["moreau_jean_step", "init_moreau_jean", "cd_time_step", "step_network", "CD_STEPS_PER_INERTIAL_TIME"]

CD_STEPS_PER_INERTIAL_TIME = 100.0
"""Default contact-dynamics steps per inertial time ``d sqrt(rho / p)``."""


def cd_time_step(mean_diameter: float, density: float, pressure: float) -> float:
    """Default contact-dynamics time step ``d sqrt(rho / p) / CD_STEPS_PER_INERTIAL_TIME`` (module docstring)."""
    if not (mean_diameter > 0 and density > 0 and pressure > 0):
        raise OptionError(f"cd_time_step: diameter, density and pressure must be positive, got "
                          f"{mean_diameter}, {density}, {pressure}")
    return mean_diameter * math.sqrt(density / pressure) / CD_STEPS_PER_INERTIAL_TIME


def _check(state: MDState) -> None:
    if state.lees_edwards:
        raise OptionError("moreau_jean: Lees-Edwards boundaries are not supported by contact dynamics; use MD")
    if state.cd_e_n is None and state.law_pp.e_n != state.law_pw.e_n:
        raise OptionError(f"moreau_jean: one Newton restitution for all contacts; the laws give e_n = "
                          f"{state.law_pp.e_n} (particles) and {state.law_pw.e_n} (walls); set cd_e_n")
    if state.cd_e_n is not None and not 0.0 <= state.cd_e_n <= 1.0:
        raise OptionError(f"moreau_jean: cd_e_n must be in [0, 1], got {state.cd_e_n}")


def init_moreau_jean(state: MDState) -> None:
    """Empty contact arrays and the gravity force: the state before its first contact-dynamics step."""
    _check(state)
    _clear_contacts(state)
    state.force = state.mass[:, None] * state.gravity
    state.torque = np.zeros_like(state.w)
    state.cd_pairs = np.zeros((0, 2), dtype=np.int64)
    state.cd_impulse = np.zeros((0, state.dim if _friction(state) else 1))


def _clear_contacts(state: MDState) -> None:
    d = state.dim
    state.pairs = np.zeros((0, 2), dtype=np.int64)
    state.wall_pairs = np.zeros((0, 2), dtype=np.int64)
    for name in ("fn", "overlap", "wall_fn", "wall_overlap"):
        setattr(state, name, np.zeros(0))
    for name in ("xi", "ft", "wall_xi", "wall_ft", "wall_nrm"):
        setattr(state, name, np.zeros((0, d)))
    state.wall_force = np.zeros(state.n_walls)


def _friction(state: MDState) -> bool:
    return bool(state.law_pp.mu > 0 or state.law_pw.mu > 0)


def step_network(state: MDState) -> ContactNetwork:
    """The state as a :class:`ContactNetwork` without contacts, at its current velocities.

    Walls become :class:`~contactopt.Wall` bodies of their kind
    (:func:`~contactopt.md.boundaries.to_boundaries`) moving at their current
    speed; a loaded wall's drag enters implicitly (module docstring).
    """
    bounds = to_boundaries(state)
    h = state.dt
    for k in range(state.n_walls):
        kind = WALL_KINDS[int(state.wall_kind[k])]
        n_k = state.wall_normal[k]
        if kind == "loaded":
            c = float(state.wall_drag[k])
            b = bounds[k]
            bounds[k] = dataclasses.replace(b, velocity=state.wall_v[k] * n_k, mass=float(state.wall_mass[k]) + h * c,
                                            load=b.load - c * state.wall_v[k] * n_k)
    cell = PeriodicCell(state.box_lo, state.box_hi, state.periodic) if np.any(state.periodic) else None
    return ContactNetwork(state.x, state.radius, np.zeros((0, 2), dtype=np.int64), masses=state.mass,
                          inertia=state.inertia, velocities=state.v, spins=state.w, boundaries=bounds,
                          loads=state.mass[:, None] * state.gravity, cell=cell,
                          meta={"source": "contactopt.cd", "force_unit": "N"})


def _equivalent_overlap(params: NDArray[np.float64], fn: NDArray[np.float64],
                        r_eff: NDArray[np.float64]) -> NDArray[np.float64]:
    """The overlap at which the MD normal law of ``params`` carries ``fn`` (zero where ``fn <= 0``)."""
    f = np.maximum(fn, 0.0)
    if params[P_NORMAL] == 0:
        return f / params[P_KN]
    k = 4.0 / 3.0 * params[P_KN] * np.sqrt(r_eff)
    return (f / k) ** (2.0 / 3.0)


def moreau_jean_step(state: MDState) -> StepResult:
    """Advance ``state`` by one Moreau--Jean step in place (module docstring); return the step.

    The solver settings are the state's ``cd_theta``, ``cd_method``,
    ``cd_tol``, ``cd_max_iter`` and ``cd_e_n``; ``state.meta["cd_dump"] = {"dir": ..., "every": k}``
    writes the step problem of every k-th step as an FCLIB file (global form).
    """
    fr = _friction(state)
    net = step_network(state)
    e_n = state.law_pp.e_n if state.cd_e_n is None else state.cd_e_n
    res = cd_step(net, state.dt, mu=state.law_pp.mu, mu_wall=state.law_pw.mu, theta=state.cd_theta, e_n=e_n,
                  method=state.cd_method, tol=state.cd_tol, max_iter=state.cd_max_iter or None,
                  warm=(state.cd_pairs, state.cd_impulse))
    out = res.network
    h = state.dt
    v_old, w_old = state.v.copy(), state.w.copy()
    state.x[:] = out.positions
    state.v[:] = out.velocities
    if fr:
        state.w[:] = np.reshape(out.spins, state.w.shape)
    state.force = state.mass[:, None] * (state.v - v_old) / h
    state.torque = state.inertia[:, None] * (state.w - w_old) / h
    for k in range(state.n_walls):
        b = out.boundaries[k]
        state.wall_s[k] = float((b.point - state.wall_point0[k]) @ state.wall_normal[k])
        state.wall_v[k] = float(b.velocity @ state.wall_normal[k])
    _write_contacts(state, out, res.impulses / h)
    state.cd_pairs = out.pairs.copy()
    state.cd_impulse = res.impulses.copy()
    state.cd_last = res
    dump = state.meta.get("cd_dump")
    if dump and (state.step + 1) % int(dump.get("every", 1)) == 0 and res.result is not None:
        path = os.path.join(dump["dir"], f"step_{state.step + 1:08d}.hdf5")
        os.makedirs(dump["dir"], exist_ok=True)
        write_fclib(res.problem, path, form="global")
    return res


def _write_contacts(state: MDState, out: ContactNetwork, forces: NDArray[np.float64]) -> None:
    """Fill the MD contact arrays of ``state`` from the step's contacts (module docstring)."""
    n, d = state.n, state.dim
    pairs = out.pairs
    if pairs.shape[0] == 0:
        _clear_contacts(state)
        return
    basis = local_basis(out.normals)  # (n_c, d, d): rows n, t1, t2
    f = np.einsum("ak,akl->al", forces, basis[:, : forces.shape[1], :])
    fn = forces[:, 0]
    ft = f - fn[:, None] * out.normals
    pp = pairs[:, 0] < n
    i, j = pairs[pp, 0], pairs[pp, 1]
    state.pairs = pairs[pp].astype(np.int64)
    state.fn, state.ft = fn[pp].copy(), ft[pp].copy()
    state.overlap = _equivalent_overlap(state.law_pp.params(), fn[pp],
                                        state.radius[i] * state.radius[j] / (state.radius[i] + state.radius[j]))
    state.xi = np.zeros((int(pp.sum()), d))
    w = ~pp
    wj = pairs[w, 1]
    state.wall_pairs = np.column_stack([pairs[w, 0] - n, wj]).astype(np.int64)
    state.wall_fn, state.wall_ft = fn[w].copy(), ft[w].copy()
    state.wall_overlap = _equivalent_overlap(state.law_pw.params(), fn[w], state.radius[wj])
    state.wall_nrm = out.normals[w].copy()
    state.wall_xi = np.zeros((int(w.sum()), d))
    wk = state.wall_pairs[:, 0]
    plane = wk < state.n_walls
    along = -np.sum(f[w][plane] * state.wall_normal[wk[plane]], axis=1)
    state.wall_force[:] = np.bincount(wk[plane], weights=along, minlength=state.n_walls)
