"""Time integrators: velocity Verlet and Gear's fifth-order predictor--corrector.

Both advance the particles (positions, velocities, spins), the walls that
move (driven walls at their imposed speed, loaded walls under
``M_k s'' = load_k + wall_force_k - drag_k s'``) and the Lees--Edwards offset,
rebuild the Verlet list when the skin criterion asks for it, and evaluate the
forces at the new configuration. The third integrator, ``"moreau_jean"``, is
contact dynamics with rigid particles (:mod:`contactopt.contact.engine`).

Velocity Verlet (kick--drift--kick)::

    v <- v + dt/2 a;  x <- x + dt v;  a <- F(x, v) / m;  v <- v + dt/2 a

Velocity-dependent forces (damping, friction) see the half-step velocity.

Gear (Allen & Tildesley, *Computer Simulation of Liquids*, 1987, section 3.2):
the scaled derivatives ``r_k = dt^k/k! q^(k)``, k = 0..5, of every coordinate
(positions, a rotation angle ``phi`` with ``phi' = w``, wall coordinates) are
predicted with the Pascal-triangle matrix, the forces are evaluated at the
predicted state, and ``r_k += c_k (dt^2/2 a - r_2)`` with
``c = (3/20, 251/360, 1, 11/18, 1/6, 1/60)`` -- the value ``c_0 = 3/20`` (not
3/16) that the reference gives for velocity-dependent forces.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from .forces import evaluate
from .kernels import compiled, thread_buffers, use_numba
from .neighbors import needs_rebuild, rebuild
from .state import WALL_KINDS, MDState

__all__ = ["step", "advance", "init_integrator", "GEAR_CORRECTOR"]

GEAR_CORRECTOR = np.array([3.0 / 20.0, 251.0 / 360.0, 1.0, 11.0 / 18.0, 1.0 / 6.0, 1.0 / 60.0])
_DRIVEN = WALL_KINDS.index("driven")
_LOADED = WALL_KINDS.index("loaded")
_NO_BUFFER = np.zeros((0, 0, 0))  # the block's thread buffers when it runs on one thread


def _wall_acceleration(state: MDState) -> NDArray[np.float64]:
    """``(load + wall_force - drag v) / M`` on loaded walls, 0 elsewhere."""
    acc = np.zeros(state.n_walls)
    if not state.n_walls:
        return acc
    ld = state.wall_kind == _LOADED
    acc[ld] = (state.wall_load[ld] + state.wall_force[ld] - state.wall_drag[ld] * state.wall_v[ld]) / state.wall_mass[ld]
    return acc


def _advance_shear(state: MDState) -> None:
    if state.lees_edwards:
        shift = state.shear_rate * state.box_lengths[1] * state.dt
        state.le_offset = float(np.mod(state.le_offset + shift, state.box_lengths[0]))
        state.le_ref += shift


def _forces(state: MDState, d_max2: float | None = None) -> None:
    if needs_rebuild(state, d_max2):
        rebuild(state)
    evaluate(state)


def init_integrator(state: MDState) -> None:
    """Build the Verlet list, evaluate the forces and (Gear) the derivative arrays of ``state``.

    Under ``"moreau_jean"`` (contact dynamics) there is no list and no spring:
    :func:`contactopt.contact.engine.init_moreau_jean`.
    """
    if state.integrator == "moreau_jean":
        from ..contact.engine import init_moreau_jean

        init_moreau_jean(state)
        return
    rebuild(state)
    evaluate(state)
    if state.integrator == "gear":
        dt = state.dt
        nr = state.w.shape[1]
        state.gear_x = np.zeros((6,) + state.x.shape)
        state.gear_x[0] = state.x
        state.gear_x[1] = dt * state.v
        state.gear_x[2] = 0.5 * dt**2 * state.force / state.mass[:, None]
        state.gear_phi = np.zeros((6, state.n, nr))
        state.gear_phi[1] = dt * state.w
        state.gear_phi[2] = 0.5 * dt**2 * state.torque / state.inertia[:, None]
        state.gear_wall = np.zeros((6, state.n_walls))
        state.gear_wall[0] = state.wall_s
        state.gear_wall[1] = dt * state.wall_v
        state.gear_wall[2] = 0.5 * dt**2 * _wall_acceleration(state)


def _verlet(state: MDState) -> None:
    dt = state.dt
    h = 0.5 * dt
    walls = state.n_walls > 0
    if use_numba(state.kernel):
        d_max2 = compiled("drift")(state.x, state.v, state.w, state.force, state.torque, state.mass, state.inertia,
                                   dt, state.x_ref)
        if walls:
            compiled("walls_first")(state.wall_kind, state.wall_s, state.wall_v, state.wall_drive_v, state.wall_load,
                                    state.wall_force, state.wall_drag, state.wall_mass, dt)
        _advance_shear(state)
        _forces(state, d_max2)
        compiled("kick")(state.v, state.w, state.force, state.torque, state.mass, state.inertia, dt)
        if walls:
            compiled("walls_second")(state.wall_kind, state.wall_v, state.wall_load, state.wall_force,
                                     state.wall_drag, state.wall_mass, dt)
        return
    state.v += h * state.force / state.mass[:, None]
    state.w += h * state.torque / state.inertia[:, None]
    state.x += dt * state.v
    if walls:
        ld = state.wall_kind == _LOADED
        dr = state.wall_kind == _DRIVEN
        state.wall_v[ld] += h * _wall_acceleration(state)[ld]
        state.wall_v[dr] = state.wall_drive_v[dr]
        state.wall_v[~(ld | dr)] = 0.0
        state.wall_s += dt * state.wall_v
    _advance_shear(state)
    _forces(state)
    state.v += h * state.force / state.mass[:, None]
    state.w += h * state.torque / state.inertia[:, None]
    if walls:
        state.wall_v[ld] += h * _wall_acceleration(state)[ld]


def _predict(r: NDArray[np.float64]) -> None:
    r[0] += r[1] + r[2] + r[3] + r[4] + r[5]
    r[1] += 2.0 * r[2] + 3.0 * r[3] + 4.0 * r[4] + 5.0 * r[5]
    r[2] += 3.0 * r[3] + 6.0 * r[4] + 10.0 * r[5]
    r[3] += 4.0 * r[4] + 10.0 * r[5]
    r[4] += 5.0 * r[5]


def _correct(r: NDArray[np.float64], acc: NDArray[np.float64], dt: float) -> None:
    delta = 0.5 * dt**2 * acc - r[2]
    for k in range(6):
        r[k] += GEAR_CORRECTOR[k] * delta


def _gear(state: MDState) -> None:
    gx, gp, gw = state.gear_x, state.gear_phi, state.gear_wall
    if gx is None or gp is None or gw is None:
        raise RuntimeError("Gear integrator used before init_integrator")
    dt = state.dt
    for r in (gx, gp, gw):
        _predict(r)
    ld = state.wall_kind == _LOADED
    dr = state.wall_kind == _DRIVEN
    fx = ~(ld | dr)
    # walls that are not loaded follow their kinematics exactly
    gw[:, dr] = 0.0
    gw[0, dr] = state.wall_s[dr] + dt * state.wall_drive_v[dr]
    gw[1, dr] = dt * state.wall_drive_v[dr]
    gw[:, fx] = 0.0
    gw[0, fx] = state.wall_s[fx]
    state.x[:] = gx[0]
    state.v[:] = gx[1] / dt
    state.w[:] = gp[1] / dt
    state.wall_s[:] = gw[0]
    state.wall_v[:] = gw[1] / dt
    _advance_shear(state)
    _forces(state)
    _correct(gx, state.force / state.mass[:, None], dt)
    _correct(gp, state.torque / state.inertia[:, None], dt)
    acc_w = _wall_acceleration(state)
    delta = 0.5 * dt**2 * acc_w - gw[2]
    for k in range(6):
        gw[k, ld] += GEAR_CORRECTOR[k] * delta[ld]
    state.x[:] = gx[0]
    state.v[:] = gx[1] / dt
    state.w[:] = gp[1] / dt
    state.wall_s[:] = gw[0]
    state.wall_v[:] = gw[1] / dt


def _blocks_apply(state: MDState) -> bool:
    """Whether :func:`advance` may run ``state`` by compiled blocks (Verlet, numba, no Lees--Edwards)."""
    return (state.integrator == "verlet" and use_numba(state.kernel) and not state.lees_edwards
            and state.x_ref.shape == state.x.shape and state.force.shape == state.x.shape
            and state.torque.shape == state.w.shape and state.wall_force.shape == (state.n_walls,))


def advance(state: MDState, n_steps: int) -> None:
    """Advance ``state`` by ``n_steps`` steps; the same result as ``n_steps`` calls of :func:`step`.

    With velocity Verlet and the compiled kernel (no Lees--Edwards), the steps
    run in blocks inside one compiled function
    (``verlet_block`` of :mod:`contactopt.md.kernels`), returning to Python only to
    rebuild the Verlet list; otherwise :func:`step` is called ``n_steps`` times.
    """
    done = 0
    while done < n_steps:
        if not _blocks_apply(state):
            step(state)
            done += 1
            continue
        time = np.array([state.time])
        fbuf, tbuf = thread_buffers(state.threads, state.n, state.dim, state.w.shape[1]) if state.threads > 1 \
            else (_NO_BUFFER, _NO_BUFFER)
        k, stopped = compiled("verlet_block")(
            n_steps - done, time, state.x, state.v, state.w, state.radius, state.mass, state.inertia, state.gravity,
            state.pairs[:, 0], state.pairs[:, 1], state.xi, state.law_pp.params(), state.dt, state.box_lengths,
            state.periodic, state.force, state.torque, state.fn, state.ft, state.overlap, state.x_ref, state.skin,
            state.le_ref, state.wall_pairs[:, 0], state.wall_pairs[:, 1], state.wall_xi, state.law_pw.params(),
            state.wall_normal, state.wall_point0, state.wall_s, state.wall_s_ref, state.wall_v, state.wall_kind,
            state.wall_drive_v, state.wall_load, state.wall_mass, state.wall_drag, state.cyl_point, state.cyl_axis,
            state.cyl_radius, state.wall_force, state.wall_fn, state.wall_ft, state.wall_overlap, state.wall_nrm,
            state.threads, fbuf, tbuf)
        state.time = float(time[0])
        state.step += k
        state.phase_step += k
        done += k
        if stopped:  # the drift of the next step is done and asked for a new list: finish that step here
            rebuild(state)
            evaluate(state)
            dt = state.dt
            compiled("kick")(state.v, state.w, state.force, state.torque, state.mass, state.inertia, dt)
            if state.n_walls:
                compiled("walls_second")(state.wall_kind, state.wall_v, state.wall_load, state.wall_force,
                                         state.wall_drag, state.wall_mass, dt)
            state.time += dt
            state.step += 1
            state.phase_step += 1
            done += 1


def step(state: MDState) -> None:
    """Advance ``state`` by one time step with its integrator (module docstring).

    Where :func:`advance` runs compiled blocks, this is a block of one step,
    so that stepping one by one repeats :func:`advance` bit for bit (the
    force loop inlined into the block is fused differently by the compiler
    than the same loop called alone, which changes the last bit).
    """
    if state.integrator == "verlet" and _blocks_apply(state):
        advance(state, 1)  # counts the step and its time itself
        return
    if state.integrator == "verlet":
        _verlet(state)
    elif state.integrator == "gear":
        _gear(state)
    else:
        from ..contact.engine import moreau_jean_step

        moreau_jean_step(state)
    state.time += state.dt
    state.step += 1
    state.phase_step += 1
