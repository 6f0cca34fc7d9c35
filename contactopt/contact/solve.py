"""The front door for the per-step contact problem: :func:`solve_contact`.

Methods (docs/contact.md)
-------------------------
``"nsgs"`` (default)
    Non-smooth Gauss--Seidel with the exact one-contact Coulomb solution
    (:mod:`.nsgs`); every m.
``"clarabel"``
    Interior point on the Anitescu relaxation, iterated on ``s = mu ||u_t||``
    to the Coulomb law (option ``fixed_point``, default True) (:mod:`.clarabel_`); every m.
``"osqp"``
    ADMM on the same QPs for the frictionless LCP and the faceted 2D cone (:mod:`.osqp_`); not 3D.
``"lemke"``
    Complementary pivoting, frictionless LCPs of at most 500 unknowns (:mod:`.lemke`).
``"newton"``
    Semismooth Newton on the Alart--Curnier function of all contacts (sparse
    LU, line search) inside a proximal-point loop (:mod:`.newton`); every m,
    singular W included.

Status
------
``solved`` only when contactopt's own Siconos-scaled error of the
formulation solved (:attr:`ContactResult.formulation_solved`: ``"lcp"``,
``"coulomb"``, or ``"anitescu"`` for the pure relaxation) is <= ``tol``;
a backend that claims success above it gives ``inaccurate``; otherwise the
method's ``max_iter``, ``infeasible`` (Lemke's ray) or ``numerical_error``.
``infeasible`` is kept even when the scaled error is small: the impulses of
an infeasible problem grow without bound along the ray, and the Siconos
scaling ``max(||q||, ||r||, ||u||)`` grows with them (a 27-unknown
integer LCP: Lemke's last basis had ``max r = 1.5e13`` and scaled error
2.6e-12).
"""

from __future__ import annotations

import importlib
import time
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from ..errors import OptionError
from .problem import ContactProblem
from .result import ContactResult

__all__ = ["solve_contact", "METHODS"]

METHODS: dict[str, str] = {
    "nsgs": "contactopt.contact.nsgs",
    "clarabel": "contactopt.contact.clarabel_",
    "osqp": "contactopt.contact.osqp_",
    "lemke": "contactopt.contact.lemke",
    "newton": "contactopt.contact.newton",
}
"""Method name -> backend module, which defines ``OPTIONS`` (valid keys with
one-line descriptions), ``unsupported(problem) -> str | None`` and
``solve(problem, tol, max_iter, warm_start, options) -> RawSolution`` whose
``info["formulation"]`` names the formulation solved."""


def _backend(method: str) -> Any:
    if method not in METHODS:
        raise OptionError(f"solve_contact: unknown method {method!r}; available: {', '.join(METHODS)}")
    return importlib.import_module(METHODS[method])


def solve_contact(
    problem: ContactProblem,
    method: str = "nsgs",
    tol: float = 1e-8,
    max_iter: int | None = None,
    warm_start: ArrayLike | None = None,
    options: dict[str, Any] | None = None,
) -> ContactResult:
    """Impulses of the contact problem ``u = W r + q`` under Coulomb's law (or the frictionless LCP).

    Parameters
    ----------
    problem : ContactProblem
        ``m = 1`` frictionless: ``0 <= r perp W r + q >= 0``; ``m = 2, 3``:
        ``r in K_mu``, ``u~ = u + mu ||u_t|| e_n in K_mu*``, ``r . u~ = 0``.
    method : str
        One of :data:`METHODS` (module docstring); default ``"nsgs"``.
    tol : float
        Target of contactopt's Siconos-scaled natural-map error
        ``||F|| / max(||q||, ||r||, ||u||)``.
    max_iter : int, optional
        Sweeps (nsgs), pivots (lemke), convex solves of the fixed point
        (clarabel, osqp), Newton steps (newton); method default when None.
    warm_start : (n,) array_like, optional
        Initial impulses (nsgs, osqp, newton; ignored by clarabel and lemke).
    options : dict, optional
        Method settings; unknown keys raise an error listing the valid ones.

    Returns
    -------
    ContactResult
        ``.r``, ``.u = W r + q``, ``.status``, ``.error_siconos``,
        ``.error_fclib`` (recomputed), ``.formulation_solved``, times.

    Raises
    ------
    OptionError
        Unknown method or option, a non-positive ``tol``, a warm start of the
        wrong size, or a method that cannot solve the problem (the message
        says which can).

    Examples
    --------
    >>> import scipy.sparse as sp
    >>> p = ContactProblem(W=sp.csr_matrix([[2.0]]), q=[-1.0], mu=0.0, m=1)
    >>> res = solve_contact(p, method="lemke")
    >>> res.status.value, float(res.r[0])
    ('solved', 0.5)
    """
    if not isinstance(problem, ContactProblem):
        raise OptionError(f"solve_contact: problem must be a ContactProblem, got {type(problem).__name__}")
    if not (np.isfinite(tol) and tol > 0):
        raise OptionError(f"solve_contact: tol must be a positive number, got {tol}")
    backend = _backend(method)
    opts = dict(options or {})
    unknown = sorted(set(opts) - set(backend.OPTIONS))
    if unknown:
        valid = ", ".join(sorted(backend.OPTIONS)) or "none"
        raise OptionError(f"solve_contact: unknown option(s) {unknown} for method {method!r}; valid: {valid}")
    reason = backend.unsupported(problem)
    if reason is not None:
        able = [k for k in METHODS if _backend(k).unsupported(problem) is None]
        raise OptionError(f"solve_contact: method {method!r} cannot solve this problem: {reason}; "
                          f"methods that can: {', '.join(able)}")
    ws = None
    if warm_start is not None:
        ws = np.asarray(warm_start, dtype=float).ravel()
        if ws.size != problem.n or not np.all(np.isfinite(ws)):
            raise OptionError(f"solve_contact: warm_start must be {problem.n} finite numbers, got {ws.size}")
    t0 = time.perf_counter()
    if method in ("nsgs", "newton"):  # compile (or load) the kernels outside the solve time
        from ._kernels import kernels

        kernels(str(opts.get("backend", "auto")))
    setup = time.perf_counter() - t0
    t1 = time.perf_counter()
    raw = backend.solve(problem, tol, max_iter, ws, opts)
    solve_time = time.perf_counter() - t1
    info = dict(raw.info)
    formulation = str(info.pop("formulation"))
    return ContactResult.build(problem, raw.r, raw.status, raw.message, method, formulation, raw.iterations,
                               setup, solve_time, tol, info)
