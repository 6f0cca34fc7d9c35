"""Setting up and running an MD simulation.

:func:`new_state` builds an :class:`~contactopt.md.state.MDState` from
particles, laws and boundaries and picks the time step; :func:`run` advances
it with progress reports, snapshots, checkpoints and a clean stop on
interrupt.

Time step
---------
The time step is ``dt = t_c / STEPS_PER_CONTACT`` (``STEPS_PER_CONTACT = 50``),
with ``t_c`` the shortest binary-collision time over the laws in use
(:func:`contactopt.md.contact_law.contact_time` with the smallest effective
mass; for Hertz, the elastic value at the impact speed ``v_ref``, by default
``HERTZ_REF_SPEED`` = 1 m/s, shorter for faster impacts). A
step given by the user is refused if ``dt > t_c / MIN_STEPS_PER_CONTACT``
(10): a linear spring integrated by Verlet is unstable for ``omega dt > 2``,
and in a packing the highest frequency exceeds the pair's
``omega_0 = pi / t_c`` by up to ``sqrt(2 z)`` (z the coordination), which
leaves ``dt <~ t_c / 5`` as the limit; ``t_c / 10`` keeps a margin.
"""

from __future__ import annotations

import logging
import math
import os
import signal
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import NetworkError, OptionError
from ..network import _arr, _positive
from .boundaries import CylinderWall, PlaneWall, install_walls
from .contact_law import ContactLaw, contact_time
from .forces import elastic_energy
from .integrators import advance, init_integrator
from .kernels import KERNELS, check_threads
from .state import MDState, save_checkpoint

__all__ = [
    "new_state",
    "run",
    "default_time_step",
    "check_time_step",
    "Progress",
    "RunResult",
    "STEPS_PER_CONTACT",
    "MIN_STEPS_PER_CONTACT",
]

logger = logging.getLogger("contactopt.md")

STEPS_PER_CONTACT = 50
"""Default time step is the contact time divided by this."""
MIN_STEPS_PER_CONTACT = 10
"""A user's time step above ``t_c / MIN_STEPS_PER_CONTACT`` is refused."""
HERTZ_REF_SPEED = 1.0
"""Default impact speed [m/s] at which the Hertz contact time is evaluated."""
DEFAULT_SKIN = 0.2
"""Default Verlet skin, as a fraction of the mean radius."""
BLOCK_STEPS = 100
""":func:`run` advances by at most this many steps between two looks at interrupts and reports."""


def _min_contact_time(state: MDState, v_ref: float) -> float:
    m_min = float(np.min(state.mass))
    r_min = float(np.min(state.radius))
    t_pp = contact_time(state.law_pp, 0.5 * m_min, 0.5 * r_min, v_ref)
    t_pw = contact_time(state.law_pw, m_min, r_min, v_ref)
    has_walls = state.n_walls > 0 or state.cyl_radius > 0
    return min(t_pp, t_pw) if has_walls else t_pp


def default_time_step(state: MDState, v_ref: float = HERTZ_REF_SPEED) -> float:
    """``t_c / STEPS_PER_CONTACT`` for the stiffest, lightest contact of ``state``."""
    return _min_contact_time(state, v_ref) / STEPS_PER_CONTACT


def check_time_step(state: MDState, dt: float, v_ref: float = HERTZ_REF_SPEED) -> None:
    """Raise :class:`~contactopt.errors.OptionError` if ``dt`` is unstable for the stiffness of ``state``."""
    t_c = _min_contact_time(state, v_ref)
    if not (math.isfinite(dt) and dt > 0):
        raise OptionError(f"dt: must be positive and finite, got {dt}")
    if dt > t_c / MIN_STEPS_PER_CONTACT:
        raise OptionError(
            f"dt: {dt:.4g} s is unstable for this stiffness: the shortest contact time is t_c = {t_c:.4g} s "
            f"and the step must not exceed t_c / {MIN_STEPS_PER_CONTACT} = {t_c / MIN_STEPS_PER_CONTACT:.4g} s "
            f"(default t_c / {STEPS_PER_CONTACT} = {t_c / STEPS_PER_CONTACT:.4g} s); lower dt or k_n"
        )


def _rows(value: ArrayLike, name: str, n: int, k: int) -> NDArray[np.float64]:
    """``value`` as a finite ``(n, k)`` array (flat input of ``n k`` entries is accepted)."""
    arr = np.asarray(value, dtype=float)
    if arr.size != n * k:
        raise NetworkError(f"{name}: expected shape ({n}, {k}), got {arr.shape}")
    return _arr(arr.reshape(n, k), name, (n, k))


def _check_distinct_centres(x: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64],
                            periodic: NDArray[np.bool_]) -> None:
    """Raise NetworkError if two particles have the same centre (periodic axes: the same point modulo the box).

    A contact between them has no normal: the pair loop would divide by a zero distance.
    """
    key = x.copy()
    for a in np.flatnonzero(periodic):
        key[:, a] = np.mod(x[:, a] - lo[a], hi[a] - lo[a])
    order = np.lexsort(key.T[::-1])
    same = np.flatnonzero(np.all(key[order[1:]] == key[order[:-1]], axis=1))
    if same.size:
        i, j = sorted((int(order[same[0]]), int(order[same[0] + 1])))
        raise NetworkError(f"positions: particles {i} and {j} have the same centre {x[i].tolist()}"
                           f"{' (modulo the periodic box)' if np.any(x[i] != x[j]) else ''}; "
                           "a contact between them would have no normal")


def new_state(
    positions: ArrayLike,
    radii: ArrayLike,
    *,
    law_pp: ContactLaw,
    law_pw: ContactLaw | None = None,
    density: float = 2600.0,
    masses: ArrayLike | None = None,
    velocities: ArrayLike | None = None,
    spins: ArrayLike | None = None,
    box: tuple[ArrayLike, ArrayLike] | None = None,
    periodic: ArrayLike | None = None,
    walls: Sequence[PlaneWall] = (),
    cylinder: CylinderWall | None = None,
    gravity: ArrayLike | None = None,
    shear_rate: float = 0.0,
    dt: float | None = None,
    v_ref: float = HERTZ_REF_SPEED,
    integrator: str = "verlet",
    skin: float | None = None,
    kernel: str = "auto",
    threads: int = 1,
    meta: dict[str, Any] | None = None,
) -> MDState:
    """A ready-to-run MD state (forces evaluated, Verlet list built).

    Parameters
    ----------
    positions : (n, d) array_like
    radii : (n,) array_like
    law_pp, law_pw : ContactLaw
        Particle--particle and particle--wall laws (``law_pw`` defaults to ``law_pp``).
    density : float
        Mass per volume (3D) or per area (2D) when ``masses`` is not given.
        Moments of inertia: ``m R^2 / 2`` (disks), ``2 m R^2 / 5`` (spheres).
    velocities, spins : array_like, optional
    box : (lo, hi), optional
        The box; default the bounding box of the particles. It sets the
        periodic lengths and the wrapping; walls are given separately.
    periodic : (d,) array_like of bool, optional
    walls, cylinder
        Boundaries (:mod:`contactopt.md.boundaries`).
    gravity : (d,) array_like, optional
    shear_rate : float
        Lees--Edwards shear rate (needs axes 0 and 1 periodic).
    dt : float, optional
        Time step; default :func:`default_time_step`, checked by :func:`check_time_step`.
    v_ref : float
        Impact speed for the Hertz contact time.
    integrator : {"verlet", "gear", "moreau_jean"}
        ``"moreau_jean"`` is contact dynamics (rigid particles,
        :mod:`contactopt.contact.engine`); it needs ``dt``.
    skin : float, optional
        Verlet skin (length); default ``DEFAULT_SKIN`` times the mean radius.
    kernel : {"auto", "numba", "numpy"}
    threads : int
        Threads of the compiled pair loop (:mod:`contactopt.md.kernels`,
        "Threads"); a run is bit-identical run to run at a fixed count, and
        differs by round-off from the serial one (``threads=1``).
    meta : dict, optional

    Raises
    ------
    NetworkError, OptionError
        On malformed input (wrong shapes; NaN or inf in positions, radii,
        masses, velocities, spins, box or gravity; radii, masses or density
        not > 0;
        two particles with the same centre) or an unstable time step.
    """
    x = _arr(positions, "positions", (None, None))
    if x.shape[1] not in (2, 3):
        raise NetworkError(f"positions: expected shape (n, 2) or (n, 3), got {x.shape}")
    n, d = x.shape
    rad = _positive(_arr(radii, "radii", (n,)), "radii", "radius")
    if masses is None:
        if not (np.isfinite(density) and density > 0):
            raise NetworkError(f"density: must be positive and finite, got {density}")
        vol = np.pi * rad**2 if d == 2 else 4.0 / 3.0 * np.pi * rad**3
        m = density * vol
    else:
        m = _positive(_arr(masses, "masses", (n,)), "masses", "mass")
    inertia = (0.5 if d == 2 else 0.4) * m * rad**2
    nr = 1 if d == 2 else 3
    v = np.zeros((n, d)) if velocities is None else _rows(velocities, "velocities", n, d)
    w = np.zeros((n, nr)) if spins is None else _rows(spins, "spins", n, nr)
    if box is None:
        lo, hi = x.min(axis=0) - rad.max(), x.max(axis=0) + rad.max()
    else:
        lo, hi = _arr(box[0], "box[0]", (d,)), _arr(box[1], "box[1]", (d,))
    per = np.zeros(d, dtype=bool) if periodic is None else np.array(periodic, dtype=bool)
    _check_distinct_centres(x, lo, hi, per)
    if shear_rate != 0.0 and not (per[0] and per[1]):
        raise OptionError("shear_rate: Lees-Edwards shear needs axes 0 and 1 periodic")
    if kernel not in KERNELS:
        raise OptionError(f"kernel: unknown kernel {kernel!r}; expected one of {KERNELS}")
    threads = check_threads(threads, kernel)
    g = np.zeros(d) if gravity is None else _arr(gravity, "gravity", (d,))
    state = MDState(
        x=x, v=v, w=w, radius=rad, mass=m, inertia=inertia, law_pp=law_pp, law_pw=law_pw or law_pp,
        dt=1.0, box_lo=lo, box_hi=hi, periodic=per, integrator=integrator,
        skin=DEFAULT_SKIN * float(rad.mean()) if skin is None else float(skin), kernel=kernel,
        threads=threads, gravity=g, shear_rate=float(shear_rate), meta=dict(meta or {}),
        xi=np.zeros((0, d)), wall_xi=np.zeros((0, d)),
    )
    install_walls(state, walls, cylinder)
    if integrator == "moreau_jean":  # rigid particles: no contact time, the step is the caller's
        if dt is None or not (math.isfinite(dt) and dt > 0):
            raise OptionError("dt: contact dynamics (integrator 'moreau_jean') needs a positive time step; "
                              "see contactopt.contact.engine.cd_time_step")
        state.dt = float(dt)
    elif dt is None:
        state.dt = default_time_step(state, v_ref)
    else:
        check_time_step(state, dt, v_ref)
        state.dt = float(dt)
    init_integrator(state)
    return state


@dataclass(frozen=True)
class Progress:
    """What :func:`run` reports: steps done, time, kinetic and elastic energy,
    wall coordinates, number of touching contacts."""

    step: int
    time: float
    kinetic: float
    elastic: float
    wall_s: tuple[float, ...]
    n_contacts: int
    phase: str


@dataclass(frozen=True)
class RunResult:
    """Outcome of :func:`run`.

    ``status``: ``"done"`` (all steps), ``"until"`` (the ``until`` test held),
    ``"stopped"`` (the callback raised StopIteration) or ``"interrupted"``
    (SIGINT / KeyboardInterrupt; a checkpoint was written if a path was given).
    """

    state: MDState
    status: str
    steps: int


def progress_of(state: MDState) -> Progress:
    """The :class:`Progress` record of ``state`` now."""
    n_touch = int(np.count_nonzero(state.overlap > 0) + np.count_nonzero(state.wall_overlap > 0))
    return Progress(state.step, state.time, state.kinetic_energy(), elastic_energy(state),
                    tuple(float(s) for s in state.wall_s), n_touch, state.phase)


class _InterruptFlag:
    """Turn SIGINT into a flag checked between steps (main thread only)."""

    def __init__(self) -> None:
        self.hit = False
        self._old: Any = None

    def __enter__(self) -> _InterruptFlag:
        if threading.current_thread() is threading.main_thread():
            self._old = signal.signal(signal.SIGINT, self._handler)
        return self

    def _handler(self, _sig: int, _frame: Any) -> None:
        self.hit = True

    def __exit__(self, *exc: object) -> None:
        if self._old is not None:
            signal.signal(signal.SIGINT, self._old)


def run(
    state: MDState,
    n_steps: int,
    *,
    until: Callable[[MDState], bool] | None = None,
    check_every: int = 100,
    callback: Callable[[Progress], None] | None = None,
    progress_every: int = 1000,
    snapshot_every: int = 0,
    on_snapshot: Callable[[MDState], None] | None = None,
    checkpoint: str | os.PathLike[str] | None = None,
    checkpoint_every: int = 0,
) -> RunResult:
    """Advance ``state`` by up to ``n_steps`` steps.

    Parameters
    ----------
    state : MDState
        Modified in place and returned in the result.
    n_steps : int
    until : callable, optional
        ``until(state) -> bool`` tested whenever ``state.step`` is a multiple of
        ``check_every``; True ends the run with status ``"until"``.
    callback : callable, optional
        Called with a :class:`Progress` whenever ``state.step`` is a multiple of
        ``progress_every`` (also logged at INFO on ``contactopt.md``); raising
        StopIteration ends the run with status ``"stopped"``.
    snapshot_every, on_snapshot
        ``on_snapshot(state)`` whenever ``state.step`` is a multiple of ``snapshot_every``.
    checkpoint, checkpoint_every
        Write a checkpoint to ``checkpoint`` every ``checkpoint_every`` steps and
        when interrupted.

    Raises
    ------
    FloatingPointError
        If the state stops being finite (:meth:`MDState.check_finite`,
        looked at after every block of at most ``BLOCK_STEPS`` steps); the
        last checkpoint written is the last finite state.

    Notes
    -----
    Every decision depends on ``state.step`` only, so a run resumed from a
    checkpoint repeats the uninterrupted one bit for bit.
    """
    if n_steps < 0:
        raise OptionError(f"n_steps: must be >= 0, got {n_steps}")
    done = 0
    status = "done"
    periods = [p for p, on in ((progress_every, True), (snapshot_every, on_snapshot is not None),
                               (checkpoint_every, checkpoint is not None), (check_every, until is not None))
               if on and p > 0]
    with _InterruptFlag() as flag:
        try:
            while done < n_steps:
                # up to the next step at which something is reported, saved or tested
                k = min([n_steps - done, BLOCK_STEPS] + [p - state.step % p for p in periods])
                advance(state, k)
                state.check_finite()
                done += k
                s = state.step
                if progress_every and s % progress_every == 0:
                    info = progress_of(state)
                    logger.info("step %d t=%.5g Ek=%.4g Eel=%.4g walls=%s contacts=%d", info.step, info.time,
                                info.kinetic, info.elastic, [round(v, 6) for v in info.wall_s], info.n_contacts)
                    if callback is not None:
                        try:
                            callback(info)
                        except StopIteration:
                            status = "stopped"
                            break
                if snapshot_every and on_snapshot is not None and s % snapshot_every == 0:
                    on_snapshot(state)
                if checkpoint is not None and checkpoint_every and s % checkpoint_every == 0:
                    save_checkpoint(state, checkpoint)
                if flag.hit:
                    raise KeyboardInterrupt
                if until is not None and s % check_every == 0 and until(state):
                    status = "until"
                    break
        except KeyboardInterrupt:
            status = "interrupted"
            if checkpoint is not None:
                save_checkpoint(state, checkpoint)
            logger.warning("interrupted at step %d; checkpoint %s", state.step, checkpoint)
    return RunResult(state, status, done)

