"""Normal-force distribution P(N/<N>), its fits, and the weak/strong partition.

Definitions (used by :mod:`contactopt.stress`, :mod:`contactopt.plotting` and
``contactopt analyse``)
------------------------------------------------------------------------------
* **Which contacts count.** The *force sample* of a network is the set of
  force-carrying contacts of :func:`contactopt.structure.force_carrying`
  (``r_n > floor * <N+>``, ``<N+>`` the mean over ``r_n > 0``, ``floor``
  default :data:`contactopt.structure.FORCE_FLOOR`), optionally without the
  particle--boundary contacts. ``<N>`` is the mean normal force over the
  sample and ``x = N/<N>``. How many contacts each rule removed is reported
  (:class:`ForceSample`), never hidden.
* **Weak and strong.** A contact is weak when ``x < xi - TIE_TOL`` and strong
  otherwise (default ``xi = 1``, i.e. ``N < <N>``); ``TIE_TOL`` keeps contacts
  whose force equals the mean up to rounding on the strong side, so a network
  whose forces are all equal has no weak contact.
* **Equal forces.** If every force equals ``<N>`` there is no weak contact
  (weak fraction 0, weak share 0), and every fit that needs a spread or a
  tail (Eq. 1, the weak power law, Eqs. 2-3) is undefined: NaN values,
  ``defined=False`` and a message saying why; nothing raises.
* **Fits.** Every fit is a maximum of the unbinned likelihood of the contacts
  in its fit range, with the model density normalised on that range. The
  uncertainty is the standard deviation over ``n_boot`` bootstrap resamples of
  the contacts (seeded), each renormalised by its own mean force, so the
  uncertainty of ``<N>`` is included; the 2.5--97.5 % percentile interval is
  reported too. A fit that is undefined for the data (e.g. no contact above
  the mean) returns NaN values, ``defined=False`` and a message.
* **Degenerate samples.** A fit warns (a :class:`UserWarning`, also kept in
  ``FitResult.warnings``) when it rests on fewer than
  :data:`MIN_FIT_CONTACTS` = 50 contacts in its range (for the two-branch
  form: on either branch): the relative standard error of a
  maximum-likelihood exponent is about ``1/sqrt(n)`` (exactly so for the
  tail's ``beta = 1/mean(x - 1)``), 14 % at 50 contacts, as large as the
  differences the paper discusses (beta 1.4 against 1.0-1.2), and a
  bootstrap of so few contacts underestimates it. It also warns when the
  sample comes from a network with no load-bearing structure: fewer than
  :data:`MIN_NETWORK_Z` = 1 force-carrying particle--particle contact per
  particle (``z = 2 n_pp / n_particles``), e.g. a sub-monolayer pinched
  between two walls, whose forces are wall reactions, not a force network
  (:attr:`ForceSample.warnings`).

Models (x = N/<N>)
------------------
.. math::

    \\text{Eq. 1 (tail)}:\\; P \\propto e^{-\\beta x},\\; x > 1; \\qquad
    \\text{weak branch}:\\; P \\propto x^{-\\alpha},\\; x_{min} \\le x < 1;

    \\text{Eq. 2 (Mueth)}:\\; f(x) = a (1 - b e^{-x^2}) e^{-\\beta x};

    \\text{Eqs. 3-4}:\\; P(x) = k x^{-\\alpha} (x < 1),\\; k e^{\\beta (1 - x)} (x > 1),
    \\quad 1/k = 1/(1-\\alpha) + 1/\\beta;

    \\text{Eq. 5 (mean 1)}:\\; \\beta^2 = (1 - \\alpha)(2 - \\alpha).

The weak share of the pressure for Eq. 3 is

.. math::

    \\frac{p_w}{p} = \\frac{\\int_0^1 x P\\,dx}{\\int_0^\\infty x P\\,dx}
    = \\frac{1}{1 + (2-\\alpha)(1+\\beta)/\\beta^2},

(:func:`two_branch_pressure_share`), which on the curve of Eq. 5
(:func:`two_branch_unit_mean_beta`) equals the paper's Eq. 9,
``1 / ((2-alpha)/(1-alpha) + (2-alpha)/beta)`` (:func:`two_branch_weak_moment`;
docs/design.md section 6).

Model comparison: Akaike's criterion ``AIC = 2 k - 2 ln L`` (k free
parameters) of the unbinned likelihood on the same contacts (``x >= x_min``)
for the exponential, Mueth (Eq. 2) and two-branch (Eq. 3) densities; the
lowest AIC wins, and a difference below 2 is reported as indistinguishable.

References
----------
Radjai, Roux & Moreau, Chaos 9, 544 (1999), doi:10.1063/1.166428.
Mueth, Jaeger & Nagel, Phys. Rev. E 57, 3164 (1998), doi:10.1103/PhysRevE.57.3164.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any, Literal

import networkx as nx
import numpy as np
import scipy.optimize as so
import scipy.special as sps
from numpy.typing import ArrayLike, NDArray

from .errors import ContactoptError
from .network import ContactNetwork
from .structure import FORCE_FLOOR, force_carrying

__all__ = [
    "ForceSample",
    "Histogram",
    "FitResult",
    "ModelComparison",
    "WeakStrong",
    "force_sample",
    "normalised",
    "histogram",
    "fit_exponential_tail",
    "fit_power_law",
    "fit_mueth",
    "fit_two_branch",
    "fit_exponential",
    "compare_models",
    "weak_strong",
    "strong_network",
    "two_branch_k",
    "two_branch_pdf",
    "mueth_pdf",
    "two_branch_unit_mean_beta",
    "two_branch_weak_moment",
    "two_branch_pressure_share",
    "TIE_TOL",
    "X_MIN",
    "MIN_FIT_CONTACTS",
    "MIN_NETWORK_Z",
]

TIE_TOL = 1e-9
"""Contacts with ``x >= xi - TIE_TOL`` are strong (see module docstring)."""
X_MIN = 1e-3
"""Default lower end of the fit ranges: the paper found forces below 0.1 % of
the mean to be set by the numerical precision (Sec. III)."""
N_BOOT = 200
"""Default number of bootstrap resamples."""
MIN_FIT_CONTACTS = 50
"""Fits on fewer contacts in their range warn (module docstring: the exponent's
relative standard error ``1/sqrt(n)`` exceeds 14 %)."""
MIN_NETWORK_Z = 1.0
"""Samples of networks with fewer force-carrying particle--particle contacts per
particle (``2 n_pp / n_particles``) warn: the forces form no network."""


# ----------------------------------------------------------------- sample
@dataclass(frozen=True)
class ForceSample:
    """The contacts whose normal forces enter the statistics.

    Attributes
    ----------
    x : (n,) ndarray
        ``N / <N>`` of the contacts used, in network contact order.
    contacts : (n,) ndarray of int
        Their indices in the network.
    mean_force : float
        ``<N>``, the mean normal force over the sample.
    n_contacts : int
        All contacts of the network.
    n_wall_excluded : int
        Particle--boundary contacts left out (``exclude_walls=True``).
    n_below_floor : int
        Contacts (among those not excluded as wall contacts) with
        ``r_n <= floor * <N+>``; negative (tensile) forces included.
    n_negative : int
        Of these, contacts with ``r_n < 0`` (not admissible for
        unilateral contacts; worth a look).
    floor : float
        The relative floor used.
    exclude_walls : bool
    z_force_carrying : float
        Force-carrying particle--particle contacts per particle of the
        network, ``2 n_pp / n_particles`` (all of the network's contacts,
        whatever ``exclude_walls``).
    force_unit : str
        Unit of ``mean_force`` (:attr:`ContactNetwork.force_unit`).
    warnings : tuple of str
        Why statistics of this sample may mislead (module docstring); every
        fit on the sample repeats them.
    """

    x: NDArray[np.float64]
    contacts: NDArray[np.int64]
    mean_force: float
    n_contacts: int
    n_wall_excluded: int
    n_below_floor: int
    n_negative: int
    floor: float
    exclude_walls: bool
    z_force_carrying: float = float("nan")
    force_unit: str = "N"
    warnings: tuple[str, ...] = ()

    @property
    def n(self) -> int:
        return int(self.x.size)

    def as_dict(self) -> dict[str, Any]:
        return {
            "n_used": self.n, "mean_force": self.mean_force, "n_contacts": self.n_contacts,
            "n_wall_excluded": self.n_wall_excluded, "n_below_floor": self.n_below_floor,
            "n_negative": self.n_negative, "floor": self.floor, "exclude_walls": self.exclude_walls,
            "z_force_carrying": self.z_force_carrying, "force_unit": self.force_unit, "warnings": list(self.warnings),
        }


def force_sample(
    network: ContactNetwork,
    r: ArrayLike | None = None,
    exclude_walls: bool = False,
    floor: float = FORCE_FLOOR,
) -> ForceSample:
    """The force sample of a network (module docstring).

    Parameters
    ----------
    network : ContactNetwork
    r : (n_c, m) array_like, optional
        Local reactions; default the network's forces.
    exclude_walls : bool
        Leave out particle--boundary contacts.
    floor : float
        Relative numerical floor: contacts with ``r_n <= floor * <N+>`` are
        left out (and counted).

    Raises
    ------
    ContactoptError
        If the network carries no forces, ``floor`` is negative, or no contact
        is left.
    """
    if not (np.isfinite(floor) and floor >= 0):
        raise ContactoptError(f"force_sample: floor must be >= 0 and finite, got {floor}")
    rr = network.normal_forces if r is None else np.asarray(r, dtype=float).reshape(network.n_contacts, -1)[:, 0]
    carrying = force_carrying(network, rr, floor=floor)
    considered = ~network.is_wall_contact if exclude_walls else np.ones(network.n_contacts, dtype=bool)
    use = carrying & considered
    if not use.any():
        raise ContactoptError(
            f"force_sample: no force-carrying contact left out of {network.n_contacts} "
            f"(floor {floor:g} <N+>, exclude_walls={exclude_walls}); the network's forces are all zero or excluded"
        )
    idx = np.flatnonzero(use)
    mean = float(rr[idx].mean())
    n_pp = int(np.sum(carrying & ~network.is_wall_contact))
    z = 2.0 * n_pp / max(network.n_particles, 1)
    notes: tuple[str, ...] = ()
    if z < MIN_NETWORK_Z:
        notes = (f"no load-bearing network: {n_pp} force-carrying particle-particle contact(s) for "
                 f"{network.n_particles} particles (z = {z:.3g} < {MIN_NETWORK_Z:g}); the forces are mostly "
                 f"wall reactions ({int(np.sum(carrying & network.is_wall_contact))} wall contacts carry force)",)
    return ForceSample(
        x=rr[idx] / mean,
        contacts=idx,
        mean_force=mean,
        n_contacts=network.n_contacts,
        n_wall_excluded=int(np.sum(~considered)),
        n_below_floor=int(np.sum(considered & ~carrying)),
        n_negative=int(np.sum(considered & (rr < 0))),
        floor=float(floor),
        exclude_walls=exclude_walls,
        z_force_carrying=z,
        force_unit=network.force_unit,
        warnings=notes,
    )


def normalised(forces: ArrayLike | ForceSample) -> NDArray[np.float64]:
    """``N/<N>`` from a :class:`ForceSample` or a 1-D array of positive forces.

    Raises
    ------
    ContactoptError
        If the array is empty, not 1-D, or has a non-positive or non-finite entry.
    """
    if isinstance(forces, ForceSample):
        return forces.x
    f = np.asarray(forces, dtype=float)
    if f.ndim != 1 or f.size == 0:
        raise ContactoptError(f"forces: expected a non-empty 1-D array of normal forces, got shape {f.shape}")
    bad = np.flatnonzero(~np.isfinite(f) | (f <= 0))
    if bad.size:
        raise ContactoptError(
            f"forces: entry {int(bad[0])} is {f[bad[0]]}; expected positive finite normal forces "
            f"({bad.size} bad value(s)); use force_sample() to apply a floor"
        )
    return f / f.mean()


# -------------------------------------------------------------- histogram
@dataclass(frozen=True)
class Histogram:
    """Binned P(N/<N>).

    Attributes
    ----------
    edges : (n_bins + 1,) ndarray
    centres : (n_bins,) ndarray
        Arithmetic (linear bins) or geometric (log bins) bin centres.
    counts : (n_bins,) ndarray of int
    density : (n_bins,) ndarray
        ``counts / (n * width)``, ``n`` all contacts of the sample (also those
        outside the binned range), so that the density integrates to the
        fraction of contacts inside the range.
    density_err : (n_bins,) ndarray
        Poisson uncertainty ``sqrt(counts) / (n * width)``.
    n : int
    scale : str
    """

    edges: NDArray[np.float64]
    centres: NDArray[np.float64]
    counts: NDArray[np.int64]
    density: NDArray[np.float64]
    density_err: NDArray[np.float64]
    n: int
    scale: str

    def as_dict(self) -> dict[str, Any]:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}


def histogram(
    x: ArrayLike | ForceSample,
    bins: int = 30,
    scale: Literal["linear", "log"] = "linear",
    range: tuple[float, float] | None = None,
) -> Histogram:
    """Histogram of ``x = N/<N>`` with linear or logarithmic bins.

    Parameters
    ----------
    x : (n,) array_like or ForceSample
        Normalised forces (a ForceSample's ``x`` is used as is; a plain array is
        taken as ``N/<N>`` already).
    bins : int
        Number of bins.
    scale : {"linear", "log"}
    range : (lo, hi), optional
        Binned range; default ``[0, max x]`` (linear) or ``[max(min x, 1e-3
        max x), max x]`` (log; widened by a factor 2 each way when every x is equal).

    Raises
    ------
    ContactoptError
        Unknown scale, ``bins < 1``, or an invalid range.
    """
    xs = x.x if isinstance(x, ForceSample) else np.asarray(x, dtype=float)
    if xs.ndim != 1 or xs.size == 0:
        raise ContactoptError(f"histogram: expected a non-empty 1-D array, got shape {xs.shape}")
    if bins < 1:
        raise ContactoptError(f"histogram: bins must be >= 1, got {bins}")
    xmax = float(xs.max())
    if scale == "linear":
        lo, hi = (0.0, xmax) if range is None else range
        if not hi > lo:
            raise ContactoptError(f"histogram: range must have hi > lo, got {(lo, hi)}")
        edges = np.linspace(lo, hi, bins + 1)
        centres = 0.5 * (edges[1:] + edges[:-1])
    elif scale == "log":
        pos = xs[xs > 0]
        if pos.size == 0:
            raise ContactoptError("histogram: log bins need positive values; every x is <= 0")
        lo, hi = (max(float(pos.min()), 1e-3 * xmax), xmax) if range is None else range
        if range is None and hi <= lo:  # all values equal: one factor of 2 either side
            lo, hi = 0.5 * lo, 2.0 * hi
        if not (lo > 0 and hi > lo):
            raise ContactoptError(f"histogram: log range must have 0 < lo < hi, got {(lo, hi)}")
        edges = np.geomspace(lo, hi, bins + 1)
        centres = np.sqrt(edges[1:] * edges[:-1])
    else:
        raise ContactoptError(f"histogram: scale must be 'linear' or 'log', got {scale!r}")
    counts, _ = np.histogram(xs, edges)
    width = np.diff(edges)
    n = xs.size
    return Histogram(edges, centres, counts.astype(np.int64), counts / (n * width),
                     np.sqrt(counts) / (n * width), int(n), scale)


# ------------------------------------------------------------ model forms
def two_branch_k(alpha: float, beta: float) -> float:
    """Normalisation k of Eq. 3 on [0, inf): ``1/k = 1/(1-alpha) + 1/beta`` (Eq. 4); NaN if alpha >= 1."""
    if alpha >= 1 or beta <= 0:
        return float("nan")
    return 1.0 / (1.0 / (1.0 - alpha) + 1.0 / beta)


def two_branch_pdf(x: ArrayLike, alpha: float, beta: float, k: float | None = None) -> NDArray[np.float64]:
    """Eq. 3: ``k x^-alpha`` below 1, ``k exp(beta (1 - x))`` above; k from Eq. 4 by default."""
    xs = np.asarray(x, dtype=float)
    kk = two_branch_k(alpha, beta) if k is None else k
    with np.errstate(divide="ignore"):
        return np.where(xs < 1, kk * np.power(np.where(xs > 0, xs, np.nan), -alpha), kk * np.exp(beta * (1 - xs)))


def mueth_pdf(x: ArrayLike, a: float, b: float, beta: float) -> NDArray[np.float64]:
    """Eq. 2: ``a (1 - b exp(-x^2)) exp(-beta x)``."""
    xs = np.asarray(x, dtype=float)
    return a * (1.0 - b * np.exp(-xs * xs)) * np.exp(-beta * xs)


def two_branch_unit_mean_beta(alpha: float) -> float:
    """The tail exponent that gives Eq. 3 (normalised by Eq. 4) unit mean: Eq. 5, ``beta^2 = (1 - alpha)(2 - alpha)``.

    Returns ``sqrt((1 - alpha)(2 - alpha))``; NaN if alpha >= 1.

    Examples
    --------
    >>> round(two_branch_unit_mean_beta(0.0), 4), round(two_branch_unit_mean_beta(0.3), 3)
    (1.4142, 1.091)
    """
    return float(np.sqrt((1 - alpha) * (2 - alpha))) if alpha < 1 else float("nan")


def two_branch_weak_moment(alpha: float, beta: float) -> float:
    """First moment of the weak branch of Eq. 3 normalised by Eq. 4, ``int_0^1 x P(x) dx = k / (2 - alpha)``.

    This is the paper's Eq. 9, ``p_w/p = 1 / ((2-alpha)/(1-alpha) + (2-alpha)/beta)``, which
    equals ``p_w/p`` only when the mean of P is 1, i.e. on the curve of Eq. 5
    (:func:`two_branch_unit_mean_beta`); elsewhere use :func:`two_branch_pressure_share`.
    NaN if alpha >= 1 or beta <= 0.

    Examples
    --------
    >>> b = two_branch_unit_mean_beta(0.3)
    >>> abs(two_branch_weak_moment(0.3, b) - two_branch_pressure_share(0.3, b)) < 1e-12
    True
    """
    if alpha >= 1 or beta <= 0:
        return float("nan")
    return 1.0 / ((2 - alpha) / (1 - alpha) + (2 - alpha) / beta)


def two_branch_pressure_share(alpha: float, beta: float, xi: float = 1.0) -> float:
    """Share of ``int x P dx`` carried by ``x < xi`` for Eq. 3 (closed form), any alpha < 2, beta > 0.

    At the default ``xi = 1`` this is the weak share of the pressure in general,
    ``p_w/p = 1 / (1 + (2-alpha)(1+beta)/beta^2)`` (the general form of the
    paper's Eq. 9, :func:`two_branch_weak_moment`, valid off the curve of Eq. 5).
    NaN if alpha >= 2 or beta <= 0.

    Notes
    -----
    With ``W = 1/(2-alpha)`` and ``S = (1+beta)/beta^2`` (the weak and strong
    first moments over k),

    .. math::

        \\frac{p(x<\\xi)}{p} = \\frac{1}{W + S}
        \\begin{cases} \\xi^{2-\\alpha}/(2-\\alpha) & \\xi \\le 1 \\\\
        W + S - e^{\\beta(1-\\xi)} (\\xi/\\beta + 1/\\beta^2) & \\xi > 1. \\end{cases}

    Examples
    --------
    >>> round(two_branch_pressure_share(0.0, 1.4), 3)   # the paper's p_w ~ 0.29 p
    0.29
    """
    if alpha >= 2 or beta <= 0:
        return float("nan")
    W, S = 1.0 / (2 - alpha), (1 + beta) / beta**2
    if xi <= 0:
        return 0.0
    if xi <= 1:
        return float(xi ** (2 - alpha) / (2 - alpha) / (W + S))
    return float((W + S - np.exp(beta * (1 - xi)) * (xi / beta + 1 / beta**2)) / (W + S))


# ------------------------------------------------------------------ fits
@dataclass
class FitResult:
    """One fit: values, bootstrap uncertainties, range and likelihood.

    Attributes
    ----------
    model : str
    params : dict
        Fitted values (NaN where undefined).
    stderr : dict
        Bootstrap standard deviations.
    ci : dict
        2.5--97.5 % bootstrap percentile intervals.
    fit_range : (lo, hi)
        Range of ``x = N/<N>`` used (``hi`` may be inf).
    n_used : int
        Contacts in the fit range.
    n_boot : int
        Bootstrap resamples that gave a defined fit.
    seed : int
    log_likelihood, aic : float
        Unbinned, on the fit range (NaN if undefined).
    n_params : int
    defined : bool
    message : str
    derived : dict
        Quantities computed from the parameters (e.g. Eq. 4's k, Eq. 5's check).
    derived_stderr : dict
        Their bootstrap standard deviations.
    warnings : list of str
        Why the fit may mislead: too few contacts in its range, or a sample
        without a load-bearing network (module docstring); each was also
        emitted as a :class:`UserWarning`.
    """

    model: str
    params: dict[str, float]
    stderr: dict[str, float]
    ci: dict[str, tuple[float, float]]
    fit_range: tuple[float, float]
    n_used: int
    n_boot: int
    seed: int
    log_likelihood: float
    aic: float
    n_params: int
    defined: bool
    message: str = ""
    derived: dict[str, float] = field(default_factory=dict)
    derived_stderr: dict[str, float] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)

    def __getitem__(self, key: str) -> float:
        return self.params[key]

    def pdf(self, x: ArrayLike) -> NDArray[np.float64]:
        """The fitted density as it should be compared with :func:`histogram`
        (normalised on all contacts of the sample)."""
        xs = np.asarray(x, dtype=float)
        p = self.params
        if self.model == "exponential_tail":
            return p["amplitude"] * np.exp(-p["beta"] * xs)
        if self.model == "power_law":
            return p["amplitude"] * np.power(xs, -p["alpha"])
        if self.model == "mueth":
            return mueth_pdf(xs, p["a"], p["b"], p["beta"])
        if self.model == "two_branch":
            return two_branch_pdf(xs, p["alpha"], p["beta"], p["k"])
        if self.model == "exponential":
            return p["amplitude"] * np.exp(-xs / p["scale"])
        raise ContactoptError(f"FitResult.pdf: unknown model {self.model!r}")

    def as_dict(self) -> dict[str, Any]:
        return {
            "model": self.model, "params": self.params, "stderr": self.stderr,
            "ci": {k: list(v) for k, v in self.ci.items()}, "fit_range": list(self.fit_range),
            "n_used": self.n_used, "n_boot": self.n_boot, "seed": self.seed,
            "log_likelihood": self.log_likelihood, "aic": self.aic, "n_params": self.n_params,
            "defined": self.defined, "message": self.message, "derived": self.derived,
            "derived_stderr": self.derived_stderr, "warnings": list(self.warnings),
        }


# A model estimator maps the normalised sample to (params, log-likelihood,
# n_used) or raises _Undefined with the reason.
_Estimator = Callable[[NDArray[np.float64]], tuple[dict[str, float], float, int]]


class _Undefined(Exception):
    """A fit that the data cannot define (carries the reason)."""


def _bootstrap(
    model: str,
    x: NDArray[np.float64],
    estimate: _Estimator,
    fit_range: tuple[float, float],
    n_params: int,
    n_boot: int,
    seed: int,
    derive: Callable[[dict[str, float]], dict[str, float]] | None = None,
) -> FitResult:
    """Fit, then refit on ``n_boot`` seeded resamples renormalised by their mean."""
    try:
        params, loglik, n_used = estimate(x)
    except _Undefined as why:
        return FitResult(model, {}, {}, {}, fit_range, 0, 0, seed, float("nan"), float("nan"), n_params,
                         False, f"{model} fit undefined: {why}")
    rng = np.random.default_rng(seed)
    samples: dict[str, list[float]] = {k: [] for k in params}
    for _ in range(n_boot):
        xb = x[rng.integers(0, x.size, x.size)]
        xb = xb / xb.mean()
        try:
            pb, _, _ = estimate(xb)
        except _Undefined:
            continue
        for k in params:
            samples[k].append(pb[k])
    n_ok = len(next(iter(samples.values()))) if samples else 0
    stderr = {k: float(np.std(v, ddof=1)) if len(v) > 1 else float("nan") for k, v in samples.items()}
    ci = {k: (float(np.percentile(v, 2.5)), float(np.percentile(v, 97.5))) if v else (float("nan"),) * 2
          for k, v in samples.items()}
    msg = "" if n_ok == n_boot else f"{n_boot - n_ok} of {n_boot} bootstrap resamples gave no defined fit"
    res = FitResult(model, params, stderr, ci, fit_range, n_used, n_ok, seed, loglik,
                    2.0 * n_params - 2.0 * loglik, n_params, True, msg)
    if derive is not None:
        res.derived = derive(params)
        boot = [derive({k: samples[k][b] for k in params}) for b in range(n_ok)]
        res.derived_stderr = {k: float(np.std([d[k] for d in boot], ddof=1)) if n_ok > 1 else float("nan")
                              for k in res.derived}
    return res


def _check_x(x: ArrayLike | ForceSample) -> NDArray[np.float64]:
    xs = x.x if isinstance(x, ForceSample) else np.asarray(x, dtype=float)
    if xs.ndim != 1 or xs.size == 0:
        raise ContactoptError(f"fit: expected a non-empty 1-D array of N/<N>, got shape {xs.shape}")
    if not np.all(np.isfinite(xs)) or np.any(xs < 0):
        raise ContactoptError("fit: N/<N> must be finite and >= 0; use force_sample() to build the sample")
    return xs


def _with_warnings(res: FitResult, x: ArrayLike | ForceSample, counts: dict[str, int]) -> FitResult:
    """Record in ``res.warnings``, and emit as UserWarnings, why the fit may mislead (module docstring):
    the sample's own warnings, and fewer than ``MIN_FIT_CONTACTS`` of any of ``counts`` (a defined fit)."""
    notes = list(x.warnings) if isinstance(x, ForceSample) else []
    if res.defined:
        notes += [f"{n} {what} (fewer than {MIN_FIT_CONTACTS}): the exponent's relative error is about "
                  f"1/sqrt(n) = {1 / np.sqrt(max(n, 1)):.0%}" for what, n in counts.items() if n < MIN_FIT_CONTACTS]
    for note in notes:
        warnings.warn(f"{res.model} fit: {note}", UserWarning, stacklevel=3)
    res.warnings = notes
    return res


def _check_args(x_min: float, n_boot: int) -> None:
    if not (0 < x_min < 1):
        raise ContactoptError(f"fit: x_min must be in (0, 1), got {x_min}")
    if n_boot < 0:
        raise ContactoptError(f"fit: n_boot must be >= 0, got {n_boot}")


def fit_exponential_tail(
    x: ArrayLike | ForceSample, x0: float = 1.0, n_boot: int = N_BOOT, seed: int = 0
) -> FitResult:
    """Exponent beta of the tail ``P ~ exp(-beta x)`` for ``x > x0`` (Eq. 1).

    Notes
    -----
    The conditional density on ``x > x0`` is ``beta exp(-beta (x - x0))``,
    whose maximum-likelihood estimate is ``beta = 1 / mean(x - x0)``.
    ``amplitude`` is set so that ``amplitude exp(-beta x)`` matches
    :func:`histogram` densities: ``(n_tail / n) beta exp(beta x0)``.
    Undefined with fewer than two contacts above ``x0`` (e.g. all forces equal
    to the mean).
    """
    xs = _check_x(x)
    if n_boot < 0:
        raise ContactoptError(f"fit: n_boot must be >= 0, got {n_boot}")

    def est(v: NDArray[np.float64]) -> tuple[dict[str, float], float, int]:
        t = v[v > x0 + TIE_TOL] - x0
        if t.size < 2:
            raise _Undefined(f"{t.size} contact(s) with N/<N> > {x0:g}; need at least 2 "
                             "(are all forces equal to the mean?)")
        m = float(t.mean())
        beta = 1.0 / m
        return ({"beta": beta, "amplitude": float(t.size / v.size * beta * np.exp(beta * x0))},
                t.size * (np.log(beta) - 1.0), int(t.size))

    res = _bootstrap("exponential_tail", xs, est, (x0, float("inf")), 1, n_boot, seed)
    return _with_warnings(res, x, {f"contacts with N/<N> > {x0:g}": res.n_used})


def _log_w(alpha: float, lo: float, hi: float) -> float:
    """``ln int_lo^hi x^-alpha dx`` (stable near alpha = 1)."""
    t = (1.0 - alpha) * (np.log(hi) - np.log(lo))
    ratio = 1.0 if abs(t) < 1e-12 else float(np.expm1(t) / t)
    return float((1.0 - alpha) * np.log(lo) + np.log(np.log(hi / lo)) + np.log(ratio))


def fit_power_law(
    x: ArrayLike | ForceSample, x_min: float = X_MIN, x_max: float = 1.0, n_boot: int = N_BOOT, seed: int = 0
) -> FitResult:
    """Exponent alpha of the weak branch ``P ~ x^-alpha`` on ``[x_min, x_max)``.

    Notes
    -----
    Truncated power law, normalised on the range,
    ``ln L = -alpha sum ln x - n ln int_{x_min}^{x_max} x^-alpha dx``, maximised
    over alpha in [-10, 10]. alpha = 0 is a uniform weak branch.
    ``amplitude = (n_range / n) / int x^-alpha dx`` matches :func:`histogram`.
    """
    xs = _check_x(x)
    _check_args(x_min, n_boot)

    def est(v: NDArray[np.float64]) -> tuple[dict[str, float], float, int]:
        w = v[(v >= x_min) & (v < x_max - TIE_TOL)]
        if w.size < 2:
            raise _Undefined(f"{w.size} contact(s) with {x_min:g} <= N/<N> < {x_max:g}; need at least 2 "
                             "(are all forces equal to the mean?)")
        s = float(np.log(w).sum())

        def nll(a: float) -> float:
            return a * s + w.size * _log_w(a, x_min, x_max)

        opt = so.minimize_scalar(nll, bounds=(-10.0, 10.0), method="bounded", options={"xatol": 1e-10})
        a = float(opt.x)
        return ({"alpha": a, "amplitude": float(w.size / v.size / np.exp(_log_w(a, x_min, x_max)))},
                -float(opt.fun), int(w.size))

    res = _bootstrap("power_law", xs, est, (x_min, x_max), 1, n_boot, seed)
    return _with_warnings(res, x, {f"contacts with {x_min:g} <= N/<N> < {x_max:g}": res.n_used})


def _log_mueth_norm(b: float, beta: float, lo: float) -> float:
    """``ln int_lo^inf (1 - b e^{-x^2}) e^{-beta x} dx``."""
    e = np.exp(-beta * lo) / beta
    j = 0.5 * np.sqrt(np.pi) * sps.erfcx(lo + 0.5 * beta) * np.exp(-lo * lo - beta * lo)
    return float(np.log(e - b * j))


def _newton_2d(
    fun: Callable[[NDArray[np.float64]], tuple[float, NDArray[np.float64]]],
    x0: NDArray[np.float64],
    bounds: list[tuple[float, float]],
    max_iter: int = 30,
) -> tuple[NDArray[np.float64], float] | None:
    """Damped Newton from a nearby start (Hessian by forward differences of the
    analytic gradient, Armijo backtracking); None unless it converges strictly
    inside ``bounds``. Used for bootstrap refits, which start at the full
    sample's optimum, where it needs a few steps and no BLAS-threaded solver."""
    lo, hi = np.array([b[0] for b in bounds]), np.array([b[1] for b in bounds])
    x = np.asarray(x0, dtype=float).copy()
    f, g = fun(x)
    for _ in range(max_iter):
        h = 1e-6 * np.maximum(1.0, np.abs(x))
        H = np.empty((2, 2))
        for k in range(2):
            e = np.zeros(2)
            e[k] = h[k]
            H[:, k] = (fun(x + e)[1] - g) / h[k]
        H = 0.5 * (H + H.T)
        if H[0, 0] <= 0 or np.linalg.det(H) <= 0:
            return None
        step = -np.linalg.solve(H, g)
        t = 1.0
        while t > 1e-8:
            xn = x + t * step
            if np.all(xn > lo) and np.all(xn < hi):
                fn, gn = fun(xn)
                if fn <= f + 1e-4 * t * float(g @ step):
                    break
            t *= 0.5
        else:
            return None
        x, f, g = xn, fn, gn
        if float(np.max(np.abs(t * step))) < 1e-10 * max(1.0, float(np.max(np.abs(x)))):
            return x, f
    return None


def fit_mueth(
    x: ArrayLike | ForceSample, x_min: float = X_MIN, n_boot: int = N_BOOT, seed: int = 0
) -> FitResult:
    """Mueth et al.'s form ``f(x) = a (1 - b e^{-x^2}) e^{-beta x}`` (Eq. 2) on ``x >= x_min``.

    Notes
    -----
    Maximum likelihood over ``b <= 1`` (the density must stay >= 0 at
    ``x = 0``) and ``beta > 0``; the normalisation on ``[x_min, inf)`` is

    .. math::  Z = e^{-\\beta x_m}/\\beta - b\\,\\tfrac{\\sqrt\\pi}{2}\\,
               \\mathrm{erfcx}(x_m + \\beta/2)\\, e^{-x_m^2 - \\beta x_m},

    and ``a = (n_range/n) / Z`` (so that f matches :func:`histogram`). The paper
    fitted b = 0.6, beta = 1.35 (Fig. 5).
    """
    xs = _check_x(x)
    _check_args(x_min, n_boot)

    start = [np.array([0.5, 1.4]), np.array([0.0, 1.0])]

    def est(v: NDArray[np.float64]) -> tuple[dict[str, float], float, int]:
        w = v[v >= x_min]
        if w.size < 3:
            raise _Undefined(f"{w.size} contact(s) with N/<N> >= {x_min:g}; need at least 3")
        if np.ptp(w) < TIE_TOL:
            raise _Undefined("all forces are equal: a two-parameter density cannot be fitted")
        g = np.exp(-w * w)
        sx = float(w.sum())
        n = w.size
        e_lo = np.exp(-x_min * x_min)

        def nll(p: NDArray[np.float64]) -> tuple[float, NDArray[np.float64]]:
            b, beta = float(p[0]), float(p[1])
            inner = 1.0 - b * g
            if np.any(inner <= 0):
                return 1e300, np.zeros(2)
            eb = np.exp(-beta * x_min)
            j = 0.5 * np.sqrt(np.pi) * sps.erfcx(x_min + 0.5 * beta) * e_lo * eb
            z = eb / beta - b * j
            dj = -(0.5 * e_lo * eb - 0.5 * beta * j)
            dz_db = -j
            dz_dbeta = -x_min * eb / beta - eb / beta**2 - b * dj
            f = -(float(np.log(inner).sum()) - beta * sx - n * np.log(z))
            grad = np.array([float((g / inner).sum()) + n * dz_db / z, sx + n * dz_dbeta / z])
            return f, grad

        bounds = [(-20.0, 1.0 - 1e-9), (1e-3, 50.0)]
        found = _newton_2d(nll, start[0], bounds) if len(start) == 1 else None
        if found is None:
            best = None
            for x0 in start:
                opt = so.minimize(nll, x0, jac=True, method="L-BFGS-B", bounds=bounds)
                if best is None or opt.fun < best.fun:
                    best = opt
            assert best is not None
            found = (best.x, float(best.fun))
        if len(start) > 1:  # the first call is the full sample: bootstrap refits start at its optimum
            start[:] = [found[0].copy()]
        b, beta = float(found[0][0]), float(found[0][1])
        a = n / v.size / np.exp(_log_mueth_norm(b, beta, x_min))
        return {"a": float(a), "b": b, "beta": beta}, -found[1], int(n)

    res = _bootstrap("mueth", xs, est, (x_min, float("inf")), 2, n_boot, seed)
    if res.defined and res.params["b"] > 1 - 1e-6:
        note = "b is at its bound 1 (f(0) = 0): the data fall towards N = 0 faster than Eq. 2 allows"
        res.message = f"{res.message}; {note}" if res.message else note
    return _with_warnings(res, x, {f"contacts with N/<N> >= {x_min:g}": res.n_used})


def _two_branch_derived(p: dict[str, float]) -> dict[str, float]:
    a, b = p["alpha"], p["beta"]
    lhs, rhs = b * b, (1 - a) * (2 - a)
    return {
        "k_eq4": two_branch_k(a, b),
        "eq5_beta_squared": lhs,
        "eq5_rhs": rhs,
        "eq5_relative_residual": (lhs - rhs) / rhs if rhs > 0 else float("nan"),
        "eq5_beta": two_branch_unit_mean_beta(a),
    }


def fit_two_branch(
    x: ArrayLike | ForceSample, x_min: float = X_MIN, n_boot: int = N_BOOT, seed: int = 0
) -> FitResult:
    """The two-branch form of Eqs. 3-4, fitted jointly on ``x >= x_min``.

    Notes
    -----
    The density ``k' x^-alpha`` (x < 1), ``k' e^{beta (1-x)}`` (x >= 1),
    continuous at 1 and normalised on ``[x_min, inf)``:
    ``1/k' = int_{x_min}^1 x^-alpha dx + 1/beta``. With the sufficient
    statistics ``S_w = sum_{x<1} ln x`` and ``T_s = sum_{x>=1} (x - 1)``,
    ``ln L = n ln k' - alpha S_w - beta T_s``. For fixed alpha the optimal
    beta solves ``T_s W beta^2 + T_s beta - n = 0`` (``W = int_{x_min}^1
    x^-alpha dx``), so the profile likelihood is maximised over alpha in
    [-10, 10] alone. ``k`` is the amplitude matching
    :func:`histogram` (``k' n_range/n``); ``derived`` holds Eq. 4's k (on
    [0, inf)), and the Eq. 5 check ``beta^2`` against ``(1-alpha)(2-alpha)``
    with their bootstrap spreads in ``derived_stderr``.
    """
    xs = _check_x(x)
    _check_args(x_min, n_boot)

    def est(v: NDArray[np.float64]) -> tuple[dict[str, float], float, int]:
        w = v[v >= x_min]
        weak = w < 1 - TIE_TOL
        n_w, n_s = int(weak.sum()), int((~weak).sum())
        if n_w < 2 or n_s < 2:
            raise _Undefined(f"{n_w} weak and {n_s} strong contact(s) in the range; need at least 2 of each "
                             "(are all forces equal to the mean?)")
        s_w = float(np.log(w[weak]).sum())
        t_s = float((w[~weak] - 1).sum())
        if t_s <= 0:
            raise _Undefined("the strong contacts all have N = <N>: no exponential tail to fit")
        n = w.size

        def beta_of(a: float) -> float:
            # d ln L / d beta = 0:  T_s W beta^2 + T_s beta - n = 0, W = int_{x_min}^1 x^-alpha dx
            wa = np.exp(_log_w(a, x_min, 1.0))
            return float(2 * n / (t_s + np.sqrt(t_s * t_s + 4 * t_s * wa * n)))

        def nll(a: float) -> float:
            b = beta_of(a)
            return float(n * np.log(np.exp(_log_w(a, x_min, 1.0)) + 1.0 / b) + a * s_w + b * t_s)

        opt = so.minimize_scalar(nll, bounds=(-10.0, 10.0), method="bounded", options={"xatol": 1e-10})
        a = float(opt.x)
        b = beta_of(a)
        k = n / v.size / (np.exp(_log_w(a, x_min, 1.0)) + 1.0 / b)
        return {"alpha": a, "beta": b, "k": float(k)}, -float(opt.fun), int(n)

    res = _bootstrap("two_branch", xs, est, (x_min, float("inf")), 2, n_boot, seed, derive=_two_branch_derived)
    in_range = xs[xs >= x_min]
    n_weak = int(np.sum(in_range < 1 - TIE_TOL))
    return _with_warnings(res, x, {f"weak contacts with {x_min:g} <= N/<N> < 1": n_weak,
                                   "strong contacts with N/<N> >= 1": int(in_range.size - n_weak)})


def fit_exponential(
    x: ArrayLike | ForceSample, x_min: float = X_MIN, n_boot: int = N_BOOT, seed: int = 0
) -> FitResult:
    """A single exponential ``P ~ exp(-x / scale)`` on ``x >= x_min`` (the q-model's
    prediction; the baseline of :func:`compare_models`). MLE ``scale = mean(x - x_min)``."""
    xs = _check_x(x)
    _check_args(x_min, n_boot)

    def est(v: NDArray[np.float64]) -> tuple[dict[str, float], float, int]:
        w = v[v >= x_min]
        if w.size < 2 or np.ptp(w) < TIE_TOL:
            raise _Undefined(f"{w.size} contact(s) with N/<N> >= {x_min:g} and no spread")
        s = float((w - x_min).mean())
        amp = w.size / v.size / s * np.exp(x_min / s)
        return {"scale": s, "amplitude": float(amp)}, -w.size * (np.log(s) + 1.0), int(w.size)

    res = _bootstrap("exponential", xs, est, (x_min, float("inf")), 1, n_boot, seed)
    return _with_warnings(res, x, {f"contacts with N/<N> >= {x_min:g}": res.n_used})


@dataclass
class ModelComparison:
    """AIC comparison of whole-range models on the same contacts.

    Attributes
    ----------
    criterion : str
    fits : dict of FitResult
    aic, delta_aic : dict of float
        AIC and AIC minus the best AIC, per model (NaN if undefined).
    best : str or None
    indistinguishable : list of str
        Models within 2 AIC units of the best.
    message : str
    """

    criterion: str
    fits: dict[str, FitResult]
    aic: dict[str, float]
    delta_aic: dict[str, float]
    best: str | None
    indistinguishable: list[str]
    message: str

    def as_dict(self) -> dict[str, Any]:
        return {"criterion": self.criterion, "aic": self.aic, "delta_aic": self.delta_aic, "best": self.best,
                "indistinguishable": self.indistinguishable, "message": self.message}


def compare_models(
    x: ArrayLike | ForceSample, x_min: float = X_MIN, n_boot: int = N_BOOT, seed: int = 0
) -> ModelComparison:
    """Compare the exponential, Mueth (Eq. 2) and two-branch (Eq. 3) densities by AIC.

    All three are normalised on ``[x_min, inf)`` and evaluated on the same
    contacts, so their likelihoods are comparable: ``AIC = 2 k - 2 ln L``.
    """
    fits = {
        "exponential": fit_exponential(x, x_min, n_boot, seed),
        "mueth": fit_mueth(x, x_min, n_boot, seed),
        "two_branch": fit_two_branch(x, x_min, n_boot, seed),
    }
    aic = {k: f.aic for k, f in fits.items()}
    ok = {k: v for k, v in aic.items() if np.isfinite(v)}
    if not ok:
        return ModelComparison(f"AIC = 2k - 2 ln L (unbinned, N/<N> >= {x_min:g})", fits, aic,
                               {k: float("nan") for k in aic}, None, [],
                               "no model could be fitted: " + "; ".join(f.message for f in fits.values()))
    best = min(ok, key=lambda k: ok[k])
    delta = {k: (v - ok[best]) if np.isfinite(v) else float("nan") for k, v in aic.items()}
    close = [k for k, v in delta.items() if k != best and np.isfinite(v) and v < 2.0]
    msg = f"best: {best}" + (f"; within 2 AIC units: {', '.join(close)}" if close else "")
    return ModelComparison(f"AIC = 2k - 2 ln L (unbinned, N/<N> >= {x_min:g})", fits, aic, delta, best, close, msg)


# ------------------------------------------------------------- weak/strong
@dataclass
class WeakStrong:
    """Weak/strong partition at ``N = xi <N>``.

    Attributes
    ----------
    xi : float
    n_weak, n_strong : int
    weak_fraction : float
    pressure_share : float
        Measured ``sum_{weak} N / sum N`` (the ratio of Eq. 9's integrals on
        the data; the branch lengths enter in :mod:`contactopt.stress`).
    predicted_eq9 : float
        Paper's Eq. 9 (:func:`two_branch_weak_moment`) from the given alpha,
        beta (NaN without them, or xi != 1).
    predicted_general : float
        :func:`two_branch_pressure_share` at xi from alpha, beta.
    alpha, beta : float
        The exponents used for the predictions.
    message : str
    """

    xi: float
    n_weak: int
    n_strong: int
    weak_fraction: float
    pressure_share: float
    predicted_eq9: float
    predicted_general: float
    alpha: float
    beta: float
    message: str = ""

    def as_dict(self) -> dict[str, Any]:
        return dict(self.__dict__)


def weak_strong(
    x: ArrayLike | ForceSample, xi: float = 1.0, alpha: float | None = None, beta: float | None = None
) -> WeakStrong:
    """Fraction of weak contacts and their share of ``sum N``, measured and predicted.

    Parameters
    ----------
    x : array_like or ForceSample
        ``N/<N>``.
    xi : float
        Threshold in units of ``<N>``.
    alpha, beta : float, optional
        Exponents for the predictions (e.g. from :func:`fit_power_law` and
        :func:`fit_exponential_tail`).
    """
    xs = _check_x(x)
    if not (np.isfinite(xi) and xi >= 0):
        raise ContactoptError(f"weak_strong: xi must be >= 0 and finite, got {xi}")
    weak = xs < xi - TIE_TOL
    n_w = int(weak.sum())
    share = float(xs[weak].sum() / xs.sum())
    a = float("nan") if alpha is None else float(alpha)
    b = float("nan") if beta is None else float(beta)
    msg = ""
    if n_w == 0:
        msg = f"no contact has N < {xi:g} <N>: the weak network is empty"
    if not (np.isfinite(a) and np.isfinite(b)):
        msg = (msg + "; " if msg else "") + "no alpha/beta given (or their fits are undefined): no prediction"
        pred9 = pred = float("nan")
    else:
        pred9 = two_branch_weak_moment(a, b) if xi == 1.0 else float("nan")
        pred = two_branch_pressure_share(a, b, xi)
    return WeakStrong(float(xi), n_w, int(xs.size - n_w), n_w / xs.size, share, pred9, pred, a, b, msg)


def strong_network(
    network: ContactNetwork, sample: ForceSample, xi: float = 1.0
) -> dict[str, Any]:
    """Connectivity of the strong network (contacts of the sample with ``N >= xi <N>``).

    The graph has the particles as nodes and the strong particle--particle
    contacts as edges (networkx). Strong wall contacts are not edges (a wall
    would join every chain that touches it); they tell which walls each chain
    reaches.

    Returns
    -------
    dict
        ``n_strong_contacts``, ``n_strong_wall_contacts``, ``n_particles``
        (particles with a strong contact), ``n_components``,
        ``largest_particles``, ``largest_contacts`` (particles and edges of the
        largest connected component), ``largest_chain_length`` (its diameter:
        the most contacts on a shortest path between two of its particles, a
        two-sweep lower bound, exact on trees), ``largest_fraction`` (its share of the
        strong particle--particle contacts), ``largest_walls`` (names of the
        walls its particles touch through strong contacts), ``largest_extent``
        (bounding-box size of its centres, per axis), ``component_sizes`` (in
        particles, largest first, at most 20).
    """
    strong = sample.contacts[sample.x >= xi - TIE_TOL]
    pairs = network.pairs[strong]
    wall = pairs[:, 0] >= network.n_particles
    g: nx.Graph = nx.Graph()
    g.add_edges_from(map(tuple, pairs[~wall].tolist()))
    g.add_nodes_from(pairs[wall, 1].tolist())
    comps = sorted(nx.connected_components(g), key=len, reverse=True)
    out: dict[str, Any] = {
        "xi": float(xi), "n_strong_contacts": int(strong.size), "n_strong_wall_contacts": int(wall.sum()),
        "n_particles": g.number_of_nodes(), "n_components": len(comps),
        "component_sizes": [len(c) for c in comps[:20]],
    }
    if not comps:
        out.update(largest_particles=0, largest_contacts=0, largest_chain_length=0, largest_fraction=float("nan"),
                   largest_walls=[], largest_extent=[0.0] * network.dim)
        return out
    big = comps[0]
    sub = g.subgraph(big)
    n_edges = sub.number_of_edges()
    nodes = np.fromiter(big, dtype=np.int64)
    in_big = np.isin(pairs[wall, 1], nodes)
    walls = sorted({network.boundaries[b - network.n_particles].name for b in pairs[wall, 0][in_big]})
    xyz = network.positions[nodes]
    out.update(
        largest_particles=len(big), largest_contacts=int(n_edges),
        largest_chain_length=int(nx.approximation.diameter(sub, seed=0)) if len(big) > 1 else 0,
        largest_fraction=n_edges / max(int((~wall).sum()), 1), largest_walls=walls,
        largest_extent=np.ptp(xyz, axis=0).tolist(),
    )
    return out
