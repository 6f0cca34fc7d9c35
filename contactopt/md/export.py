"""Export an MD state as a :class:`contactopt.ContactNetwork` with its forces.

Contacts are the touching pairs (overlap > 0) of the last force evaluation:
particle pairs ``(i, j)``, i < j, then (boundary, particle) pairs with the
boundary body first (walls in order, then the cylinder), as docs/design.md
section 2 orders them. ``forces`` holds the local reactions
``r = (r_n, r_t...)`` in the basis of :func:`contactopt.frames.local_basis`:
``r_n = f . n`` and ``r_t = f . t_k`` with ``f`` the MD force on j (elastic plus
damping; at rest only the elastic part remains). Gravity becomes the particle
loads ``m g``; loaded walls keep their load and mass; walls named in
``hold_as_loaded`` are exported as loaded by their current reaction
(:func:`contactopt.md.boundaries.to_boundaries`). A periodic box becomes a
:class:`contactopt.PeriodicCell` whose prescribed stress is the Love--Weber
stress of the exported forces, so ``H r + F = 0`` holds for the MD forces at
rest. A Lees--Edwards box is exported only when its offset is a whole number
of cell lengths (then the images are those of a plain periodic cell).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import NetworkError
from ..frames import local_basis
from ..network import ContactNetwork, PeriodicCell
from ..stress import stress_tensor
from .boundaries import to_boundaries
from .kernels import pair_geometry
from .state import MDState

__all__ = ["to_network", "LE_EXPORT_TOL"]

LE_EXPORT_TOL = 1e-9
"""Largest ``min(offset, L_0 - offset) / L_0`` at which a Lees--Edwards box is exported."""


def to_network(state: MDState, hold_as_loaded: Sequence[str] = (), meta: dict[str, Any] | None = None) -> ContactNetwork:
    """The contact network of ``state`` with its MD forces (module docstring).

    Raises
    ------
    NetworkError
        For a Lees--Edwards box whose offset is not a multiple of the cell length.
    """
    n, d = state.n, state.dim
    if state.lees_edwards:
        frac = state.le_offset / state.box_lengths[0]
        if min(frac, 1.0 - frac) > LE_EXPORT_TOL:
            raise NetworkError(
                f"export: the Lees-Edwards offset is {state.le_offset:.6g} = {frac:.6g} L_0; a network can only be "
                "exported when it is a whole number of cell lengths"
            )
    on = state.overlap > 0
    pp = state.pairs[on]
    delta, shift, _ = pair_geometry(state.x, pp[:, 0], pp[:, 1], state.box_lengths, state.periodic,
                                    0.0, 0.0, False)
    shifts = np.rint(shift / np.where(state.periodic, state.box_lengths, 1.0)).astype(np.int64)
    n_pp = pp.shape[0]
    f_pp = state.fn[on, None] * (delta / np.linalg.norm(delta, axis=1)[:, None]) + state.ft[on]
    won = state.wall_overlap > 0
    wp = state.wall_pairs[won]
    f_w = state.wall_fn[won, None] * state.wall_nrm[won] + state.wall_ft[won]
    pairs = np.vstack([pp, np.column_stack([n + wp[:, 0], wp[:, 1]])]).astype(np.int64)
    boundaries = to_boundaries(state, hold_as_loaded)
    cell = None
    if np.any(state.periodic):
        cell = PeriodicCell(state.box_lo, state.box_hi, state.periodic)
    all_shifts = np.vstack([shifts, np.zeros((wp.shape[0], d), dtype=np.int64)])
    info = dict(state.meta)
    info.update(meta or {})
    if state.integrator == "moreau_jean":  # rigid particles: forces are the last step's mean impulses r / h
        info.update({"source": "contactopt.cd", "cd_step": state.step, "cd_time": state.time,
                     "forces": "mean contact force over the last contact-dynamics step, r / h"})
    else:
        info.update({"source": "contactopt.md", "md_step": state.step, "md_time": state.time})
    net = ContactNetwork(
        state.x, state.radius, pairs, masses=state.mass, inertia=state.inertia, velocities=state.v,
        spins=state.w, boundaries=boundaries, mu=np.r_[np.full(n_pp, state.law_pp.mu), np.full(wp.shape[0],
                                                                                                 state.law_pw.mu)],
        shifts=all_shifts if cell is not None else None, loads=state.mass[:, None] * state.gravity, cell=cell,
        meta=info,
    )
    f = np.vstack([f_pp, f_w])
    r = np.einsum("akl,al->ak", local_basis(net.normals), f)
    net = net.with_forces(r)
    if cell is not None:
        sigma = stress_tensor(net, r, volume="cell")
        net = net.replace(cell=PeriodicCell(state.box_lo, state.box_hi, state.periodic, stress=sigma),
                          shifts=all_shifts)
    return net
