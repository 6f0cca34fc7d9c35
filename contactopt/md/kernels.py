"""Particle--particle force loop: a numpy path and an optional numba kernel.

Both compute, for every candidate pair ``(i, j)`` of the Verlet list, the
minimum-image geometry, the contact law of :mod:`contactopt.md.contact_law`
and the tangential history update, and accumulate forces and torques on the
particles. They give the same results up to round-off (the summation order
differs); ``tests/test_md_kernels.py`` holds them together.

Minimum image (box lengths ``L``, periodic flags ``p``): with Lees--Edwards
(flow along axis 0, gradient along axis 1, image offset ``s`` and image
velocity ``V = gamma_dot L_1``), ``k = round(dx_1 / L_1)``, ``dx_0 -= k s``,
``dx_1 -= k L_1``, ``du_0 -= k V``; then ``dx_a -= L_a round(dx_a / L_a)`` in
the other periodic directions. Without Lees--Edwards the compiled loop takes
that image by one shift, ``dx_a -= L_a`` if ``dx_a > L_a / 2`` and ``+= L_a``
if ``dx_a < -L_a / 2``: positions are wrapped into the box at every rebuild
and move less than the skin between two, so ``|dx_a| < 3 L_a / 2`` and the
shift equals the rounding, without its division (14 % of the 3D pair loop).

Lever arms: ``l_i = (R_i - delta/2) n``, ``l_j = -(R_j - delta/2) n`` (contact
point dividing the overlap equally); ``u = v_j + w_j x l_j - v_i - w_i x l_i``;
torques ``l_j x f`` on j and ``l_i x (-f)`` on i.

Compiled loops (:func:`compiled`): besides the force loops, the half steps
of velocity Verlet, a cell-list search of the Verlet list, and
``verlet_block``, which runs up to ``n_steps`` velocity-Verlet steps without
returning to Python, doing per step exactly the operations of
:func:`contactopt.md.integrators.step` with the compiled kernel: half kick and
drift, first half of the wall update, the skin test of
:func:`contactopt.md.neighbors.needs_rebuild`, gravity, pair and wall forces,
second half kick of particles and walls, ``time += dt``. It stops right after
the drift when the skin test asks for a new list (the caller rebuilds it and
finishes that step); :func:`contactopt.md.integrators.step` runs a block of
one step, so that a run by blocks is bit-identical to a run step by step
(``tests/test_md_block.py``). Lees--Edwards runs are not run by blocks.

Threads (``MDState.threads`` = T > 1, compiled kernel only): ``pair_par``
splits the pair list into T equal blocks of consecutive pairs run by numba's
``prange``; block 0 accumulates its forces and torques into the particles',
block ``b > 0`` into its own buffer, then every particle adds the T - 1
buffers in block order. The sum order depends on T only, not on which thread
ran which block, so a run at a fixed T is bit-identical run to run (and by
blocks or step by step) on a given machine (see :func:`compiled`): T above
numba's ``NUMBA_NUM_THREADS`` (by default the cores) runs its T blocks on that
many threads. Results at
different T differ by round-off (one evaluation: below 1e-13 of the largest
force, measured 1e-15 in 2D and 1e-14 in 3D; ``tests/test_md_threads.py``),
after which trajectories diverge chaotically. In ``verlet_block`` the half
kicks, the drift and the force reset also run over the particles in threads
(element by element, so bit-identical to the serial loops); walls stay serial.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .contact_law import P_DAMP, P_GT, P_KN, P_KT, P_MU, P_NORMAL, P_TANG, contact_forces

try:
    from numba import prange
except ImportError:  # without numba the loops are never called compiled; prange is then plain range
    prange = range  # type: ignore[misc,assignment]

__all__ = ["KERNELS", "pair_geometry", "pair_forces_numpy", "pair_forces_numba", "numba_available", "get_kernel",
           "compiled", "use_numba", "check_threads", "thread_buffers"]

KERNELS = ("auto", "numba", "numpy")
FASTMATH = {"contract", "arcp"}  # the fast-math flags of the compiled loops (see compiled)


def cross_w(w: NDArray[np.float64], arm: NDArray[np.float64]) -> NDArray[np.float64]:
    """``w x arm`` row by row: 2D ``w`` is (k, 1), 3D (k, 3)."""
    if arm.shape[1] == 2:
        return np.column_stack([-w[:, 0] * arm[:, 1], w[:, 0] * arm[:, 0]])
    return np.cross(w, arm)


def torque_of(arm: NDArray[np.float64], f: NDArray[np.float64]) -> NDArray[np.float64]:
    """Torque ``arm x f`` row by row, (k, 1) in 2D and (k, 3) in 3D."""
    if arm.shape[1] == 2:
        return (arm[:, 0] * f[:, 1] - arm[:, 1] * f[:, 0])[:, None]
    return np.cross(arm, f)


def pair_geometry(
    x: NDArray[np.float64],
    pi: NDArray[np.int64],
    pj: NDArray[np.int64],
    box_l: NDArray[np.float64],
    periodic: NDArray[np.bool_],
    le_offset: float,
    le_velocity: float,
    lees_edwards: bool,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Minimum-image separation ``x_j - x_i`` (k, d), image shift vector and image velocity.

    Returns
    -------
    delta : (k, d)
        ``x_j + shift - x_i``.
    shift : (k, d)
        The image displacement added to ``x_j``.
    vshift : (k, d)
        The image velocity added to ``v_j`` (Lees--Edwards only).
    """
    raw = x[pj] - x[pi]
    delta = raw.copy()
    vshift = np.zeros_like(delta)
    if lees_edwards:
        ky = np.round(delta[:, 1] / box_l[1])
        delta[:, 0] -= ky * le_offset
        delta[:, 1] -= ky * box_l[1]
        vshift[:, 0] = -ky * le_velocity
    for a in range(x.shape[1]):
        if periodic[a] and not (lees_edwards and a == 1):
            delta[:, a] -= box_l[a] * np.round(delta[:, a] / box_l[a])
    return delta, delta - raw, vshift


def pair_forces_numpy(
    x: NDArray[np.float64],
    v: NDArray[np.float64],
    w: NDArray[np.float64],
    radius: NDArray[np.float64],
    mass: NDArray[np.float64],
    pi: NDArray[np.int64],
    pj: NDArray[np.int64],
    xi: NDArray[np.float64],
    params: NDArray[np.float64],
    dt: float,
    box_l: NDArray[np.float64],
    periodic: NDArray[np.bool_],
    le_offset: float,
    le_velocity: float,
    lees_edwards: bool,
    force: NDArray[np.float64],
    torque: NDArray[np.float64],
    fn_out: NDArray[np.float64],
    ft_out: NDArray[np.float64],
    overlap_out: NDArray[np.float64],
) -> None:
    """Pair forces, numpy path; adds to ``force``/``torque``, fills the ``*_out`` arrays and updates ``xi``."""
    if pi.size == 0:
        return
    delta, _, vshift = pair_geometry(x, pi, pj, box_l, periodic, le_offset, le_velocity, lees_edwards)
    dist = np.sqrt(np.sum(delta * delta, axis=1))
    ri, rj = radius[pi], radius[pj]
    ov = ri + rj - dist
    n = delta / dist[:, None]
    l_i = (ri - 0.5 * ov)[:, None] * n
    l_j = -(rj - 0.5 * ov)[:, None] * n
    u = v[pj] + vshift + cross_w(w[pj], l_j) - v[pi] - cross_w(w[pi], l_i)
    mi, mj = mass[pi], mass[pj]
    m_eff = mi * mj / (mi + mj)
    r_eff = ri * rj / (ri + rj)
    f, fn, ft, xi_new = contact_forces(params, n, ov, u, m_eff, r_eff, xi, dt)
    xi[:] = xi_new
    fn_out[:] = fn
    ft_out[:] = ft
    overlap_out[:] = ov
    n_p, d = x.shape
    for a in range(d):
        force[:, a] += np.bincount(pj, weights=f[:, a], minlength=n_p) - np.bincount(pi, weights=f[:, a], minlength=n_p)
    tj = torque_of(l_j, f)
    ti = torque_of(l_i, -f)
    for a in range(torque.shape[1]):
        torque[:, a] += np.bincount(pj, weights=tj[:, a], minlength=n_p) + np.bincount(pi, weights=ti[:, a], minlength=n_p)


def _one_shift(e: float, length: float, half: float) -> float:  # pragma: no cover - compiled, inlined
    """Minimum image of a coordinate difference ``|e| < length`` along a periodic direction: one shift of
    +-``length`` (``half = length / 2``), no division."""
    if e > half:
        return e - length
    if e < -half:
        return e + length
    return e


def _pair_range_loop(
    a0: int,
    a1: int,
    x: NDArray[np.float64],
    v: NDArray[np.float64],
    w: NDArray[np.float64],
    radius: NDArray[np.float64],
    mass: NDArray[np.float64],
    pi: NDArray[np.int64],
    pj: NDArray[np.int64],
    xi: NDArray[np.float64],
    params: NDArray[np.float64],
    dt: float,
    box_l: NDArray[np.float64],
    periodic: NDArray[np.bool_],
    le_offset: float,
    le_velocity: float,
    lees_edwards: bool,
    force: NDArray[np.float64],
    torque: NDArray[np.float64],
    fn_out: NDArray[np.float64],
    ft_out: NDArray[np.float64],
    overlap_out: NDArray[np.float64],
    store: bool,
) -> None:  # pragma: no cover - compiled by numba; the tests run it compiled
    # written with scalars (2D as 3D with z = 0 and w = (0, 0, w_z)) so that
    # everything stays in registers
    d3 = x.shape[1] == 3
    hertz = params[P_NORMAL] != 0.0
    kn0 = params[P_KN]
    damp = params[P_DAMP]
    mu = params[P_MU]
    tang = int(params[P_TANG])
    ktr = params[P_KT]
    gtr = params[P_GT]
    lx = box_l[0]
    ly = box_l[1]
    lz = box_l[2] if d3 else 1.0
    px = periodic[0] and not lees_edwards
    py = periodic[1] and not lees_edwards
    pz = d3 and periodic[2]
    hx = 0.5 * lx
    hy = 0.5 * ly
    hz = 0.5 * lz
    # unsigned indices: numba then skips the test for negative (wrap-around) indices on every access
    for a in range(np.uint64(a0), np.uint64(a1)):
        i = np.uint64(pi[a])
        j = np.uint64(pj[a])
        dx = x[j, 0] - x[i, 0]
        dy = x[j, 1] - x[i, 1]
        dz = x[j, 2] - x[i, 2] if d3 else 0.0
        du0 = 0.0
        if lees_edwards:
            ky = np.rint(dy / ly)
            dx -= ky * le_offset
            dy -= ky * ly
            du0 = -ky * le_velocity
            if periodic[0]:
                dx -= lx * np.rint(dx / lx)
        if px:
            dx = _one_shift_jit(dx, lx, hx)
        if py:
            dy = _one_shift_jit(dy, ly, hy)
        if pz:
            dz = _one_shift_jit(dz, lz, hz)
        r2 = dx * dx + dy * dy + dz * dz
        ri = radius[i]
        rj = radius[j]
        sr = ri + rj
        apart = r2 >= sr * sr  # no root needed to know, unless the gap is stored
        dist = 0.0
        ov = 0.0
        if not apart:
            dist = math.sqrt(r2)
            ov = sr - dist
            apart = ov <= 0.0
        if apart:
            xi[a, 0] = 0.0
            xi[a, 1] = 0.0
            if d3:
                xi[a, 2] = 0.0
            if store:
                overlap_out[a] = sr - math.sqrt(r2)
                fn_out[a] = 0.0
                ft_out[a, 0] = 0.0
                ft_out[a, 1] = 0.0
                if d3:
                    ft_out[a, 2] = 0.0
            continue
        nx = dx / dist
        ny = dy / dist
        nz = dz / dist
        ai = ri - 0.5 * ov
        aj = -(rj - 0.5 * ov)
        lix = ai * nx
        liy = ai * ny
        liz = ai * nz
        ljx = aj * nx
        ljy = aj * ny
        ljz = aj * nz
        if d3:
            wix = w[i, 0]
            wiy = w[i, 1]
            wiz = w[i, 2]
            wjx = w[j, 0]
            wjy = w[j, 1]
            wjz = w[j, 2]
            vz = v[j, 2] - v[i, 2]
        else:
            wix = 0.0
            wiy = 0.0
            wiz = w[i, 0]
            wjx = 0.0
            wjy = 0.0
            wjz = w[j, 0]
            vz = 0.0
        ux = v[j, 0] + du0 + (wjy * ljz - wjz * ljy) - v[i, 0] - (wiy * liz - wiz * liy)
        uy = v[j, 1] + (wjz * ljx - wjx * ljz) - v[i, 1] - (wiz * lix - wix * liz)
        uz = vz + (wjx * ljy - wjy * ljx) - (wix * liy - wiy * lix)
        un = ux * nx + uy * ny + uz * nz
        utx = ux - un * nx
        uty = uy - un * ny
        utz = uz - un * nz
        mi = mass[i]
        mj = mass[j]
        me = mi * mj / (mi + mj)
        if not hertz:
            kk = kn0
            c = damp * math.sqrt(me * kk)
            fn = kk * ov - c * un
            kt = ktr * kk
            ktan = kk
        else:
            kk = 4.0 / 3.0 * kn0 * math.sqrt(ri * rj / (ri + rj))
            sq = math.sqrt(ov)
            c = damp * math.sqrt(me * kk) * math.sqrt(sq)
            fn = kk * ov * sq - c * un
            kt = ktr * 1.5 * kk * sq
            ktan = 1.5 * kk * sq
        cap = mu * max(fn, 0.0)
        ftx = 0.0
        fty = 0.0
        ftz = 0.0
        xsx = 0.0
        xsy = 0.0
        xsz = 0.0
        if tang == 1:
            ox = xi[a, 0]
            oy = xi[a, 1]
            oz = xi[a, 2] if d3 else 0.0
            old2 = ox * ox + oy * oy + oz * oz
            xn = ox * nx + oy * ny + oz * nz
            xsx = ox - xn * nx
            xsy = oy - xn * ny
            xsz = oz - xn * nz
            new2 = xsx * xsx + xsy * xsy + xsz * xsz
            scale = math.sqrt(old2 / new2) if new2 > 0.0 else 0.0  # one root: the divider bounds this loop
            gt = gtr * c
            xsx = xsx * scale + utx * dt
            xsy = xsy * scale + uty * dt
            xsz = xsz * scale + utz * dt
            ftx = -kt * xsx - gt * utx
            fty = -kt * xsy - gt * uty
            ftz = -kt * xsz - gt * utz
            mag2 = ftx * ftx + fty * fty + ftz * ftz
            if mag2 > cap * cap:
                ratio = cap / math.sqrt(mag2)
                ftx = ftx * ratio
                fty = fty * ratio
                ftz = ftz * ratio
                xsx = -(ftx + gt * utx) / kt
                xsy = -(fty + gt * uty) / kt
                xsz = -(ftz + gt * utz) / kt
        elif tang == 2:
            gt = gtr * 2.0 * math.sqrt(me * ktan)
            utl = math.sqrt(utx * utx + uty * uty + utz * utz)
            if utl > 0.0:
                q = min(gt * utl, cap) / utl
                ftx = -utx * q
                fty = -uty * q
                ftz = -utz * q
        if store:
            overlap_out[a] = ov
            fn_out[a] = fn
            ft_out[a, 0] = ftx
            ft_out[a, 1] = fty
            if d3:
                ft_out[a, 2] = ftz
        fx = fn * nx + ftx
        fy = fn * ny + fty
        fz = fn * nz + ftz
        xi[a, 0] = xsx
        xi[a, 1] = xsy
        force[j, 0] += fx
        force[j, 1] += fy
        force[i, 0] -= fx
        force[i, 1] -= fy
        if d3:
            xi[a, 2] = xsz
            force[j, 2] += fz
            force[i, 2] -= fz
            torque[j, 0] += ljy * fz - ljz * fy
            torque[j, 1] += ljz * fx - ljx * fz
            torque[j, 2] += ljx * fy - ljy * fx
            torque[i, 0] -= liy * fz - liz * fy
            torque[i, 1] -= liz * fx - lix * fz
            torque[i, 2] -= lix * fy - liy * fx
        else:
            torque[j, 0] += ljx * fy - ljy * fx
            torque[i, 0] -= lix * fy - liy * fx


def _pair_forces_loop(
    x: NDArray[np.float64],
    v: NDArray[np.float64],
    w: NDArray[np.float64],
    radius: NDArray[np.float64],
    mass: NDArray[np.float64],
    pi: NDArray[np.int64],
    pj: NDArray[np.int64],
    xi: NDArray[np.float64],
    params: NDArray[np.float64],
    dt: float,
    box_l: NDArray[np.float64],
    periodic: NDArray[np.bool_],
    le_offset: float,
    le_velocity: float,
    lees_edwards: bool,
    force: NDArray[np.float64],
    torque: NDArray[np.float64],
    fn_out: NDArray[np.float64],
    ft_out: NDArray[np.float64],
    overlap_out: NDArray[np.float64],
    store: bool = True,
) -> None:  # pragma: no cover - compiled by numba
    """All pairs of the list in order, accumulated into ``force`` and ``torque`` (the serial kernel).

    ``fn_out``, ``ft_out`` and ``overlap_out`` are written only if ``store``
    (``verlet_block`` writes them on the last step of a block).
    """
    _pair_range_jit(0, pi.shape[0], x, v, w, radius, mass, pi, pj, xi, params, dt, box_l, periodic, le_offset,
                    le_velocity, lees_edwards, force, torque, fn_out, ft_out, overlap_out, store)


def _pair_forces_par_loop(
    n_blocks: int,
    x: NDArray[np.float64],
    v: NDArray[np.float64],
    w: NDArray[np.float64],
    radius: NDArray[np.float64],
    mass: NDArray[np.float64],
    pi: NDArray[np.int64],
    pj: NDArray[np.int64],
    xi: NDArray[np.float64],
    params: NDArray[np.float64],
    dt: float,
    box_l: NDArray[np.float64],
    periodic: NDArray[np.bool_],
    le_offset: float,
    le_velocity: float,
    lees_edwards: bool,
    force: NDArray[np.float64],
    torque: NDArray[np.float64],
    fn_out: NDArray[np.float64],
    ft_out: NDArray[np.float64],
    overlap_out: NDArray[np.float64],
    fbuf: NDArray[np.float64],
    tbuf: NDArray[np.float64],
    store: bool = True,
) -> None:  # pragma: no cover - compiled by numba with parallel=True
    """The pair loop in ``n_blocks`` threads (module docstring, "Threads").

    Block ``b`` takes the pairs ``[b P / n_blocks, (b + 1) P / n_blocks)``;
    block 0 accumulates into ``force`` and ``torque``, block ``b > 0`` into
    its own buffers ``fbuf[b - 1]``, ``tbuf[b - 1]``; then every particle adds
    the buffers in block order. Which thread runs which block does not
    matter, so the result depends on ``n_blocks`` only.
    """
    n_p = pi.shape[0]
    for b in prange(n_blocks):
        fb = force if b == 0 else fbuf[b - 1]
        tb = torque if b == 0 else tbuf[b - 1]
        if b > 0:
            fb[:] = 0.0
            tb[:] = 0.0
        _pair_range_jit(b * n_p // n_blocks, (b + 1) * n_p // n_blocks, x, v, w, radius, mass, pi, pj, xi, params,
                        dt, box_l, periodic, le_offset, le_velocity, lees_edwards, fb, tb, fn_out, ft_out,
                        overlap_out, store)
    for i in prange(force.shape[0]):
        for k in range(force.shape[1]):
            s = force[i, k]
            for b in range(n_blocks - 1):
                s += fbuf[b, i, k]
            force[i, k] = s
        for k in range(torque.shape[1]):
            s = torque[i, k]
            for b in range(n_blocks - 1):
                s += tbuf[b, i, k]
            torque[i, k] = s


def _wall_forces_loop(
    x: NDArray[np.float64],
    v: NDArray[np.float64],
    w: NDArray[np.float64],
    radius: NDArray[np.float64],
    mass: NDArray[np.float64],
    wk: NDArray[np.int64],
    wj: NDArray[np.int64],
    xi: NDArray[np.float64],
    params: NDArray[np.float64],
    dt: float,
    wall_normal: NDArray[np.float64],
    wall_point: NDArray[np.float64],
    wall_v: NDArray[np.float64],
    cyl_point: NDArray[np.float64],
    cyl_axis: NDArray[np.float64],
    cyl_radius: float,
    force: NDArray[np.float64],
    torque: NDArray[np.float64],
    wall_force: NDArray[np.float64],
    fn_out: NDArray[np.float64],
    ft_out: NDArray[np.float64],
    overlap_out: NDArray[np.float64],
    nrm_out: NDArray[np.float64],
) -> None:  # pragma: no cover - compiled by numba
    d = x.shape[1]
    n_w = wall_normal.shape[0]
    hertz = params[P_NORMAL] != 0.0
    kn0 = params[P_KN]
    damp = params[P_DAMP]
    mu = params[P_MU]
    tang = int(params[P_TANG])
    ktr = params[P_KT]
    gtr = params[P_GT]
    n = np.zeros(3)
    u = np.zeros(3)
    ut = np.zeros(3)
    xs = np.zeros(3)
    ft = np.zeros(3)
    lj = np.zeros(3)
    f = np.zeros(3)
    for k in range(n_w):
        wall_force[k] = 0.0
    for a in range(wk.shape[0]):
        kw = wk[a]
        j = wj[a]
        rj = radius[j]
        vw0 = 0.0
        vw1 = 0.0
        vw2 = 0.0
        if kw < n_w:
            dist = 0.0
            for k in range(d):
                n[k] = wall_normal[kw, k]
                dist += (x[j, k] - wall_point[kw, k]) * n[k]
            ov = rj - dist
            vw0 = wall_v[kw] * n[0]
            vw1 = wall_v[kw] * n[1]
            if d == 3:
                vw2 = wall_v[kw] * n[2]
        else:
            along = 0.0
            for k in range(3):
                along += (x[j, k] - cyl_point[k]) * cyl_axis[k]
            rho2 = 0.0
            for k in range(3):
                n[k] = x[j, k] - cyl_point[k] - along * cyl_axis[k]
                rho2 += n[k] * n[k]
            rho = math.sqrt(rho2)
            for k in range(3):
                n[k] = -n[k] / rho
            ov = rj - (cyl_radius - rho)
        overlap_out[a] = ov
        for k in range(d):
            nrm_out[a, k] = n[k]
        if ov <= 0.0:
            fn_out[a] = 0.0
            for k in range(d):
                ft_out[a, k] = 0.0
                xi[a, k] = 0.0
            continue
        aj = -(rj - 0.5 * ov)
        for k in range(d):
            lj[k] = aj * n[k]
        if d == 2:
            u[0] = v[j, 0] + (-w[j, 0] * lj[1]) - vw0
            u[1] = v[j, 1] + w[j, 0] * lj[0] - vw1
        else:
            u[0] = v[j, 0] + (w[j, 1] * lj[2] - w[j, 2] * lj[1]) - vw0
            u[1] = v[j, 1] + (w[j, 2] * lj[0] - w[j, 0] * lj[2]) - vw1
            u[2] = v[j, 2] + (w[j, 0] * lj[1] - w[j, 1] * lj[0]) - vw2
        un = 0.0
        for k in range(d):
            un += u[k] * n[k]
        for k in range(d):
            ut[k] = u[k] - un * n[k]
        me = mass[j]
        if not hertz:
            kk = kn0
            c = damp * math.sqrt(me * kk)
            fnv = kk * ov - c * un
            kt = ktr * kk
            ktan = kk
        else:
            kk = 4.0 / 3.0 * kn0 * math.sqrt(rj)
            sq = math.sqrt(ov)
            c = damp * math.sqrt(me * kk) * math.sqrt(sq)
            fnv = kk * ov * sq - c * un
            kt = ktr * 1.5 * kk * sq
            ktan = 1.5 * kk * sq
        cap = mu * max(fnv, 0.0)
        for k in range(d):
            ft[k] = 0.0
            xs[k] = 0.0
        if tang == 1:
            old2 = 0.0
            xn = 0.0
            for k in range(d):
                old2 += xi[a, k] * xi[a, k]
                xn += xi[a, k] * n[k]
            new2 = 0.0
            for k in range(d):
                xs[k] = xi[a, k] - xn * n[k]
                new2 += xs[k] * xs[k]
            old_len = math.sqrt(old2)
            new_len = math.sqrt(new2)
            scale = old_len / new_len if new_len > 0.0 else 0.0
            gt = gtr * c
            mag2 = 0.0
            for k in range(d):
                xs[k] = xs[k] * scale + ut[k] * dt
                ft[k] = -kt * xs[k] - gt * ut[k]
                mag2 += ft[k] * ft[k]
            mag = math.sqrt(mag2)
            if mag > cap:
                ratio = cap / mag
                for k in range(d):
                    ft[k] = ft[k] * ratio
                    xs[k] = -(ft[k] + gt * ut[k]) / kt
        elif tang == 2:
            gt = gtr * 2.0 * math.sqrt(me * ktan)
            ut2 = 0.0
            for k in range(d):
                ut2 += ut[k] * ut[k]
            utl = math.sqrt(ut2)
            if utl > 0.0:
                mag = min(gt * utl, cap)
                for k in range(d):
                    ft[k] = -ut[k] * (mag / utl)
        fn_out[a] = fnv
        fw = 0.0
        for k in range(d):
            ft_out[a, k] = ft[k]
            xi[a, k] = xs[k]
            f[k] = fnv * n[k] + ft[k]
            force[j, k] += f[k]
        if kw < n_w:
            for k in range(d):
                fw -= f[k] * wall_normal[kw, k]
            wall_force[kw] += fw
        if d == 2:
            torque[j, 0] += lj[0] * f[1] - lj[1] * f[0]
        else:
            torque[j, 0] += lj[1] * f[2] - lj[2] * f[1]
            torque[j, 1] += lj[2] * f[0] - lj[0] * f[2]
            torque[j, 2] += lj[0] * f[1] - lj[1] * f[0]


def _drift_loop(
    x: NDArray[np.float64],
    v: NDArray[np.float64],
    w: NDArray[np.float64],
    force: NDArray[np.float64],
    torque: NDArray[np.float64],
    mass: NDArray[np.float64],
    inertia: NDArray[np.float64],
    dt: float,
    x_ref: NDArray[np.float64],
) -> float:  # pragma: no cover - compiled by numba
    """Half kick and drift of velocity Verlet; returns the largest squared displacement since ``x_ref``."""
    h = 0.5 * dt
    d = x.shape[1]
    nr = w.shape[1]
    worst = 0.0
    for i in prange(x.shape[0]):
        s = 0.0
        for k in range(d):
            v[i, k] += h * force[i, k] / mass[i]
            x[i, k] += dt * v[i, k]
            e = x[i, k] - x_ref[i, k]
            s += e * e
        for k in range(nr):
            w[i, k] += h * torque[i, k] / inertia[i]
        worst = max(worst, s)
    return worst


def _kick_loop(
    v: NDArray[np.float64],
    w: NDArray[np.float64],
    force: NDArray[np.float64],
    torque: NDArray[np.float64],
    mass: NDArray[np.float64],
    inertia: NDArray[np.float64],
    dt: float,
) -> None:  # pragma: no cover - compiled by numba
    """Second half kick of velocity Verlet."""
    h = 0.5 * dt
    for i in prange(v.shape[0]):
        for k in range(v.shape[1]):
            v[i, k] += h * force[i, k] / mass[i]
        for k in range(w.shape[1]):
            w[i, k] += h * torque[i, k] / inertia[i]


def _walls_first_loop(kind: NDArray[np.int64], s: NDArray[np.float64], v: NDArray[np.float64],
                      drive_v: NDArray[np.float64], load: NDArray[np.float64], wforce: NDArray[np.float64],
                      drag: NDArray[np.float64], mass: NDArray[np.float64],
                      dt: float) -> None:  # pragma: no cover - compiled by numba
    """First half of a wall's Verlet step (kinds: 0 fixed, 1 driven, 2 loaded)."""
    h = 0.5 * dt
    for k in range(s.shape[0]):
        if kind[k] == 2:
            v[k] += h * ((load[k] + wforce[k] - drag[k] * v[k]) / mass[k])
        elif kind[k] == 1:
            v[k] = drive_v[k]
        else:
            v[k] = 0.0
        s[k] += dt * v[k]


def _walls_second_loop(kind: NDArray[np.int64], v: NDArray[np.float64], load: NDArray[np.float64],
                       wforce: NDArray[np.float64], drag: NDArray[np.float64], mass: NDArray[np.float64],
                       dt: float) -> None:  # pragma: no cover - compiled by numba
    """Second half kick of the loaded walls."""
    h = 0.5 * dt
    for k in range(v.shape[0]):
        if kind[k] == 2:
            v[k] += h * ((load[k] + wforce[k] - drag[k] * v[k]) / mass[k])


def _gravity_loop(force: NDArray[np.float64], torque: NDArray[np.float64], mass: NDArray[np.float64],
                  gravity: NDArray[np.float64]) -> None:  # pragma: no cover - compiled by numba
    """Reset forces to ``m g`` and torques to zero."""
    for i in prange(force.shape[0]):
        for k in range(force.shape[1]):
            force[i, k] = mass[i] * gravity[k]
        for k in range(torque.shape[1]):
            torque[i, k] = 0.0


def numba_available() -> bool:
    """True if numba can be imported."""
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True

def _cell_pairs_loop(x: NDArray[np.float64], radius: NDArray[np.float64], skin: float, lo: NDArray[np.float64],
                     box_l: NDArray[np.float64], periodic: NDArray[np.bool_], cap: int) -> tuple[
        NDArray[np.int64], int]:  # pragma: no cover - compiled by numba
    """Pairs ``(i < j)`` with minimum-image surface gap below ``skin``, found through a cell list.

    Cells of side at least ``2 R_max + skin`` (periodic directions: the box
    divided into whole cells, positions already wrapped into it; the others:
    the particles' extent; at most about 8 cells per particle); every particle is tested against the particles
    after it in its own cell and all those of the 13 (2D: 4) forward adjacent
    cells, so that each pair of cells is searched once (when a periodic
    direction has fewer than 3 cells the images of adjacent cells coincide:
    every distinct adjacent cell is searched and a pair kept from its lower
    index). Positions and radii are copied in cell order first, and the gap
    is tested on squares with a one-shift minimum image: against the earlier
    search of all 26 neighbours with ``L rint(dx / L)``, 0.44-0.53 of its time
    on the protocol packings at N = 4000 and 32 000, the same pairs. Returns
    the flat keys ``i n + j`` (unsorted) in an array of size ``cap`` and their
    count, or ``-1`` if ``cap`` was too small.
    """
    n, d = x.shape
    reach = 2.0 * np.max(radius) + skin
    nc = np.ones(3, dtype=np.int64)
    side = np.ones(3)
    org = np.zeros(3)
    for a in range(d):
        if periodic[a]:
            org[a] = lo[a]
            ext = box_l[a]
        else:
            mn = np.min(x[:, a])
            org[a] = mn
            ext = np.max(x[:, a]) - mn
        nc[a] = max(1, int(ext / reach))
        side[a] = ext
    # a sparse packing (particles far apart) gets fewer, larger cells: at most about 8 per particle
    while nc[0] * nc[1] * nc[2] > 8 * n + 64:
        for a in range(d):
            nc[a] = max(1, nc[a] // 2)
    for a in range(d):
        side[a] = side[a] / nc[a] if side[a] > 0.0 else 1.0
    n_cells = nc[0] * nc[1] * nc[2]
    cell = np.empty(n, dtype=np.int64)
    for i in range(n):
        c = 0
        for a in range(d):
            k = int((x[i, a] - org[a]) / side[a])
            k = min(max(k, 0), nc[a] - 1)
            c = c * nc[a] + k
        cell[i] = c
    start = np.zeros(n_cells + 1, dtype=np.int64)
    for i in range(n):
        start[cell[i] + 1] += 1
    for c in range(n_cells):
        start[c + 1] += start[c]
    fill = start[:-1].copy()
    members = np.empty(n, dtype=np.int64)
    for i in range(n):
        members[fill[cell[i]]] = i
        fill[cell[i]] += 1
    # the cells to search from every cell: itself and its 13 (2D: 4) forward neighbours, the offsets after
    # (0, 0, 0) in lexicographic order, so that each adjacent pair of cells is searched once; when a periodic
    # direction has fewer than 3 cells the images of adjacent cells coincide, and every distinct adjacent
    # cell is searched (the pairs then kept from their lower index only)
    full = False
    for a in range(d):
        full = full or (periodic[a] and nc[a] < 3)
    nb = np.empty((n_cells, 27), dtype=np.int64)
    n_nb = np.zeros(n_cells, dtype=np.int64)
    ci = np.zeros(3, dtype=np.int64)
    off = np.zeros(3, dtype=np.int64)
    for c0 in range(n_cells):
        rem = c0
        for a in range(d - 1, -1, -1):
            ci[a] = rem % nc[a]
            rem //= nc[a]
        for o in range(0 if full else (3**d - 1) // 2, 3**d):
            rem = o
            for a in range(d - 1, -1, -1):
                off[a] = rem % 3 - 1
                rem //= 3
            c = 0
            ok = True
            for a in range(d):
                k = ci[a] + off[a]
                if k < 0 or k >= nc[a]:
                    if periodic[a]:
                        k = k % nc[a]
                    else:
                        ok = False
                c = c * nc[a] + k
            if not ok:
                continue
            seen = False
            for q in range(n_nb[c0]):
                if nb[c0, q] == c:
                    seen = True
            if not seen:
                nb[c0, n_nb[c0]] = c
                n_nb[c0] += 1
    keys = np.empty(cap, dtype=np.int64)
    count = 0
    # minimum image by one shift of +-L (positions are wrapped into the box and the reach is below L / 2),
    # the gap test on squares: no division and no root per candidate (2D as 3D with z = 0)
    d3 = d == 3
    px, py, pz = periodic[0], periodic[1], d3 and periodic[2]
    lx, ly = box_l[0], box_l[1]
    lz = box_l[2] if d3 else 1.0
    hx, hy, hz = 0.5 * lx, 0.5 * ly, 0.5 * lz
    # positions and radii in cell order: the candidates of a cell are read contiguously
    xs = np.zeros((n, 3))
    rs = np.empty(n)
    for m in range(n):
        j = members[m]
        for a in range(d):
            xs[m, a] = x[j, a]
        rs[m] = radius[j]
    for c0 in range(n_cells):
        for mi in range(start[c0], start[c0 + 1]):
            i = members[mi]  # members of a cell are in increasing index order
            ri = rs[mi] + skin
            xi0 = xs[mi, 0]
            xi1 = xs[mi, 1]
            xi2 = xs[mi, 2]
            for q in range(n_nb[c0]):
                c = nb[c0, q]
                for m in range(mi + 1 if c == c0 else start[c], start[c + 1]):
                    j = members[m]
                    if full and j < i:
                        continue
                    ex = xs[m, 0] - xi0
                    ey = xs[m, 1] - xi1
                    ez = xs[m, 2] - xi2
                    if px:
                        ex = _one_shift_jit(ex, lx, hx)
                    if py:
                        ey = _one_shift_jit(ey, ly, hy)
                    if pz:
                        ez = _one_shift_jit(ez, lz, hz)
                    cut = ri + rs[m]
                    if ex * ex + ey * ey + ez * ez < cut * cut:
                        if count >= cap:
                            return keys, -1
                        keys[count] = i * n + j if i < j else j * n + i
                        count += 1
    return keys, count


def _verlet_block_loop(
    n_steps: int,
    time: NDArray[np.float64],
    x: NDArray[np.float64],
    v: NDArray[np.float64],
    w: NDArray[np.float64],
    radius: NDArray[np.float64],
    mass: NDArray[np.float64],
    inertia: NDArray[np.float64],
    gravity_acc: NDArray[np.float64],
    pi: NDArray[np.int64],
    pj: NDArray[np.int64],
    xi: NDArray[np.float64],
    params_pp: NDArray[np.float64],
    dt: float,
    box_l: NDArray[np.float64],
    periodic: NDArray[np.bool_],
    force: NDArray[np.float64],
    torque: NDArray[np.float64],
    fn: NDArray[np.float64],
    ft: NDArray[np.float64],
    overlap: NDArray[np.float64],
    x_ref: NDArray[np.float64],
    skin: float,
    le_ref: float,
    wk: NDArray[np.int64],
    wj: NDArray[np.int64],
    wall_xi: NDArray[np.float64],
    params_pw: NDArray[np.float64],
    wall_normal: NDArray[np.float64],
    wall_point0: NDArray[np.float64],
    wall_s: NDArray[np.float64],
    wall_s_ref: NDArray[np.float64],
    wall_v: NDArray[np.float64],
    wall_kind: NDArray[np.int64],
    wall_drive_v: NDArray[np.float64],
    wall_load: NDArray[np.float64],
    wall_mass: NDArray[np.float64],
    wall_drag: NDArray[np.float64],
    cyl_point: NDArray[np.float64],
    cyl_axis: NDArray[np.float64],
    cyl_radius: float,
    wall_force: NDArray[np.float64],
    wall_fn: NDArray[np.float64],
    wall_ft: NDArray[np.float64],
    wall_overlap: NDArray[np.float64],
    wall_nrm: NDArray[np.float64],
    n_blocks: int,
    fbuf: NDArray[np.float64],
    tbuf: NDArray[np.float64],
) -> tuple[int, bool]:  # pragma: no cover - compiled by numba
    """A block of velocity-Verlet steps (module docstring); returns (steps completed, stopped for a rebuild).

    When the second value is True, the returned count excludes that step:
    its drift and first wall half-step are done, its forces and second half
    kick are not. ``time[0]`` is advanced by ``dt`` per completed step.
    """
    n_w = wall_s.shape[0]
    d = x.shape[1]
    points = np.empty((n_w, d))
    for s in range(n_steps):
        if n_blocks > 1:
            d_max2 = _drift_par_jit(x, v, w, force, torque, mass, inertia, dt, x_ref)
        else:
            d_max2 = _drift_jit(x, v, w, force, torque, mass, inertia, dt, x_ref)
        if n_w > 0:
            _walls_first_jit(wall_kind, wall_s, wall_v, wall_drive_v, wall_load, wall_force, wall_drag, wall_mass, dt)
        d_max = math.sqrt(d_max2)
        ws = 0.0
        for k in range(n_w):
            ws = max(ws, abs(wall_s[k] - wall_s_ref[k]))
        if 2.0 * d_max + abs(le_ref) >= skin or d_max + ws >= skin:
            return s, True
        if n_blocks > 1:
            _gravity_par_jit(force, torque, mass, gravity_acc)
        else:
            _gravity_jit(force, torque, mass, gravity_acc)
        if pi.shape[0] and n_blocks > 1:
            _pair_par_jit(n_blocks, x, v, w, radius, mass, pi, pj, xi, params_pp, dt, box_l, periodic, 0.0, 0.0,
                          False, force, torque, fn, ft, overlap, fbuf, tbuf, s == n_steps - 1)
        elif pi.shape[0]:
            _pair_jit(x, v, w, radius, mass, pi, pj, xi, params_pp, dt, box_l, periodic, 0.0, 0.0, False, force,
                      torque, fn, ft, overlap, s == n_steps - 1)
        if wk.shape[0]:
            for k in range(n_w):
                for a in range(d):
                    points[k, a] = wall_point0[k, a] + wall_s[k] * wall_normal[k, a]
            _wall_jit(x, v, w, radius, mass, wk, wj, wall_xi, params_pw, dt, wall_normal, points, wall_v, cyl_point,
                      cyl_axis, cyl_radius, force, torque, wall_force, wall_fn, wall_ft, wall_overlap, wall_nrm)
        else:
            for k in range(n_w):
                wall_force[k] = 0.0
        if n_blocks > 1:
            _kick_par_jit(v, w, force, torque, mass, inertia, dt)
        else:
            _kick_jit(v, w, force, torque, mass, inertia, dt)
        if n_w > 0:
            _walls_second_jit(wall_kind, wall_v, wall_load, wall_force, wall_drag, wall_mass, dt)
        time[0] += dt
    return n_steps, False


_LOOPS: dict[str, Callable[..., Any]] = {"pair_range": _pair_range_loop, "pair": _pair_forces_loop, "wall": _wall_forces_loop, "drift": _drift_loop, "kick": _kick_loop,
          "gravity": _gravity_loop, "walls_first": _walls_first_loop, "walls_second": _walls_second_loop,
          "cell_pairs": _cell_pairs_loop}
_COMPILED: dict[str, Callable[..., Any]] = {}
# what _verlet_block_loop calls: the compiled loops once compile_all has run (numba resolves them when it
# compiles the block; the block lives in this file so that numba's cache of it expires with the loops')
_one_shift_jit: Callable[..., float] = _one_shift
_pair_range_jit: Callable[..., Any] = _pair_range_loop
_pair_jit: Callable[..., Any] = _pair_forces_loop
_pair_par_jit: Callable[..., Any] = _pair_forces_par_loop
_drift_par_jit: Callable[..., Any] = _drift_loop
_kick_par_jit: Callable[..., Any] = _kick_loop
_gravity_par_jit: Callable[..., Any] = _gravity_loop
_wall_jit: Callable[..., Any] = _wall_forces_loop
_drift_jit: Callable[..., Any] = _drift_loop
_kick_jit: Callable[..., Any] = _kick_loop
_gravity_jit: Callable[..., Any] = _gravity_loop
_walls_first_jit: Callable[..., Any] = _walls_first_loop
_walls_second_jit: Callable[..., Any] = _walls_second_loop


def compiled(name: str) -> Callable[..., Any]:
    """The numba-compiled loop ``name`` (``"pair"``, ``"pair_par"``, ``"wall"``, ``"drift"``, ``"kick"``, ``"gravity"``,
    ``"walls_first"``, ``"walls_second"``, ``"cell_pairs"``, ``"verlet_block"``).

    Compiled on first use with ``numba.njit(cache=True, nogil=True)``; the
    force loops (``pair_range``, ``pair``, ``pair_par``, ``wall``) with two
    of LLVM's fast-math flags, ``contract`` (a multiply and an add may be
    fused into one FMA, rounded once) and ``arcp`` (``x / y`` may be computed
    as ``x * (1 / y)``, sharing ``1 / y``): together 13 % of the 3D pair loop.
    No reassociation, no assumption that values are finite: the arithmetic is
    that of the numpy path up to summation order and a rounding per fused or
    reciprocal operation (``tests/test_md_kernels.py``: 1e-12 of the largest
    value). Whether the CPU has FMA decides what is fused, so bit-identity
    holds on one machine (or machines with the same instruction set).
    """
    if not _COMPILED:
        import numba

        jit: Any = numba.njit(cache=True, nogil=True)
        fast: Any = numba.njit(cache=True, nogil=True, fastmath=FASTMATH)
        for key, loop in _LOOPS.items():
            _COMPILED[key] = (fast if key in ("pair_range", "pair", "wall") else jit)(loop)
        par: Any = numba.njit(cache=True, nogil=True, parallel=True, fastmath=FASTMATH)
        _COMPILED["pair_par"] = par(_pair_forces_par_loop)
        for key in ("drift", "kick", "gravity"):  # the same loops, their prange over particles in threads;
            # not cached: numba's cache keys a function by its source, so a cached parallel copy would take
            # the serial copy's entry (and the serial path would run in threads); verlet_block, which calls
            # them, is cached with them compiled in. No fast-math here: a parallel and a serial copy would
            # then fuse differently, and runs by blocks would no longer equal runs step by step
            _COMPILED[f"{key}_par"] = numba.njit(nogil=True, parallel=True)(_LOOPS[key])
        g = globals()
        g["_one_shift_jit"] = numba.njit(inline="always")(_one_shift)  # inlined into the loops that call it
        for key in ("pair_range", "pair", "pair_par", "wall", "drift", "kick", "gravity", "drift_par", "kick_par",
                    "gravity_par", "walls_first", "walls_second"):
            g[f"_{key}_jit"] = _COMPILED[key]
        _COMPILED["verlet_block"] = jit(_verlet_block_loop)
    return _COMPILED[name]


def check_threads(threads: int, kernel: str) -> int:
    """``threads`` as an int after checking it against ``kernel``.

    Raises
    ------
    OptionError
        If ``threads`` is not an integer >= 1, or is above 1 with a kernel
        that is not compiled (``"numpy"``, or ``"auto"`` without numba).
    """
    from ..errors import OptionError

    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
        raise OptionError(f"threads: expected an integer >= 1, got {threads!r}")
    if threads > 1 and not use_numba(kernel):
        raise OptionError(f"threads: {threads} threads need the compiled kernel; kernel {kernel!r} runs numpy "
                          "(install numba, or use kernel 'numba' or 'auto')")
    return int(threads)


def thread_buffers(threads: int, n: int, d: int, nr: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The force ``(T - 1, n, d)`` and torque ``(T - 1, n, nr)`` buffers of blocks 1 to T - 1 of ``pair_par``
    (module docstring, "Threads"), with numba set to ``min(T, NUMBA_NUM_THREADS)`` threads."""
    import numba

    numba.set_num_threads(min(threads, int(numba.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]
    return np.zeros((threads - 1, n, d)), np.zeros((threads - 1, n, nr))


def pair_forces_numba(*args: Any) -> None:
    """Pair forces, compiled loop (same signature as :func:`pair_forces_numpy`)."""
    compiled("pair")(*args)


_USE_NUMBA: dict[str, bool] = {}


def use_numba(name: str) -> bool:
    """Whether kernel name ``name`` selects the compiled loops."""
    hit = _USE_NUMBA.get(name)
    if hit is None:
        hit = _USE_NUMBA[name] = get_kernel(name) is pair_forces_numba
    return hit


def get_kernel(name: str) -> Callable[..., None]:
    """The pair-force function for ``kernel`` name ``"auto"``, ``"numba"`` or ``"numpy"``."""
    from ..errors import OptionError

    if name not in KERNELS:
        raise OptionError(f"kernel: unknown kernel {name!r}; expected one of {KERNELS}")
    if name == "numpy" or (name == "auto" and not numba_available()):
        return pair_forces_numpy
    if name == "numba" and not numba_available():
        raise OptionError("kernel: 'numba' was asked for but numba is not installed; use 'numpy' or 'auto'")
    return pair_forces_numba

