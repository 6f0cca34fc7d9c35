"""Boundaries of an MD run: planar walls (fixed, driven, loaded), a fixed
cylinder (3D), the box with its periodic directions, Lees--Edwards shear and
gravity.

A planar wall is ``(x - p) . n >= 0`` with ``n`` its unit inward normal; it
moves along ``n`` only (coordinate ``s``, ``p = p0 + s n``). A loaded wall
carries a constant force ``load`` along ``n`` (positive pushes into the
domain), has a mass and a drag coefficient (module docstring of
:mod:`contactopt.md.state`). Lees--Edwards boundaries make the box periodic
in axes 0 and 1 with the images across axis 1 moving at ``gamma_dot L_1``
along axis 0 (simple shear ``v_0 = gamma_dot x_1``).

:func:`to_boundaries` turns the walls into :class:`contactopt.Wall` /
:class:`contactopt.Cylinder` bodies for the exported network: the DOF along a
wall's normal axis gets the wall's kind, the others are fixed.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..bodies import Boundary, Cylinder, Wall
from ..errors import NetworkError, OptionError
from .state import WALL_KINDS, MDState

__all__ = ["PlaneWall", "CylinderWall", "box_walls", "install_walls", "set_wall", "wall_index", "to_boundaries"]


@dataclass(frozen=True)
class PlaneWall:
    """A planar wall of an MD run.

    Parameters
    ----------
    point : (d,) array_like
        A point of the wall surface at ``s = 0``.
    normal : (d,) array_like
        Unit inward normal.
    kind : {"fixed", "driven", "loaded"}
    velocity : float
        Imposed ``ds/dt`` of a driven wall (positive moves into the domain).
    load : float
        Constant force along ``normal`` on a loaded wall (positive pushes inwards).
    mass : float
        Mass of a loaded wall (> 0 and finite).
    drag : float
        Drag coefficient of a loaded wall [N s/m] (0 for none).
    name : str
    """

    point: tuple[float, ...]
    normal: tuple[float, ...]
    kind: str = "fixed"
    velocity: float = 0.0
    load: float = 0.0
    mass: float = math.inf
    drag: float = 0.0
    name: str = "wall"

    def __post_init__(self) -> None:
        if self.kind not in WALL_KINDS:
            raise OptionError(f"{self.name}.kind: unknown wall kind {self.kind!r}; expected one of {WALL_KINDS}")
        nrm = np.asarray(self.normal, dtype=float)
        if abs(float(np.linalg.norm(nrm)) - 1.0) > 1e-9:
            raise NetworkError(f"{self.name}.normal: must be a unit vector, got {list(self.normal)}")
        if self.kind == "loaded" and not (math.isfinite(self.mass) and self.mass > 0):
            raise NetworkError(f"{self.name}: a loaded wall needs a positive finite mass, got {self.mass}")


@dataclass(frozen=True)
class CylinderWall:
    """A fixed cylindrical wall (3D), particles inside: axis through ``point`` along ``axis``, inner ``radius``."""

    point: tuple[float, float, float]
    axis: tuple[float, float, float]
    radius: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise NetworkError(f"cylinder.radius: must be positive and finite, got {self.radius}")
        if abs(float(np.linalg.norm(self.axis)) - 1.0) > 1e-9:
            raise NetworkError(f"cylinder.axis: must be a unit vector, got {list(self.axis)}")


def box_walls(lo: ArrayLike, hi: ArrayLike, periodic: ArrayLike | None = None) -> list[PlaneWall]:
    """Fixed walls on both faces of every non-periodic axis of the box ``[lo, hi]``.

    Names: ``"x-"``, ``"x+"``, ``"y-"``, ``"y+"``, ``"z-"``, ``"z+"`` (axis and side).
    """
    lo_a, hi_a = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
    d = lo_a.shape[0]
    per = np.zeros(d, dtype=bool) if periodic is None else np.asarray(periodic, dtype=bool)
    walls = []
    for a in range(d):
        if per[a]:
            continue
        e = np.zeros(d)
        e[a] = 1.0
        p_lo = np.where(np.arange(d) == a, lo_a, 0.5 * (lo_a + hi_a))
        p_hi = np.where(np.arange(d) == a, hi_a, 0.5 * (lo_a + hi_a))
        walls.append(PlaneWall(tuple(p_lo), tuple(e), name=f"{'xyz'[a]}-"))
        walls.append(PlaneWall(tuple(p_hi), tuple(-e), name=f"{'xyz'[a]}+"))
    return walls


def install_walls(state: MDState, walls: Sequence[PlaneWall], cylinder: CylinderWall | None = None) -> None:
    """Put ``walls`` (and the cylinder) into ``state``, replacing any it had."""
    d = state.dim
    for w in walls:
        if len(w.point) != d or len(w.normal) != d:
            raise NetworkError(f"{w.name}: point and normal must have {d} components")
    nw = len(walls)
    state.wall_normal = np.array([w.normal for w in walls], dtype=float).reshape(nw, d)
    state.wall_point0 = np.array([w.point for w in walls], dtype=float).reshape(nw, d)
    state.wall_s = np.zeros(nw)
    state.wall_v = np.array([w.velocity if w.kind == "driven" else 0.0 for w in walls], dtype=float)
    state.wall_force = np.zeros(nw)
    state.wall_kind = np.array([WALL_KINDS.index(w.kind) for w in walls], dtype=np.int64)
    state.wall_drive_v = np.array([w.velocity for w in walls], dtype=float)
    state.wall_load = np.array([w.load for w in walls], dtype=float)
    state.wall_mass = np.array([w.mass for w in walls], dtype=float)
    state.wall_drag = np.array([w.drag for w in walls], dtype=float)
    state.wall_names = [w.name for w in walls]
    if cylinder is not None:
        if d != 3:
            raise NetworkError("cylinder: only in 3D")
        state.cyl_point = np.asarray(cylinder.point, dtype=float)
        state.cyl_axis = np.asarray(cylinder.axis, dtype=float)
        state.cyl_radius = float(cylinder.radius)
    else:
        state.cyl_radius = 0.0


def wall_index(state: MDState, name: str) -> int:
    """Index of the wall called ``name``."""
    if name not in state.wall_names:
        raise OptionError(f"wall: no wall named {name!r}; walls are {state.wall_names}")
    return state.wall_names.index(name)


def set_wall(
    state: MDState,
    name: str,
    kind: str,
    velocity: float | None = None,
    load: float | None = None,
    mass: float | None = None,
    drag: float | None = None,
) -> None:
    """Change the kind (and driving velocity, load, mass, drag) of a wall during a run."""
    k = wall_index(state, name)
    if kind not in WALL_KINDS:
        raise OptionError(f"{name}.kind: unknown wall kind {kind!r}; expected one of {WALL_KINDS}")
    state.wall_kind[k] = WALL_KINDS.index(kind)
    if velocity is not None:
        state.wall_drive_v[k] = velocity
    if load is not None:
        state.wall_load[k] = load
    if mass is not None:
        state.wall_mass[k] = mass
    if drag is not None:
        state.wall_drag[k] = drag
    if kind == "loaded" and not (math.isfinite(state.wall_mass[k]) and state.wall_mass[k] > 0):
        raise NetworkError(f"{name}: a loaded wall needs a positive finite mass, got {state.wall_mass[k]}")
    if kind == "fixed":
        state.wall_v[k] = 0.0
    elif kind == "driven":
        state.wall_v[k] = state.wall_drive_v[k]


def _axis_of(normal: NDArray[np.float64], name: str) -> int:
    a = int(np.argmax(np.abs(normal)))
    if abs(abs(normal[a]) - 1.0) > 1e-12:
        raise NetworkError(f"{name}: a moving wall must be normal to a coordinate axis to export its DOF, "
                           f"normal is {normal.tolist()}")
    return a


def to_boundaries(state: MDState, hold_as_loaded: Sequence[str] = ()) -> list[Boundary]:
    """Boundary bodies for the exported network (walls in order, then the cylinder).

    Parameters
    ----------
    state : MDState
    hold_as_loaded : sequence of str
        Names of walls to export as *loaded* by the force the particles exert
        on them now (``load = -wall_force n``), whatever their kind in the run:
        their static reaction is then part of the loads, which bounds the set
        of admissible static forces.
    """
    out: list[Boundary] = []
    d = state.dim
    for k, name in enumerate(state.wall_names):
        n = state.wall_normal[k]
        p = state.wall_point0[k] + state.wall_s[k] * n
        kind = WALL_KINDS[int(state.wall_kind[k])]
        mass = float(state.wall_mass[k]) if math.isfinite(state.wall_mass[k]) else 1.0
        if name in hold_as_loaded:
            kind, load_val = "loaded", -float(state.wall_force[k])
        else:
            load_val = float(state.wall_load[k])
        if kind == "fixed":
            out.append(Wall(p, n, dofs="fixed", name=name))
            continue
        a = _axis_of(n, name)
        dofs = ["fixed"] * d
        dofs[a] = kind
        if kind == "loaded":
            load = np.zeros(d)
            load[a] = load_val * n[a]
            out.append(Wall(p, n, dofs=dofs, load=load, mass=mass, name=name))
        else:
            vel = np.zeros(d)
            vel[a] = state.wall_drive_v[k] * n[a]
            out.append(Wall(p, n, dofs=dofs, velocity=vel, name=name))
    if state.cyl_radius > 0:
        out.append(Cylinder(state.cyl_point, state.cyl_axis, state.cyl_radius, name="cylinder"))
    return out
