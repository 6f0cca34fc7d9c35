"""Solver comparison over suites of problems: every method, every answer checked by contactopt.

A suite is a list of problems of two kinds:

* **static** problems (:func:`contactopt.solve_static`): a contact network
  with its loads, frictionless or frictional; every (method, formulation)
  pair of :data:`STATIC_PAIRS` is run;
* **contact** problems (:func:`contactopt.solve_contact`): one per-step
  problem ``u = W r + q`` of contact dynamics (an FCLIB file, or a
  Moreau--Jean step of a network); every method of
  :data:`contactopt.contact.METHODS` is run.

Named suites (:data:`SUITES`)
-----------------------------
``small``
    Quick (seconds; the tests and CI): three small generated static
    networks (2D frictionless Fig. 8 lattice, 2D and 3D frictional random
    networks), one small FCLIB file and two CD step problems.
``static``
    Generated networks of increasing size -- the Fig. 8 lattice (2D,
    frictionless), random networks (2D frictional, 3D frictionless, 3D
    frictional, loads consistent with known forces so that a static solution
    exists) -- and the DEM exports of ``tests/data`` (LAMMPS, LIGGGHTS, YADE,
    LMGC90; friction as each file says: all frictional).
``contact``
    The readable FCLIB files of ``tests/data/fclib`` and CD step problems of
    generated networks of increasing size (2D frictionless, 2D and 3D
    frictional).
``all``
    ``static`` then ``contact``.

Any other item is a file or folder: a network (any format
:func:`contactopt.read` reads; friction as the input says) becomes a static
problem, an FCLIB file a contact problem.

CD step problems are :meth:`contactopt.ContactProblem.from_network` of a
generated network at rest over a step ``dt`` = :data:`CD_DT` (``q = dt H^T
M^-1 F``: the first step under the load; the problem is homogeneous in
``dt``, which only scales ``r``).

What is checked
---------------
Every answer is judged by contactopt's own residuals, recomputed from the
returned forces, never by the backend's status:

* static: the largest per-body equilibrium residual over ``<N>``
  (:meth:`StaticResult.equilibrium_residual`) and the cone violation
  (:meth:`StaticResult.cone_violation`); ``residual`` is their maximum. A
  row is **solved** when ``residual <= tol``. On a problem with no static
  solution, a row is solved when it returned a mechanism (status
  ``infeasible``: contactopt verified the certificate) and no row reached
  equilibrium.
* contact: the Siconos-scaled natural-map error of the Coulomb law (or the
  LCP) (:meth:`ContactProblem.error`); solved when it is ``<= tol``.

Agreement with the reference
----------------------------
* static, at most :data:`BOUNDS_MAX_CONTACTS` contacts: the admissible set's
  per-contact bounds ``[lo, hi]`` of the normal forces
  (:func:`contactopt.force_bounds`, ``2 n_c`` LPs or SOCPs) are computed once;
  ``agreement = max_a max(0, lo_a - N_a, N_a - hi_a) / <N>`` (0: inside the
  bounds; ``agreement_measure`` ``"bounds"``).
* static, larger: the distance to the reference (the solved row of least
  residual) modulo self-stresses: ``d = r - r_ref`` projected on the row
  space of H (``H^+ H d``, by LSQR; the self-stresses ``H x = 0`` are
  removed), ``max |.| / <N_ref>`` (``"self_stress"``).
* contact: ``||u - u_ref|| / max(||u_ref||, ||q||)`` with ``u_ref`` the
  velocity of the solved row of least error (``"u"``; ``u`` is unique, ``r``
  is not when W is singular).

Performance profile
-------------------
Dolan & Moré (Math. Program. 91, 201 (2002)): with ``t_pm`` the time of
method ``m`` on problem ``p`` (``inf`` when it did not solve it),
``rho_m(tau) = |{p : t_pm <= tau min_m' t_pm'}| / n_p``, over the ``n_p``
problems of one kind (a problem no method solved counts in ``n_p`` and for
no method). Times below :data:`TIME_FLOOR` are raised to it (timer
resolution), so that ratios stay finite.

Residual histories
------------------
The plot of residual versus iteration uses what the methods record:
``transfer``/``transfer_accel`` their residual at every check
(``info["history"]``), contact ``clarabel``/``osqp`` their Coulomb error
after each convex solve (``info["fixed_point_errors"]``), ``newton`` its
best error after each proximal iteration (``info["errors"]``), ``nsgs``
its error at the start, after its compiled plain sweeps and at every check
of its Anderson-accelerated phase (``info["history"]``).
The interior-point methods and the static OSQP, HiGHS, cvxpy and
scipy_nnls record none and are not in that plot.

Results
-------
:func:`run_suite` returns a :class:`SuiteRun`; :meth:`SuiteRun.to_json`
keys: ``suite`` (the items), ``tol`` (``static``, ``contact``), ``max_iter``
(per kind, the cap of each method; null: the method's own), ``complete`` (False when interrupted), ``problems``
(``name``, ``kind``, ``family``, ``source``, ``dim``, ``n_contacts``,
``m``, ``n_unknowns``, ``friction``, ``reference`` (the row label of the
reference, or null), ``agreement_measure``, ``history_plotted``), ``rows``
(``problem``, ``kind``, ``method`` (the label: ``transfer/nnls``, ``nsgs``),
``solver``, ``formulation`` (null for contact), ``status`` (contactopt's
status; ``unsupported`` when the method cannot take the problem),
``solved``, ``time`` (s, the solve), ``iterations``, ``residual`` (the
kind's measure above), ``cone_violation``, ``agreement``, ``error`` (why
the method could not run, else null), ``message``, ``history`` (null, or
``iteration`` and ``residual`` lists)), ``summary`` (per kind and method:
``problems``, ``solved``, ``time_solved`` (s, total over the solved),
``profile_at`` (rho at tau = 1, 2, 10)), ``profile`` (per kind: ``tau`` and
``rho`` per method).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .contact import ContactProblem, solve_contact
from .contact.solve import METHODS as CONTACT_METHODS
from .errors import ContactoptError, NetworkError, OptionError
from .io._files import atomic_write, strict_json
from .network import ContactNetwork
from .static import StaticProblem, solve_static
from .static.result import StaticResult, Status

__all__ = ["SUITES", "STATIC_PAIRS", "SuiteProblem", "SuiteRun", "suite_problems", "run_suite", "check_options",
           "performance_profile", "method_labels", "markdown", "write_outputs"]

STATIC_PAIRS: tuple[tuple[str, str], ...] = (
    ("transfer", "nnls"),
    ("transfer_accel", "nnls"),
    ("clarabel", "nnls"),
    ("osqp", "nnls"),
    ("scipy_nnls", "nnls"),
    ("highs", "feasibility"),
    ("clarabel", "feasibility"),
    ("clarabel", "min_norm"),
    ("osqp", "min_norm"),
    ("newton_amg", "min_norm"),
    ("cvxpy", "min_norm"),
)
"""The static (method, formulation) pairs compared (also ``contactopt compare FILE``'s)."""

CONTACT_ORDER: tuple[str, ...] = tuple(CONTACT_METHODS)
SUITES = ("small", "static", "contact", "all")
TOL = {"static": 1e-6, "contact": 1e-8}
"""Default suite tolerance per kind (those of :func:`solve_static` and ``benchmarks/cd_fclib.py``)."""
MAX_ITER: dict[str, dict[str, int]] = {"static": {"transfer": 20000, "transfer_accel": 20000},
                                       "contact": {"nsgs": 20000, "newton": 1000, "clarabel": 100, "osqp": 100}}
"""Iteration caps of the suite per kind and method (the others: the method's own): sweeps of the relaxations
and of NSGS, Newton steps, convex solves of the contact fixed point (``benchmarks/cd_fclib.py``'s caps)."""
BOUNDS_MAX_CONTACTS = 300
"""Largest static problem whose answers are checked against the force bounds (2 n_c LPs)."""
CD_DT = 1e-3
"""Time step (s) of the generated CD step problems."""
TIME_FLOOR = 1e-6
"""Least time (s) in the performance profile."""
PROFILE_AT = (1.0, 2.0, 10.0)

DATA = Path(__file__).resolve().parent.parent / "tests" / "data"
DEM_SAMPLES = ("lammps_2d_N500", "lammps_3d_N500", "liggghts_3d_N500", "liggghts_walls_3d", "yade_3d_N500",
               "yade_vtk_3d/vtk", "lmgc90_2d_N1000")
"""The DEM exports of ``tests/data`` with a static solution (the static benchmarks read the same list)."""
FCLIB_FILES = ("fclib_local_problem_test.hdf5", "LMGC_100_PR_PerioBox-i00361-60-03000.hdf5", "CubeH8.hdf5",
               "LMGC_GlobalFrictionContactProblem00046.hdf5", "Box_Stacks-i0122-82-5.hdf5")
"""The FCLIB files of ``tests/data/fclib`` contactopt reads (the rolling-friction chute it refuses)."""


# ------------------------------------------------------------------ problems
@dataclass(eq=False)
class SuiteProblem:
    """One problem of a suite.

    Attributes
    ----------
    name : str
    kind : {"static", "contact"}
    family : str
        What it is, for tables and plots (``"fig8 2D mu=0"``, ``"FCLIB"``, ...).
    source : str
        Generator call or file path.
    problem : StaticProblem or ContactProblem
    dim : int or None
        Space dimension (None for an FCLIB file: its m).
    """

    name: str
    kind: str
    family: str
    source: str
    problem: StaticProblem | ContactProblem
    dim: int | None

    @property
    def n_contacts(self) -> int:
        return int(self.problem.n_contacts)

    @property
    def m(self) -> int:
        return int(self.problem.m)

    @property
    def n_unknowns(self) -> int:
        """Size of the problem: contacts times unknowns per contact."""
        return self.n_contacts * self.m

    @property
    def friction(self) -> bool:
        return self.m > 1


def _static(name: str, family: str, source: str, net: ContactNetwork, friction: bool | None) -> SuiteProblem:
    from .assembly import load_vector

    fr = net.resolve_friction(friction, f"suite problem {name}")
    if net.n_contacts == 0:
        raise NetworkError(f"{source}: the network has no contacts, nothing to compare")
    if not np.any(load_vector(net, fr)):
        raise NetworkError(f"{source}: the network carries no load, every force would be zero")
    return SuiteProblem(name, "static", family, source, StaticProblem.from_network(net, fr), int(net.dim))


def _cd(name: str, family: str, source: str, net: ContactNetwork, friction: bool) -> SuiteProblem:
    return SuiteProblem(name, "contact", family, source, ContactProblem.from_network(net, CD_DT, friction),
                        int(net.dim))


def _generated(kind: str, fam: str, size: Any) -> SuiteProblem:
    """One generated problem: ``fam`` one of fig8, r2f (2D frictional), r3 (3D frictionless), r3f."""
    from .library import fig8_network, random_network

    if fam == "fig8":
        nx, ny = size
        net, fr, name, src = fig8_network(nx=nx, ny=ny), False, f"fig8_{nx}x{ny}", f"fig8_network(nx={nx}, ny={ny})"
        family = "fig8 2D mu=0"
    else:
        dim, fr = (2, True) if fam == "r2f" else (3, fam == "r3f")
        mu = 0.5 if fr else 0.0
        net = random_network(n=int(size), dim=dim, seed=0, mu=mu, load="consistent", friction_load=fr)
        name = f"random{dim}d_{'mu' if fr else 'mu0'}_n{net.n_particles}"
        src = f"random_network(n={size}, dim={dim}, seed=0, mu={mu:g}, load='consistent', friction_load={fr})"
        family = f"random {dim}D mu={mu:g}"
    if kind == "static":
        return _static(name, family, src, net, fr)
    return _cd("cd_" + name, "CD step " + family, f"ContactProblem.from_network({src}, dt={CD_DT:g})", net, fr)


SMALL = (("static", "fig8", (6, 5)), ("static", "r2f", 9), ("static", "r3f", 8),
         ("contact", "fig8", (6, 5)), ("contact", "r2f", 9))
STATIC_GENERATED = ([("static", "fig8", s) for s in ((10, 7), (20, 14), (40, 28), (80, 56))]
                    + [("static", "r2f", n) for n in (25, 100, 400, 1600)]
                    + [("static", "r3", n) for n in (27, 125, 512)]
                    + [("static", "r3f", n) for n in (27, 125, 512)])
CONTACT_GENERATED = ([("contact", "fig8", s) for s in ((10, 7), (20, 14), (40, 28))]
                     + [("contact", "r2f", n) for n in (25, 100, 400)]
                     + [("contact", "r3f", n) for n in (27, 125, 512)])


def _data(rel: str, suite: str) -> Path:
    path = DATA / rel
    if not path.exists():
        raise OptionError(f"suite {suite!r}: {path} is missing (the suite reads the repository's tests/data); "
                          "pass the files instead: contactopt compare --suite FILE...")
    return path


def _file(item: str) -> SuiteProblem:
    from .io import read

    path = Path(item)
    if not path.exists():
        raise FileNotFoundError(2, "no such file or folder (nor a suite name: "
                                f"{', '.join(SUITES)})", item)
    try:
        obj = read(path)
    except ContactoptError as exc:
        raise type(exc)(f"{item}: {exc}") from exc
    name = path.name if path.name not in ("vtk", "tables") else f"{path.parent.name}/{path.name}"
    if isinstance(obj, ContactProblem):
        return SuiteProblem(name, "contact", "FCLIB", str(path), obj, None)
    return _static(name, "DEM export" if path.is_dir() else "network file", str(path), obj, None)


def suite_problems(items: Sequence[str], progress: Callable[[str], None] | None = None) -> list[SuiteProblem]:
    """The problems of the suite names and files ``items``, in order (module docstring).

    Raises
    ------
    OptionError
        No items, or a suite whose data (tests/data) is missing.
    FileNotFoundError
        An item that is neither a suite name nor an existing path.
    FormatError, NetworkError
        A file that cannot be read, or a network without contacts or load.
    """
    if not items:
        raise OptionError(f"--suite: give a suite name ({', '.join(SUITES)}) or files")
    out: list[SuiteProblem] = []
    for item in items:
        specs: list[Any] = []
        if item == "small":
            specs = [("gen", s) for s in SMALL[:3]] + [("fclib", FCLIB_FILES[3])] + [("gen", s) for s in SMALL[3:]]
        elif item in ("static", "all"):
            specs = [("gen", s) for s in STATIC_GENERATED] + [("dem", s) for s in DEM_SAMPLES]
        if item in ("contact", "all"):
            specs += [("fclib", f) for f in FCLIB_FILES] + [("gen", s) for s in CONTACT_GENERATED]
        if item not in SUITES:
            specs = [("file", item)]
        for what, spec in specs:
            if what == "gen":
                p = _generated(*spec)
            elif what == "file":
                p = _file(spec)
            else:
                rel = spec if what == "dem" else f"fclib/{spec}"
                p = _file(str(_data(rel, item)))
                p.family = "DEM export" if what == "dem" else "FCLIB"
            names = {q.name for q in out}
            if p.name in names:  # the same file twice, or two files of one name: rows are keyed by name
                p.name = next(f"{p.name}#{j}" for j in range(2, len(out) + 2) if f"{p.name}#{j}" not in names)
            out.append(p)
            if progress is not None:
                progress(f"problem {len(out)}: {p.name} ({p.kind}, {p.family}, {p.n_contacts} contacts, m = {p.m})")
    return out


# ------------------------------------------------------------------ methods
def method_labels(kind: str) -> list[str]:
    """Row labels of the methods run on a problem of ``kind``: ``method/formulation`` (static), ``method``."""
    if kind == "static":
        return [f"{m}/{f}" for m, f in STATIC_PAIRS]
    return list(CONTACT_ORDER)


def _select(methods: Sequence[str] | None) -> set[str]:
    """The labels selected by ``methods`` (a method name selects all its formulations)."""
    every = method_labels("static") + method_labels("contact")
    if not methods:
        return set(every)
    chosen: set[str] = set()
    for item in methods:
        hits = [lab for lab in every if lab == item or lab.split("/")[0] == item]
        if not hits:
            raise OptionError(f"--methods: unknown method {item!r}; available: "
                              f"{', '.join(sorted({lab.split('/')[0] for lab in every}))} or a pair such as "
                              f"clarabel/min_norm ({', '.join(method_labels('static'))})")
        chosen.update(hits)
    return chosen


def check_options(methods: Sequence[str] | None, tol: float | None) -> set[str]:
    """The method labels ``methods`` selects (:func:`run_suite`); OptionError for an unknown one or a bad ``tol``."""
    if tol is not None and not (math.isfinite(tol) and tol > 0):
        raise OptionError(f"--tol must be a positive number, got {tol}")
    return _select(methods)


def _cap(method: str, kind: str, max_iter: int | None) -> int | None:
    return max_iter if max_iter is not None else MAX_ITER[kind].get(method)


# ------------------------------------------------------------------ one row
def _row(p: SuiteProblem, label: str) -> dict[str, Any]:
    method, _, form = label.partition("/")
    return {"problem": p.name, "kind": p.kind, "method": label, "solver": method, "formulation": form or None,
            "status": None, "solved": False, "time": None, "iterations": None, "residual": None,
            "cone_violation": None, "agreement": None, "error": None, "message": None, "history": None}


def _interrupted(status: Status) -> None:
    # the suite gives no callback: a stopped solve is one interrupted by Ctrl-C (the relaxation catches it)
    if status is Status.STOPPED:
        raise KeyboardInterrupt


def _run_static(p: SuiteProblem, label: str, tol: float, max_iter: int | None) -> tuple[dict[str, Any], Any]:
    row = _row(p, label)
    method, form = row["solver"], row["formulation"]
    assert isinstance(p.problem, StaticProblem)
    try:
        res = solve_static(p.problem, formulation=form, method=method, tol=tol, max_iter=_cap(method, "static",
                                                                                             max_iter))
    except (OptionError, ImportError) as exc:
        row.update(status="unsupported", error=" ".join(str(exc).split()))
        return row, None
    _interrupted(res.status)
    resid, cone = res.equilibrium_residual(), res.cone_violation()
    row.update(status=res.status.value, time=res.solve_time, iterations=int(res.iterations),
               residual=max(resid, cone), cone_violation=cone, message=res.message[:300],
               solved=bool(max(resid, cone) <= tol))
    hist = res.info.get("history")
    if isinstance(hist, dict) and len(hist.get("iteration", ())):
        row["history"] = {"iteration": [int(x) for x in hist["iteration"]],
                          "residual": [float(x) for x in hist["residual"]]}
    return row, res


def _run_contact(p: SuiteProblem, label: str, tol: float, max_iter: int | None) -> tuple[dict[str, Any], Any]:
    row = _row(p, label)
    prob = p.problem
    assert isinstance(prob, ContactProblem)
    try:
        res = solve_contact(prob, method=label, tol=tol, max_iter=_cap(label, "contact", max_iter))
    except (OptionError, ImportError) as exc:
        row.update(status="unsupported", error=" ".join(str(exc).split()))
        return row, None
    _interrupted(res.status)
    err = float(prob.error(res.r, "siconos")) if np.all(np.isfinite(res.r)) else math.inf
    row.update(status=res.status.value, time=res.solve_time, iterations=int(res.iterations), residual=err,
               cone_violation=float(prob.cone_violation(res.r)), message=res.message[:300], solved=bool(err <= tol))
    if isinstance(res.info.get("history"), dict):  # nsgs: sweep counts with their errors
        row["history"] = {"iteration": [int(x) for x in res.info["history"]["iteration"]],
                          "residual": [float(x) for x in res.info["history"]["residual"]]}
    key = {"clarabel": "fixed_point_errors", "osqp": "fixed_point_errors", "newton": "errors"}.get(label)
    hist = res.info.get(key) if key else None
    if hist:
        start = 0 if label == "newton" else 1  # newton's list starts with the error of the start
        row["history"] = {"iteration": list(range(start, start + len(hist))), "residual": [float(x) for x in hist]}
    return row, res


# ------------------------------------------------------------------ agreement
def _self_stress_distance(prob: StaticProblem, r: NDArray[np.float64], ref: NDArray[np.float64]) -> float:
    """``max |H^+ H (r - ref)| / <N_ref>`` in scaled units: the difference without its self-stress part."""
    from scipy.sparse.linalg import lsqr

    d = r - ref
    x = lsqr(prob.H, prob.H @ d, atol=1e-12, btol=1e-12, iter_lim=5000)[0]
    return float(np.max(np.abs(x), initial=0.0)) / prob.mean_normal(ref)


def _agree_static(p: SuiteProblem, rows: list[dict[str, Any]], results: dict[str, StaticResult],
                  info: dict[str, Any]) -> None:
    prob = p.problem
    assert isinstance(prob, StaticProblem)
    solved = [r for r in rows if r["solved"] and r["status"] != Status.INFEASIBLE.value]
    if not solved:
        # no row reached equilibrium: a verified mechanism is the right answer
        for r in rows:
            r["solved"] = r["status"] == Status.INFEASIBLE.value and results[r["method"]].mechanism is not None
        info.update(reference=None, agreement_measure=None)
        return
    for r in rows:  # a row that says infeasible where another reached equilibrium is wrong
        if r["status"] == Status.INFEASIBLE.value:
            r["solved"] = False
    ref = min(solved, key=lambda r: r["residual"])
    info["reference"] = ref["method"]
    have = [r for r in rows if r["method"] in results]
    if p.n_contacts <= BOUNDS_MAX_CONTACTS:
        from .static.bounds import force_bounds

        lo, hi = force_bounds(prob)
        unit = prob.f_ref * prob.mean_normal(results[ref["method"]].r_scaled)
        info["agreement_measure"] = "bounds"
        for r in have:
            n = results[r["method"]].normal
            r["agreement"] = float(np.max(np.maximum(0.0, np.maximum(lo - n, n - hi)), initial=0.0)) / unit
    else:
        info["agreement_measure"] = "self_stress"
        r_ref = results[ref["method"]].r_scaled
        for r in have:
            r["agreement"] = _self_stress_distance(prob, results[r["method"]].r_scaled, r_ref)


def _agree_contact(p: SuiteProblem, rows: list[dict[str, Any]], results: dict[str, Any],
                   info: dict[str, Any]) -> None:
    prob = p.problem
    assert isinstance(prob, ContactProblem)
    solved = [r for r in rows if r["solved"]]
    info["agreement_measure"] = "u"
    if not solved:
        info["reference"] = None
        return
    ref = min(solved, key=lambda r: r["residual"])
    info["reference"] = ref["method"]
    u_ref = results[ref["method"]].u
    scale = max(float(np.linalg.norm(u_ref)), float(np.linalg.norm(prob.q)), 1e-300)
    for r in rows:
        if r["method"] in results:
            r["agreement"] = float(np.linalg.norm(results[r["method"]].u - u_ref)) / scale


# ------------------------------------------------------------------ profile
def performance_profile(times: Mapping[str, ArrayLike], taus: ArrayLike | None = None
                        ) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
    """Dolan--Moré performance profile of per-problem times (``inf`` or nan: not solved).

    .. math::  \\rho_m(\\tau) = \\frac{1}{n_p} \\big|\\{p : t_{pm} \\le \\tau \\min_{m'} t_{pm'}\\}\\big|

    Parameters
    ----------
    times : mapping method -> (n_p,) array_like
        Time of each method on the same ``n_p`` problems; ``inf`` (or nan)
        where the method did not solve the problem. Times are raised to
        :data:`TIME_FLOOR`.
    taus : array_like, optional
        Where to evaluate; default 1, every distinct finite ratio and 1.05
        times the largest (so that a step plot shows every jump).

    Returns
    -------
    tau : (k,) ndarray
    rho : dict method -> (k,) ndarray
        Fraction of the ``n_p`` problems method ``m`` solved within ``tau``
        times the best time; a problem no method solved counts for none.

    Examples
    --------
    >>> tau, rho = performance_profile({"a": [1.0, 4.0], "b": [2.0, 3.0], "c": [1.5, float("inf")]}, taus=[1, 2])
    >>> rho["a"].tolist(), rho["b"].tolist(), rho["c"].tolist()
    ([0.5, 1.0], [0.5, 1.0], [0.0, 0.5])
    """
    names = list(times)
    if not names:
        return np.array([1.0]), {}
    T = np.array([np.asarray(times[k], dtype=float) for k in names])
    T = np.where(np.isnan(T), np.inf, np.maximum(T, TIME_FLOOR))
    n_p = T.shape[1]
    best = T.min(axis=0, initial=np.inf)
    with np.errstate(invalid="ignore"):
        ratio = np.where(np.isfinite(T), T / best, np.inf)
    if taus is None:
        finite = np.unique(ratio[np.isfinite(ratio)])
        top = float(finite.max()) if finite.size else 1.0
        tau = np.unique(np.r_[1.0, finite, 1.05 * top])
    else:
        tau = np.asarray(taus, dtype=float).ravel()
    rho = {k: (np.sum(ratio[i][None, :] <= tau[:, None], axis=1) / n_p if n_p else np.zeros(tau.size))
           for i, k in enumerate(names)}
    return tau, rho


# ------------------------------------------------------------------ the run
@dataclass(eq=False)
class SuiteRun:
    """The rows of a suite run and what is computed from them (module docstring, "Results")."""

    items: list[str]
    tol: dict[str, float]
    max_iter: int | None
    problems: list[dict[str, Any]] = field(default_factory=list)
    rows: list[dict[str, Any]] = field(default_factory=list)
    complete: bool = False

    def kinds(self) -> list[str]:
        return [k for k in ("static", "contact") if any(p["kind"] == k for p in self.problems)]

    def labels(self, kind: str) -> list[str]:
        """Method labels that appear on problems of ``kind``, in the suite's order."""
        seen = {r["method"] for r in self.rows if r["kind"] == kind}
        return [lab for lab in method_labels(kind) if lab in seen]

    def times(self, kind: str) -> dict[str, list[float]]:
        """Per method, its time on every finished problem of ``kind`` (inf where not solved)."""
        probs = [p["name"] for p in self.problems if p["kind"] == kind and p.get("done")]
        by = {(r["problem"], r["method"]): r for r in self.rows}
        out: dict[str, list[float]] = {}
        for lab in self.labels(kind):
            out[lab] = [float(by[(n, lab)]["time"]) if (n, lab) in by and by[(n, lab)]["solved"] else math.inf
                        for n in probs]
        return out

    def profile(self, kind: str) -> tuple[NDArray[np.float64], dict[str, NDArray[np.float64]]]:
        return performance_profile(self.times(kind))

    def summary(self) -> dict[str, dict[str, dict[str, Any]]]:
        out: dict[str, dict[str, dict[str, Any]]] = {}
        for kind in self.kinds():
            times = self.times(kind)
            _, at = performance_profile(times, PROFILE_AT)
            out[kind] = {lab: {"problems": len(t), "solved": int(np.isfinite(t).sum()),
                               "time_solved": float(sum(x for x in t if math.isfinite(x))),
                               "profile_at": {f"{tau:g}": float(v) for tau, v in zip(PROFILE_AT, at[lab])}}
                         for lab, t in times.items()}
        return out

    def to_json(self) -> dict[str, Any]:
        """Plain data (module docstring, "Results"); non-finite numbers as None (strict JSON)."""
        prof = {}
        for kind in self.kinds():
            tau, rho = self.profile(kind)
            prof[kind] = {"tau": tau.tolist(), "rho": {k: v.tolist() for k, v in rho.items()}}
        caps = {kind: {lab.split("/")[0]: _cap(lab.split("/")[0], kind, self.max_iter) for lab in method_labels(kind)}
                for kind in MAX_ITER}
        return strict_json({"suite": self.items, "tol": self.tol, "max_iter": caps, "complete": self.complete,
                        "problems": [{k: v for k, v in p.items() if k != "done"} for p in self.problems],
                        "rows": self.rows, "summary": self.summary(), "profile": prof})


def run_suite(problems: Sequence[SuiteProblem], items: Sequence[str] = (), methods: Sequence[str] | None = None,
              tol: float | None = None, max_iter: int | None = None,
              progress: Callable[[str], None] | None = None) -> SuiteRun:
    """Run every selected method on every problem and check every answer (module docstring).

    Parameters
    ----------
    problems : sequence of SuiteProblem
        From :func:`suite_problems`.
    items : sequence of str
        The suite names and files, recorded in the result.
    methods : sequence of str, optional
        Method names (every formulation of a static one) or ``method/formulation``
        labels; default all.
    tol : float, optional
        The suite tolerance for both kinds; default :data:`TOL` per kind.
    max_iter : int, optional
        Iteration cap of every method; default :data:`MAX_ITER`.
    progress : callable, optional
        Called with one line of text per solve.

    Returns
    -------
    SuiteRun
        ``complete`` is False when Ctrl-C stopped the run; the rows so far are kept.

    Raises
    ------
    OptionError
        An unknown method or a non-positive ``tol``.
    """
    chosen = check_options(methods, tol)
    tols = {k: (tol if tol is not None else v) for k, v in TOL.items()}
    run = SuiteRun(list(items), tols, max_iter)
    total = sum(len([lab for lab in method_labels(p.kind) if lab in chosen]) for p in problems)
    k = 0
    t0 = time.perf_counter()
    try:
        _warm_up(chosen)
        for p in problems:
            info: dict[str, Any] = {"name": p.name, "kind": p.kind, "family": p.family, "source": p.source,
                                    "dim": p.dim, "n_contacts": p.n_contacts, "m": p.m,
                                    "n_unknowns": p.n_unknowns, "friction": p.friction, "reference": None,
                                    "agreement_measure": None, "history_plotted": False, "done": False}
            run.problems.append(info)
            rows: list[dict[str, Any]] = []
            results: dict[str, Any] = {}
            for lab in (x for x in method_labels(p.kind) if x in chosen):
                k += 1
                runner = _run_static if p.kind == "static" else _run_contact
                row, res = runner(p, lab, tols[p.kind], max_iter)
                rows.append(row)
                run.rows.append(row)
                if res is not None:
                    results[lab] = res
                if progress is not None:
                    what = row["error"][:60] if row["error"] else (
                        f"{row['status']:<10s} {'ok  ' if row['solved'] else 'FAIL'} {row['time']:8.3f} s  "
                        f"it {row['iterations']:>6d}  residual {row['residual']:.1e}")
                    progress(f"[{k}/{total} {time.perf_counter() - t0:6.1f} s] {p.name} {lab}: {what}")
            (_agree_static if p.kind == "static" else _agree_contact)(p, rows, results, info)
            info["done"] = True
        _histories(run, problems)
        run.complete = True
    except KeyboardInterrupt:
        if progress is not None:
            progress("interrupted: the table holds the problems finished so far")
        run.problems = [p for p in run.problems if p["done"]]
        names = {p["name"] for p in run.problems}
        run.rows = [r for r in run.rows if r["problem"] in names]
        _histories(run, [p for p in problems if p.name in names])
    return run


def _histories(run: SuiteRun, problems: Sequence[SuiteProblem]) -> None:
    """Mark the largest problem of each kind as the one whose residual histories are plotted."""
    for kind in run.kinds():
        big = max((p for p in problems if p.kind == kind), key=lambda p: p.n_unknowns)
        next(i for i in run.problems if i["name"] == big.name)["history_plotted"] = True


def _warm_up(chosen: set[str]) -> None:
    """Compile the numba kernels (cached on disk) outside the timed solves."""
    import scipy.sparse as sp

    from .library import random_network

    for dim in (2, 3):
        net = random_network(n=8, dim=dim, seed=1, mu=0.5, load="consistent", friction_load=True)
        for fr in (False, True):
            for method in ("transfer", "transfer_accel"):
                if f"{method}/nnls" in chosen:
                    solve_static(net, "nnls", method=method, friction=fr, tol=1e-3, max_iter=20)
    for m in (1, 2, 3):
        if chosen & {"nsgs", "newton"}:
            p = ContactProblem(W=sp.identity(m, format="csr"), q=-np.ones(m) / m, mu=np.array([0.5]), m=m)
            for method in sorted(chosen & {"nsgs", "newton"}):
                solve_contact(p, method=method, tol=1e-6)


# ------------------------------------------------------------------ output
def _n(x: Any, spec: str) -> str:
    from .commands._format import num

    return num(x, spec)


def markdown(run: SuiteRun) -> str:
    """The tables of ``compare.md``: one row per problem and method, then the per-method summary."""
    from .commands._format import table

    what = {"static": "equilibrium residual and cone violation / <N>", "contact": "Siconos-scaled Coulomb error"}
    tols = ", ".join(f"{k} {run.tol[k]:g} ({what[k]})" for k in run.kinds())
    lines = [f"# contactopt compare --suite {' '.join(run.items)}", "",
             f"Tolerance: {tols}. Solved: contactopt's own check passes at that tolerance."
             + ("" if run.complete else " **Interrupted: the problems finished so far.**"), ""]
    measure = {"bounds": "outside the force bounds / <N>", "self_stress": "distance modulo self-stresses / <N>",
               "u": "||u - u_ref|| / max(||u_ref||, ||q||)"}
    by_name = {p["name"]: p for p in run.problems}
    for kind in run.kinds():
        lines += [f"## {kind} problems", ""]
        cells = []
        for r in (r for r in run.rows if r["kind"] == kind):
            p = by_name[r["problem"]]
            own = p["reference"] == r["method"] and p["agreement_measure"] != "bounds"
            ref = "ref" if own else _n(r["agreement"], ".1e")
            if r["error"] is not None:
                cells.append([r["problem"], str(p["n_unknowns"]), r["method"], "unsupported", "-", "-", "-", "-",
                              "-"])
                continue
            cells.append([r["problem"], str(p["n_unknowns"]), r["method"], r["status"],
                          "yes" if r["solved"] else "no", _n(r["time"], ".3g"), str(r["iterations"]),
                          _n(r["residual"], ".1e"), ref])
        lines += ["```", table(["problem", "n", "method", "status", "solved", "time s", "iter", "residual",
                                "agreement"], cells, right=[False, True, False, False, False, True, True, True,
                                                             True]), "```", ""]
        used = sorted({by_name[r['problem']]['agreement_measure'] or "-" for r in run.rows if r["kind"] == kind})
        lines += ["n: unknowns (contacts x m). agreement: " + "; ".join(
            f"{u}: {measure[u]}" for u in used if u in measure) + ".", ""]
    summ = run.summary()
    for kind, per in summ.items():
        lines += [f"## {kind}: per method", ""]
        cells = [[lab, f"{s['solved']}/{s['problems']}", _n(s["time_solved"], ".3g")]
                 + [_n(s["profile_at"][f"{t:g}"], ".2f") for t in PROFILE_AT] for lab, s in per.items()]
        lines += ["```", table(["method", "solved", "time solved s"] + [f"rho({t:g})" for t in PROFILE_AT], cells,
                               right=[False] + [True] * (2 + len(PROFILE_AT))), "```", ""]
    return "\n".join(lines)


def _series(problem: dict[str, Any]) -> str:
    """The line a problem's points join in the time plot: its generator family, or itself (a file)."""
    return problem["name"] if problem["family"] in ("FCLIB", "DEM export", "network file") else problem["family"]


def _plots(run: SuiteRun, out: Path) -> list[Path]:
    from .plotting import plot_performance_profile, plot_residual_history, plot_time_vs_size, save_figure

    files: list[Path] = []
    by_name = {p["name"]: p for p in run.problems}
    ylabel = {"static": "equilibrium residual / ⟨N⟩", "contact": "Coulomb error (Siconos scaling)"}
    for kind in run.kinds():
        labels = run.labels(kind)
        pts = {}
        for lab in labels:
            rows = [r for r in run.rows if r["kind"] == kind and r["method"] == lab and r["time"] is not None]
            pts[lab] = ([by_name[r["problem"]]["n_unknowns"] for r in rows], [r["time"] for r in rows],
                        [r["solved"] for r in rows], [_series(by_name[r["problem"]]) for r in rows])
        ax = plot_time_vs_size(pts, title=f"{kind} problems: solve time versus size")
        files.append(save_figure(ax, out / f"time_{kind}.png"))
        tau, rho = run.profile(kind)
        ax = plot_performance_profile(tau, rho, title=f"{kind} problems: performance profile "
                                      f"({len(run.times(kind)[labels[0]]) if labels else 0} problems)")
        files.append(save_figure(ax, out / f"profile_{kind}.png"))
        plotted = [p for p in run.problems if p["kind"] == kind and p["history_plotted"]]
        if plotted:
            name = plotted[0]["name"]
            hist = {r["method"]: (r["history"]["iteration"], r["history"]["residual"]) for r in run.rows
                    if r["problem"] == name and r["history"]}
            if hist:
                ax = plot_residual_history(hist, tol=run.tol[kind], ylabel=ylabel[kind],
                                           title=f"{name}: residual versus iteration")
                files.append(save_figure(ax, out / f"residual_{kind}.png"))
    return files


def write_outputs(run: SuiteRun, out: str | Path) -> list[Path]:
    """``compare.md``, ``compare.json`` and the figures (``time_KIND.png``, ``profile_KIND.png``,
    ``residual_KIND.png``) in the folder ``out``; returns the paths written."""
    import json


    folder = Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    files = _plots(run, folder)
    data = run.to_json()
    data["figures"] = [f.name for f in files]
    md = markdown(run) + "\nFigures: " + ", ".join(f.name for f in files) + "\n"
    atomic_write(folder / "compare.md", lambda fh: fh.write(md))
    atomic_write(folder / "compare.json", lambda fh: json.dump(data, fh, indent=1))
    return [folder / "compare.md", folder / "compare.json"] + files
