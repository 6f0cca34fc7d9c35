"""Boundary bodies: planar walls and (3D) a cylinder, with per-DOF kinds.

A boundary body has ``d`` translational DOFs (walls do not rotate). Each DOF is

* ``"fixed"``  -- not an unknown, zero velocity;
* ``"driven"`` -- not an unknown in statics, imposed velocity in dynamics;
* ``"loaded"`` -- an unknown, carrying the imposed force ``load[k]``; it needs
  a finite ``mass`` for dynamics.

The wall normal points *into the domain*, i.e. from the wall towards the
particles it touches. A contact between a boundary body ``i`` and a particle
``j`` therefore has the normal of the wall (planar) or the inward radial
direction (cylinder), pointing from ``i`` to ``j`` as docs/design.md section 2 asks.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Literal, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .errors import NetworkError

__all__ = ["Wall", "Cylinder", "Boundary", "DOF_KINDS"]

DOF_KINDS = ("fixed", "driven", "loaded")
DofKind = Literal["fixed", "driven", "loaded"]


def _vector(value: ArrayLike, name: str, dim: int | None = None) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 1 or (dim is not None and arr.shape[0] != dim):
        want = f"({dim},)" if dim is not None else "(d,)"
        raise NetworkError(f"{name}: expected shape {want}, got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise NetworkError(f"{name}: contains NaN or inf: {arr.tolist()}")
    return arr


def _kinds(dofs: str | Sequence[str], dim: int, name: str) -> tuple[str, ...]:
    kinds = (dofs,) * dim if isinstance(dofs, str) else tuple(dofs)
    if len(kinds) != dim:
        raise NetworkError(f"{name}.dofs: expected {dim} DOF kinds, got {len(kinds)}: {kinds}")
    for k in kinds:
        if k not in DOF_KINDS:
            raise NetworkError(f"{name}.dofs: unknown DOF kind {k!r}; expected one of {DOF_KINDS}")
    return kinds


@dataclass(frozen=True, eq=False)
class _BoundaryBase:
    dofs: tuple[str, ...]
    load: NDArray[np.float64]
    velocity: NDArray[np.float64]
    mass: float
    name: str

    def _check_dofs(self, dim: int) -> None:
        object.__setattr__(self, "dofs", _kinds(self.dofs, dim, self.name))
        object.__setattr__(self, "load", _vector(self.load, f"{self.name}.load", dim))
        object.__setattr__(self, "velocity", _vector(self.velocity, f"{self.name}.velocity", dim))
        if "loaded" in self.dofs and not (np.isfinite(self.mass) and self.mass > 0):
            raise NetworkError(f"{self.name}: a loaded DOF needs a positive finite mass, got {self.mass}")
        for k, kind in enumerate(self.dofs):
            if kind != "loaded" and self.load[k] != 0.0:
                raise NetworkError(
                    f"{self.name}: load[{k}] = {self.load[k]} on a {kind} DOF; "
                    "only loaded DOFs carry an imposed force"
                )

    @property
    def dim(self) -> int:
        return len(self.dofs)

    @property
    def loaded_dofs(self) -> NDArray[np.int64]:
        """Indices of the translational components that are unknowns."""
        return np.array([k for k, kind in enumerate(self.dofs) if kind == "loaded"], dtype=np.int64)


@dataclass(frozen=True, eq=False)
class Wall(_BoundaryBase):
    """A rigid planar wall (a line in 2D, a plane in 3D).

    Parameters
    ----------
    point : (d,) array_like
        A point on the wall surface.
    normal : (d,) array_like
        Unit normal pointing into the domain.
    dofs : str or sequence of str
        Kind of each translational DOF (``"fixed"``, ``"driven"``, ``"loaded"``).
    load : (d,) array_like
        Imposed force on the loaded DOFs (zero elsewhere).
    velocity : (d,) array_like
        Imposed velocity on driven DOFs.
    mass : float
        Mass (needed when a DOF is loaded).
    name : str
        Label used in messages and files.
    """

    point: NDArray[np.float64] = field(default_factory=lambda: np.zeros(2))
    normal: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 1.0]))

    def __init__(
        self,
        point: ArrayLike,
        normal: ArrayLike,
        dofs: str | Sequence[str] = "fixed",
        load: ArrayLike | None = None,
        velocity: ArrayLike | None = None,
        mass: float = np.inf,
        name: str = "wall",
    ) -> None:
        p = _vector(point, f"{name}.point")
        n = _vector(normal, f"{name}.normal", p.shape[0])
        if p.shape[0] not in (2, 3):
            raise NetworkError(f"{name}.point: dimension must be 2 or 3, got {p.shape[0]}")
        norm = float(np.linalg.norm(n))
        if abs(norm - 1.0) > 1e-9:
            raise NetworkError(f"{name}.normal: must be a unit vector, |n| = {norm:.12g}")
        d = p.shape[0]
        object.__setattr__(self, "point", p)
        object.__setattr__(self, "normal", n)
        object.__setattr__(self, "dofs", dofs)
        object.__setattr__(self, "load", np.zeros(d) if load is None else load)
        object.__setattr__(self, "velocity", np.zeros(d) if velocity is None else velocity)
        object.__setattr__(self, "mass", float(mass))
        object.__setattr__(self, "name", name)
        self._check_dofs(d)

    def signed_distance(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance of points ``x`` (n, d) from the surface, positive inside."""
        return (x - self.point) @ self.normal

    def contact_normal(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Contact normals (wall -> particle) for particle centres ``x``."""
        return np.broadcast_to(self.normal, x.shape).copy()

    def to_dict(self) -> dict[str, object]:
        return {
            "type": "wall",
            "point": self.point.tolist(),
            "normal": self.normal.tolist(),
            "dofs": list(self.dofs),
            "load": self.load.tolist(),
            "velocity": self.velocity.tolist(),
            "mass": self.mass,
            "name": self.name,
        }


@dataclass(frozen=True, eq=False)
class Cylinder(_BoundaryBase):
    """A rigid cylindrical wall (3D only); particles are inside it.

    Parameters
    ----------
    point : (3,) array_like
        A point on the axis.
    axis : (3,) array_like
        Unit axis direction.
    radius : float
        Inner radius of the wall.
    dofs, load, velocity, mass, name
        As for :class:`Wall`.
    """

    point: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    axis: NDArray[np.float64] = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]))
    radius: float = 1.0

    def __init__(
        self,
        point: ArrayLike,
        axis: ArrayLike,
        radius: float,
        dofs: str | Sequence[str] = "fixed",
        load: ArrayLike | None = None,
        velocity: ArrayLike | None = None,
        mass: float = np.inf,
        name: str = "cylinder",
    ) -> None:
        p = _vector(point, f"{name}.point", 3)
        a = _vector(axis, f"{name}.axis", 3)
        if abs(float(np.linalg.norm(a)) - 1.0) > 1e-9:
            raise NetworkError(f"{name}.axis: must be a unit vector, |a| = {np.linalg.norm(a):.12g}")
        if not (np.isfinite(radius) and radius > 0):
            raise NetworkError(f"{name}.radius: must be positive and finite, got {radius}")
        object.__setattr__(self, "point", p)
        object.__setattr__(self, "axis", a)
        object.__setattr__(self, "radius", float(radius))
        object.__setattr__(self, "dofs", dofs)
        object.__setattr__(self, "load", np.zeros(3) if load is None else load)
        object.__setattr__(self, "velocity", np.zeros(3) if velocity is None else velocity)
        object.__setattr__(self, "mass", float(mass))
        object.__setattr__(self, "name", name)
        self._check_dofs(3)

    def _radial(self, x: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        rel = x - self.point
        radial = rel - np.outer(rel @ self.axis, self.axis)
        rho = np.linalg.norm(radial, axis=1)
        return radial, rho

    def signed_distance(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Distance of centres from the cylinder surface, positive inside."""
        return self.radius - self._radial(x)[1]

    def contact_normal(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Inward radial unit vectors (wall -> particle); undefined on the axis."""
        radial, rho = self._radial(x)
        if np.any(rho == 0):
            raise NetworkError(f"{self.name}: a particle centre lies on the axis; normal undefined")
        return -radial / rho[:, None]

    def to_dict(self) -> dict[str, object]:
        return {
            "type": "cylinder",
            "point": self.point.tolist(),
            "axis": self.axis.tolist(),
            "radius": self.radius,
            "dofs": list(self.dofs),
            "load": self.load.tolist(),
            "velocity": self.velocity.tolist(),
            "mass": self.mass,
            "name": self.name,
        }


Boundary = Union[Wall, Cylinder]


def boundary_from_dict(data: dict[str, object]) -> Boundary:
    """Rebuild a boundary body from :meth:`Wall.to_dict` / :meth:`Cylinder.to_dict`."""
    kind = data.get("type")
    common = dict(
        dofs=data["dofs"], load=data["load"], velocity=data["velocity"],
        mass=float(data["mass"]), name=str(data["name"]),  # type: ignore[arg-type]
    )
    if kind == "wall":
        return Wall(data["point"], data["normal"], **common)  # type: ignore[arg-type]
    if kind == "cylinder":
        return Cylinder(data["point"], data["axis"], float(data["radius"]), **common)  # type: ignore[arg-type]
    raise NetworkError(f"boundary body: unknown type {kind!r}; expected 'wall' or 'cylinder'")
