"""Moreau--Jean time stepping of hard disks and spheres (docs/design.md section 4; paper Sec. II).

One step of length ``h`` (theta-method, ``theta in [0.5, 1]``):

1. **Detection with predicted gaps.** Pairs (and particle--boundary contacts)
   closer than ``detect_margin`` are candidates; a candidate is *active* when it
   closes within the step, ``g + h min(u_n^-, 0) <= GAP_TOL <R>`` (``g`` its gap,
   ``u_n^-`` its normal relative velocity), or already overlaps.
2. **The step problem** of the active contacts,
   :meth:`~contactopt.contact.ContactProblem.from_network`:
   ``M (v^+ - v^-) = h F + H r``, the Coulomb law on
   ``u~ = H^T v^+ + w + E u^-`` (Newton restitution ``e_n``, ``e_t`` on
   closing contacts), solved by :func:`~contactopt.contact.solve_contact`
   warm-started from the previous step's impulses of the same contacts.
3. **Update.** ``v^+ = v^- + M^{-1} (h F + H r)``,
   ``x^+ = x^- + h ((1 - theta) v^- + theta v^+)``; driven boundaries move with
   their imposed velocity, loaded ones with their computed one. Disks and
   spheres are symmetric, so orientations are not tracked; spins are.

The network returned carries the active contacts with their mean forces over
the step, ``r / h``, as ``forces``.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..assembly import dof_map, velocity_vector
from ..bodies import Cylinder, Wall
from ..detect import detect_pairs
from ..errors import OptionError
from ..network import ContactNetwork
from .problem import ContactProblem
from .solve import ContactResult, solve_contact

__all__ = ["StepResult", "cd_step", "GAP_TOL"]

GAP_TOL = 1e-9
"""A candidate whose predicted gap is below ``GAP_TOL`` mean radii is active."""


@dataclass
class StepResult:
    """One Moreau--Jean step: the network after it, and the contact problem's result.

    Attributes
    ----------
    network : ContactNetwork
        Positions, velocities and spins after the step; its contacts are the
        step's active ones, with ``forces`` the mean forces ``r / h``.
    result : ContactResult or None
        The solve (None when no contact was active).
    impulses : (n_active, m) array
        ``r``, for the next step's warm start (keyed by the network's pairs).
    n_candidates : int
        Contacts within ``detect_margin`` before the activity test.
    problem : ContactProblem
        The step's contact problem (what ``--dump-steps`` writes as FCLIB).
    seconds : dict
        Wall time of the phases: ``detect`` (candidates and activity),
        ``assemble`` (the step problem), ``solve`` and ``update``.
    """

    network: ContactNetwork
    result: ContactResult | None
    impulses: NDArray[np.float64]
    n_candidates: int
    problem: ContactProblem
    seconds: dict[str, float] = field(default_factory=dict)


def _pair_keys(pairs: NDArray[np.int64], n_bodies: int) -> NDArray[np.int64]:
    return pairs[:, 0].astype(np.int64) * n_bodies + pairs[:, 1]


def _warm(warm: tuple[NDArray[np.int64], NDArray[np.float64]] | None, pairs: NDArray[np.int64], n_bodies: int,
          m: int) -> NDArray[np.float64] | None:
    """The earlier step's impulses of the contacts that are still active, zero for the new ones."""
    if warm is None:
        return None
    old_pairs, old_r = warm
    if old_r.size == 0 or old_r.ndim != 2 or old_r.shape[1] != m:
        return None
    old = _pair_keys(old_pairs, n_bodies)
    order = np.argsort(old)
    new = _pair_keys(pairs, n_bodies)
    pos = np.clip(np.searchsorted(old[order], new), 0, old.size - 1)
    hit = old[order][pos] == new
    out = np.zeros((pairs.shape[0], m))
    out[hit] = old_r[order[pos[hit]]]
    return out.ravel()


def _moved(b: Wall | Cylinder, dx: NDArray[np.float64]) -> Wall | Cylinder:
    """The boundary translated by ``dx``."""
    return dataclasses.replace(b, point=b.point + dx) if np.any(dx) else b


def cd_step(
    network: ContactNetwork,
    dt: float,
    *,
    mu: float = 0.0,
    mu_wall: float | None = None,
    theta: float = 0.5,
    e_n: float = 0.0,
    e_t: float = 0.0,
    method: str = "nsgs",
    tol: float = 1e-8,
    max_iter: int | None = None,
    detect_margin: float | None = None,
    previous: StepResult | None = None,
    warm: tuple[NDArray[np.int64], NDArray[np.float64]] | None = None,
    options: dict[str, Any] | None = None,
) -> StepResult:
    """Advance ``network`` by one Moreau--Jean step of length ``dt`` (module docstring).

    Parameters
    ----------
    network : ContactNetwork
        Particles, boundaries, loads (gravity included), velocities and spins;
        its listed contacts are ignored (detection is redone).
    dt : float
        Time step.
    mu, mu_wall : float
        Friction coefficients of particle--particle and particle--boundary
        contacts (``mu_wall`` defaults to ``mu``); both 0 is the frictionless
        law (m = 1, no spins).
    theta : float
        Of the theta-method, in [0.5, 1].
    e_n, e_t : float
        Newton restitution coefficients.
    method, tol, max_iter, options
        Passed to :func:`solve_contact` (``tol`` in the Siconos error scaling).
    detect_margin : float, optional
        Largest gap of a candidate contact; default ``2 dt max|v|`` plus 1e-9
        mean radii (anything farther cannot close within the step).
    previous : StepResult, optional
        The last step, whose impulses warm-start this one.
    warm : (pairs, impulses), optional
        Instead of ``previous``: the pairs (body indices) and impulses ``r``
        (n, m) of an earlier step.
    """
    if not 0.5 <= theta <= 1.0:
        raise OptionError(f"cd_step: theta must be in [0.5, 1], got {theta}")
    if not (np.isfinite(dt) and dt > 0):
        raise OptionError(f"cd_step: dt must be a positive number, got {dt}")
    t0 = time.perf_counter()
    mu_w = mu if mu_wall is None else mu_wall
    friction = mu > 0 or mu_w > 0
    vmax = float(np.abs(network.velocities).max(initial=0.0))
    for b in network.boundaries:
        vmax = max(vmax, float(np.abs(b.velocity).max(initial=0.0)))
    margin = 2.0 * dt * vmax + 1e-9 * float(np.mean(network.radii)) if detect_margin is None else detect_margin
    pairs, shifts = detect_pairs(network.positions, network.radii, network.boundaries, network.cell, margin)
    n_p, n_bodies = network.n_particles, network.n_bodies
    wall = pairs[:, 0] >= n_p
    # detected pairs are canonical and unique: the step's networks skip the checks (ContactNetwork._derived)
    cand = network._derived(pairs=pairs, shifts=shifts if network.cell is not None else None, normals=None,
                            points=None, gaps=None, forces=None, mu=np.where(wall, mu_w, mu),
                            meta={**network.meta, "mu_source": "argument"})
    # predicted gaps: active when the contact closes within the step, to GAP_TOL mean radii (a resting
    # contact's gap is zero up to round-off)
    active = cand.gaps + dt * np.minimum(_normal_velocity(cand, friction), 0.0) <= GAP_TOL * float(
        np.mean(network.radii))
    net = cand._derived(**{k: getattr(cand, k)[active] for k in ("pairs", "normals", "points", "gaps", "mu",
                                                                 "shifts")}) if cand.n_contacts else cand
    t1 = time.perf_counter()
    dofs = dof_map(net, friction)
    m = net.dim if friction else 1
    problem = ContactProblem._from_network(net, dt, friction, e_n, e_t)
    t2 = time.perf_counter()
    result: ContactResult | None = None
    r = np.zeros(problem.n)
    if net.n_contacts:
        if warm is None and previous is not None:
            warm = (previous.network.pairs, previous.impulses)
        result = solve_contact(problem, method=method, tol=tol, max_iter=max_iter,
                               warm_start=_warm(warm, net.pairs, n_bodies, m), options=options)
        r = np.asarray(result.r, dtype=float).ravel()
    t3 = time.perf_counter()
    assert problem.M is not None and problem.H is not None and problem.f is not None  # built from a network
    v = velocity_vector(net, friction)
    v_new = (problem.f + problem.H @ r) / problem.M.diagonal()  # M v+ = H r + f, f = M v- + dt F
    v_mid = (1.0 - theta) * v + theta * v_new
    x = net.positions + dt * v_mid[dofs.particle_translation]
    if net.cell is not None:  # back into the periodic cell
        per = net.cell.periodic
        x[:, per] = net.cell.lo[per] + np.mod(x[:, per] - net.cell.lo[per], net.cell.lengths[per])
    vel = v_new[dofs.particle_translation]
    spins = v_new[dofs.particle_rotation] if dofs.particle_rotation is not None else net.spins
    bounds = []
    for k, b in enumerate(net.boundaries):
        vb = np.array(b.velocity, dtype=float)
        sel = dofs.body == n_p + k
        vb_mid = vb.copy()
        vb[dofs.component[sel]] = v_new[sel]
        vb_mid[dofs.component[sel]] = v_mid[sel]
        moving = np.array([kind != "fixed" for kind in b.dofs])
        nb = _moved(b, dt * vb_mid * moving)
        bounds.append(dataclasses.replace(nb, velocity=vb) if np.any(sel) else nb)
    out = net._derived(positions=x, velocities=vel, spins=spins, boundaries=bounds, normals=None, points=None,
                       gaps=None, forces=r.reshape(-1, m) / dt if net.n_contacts else None)
    seconds = {"detect": t1 - t0, "assemble": t2 - t1, "solve": t3 - t2, "update": time.perf_counter() - t3}
    return StepResult(network=out, result=result, impulses=r.reshape(-1, m), n_candidates=int(cand.n_contacts),
                      problem=problem, seconds=seconds)


def _normal_velocity(network: ContactNetwork, friction: bool) -> NDArray[np.float64]:
    """``u_n^-`` of every contact from the bodies' current velocities (driven boundaries included)."""
    from ..assembly import relative_velocity

    vb = np.array([b.velocity for b in network.boundaries]).reshape(network.n_boundaries, network.dim)
    return relative_velocity(network, network.velocities, network.spins if friction else None, vb)[:, 0]
