"""Total forces on the particles and walls for one MD state.

``evaluate(state)`` fills ``state.force`` (n, d), ``state.torque`` (n, n_rot)
and ``state.wall_force`` (n_w,) from: gravity ``m g``; the particle pairs of the
Verlet list (:mod:`contactopt.md.kernels`, law ``law_pp``); the (wall,
particle) candidates (law ``law_pw``). For planar wall k the normal is the
wall's inward normal ``n_k``, the overlap ``R_j - (x_j - p_k) . n_k`` and the
wall moves with velocity ``ds_k/dt n_k``; for the cylinder the normal is the
inward radial direction. ``wall_force[k] = -sum f . n_k`` is the contact force
on wall k along its normal (negative when the particles push it outwards).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .contact_law import P_KN, P_KT, P_NORMAL, contact_forces
from .kernels import compiled, cross_w, pair_forces_numpy, thread_buffers, torque_of, use_numba
from .state import MDState

__all__ = ["evaluate", "wall_geometry", "elastic_energy", "pair_stiffness"]


def wall_geometry(state: MDState) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Normals (k, d), overlaps (k,) and wall velocities (k, d) of the wall candidates."""
    wk, wj = state.wall_pairs[:, 0], state.wall_pairs[:, 1]
    d = state.dim
    nrm = np.zeros((wk.size, d))
    ov = np.zeros(wk.size)
    vw = np.zeros((wk.size, d))
    nw = state.n_walls
    plane = wk < nw
    if np.any(plane):
        k = wk[plane]
        nk = state.wall_normal[k]
        pk = state.wall_point0[k] + state.wall_s[k, None] * nk
        nrm[plane] = nk
        ov[plane] = state.radius[wj[plane]] - np.sum((state.x[wj[plane]] - pk) * nk, axis=1)
        vw[plane] = state.wall_v[k, None] * nk
    cyl = ~plane
    if np.any(cyl):
        rel = state.x[wj[cyl]] - state.cyl_point
        radial = rel - np.outer(rel @ state.cyl_axis, state.cyl_axis)
        rho = np.sqrt(np.sum(radial**2, axis=1))
        nrm[cyl] = -radial / rho[:, None]
        ov[cyl] = state.radius[wj[cyl]] - (state.cyl_radius - rho)
    return nrm, ov, vw


def evaluate(state: MDState) -> None:
    """Compute all forces of ``state`` in place (module docstring) and update the pair histories."""
    n, d = state.n, state.dim
    state.force = np.zeros((n, d)) if state.force.shape != (n, d) else state.force
    state.torque = np.zeros((n, state.w.shape[1])) if state.torque.shape != state.w.shape else state.torque
    if state.wall_force.shape != (state.n_walls,):
        state.wall_force = np.zeros(state.n_walls)
    if use_numba(state.kernel):
        _evaluate_compiled(state)
        return
    state.force[:] = state.mass[:, None] * state.gravity
    state.torque[:] = 0.0
    if state.pairs.shape[0]:
        pair_forces_numpy(state.x, state.v, state.w, state.radius, state.mass, state.pairs[:, 0], state.pairs[:, 1], state.xi,
               state.law_pp.params(), state.dt, state.box_lengths, state.periodic, state.le_offset,
               state.shear_rate * state.box_lengths[1], state.lees_edwards, state.force, state.torque,
               state.fn, state.ft, state.overlap)
    state.wall_force[:] = 0.0
    if state.wall_pairs.shape[0]:
        wj = state.wall_pairs[:, 1]
        nrm, ov, vw = wall_geometry(state)
        l_j = -(state.radius[wj] - 0.5 * ov)[:, None] * nrm
        u = state.v[wj] + cross_w(state.w[wj], l_j) - vw
        f, fn, ft, xi_new = contact_forces(state.law_pw.params(), nrm, ov, u, state.mass[wj], state.radius[wj],
                                           state.wall_xi, state.dt)
        state.wall_xi = xi_new
        state.wall_fn, state.wall_ft, state.wall_overlap, state.wall_nrm = fn, ft, ov, nrm
        for a in range(d):
            state.force[:, a] += np.bincount(wj, weights=f[:, a], minlength=n)
        tj = torque_of(l_j, f)
        for a in range(state.torque.shape[1]):
            state.torque[:, a] += np.bincount(wj, weights=tj[:, a], minlength=n)
        wk = state.wall_pairs[:, 0]
        plane = wk < state.n_walls
        if np.any(plane):
            along = -np.sum(f[plane] * state.wall_normal[wk[plane]], axis=1)
            state.wall_force[:] = np.bincount(wk[plane], weights=along, minlength=state.n_walls)


def _evaluate_compiled(state: MDState) -> None:
    """The compiled path of :func:`evaluate` (numba loops of :mod:`contactopt.md.kernels`)."""
    compiled("gravity")(state.force, state.torque, state.mass, state.gravity)
    if state.pairs.shape[0] and state.threads > 1:
        fbuf, tbuf = thread_buffers(state.threads, state.n, state.dim, state.torque.shape[1])
        compiled("pair_par")(state.threads, state.x, state.v, state.w, state.radius, state.mass, state.pairs[:, 0],
                             state.pairs[:, 1], state.xi, state.law_pp.params(), state.dt, state.box_lengths,
                             state.periodic, state.le_offset, state.shear_rate * state.box_lengths[1],
                             state.lees_edwards, state.force, state.torque, state.fn, state.ft, state.overlap, fbuf,
                             tbuf, True)
    elif state.pairs.shape[0]:
        compiled("pair")(state.x, state.v, state.w, state.radius, state.mass, state.pairs[:, 0], state.pairs[:, 1],
                         state.xi, state.law_pp.params(), state.dt, state.box_lengths, state.periodic,
                         state.le_offset, state.shear_rate * state.box_lengths[1], state.lees_edwards, state.force,
                         state.torque, state.fn, state.ft, state.overlap, True)
    if state.wall_pairs.shape[0]:
        compiled("wall")(state.x, state.v, state.w, state.radius, state.mass, state.wall_pairs[:, 0],
                         state.wall_pairs[:, 1], state.wall_xi, state.law_pw.params(), state.dt, state.wall_normal,
                         state.wall_points(), state.wall_v, state.cyl_point, state.cyl_axis, state.cyl_radius,
                         state.force, state.torque, state.wall_force, state.wall_fn, state.wall_ft,
                         state.wall_overlap, state.wall_nrm)
    else:
        state.wall_force[:] = 0.0


def pair_stiffness(params: NDArray[np.float64], overlap: NDArray[np.float64], r_eff: NDArray[np.float64]) -> tuple[
        NDArray[np.float64], NDArray[np.float64]]:
    """Elastic energy of the normal springs and the tangential stiffness, per contact (overlap > 0)."""
    dl = np.maximum(overlap, 0.0)
    if params[P_NORMAL] == 0:
        return 0.5 * params[P_KN] * dl**2, np.full(dl.shape, params[P_KT] * params[P_KN])
    k = 4.0 / 3.0 * params[P_KN] * np.sqrt(r_eff)
    return 0.4 * k * dl**2.5, params[P_KT] * 1.5 * k * np.sqrt(dl)


def elastic_energy(state: MDState) -> float:
    """Elastic energy stored in the contacts of the last evaluation.

    Normal: ``k delta^2 / 2`` (linear), ``2/5 k delta^{5/2}`` (Hertz); tangential
    spring: ``k_t |xi|^2 / 2``.
    """
    total = 0.0
    pi, pj = state.pairs[:, 0], state.pairs[:, 1]
    r_eff = state.radius[pi] * state.radius[pj] / (state.radius[pi] + state.radius[pj])
    for params, ov, re, xi in (
        (state.law_pp.params(), state.overlap, r_eff, state.xi),
        (state.law_pw.params(), state.wall_overlap, state.radius[state.wall_pairs[:, 1]], state.wall_xi),
    ):
        if ov.size == 0:
            continue
        on = ov > 0
        e_n, kt = pair_stiffness(params, ov[on], re[on])
        total += float(np.sum(e_n) + 0.5 * np.sum(kt * np.sum(xi[on] ** 2, axis=1)))
    return total
