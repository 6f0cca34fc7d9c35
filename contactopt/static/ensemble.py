"""Force-network ensemble: uniform samples of the admissible static force set.

Formulation
-----------
The admissible set of a network (frictionless, or 2D Coulomb cones, which are
polyhedral)

.. math::  \\mathcal{F} = \\{ r : H r + F = 0,\\; G r \\ge 0 \\}

(``G`` from :func:`contactopt.static.cones.linear_rows`) is a polytope when
bounded. The force-network ensemble (Snoeijer, Vlugt, van Hecke & van
Saarloos, PRL 92, 054302 (2004)) gives every point of it equal weight; this
module samples it by hit-and-run (Smith, Oper. Res. 32, 1296 (1984)).

Construction
------------
1. :func:`contactopt.force_bounds` (warm-started LPs): an unbounded set is
   refused (a compressive self-stress between fixed walls has no uniform
   distribution -- load one of the walls instead of fixing it); an empty one
   too. Contacts whose normal force is 0 in every solution (``hi = 0``) are
   fixed at 0, and so are the tangential components of contacts with ``mu =
   0``.
2. Further implicit equalities (a friction row ``mu r_n -+ r_t >= 0`` that is
   tight in every solution) are found by one LP maximising the smallest
   slack, ``max s`` s.t. ``G_i r >= s`` on the remaining rows, and, when that
   optimum is 0, one LP per row; tight rows join the equalities.
3. The affine hull is ``{r : E r = e}`` (equilibrium plus the equalities): a
   dense orthonormal null-space basis ``N`` of ``E`` on the free columns gives
   ``r = r_0 + N z`` with ``z`` in R^k, ``k = dim F``. The start ``r_0`` is
   the average of the bound-achieving solutions and the max-slack point, which
   lies in the relative interior.
4. Hit-and-run in ``z``: a direction uniform on the unit sphere of R^k (``N``
   is orthonormal, so this is uniform in the hull), the chord ``{t : G (r +
   t N u) >= 0}`` computed from the slacks, a step uniform on the chord. Every
   proposal is accepted (the chord is the exact intersection); samples are
   kept every ``thin`` steps after ``burn_in`` steps.

Diagnostics: per contact, the integrated autocorrelation time ``tau`` of the
kept normal forces (FFT autocorrelation, Sokal's automatic window ``M >= 5
tau``) and the effective sample size ``n / tau``; the fraction of steps with a
chord longer than round-off (the acceptance, 1 unless the start is on the
boundary); the mean chord length.

Limits: the null-space basis is dense, so at most :data:`MAX_FREE` free
unknowns; 3D Coulomb cones are not polyhedral and are refused.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from numpy.typing import NDArray

from ..errors import NetworkError, OptionError
from ..network import ContactNetwork
from .bounds import ZERO_TOL, force_bounds
from .cones import is_polyhedral, linear_rows
from .problem import StaticProblem, static_problem
from .result import Status

__all__ = ["Ensemble", "sample_forces", "autocorrelation_time", "MAX_FREE"]

MAX_FREE = 4000
"""Largest number of free unknowns (dense null-space basis)."""

_RESYNC = 500
"""Steps between exact recomputations of the slacks (round-off control)."""


@dataclass(eq=False)
class Ensemble:
    """Samples of the force-network ensemble, with mixing diagnostics.

    Attributes
    ----------
    samples : (n_samples, n_c, m) ndarray
        Local reactions in newtons, normal first.
    fixed : (n_c,) bool
        Contacts whose force is 0 in every admissible solution.
    dimension : int
        Dimension ``k`` of the admissible set (of its affine hull).
    start : (n_c, m) ndarray
        Interior starting point (newtons).
    tau : (n_c,) ndarray
        Integrated autocorrelation time of each contact's normal force, in
        kept samples (nan for fixed contacts and when ``dimension == 0``).
    ess : (n_c,) ndarray
        Effective sample size ``n_samples / tau``.
    acceptance : float
        Fraction of hit-and-run steps with a non-degenerate chord.
    mean_chord : float
        Mean chord length in scaled force units (times ``f_ref`` for newtons).
    n_steps, thin, burn_in, seed : int
    lo, hi : (n_c,) ndarray
        The LP bounds of the normal forces (newtons).
    seconds : float
    """

    samples: NDArray[np.float64]
    fixed: NDArray[np.bool_]
    dimension: int
    start: NDArray[np.float64]
    tau: NDArray[np.float64]
    ess: NDArray[np.float64]
    acceptance: float
    mean_chord: float
    n_steps: int
    thin: int
    burn_in: int
    seed: int
    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    seconds: float

    @property
    def normal(self) -> NDArray[np.float64]:
        """Normal forces of the samples, (n_samples, n_c)."""
        return self.samples[:, :, 0]

    def summary(self) -> dict[str, float]:
        """Plain-dict summary: dimension, acceptance, worst and median ESS."""
        ess = self.ess[np.isfinite(self.ess)]
        return {
            "n_samples": float(self.samples.shape[0]), "dimension": float(self.dimension),
            "acceptance": self.acceptance, "mean_chord": self.mean_chord,
            "ess_min": float(ess.min()) if ess.size else float("nan"),
            "ess_median": float(np.median(ess)) if ess.size else float("nan"),
            "n_fixed": float(self.fixed.sum()), "seconds": self.seconds,
        }


def autocorrelation_time(x: NDArray[np.float64], c: float = 5.0) -> float:
    """Integrated autocorrelation time of a series, Sokal's automatic window.

    ``tau = 1 + 2 sum_{t=1}^{M} rho(t)`` with the smallest ``M >= c tau(M)``;
    ``rho`` by FFT. A constant series returns nan.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> bool(abs(autocorrelation_time(rng.normal(size=20000)) - 1.0) < 0.1)
    True
    """
    x = np.asarray(x, dtype=float)
    n = x.size
    y = x - x.mean()
    var = float(y @ y)
    if n < 2 or not var > 0:
        return float("nan")
    f = np.fft.rfft(y, 2 * n)
    acf = np.fft.irfft(f * np.conj(f))[:n] / var
    taus = 2.0 * np.cumsum(acf) - 1.0
    window = np.arange(n) >= c * taus
    M = int(np.argmax(window)) if window.any() else n - 1
    return float(max(taus[M], 1.0 / n))


def _interior_lp(
    E: sp.csr_matrix, e: NDArray[np.float64], G: sp.csr_matrix
) -> tuple[float, NDArray[np.float64] | None]:
    """``max s`` s.t. ``E x = e``, ``G x >= s``, ``s <= 1``: (s*, x*)."""
    from scipy.optimize import linprog

    n = E.shape[1]
    c = np.zeros(n + 1)
    c[-1] = -1.0
    A_ub = sp.hstack([-G, sp.csr_matrix(np.ones((G.shape[0], 1)))], format="csr")
    A_eq = sp.hstack([E, sp.csr_matrix((E.shape[0], 1))], format="csr")
    res = linprog(c, A_ub=A_ub, b_ub=np.zeros(G.shape[0]), A_eq=A_eq, b_eq=e,
                  bounds=[(None, None)] * n + [(None, 1.0)], method="highs")
    if res.status != 0:
        return float("nan"), None
    return float(res.x[-1]), np.asarray(res.x[:n], dtype=float)


def _row_max(E: sp.csr_matrix, e: NDArray[np.float64], G: sp.csr_matrix, i: int) -> float:
    """``max G_i x`` s.t. ``E x = e``, ``G x >= 0`` (inf when unbounded)."""
    from scipy.optimize import linprog

    res = linprog(-G[i].toarray().ravel(), A_ub=-G, b_ub=np.zeros(G.shape[0]), A_eq=E, b_eq=e,
                  bounds=[(None, None)] * E.shape[1], method="highs")
    return float(-res.fun) if res.status == 0 else float("inf")


def sample_forces(
    network: ContactNetwork | StaticProblem,
    n_samples: int = 1000,
    friction: bool | None = None,
    seed: int = 0,
    thin: int | None = None,
    burn_in: int | None = None,
) -> Ensemble:
    """Uniform samples of the admissible static forces by hit-and-run.

    Parameters
    ----------
    network : ContactNetwork or StaticProblem
    n_samples : int
        Samples kept.
    friction : bool or None
        None (default): as the network says, Coulomb cones when its ``mu > 0``
        came from a source, frictionless otherwise
        (:func:`contactopt.static.problem.static_problem`); True on a network
        without a friction coefficient raises :class:`OptionError`. A prebuilt
        problem fixes it.
        Frictional: 2D Coulomb cones only (polyhedral).
    seed : int
        Seed of the direction and step draws.
    thin : int, optional
        Hit-and-run steps between kept samples; default ``max(1, k)``, ``k``
        the set's dimension.
    burn_in : int, optional
        Steps discarded first; default ``10 * thin``.

    Returns
    -------
    Ensemble

    Raises
    ------
    NetworkError
        The admissible set is unbounded (the message names the contacts and
        says to load a wall instead of fixing it) or empty.
    OptionError
        3D Coulomb cones, more than :data:`MAX_FREE` free unknowns, or bad
        ``n_samples``/``thin``/``burn_in``.

    Notes
    -----
    The target is the uniform density on :math:`\\{r : Hr + F = 0, Gr \\ge 0\\}`
    with respect to the Lebesgue measure of its affine hull (module docstring).

    Examples
    --------
    A disk in a corner is isostatic: the set is one point.

    >>> from contactopt.library import disk_in_corner
    >>> ens = sample_forces(disk_in_corner(), n_samples=3, friction=False)
    >>> ens.dimension, ens.samples.shape
    (0, (3, 2, 1))

    References
    ----------
    Snoeijer, Vlugt, van Hecke & van Saarloos, Phys. Rev. Lett. 92, 054302
    (2004), doi:10.1103/PhysRevLett.92.054302. Smith, Oper. Res. 32, 1296
    (1984), doi:10.1287/opre.32.6.1296.
    """
    t0 = time.perf_counter()
    if n_samples < 1:
        raise OptionError(f"sample_forces: n_samples must be >= 1, got {n_samples}")
    for name, val in (("thin", thin), ("burn_in", burn_in)):
        if val is not None and val < (1 if name == "thin" else 0):
            raise OptionError(f"sample_forces: {name} must be >= {1 if name == 'thin' else 0}, got {val}")
    problem = static_problem(network, friction, "sample_forces")
    if not is_polyhedral(problem):
        raise OptionError("sample_forces: 3D Coulomb cones are not polyhedral; hit-and-run here samples the "
                          "frictionless or 2D frictional admissible set (friction=False for the frictionless one)")
    n_c, m = problem.n_contacts, problem.m
    with warnings.catch_warnings():  # an empty set is raised below with its own message
        warnings.simplefilter("ignore", RuntimeWarning)
        fb = force_bounds(problem, keep_solutions=True)
    rep = fb.report
    if rep.status is Status.INFEASIBLE:
        raise NetworkError("sample_forces: no static solution exists for these loads, so the admissible set is "
                           "empty; solve_static(network) returns the mechanism")
    if rep.status is not Status.SOLVED:
        raise NetworkError(f"sample_forces: the force bounds could not be computed ({rep.message})")
    if rep.unbounded.any():
        bad = np.flatnonzero(rep.unbounded)
        raise NetworkError(
            f"sample_forces: the admissible force set is unbounded ({bad.size} contacts, e.g. {bad[:5].tolist()}, "
            "carry an arbitrarily large compressive self-stress, as between fixed walls on opposite sides), so "
            "it has no uniform distribution; bound it by loading a wall instead of fixing it, e.g. "
            "Wall(point, normal, dofs=('fixed', 'loaded'), load=[0, -P]) for the top wall")
    f_ref = problem.f_ref
    lo, hi = fb.lo, fb.hi
    fixed = hi <= ZERO_TOL * f_ref
    G_all = linear_rows(problem)
    free_col = np.ones((n_c, m), dtype=bool)
    free_col[fixed] = False
    if m == 2:
        free_col[problem.mu <= 0, 1] = False
    cols = np.flatnonzero(free_col.ravel())
    if cols.size > MAX_FREE:
        raise OptionError(f"sample_forces: {cols.size} free unknowns; the dense null-space basis is limited to "
                          f"{MAX_FREE} (sample a smaller network)")
    H = problem.H.tocsc()[:, cols]
    G = G_all.tocsc()[:, cols].tocsr()
    keep_row = np.asarray(np.abs(G).sum(axis=1)).ravel() > 0
    # rows of fixed contacts vanish; rows of mu = 0 contacts reduce to r_n >= 0 (duplicates are harmless)
    G = G[np.flatnonzero(keep_row)]
    E = H.tocsr()
    e = -problem.F
    s_star, x_star = _interior_lp(E, e, G)
    if x_star is None:
        raise NetworkError("sample_forces: the interior-point LP failed on a set the bounds found non-empty")
    if not s_star > ZERO_TOL:
        tight = [i for i in range(G.shape[0]) if _row_max(E, e, G, i) <= ZERO_TOL]
        if tight:
            E = sp.vstack([E, G[tight]], format="csr")
            e = np.concatenate([e, np.zeros(len(tight))])
            G = G[np.setdiff1d(np.arange(G.shape[0]), tight)]
            s_star, x_star = _interior_lp(E, e, G)
            if x_star is None or not s_star > 0:
                raise NetworkError("sample_forces: no relative-interior point found after removing tight rows")
    # start: average of the bound-achieving solutions and the max-slack point
    pts = [x_star] + [sol.ravel()[cols] / f_ref for sol in rep.solutions.values()]
    r0 = np.mean(pts, axis=0)
    N = sla.null_space(E.toarray()) if E.shape[0] else np.eye(cols.size)
    k = int(N.shape[1])
    # project r0 back onto the affine hull (round-off of the LP solutions)
    r0 = r0 - np.linalg.lstsq(E.toarray(), E @ r0 - e, rcond=None)[0] if E.shape[0] else r0
    thin_ = max(1, k) if thin is None else int(thin)
    burn = 10 * thin_ if burn_in is None else int(burn_in)
    rng = np.random.default_rng(seed)
    Gd = G.toarray()
    GN = Gd @ N
    z = np.zeros(k)
    slack = Gd @ r0
    kept = np.empty((n_samples, cols.size))
    n_steps = burn + n_samples * thin_
    chords = np.zeros(n_steps)
    for step in range(n_steps):
        if k:
            u = rng.normal(size=k)
            u /= np.linalg.norm(u)
            g = GN @ u
            s = np.maximum(slack, 0.0)
            neg, pos = g < 0, g > 0
            t_hi = float(np.min(s[neg] / -g[neg])) if neg.any() else np.inf
            t_lo = float(np.max(-s[pos] / g[pos])) if pos.any() else -np.inf
            if not (np.isfinite(t_hi) and np.isfinite(t_lo)):
                raise NetworkError("sample_forces: an unbounded direction survived the bounds check")
            t = rng.uniform(t_lo, t_hi) if t_hi > t_lo else 0.0
            chords[step] = t_hi - t_lo
            z += t * u
            slack += t * g
            if (step + 1) % _RESYNC == 0:
                slack = Gd @ (r0 + N @ z)
        if step >= burn and (step - burn + 1) % thin_ == 0:
            kept[(step - burn) // thin_] = r0 + N @ z
    full = np.zeros((n_samples, n_c * m))
    full[:, cols] = kept
    samples = full.reshape(n_samples, n_c, m) * f_ref
    start = np.zeros(n_c * m)
    start[cols] = r0
    tau = np.full(n_c, np.nan)
    if k and n_samples > 1:
        for a in np.flatnonzero(~fixed):
            tau[a] = autocorrelation_time(samples[:, a, 0])
    scale = float(np.abs(r0).max(initial=1.0))
    return Ensemble(
        samples=samples, fixed=fixed, dimension=k, start=start.reshape(n_c, m) * f_ref,
        tau=tau, ess=n_samples / tau, acceptance=float(np.mean(chords > 1e-12 * scale)) if k else 1.0,
        mean_chord=float(chords.mean()) if k else 0.0, n_steps=n_steps, thin=thin_, burn_in=burn,
        seed=seed, lo=lo, hi=hi, seconds=time.perf_counter() - t0,
    )
