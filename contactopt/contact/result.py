"""The self-checking result of :func:`contactopt.solve_contact`.

Every figure of a :class:`ContactResult` is recomputed from its problem:
``u = W r + q`` and both natural-map errors (:meth:`ContactProblem.error`),
never taken from the backend.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..static._kernels import project_cones
from ..static.result import Status
from .problem import ContactProblem

__all__ = ["ContactResult", "relaxation_error"]


def relaxation_error(problem: ContactProblem, r: NDArray[np.float64], u: NDArray[np.float64]) -> float:
    """Siconos-scaled natural-map error of the associated (Anitescu) law ``r in K, u in K*, r . u = 0``.

    ``||r - P_K(r - u)|| / max(||q||, ||r||, ||u||)``: the Coulomb error of
    :meth:`ContactProblem.error` with ``u`` in place of De Saxce's ``u~``.
    """
    R = r.reshape(problem.n_contacts, problem.m)
    F = R - project_cones(R - u.reshape(R.shape), problem.mu)
    den = max(float(np.linalg.norm(problem.q)), float(np.linalg.norm(r)), float(np.linalg.norm(u)))
    nf = float(np.linalg.norm(F))
    return nf / den if den > 0 else nf


@dataclass(eq=False)
class ContactResult:
    """Impulses of one contact problem, with the errors recomputed by contactopt.

    Attributes
    ----------
    r : (n,) ndarray
        Impulses, ``m`` per contact, normal first (the problem's layout).
    u : (n,) ndarray
        ``W r + q``, recomputed.
    status : Status
        ``solved`` only when the error of :attr:`formulation_solved` is <= ``tol``.
    message : str
    method : str
    formulation_solved : str
        ``"lcp"`` (frictionless), ``"coulomb"`` (De Saxce's law) or
        ``"anitescu"`` (the convex relaxation, a clarabel/osqp option).
    iterations : int
        Sweeps (nsgs), pivots (lemke) or convex solves (clarabel, osqp).
    setup_time, solve_time : float
        Seconds (kernel compilation and assembly; solving).
    tol : float
    error_siconos, error_fclib : float
        Coulomb (frictionless: LCP) natural-map error of ``r``, Siconos and FCLIB scalings.
    error_relaxation : float
        The same error for the associated law (equal to ``error_siconos``
        without friction); the target of ``anitescu`` solves.
    problem : ContactProblem
    info : dict
        Method extras (backend status, inner iterations, fixed-point history).
    """

    r: NDArray[np.float64]
    u: NDArray[np.float64]
    status: Status
    message: str
    method: str
    formulation_solved: str
    iterations: int
    setup_time: float
    solve_time: float
    tol: float
    error_siconos: float
    error_fclib: float
    error_relaxation: float
    problem: ContactProblem
    info: dict[str, Any] = field(default_factory=dict)

    @classmethod
    def build(cls, problem: ContactProblem, r: NDArray[np.float64], status: Status, message: str, method: str,
              formulation: str, iterations: int, setup_time: float, solve_time: float, tol: float,
              info: dict[str, Any]) -> ContactResult:
        """Check ``r`` against ``problem`` and settle the status (module docstring of :mod:`.solve`)."""
        rv = np.asarray(r, dtype=float).ravel()
        if rv.size != problem.n or not np.all(np.isfinite(rv)):
            rv = np.zeros(problem.n) if rv.size != problem.n else np.nan_to_num(rv, nan=0.0, posinf=0.0, neginf=0.0)
            status, message = Status.NUMERICAL_ERROR, f"{message}; the method returned non-finite impulses"
            errs = (np.inf, np.inf, np.inf)
            u = problem.velocity(rv)
        else:
            u = problem.velocity(rv)
            errs = (problem.error(rv, "siconos", u), problem.error(rv, "fclib", u), relaxation_error(problem, rv, u))
            target = errs[2] if formulation == "anitescu" else errs[0]
            # a proof of infeasibility (Lemke's ray) stands whatever the error: along an unbounded ray the
            # Siconos scaling max(||q||, ||r||, ||u||) grows with r and drives the scaled error to zero
            if status not in (Status.STOPPED, Status.INFEASIBLE):
                if target <= tol:
                    status = Status.SOLVED
                elif status is Status.SOLVED:
                    status = Status.INACCURATE
                    message = f"{message}; contactopt error {target:.2e} > tol {tol:g}"
        return cls(r=rv, u=u, status=status, message=message, method=method, formulation_solved=formulation,
                   iterations=iterations, setup_time=setup_time, solve_time=solve_time, tol=tol,
                   error_siconos=errs[0], error_fclib=errs[1], error_relaxation=errs[2], problem=problem, info=info)

    @property
    def success(self) -> bool:
        return self.status is Status.SOLVED

    def cone_violation(self) -> float:
        """Largest ``max(0, ||r_t|| - mu r_n, -r_n)`` (:meth:`ContactProblem.cone_violation`)."""
        return self.problem.cone_violation(self.r)

    def summary(self) -> dict[str, Any]:
        """Plain-dict summary (JSON-serialisable)."""
        out: dict[str, Any] = {
            "status": self.status.value, "message": self.message, "method": self.method,
            "formulation_solved": self.formulation_solved, "iterations": self.iterations,
            "setup_time": self.setup_time, "solve_time": self.solve_time, "tol": self.tol,
            "error_siconos": self.error_siconos, "error_fclib": self.error_fclib,
            "error_relaxation": self.error_relaxation, "cone_violation": self.cone_violation(),
            "n_contacts": self.problem.n_contacts, "m": self.problem.m,
        }
        for k, v in self.info.items():
            if isinstance(v, (int, float, str, bool)) or v is None:
                out[f"info_{k}"] = v
        return out

    def __str__(self) -> str:
        return (f"{self.method}/{self.formulation_solved}: {self.status.value} after {self.iterations} iterations "
                f"({self.solve_time:.3g} s); error {self.error_siconos:.2e} (Siconos), {self.error_fclib:.2e} (FCLIB)")
