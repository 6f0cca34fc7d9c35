"""Status codes, the infeasibility certificate, and the self-checking result.

A result never trusts its backend: :meth:`StaticResult.equilibrium_residual`,
:meth:`StaticResult.cone_violation` and :meth:`StaticResult.complementarity_gap`
are recomputed from the problem's own H and F.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..network import ContactNetwork
from .problem import StaticProblem

__all__ = ["Status", "Mechanism", "StaticResult", "RawSolution"]


class Status(str, enum.Enum):
    """Outcome of a solve (one enum for every backend)."""

    SOLVED = "solved"
    INACCURATE = "inaccurate"
    MAX_ITER = "max_iter"
    INFEASIBLE = "infeasible"
    NUMERICAL_ERROR = "numerical_error"
    STOPPED = "stopped"

    def __str__(self) -> str:
        return self.value


@dataclass(eq=False)
class Mechanism:
    """Certificate that no static solution exists.

    A virtual velocity ``v`` on the DOFs of the problem (translations, angular
    velocities, loaded boundary DOFs, cell strain rates) with ``H^T v`` in the
    dual cone -- every contact opens, or slides admissibly -- and ``F . v > 0``:
    the loads do positive work along it. The NNLS residual ``v = H r* + F`` is
    one (docs/design.md section 3).

    Attributes
    ----------
    v : (n_dof,) ndarray
        The virtual velocity, scaled so that its largest translation is 1.
    work : float
        Power of the loads ``F . v`` (N times the unit of v), > 0.
    dual_violation : float
        Largest dual-cone violation of ``H^T v`` relative to ``max |H^T v|``
        (0 for an exact certificate). For any admissible r the certificate
        gives ``v . (H r + F) >= F.v - dual_violation * max|H^T v| * ||r||_1``.
    moving : ndarray of int
        Bodies (particles, then boundaries) that move by more than
        ``MOVING_TOL`` times the largest motion (rotations counted as ``|w| R``).
    n_particles : int
        Number of particles of the network (to tell particles from boundaries).
    """

    v: NDArray[np.float64]
    work: float
    dual_violation: float
    moving: NDArray[np.int64]
    n_particles: int

    MOVING_TOL = 1e-3

    @property
    def moving_particles(self) -> NDArray[np.int64]:
        """The particles among :attr:`moving`."""
        return self.moving[self.moving < self.n_particles]

    def __str__(self) -> str:
        return (
            f"mechanism: {self.moving_particles.size} moving particles "
            f"({self.moving.size - self.moving_particles.size} boundary bodies), load power F.v = "
            f"{self.work:.4g} > 0, dual-cone violation {self.dual_violation:.2e}"
        )


@dataclass(eq=False)
class RawSolution:
    """What a backend hands back, in scaled units, before contactopt checks it.

    ``r`` is (n_c*m,) scaled reactions; ``status`` the backend's own verdict
    mapped onto :class:`Status`; ``info`` backend extras (step sizes,
    histories, objective values).
    """

    r: NDArray[np.float64]
    status: Status
    message: str
    iterations: int
    info: dict[str, Any] = field(default_factory=dict)


@dataclass(eq=False)
class StaticResult:
    """Contact forces of a static problem, with self-checks.

    Attributes
    ----------
    r : (n_c, m) ndarray
        Local reactions in newtons, normal first, in the network's contact order
        (wall contacts included); ``m = 1`` frictionless, ``d`` frictional.
    status : Status
    message : str
    method, formulation : str
    iterations : int
    build_time, solve_time : float
        Seconds to build the problem (H, F, scaling) and to solve it.
    problem : StaticProblem
    mechanism : Mechanism or None
        When ``status`` is infeasible, the certificate.
    tol : float
        The requested tolerance on :meth:`equilibrium_residual`.
    info : dict
        Backend extras (e.g. the transfer relaxation's last step size).
    r_source : str
        The solver that produced :attr:`r`: ``method`` itself, or
        ``"clarabel_nnls"`` when the method's forces were replaced by the
        certificate search's tight Clarabel NNLS minimiser (an infeasible
        constrained formulation: the best-effort forces).
    """

    r: NDArray[np.float64]
    status: Status
    message: str
    method: str
    formulation: str
    iterations: int
    build_time: float
    solve_time: float
    problem: StaticProblem
    tol: float
    mechanism: Mechanism | None = None
    info: dict[str, Any] = field(default_factory=dict)
    r_source: str = ""

    def __post_init__(self) -> None:
        if not self.r_source:
            self.r_source = self.method

    @property
    def friction(self) -> bool:
        """Whether the solve used Coulomb cones."""
        return self.problem.friction

    @property
    def friction_source(self) -> str | None:
        """Where the friction coefficients came from (None when frictionless)."""
        return self.problem.friction_source

    @property
    def r_scaled(self) -> NDArray[np.float64]:
        return self.r.ravel() / self.problem.f_ref

    @property
    def normal(self) -> NDArray[np.float64]:
        """Normal forces (n_c,) in newtons."""
        return self.r[:, 0]

    @property
    def tangential(self) -> NDArray[np.float64] | None:
        """Tangential forces (n_c, d-1), or None for a frictionless solve."""
        return self.r[:, 1:] if self.r.shape[1] > 1 else None

    @property
    def success(self) -> bool:
        return self.status is Status.SOLVED

    @property
    def mean_normal(self) -> float:
        """<N> in newtons (mean over contacts with r_n > 0)."""
        return self.problem.mean_normal(self.r_scaled) * self.problem.f_ref

    def equilibrium_residual(self, relative: bool = True) -> float:
        """Max over bodies of ``max(|f|, |tau|/R)`` of ``H r + F``; divided by <N>
        when ``relative`` (default), else in newtons."""
        res = self.problem.equilibrium_residual(self.r_scaled, relative)
        return res if relative else res * self.problem.f_ref

    def residual_norm(self) -> float:
        """Euclidean norm ||D (H r + F)|| in newtons (D: rotation rows / R)."""
        return float(np.linalg.norm(self.problem.residual(self.r_scaled))) * self.problem.f_ref

    def cone_violation(self) -> float:
        """Max over contacts of max(0, -r_n, ||r_t|| - mu r_n) / <N>."""
        return self.problem.cone_violation(self.r_scaled)

    def complementarity_gap(self) -> float | None:
        """NNLS complementarity gap ``|r . g| / ||F||^2`` with ``g = H^T (H r + F)``.

        The NNLS optimality conditions are ``r in K``, ``g in K*`` and ``r . g =
        0`` (:meth:`cone_violation` checks the first; the gap the last; it is 0
        both at a static solution and at the optimum of an infeasible problem).
        Scaled units, so the gap is dimensionless. None for the other
        formulations, whose solutions satisfy ``H r + F = 0`` and are judged by
        :meth:`equilibrium_residual`.
        """
        if self.formulation != "nnls":
            return None
        r = self.r_scaled
        g = self.problem.H.T @ self.problem.residual(r)
        f2 = float(self.problem.F @ self.problem.F)
        return abs(float(r @ g)) / f2 if f2 > 0 else abs(float(r @ g))

    def network(self) -> ContactNetwork:
        """The problem's network carrying these forces."""
        net = self.problem.network
        if net is None:
            raise ValueError("this result's problem was built without a network")
        return net.with_forces(self.r)

    def summary(self) -> dict[str, Any]:
        """Plain-dict summary (JSON-serialisable)."""
        out: dict[str, Any] = {
            "status": self.status.value,
            "message": self.message,
            "method": self.method,
            "formulation": self.formulation,
            "r_source": self.r_source,
            "friction": self.problem.friction,
            "friction_source": self.problem.friction_source,
            "iterations": self.iterations,
            "build_time": self.build_time,
            "solve_time": self.solve_time,
            "tol": self.tol,
            "equilibrium_residual": self.equilibrium_residual(),
            "equilibrium_residual_abs": self.equilibrium_residual(relative=False),
            "residual_norm": self.residual_norm(),
            "cone_violation": self.cone_violation(),
            "complementarity_gap": self.complementarity_gap(),
            "mean_normal_force": self.mean_normal,
            "n_contacts": int(self.r.shape[0]),
        }
        if self.mechanism is not None:
            out["mechanism"] = {
                "work": self.mechanism.work,
                "dual_violation": self.mechanism.dual_violation,
                "moving_bodies": self.mechanism.moving.tolist(),
            }
        for k, v in self.info.items():
            if isinstance(v, (int, float, str, bool)) or v is None:
                out[f"info_{k}"] = v
        return out

    def __str__(self) -> str:
        fr = f"frictional, mu from {self.friction_source}" if self.friction else "frictionless"
        s = (
            f"{self.method}/{self.formulation} ({fr}): {self.status.value} after {self.iterations} iterations "
            f"({self.solve_time:.3g} s); residual {self.equilibrium_residual():.2e} <N>, "
            f"cone violation {self.cone_violation():.2e}"
        )
        if self.r_source != self.method:
            s += f"; forces from {self.r_source}"
        if self.mechanism is not None:
            s += f"; {self.mechanism}"
        return s
