"""How far a network's forces are from static equilibrium.

DEM and CD codes export relaxed packings whose forces are near-static, not
exactly static. :func:`static_imbalance` measures the per-body equilibrium
residual of the forces a network carries, in the units of docs/design.md section 2:
per body ``max(|f|, |tau| / R) / <N>``, with ``f`` and ``tau`` the net force and
torque (contact forces plus external loads) and ``<N>`` the mean normal force
over the force-carrying contacts. :func:`nearest_admissible` gives the
distance from the forces to the closest admissible ones (static and inside
the cones), using :func:`contactopt.solve_static`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..assembly import body_residuals, dof_map
from ..errors import NetworkError
from ..network import ContactNetwork

__all__ = ["Imbalance", "static_imbalance", "nearest_admissible"]


@dataclass(frozen=True)
class Imbalance:
    """Per-body equilibrium residual of a set of contact forces.

    Attributes
    ----------
    per_body : (n_bodies,) float
        ``max(|f|, |tau|/R) / <N>`` of each body (particles, then boundary
        bodies); 0 for bodies with no free DOF (fixed walls).
    cell : float
        Residual of the periodic cell's stress rows, ``V |sigma - sigma_0| / L``
        per component, over ``<N>`` (0 without a stress-controlled cell).
    mean_normal_force : float
        ``<N>``, over contacts with ``r_n > 0``.
    friction : bool
        Whether torques and tangential forces were included.
    worst : list of (str, float)
        The five bodies with the largest residual, by name.
    """

    per_body: NDArray[np.float64]
    cell: float
    mean_normal_force: float
    friction: bool
    worst: list[tuple[str, float]] = field(default_factory=list)

    @property
    def max(self) -> float:
        """Largest per-body residual (cell rows included)."""
        return float(max(self.per_body.max(initial=0.0), self.cell))

    @property
    def median(self) -> float:
        """Median per-particle residual."""
        return float(np.median(self.per_body)) if self.per_body.size else 0.0

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready summary (no per-body array)."""
        return {"max": self.max, "median": self.median, "cell": self.cell,
                "mean_normal_force": self.mean_normal_force, "friction": self.friction,
                "worst": [[name, value] for name, value in self.worst]}


def static_imbalance(network: ContactNetwork, r: ArrayLike | None = None, friction: bool | None = None) -> Imbalance:
    """Per-body equilibrium residual of the forces ``r`` (default: the network's).

    Parameters
    ----------
    network : ContactNetwork
    r : (n_c, m) array_like, optional
        Local reactions; default ``network.forces``.
    friction : bool, optional
        Include tangential forces and torques; default True when ``r`` has a
        nonzero tangential component.

    Returns
    -------
    Imbalance

    Notes
    -----
    With ``H`` and ``F`` of :func:`contactopt.equilibrium_matrix` /
    :func:`contactopt.load_vector`, the residual is ``g = H r + F``; each DOF
    is divided by its scale (1 for forces, R for torques) and each body keeps
    the largest absolute value over its DOFs, divided by

    .. math:: \\langle N \\rangle = \\frac{1}{|A|} \\sum_{a \\in A} r_{a,n},
              \\quad A = \\{a : r_{a,n} > 0\\}.
    """
    rr = network.forces if r is None else np.asarray(r, dtype=float)
    if rr is None:
        raise NetworkError("static_imbalance: the network carries no forces; pass r")
    rr = rr.reshape(network.n_contacts, -1)
    fr = bool(np.any(rr[:, 1:] != 0)) if friction is None else friction
    g = np.abs(body_residuals(network, rr, friction=fr))
    dofs = dof_map(network, fr)
    positive = rr[:, 0] > 0
    mean_n = float(rr[positive, 0].mean()) if np.any(positive) else 1.0
    per_body = np.zeros(network.n_bodies)
    on_body = dofs.body >= 0
    np.maximum.at(per_body, dofs.body[on_body], g[on_body])
    per_body /= mean_n
    cell = float(g[~on_body].max(initial=0.0)) / mean_n
    order = np.argsort(per_body)[::-1][:5]
    worst = [(network.body_name(int(b)), float(per_body[b])) for b in order if per_body[b] > 0]
    return Imbalance(per_body=per_body, cell=cell, mean_normal_force=mean_n, friction=fr, worst=worst)


def nearest_admissible(network: ContactNetwork, friction: bool = True, method: str | None = None,
                       tol: float = 1e-6) -> dict[str, Any]:
    """Distance from the network's forces to the nearest admissible forces.

    Solves ``min 1/2 ||r - r_file||^2`` subject to ``H r + F = 0`` and ``r`` in
    the cones (:func:`contactopt.solve_static`, formulation ``"nearest"``).

    Parameters
    ----------
    network : ContactNetwork
        Must carry forces (``r_file``).
    friction : bool
        Coulomb cones with the network's ``mu`` and torques (True), or normal
        forces only (False).
    method : str, optional
        Backend of :func:`contactopt.solve_static` (its default when None).
    tol : float
        Target equilibrium residual of the solve.

    Returns
    -------
    dict
        ``status`` (of the solve; ``"infeasible"`` when no admissible forces
        exist, the distance keys are then None), ``distance`` =
        ``||r* - r_file|| / ||r_file||``, ``max_normal_change`` =
        ``max_a |r*_n - r_file,n| / <N>``, ``equilibrium_residual`` of ``r*``,
        and ``r`` (the nearest admissible forces, (n_c, m), or None).
    """
    from ..static import solve_static

    if network.forces is None:
        raise NetworkError("nearest_admissible: the network carries no forces")
    res = solve_static(network, formulation="nearest", method=method, friction=friction, tol=tol)
    status = str(getattr(res.status, "value", res.status))
    ref = network.forces[:, : res.r.shape[1]]
    positive = ref[:, 0] > 0
    mean_n = float(ref[positive, 0].mean()) if np.any(positive) else 1.0
    if status != "solved":
        return {"status": status, "distance": None, "max_normal_change": None,
                "equilibrium_residual": float(res.equilibrium_residual()), "r": None}
    return {
        "status": status,
        "distance": float(np.linalg.norm(res.r - ref) / np.linalg.norm(ref)),
        "max_normal_change": float(np.abs(res.r[:, 0] - ref[:, 0]).max() / mean_n),
        "equilibrium_residual": float(res.equilibrium_residual()),
        "r": res.r,
    }
