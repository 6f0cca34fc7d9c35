"""The numba-compiled loops of :mod:`contactopt.md.kernels` and a block of velocity-Verlet steps.

Importing this module compiles (or loads from numba's cache) every loop with
``numba.njit(cache=True, nogil=True)`` and no fastmath, so the arithmetic is
that of the numpy path up to summation order; only :func:`kernels.compiled`
imports it, and only when numba is installed.

:func:`verlet_block` runs up to ``n_steps`` velocity-Verlet steps without
returning to Python, doing per step exactly the operations of the per-step
path (:func:`contactopt.md.integrators.step` with the compiled kernel): half
kick and drift, first half of the wall update, the skin test of
:func:`contactopt.md.neighbors.needs_rebuild`, gravity, pair and wall forces,
second half kick of particles and walls, ``time += dt``. It stops early, right
after the drift, when the skin test asks for a new Verlet list; the caller
rebuilds it and finishes that step. A run by blocks is therefore bit-identical
to a run step by step (``tests/test_md_block.py``). Lees--Edwards runs are not
handled here (the per-step path wraps the shear offset in Python).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray

from .kernels import (
    _drift_loop,
    _gravity_loop,
    _kick_loop,
    _pair_forces_loop,
    _wall_forces_loop,
    _walls_first_loop,
    _walls_second_loop,
)

__all__ = ["LOOPS", "verlet_block"]

_jit = numba.njit(cache=True, nogil=True)
pair = _jit(_pair_forces_loop)
wall = _jit(_wall_forces_loop)
drift = _jit(_drift_loop)
kick = _jit(_kick_loop)
gravity = _jit(_gravity_loop)
walls_first = _jit(_walls_first_loop)
walls_second = _jit(_walls_second_loop)


@_jit
def verlet_block(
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
) -> tuple[int, bool]:  # pragma: no cover - compiled by numba
    """Run up to ``n_steps`` steps; return (steps completed, whether the last one stopped for a rebuild).

    When the second value is True, the returned count excludes that step:
    its drift and first wall half-step are done, its forces and second half
    kick are not. ``time[0]`` is advanced by ``dt`` per completed step.
    """
    n_w = wall_s.shape[0]
    d = x.shape[1]
    points = np.empty((n_w, d))
    for s in range(n_steps):
        d_max2 = drift(x, v, w, force, torque, mass, inertia, dt, x_ref)
        if n_w > 0:
            walls_first(wall_kind, wall_s, wall_v, wall_drive_v, wall_load, wall_force, wall_drag, wall_mass, dt)
        d_max = math.sqrt(d_max2)
        ws = 0.0
        for k in range(n_w):
            ws = max(ws, abs(wall_s[k] - wall_s_ref[k]))
        if 2.0 * d_max + abs(le_ref) >= skin or d_max + ws >= skin:
            return s, True
        gravity(force, torque, mass, gravity_acc)
        if pi.shape[0]:
            pair(x, v, w, radius, mass, pi, pj, xi, params_pp, dt, box_l, periodic, 0.0, 0.0, False, force, torque,
                 fn, ft, overlap)
        if wk.shape[0]:
            for k in range(n_w):
                for a in range(d):
                    points[k, a] = wall_point0[k, a] + wall_s[k] * wall_normal[k, a]
            wall(x, v, w, radius, mass, wk, wj, wall_xi, params_pw, dt, wall_normal, points, wall_v, cyl_point,
                 cyl_axis, cyl_radius, force, torque, wall_force, wall_fn, wall_ft, wall_overlap, wall_nrm)
        else:
            for k in range(n_w):
                wall_force[k] = 0.0
        kick(v, w, force, torque, mass, inertia, dt)
        if n_w > 0:
            walls_second(wall_kind, wall_v, wall_load, wall_force, wall_drag, wall_mass, dt)
        time[0] += dt
    return n_steps, False


LOOPS: dict[str, Callable[..., Any]] = {"pair": pair, "wall": wall, "drift": drift, "kick": kick, "gravity": gravity, "walls_first": walls_first,
         "walls_second": walls_second, "verlet_block": verlet_block}
