"""Verlet neighbour list with a skin: a compiled cell list (numba kernel) or scipy's cKDTree.

The list holds every particle pair whose surface gap (minimum image) is below
the skin ``s`` at the rebuild, and every (wall, particle) pair whose gap to the
wall is below ``s``. Between rebuilds a pair's gap can shrink by at most
``2 d_max + |Delta_LE|`` (``d_max`` the largest particle displacement since the
rebuild, ``Delta_LE`` the change of the Lees--Edwards offset) and a wall gap by
``d_max + |Delta s_wall|``; the list is rebuilt as soon as either bound reaches
``s``, i.e. once a particle has moved more than half the skin in a box with
fixed walls. With the numba kernel (no Lees--Edwards) the pairs are found by a
compiled cell list (cells of side at least ``2 R_max + s``), otherwise by a
cKDTree query within ``2 R_max + s`` followed by the gap test; both give the
list sorted by ``(i, j)``. Tangential history is carried over by pair identity, so it
survives rebuilds. At a rebuild, positions are wrapped back into the periodic
box (with Lees--Edwards, crossing the gradient boundary shifts the particle by
the offset and its velocity by the shear velocity ``gamma_dot L_1``).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from ..errors import NetworkError
from .kernels import compiled, use_numba
from .state import MDState

__all__ = ["needs_rebuild", "rebuild", "wrap_positions", "transfer_history", "wall_gaps"]


def wall_gaps(state: MDState, x: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
    """Gaps (n_walls + cylinder, n) of every particle to every planar wall and the cylinder.

    Planar wall k: ``(x - p_k) . n_k - R``; cylinder: ``R_c - rho - R``.
    """
    xx = state.x if x is None else x
    rows = [(xx - p) @ nk - state.radius for p, nk in zip(state.wall_points(), state.wall_normal)]
    if state.cyl_radius > 0:
        rel = xx - state.cyl_point
        radial = rel - np.outer(rel @ state.cyl_axis, state.cyl_axis)
        rows.append(state.cyl_radius - np.sqrt(np.sum(radial**2, axis=1)) - state.radius)
    return np.array(rows).reshape(len(rows), state.n)


def needs_rebuild(state: MDState, d_max2: float | None = None) -> bool:
    """Whether the skin criterion of the module docstring asks for a new list.

    ``d_max2``, if given, is the largest squared particle displacement since
    the rebuild (computed by the caller).
    """
    if state.x_ref.shape != state.x.shape:
        return True
    if d_max2 is None:
        disp = state.x - state.x_ref
        d_max2 = float(np.max(np.sum(disp * disp, axis=1), initial=0.0))
    d_max = math.sqrt(d_max2)
    ws = float(np.max(np.abs(state.wall_s - state.wall_s_ref))) if state.wall_s.size else 0.0
    return 2.0 * d_max + abs(state.le_ref) >= state.skin or d_max + ws >= state.skin


def wrap_positions(state: MDState) -> None:
    """Wrap positions into the periodic box (in place; velocities shift under Lees--Edwards)."""
    lo, L = state.box_lo, state.box_lengths
    arrays = [state.x] + ([state.gear_x[0]] if state.gear_x is not None else [])
    if state.lees_edwards:
        ky = np.floor((state.x[:, 1] - lo[1]) / L[1])
        if np.any(ky):
            for arr in arrays:
                arr[:, 0] -= ky * state.le_offset
                arr[:, 1] -= ky * L[1]
            dv = ky * state.shear_rate * L[1]
            state.v[:, 0] -= dv
            if state.gear_x is not None:
                state.gear_x[1][:, 0] -= dv * state.dt
    for a in range(state.dim):
        if state.periodic[a]:
            k = np.floor((state.x[:, a] - lo[a]) / L[a])
            if np.any(k):
                for arr in arrays:
                    arr[:, a] -= k * L[a]


def transfer_history(
    old_keys: NDArray[np.int64], old_xi: NDArray[np.float64], new_keys: NDArray[np.int64]
) -> NDArray[np.float64]:
    """History rows for ``new_keys`` taken from matching ``old_keys`` (sorted), zero for new pairs."""
    out = np.zeros((new_keys.shape[0], old_xi.shape[1] if old_xi.ndim == 2 else 0))
    if old_keys.size == 0 or new_keys.size == 0:
        return out
    pos = np.searchsorted(old_keys, new_keys)
    pos = np.minimum(pos, old_keys.size - 1)
    hit = old_keys[pos] == new_keys
    out[hit] = old_xi[pos[hit]]
    return out


def _candidate_pairs(state: MDState) -> NDArray[np.int64]:
    x, rad, skin = state.x, state.radius, state.skin
    n, d = x.shape
    reach = 2.0 * float(rad.max(initial=0.0)) + skin
    L = state.box_lengths
    per = state.periodic.copy()
    if np.any(per):
        short = per & (L < 2.0 * reach)
        if np.any(short):
            raise NetworkError(
                f"box: periodic lengths {L.tolist()} must be at least twice the neighbour reach {reach:.4g} "
                "(2 R_max + skin); enlarge the box or reduce the skin"
            )
    if use_numba(state.kernel) and not state.lees_edwards:
        return _cell_list_pairs(state)
    pts = x - state.box_lo
    owner = np.arange(n)
    if state.lees_edwards:
        # ghosts of the particles near the lower gradient boundary, seen from above
        near = np.flatnonzero(pts[:, 1] < reach)
        ghost = pts[near].copy()
        ghost[:, 1] += L[1]
        ghost[:, 0] = np.mod(ghost[:, 0] + state.le_offset, L[0])
        pts = np.vstack([pts, ghost])
        owner = np.concatenate([owner, near])
        per[1] = False
    box = np.where(per, L, 0.0)
    if np.any(per):
        pts = pts.copy()
        pts[:, per] = np.mod(pts[:, per], L[per])
        pts[:, per] = np.where(pts[:, per] >= L[per], 0.0, pts[:, per])
        tree = cKDTree(pts, boxsize=box)
    else:
        tree = cKDTree(pts)
    cand = tree.query_pairs(reach, output_type="ndarray")
    if cand.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    cand = np.sort(owner[cand], axis=1)
    cand = cand[cand[:, 0] != cand[:, 1]]
    keys = np.unique(cand[:, 0].astype(np.int64) * n + cand[:, 1])
    return np.column_stack([keys // n, keys % n]).astype(np.int64)


def _cell_list_pairs(state: MDState) -> NDArray[np.int64]:
    """The compiled cell-list search (:func:`contactopt.md.kernels._cell_pairs_loop`), pairs sorted by (i, j)."""
    n = state.n
    cap = max(1024, 2 * state.pairs.shape[0], 8 * n)
    while True:
        keys, count = compiled("cell_pairs")(state.x, state.radius, state.skin, state.box_lo, state.box_lengths,
                                             state.periodic, cap)
        if count >= 0:
            break
        cap *= 2
    keys = np.sort(keys[:count])
    return np.column_stack([keys // n, keys % n]).astype(np.int64)


def rebuild(state: MDState) -> None:
    """Rebuild the Verlet list in place (wrap, find candidates, carry history over).

    Raises
    ------
    FloatingPointError
        If a position or velocity is not finite (:meth:`MDState.check_finite`).
    """
    from .kernels import pair_geometry

    state.check_finite()  # the cell list must not see infinite coordinates
    wrap_positions(state)
    n, d = state.n, state.dim
    cand = _candidate_pairs(state)
    if cand.size and not (use_numba(state.kernel) and not state.lees_edwards):  # the cell list filters already
        delta, _, _ = pair_geometry(state.x, cand[:, 0], cand[:, 1], state.box_lengths, state.periodic,
                                    state.le_offset, state.shear_rate * state.box_lengths[1], state.lees_edwards)
        gap = np.sqrt(np.sum(delta * delta, axis=1)) - state.radius[cand[:, 0]] - state.radius[cand[:, 1]]
        cand = cand[gap < state.skin]
    old_keys = state.pairs[:, 0] * n + state.pairs[:, 1]
    new_keys = cand[:, 0] * n + cand[:, 1]
    state.xi = transfer_history(old_keys, state.xi.reshape(-1, d), new_keys)
    state.pairs = np.asfortranarray(cand)  # columns contiguous: the kernels read pairs[:, 0] and pairs[:, 1]
    k_p = cand.shape[0]
    state.fn = np.zeros(k_p)
    state.ft = np.zeros((k_p, d))
    state.overlap = np.full(k_p, -np.inf)
    gaps = wall_gaps(state)
    wk, wj = np.nonzero(gaps < state.skin)
    wp = np.column_stack([wk, wj]).astype(np.int64)
    old_w = state.wall_pairs[:, 0] * n + state.wall_pairs[:, 1]
    new_w = wp[:, 0] * n + wp[:, 1]
    state.wall_xi = transfer_history(old_w, state.wall_xi.reshape(-1, d), new_w)
    state.wall_pairs = np.asfortranarray(wp)
    k_w = wp.shape[0]
    state.wall_fn = np.zeros(k_w)
    state.wall_ft = np.zeros((k_w, d))
    state.wall_overlap = np.full(k_w, -np.inf)
    state.wall_nrm = np.zeros((k_w, d))
    state.x_ref = state.x.copy()
    state.wall_s_ref = state.wall_s.copy()
    state.le_ref = 0.0
    state.n_rebuilds += 1
