"""The MD simulation state and its checkpoints.

:class:`MDState` holds everything a run needs to continue bit for bit: the
particles (positions ``x`` (n, d), velocities ``v``, spins ``w`` (n, 1 | 3),
accelerations), the boundaries (walls, cylinder, box), the Verlet list with
its reference positions and the per-pair tangential history, the integrator's
derivative arrays (Gear), the contact laws and numerical settings, the time
and step counters, and the protocol's phase. A checkpoint is this state in
one ``.npz`` file, written atomically (temporary file + ``os.replace``);
:func:`load_checkpoint` restores it exactly, so a resumed run repeats the
floating-point operations of an uninterrupted one.

Walls are planes ``(x - p_k) . n_k >= 0`` with ``p_k = p0_k + s_k n_k``: a wall
moves along its inward normal only, with coordinate ``s_k`` and velocity
``ds_k/dt``. Kinds (``WALL_KINDS``): fixed, driven (imposed ``ds/dt``) or
loaded (constant force ``load_k`` along ``n_k``, positive pushing into the
domain, mass ``mass_k`` and a drag ``drag_k`` so that a wall with nothing in
front of it reaches the terminal speed ``load_k / drag_k``; the drag vanishes
at rest and does not change the static state).
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..errors import FormatError, OptionError
from ..io._files import atomic_write
from .contact_law import ContactLaw

__all__ = ["MDState", "WALL_KINDS", "INTEGRATORS", "save_checkpoint", "load_checkpoint"]

WALL_KINDS = ("fixed", "driven", "loaded")
INTEGRATORS = ("verlet", "gear", "moreau_jean")
CHECKPOINT_VERSION = 1
CD_TOL = 1e-6
"""Default tolerance of the contact-dynamics step solves (Siconos error scaling)."""
CD_MAX_ITER = 5000
"""Default sweep cap of the contact-dynamics step solves."""


def _f(shape: tuple[int, ...] = (0,)) -> Any:
    return field(default_factory=lambda: np.zeros(shape))


@dataclass(eq=False)
class MDState:
    """Complete state of an MD run (module docstring); arrays are modified in place by the integrators.

    Attributes
    ----------
    x, v : (n, d) float
        Positions and velocities.
    w : (n, n_rot) float
        Angular velocities (n_rot = 1 in 2D, 3 in 3D).
    radius, mass, inertia : (n,) float
    force, torque : (n, d), (n, n_rot) float
        Total force and torque of the last evaluation.
    gear_x, gear_phi, gear_wall : arrays or None
        Scaled derivatives ``dt^k/k! d^k q / dt^k`` (k = 0..5) of the Gear
        integrator for positions, rotation angles and wall coordinates.
    wall_normal, wall_point0 : (n_w, d) float
    wall_s, wall_v, wall_force : (n_w,) float
        Wall coordinate, velocity, and the contact force on the wall along its
        normal from the last evaluation.
    wall_kind : (n_w,) int
        Index into ``WALL_KINDS``.
    wall_drive_v, wall_load, wall_mass, wall_drag : (n_w,) float
    wall_names : list of str
    cyl_point, cyl_axis : (3,) float, cyl_radius : float
        A fixed cylinder (3D); ``cyl_radius = 0`` means none.
    box_lo, box_hi : (d,) float, periodic : (d,) bool
        The box (walls bound the non-periodic directions).
    shear_rate : float
        Lees--Edwards shear rate (flow along axis 0, gradient along axis 1), 0 for none.
    le_offset : float
        Current Lees--Edwards image offset, kept in ``[0, L_0)``.
    gravity : (d,) float
    pairs : (n_pairs, 2) int
        Verlet list of particle pairs (i < j).
    xi : (n_pairs, d) float
        Tangential springs of those pairs.
    fn, ft, overlap : per pair, last evaluation.
    wall_pairs : (n_wp, 2) int
        (wall index, particle) candidates; ``wall_xi``, ``wall_fn``, ``wall_ft``,
        ``wall_overlap``, ``wall_nrm`` likewise. Wall index ``n_w`` is the cylinder.
    x_ref, wall_s_ref : positions / wall coordinates at the last list rebuild;
    le_ref : Lees--Edwards offset accumulated since the last rebuild.
    law_pp, law_pw : ContactLaw
    dt : float, integrator : str, skin : float, kernel : str
    threads : int
        Threads of the compiled pair loop (:mod:`contactopt.md.kernels`,
        "Threads"); 1 runs the serial kernel.
    time : float, step : int
    phase : str, phase_step : int
        Protocol bookkeeping (which phase, steps done in it).
    meta : dict
        JSON-serialisable protocol settings and records.
    cd_theta, cd_method, cd_tol, cd_max_iter, cd_e_n
        Settings of the ``"moreau_jean"`` integrator (contact dynamics,
        :mod:`contactopt.contact.engine`): theta of the theta-method, the
        :func:`~contactopt.contact.solve_contact` method, its tolerance
        (Siconos error scaling), sweep cap, and Newton's restitution
        coefficient (None: the laws' ``e_n``; 0 is allowed here, not in MD).
    cd_pairs, cd_impulse : arrays
        Contacts (body indices) and impulses of the last contact-dynamics step (its warm start).
    cd_last : StepResult or None
        The last contact-dynamics step (not checkpointed).
    """

    x: NDArray[np.float64]
    v: NDArray[np.float64]
    w: NDArray[np.float64]
    radius: NDArray[np.float64]
    mass: NDArray[np.float64]
    inertia: NDArray[np.float64]
    law_pp: ContactLaw
    law_pw: ContactLaw
    dt: float
    box_lo: NDArray[np.float64]
    box_hi: NDArray[np.float64]
    periodic: NDArray[np.bool_]
    integrator: str = "verlet"
    skin: float = 0.0
    kernel: str = "auto"
    threads: int = 1
    force: NDArray[np.float64] = _f()
    torque: NDArray[np.float64] = _f()
    gear_x: NDArray[np.float64] | None = None
    gear_phi: NDArray[np.float64] | None = None
    gear_wall: NDArray[np.float64] | None = None
    wall_normal: NDArray[np.float64] = _f()
    wall_point0: NDArray[np.float64] = _f()
    wall_s: NDArray[np.float64] = _f()
    wall_v: NDArray[np.float64] = _f()
    wall_force: NDArray[np.float64] = _f()
    wall_kind: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    wall_drive_v: NDArray[np.float64] = _f()
    wall_load: NDArray[np.float64] = _f()
    wall_mass: NDArray[np.float64] = _f()
    wall_drag: NDArray[np.float64] = _f()
    wall_names: list[str] = field(default_factory=list)
    cyl_point: NDArray[np.float64] = _f((3,))
    cyl_axis: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    cyl_radius: float = 0.0
    shear_rate: float = 0.0
    le_offset: float = 0.0
    gravity: NDArray[np.float64] = _f()
    pairs: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    xi: NDArray[np.float64] = _f()
    fn: NDArray[np.float64] = _f()
    ft: NDArray[np.float64] = _f()
    overlap: NDArray[np.float64] = _f()
    wall_pairs: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    wall_xi: NDArray[np.float64] = _f()
    wall_fn: NDArray[np.float64] = _f()
    wall_ft: NDArray[np.float64] = _f()
    wall_overlap: NDArray[np.float64] = _f()
    wall_nrm: NDArray[np.float64] = _f()
    x_ref: NDArray[np.float64] = _f()
    wall_s_ref: NDArray[np.float64] = _f()
    le_ref: float = 0.0
    time: float = 0.0
    step: int = 0
    n_rebuilds: int = 0
    phase: str = ""
    phase_step: int = 0
    meta: dict[str, Any] = field(default_factory=dict)
    cd_theta: float = 0.5
    cd_method: str = "nsgs"
    cd_tol: float = CD_TOL
    cd_max_iter: int = CD_MAX_ITER
    cd_e_n: float | None = None
    cd_pairs: NDArray[np.int64] = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int64))
    cd_impulse: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 1)))
    cd_last: Any = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if self.integrator not in INTEGRATORS:
            raise OptionError(f"integrator: unknown integrator {self.integrator!r}; expected one of {INTEGRATORS}")

    @property
    def dim(self) -> int:
        return int(self.x.shape[1])

    @property
    def n(self) -> int:
        return int(self.x.shape[0])

    @property
    def n_walls(self) -> int:
        return int(self.wall_s.shape[0])

    @property
    def box_lengths(self) -> NDArray[np.float64]:
        return self.box_hi - self.box_lo

    @property
    def lees_edwards(self) -> bool:
        return self.shear_rate != 0.0

    def wall_points(self) -> NDArray[np.float64]:
        """Current points ``p0 + s n`` of the walls (n_w, d)."""
        return self.wall_point0 + self.wall_s[:, None] * self.wall_normal

    def kinetic_energy(self) -> float:
        """Translational plus rotational kinetic energy of the particles."""
        return float(0.5 * np.sum(self.mass[:, None] * self.v**2) + 0.5 * np.sum(self.inertia[:, None] * self.w**2))

    def momentum(self) -> NDArray[np.float64]:
        """Total linear momentum of the particles."""
        return np.sum(self.mass[:, None] * self.v, axis=0)

    def check_finite(self) -> None:
        """Raise FloatingPointError naming the first particle or wall whose position, velocity or spin is NaN or inf.

        A run that blew up (a time step too large for the stiffness, an extreme
        velocity or load) would otherwise go on with NaN, or hand infinite
        coordinates to the cell list.
        """
        for name, what in (("x", "position"), ("v", "velocity"), ("w", "spin"), ("wall_s", "wall coordinate"),
                           ("wall_v", "wall velocity")):
            arr = getattr(self, name)
            if np.isfinite(np.sum(arr)):  # one pass: a NaN or inf entry makes the sum NaN or inf
                continue
            finite = np.isfinite(arr)
            bad = np.flatnonzero(~(finite.all(axis=1) if arr.ndim == 2 else finite))
            if bad.size:
                k = int(bad[0])
                owner = f"wall {self.wall_names[k]!r}" if name.startswith("wall") else f"particle {k}"
                raise FloatingPointError(
                    f"MD state at step {self.step}: the {what} of {owner} is {arr[k].tolist()} ({bad.size} of "
                    f"{arr.shape[0]} not finite); the run blew up: lower the "
                    "time step, or look for an extreme velocity, load or stiffness")


_SCALARS = ("dt", "integrator", "skin", "kernel", "threads", "cyl_radius", "shear_rate", "le_offset", "le_ref", "time",
            "step", "n_rebuilds", "phase", "phase_step", "cd_theta", "cd_method", "cd_tol", "cd_max_iter",
            "cd_e_n")
_SPECIAL = ("law_pp", "law_pw", "wall_names", "meta", "gear_x", "gear_phi", "gear_wall", "cd_last") + _SCALARS


def save_checkpoint(state: MDState, path: str | os.PathLike[str]) -> Path:
    """Write ``state`` to ``path`` (.npz) atomically and return the path.

    The file holds every array of the state, the scalars and a JSON header
    (laws, wall names, meta, version).
    """
    out = Path(path)
    arrays: dict[str, Any] = {}
    for f in fields(state):
        if f.name not in _SPECIAL:
            arrays[f.name] = getattr(state, f.name)
    for name in ("gear_x", "gear_phi", "gear_wall"):
        val = getattr(state, name)
        if val is not None:
            arrays[name] = val
    header = {
        "version": CHECKPOINT_VERSION,
        "law_pp": state.law_pp.to_dict(),
        "law_pw": state.law_pw.to_dict(),
        "wall_names": list(state.wall_names),
        "meta": state.meta,
        "scalars": {k: getattr(state, k) for k in _SCALARS},
    }
    arrays["header"] = np.array(json.dumps(header))
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out, lambda fh: np.savez(fh, **arrays), binary=True)
    return out


def load_checkpoint(path: str | os.PathLike[str]) -> MDState:
    """Read a checkpoint written by :func:`save_checkpoint`.

    Raises
    ------
    FormatError
        If the file is not an MD checkpoint or has another version.
    """
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise FormatError(f"checkpoint {path}: cannot be read as .npz ({exc})") from exc
    with data:
        if "header" not in data.files:
            raise FormatError(f"checkpoint {path}: no 'header' entry; not an MD checkpoint")
        header = json.loads(str(data["header"]))
        if header.get("version") != CHECKPOINT_VERSION:
            raise FormatError(
                f"checkpoint {path}: version {header.get('version')!r}, expected {CHECKPOINT_VERSION}"
            )
        kw: dict[str, Any] = {name: data[name] for name in data.files if name != "header"}
    kw["periodic"] = kw["periodic"].astype(bool)
    kw["law_pp"] = ContactLaw(**header["law_pp"])
    kw["law_pw"] = ContactLaw(**header["law_pw"])
    kw["wall_names"] = list(header["wall_names"])
    kw["meta"] = header["meta"]
    kw.update(header["scalars"])
    return MDState(**kw)
