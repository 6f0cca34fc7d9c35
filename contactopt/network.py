"""The contact network: particles, boundary bodies, contacts, loads, periodic cell.

Conventions (docs/design.md section 2, written once here)
----------------------------------------------------
* ``d = 2`` or ``3``; SI units; compression positive.
* Bodies are indexed ``0 .. n_particles-1`` (particles), then
  ``n_particles .. n_particles+n_boundaries-1`` (boundary bodies, in order).
* ``pairs`` (n_c, 2): contact ``a`` joins bodies ``i = pairs[a, 0]`` and
  ``j = pairs[a, 1]``. Particle pairs have ``i < j``; a particle--boundary
  contact has the boundary as ``i`` and the particle as ``j``.
* ``normals`` (n_c, d): unit normal from i to j. Tangent frames follow
  :mod:`contactopt.frames`.
* ``points`` (n_c, d): contact point, on the line of centres dividing the
  overlap equally: ``c = x_j - (R_j + gap/2) n``.
* ``gaps`` (n_c,): surface separation, negative for overlap.
* ``shifts`` (n_c, d) integers: periodic image of j seen from i; the
  minimum-image branch vector is ``b = x_j + shifts * L - x_i``.
* ``forces`` (n_c, d) or None: local reaction ``(r_n, r_t...)``; the force on j
  is ``r_n n + r_t t``, on i its opposite.
* ``loads`` (n_p, d), ``torques`` (n_p, 1 | 3): external force and torque on
  particles. Boundary loads live on the boundary bodies, the cell's prescribed
  stress on the cell.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .bodies import Boundary, Cylinder, Wall
from .errors import NetworkError, OptionError
from .frames import local_basis

__all__ = ["ContactNetwork", "PeriodicCell"]

UNIT_TOL = 1e-6
"""Tolerance on ``| |n| - 1 |`` for given normals."""
ALIGN_TOL = 1e-5
"""Tolerance on ``|n - n_geom|`` between a given normal and the geometry."""


def _arr(value: ArrayLike, name: str, shape: tuple[int | None, ...], dtype: Any = float) -> NDArray[Any]:
    # a copy: the network marks its arrays read-only and must not alias the caller's
    arr = np.array(value, dtype=dtype)
    if arr.ndim != len(shape) or any(s is not None and s != t for s, t in zip(shape, arr.shape)):
        want = "(" + ", ".join("any" if s is None else str(s) for s in shape) + ")"
        raise NetworkError(f"{name}: expected shape {want}, got {arr.shape}")
    if np.issubdtype(arr.dtype, np.floating):
        bad = np.argwhere(~np.isfinite(arr))
        if bad.size:
            where = tuple(int(v) for v in bad[0])
            raise NetworkError(
                f"{name}: {len(bad)} NaN/inf value(s), first at index {where} "
                f"(value {arr[where]}); every entry must be finite"
            )
    return arr


def _positive(arr: NDArray[np.float64], name: str, what: str) -> NDArray[np.float64]:
    """``arr``, or a NetworkError naming its first entry that is not > 0 (``what``: the quantity of one particle)."""
    bad = np.flatnonzero(arr <= 0)
    if bad.size:
        raise NetworkError(f"{name}: particle {int(bad[0])} has {what} {arr[bad[0]]}; {name} must be > 0 "
                           f"({bad.size} bad value(s))")
    return arr


def _int_arr(value: ArrayLike, name: str, shape: tuple[int | None, ...]) -> NDArray[np.int64]:
    """:func:`_arr` for integer data: integer input is kept exact, float input must be finite and integral."""
    if np.issubdtype(np.asarray(value).dtype, np.integer):
        return _arr(value, name, shape, dtype=np.int64)
    arr = _arr(value, name, shape)
    bad = np.argwhere(arr != np.round(arr))
    if bad.size:
        where = tuple(int(v) for v in bad[0])
        raise NetworkError(f"{name}: entry {where} is {arr[where]}; expected integers")
    return arr.astype(np.int64)


@dataclass(frozen=True, eq=False)
class PeriodicCell:
    """An orthogonal cell ``[lo, hi]`` with some directions periodic.

    Parameters
    ----------
    lo, hi : (d,) array_like
        Cell corners.
    periodic : (d,) array_like of bool
        Which directions are periodic.
    stress : (d, d) array_like or None
        Prescribed mean stress ``sigma_0`` (compression positive). When given,
        the symmetric homogeneous strain of the periodic directions becomes a set
        of DOFs of the static problem, loaded by ``-V sym(sigma_0)``; when
        None the cell is fixed.
    """

    lo: NDArray[np.float64]
    hi: NDArray[np.float64]
    periodic: NDArray[np.bool_]
    stress: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        lo = _arr(self.lo, "cell.lo", (None,))
        hi = _arr(self.hi, "cell.hi", (lo.shape[0],))
        per = np.asarray(self.periodic, dtype=bool)
        if per.shape != lo.shape:
            raise NetworkError(f"cell.periodic: expected shape {lo.shape}, got {per.shape}")
        if np.any(hi <= lo):
            raise NetworkError(f"cell: hi must exceed lo in every direction, got lo={lo}, hi={hi}")
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)
        object.__setattr__(self, "periodic", per)
        if self.stress is not None:
            s = _arr(self.stress, "cell.stress", (lo.shape[0], lo.shape[0]))
            object.__setattr__(self, "stress", 0.5 * (s + s.T))

    @property
    def lengths(self) -> NDArray[np.float64]:
        return self.hi - self.lo

    @property
    def volume(self) -> float:
        """Cell volume (area in 2D)."""
        return float(np.prod(self.lengths))

    def strain_components(self) -> list[tuple[int, int]]:
        """The symmetric strain components ``(alpha, beta)``, alpha <= beta,
        both in periodic directions: the cell's DOFs when a stress is given."""
        idx = np.flatnonzero(self.periodic)
        return [(int(a), int(b)) for k, a in enumerate(idx) for b in idx[k:]]

    def minimum_image(self, delta: NDArray[np.float64]) -> NDArray[np.int64]:
        """Integer image shifts ``s`` such that ``delta + s L`` is the minimum image."""
        shifts = np.zeros(delta.shape, dtype=np.int64)
        per = self.periodic
        shifts[:, per] = -np.round(delta[:, per] / self.lengths[per]).astype(np.int64)
        return shifts

    def to_dict(self) -> dict[str, Any]:
        return {
            "lo": self.lo.tolist(),
            "hi": self.hi.tolist(),
            "periodic": self.periodic.tolist(),
            "stress": None if self.stress is None else self.stress.tolist(),
        }


class ContactNetwork:
    """Particles, boundary bodies, contacts and loads (2D or 3D).

    Geometry that is not given is computed from the centres: normals from the
    (minimum-image) line of centres, gaps from the radii, contact points on the
    line of centres. Everything that is given is validated against it.

    Parameters
    ----------
    positions : (n_p, d) array_like
        Particle centres.
    radii : (n_p,) array_like
        Particle radii (> 0).
    pairs : (n_c, 2) array_like of int, optional
        Body indices of each contact (see the module docstring); ``None`` for
        no contacts (use :func:`contactopt.detect_contacts` to find them).
    masses : (n_p,) array_like, optional
        Masses; default from ``density`` (disks: per unit thickness).
    density : float
        Used when ``masses`` is not given.
    inertia : (n_p,) array_like, optional
        Moments of inertia; default ``m R^2 / 2`` (disks), ``2 m R^2 / 5`` (spheres).
    velocities, spins : array_like, optional
        Translational (n_p, d) and angular (n_p, 1 | 3) velocities.
    ids : (n_p,) array_like of int, optional
        User ids (e.g. from a DEM file); default ``0 .. n_p-1``.
    boundaries : sequence of Wall or Cylinder
        Boundary bodies.
    normals, points, gaps : array_like, optional
        Contact geometry; computed when not given.
    mu : float or (n_c,) array_like
        Friction coefficients.
    forces : (n_c, m) array_like, optional
        Measured local reactions (normal first), ``m`` in 1..d.
    shifts : (n_c, d) array_like of int, optional
        Periodic images; computed by minimum image when not given.
    loads : (n_p, d) array_like, optional
        External forces on particles.
    torques : (n_p, 1 | 3) array_like, optional
        External torques on particles.
    cell : PeriodicCell, optional
        Periodic cell.
    meta : dict, optional
        Free-form metadata (source file, parameters); kept in files.
    repair : bool
        If True, fix what can be fixed unambiguously -- swap pairs given in the
        wrong order (flipping normals and forces), drop self-contacts and
        duplicates (keeping the first), renormalise normals -- and record every
        action in :attr:`repairs`. If False (default) each of these is an error.

    Raises
    ------
    NetworkError
        On any malformed input; the message names the item and what was expected.
    """

    def __init__(
        self,
        positions: ArrayLike,
        radii: ArrayLike,
        pairs: ArrayLike | None = None,
        *,
        masses: ArrayLike | None = None,
        density: float = 2600.0,
        inertia: ArrayLike | None = None,
        velocities: ArrayLike | None = None,
        spins: ArrayLike | None = None,
        ids: ArrayLike | None = None,
        boundaries: Sequence[Boundary] = (),
        normals: ArrayLike | None = None,
        points: ArrayLike | None = None,
        gaps: ArrayLike | None = None,
        mu: ArrayLike = 0.0,
        forces: ArrayLike | None = None,
        shifts: ArrayLike | None = None,
        loads: ArrayLike | None = None,
        torques: ArrayLike | None = None,
        cell: PeriodicCell | None = None,
        meta: dict[str, Any] | None = None,
        repair: bool = False,
    ) -> None:
        x = _arr(positions, "positions", (None, None))
        if x.shape[1] not in (2, 3):
            raise NetworkError(f"positions: dimension must be 2 or 3, got shape {x.shape}")
        n_p, d = x.shape
        rad = _positive(_arr(radii, "radii", (n_p,)), "radii", "radius")
        if masses is None:
            if not (np.isfinite(density) and density > 0):
                raise NetworkError(f"density: must be positive and finite, got {density}")
            vol = np.pi * rad**2 if d == 2 else 4.0 / 3.0 * np.pi * rad**3
            m = density * vol
        else:
            m = _arr(masses, "masses", (n_p,))
        _positive(m, "masses", "mass")
        if inertia is None:
            inert = (0.5 if d == 2 else 0.4) * m * rad**2
        else:
            inert = _arr(inertia, "inertia", (n_p,))
            bad = np.flatnonzero(inert <= 0)
            if bad.size:
                raise NetworkError(f"inertia: particle {int(bad[0])} has {inert[bad[0]]}; must be > 0")
        n_rot = 1 if d == 2 else 3
        vel = np.zeros((n_p, d)) if velocities is None else _arr(velocities, "velocities", (n_p, d))
        spin = np.zeros((n_p, n_rot)) if spins is None else _arr(
            np.reshape(spins, (n_p, n_rot)) if np.size(spins) == n_p * n_rot else spins, "spins", (n_p, n_rot))
        uid = np.arange(n_p) if ids is None else _int_arr(ids, "ids", (n_p,))
        if np.unique(uid).size != n_p:
            vals, counts = np.unique(uid, return_counts=True)
            raise NetworkError(f"ids: particle id {int(vals[counts > 1][0])} is used more than once")
        bnd = tuple(boundaries)
        for k, b in enumerate(bnd):
            if not isinstance(b, (Wall, Cylinder)):
                raise NetworkError(f"boundaries[{k}]: expected Wall or Cylinder, got {type(b).__name__}")
            if b.dim != d:
                raise NetworkError(f"boundaries[{k}] ({b.name}): is {b.dim}D but the particles are {d}D")
        if cell is not None and cell.lo.shape[0] != d:
            raise NetworkError(f"cell: is {cell.lo.shape[0]}D but the particles are {d}D")
        ld = np.zeros((n_p, d)) if loads is None else _arr(loads, "loads", (n_p, d))
        tq = np.zeros((n_p, n_rot)) if torques is None else _arr(
            np.reshape(torques, (n_p, n_rot)) if np.size(torques) == n_p * n_rot else torques,
            "torques", (n_p, n_rot))

        self.dim = d
        self.positions = x
        self.radii = rad
        self.masses = m
        self.inertia = inert
        self.velocities = vel
        self.spins = spin
        self.ids = uid
        self.boundaries = bnd
        self.loads = ld
        self.torques = tq
        self.cell = cell
        self.meta = dict(meta or {})
        self.repairs: list[str] = []
        self._basis: NDArray[np.float64] | None = None
        self._set_contacts(pairs, normals, points, gaps, mu, forces, shifts, repair)
        for arr in self._arrays():
            arr.flags.writeable = False

    # ------------------------------------------------------------------ sizes
    @property
    def n_particles(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_boundaries(self) -> int:
        return len(self.boundaries)

    @property
    def n_bodies(self) -> int:
        return self.n_particles + self.n_boundaries

    @property
    def n_contacts(self) -> int:
        return int(self.pairs.shape[0])

    @property
    def basis(self) -> NDArray[np.float64]:
        """Local frames (n_c, d, d), row 0 the normal (see :mod:`contactopt.frames`)."""
        if self._basis is None:
            self._basis = local_basis(self.normals)
            self._basis.flags.writeable = False
        return self._basis

    @property
    def is_wall_contact(self) -> NDArray[np.bool_]:
        """True for particle--boundary contacts."""
        return self.pairs[:, 0] >= self.n_particles

    @property
    def branch_vectors(self) -> NDArray[np.float64]:
        """Minimum-image centre-to-centre vectors ``b = x_j - x_i`` (particle pairs);
        for wall contacts, ``(R_j + gap) n`` (the normal span to the wall)."""
        b = np.empty((self.n_contacts, self.dim))
        pp = ~self.is_wall_contact
        i, j = self.pairs[pp, 0], self.pairs[pp, 1]
        b[pp] = self.positions[j] - self.positions[i] + self._shift_vectors()[pp]
        w = ~pp
        jw = self.pairs[w, 1]
        b[w] = (self.radii[jw] + self.gaps[w])[:, None] * self.normals[w]
        return b

    def lever_arms(self, contacts: slice = slice(None)) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Branch vectors ``(l_i, l_j)`` from each body's centre to the contact
        point (docs/design.md section 2); ``l_i`` is zero for boundary bodies, which
        do not rotate. ``contacts`` restricts them to a range of contacts (default all)."""
        pairs, points = self.pairs[contacts], self.points[contacts]
        l_j = points - self.positions[pairs[:, 1]]
        l_i = np.zeros_like(l_j)
        pp = pairs[:, 0] < self.n_particles
        l_i[pp] = points[pp] - self.positions[pairs[pp, 0]]
        if self.cell is not None:
            # j is seen through its periodic image; its lever arm is relative to that image
            l_j -= self.shifts[contacts] * self.cell.lengths
        return l_i, l_j

    def _shift_vectors(self) -> NDArray[np.float64]:
        if self.cell is None:
            return np.zeros((self.n_contacts, self.dim))
        return self.shifts * self.cell.lengths

    # ------------------------------------------------------------- contacts
    def _set_contacts(
        self,
        pairs: ArrayLike | None,
        normals: ArrayLike | None,
        points: ArrayLike | None,
        gaps: ArrayLike | None,
        mu: ArrayLike,
        forces: ArrayLike | None,
        shifts: ArrayLike | None,
        repair: bool,
    ) -> None:
        d, n_p, n_b = self.dim, self.n_particles, self.n_boundaries
        pr = np.zeros((0, 2), dtype=np.int64) if pairs is None else np.asarray(pairs)
        if pr.size == 0:
            pr = pr.reshape(0, 2)
        if pr.ndim != 2 or pr.shape[1] != 2:
            raise NetworkError(f"pairs: expected shape (n_c, 2), got {pr.shape}")
        if pr.size and not np.issubdtype(pr.dtype, np.integer):
            if not np.all(np.isfinite(pr)) or np.any(pr != np.round(pr)):
                raise NetworkError("pairs: body indices must be integers")
        pr = pr.astype(np.int64)
        n_c = pr.shape[0]
        bad = np.argwhere((pr < 0) | (pr >= n_p + n_b))
        if bad.size:
            a, s = bad[0]
            raise NetworkError(
                f"pairs: contact {a} refers to body {pr[a, s]}, which does not exist "
                f"(valid: 0..{n_p - 1} particles, {n_p}..{n_p + n_b - 1} boundary bodies)"
            )
        nrm = None if normals is None else _arr(normals, "normals", (n_c, d))
        pts = None if points is None else _arr(points, "points", (n_c, d))
        gp = None if gaps is None else _arr(gaps, "gaps", (n_c,))
        mu_arr = np.broadcast_to(np.asarray(mu, dtype=float), (n_c,)).copy() if np.ndim(mu) == 0 else _arr(mu, "mu", (n_c,))
        if np.any(~np.isfinite(mu_arr)) or np.any(mu_arr < 0):
            a = int(np.flatnonzero(~np.isfinite(mu_arr) | (mu_arr < 0))[0])
            raise NetworkError(f"mu: contact {a} has friction coefficient {mu_arr[a]}; expected >= 0")
        frc = None
        if forces is not None:
            frc = np.asarray(forces, dtype=float)
            if frc.ndim == 1:
                frc = frc[:, None]
            if frc.ndim != 2 or frc.shape[0] != n_c or not 1 <= frc.shape[1] <= d:
                raise NetworkError(f"forces: expected shape ({n_c}, 1..{d}), got {np.shape(forces)}")
            frc = _arr(frc, "forces", (n_c, None))
            if frc.shape[1] < d:
                frc = np.hstack([frc, np.zeros((n_c, d - frc.shape[1]))])
        shf = None if shifts is None else _int_arr(shifts, "shifts", (n_c, d))
        if shf is not None and self.cell is None and np.any(shf):
            raise NetworkError("shifts: nonzero periodic images given but the network has no periodic cell")

        keep = np.ones(n_c, dtype=bool)
        # self-contacts
        for a in np.flatnonzero(pr[:, 0] == pr[:, 1]):
            if not repair:
                raise NetworkError(
                    f"pairs: contact {a} joins body {pr[a, 0]} to itself; drop it or check the pair list"
                )
            keep[a] = False
            self.repairs.append(f"dropped contact {a}: joins body {pr[a, 0]} to itself")
        # boundary--boundary
        for a in np.flatnonzero((pr[:, 0] >= n_p) & (pr[:, 1] >= n_p) & keep):
            raise NetworkError(
                f"pairs: contact {a} joins two boundary bodies ({pr[a, 0]}, {pr[a, 1]}); "
                "contacts must involve at least one particle"
            )
        # order: particle pairs i < j, boundary first. The swap is done (on the
        # copies made above) before the duplicate check, so that (i, j) and
        # (j, i) are seen as one pair; without repair it is reported after it.
        pr_in = pr.copy()
        wrong = keep & (
            ((pr[:, 0] < n_p) & (pr[:, 1] < n_p) & (pr[:, 0] > pr[:, 1])) | ((pr[:, 1] >= n_p) & (pr[:, 0] < n_p))
        )
        pr[wrong] = pr[wrong][:, ::-1]
        if nrm is not None:
            nrm[wrong] *= -1
        if frc is not None and d == 3:
            # n -> -n turns t -> -t (2D) and (t1, t2) -> (-t1, t2) (3D): the
            # force on the new j is minus the old one, so only r_t2 changes sign
            frc[wrong, 2] *= -1.0
        if shf is not None:
            shf[wrong] *= -1
        # duplicates: same body pair and (periodic) same image of j
        ident = pr if shf is None else np.hstack([pr, shf])
        cand = np.flatnonzero(keep)
        if shf is None:  # one integer per pair (lexicographic) so that numpy sorts a 1-D array
            _, first, inv = np.unique(pr[cand, 0] * (n_p + n_b) + pr[cand, 1], return_index=True, return_inverse=True)
        else:
            _, first, inv = np.unique(ident[cand], axis=0, return_index=True, return_inverse=True)
        first_of = cand[first[np.ravel(inv)]]
        dups = cand[first_of != cand]
        if dups.size and not repair:
            a = int(dups[0])
            first_a = int(first_of[np.searchsorted(cand, a)])
            raise NetworkError(
                f"pairs: contact {a} ({pr_in[a, 0]}, {pr_in[a, 1]}) duplicates contact {first_a} "
                f"({pr_in[first_a, 0]}, {pr_in[first_a, 1]}); each body pair may appear once (in either order)"
            )
        if np.any(wrong):
            a = int(np.flatnonzero(wrong)[0])
            if not repair:
                raise NetworkError(
                    f"pairs: contact {a} is ({pr_in[a, 0]}, {pr_in[a, 1]}); particle pairs must have i < j and "
                    "a boundary body must come first (pass repair=True to swap and flip the normal)"
                )
            for a in np.flatnonzero(wrong):
                self.repairs.append(f"swapped contact {a} to ({pr[a, 0]}, {pr[a, 1]}) and flipped its normal")
        for a in dups:
            self.repairs.append(f"dropped contact {a}: duplicate of body pair ({pr[a, 0]}, {pr[a, 1]})")
        keep[dups] = False
        # contact indices in messages below refer to the input order
        given = np.flatnonzero(keep)

        def sel(v: NDArray[Any] | None) -> NDArray[Any] | None:
            return None if v is None else v[keep]

        pr, nrm, pts, gp, frc, shf = pr[keep], sel(nrm), sel(pts), sel(gp), sel(frc), sel(shf)
        mu_arr = mu_arr[keep]
        n_c = pr.shape[0]

        geo_n, geo_gap, geo_shift = self._geometry(pr, shf)
        if nrm is not None:
            length = np.linalg.norm(nrm, axis=1)
            off = np.flatnonzero(np.abs(length - 1.0) > UNIT_TOL)
            if off.size:
                a = int(off[0])
                if not repair:
                    raise NetworkError(
                        f"normals: contact {given[a]} has |n| = {length[a]:.9g}; normals must be unit vectors "
                        f"(tolerance {UNIT_TOL:g}; {off.size} contact(s) off)"
                    )
                for a in off:
                    self.repairs.append(f"renormalised the normal of contact {given[a]} (|n| was {length[a]:.9g})")
            # renormalise only beyond round-off, so that stored unit normals
            # come back bit for bit from files
            fix = np.abs(length - 1.0) > 4 * np.finfo(float).eps
            nrm = nrm.copy()
            nrm[fix] = nrm[fix] / length[fix, None]
            mis = np.linalg.norm(nrm - geo_n, axis=1)
            off = np.flatnonzero(mis > ALIGN_TOL)
            if off.size:
                a = int(off[0])
                raise NetworkError(
                    f"normals: contact {given[a]} ({pr[a, 0]}, {pr[a, 1]}) has normal {nrm[a].tolist()} but the "
                    f"centres give {geo_n[a].tolist()} (|difference| = {mis[a]:.3g} > {ALIGN_TOL:g}); "
                    "normals point from i to j along the line of centres"
                )
        else:
            nrm = geo_n
        gp = geo_gap if gp is None else gp
        j = pr[:, 1]
        if pts is None:
            pts = self.positions[j] + geo_shift * (0 if self.cell is None else self.cell.lengths)
            pts = pts - (self.radii[j] + 0.5 * gp)[:, None] * nrm
        self.pairs = pr
        self.normals = nrm
        self.points = pts
        self.gaps = gp
        self.mu = mu_arr
        self.forces = frc
        self.shifts = geo_shift

    def _geometry(
        self, pr: NDArray[np.int64], shifts: NDArray[np.int64] | None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
        """Normals, gaps and periodic shifts computed from the centres."""
        n_c, d, n_p = pr.shape[0], self.dim, self.n_particles
        nrm = np.zeros((n_c, d))
        gap = np.zeros(n_c)
        shf = np.zeros((n_c, d), dtype=np.int64)
        pp = pr[:, 0] < n_p
        i, j = pr[pp, 0], pr[pp, 1]
        delta = self.positions[j] - self.positions[i]
        if self.cell is not None:
            s = self.cell.minimum_image(delta) if shifts is None else shifts[pp]
            shf[pp] = s
            delta = delta + s * self.cell.lengths
        dist = np.linalg.norm(delta, axis=1)
        zero = np.flatnonzero(dist == 0)
        if zero.size:
            a = int(np.flatnonzero(pp)[zero[0]])
            raise NetworkError(f"pairs: contact {a} joins particles {pr[a, 0]} and {pr[a, 1]} with coincident centres")
        nrm[pp] = delta / dist[:, None]
        gap[pp] = dist - self.radii[i] - self.radii[j]
        for k, b in enumerate(self.boundaries):
            sel = pr[:, 0] == n_p + k
            if np.any(sel):
                xj = self.positions[pr[sel, 1]]
                nrm[sel] = b.contact_normal(xj)
                gap[sel] = b.signed_distance(xj) - self.radii[pr[sel, 1]]
        return nrm, gap, shf

    # ------------------------------------------------------------ helpers
    def _arrays(self) -> list[NDArray[Any]]:
        arrs = [self.positions, self.radii, self.masses, self.inertia, self.velocities, self.spins,
                self.ids, self.loads, self.torques, self.pairs, self.normals, self.points, self.gaps,
                self.mu, self.shifts]
        if self.forces is not None:
            arrs.append(self.forces)
        return arrs

    def _kwargs(self) -> dict[str, Any]:
        return dict(
            positions=self.positions, radii=self.radii, pairs=self.pairs, masses=self.masses,
            inertia=self.inertia, velocities=self.velocities, spins=self.spins, ids=self.ids,
            boundaries=self.boundaries, normals=self.normals, points=self.points, gaps=self.gaps,
            mu=self.mu, forces=self.forces, shifts=self.shifts, loads=self.loads,
            torques=self.torques, cell=self.cell, meta=copy.deepcopy(self.meta),
        )

    def replace(self, **changes: Any) -> ContactNetwork:
        """A new network with some fields changed (validated again).

        Changing ``positions`` or ``pairs`` recomputes the contact geometry
        unless ``normals``/``points``/``gaps`` are passed too.
        """
        kw = self._kwargs()
        if "positions" in changes or "pairs" in changes or "cell" in changes:
            for key in ("normals", "points", "gaps", "shifts"):
                if key not in changes:
                    kw.pop(key)
            if "pairs" in changes:
                for key in ("mu", "forces"):
                    if key not in changes and np.ndim(kw[key]) > 0 and np.shape(kw[key])[0] != len(changes["pairs"]):
                        kw.pop(key)
        kw.update(changes)
        return ContactNetwork(**kw)

    def with_forces(self, r: ArrayLike | None) -> ContactNetwork:
        """The same network carrying local reactions ``r`` (n_c, m)."""
        return self.replace(forces=r)

    def with_gravity(self, g: ArrayLike) -> ContactNetwork:
        """Add the weight ``m g`` to the particle loads (``g`` a (d,) vector)."""
        gv = np.asarray(g, dtype=float)
        if gv.shape != (self.dim,):
            raise NetworkError(f"gravity: expected a ({self.dim},) vector, got shape {gv.shape}")
        return self.replace(loads=self.loads + self.masses[:, None] * gv)

    _FLOAT_FIELDS = ("positions", "velocities", "spins", "loads", "normals", "points", "gaps", "mu", "forces")

    def _derived(self, **changes: Any) -> ContactNetwork:
        """:meth:`replace` without its checks, for contactopt's own derived networks.

        Only for callers whose changes keep every invariant :meth:`__init__`
        checks (a contact-dynamics step: detected pairs in canonical order and
        without duplicates, finite arrays of the right shapes, ``mu`` and
        ``forces`` with one row per contact). When ``positions``, ``pairs`` or
        ``cell`` change and no ``normals`` are given, the geometry is
        recomputed by the formulas of :meth:`__init__`, so that the result is
        bit for bit the validated one; ``forces`` are padded to ``dim`` columns
        as there. Measured: about 1 ms against 6-9 ms for :meth:`replace` of a
        700-contact network (the checks are many small numpy calls).
        """
        new = object.__new__(ContactNetwork)
        new.__dict__.update(self.__dict__)
        if "cell" in changes:
            new.__dict__.pop("_dof_maps", None)  # a stress-controlled cell adds strain DOFs
        new.meta = dict(changes.pop("meta", self.meta))
        new.repairs = []
        new._basis = None
        geometry = changes.get("normals") is None and any(k in changes for k in ("positions", "pairs", "cell"))
        for key, value in changes.items():
            if value is not None and key in self._FLOAT_FIELDS:
                value = np.array(value, dtype=float)
            elif value is not None and key in ("pairs", "shifts"):
                value = np.array(value, dtype=np.int64)
            elif key == "boundaries":
                value = tuple(value)
            setattr(new, key, value)
        n_c = new.pairs.shape[0]
        if np.ndim(new.mu) == 0 or new.mu.shape[0] != n_c:
            new.mu = np.broadcast_to(np.asarray(new.mu, dtype=float), (n_c,)).copy()
        if new.forces is not None:
            if new.forces.ndim == 1:
                new.forces = new.forces[:, None]
            if new.forces.shape[1] < new.dim:
                new.forces = np.hstack([new.forces, np.zeros((n_c, new.dim - new.forces.shape[1]))])
        if geometry:
            shifts = changes.get("shifts")
            nrm, gap, geo_shift = new._geometry(new.pairs, None if shifts is None else new.shifts)
            new.normals = nrm
            if changes.get("gaps") is None:
                new.gaps = gap
            if changes.get("points") is None:
                j = new.pairs[:, 1]
                pts = new.positions[j] + geo_shift * (0 if new.cell is None else new.cell.lengths)
                new.points = pts - (new.radii[j] + 0.5 * new.gaps)[:, None] * nrm
            new.shifts = geo_shift
        for arr in new._arrays():
            arr.flags.writeable = False
        return new

    def subset_contacts(self, keep: ArrayLike) -> ContactNetwork:
        """A network with only the contacts selected by ``keep`` (bool mask or indices)."""
        idx = np.arange(self.n_contacts)[np.asarray(keep)]
        kw = self._kwargs()
        for key in ("pairs", "normals", "points", "gaps", "mu", "shifts"):
            kw[key] = kw[key][idx]
        if self.forces is not None:
            kw["forces"] = self.forces[idx]
        return ContactNetwork(**kw)

    @property
    def normal_forces(self) -> NDArray[np.float64]:
        """Normal forces r_n (n_c,); raises if the network carries no forces."""
        if self.forces is None:
            raise NetworkError("this network carries no contact forces; solve or read them first")
        return self.forces[:, 0]

    @property
    def friction_source(self) -> str | None:
        """Where the network's friction coefficients came from, or None.

        None when every ``mu`` is 0 or when the reader filled ``mu`` in by
        default (``meta["mu_source"]`` starting with ``"default"``); otherwise
        ``meta["mu_source"]`` (a file, a parameter file, ``"argument"``), or
        ``"argument"`` for a network built in Python with ``mu > 0``.
        """
        src = str(self.meta.get("mu_source", "argument"))
        if not np.any(self.mu > 0) or src.startswith("default"):
            return None
        return src

    def resolve_friction(self, friction: bool | None, caller: str) -> bool:
        """The friction switch a computation uses: ``friction``, or the network's own.

        ``None`` means "as the network says": Coulomb cones when
        :attr:`friction_source` is not None, frictionless otherwise. ``True`` on
        a network whose ``mu`` is 0 everywhere or came from no source raises
        :class:`~contactopt.errors.OptionError` naming the reader option that
        gives it.
        """
        if friction is None:
            return self.friction_source is not None
        if friction and self.friction_source is None:
            files = self.meta.get("files") or self.meta.get("file")
            where = f" read from {', '.join(map(str, files)) if isinstance(files, list) else files}" if files else ""
            why = ("its mu is 0 on every contact" if not np.any(self.mu > 0)
                   else f"its mu came from no source ({self.meta.get('mu_source')})")
            raise OptionError(
                f"{caller}: friction=True (--friction) but the network{where} has no friction coefficient: {why}. Give it to "
                "the reader: contactopt.read(path, mu=0.4) (command line: --option mu=0.4), or mu= when building "
                "the network"
            )
        return bool(friction)

    @property
    def force_unit(self) -> str:
        """Unit of the contact forces: ``meta["force_unit"]``, default ``"N"``.

        2D codes differ: LAMMPS 2D forces are in N (disks of unit thickness),
        LMGC90 2D forces are per unit thickness (``"N/m"``).
        """
        return str(self.meta.get("force_unit", "N"))

    @property
    def stress_unit(self) -> str:
        """Unit of a stress computed from these forces (force per length^(d-1))."""
        known = {("N", 3): "Pa", ("N", 2): "N/m", ("N/m", 2): "Pa"}
        return known.get((self.force_unit, self.dim), f"{self.force_unit}/m^{self.dim - 1}")

    def body_name(self, b: int) -> str:
        """Readable name of body ``b`` for messages."""
        if b < self.n_particles:
            return f"particle {b} (id {self.ids[b]})"
        return f"boundary {b - self.n_particles} ({self.boundaries[b - self.n_particles].name})"

    def __repr__(self) -> str:
        per = "" if self.cell is None else f", periodic={self.cell.periodic.tolist()}"
        frc = "" if self.forces is None else ", with forces"
        return (
            f"ContactNetwork(dim={self.dim}, n_particles={self.n_particles}, "
            f"n_boundaries={self.n_boundaries}, n_contacts={self.n_contacts}{per}{frc})"
        )
