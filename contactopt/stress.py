"""Love--Weber stress, p and q, the pressure from the mean force (Eq. 8), and the weak/strong split of
stress and fabric (the paper's Fig. 9).

Formulation
-----------
With ``f_a`` the global force on body j of contact a (``r_n n + r_t t``) and
``l_a`` its branch vector (:attr:`ContactNetwork.branch_vectors`: the
minimum-image centre-to-centre vector ``x_j - x_i`` for particle pairs; for a
wall contact ``(R_j + gap_a) n_a``, the span from the wall surface to the
particle centre, which is ``x_j - c_a`` up to half the overlap),

.. math::

    \\sigma = \\frac{1}{V} \\operatorname{sym} \\sum_a f_a \\otimes l_a,

compression positive (docs/design.md section 2). Wall contacts are included: the
sum is then the stress of the particles averaged over the region bounded by
the walls, which is the ``V`` used. The skew part (zero at equilibrium
without external torques) is reported as ``asymmetry``. This module is the
one implementation of the Love--Weber sum: in a periodic cell the cell rows
of ``H r`` (:func:`contactopt.equilibrium_matrix`) are ``V sym(sigma)`` with
``volume="cell"``, and the prescribed stress ``sigma_0`` that the readers and
the MD export give a periodic packing is ``stress_tensor(network, r, volume="cell")``.

The volume ``V`` (area in 2D) is chosen by ``volume``:

* ``"cell"`` -- the periodic cell's volume;
* ``"cylinder"`` -- ``pi R_c^2 h``, ``h`` the distance between the two planar
  lids perpendicular to the cylinder axis;
* ``"box"`` -- the region inside all planar walls (intersection of their
  half-spaces ``(x - p) . n >= 0``, computed exactly with
  :class:`scipy.spatial.HalfspaceIntersection`); must be bounded;
* ``"hull"`` -- the convex hull of the particles (each disk/sphere sampled by
  64 / 98 points on its surface: slightly below the true hull);
* ``"auto"`` -- cell, else cylinder, else box, else hull;
* a positive number -- used as given.

Invariants: ``p = tr(sigma)/d``; 2D ``q = (s_1 - s_2)/2``; 3D
``q = sqrt(3/2 s:s)`` (``s`` the deviator; equals ``s_1 - s_3`` under
axisymmetric, triaxial loading). Principal values are sorted decreasing: the
first direction is the major (most compressive) one.

Partial stress (Fig. 9). For the contacts of the force sample
(:func:`contactopt.distribution.force_sample`) with ``N < xi <N>``, and all
other contacts (``N`` below the floor carries ~nothing) left out,
``sigma(xi)`` is the sum above restricted to them. Its signed deviatoric part
is its projection on the unit deviator ``s_hat`` of the *total* stress:

.. math::

    q(\\xi) = c_d\\, s(\\xi) : \\hat s, \\qquad c_2 = 1/\\sqrt2,\\; c_3 = \\sqrt{3/2},

so that ``q(max) = q`` and, in 2D, ``q(xi) = (e_1 . sigma(xi) e_1 - e_2 .
sigma(xi) e_2)/2`` in the principal frame of the total stress. The curve
returned is ``q(xi)/p`` and ``p(xi)/p`` with ``p`` the total pressure. When the
total stress is isotropic (``q <= ISO_TOL p``) ``s_hat`` is undefined and the
curve of ``q(xi)/p`` is NaN, with a message. When every force equals ``<N>``
(all contacts strong, see :mod:`contactopt.distribution`) the curves are 0
for ``xi <= 1`` and jump to the totals just above 1.

Fabric ``phi = (1/n) sum n (x) n`` over the contacts of the force sample;
the partial fabric of the contacts below xi, ``phi(xi)``, is normalised by
the same total n and treated exactly like the stress (projected on the
total stress's deviator), so its curve is ``q_phi(xi)/p_phi``; weak and strong
anisotropies use each subnetwork's own count. In 2D the usual anisotropy
``a = 2 (phi_1 - phi_2)`` of ``P(theta) ~ 1 + a cos 2 (theta - theta_c)`` is
``2 q_phi / p_phi``.

Eq. 8: ``p = tr(sigma)/d = (1/(V d)) sum_a f_a . l_a = n_c <l N>/d`` exactly
for disks and spheres (``f . l = N |l|`` because ``l`` is along ``n``), with
``n_c`` the number of force-carrying contacts per unit volume; the paper's
``n_c <l><N>`` drops the ``1/d`` and the ``l``--``N`` correlation.

References
----------
Radjai, Roux & Moreau, Chaos 9, 544 (1999), Eq. 8 and Fig. 9, doi:10.1063/1.166428.
Radjai, Wolf, Jean & Moreau, Phys. Rev. Lett. 80, 61 (1998), doi:10.1103/PhysRevLett.80.61.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import ConvexHull, HalfspaceIntersection

from .bodies import Cylinder, Wall
from .distribution import TIE_TOL, ForceSample, force_sample
from .errors import ContactoptError
from .network import ContactNetwork
from .structure import FORCE_FLOOR

__all__ = [
    "StressState",
    "ShearCurve",
    "sample_volume",
    "contact_forces",
    "stress_tensor",
    "stress_state",
    "invariants",
    "principal",
    "fabric_tensor",
    "pressure_from_mean_force",
    "shear_contribution",
    "fabric_split",
    "ISO_TOL",
]

ISO_TOL = 1e-9
"""``q <= ISO_TOL * p``: the stress is isotropic and has no principal frame."""

VolumeSpec = str | float


def contact_forces(network: ContactNetwork, r: ArrayLike | None = None) -> NDArray[np.float64]:
    """Global forces on body j, ``f_a = r_n n_a + r_t t_a`` (n_c, d).

    Raises
    ------
    ContactoptError
        If the network carries no forces and ``r`` is not given, or ``r`` has the wrong size.
    """
    rr = network.forces if r is None else np.asarray(r, dtype=float)
    if rr is None:
        raise ContactoptError("stress: the network carries no contact forces; pass r or solve first")
    if rr.size % max(network.n_contacts, 1) or rr.ndim > 2 or (network.n_contacts == 0 and rr.size):
        raise ContactoptError(f"stress: r must be (n_c, m) with n_c = {network.n_contacts}, got shape {rr.shape}")
    rr = rr.reshape(network.n_contacts, -1) if network.n_contacts else np.zeros((0, 1))
    if rr.shape[1] > network.dim:
        raise ContactoptError(f"stress: r has {rr.shape[1]} components per contact; at most d = {network.dim}")
    return np.einsum("akl,ak->al", network.basis[:, : rr.shape[1]], rr)


def _polytope_volume(walls: list[Wall], interior: NDArray[np.float64]) -> float:
    halfspaces = np.array([np.r_[-w.normal, w.normal @ w.point] for w in walls])
    try:
        with np.errstate(divide="ignore", invalid="ignore"):
            hs = HalfspaceIntersection(halfspaces, interior)
        return float(ConvexHull(hs.intersections).volume)
    except Exception as exc:  # qhull raises its own error types
        raise ContactoptError(
            f"stress: the {len(walls)} planar walls do not enclose a bounded region around the particles "
            f"({type(exc).__name__}); pass volume='hull' or a number"
        ) from exc


def _sphere_directions(d: int) -> NDArray[np.float64]:
    if d == 2:
        t = np.linspace(0, 2 * np.pi, 64, endpoint=False)
        return np.column_stack([np.cos(t), np.sin(t)])
    k = np.arange(98) + 0.5
    phi = np.arccos(1 - 2 * k / 98)
    th = np.pi * (1 + 5**0.5) * k
    return np.column_stack([np.cos(th) * np.sin(phi), np.sin(th) * np.sin(phi), np.cos(phi)])


def sample_volume(network: ContactNetwork, volume: VolumeSpec = "auto") -> tuple[float, str]:
    """The volume (area in 2D) of the stress average and how it was obtained.

    Parameters
    ----------
    network : ContactNetwork
    volume : {"auto", "cell", "cylinder", "box", "hull"} or float
        See the module docstring.

    Returns
    -------
    V : float
    method : str
        ``"cell"``, ``"cylinder"``, ``"box"``, ``"hull"`` or ``"given"``.

    Raises
    ------
    ContactoptError
        If the chosen region does not exist for this network or is unbounded.
    """
    if not isinstance(volume, str):
        v = float(volume)
        if not (np.isfinite(v) and v > 0):
            raise ContactoptError(f"stress: volume must be positive and finite, got {volume}")
        return v, "given"
    walls = [b for b in network.boundaries if isinstance(b, Wall)]
    cyls = [b for b in network.boundaries if isinstance(b, Cylinder)]
    if volume == "auto":
        volume = "cell" if network.cell is not None else "cylinder" if cyls else "box" if walls else "hull"
    if volume == "cell":
        if network.cell is None:
            raise ContactoptError("stress: volume='cell' but the network has no periodic cell")
        return network.cell.volume, "cell"
    if volume == "cylinder":
        if len(cyls) != 1:
            raise ContactoptError(f"stress: volume='cylinder' needs exactly one Cylinder, got {len(cyls)}")
        c = cyls[0]
        lids = [w for w in walls if abs(abs(float(w.normal @ c.axis)) - 1) < 1e-9]
        ups = [float(w.point @ c.axis) for w in lids if w.normal @ c.axis > 0]
        downs = [float(w.point @ c.axis) for w in lids if w.normal @ c.axis < 0]
        if not ups or not downs:
            raise ContactoptError(
                "stress: volume='cylinder' needs a bottom and a top lid (planar walls perpendicular to the "
                f"axis); found {len(ups)} facing +axis and {len(downs)} facing -axis"
            )
        return float(np.pi * c.radius**2 * (min(downs) - max(ups))), "cylinder"
    if volume == "box":
        if cyls or not walls:
            raise ContactoptError(f"stress: volume='box' needs planar walls only; got {len(walls)} walls, "
                                  f"{len(cyls)} cylinder(s)")
        return _polytope_volume(walls, network.positions.mean(axis=0)), "box"
    if volume == "hull":
        pts = (network.positions[:, None, :] + network.radii[:, None, None] * _sphere_directions(network.dim))
        return float(ConvexHull(pts.reshape(-1, network.dim)).volume), "hull"
    raise ContactoptError(
        f"stress: unknown volume {volume!r}; expected 'auto', 'cell', 'cylinder', 'box', 'hull' or a number")


def _moments(network: ContactNetwork, r: ArrayLike | None) -> NDArray[np.float64]:
    """Per-contact ``f_a (x) l_a`` (n_c, d, d)."""
    f = contact_forces(network, r)
    return np.einsum("ak,al->akl", f, network.branch_vectors)


def stress_tensor(
    network: ContactNetwork,
    r: ArrayLike | None = None,
    contacts: ArrayLike | None = None,
    volume: VolumeSpec = "auto",
) -> NDArray[np.float64]:
    """Symmetric Love--Weber stress (d, d), compression positive (module docstring).

    Parameters
    ----------
    network : ContactNetwork
    r : (n_c, m) array_like, optional
        Local reactions; default the network's forces.
    contacts : bool mask or indices, optional
        Restrict the sum (the volume stays the whole sample's).
    volume : str or float
        See :func:`sample_volume`. ``"cell"`` gives the mean stress of a
        periodic cell, whose ``V sym(sigma)`` the cell rows of ``H r`` carry.

    Raises
    ------
    ContactoptError
        Without forces, with ``r`` of the wrong size, or a volume that does
        not exist for this network (e.g. ``"cell"`` without a periodic cell).

    Examples
    --------
    >>> import numpy as np
    >>> from contactopt.library import disk_four_walls
    >>> net = disk_four_walls().with_forces(np.ones((4, 1)))
    >>> stress_tensor(net)   # unit forces on a unit disk in a 2 x 2 box
    array([[0.5, 0. ],
           [0. , 0.5]])
    """
    mom = _moments(network, r)
    if contacts is not None:
        mom = mom[np.asarray(contacts)]
    s = mom.sum(axis=0) / sample_volume(network, volume)[0]
    return 0.5 * (s + s.T)


def principal(sigma: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Principal values (decreasing: major first) and directions (columns) of a symmetric tensor."""
    s = np.asarray(sigma, dtype=float)
    w, v = np.linalg.eigh(0.5 * (s + s.T))
    order = np.argsort(w)[::-1]
    return w[order], v[:, order]


def invariants(sigma: ArrayLike) -> tuple[float, float]:
    """``(p, q)``: ``p = tr/d``; 2D ``q = (s_1 - s_2)/2``, 3D ``q = sqrt(3/2 s:s)``.

    Examples
    --------
    >>> invariants([[3.0, 0.0], [0.0, 1.0]])
    (2.0, 1.0)
    >>> tuple(round(v, 12) for v in invariants(np.diag([3.0, 1.0, 1.0])))   # triaxial: q = s1 - s3
    (1.666666666667, 2.0)
    """
    s = np.asarray(sigma, dtype=float)
    d = s.shape[0]
    p = float(np.trace(s)) / d
    dev = 0.5 * (s + s.T) - p * np.eye(d)
    return p, float(_C[d] * np.sqrt(np.sum(dev * dev)))


_C = {2: 1.0 / np.sqrt(2.0), 3: np.sqrt(1.5)}


@dataclass
class StressState:
    """Love--Weber stress of a network and what is derived from it.

    Attributes
    ----------
    sigma : (d, d) ndarray
        Symmetric part.
    asymmetry : float
        ``|skew| / |sigma|`` of the raw sum.
    p, q : float
    q_over_p : float
    principal_values : (d,) ndarray
        Decreasing (major first).
    principal_directions : (d, d) ndarray
        Columns.
    major_angle_deg : float
        2D: angle of the major direction from the x axis, in (-90, 90];
        3D: angle between the major direction and the z axis, in [0, 90].
    volume : float
    volume_method : str
    """

    sigma: NDArray[np.float64]
    asymmetry: float
    p: float
    q: float
    q_over_p: float
    principal_values: NDArray[np.float64]
    principal_directions: NDArray[np.float64]
    major_angle_deg: float
    volume: float
    volume_method: str

    def as_dict(self) -> dict[str, Any]:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}


def stress_state(network: ContactNetwork, r: ArrayLike | None = None, volume: VolumeSpec = "auto") -> StressState:
    """Stress tensor, p, q, principal values and directions (module docstring)."""
    V, method = sample_volume(network, volume)
    raw = _moments(network, r).sum(axis=0) / V
    sig = 0.5 * (raw + raw.T)
    norm = float(np.linalg.norm(sig))
    asym = float(np.linalg.norm(0.5 * (raw - raw.T)) / norm) if norm > 0 else 0.0
    p, q = invariants(sig)
    vals, vecs = principal(sig)
    e1 = vecs[:, 0]
    if network.dim == 2:
        ang = float(np.degrees(np.arctan2(e1[1], e1[0])))
        ang = ang - 180.0 if ang > 90 else ang + 180.0 if ang <= -90 else ang
    else:
        ang = float(np.degrees(np.arccos(min(1.0, abs(float(e1[2]))))))
    return StressState(sig, asym, p, q, q / p if p != 0 else float("nan"), vals, vecs, ang, V, method)


def fabric_tensor(network: ContactNetwork, contacts: ArrayLike | None = None, n_total: int | None = None
                  ) -> NDArray[np.float64]:
    """Fabric ``(1/n) sum n (x) n`` over ``contacts`` (default all), ``n`` their
    number or ``n_total`` if given (for partial fabrics that add up)."""
    nrm = network.normals if contacts is None else network.normals[np.asarray(contacts)]
    n = nrm.shape[0] if n_total is None else n_total
    if n == 0:
        return np.zeros((network.dim, network.dim))
    return np.einsum("ak,al->kl", nrm, nrm) / n


def pressure_from_mean_force(network: ContactNetwork, r: ArrayLike | None = None, volume: VolumeSpec = "auto",
              sample: ForceSample | None = None) -> dict[str, float]:
    """The pressure from the contacts' mean force and branch length (the paper's Eq. 8), against the tensor's.

    Eq. 8 with the ``1/d``: ``p = n_c <l N>/d``, and the uncorrelated ``n_c <l><N>/d``.

    Returns
    -------
    dict
        ``p`` (from the tensor), ``p_eq8`` (``n_c <l N>/d`` over the force
        sample), ``p_uncorrelated`` (``n_c <l><N>/d``), ``paper_form``
        (``n_c <l><N>``, no 1/d), ``relative_error_eq8`` (``p_eq8/p - 1``;
        nonzero only through contacts below the floor or tangential forces
        along ``l``), ``lN_correlation`` (``<l N>/(<l><N>) - 1``),
        ``n_c`` (contacts per unit volume), ``mean_l``, ``mean_N``.
    """
    smp = force_sample(network, r) if sample is None else sample
    V, _ = sample_volume(network, volume)
    rn = (network.normal_forces if r is None else np.asarray(r, dtype=float).reshape(network.n_contacts, -1)[:, 0])
    idx = smp.contacts
    N = rn[idx]
    lengths = np.linalg.norm(network.branch_vectors[idx], axis=1)
    d = network.dim
    p = invariants(stress_tensor(network, r, volume=V))[0]
    n_c = idx.size / V
    lN, l_mean, N_mean = float(np.mean(lengths * N)), float(lengths.mean()), float(N.mean())
    return {
        "p": p, "p_eq8": n_c * lN / d, "p_uncorrelated": n_c * l_mean * N_mean / d,
        "paper_form": n_c * l_mean * N_mean,
        "relative_error_eq8": (n_c * lN / d) / p - 1 if p else float("nan"),
        "lN_correlation": lN / (l_mean * N_mean) - 1, "n_c": n_c, "mean_l": l_mean, "mean_N": N_mean,
    }


@dataclass
class ShearCurve:
    """Contribution of the forces below xi to p, q/p and the fabric (Fig. 9).

    Attributes
    ----------
    xi : (k,) ndarray
        Thresholds in units of ``<N>``, from 0 to ``max N/<N>``.
    p_below : (k,) ndarray
        ``p(xi)/p``.
    q_below : (k,) ndarray
        Signed ``q(xi)/p`` (NaN if the total stress is isotropic).
    fabric_below : (k,) ndarray
        Signed ``q_phi(xi)/p_phi`` of the partial fabric.
    n_below : (k,) ndarray of int
        Contacts of the sample with ``N < xi <N>``.
    q_over_p : float
        Total ``q/p``.
    message : str
    """

    xi: NDArray[np.float64]
    p_below: NDArray[np.float64]
    q_below: NDArray[np.float64]
    fabric_below: NDArray[np.float64]
    n_below: NDArray[np.int64]
    q_over_p: float
    message: str = ""

    def at(self, xi: float) -> dict[str, float]:
        """Values at the first grid point >= xi."""
        k = min(int(np.searchsorted(self.xi, xi)), self.xi.size - 1)
        return {"xi": float(self.xi[k]), "p_below": float(self.p_below[k]), "q_below": float(self.q_below[k]),
                "fabric_below": float(self.fabric_below[k]), "n_below": int(self.n_below[k])}

    def as_dict(self) -> dict[str, Any]:
        return {k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in self.__dict__.items()}


def _unit_deviator(sigma: NDArray[np.float64]) -> NDArray[np.float64] | None:
    d = sigma.shape[0]
    p = np.trace(sigma) / d
    dev = sigma - p * np.eye(d)
    nrm = float(np.linalg.norm(dev))
    if nrm <= ISO_TOL * abs(p) or nrm == 0:
        return None
    return dev / nrm


def _signed_q(t: NDArray[np.float64], s_hat: NDArray[np.float64] | None) -> NDArray[np.float64]:
    """``c_d (dev t) : s_hat`` for a stack of tensors (k, d, d)."""
    d = t.shape[-1]
    if s_hat is None:
        return np.full(t.shape[0], np.nan)
    # s_hat is traceless, so the isotropic part of t drops out of t : s_hat
    return _C[d] * np.einsum("akl,kl->a", t, s_hat)


def shear_contribution(
    network: ContactNetwork,
    r: ArrayLike | None = None,
    xi: ArrayLike | None = None,
    volume: VolumeSpec = "auto",
    exclude_walls: bool = False,
    floor: float = FORCE_FLOOR,
) -> ShearCurve:
    """``p(xi)/p``, signed ``q(xi)/p`` and the fabric's ``q_phi(xi)/p_phi`` (module docstring).

    Parameters
    ----------
    network : ContactNetwork
    r : array_like, optional
        Local reactions; default the network's forces.
    xi : array_like, optional
        Thresholds in units of ``<N>``; default 201 points from 0 to ``max N/<N>``
        plus ``1 + 2 TIE_TOL`` (just above the mean) and ``max + 2 TIE_TOL`` (all contacts).
    volume : str or float
        See :func:`sample_volume` (cancels in the ratios).
    exclude_walls, floor
        Passed to :func:`contactopt.distribution.force_sample`; they set
        ``<N>`` and which contacts are split (the excluded ones never count as
        "below xi", but do enter the total stress).
    """
    smp = force_sample(network, r, exclude_walls=exclude_walls, floor=floor)
    mom = _moments(network, r)
    V, _ = sample_volume(network, volume)
    total = 0.5 * (mom.sum(axis=0) + mom.sum(axis=0).T) / V
    d = network.dim
    p = float(np.trace(total)) / d
    s_hat = _unit_deviator(total)
    order = np.argsort(smp.x, kind="stable")
    xs = smp.x[order]
    m_sorted = mom[smp.contacts[order]] / V
    cum = np.concatenate([np.zeros((1, d, d)), np.cumsum(0.5 * (m_sorted + m_sorted.transpose(0, 2, 1)), axis=0)])
    nrm = network.normals[smp.contacts[order]]
    fab = np.concatenate([np.zeros((1, d, d)), np.cumsum(np.einsum("ak,al->akl", nrm, nrm), axis=0)]) / xs.size
    grid = (np.unique(np.r_[np.linspace(0.0, float(xs[-1]), 201), 1.0 + 2 * TIE_TOL, float(xs[-1]) + 2 * TIE_TOL])
            if xi is None else np.asarray(xi, dtype=float).ravel())
    k = np.searchsorted(xs, grid - TIE_TOL, side="left")
    part = cum[k]
    q_tot = float(_signed_q(total[None], s_hat)[0]) if s_hat is not None else 0.0
    msg = ""
    if s_hat is None:
        msg = ("the total stress is isotropic (q = 0): its principal frame is undefined and q(xi)/p "
               "and the fabric curve are reported as NaN")
    return ShearCurve(
        xi=grid,
        p_below=np.trace(part, axis1=1, axis2=2) / d / p if p else np.full(grid.size, np.nan),
        q_below=_signed_q(part, s_hat) / p if p else np.full(grid.size, np.nan),
        fabric_below=_signed_q(fab[k], s_hat) * d,
        n_below=k.astype(np.int64),
        q_over_p=q_tot / p if p else float("nan"),
        message=msg,
    )


def fabric_split(
    network: ContactNetwork,
    r: ArrayLike | None = None,
    xi: float = 1.0,
    exclude_walls: bool = False,
    floor: float = FORCE_FLOOR,
    volume: VolumeSpec = "auto",
) -> dict[str, Any]:
    """Fabric and stress of the weak (``N < xi <N>``) and strong subnetworks.

    Returns
    -------
    dict
        ``phi``, ``phi_weak``, ``phi_strong`` (each normalised by its own
        number of contacts), their signed anisotropies ``q_phi/p_phi``
        projected on the total stress's deviator (``aniso``, ``aniso_weak``,
        ``aniso_strong``; in 2D ``a = 2 q_phi/p_phi`` as ``a_*``),
        ``p_weak_over_p`` and ``q_weak_over_p`` (partial stress of the weak
        contacts over the total p), the same for strong, and ``message``.
    """
    smp = force_sample(network, r, exclude_walls=exclude_walls, floor=floor)
    sig = stress_tensor(network, r, volume=volume)
    p = float(np.trace(sig)) / network.dim
    s_hat = _unit_deviator(sig)
    weak = smp.contacts[smp.x < xi - TIE_TOL]
    strong = smp.contacts[smp.x >= xi - TIE_TOL]
    d = network.dim
    out: dict[str, Any] = {"xi": float(xi), "n_weak": int(weak.size), "n_strong": int(strong.size)}
    for name, idx in (("", smp.contacts), ("_weak", weak), ("_strong", strong)):
        phi = fabric_tensor(network, idx)
        out["phi" + name] = phi.tolist()
        an = float(_signed_q(phi[None], s_hat)[0]) * d if idx.size else float("nan")
        out["aniso" + name] = an
        if d == 2:
            out["a" + name] = 2 * an
        if name:
            part = stress_tensor(network, r, contacts=idx, volume=volume)
            out["p" + name + "_over_p"] = float(np.trace(part)) / d / p if p else float("nan")
            out["q" + name + "_over_p"] = float(_signed_q(part[None], s_hat)[0]) / p if p else float("nan")
    msgs = []
    if s_hat is None:
        msgs.append("the total stress is isotropic: signed anisotropies are NaN")
    if weak.size == 0:
        msgs.append(f"no contact has N < {xi:g} <N>: the weak network is empty")
    out["message"] = "; ".join(msgs)
    return out
