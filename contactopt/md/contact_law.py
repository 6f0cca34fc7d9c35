"""Soft-contact force laws for the MD engine.

Conventions (docs/design.md section 2)
---------------------------------
For a contact between bodies i and j the unit normal ``n`` points from i to j,
the overlap is ``delta = R_i + R_j - |x_j - x_i| > 0`` (wall: ``R_j`` minus the
centre's distance to the wall) and ``u`` is the velocity of j relative to i at
the contact point, so ``u_n = u . n > 0`` separates. The force returned is the
force **on j**; ``f_n = f . n >= 0`` is compressive (it pushes j away from i).

Normal laws
-----------
* ``"linear"`` (Hooke with a dashpot): ``f_n = k_n delta - c_n u_n`` with
  ``c_n = 2 zeta sqrt(m_eff k_n)`` and ``m_eff = m_i m_j / (m_i + m_j)`` (wall:
  ``m_j``). Solving the damped oscillator until the overlap returns to zero
  gives the closed form

  .. math:: e_n = \\exp\\left(-\\frac{\\pi \\zeta}{\\sqrt{1-\\zeta^2}}\\right),
            \\qquad \\zeta = \\frac{-\\ln e_n}{\\sqrt{\\pi^2 + \\ln^2 e_n}},
            \\qquad t_c = \\frac{\\pi}{\\omega_0 \\sqrt{1-\\zeta^2}},
            \\quad \\omega_0 = \\sqrt{k_n / m_{eff}},

  so ``e_n`` is met exactly for every pair, whatever its masses.
* ``"hertz"`` with the damping of Tsuji, Tanaka & Ishida, Powder Technol. 71,
  239 (1992), doi:10.1016/0032-5910(92)88030-L:
  ``f_n = k delta^{3/2} - beta sqrt(m_eff k) delta^{1/4} u_n`` with
  ``k = (4/3) E* sqrt(R_eff)``, ``E*`` the effective modulus (``k_n`` holds E*
  for this law) and ``R_eff = R_i R_j / (R_i + R_j)`` (wall: ``R_j``). The
  restitution then depends on ``beta`` only (the equation is invariant under
  the scaling ``delta -> A delta``, ``t -> A^{-1/4} t``), and
  :func:`hertz_damping` finds ``beta(e_n)`` by integrating the dimensionless
  collision ``s'' = -s^{3/2} - beta s^{1/4} s'``, ``s(0) = 0``, ``s'(0) = 1``,
  to ``s = 0``; reference values: ``beta(0.2) = 1.0195``, ``beta(0.5) = 0.4818``,
  ``beta(0.9) = 0.07495`` (rounded; computed by that function). The elastic
  contact time is ``t_c = (4/5) B(2/5, 1/2) delta_max / v`` with
  ``delta_max = (5 m_eff v^2 / (4 k))^{2/5}``.

Both normal forces are left unclipped, so a fast separation can end with a
small tension; the closed forms above assume this (the contact ends when the
overlap returns to zero).

Tangential laws
---------------
* ``"spring"`` (Cundall & Strack, Geotechnique 29, 47 (1979),
  doi:10.1680/geot.1979.29.1.47): an elastic spring ``xi`` per contact, kept in
  the global frame. Each step it is turned back into the current tangent plane
  (its length kept), incremented by ``u_t dt``, and
  ``f_t = -k_t xi - gamma_t u_t`` with ``k_t = kt_ratio k_n`` (Hertz:
  ``kt_ratio * 3/2 k delta^{1/2}``, the normal tangent stiffness) and
  ``gamma_t = damping_t * c_n``. When ``|f_t| > mu max(f_n, 0)`` the force is
  scaled back onto the Coulomb cone and the spring is reset to
  ``xi = -(f_t + gamma_t u_t) / k_t`` (the LAMMPS ``hooke/history`` rule).
  The history vanishes when the contact opens.
* ``"viscous"`` (the paper's regularised Coulomb law):
  ``f_t = -min(gamma_t |u_t|, mu max(f_n, 0)) u_t / |u_t|`` with
  ``gamma_t = viscous_t * 2 sqrt(m_eff k)`` with ``k`` the normal tangent
  stiffness (``k_n``, or ``3/2 k delta^{1/2}`` for Hertz); no history.
* ``"none"``: frictionless.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import lru_cache
from typing import Any

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp
from scipy.optimize import brentq
from scipy.special import beta as beta_fn

from ..errors import OptionError

__all__ = [
    "ContactLaw",
    "NORMAL_LAWS",
    "TANGENTIAL_LAWS",
    "linear_damping_ratio",
    "linear_restitution",
    "hertz_damping",
    "hertz_restitution",
    "contact_time",
    "contact_forces",
]

NORMAL_LAWS = ("linear", "hertz")
TANGENTIAL_LAWS = ("none", "spring", "viscous")

# layout of the parameter vector that the kernels read
P_NORMAL, P_KN, P_DAMP, P_MU, P_TANG, P_KT, P_GT = range(7)
N_PARAMS = 7


def linear_damping_ratio(e_n: float) -> float:
    """Damping ratio ``zeta`` of the linear law that gives restitution ``e_n``.

    ``zeta = -ln e_n / sqrt(pi^2 + ln^2 e_n)`` (module docstring); 0 for ``e_n = 1``.
    """
    if e_n >= 1.0:
        return 0.0
    le = math.log(e_n)
    return -le / math.sqrt(math.pi**2 + le**2)


def linear_restitution(zeta: float) -> float:
    """Restitution ``exp(-pi zeta / sqrt(1 - zeta^2))`` of the linear law (``zeta < 1``)."""
    return math.exp(-math.pi * zeta / math.sqrt(1.0 - zeta**2))


def hertz_restitution(beta: float) -> float:
    """Restitution of the damped Hertz law for the dimensionless damping ``beta``.

    Integrates ``s'' = -s^{3/2} - beta s^{1/4} s'`` from ``s = 0``, ``s' = 1``
    until ``s`` returns to 0 and returns ``-s'`` there.
    """
    if beta == 0.0:
        return 1.0

    def rhs(_t: float, y: NDArray[np.float64]) -> list[float]:
        s = max(y[0], 0.0)
        return [y[1], -(s**1.5) - beta * s**0.25 * y[1]]

    def back(_t: float, y: NDArray[np.float64]) -> float:
        return float(y[0])

    back.terminal = True  # type: ignore[attr-defined]
    back.direction = -1  # type: ignore[attr-defined]
    sol = solve_ivp(rhs, (0.0, 30.0), [0.0, 1.0], events=back, rtol=1e-10, atol=1e-12, method="DOP853")
    if not sol.t_events[0].size:
        return 0.0
    return float(-sol.y_events[0][0][1])


@lru_cache(maxsize=64)
def hertz_damping(e_n: float) -> float:
    """Dimensionless damping ``beta`` of the Tsuji--Hertz law giving restitution ``e_n``.

    Root of ``hertz_restitution(beta) = e_n``, bracketed in [0, 5] (at
    ``beta = 5`` the collision is overdamped: the overlap never returns to zero).
    """
    if e_n >= 1.0:
        return 0.0
    return float(brentq(lambda b: hertz_restitution(b) - e_n, 0.0, 5.0, xtol=1e-10))


@dataclass(frozen=True)
class ContactLaw:
    """Parameters of one contact law (particle--particle or particle--wall).

    Parameters
    ----------
    normal : {"linear", "hertz"}
        Normal law (module docstring).
    k_n : float
        Linear: spring constant [N/m] (2D: per unit thickness). Hertz: the
        effective modulus ``E*`` [Pa], ``k = (4/3) E* sqrt(R_eff)``.
    e_n : float
        Normal restitution coefficient, in (0, 1].
    mu : float
        Coulomb friction coefficient (>= 0).
    tangential : {"spring", "viscous", "none"}
        Tangential law.
    kt_ratio : float
        ``k_t / k_n`` of the spring law (2/7 makes the tangential and normal
        oscillation periods of a sphere equal).
    damping_t : float
        Tangential damping of the spring law, ``gamma_t / c_n`` (default 1/2, the
        LAMMPS ``hooke/history`` choice ``gamma_t = gamma_n / 2``; without it the
        tangential springs ring for ever).
    viscous_t : float
        Viscous law: ``gamma_t`` in units of ``2 sqrt(m_eff k_n)``.

    Raises
    ------
    OptionError
        For an unknown law name or an out-of-range coefficient.
    """

    normal: str = "linear"
    k_n: float = 1.0e6
    e_n: float = 0.2
    mu: float = 0.4
    tangential: str = "spring"
    kt_ratio: float = 2.0 / 7.0
    damping_t: float = 0.5
    viscous_t: float = 1.0

    def __post_init__(self) -> None:
        if self.normal not in NORMAL_LAWS:
            raise OptionError(f"ContactLaw.normal: unknown law {self.normal!r}; expected one of {NORMAL_LAWS}")
        if self.tangential not in TANGENTIAL_LAWS:
            raise OptionError(
                f"ContactLaw.tangential: unknown law {self.tangential!r}; expected one of {TANGENTIAL_LAWS}"
            )
        if not (math.isfinite(self.k_n) and self.k_n > 0):
            raise OptionError(f"ContactLaw.k_n: must be positive and finite, got {self.k_n}")
        if not (0.0 < self.e_n <= 1.0):
            raise OptionError(f"ContactLaw.e_n: must be in (0, 1], got {self.e_n}")
        for name in ("mu", "kt_ratio", "damping_t", "viscous_t"):
            val = getattr(self, name)
            if not (math.isfinite(val) and val >= 0):
                raise OptionError(f"ContactLaw.{name}: must be >= 0 and finite, got {val}")

    @property
    def damping(self) -> float:
        """Dimensionless normal damping: ``2 zeta`` (linear) or ``beta`` (Hertz)."""
        if self.normal == "linear":
            return 2.0 * linear_damping_ratio(self.e_n)
        return hertz_damping(self.e_n)

    def params(self) -> NDArray[np.float64]:
        """The parameter vector the force kernels read (layout ``P_*`` in this module); computed once."""
        cached = self.__dict__.get("_params")
        if cached is not None:
            return cached
        p = np.zeros(N_PARAMS)
        p[P_NORMAL] = NORMAL_LAWS.index(self.normal)
        p[P_KN] = self.k_n
        p[P_DAMP] = self.damping
        p[P_MU] = self.mu if self.tangential != "none" else 0.0
        p[P_TANG] = TANGENTIAL_LAWS.index(self.tangential)
        p[P_KT] = self.kt_ratio
        p[P_GT] = self.damping_t if self.tangential == "spring" else self.viscous_t
        p.flags.writeable = False
        self.__dict__["_params"] = p
        return p

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


def contact_time(law: ContactLaw, m_eff: float, r_eff: float, v_ref: float) -> float:
    """Duration of a binary collision for this law.

    Linear: ``pi / (omega_0 sqrt(1 - zeta^2))`` (independent of ``v_ref``).
    Hertz: the elastic value ``(4/5) B(2/5, 1/2) delta_max / v_ref`` (module
    docstring), a lower bound of the damped one.
    """
    if law.normal == "linear":
        zeta = linear_damping_ratio(law.e_n)
        return math.pi / (math.sqrt(law.k_n / m_eff) * math.sqrt(1.0 - zeta**2))
    k = 4.0 / 3.0 * law.k_n * math.sqrt(r_eff)
    dmax = (5.0 * m_eff * v_ref**2 / (4.0 * k)) ** 0.4
    return 0.8 * float(beta_fn(0.4, 0.5)) * dmax / v_ref


def contact_forces(
    params: NDArray[np.float64],
    normal: NDArray[np.float64],
    overlap: NDArray[np.float64],
    u: NDArray[np.float64],
    m_eff: NDArray[np.float64],
    r_eff: NDArray[np.float64],
    xi: NDArray[np.float64],
    dt: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Vectorised contact forces (the numpy path).

    Parameters
    ----------
    params : (7,) float
        :meth:`ContactLaw.params`.
    normal : (k, d)
        Unit normals from i to j.
    overlap : (k,)
        Overlaps; contacts with ``overlap <= 0`` get no force and lose their history.
    u : (k, d)
        Velocity of j relative to i at the contact point.
    m_eff, r_eff : (k,)
        Effective masses and radii.
    xi : (k, d)
        Tangential spring of the previous step (not modified).
    dt : float
        Time step (spring increment ``u_t dt``).

    Returns
    -------
    f : (k, d)
        Force on j.
    f_n : (k,)
        Normal component ``f . n``.
    f_t : (k, d)
        Tangential force vector.
    xi_new : (k, d)
        Updated tangential spring.
    """
    k_c, d = normal.shape
    f_n = np.zeros(k_c)
    f_t = np.zeros((k_c, d))
    xi_new = np.zeros((k_c, d))
    on = overlap > 0.0
    if not np.any(on):
        return np.zeros((k_c, d)), f_n, f_t, xi_new
    n = normal[on]
    dl = overlap[on]
    uu = u[on]
    me = m_eff[on]
    u_n = np.sum(uu * n, axis=1)
    u_t = uu - u_n[:, None] * n
    if params[P_NORMAL] == 0:
        k = np.full(dl.shape, params[P_KN])
        c = params[P_DAMP] * np.sqrt(me * k)
        fn = k * dl - c * u_n
        kt = params[P_KT] * k
        k_tan = k
    else:
        k = 4.0 / 3.0 * params[P_KN] * np.sqrt(r_eff[on])
        sq = np.sqrt(dl)
        c = params[P_DAMP] * np.sqrt(me * k) * np.sqrt(sq)
        fn = k * dl * sq - c * u_n
        kt = params[P_KT] * 1.5 * k * sq
        k_tan = 1.5 * k * sq
    cap = params[P_MU] * np.maximum(fn, 0.0)
    tang = int(params[P_TANG])
    ft = np.zeros_like(uu)
    xs = np.zeros_like(uu)
    if tang == 1:
        x_old = xi[on]
        old_len = np.sqrt(np.sum(x_old * x_old, axis=1))
        xp = x_old - np.sum(x_old * n, axis=1)[:, None] * n
        new_len = np.sqrt(np.sum(xp * xp, axis=1))
        scale = np.where(new_len > 0.0, old_len / np.where(new_len > 0.0, new_len, 1.0), 0.0)
        xs = xp * scale[:, None] + u_t * dt
        gt = params[P_GT] * c
        ft = -kt[:, None] * xs - gt[:, None] * u_t
        mag = np.sqrt(np.sum(ft * ft, axis=1))
        slip = mag > cap
        if np.any(slip):
            ratio = cap[slip] / mag[slip]
            ft[slip] = ft[slip] * ratio[:, None]
            xs[slip] = -(ft[slip] + gt[slip, None] * u_t[slip]) / kt[slip, None]
    elif tang == 2:
        gt = params[P_GT] * 2.0 * np.sqrt(me * k_tan)
        ut_len = np.sqrt(np.sum(u_t * u_t, axis=1))
        mag = np.minimum(gt * ut_len, cap)
        ft = -u_t * np.where(ut_len > 0.0, mag / np.where(ut_len > 0.0, ut_len, 1.0), 0.0)[:, None]
    f_n[on] = fn
    f_t[on] = ft
    xi_new[on] = xs
    return f_n[:, None] * normal + f_t, f_n, f_t, xi_new
