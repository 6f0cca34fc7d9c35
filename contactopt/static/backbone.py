"""The load-bearing backbone of a packing with no static solution.

A packing exported by a DEM code before it has fully relaxed often admits no
static forces (:func:`contactopt.solve_static` says ``infeasible`` and returns
a mechanism). :func:`backbone` finds the part that does: the largest set of
particles ``B`` (ties broken by more contacts) such that the sub-network of
``B`` -- its particles, the contacts among them and to the boundaries, the
loads on them -- has forces ``r`` in the contact cones with ``H_B r + F_B =
0``. It returns that sub-network, its forces, and for every removed particle a
reason.

Formulation
-----------
Removing a particle removes its rows of ``H r + F = 0`` *and* its contacts
(their forces vanish, so the neighbours lose them). Boundary DOFs (loaded
walls) and the cell rows of a periodic network are never relaxed. With
``z_p in {0, 1}`` (kept) the maximum feasible subsystem is the mixed-integer
program

.. math::

    \\max \\sum_p z_p + \\epsilon \\sum_a y_a \\quad \\text{s.t.} \\quad
    H_p r + F_p z_p = 0 \\;(\\text{rows of particle } p), \\qquad
    H_h r + F_h(y) = 0 \\;(\\text{boundary and cell rows}),

    r_a \\in K_a, \\qquad r_{a,n} \\le M y_a, \\qquad
    y_a \\le z_i,\\; y_a \\le z_j,\\; y_a \\ge z_i + z_j - 1,

``y_a`` the contact kept flag (both of its particles kept), ``epsilon =
1/(n_c + 1)`` (the tie break: one more particle outweighs every contact).
A removed particle's rows read ``H_p r = 0`` because all its contacts are
zero: no slack variable and no big-M is needed there; the only big-M is the
force cap ``M``. It is NP-hard in general (maximum feasible subsystem).

Periodic cells (``cell_stress``)
--------------------------------
With zero particle loads -- how a periodic DEM export is read -- feasibility
is monotone in the particle set: adding a particle with all its contacts at
zero force keeps any static solution static. So if the whole network has no
static solution under a *fixed* prescribed stress, no subset has one
(``cell_stress="fixed"`` then returns the empty backbone and says why). The
default for a periodic network with forces is ``cell_stress="carried"``: the
kept network must carry the stress that the file's forces on its kept
contacts carry, ``sigma_0(B) = sym(sum_{a in B} f_a (x) b_a) / V`` -- the
stress of its own forces, exactly as the reader defines the problem of a
periodic export -- without slack. ``F_h(y)`` is then linear in ``y``.

Methods
-------
``"slack"`` (default)
    Group-sparse slack program (a second-order cone program, Clarabel):
    a slack ``s_p`` on the rows of each particle, ``min sum_p w_p ||s_p||_2``
    subject to ``H r + F + s = 0``, ``r in K`` (the group lasso of the
    row violations, a convex surrogate of the number of unbalanced
    particles). The particles with ``||s_p|| > drop_tol <N>`` are dropped,
    the program is solved again on the rest (removal changes what the
    neighbours see), until none has slack and the sub-network verifies with
    :func:`solve_static` (``feasibility``). ``reweight`` extra solves per
    round with ``w_p = 1/(||s_p||/<N> + 1e-3)`` (reweighted l1) sharpen the
    sparsity.
``"peel"``
    Peeling by certificates: solve the feasibility problem; when it is
    infeasible, drop the particles its mechanism moves; repeat.
``"milp"``
    The exact program above with ``scipy.optimize.milp`` (HiGHS), for
    polyhedral cones (frictionless, 2D friction); 3D Coulomb cones are
    replaced by an inscribed pyramid (``pyramid`` faces: every kept set it
    returns is static with the true cones) and, for the bound, by the
    circumscribed one. Exact for forces ``r_n <= M`` (``force_cap``; default
    100 times the largest normal force of the first slack program, at
    least 100 <N>); with ``time_limit`` it returns the best set found and
    HiGHS's dual bound.

``refine`` (the two heuristics): after the fixed point, removed particles are
tried back one at a time, least slack in the diagnostic program (below)
first, in passes until a pass adds none; each is kept when the sub-network
with it still verifies. A particle that had contacts but has none left in the
backbone is removed (reason ``"isolated"``); one that never had a contact
stays. The heuristics return verified static sets: lower bounds on the
optimum.

Loaded boundary DOFs and the cell rows are never relaxed; when no particle
set can balance them the status is ``infeasible`` and the backbone empty.

Reasons
-------
For the final partition, a diagnostic slack program keeps every backbone
particle balanced exactly and gives each removed particle ``p``, with all its
contacts, the slack ``s_p``: ``g_p = H_p r + F_p = -s_p`` is the generalised
force (force and torque / R) that ``p`` lacks. The reason is the first of
these tests on ``g_p`` that fails, with only ``p``'s own contacts:

``"isolated"``
    ``p`` had contacts but none is left in the backbone.
``"too_few_contacts"``
    ``-g_p`` is not in the range of ``p``'s contact columns: no forces on
    its contacts, of any sign and with unlimited friction, supply it
    (fewer contacts, or contacts in worse positions, than its load needs:
    no contact, one contact under a load off its normal, a disk on a slope
    that would roll).
``"needs_tension"``
    It is in the range, but only with a negative normal force on some
    contact (tested with ``r_n >= 0`` and unlimited friction).
``"friction_saturated"``
    Compressive forces supply it, but only with ``||r_t|| > mu r_n`` on
    some contact (frictional problems only).
``"collective"``
    ``p``'s contacts could supply ``-g_p`` inside their cones, but the
    reactions would unbalance the backbone: ``p`` fails together with its
    neighbours (a mechanism that moves a group), not alone.

A test fails when the least-squares residual exceeds ``1e-6 ||g_p||``.

Examples
--------
>>> import numpy as np
>>> from contactopt import ContactNetwork, Wall
>>> floor = Wall([0.0, 0.0], [0.0, 1.0], name="floor")
>>> ceiling = Wall([0.0, 3.0], [0.0, -1.0], name="ceiling")
>>> net = ContactNetwork([[0.0, 1.0], [3.0, 2.0]], [1.0, 1.0], [[2, 0], [3, 1]],
...                      boundaries=[floor, ceiling], loads=[[0.0, -1.0], [0.0, -1.0]])
>>> bb = backbone(net, friction=False)
>>> bb.kept.tolist(), bb.reasons
([True, False], {1: 'needs_tension'})
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from types import SimpleNamespace
from typing import Any, cast

import numpy as np
import scipy.sparse as sp
from numpy.typing import ArrayLike, NDArray

from ..errors import NetworkError, OptionError
from ..network import ContactNetwork, PeriodicCell
from .cones import linear_rows, soc_rows
from .problem import StaticProblem
from .result import StaticResult, Status

__all__ = ["backbone", "Backbone", "particle_subnetwork", "REASONS", "BACKBONE_METHODS"]

REASONS = ("isolated", "too_few_contacts", "needs_tension", "friction_saturated", "collective")
"""Reasons for a removed particle, in the order they are tested (module docstring)."""

BACKBONE_METHODS = ("slack", "peel", "milp")

_LOCAL_TOL = 1e-6
_MAX_ROUNDS = 200


# --------------------------------------------------------------------- sub-networks
def particle_subnetwork(
    network: ContactNetwork, keep: ArrayLike, cell_stress: str = "fixed", components: int | None = None,
) -> tuple[ContactNetwork, NDArray[np.int64]]:
    """The network of the kept particles, their contacts among them and to the boundaries.

    Parameters
    ----------
    network : ContactNetwork
    keep : (n_p,) bool array_like or indices
        The particles to keep.
    cell_stress : {"fixed", "carried"}
        Periodic cells: keep the prescribed stress (``"fixed"``), or prescribe
        the stress that the network's forces on the kept contacts carry
        (``"carried"``; module docstring).
    components : int, optional
        ``"carried"``: the force components that count (1: normal forces
        only, as a frictionless model sees them); default all.

    Returns
    -------
    sub : ContactNetwork
        Particles renumbered in their order, boundaries unchanged, loads of the
        kept particles, the contacts' geometry, friction and forces.
    contacts : (n_c_kept,) ndarray of int
        Index in ``network`` of each contact of ``sub``.
    """
    mask = _mask(keep, network.n_particles, "particle_subnetwork")
    n_p, n_b = network.n_particles, network.n_boundaries
    cmask = _contact_mask(network, mask)
    idx = np.flatnonzero(cmask)
    new = np.full(n_p + n_b, -1, dtype=np.int64)
    new[np.flatnonzero(mask)] = np.arange(int(mask.sum()))
    new[n_p:] = int(mask.sum()) + np.arange(n_b)
    cell = network.cell
    if cell is not None and cell_stress == "carried":
        cell = PeriodicCell(cell.lo, cell.hi, cell.periodic, _carried_stress(network, idx, components))
    sub = ContactNetwork(
        network.positions[mask], network.radii[mask], new[network.pairs[idx]],
        masses=network.masses[mask], inertia=network.inertia[mask], velocities=network.velocities[mask],
        spins=network.spins[mask], ids=network.ids[mask], boundaries=network.boundaries,
        normals=network.normals[idx], points=network.points[idx], gaps=network.gaps[idx], mu=network.mu[idx],
        forces=None if network.forces is None else network.forces[idx], shifts=network.shifts[idx],
        loads=network.loads[mask], torques=network.torques[mask], cell=cell, meta=dict(network.meta),
    )
    return sub, idx


def _carried_stress(network: ContactNetwork, contacts: NDArray[np.int64],
                    components: int | None) -> NDArray[np.float64]:
    from ..stress import stress_tensor

    if network.forces is None:
        raise OptionError("backbone: cell_stress='carried' needs a network with forces (the stress they carry); "
                          "pass cell_stress='fixed'")
    r = network.forces if components is None else _model_forces(network, components)
    return stress_tensor(network, r, contacts=contacts, volume="cell")


def _mask(keep: ArrayLike, n: int, caller: str) -> NDArray[np.bool_]:
    arr = np.asarray(keep)
    if arr.dtype == bool:
        if arr.shape != (n,):
            raise NetworkError(f"{caller}: keep has shape {arr.shape}; expected a ({n},) bool mask or indices")
        return arr.copy()
    out = np.zeros(n, dtype=bool)
    idx = arr.astype(np.int64).ravel()
    if idx.size and (idx.min() < 0 or idx.max() >= n):
        raise NetworkError(f"{caller}: keep holds particle index {int(idx.max())}; the network has {n} particles")
    out[idx] = True
    return out


def _contact_mask(network: ContactNetwork, keep: NDArray[np.bool_]) -> NDArray[np.bool_]:
    kb = np.concatenate([keep, np.ones(network.n_boundaries, dtype=bool)])
    return kb[network.pairs[:, 0]] & kb[network.pairs[:, 1]]


# --------------------------------------------------------------------- result
@dataclass(eq=False)
class Backbone:
    """The load-bearing backbone of a network (module docstring).

    Attributes
    ----------
    network : ContactNetwork
        The input network.
    kept : (n_p,) bool ndarray
        Backbone particles.
    kept_contacts : (n_c,) bool ndarray
        Contacts of the backbone (both bodies kept).
    subnetwork : ContactNetwork
        The backbone as a network (particles renumbered), carrying
        :attr:`result`'s forces when it is solved.
    result : StaticResult or None
        The static solve of the backbone (formulation ``formulation``); None
        when the backbone is empty.
    reasons : dict
        Removed particle index -> one of :data:`REASONS`.
    missing : dict
        Removed particle index -> ``||g_p||`` in the force unit, the
        generalised force it lacks in the diagnostic program.
    rounds : (n_p,) int ndarray
        Round of removal (0 for kept particles, 1 the first round, -1 for
        the exact method).
    method : str
    status : Status
        ``solved`` when the backbone verifies; ``infeasible`` when no
        backbone exists (the cell or boundary rows alone cannot balance);
        ``inaccurate`` when the last verification failed; ``max_iter`` when
        the exact method found no set within its time limit.
    message : str
    time : float
        Seconds for the whole search (verification and final solve included).
    upper_bound : int or None
        An upper bound on the particles an optimal backbone keeps (the exact
        method's dual bound; otherwise None).
    info : dict
        Per-method figures (solves, rounds, MILP gap...).
    """

    network: ContactNetwork
    kept: NDArray[np.bool_]
    kept_contacts: NDArray[np.bool_]
    subnetwork: ContactNetwork
    result: StaticResult | None
    reasons: dict[int, str]
    missing: dict[int, float]
    rounds: NDArray[np.int64]
    method: str
    status: Status
    message: str
    time: float
    upper_bound: int | None = None
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def removed(self) -> NDArray[np.int64]:
        """Indices of the removed particles."""
        return np.flatnonzero(~self.kept)

    @property
    def n_kept(self) -> int:
        return int(self.kept.sum())

    @property
    def forces(self) -> NDArray[np.float64]:
        """(n_c, m) forces on the input network's contacts: the backbone's, zero on removed contacts."""
        m = self.result.r.shape[1] if self.result is not None else 1
        out = np.zeros((self.network.n_contacts, m))
        if self.result is not None:
            out[self.kept_contacts] = self.result.r
        return out

    def reason_counts(self) -> dict[str, int]:
        """How many removed particles have each reason."""
        vals = list(self.reasons.values())
        return {k: vals.count(k) for k in REASONS}

    def load_share(self, r: ArrayLike | None = None) -> float:
        """Share of ``sum N`` that the removed contacts carry under forces ``r`` (n_c, m) on the input
        network (default its own forces); NaN when it has none."""
        ref = self.network.forces if r is None else np.asarray(r, dtype=float).reshape(self.network.n_contacts, -1)
        if ref is None:
            return float("nan")
        n = np.maximum(ref[:, 0], 0.0)
        total = float(n.sum())
        return float(n[~self.kept_contacts].sum() / total) if total > 0 else float("nan")

    def statistics(self, r: ArrayLike | None = None, xi: float = 1.0) -> dict[str, Any]:
        """P(N/<N>) figures and the weak fraction with and without the removed part.

        ``with``: the forces ``r`` on the whole input network (default its
        own forces); ``without``: the backbone's solved forces. Each gives
        ``n``, ``mean_force``, ``weak_fraction`` (share of force-carrying
        contacts with ``N < xi <N>``), ``pressure_share`` of the weak contacts
        and the log-binned histogram (``centres``, ``density``).
        """
        from ..distribution import force_sample, histogram, weak_strong

        out: dict[str, Any] = {}
        ref = self.network.forces if r is None else r
        pairs = [("with", self.network, ref)]
        if self.result is not None:
            pairs.append(("without", self.subnetwork, self.result.r))
        for key, net, forces in pairs:
            if forces is None:
                continue
            smp = force_sample(net, forces)
            if smp.n == 0:
                continue
            ws = weak_strong(smp, xi)
            h = histogram(smp, scale="log")
            out[key] = {"n": smp.n, "mean_force": smp.mean_force, "weak_fraction": ws.weak_fraction,
                        "pressure_share": ws.pressure_share, "centres": h.centres.tolist(),
                        "density": h.density.tolist()}
        return out

    def summary(self) -> dict[str, Any]:
        """Plain-dict summary (JSON-serialisable)."""
        n_c = self.network.n_contacts
        return {
            "method": self.method, "status": self.status.value, "message": self.message,
            "n_particles": self.network.n_particles, "n_kept": self.n_kept,
            "n_removed": int(self.removed.size), "n_contacts": n_c,
            "n_contacts_kept": int(self.kept_contacts.sum()),
            "n_contacts_removed": int(n_c - self.kept_contacts.sum()),
            "removed": self.removed.tolist(),
            "removed_ids": self.network.ids[self.removed].tolist(),
            "reasons": {str(k): v for k, v in self.reasons.items()},
            "reason_counts": self.reason_counts(),
            "load_share_removed": self.load_share(),
            "upper_bound": self.upper_bound, "time": self.time,
            "result": None if self.result is None else self.result.summary(),
            "statistics": self.statistics(),
            "info": {k: v for k, v in self.info.items() if isinstance(v, (int, float, str, bool)) or v is None},
        }

    def __str__(self) -> str:
        n_p, n_c = self.network.n_particles, self.network.n_contacts
        rc = ", ".join(f"{v} {k.replace('_', ' ')}" for k, v in self.reason_counts().items() if v)
        s = (f"backbone ({self.method}): {self.status.value}; kept {self.n_kept} of {n_p} particles and "
             f"{int(self.kept_contacts.sum())} of {n_c} contacts in {self.time:.3g} s; removed "
             f"{self.removed.size} particles" + (f" ({rc})" if rc else ""))
        share = self.load_share()
        if np.isfinite(share):
            s += f", which carried {100 * share:.2f} % of sum N in the input forces"
        if self.upper_bound is not None:
            s += f"; an optimal backbone keeps at most {self.upper_bound}"
        return s


# --------------------------------------------------------------------- algebra
@dataclass(eq=False)
class _Full:
    """The full network's scaled algebra and the pieces every method slices."""

    net: ContactNetwork
    problem: StaticProblem
    prow: NDArray[np.bool_]          # rows of particles
    body: NDArray[np.int64]          # body of each row (cell rows: -1)
    ends: NDArray[np.int64]          # (n_c, 2) particle ends of each contact (-1: boundary)
    carried: sp.csr_matrix | None    # (n_rows, n_c): cell-row load contribution of each contact (scaled)
    fixed_F: NDArray[np.float64]

    @property
    def m(self) -> int:
        return self.problem.m

    def load(self, cmask: NDArray[np.bool_]) -> NDArray[np.float64]:
        """Scaled load vector F for the kept contacts (cell rows: carried stress when asked)."""
        if self.carried is None:
            return self.fixed_F
        F = self.fixed_F.copy()
        cell = self.body < 0
        F[cell] = -np.asarray(self.carried[:, np.flatnonzero(cmask)].sum(axis=1)).ravel()[cell]
        return F

    def slice(self, keep: NDArray[np.bool_]) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.bool_]]:
        """Row indices, contact indices and contact mask of a kept particle set."""
        kb = np.concatenate([keep, [True]])
        rows = np.flatnonzero(~self.prow | kb[np.where(self.prow, self.body, -1)])
        cmask = kb[self.ends[:, 0]] & kb[self.ends[:, 1]]
        return rows, np.flatnonzero(cmask), cmask


def _full(network: ContactNetwork, friction: bool, cell_stress: str) -> _Full:
    P = StaticProblem.from_network(network, friction)
    n_p = network.n_particles
    body = P.dofs.body.astype(np.int64)
    prow = (body >= 0) & (body < n_p)
    ends = network.pairs.copy()
    ends[ends >= n_p] = -1
    carried = None
    if network.cell is not None and cell_stress == "carried":
        if network.forces is None:
            raise OptionError("backbone: cell_stress='carried' needs a network with forces; pass cell_stress='fixed'")
        # per-contact cell-row contribution of the file's forces, in the model's components
        rf = _model_forces(network, P.m).ravel() / P.f_ref
        cell_rows = np.flatnonzero(body < 0)
        Hc = P.H[cell_rows].tocoo()
        C = sp.csr_matrix((Hc.data * rf[Hc.col], (cell_rows[Hc.row], Hc.col // P.m)),
                          shape=(P.n_dof, network.n_contacts))
        carried = C
    return _Full(network, P, prow, body, ends, carried, P.F.copy())


def _model_forces(network: ContactNetwork, m: int) -> NDArray[np.float64]:
    """The network's forces in the model's ``m`` components (normal only when frictionless), zero-padded."""
    assert network.forces is not None
    f = np.zeros((network.n_contacts, m))
    k = min(m, network.forces.shape[1])
    f[:, :k] = network.forces[:, :k]
    return f


def _cones(mu: NDArray[np.float64], m: int, n_x: int) -> tuple[list[sp.spmatrix], list[Any]]:
    """Clarabel rows (A blocks, cones) of the contact cones of ``len(mu)`` contacts, padded to ``n_x`` columns."""
    import clarabel

    n_c = mu.size
    stub = cast(StaticProblem, SimpleNamespace(n_contacts=n_c, m=m, mu=mu))
    pad = n_x - n_c * m
    G = linear_rows(stub)
    blocks = [sp.hstack([-G, sp.csr_matrix((G.shape[0], pad))])]
    cones: list[Any] = [clarabel.NonnegativeConeT(G.shape[0])]
    if m == 3:
        S = soc_rows(stub)
        blocks.append(sp.hstack([-S, sp.csr_matrix((S.shape[0], pad))]))
        cones.extend(clarabel.SecondOrderConeT(3) for _ in range(n_c))
    return blocks, cones


@dataclass
class _Slack:
    ok: bool
    r: NDArray[np.float64]            # scaled reactions on the contacts of the slice
    slack: NDArray[np.float64]        # per particle of the network: ||s_p|| (0 for hard or absent)
    g: dict[int, NDArray[np.float64]]  # per slacked particle: H_p r + F_p on its rows
    nbar: float


def _slack_program(full: _Full, keep: NDArray[np.bool_], soft: NDArray[np.bool_],
                   weights: NDArray[np.float64] | None = None, load_contacts: NDArray[np.bool_] | None = None,
                   eps: float = 1e-9) -> _Slack:
    """``min sum_p w_p ||s_p||`` over the soft particles of a kept set, s.t. ``H r + F + s = 0``, ``r in K``."""
    import clarabel

    P, m = full.problem, full.m
    rows, cols, cmask = full.slice(keep)
    F = full.load(cmask if load_contacts is None else load_contacts)[rows]
    cidx = (cols[:, None] * m + np.arange(m)).ravel()
    H = P.H[rows][:, cidx].tocsc()
    body = full.body[rows]
    srow = np.flatnonzero(full.prow[rows] & soft[np.where(full.prow[rows], body, 0)])
    sp_bodies = body[srow]
    plist, pinv = np.unique(sp_bodies, return_inverse=True)
    n_r, n_s, n_t = cidx.size, srow.size, plist.size
    n_x = n_r + n_s + n_t
    E = sp.csr_matrix((np.ones(n_s), (srow, np.arange(n_s))), shape=(rows.size, n_s))
    A_eq = sp.hstack([H, E, sp.csr_matrix((rows.size, n_t))])
    blocks: list[sp.spmatrix] = [A_eq]
    rhs = [-F]
    cones: list[Any] = [clarabel.ZeroConeT(rows.size)] if rows.size else []
    if not rows.size:
        blocks, rhs = [], []
    cb, cc = _cones(P.mu[cols], m, n_x)
    blocks += cb
    rhs += [np.zeros(b.shape[0]) for b in cb]
    cones += cc
    if n_t:
        order = np.argsort(pinv, kind="stable")
        counts = np.bincount(pinv, minlength=n_t)
        start = np.concatenate([[0], np.cumsum(counts + 1)[:-1]])
        r_t = start
        pos = np.empty(n_s, dtype=np.int64)
        k = np.zeros(n_t, dtype=np.int64)
        for s_i in order:
            p = pinv[s_i]
            k[p] += 1
            pos[s_i] = start[p] + k[p]
        n_g = int((counts + 1).sum())
        Ag = sp.csr_matrix((-np.ones(n_t + n_s), (np.concatenate([r_t, pos]),
                                                   np.concatenate([n_r + n_s + np.arange(n_t), n_r + np.arange(n_s)]))),
                           shape=(n_g, n_x))
        blocks.append(Ag)
        rhs.append(np.zeros(n_g))
        cones += [clarabel.SecondOrderConeT(int(c) + 1) for c in counts]
    q = np.zeros(n_x)
    w = np.ones(n_t) if weights is None else weights[plist]
    q[n_r + n_s:] = w
    A = sp.vstack(blocks, format="csc")
    b = np.concatenate(rhs)
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.max_threads = 1
    st.tol_feas = st.tol_gap_abs = st.tol_gap_rel = eps
    sol = clarabel.DefaultSolver(sp.csc_matrix((n_x, n_x)), q, A, b, cones, st).solve()
    name = str(sol.status).split(".")[-1]
    x = np.asarray(sol.x, dtype=float)
    ok = bool(name in ("Solved", "AlmostSolved") and np.all(np.isfinite(x)))
    slack = np.zeros(full.net.n_particles)
    g: dict[int, NDArray[np.float64]] = {}
    r = x[:n_r] if ok else np.zeros(n_r)
    if ok:
        s = x[n_r:n_r + n_s]
        norms = np.sqrt(np.bincount(pinv, weights=s**2, minlength=n_t))
        slack[plist] = norms
        for p_i, p in enumerate(plist):
            g[int(p)] = -s[pinv == p_i]
    rn = r.reshape(-1, m)[:, 0] if n_r else np.zeros(0)
    pos_n = rn[rn > 1e-9 * max(float(rn.max(initial=0.0)), 1e-300)]
    nbar = float(pos_n.mean()) if pos_n.size else 1.0
    return _Slack(ok, r, slack, g, nbar if nbar > 1e-6 else 1.0)


def _verify(full: _Full, keep: NDArray[np.bool_], friction: bool, cell_stress: str, tol: float,
            formulation: str = "feasibility") -> tuple[StaticResult | None, ContactNetwork, bool]:
    """Solve the kept sub-network (Clarabel): its result (None when there is nothing to solve), the
    sub-network, and whether it is static."""
    from .solve import solve_static

    if not keep.any():
        F = full.load(np.zeros(full.net.n_contacts, dtype=bool))
        # a loaded wall or a fixed cell stress with no particle left to carry it is not static
        return None, _empty(full.net), not bool(np.any(F[~full.prow] != 0))
    sub, _ = particle_subnetwork(full.net, keep, cell_stress if full.net.cell is not None else "fixed", full.m)
    if sub.n_contacts == 0 and not _has_load(sub):
        return None, sub, True
    res = solve_static(sub, formulation, "clarabel", friction=friction, tol=tol)
    return res, sub, res.status is Status.SOLVED


def _empty(network: ContactNetwork) -> ContactNetwork:
    return particle_subnetwork(network, np.zeros(network.n_particles, dtype=bool))[0]


def _drop_isolated(full: _Full, keep: NDArray[np.bool_]) -> NDArray[np.bool_]:
    """Kept particles that had contacts but have none left in the backbone (module docstring, "isolated")."""
    net = full.net
    cm = _contact_mask(net, keep)
    had = np.zeros(net.n_particles, dtype=bool)
    left = np.zeros(net.n_particles, dtype=bool)
    for e in (0, 1):
        sel = full.ends[:, e] >= 0
        had[full.ends[sel, e]] = True
        left[full.ends[sel & cm, e]] = True
    return keep & had & ~left


def _has_load(net: ContactNetwork) -> bool:
    from ..assembly import load_vector

    return bool(np.any(load_vector(net, False) != 0))


# --------------------------------------------------------------------- methods
def _neighbours(full: _Full, ps: NDArray[np.int64], keep: NDArray[np.bool_]) -> NDArray[np.int64]:
    """Kept particles that share a contact with one of ``ps``."""
    e0, e1 = full.ends[:, 0], full.ends[:, 1]
    touch = np.isin(e0, ps) | np.isin(e1, ps)
    nb = np.concatenate([e0[touch], e1[touch]])
    nb = np.unique(nb[nb >= 0])
    return nb[keep[nb]]


def _slack_method(full: _Full, friction: bool, cell_stress: str, tol: float, drop_tol: float, lookahead: int,
                  reweight: int, info: dict[str, Any]) -> tuple[NDArray[np.bool_], NDArray[np.int64], float]:
    n_p = full.net.n_particles
    keep = np.ones(n_p, dtype=bool)
    rounds = np.zeros(n_p, dtype=np.int64)
    rmax = 0.0
    solves = 1
    if _verify(full, keep, friction, cell_stress, tol)[2]:  # static as it is: nothing to remove
        info["slack_solves"], info["rounds"] = solves, 0
        return keep, rounds, rmax
    for rnd in range(1, n_p + 2):
        w = None
        sol = None
        for _ in range(1 + max(reweight, 0)):
            sol = _slack_program(full, keep, keep, w)
            solves += 1
            if not sol.ok:
                break
            w = 1.0 / (sol.slack / sol.nbar + 1e-3)
        assert sol is not None
        if not sol.ok:
            info["failed"] = "the slack program failed (boundary or cell rows cannot be balanced)"
            break
        if rnd == 1:
            rmax = float(np.max(sol.r.reshape(-1, full.m)[:, 0], initial=0.0))
        drop = keep & (sol.slack > drop_tol * sol.nbar)
        n_bad = int(drop.sum())
        if 0 < n_bad <= lookahead:
            # look ahead (Chinneck's MaxFS rule): of the unbalanced particles and their neighbours,
            # remove the one whose removal leaves the least total slack
            bad = np.flatnonzero(drop)
            cand = np.unique(np.concatenate([bad, _neighbours(full, bad, keep)]))
            cand = cand[np.argsort(-sol.slack[cand], kind="stable")][: max(lookahead, n_bad)]
            best, best_score = int(bad[np.argmax(sol.slack[bad])]), np.inf
            for c in cand:
                trial = keep.copy()
                trial[c] = False
                tsol = _slack_program(full, trial, trial)
                solves += 1
                score = float(tsol.slack.sum()) / tsol.nbar if tsol.ok else np.inf
                if score < best_score - 1e-9:
                    best, best_score = int(c), score
            drop = np.zeros(n_p, dtype=bool)
            drop[best] = True
        if not drop.any():
            _, _, ok = _verify(full, keep, friction, cell_stress, tol)
            solves += 1
            if ok:
                break
            # slack below drop_tol but not static: drop the worst one
            cand = np.where(keep, sol.slack, -1.0)
            drop = np.zeros(n_p, dtype=bool)
            drop[int(np.argmax(cand))] = True
        keep &= ~drop
        rounds[drop] = rnd
        if not keep.any():
            break
    info["slack_solves"] = solves
    info["rounds"] = int(rounds.max())
    return keep, rounds, rmax


def _peel_method(full: _Full, friction: bool, cell_stress: str, tol: float,
                 info: dict[str, Any]) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
    n_p = full.net.n_particles
    keep = np.ones(n_p, dtype=bool)
    rounds = np.zeros(n_p, dtype=np.int64)
    for rnd in range(1, _MAX_ROUNDS + 1):
        res, _, ok = _verify(full, keep, friction, cell_stress, tol)
        if ok or res is None:
            break
        where = np.flatnonzero(keep)
        if res.mechanism is not None and res.mechanism.moving_particles.size:
            drop_idx = where[res.mechanism.moving_particles]
        else:  # no certificate: drop the worst-balanced particle of the best effort
            br = res.problem.body_residuals(res.r_scaled)
            grp = np.unique(res.problem.group)
            bodies = grp[grp >= 0] // 2
            worst = bodies[np.argmax(br[grp >= 0])] if bodies.size else 0
            drop_idx = where[[min(int(worst), where.size - 1)]]
        keep[drop_idx] = False
        rounds[drop_idx] = rnd
        if not keep.any():
            break
    info["rounds"] = int(rounds.max())
    return keep, rounds


def _milp_method(full: _Full, force_cap: float, time_limit: float | None, pyramid: int, outer: bool,
                 info: dict[str, Any]) -> tuple[NDArray[np.bool_] | None, float | None]:
    from scipy.optimize import Bounds, LinearConstraint, milp

    net, P, m = full.net, full.problem, full.m
    n_p, n_c = net.n_particles, net.n_contacts
    n_r = n_c * m
    n_x = n_r + n_p + n_c
    iz, iy = n_r, n_r + n_p
    rows_A: list[sp.spmatrix] = []
    lo: list[NDArray[np.float64]] = []
    hi: list[NDArray[np.float64]] = []
    # equilibrium: particle rows H_p r + F_p z_p = 0; hard rows H_h r - C y = F_h (fixed part)
    H = P.H.tocsr()
    F = full.fixed_F
    n_dof = H.shape[0]
    Zp = sp.csr_matrix((np.where(full.prow, F, 0.0)[full.prow], (np.flatnonzero(full.prow), full.body[full.prow])),
                       shape=(n_dof, n_p))
    if full.carried is not None:
        Cy = -full.carried  # H_h r - C y = 0  <=> H r + F(y) = 0 with F(y) = -C y on the cell rows
        b_h = np.where(full.body < 0, 0.0, F)
    else:
        Cy = sp.csr_matrix((n_dof, n_c))
        b_h = F
    b = np.where(full.prow, 0.0, -b_h)
    rows_A.append(sp.hstack([H, Zp, Cy]))
    lo.append(b)
    hi.append(b)
    # cones
    mu = P.mu
    base = np.arange(n_c) * m
    if m == 1:
        G = sp.identity(n_c, format="csr")
    elif m == 2:
        G = linear_rows(cast(StaticProblem, SimpleNamespace(n_contacts=n_c, m=2, mu=mu)))
    else:
        K = max(int(pyramid), 3)
        th = 2 * np.pi * np.arange(K) / K
        mu_eff = mu * (1.0 if outer else np.cos(np.pi / K))
        rr, cc, vv = [np.arange(n_c)], [base], [np.ones(n_c)]
        for k in range(K):
            row = n_c * (k + 1) + np.arange(n_c)
            rr += [row, row, row]
            cc += [base, base + 1, base + 2]
            vv += [mu_eff, -np.full(n_c, np.cos(th[k])), -np.full(n_c, np.sin(th[k]))]
        G = sp.csr_matrix((np.concatenate(vv), (np.concatenate(rr), np.concatenate(cc))),
                          shape=(n_c * (K + 1), n_r))
    rows_A.append(sp.hstack([G, sp.csr_matrix((G.shape[0], n_p + n_c))]))
    lo.append(np.zeros(G.shape[0]))
    hi.append(np.full(G.shape[0], np.inf))
    # r_n <= M y_a
    Mcap = sp.hstack([sp.csr_matrix((np.ones(n_c), (np.arange(n_c), base)), shape=(n_c, n_r)),
                      sp.csr_matrix((n_c, n_p)), -force_cap * sp.identity(n_c)])
    rows_A.append(Mcap)
    lo.append(np.full(n_c, -np.inf))
    hi.append(np.zeros(n_c))
    # y_a <= z_i, y_a <= z_j (particle ends), y_a >= z_i + z_j - 1
    for e in (0, 1):
        sel = np.flatnonzero(full.ends[:, e] >= 0)
        A = sp.csr_matrix((np.concatenate([np.ones(sel.size), -np.ones(sel.size)]),
                           (np.concatenate([np.arange(sel.size)] * 2),
                            np.concatenate([iy + sel, iz + full.ends[sel, e]]))), shape=(sel.size, n_x))
        rows_A.append(A)
        lo.append(np.full(sel.size, -np.inf))
        hi.append(np.zeros(sel.size))
    nz = (full.ends >= 0).sum(axis=1)
    rr, cc, vv = [np.arange(n_c)], [iy + np.arange(n_c)], [np.ones(n_c)]
    for e in (0, 1):
        sel = np.flatnonzero(full.ends[:, e] >= 0)
        rr.append(sel)
        cc.append(iz + full.ends[sel, e])
        vv.append(-np.ones(sel.size))
    rows_A.append(sp.csr_matrix((np.concatenate(vv), (np.concatenate(rr), np.concatenate(cc))), shape=(n_c, n_x)))
    lo.append(1.0 - nz.astype(float))
    hi.append(np.full(n_c, np.inf))
    # a particle with contacts counts only with at least one of them kept (no isolated particles)
    rr, cc = [], []
    for e in (0, 1):
        sel = np.flatnonzero(full.ends[:, e] >= 0)
        rr.append(full.ends[sel, e])
        cc.append(iy + sel)
    rr_a, cc_a = np.concatenate(rr), np.concatenate(cc)
    has = np.unique(rr_a)
    Ay = sp.csr_matrix((np.ones(rr_a.size), (rr_a, cc_a)), shape=(n_p, n_x)).tolil()
    Ay[has, iz + has] = -1.0
    Ay = Ay.tocsr()[has]
    rows_A.append(Ay)
    lo.append(np.zeros(has.size))
    hi.append(np.full(has.size, np.inf))
    A = sp.vstack(rows_A, format="csr")
    c = np.zeros(n_x)
    c[iz:iy] = -1.0
    c[iy:] = -1.0 / (n_c + 1)
    lb = np.full(n_x, -np.inf)
    ub = np.full(n_x, np.inf)
    lb[iz:], ub[iz:] = 0.0, 1.0
    integrality = np.zeros(n_x)
    integrality[iz:] = 1
    opts: dict[str, Any] = {"disp": False}
    if time_limit is not None:
        opts["time_limit"] = float(time_limit)
    res = milp(c, constraints=LinearConstraint(A, np.concatenate(lo), np.concatenate(hi)),
               integrality=integrality, bounds=Bounds(lb, ub), options=opts)
    info["milp_status"] = int(res.status)
    info["milp_message"] = str(res.message)
    bound = getattr(res, "mip_dual_bound", None)
    ub_count = None if bound is None or not np.isfinite(bound) else float(-bound)
    info["milp_gap"] = None if getattr(res, "mip_gap", None) is None else float(res.mip_gap)
    if res.x is None:
        return None, ub_count
    return np.asarray(res.x[iz:iy] > 0.5), ub_count


def _refine(full: _Full, keep: NDArray[np.bool_], friction: bool, cell_stress: str, tol: float,
            info: dict[str, Any], max_passes: int = 10) -> NDArray[np.bool_]:
    """Try removed particles back (least diagnostic slack first), in passes until none is added; each is
    kept when the sub-network with it still verifies."""
    keep = keep.copy()
    tries = added = passes = 0
    for _ in range(max_passes):
        passes += 1
        removed = np.flatnonzero(~keep)
        if not removed.size:
            break
        diag = _slack_program(full, np.ones_like(keep), ~keep, load_contacts=_load_contacts(full, keep))
        order = removed[np.argsort(diag.slack[removed], kind="stable")] if diag.ok else removed
        gained = 0
        for p in order:
            trial = keep.copy()
            trial[p] = True
            if _drop_isolated(full, trial)[p]:
                continue
            _, _, ok = _verify(full, trial, friction, cell_stress, tol)
            tries += 1
            if ok:
                keep = trial
                gained += 1
        added += gained
        if not gained:
            break
    info["refine_tries"] = tries
    info["refine_added"] = added
    info["refine_passes"] = passes
    return keep


def _load_contacts(full: _Full, keep: NDArray[np.bool_]) -> NDArray[np.bool_]:
    return full.slice(keep)[2]


def _local_reason(full: _Full, p: int, g: NDArray[np.float64], rows: NDArray[np.int64]) -> str:
    """The first failing test of the module docstring for particle ``p`` lacking ``g`` on ``rows``."""
    from scipy.optimize import lsq_linear

    P, m = full.problem, full.m
    gn = float(np.linalg.norm(g))
    if gn == 0:
        return "collective"
    cons = np.flatnonzero((full.ends[:, 0] == p) | (full.ends[:, 1] == p))
    if cons.size == 0:
        return "too_few_contacts"
    cidx = (cons[:, None] * m + np.arange(m)).ravel()
    A = P.H[rows][:, cidx].toarray()
    tolr = _LOCAL_TOL * gn
    x, *_ = np.linalg.lstsq(A, -g, rcond=None)
    if np.linalg.norm(A @ x + g) > tolr:
        return "too_few_contacts"
    lb = np.full(cidx.size, -np.inf)
    lb[::m] = 0.0
    sol = lsq_linear(A, -g, bounds=(lb, np.full(cidx.size, np.inf)), method="bvls", tol=1e-12)
    if np.linalg.norm(A @ sol.x + g) > tolr:
        return "needs_tension"
    if m == 1:
        return "collective"
    if _cone_residual(A, g, P.mu[cons], m) > tolr:
        return "friction_saturated"
    return "collective"


def _cone_residual(A: NDArray[np.float64], g: NDArray[np.float64], mu: NDArray[np.float64], m: int) -> float:
    """``min ||A x + g||`` over x in the Coulomb cones (Clarabel, tiny)."""
    import clarabel

    n = A.shape[1]
    k = A.shape[0]
    n_x = n + 1
    q = np.zeros(n_x)
    q[-1] = 1.0
    soc = sp.vstack([sp.csr_matrix(([-1.0], ([0], [n])), shape=(1, n_x)),
                     sp.hstack([-sp.csr_matrix(A), sp.csr_matrix((k, 1))])])
    cb, cc = _cones(mu, m, n_x)
    Amat = sp.vstack([soc, *cb], format="csc")
    b = np.concatenate([[0.0], g, *[np.zeros(c.shape[0]) for c in cb]])
    st = clarabel.DefaultSettings()
    st.verbose = False
    st.tol_feas = st.tol_gap_abs = st.tol_gap_rel = 1e-10
    sol = clarabel.DefaultSolver(sp.csc_matrix((n_x, n_x)), q, Amat, b,
                                 [clarabel.SecondOrderConeT(k + 1), *cc], st).solve()
    x = np.asarray(sol.x, dtype=float)
    return float(np.linalg.norm(A @ x[:n] + g)) if np.all(np.isfinite(x)) else float("inf")


def _reasons(full: _Full, keep: NDArray[np.bool_], isolated: NDArray[np.bool_]
             ) -> tuple[dict[int, str], dict[int, float]]:
    removed = np.flatnonzero(~keep)
    if not removed.size:
        return {}, {}
    diag = _slack_program(full, np.ones_like(keep), ~keep, load_contacts=_load_contacts(full, keep))
    reasons: dict[int, str] = {}
    missing: dict[int, float] = {}
    for p in removed:
        rows = np.flatnonzero(full.prow & (full.body == p))
        g = diag.g.get(int(p)) if diag.ok else None
        if g is None:
            g = full.fixed_F[rows]
        reasons[int(p)] = "isolated" if isolated[p] else _local_reason(full, int(p), g, rows)
        missing[int(p)] = float(np.linalg.norm(g)) * full.problem.f_ref
    return reasons, missing


# --------------------------------------------------------------------- front door
def backbone(
    network: ContactNetwork,
    friction: bool | None = None,
    method: str = "slack",
    formulation: str = "min_norm",
    tol: float = 1e-6,
    cell_stress: str | None = None,
    refine: bool = True,
    drop_tol: float = 1e-4,
    lookahead: int = 0,
    reweight: int = 1,
    force_cap: float | None = None,
    time_limit: float | None = None,
    pyramid: int = 8,
) -> Backbone:
    """The largest sub-network with a static solution, its forces, and why the rest is removed.

    Parameters
    ----------
    network : ContactNetwork
        With loads (particle loads, loaded walls or a periodic cell's stress).
    friction : bool or None
        As in :func:`contactopt.solve_static` (None: as the network says).
    method : {"slack", "peel", "milp"}
        Group-sparse slack program, peeling by certificates, or the exact
        mixed-integer program (module docstring).
    formulation : str
        Formulation of the final solve of the backbone's forces (default the
        unique ``min_norm`` selection, for statistics).
    tol : float
        Equilibrium tolerance (per-body residual / <N>) of every verification.
    cell_stress : {"carried", "fixed"} or None
        Periodic cells (module docstring); default ``"carried"`` when the
        network has forces, else ``"fixed"``.
    refine : bool
        Heuristics: try removed particles back after the fixed point.
    drop_tol : float
        Slack method: a particle is unbalanced when ``||s_p|| > drop_tol <N>``.
    lookahead : int
        Slack method: when at most this many particles are unbalanced, each of
        them and of their neighbours (up to ``lookahead`` candidates, largest
        slack first) is tried out and the one whose removal leaves the least
        total slack goes; more, and they all go. 0 (default): always all (on
        the settling LIGGGHTS pile the look-ahead did not stop the cascade
        and cost a slack program per candidate; docs/backbone.md).
    reweight : int
        Slack method: reweighted solves per round.
    force_cap : float, optional
        Exact method: the cap ``M`` on every normal force, in the network's
        force unit (module docstring for the default).
    time_limit : float, optional
        Exact method: HiGHS time limit in seconds (then the best set found,
        with the dual bound as :attr:`Backbone.upper_bound`).
    pyramid : int
        Exact method, 3D friction: faces of the pyramids replacing the cones.

    Returns
    -------
    Backbone

    Raises
    ------
    OptionError
        Unknown method or ``cell_stress``; ``milp`` on a network too large
        for it; ``cell_stress="carried"`` without forces.
    NetworkError
        A network without particles.

    Notes
    -----
    The heuristics return a feasible (verified) set, a lower bound on the
    optimum; ``milp`` solved to optimality is the optimum for forces below
    its cap, and its dual bound (with the circumscribed pyramid in 3D) an
    upper bound. See docs/backbone.md for measured gaps and times.
    """
    t0 = time.perf_counter()
    if method not in BACKBONE_METHODS:
        raise OptionError(f"backbone: unknown method {method!r}; available: {', '.join(BACKBONE_METHODS)}")
    if network.n_particles == 0:
        raise NetworkError("backbone: the network has no particles")
    if cell_stress is None:
        cell_stress = "carried" if (network.cell is not None and network.forces is not None) else "fixed"
    if cell_stress not in ("carried", "fixed"):
        raise OptionError(f"backbone: cell_stress must be 'carried' or 'fixed', got {cell_stress!r}")
    if not (np.isfinite(tol) and tol > 0):
        raise OptionError(f"backbone: tol must be a positive number, got {tol}")
    fr = network.resolve_friction(friction, "backbone")
    if network.cell is None:
        cell_stress = "fixed"
    full = _full(network, fr, cell_stress)
    info: dict[str, Any] = {"cell_stress": cell_stress}
    n_p = network.n_particles
    upper: int | None = None
    status, message = Status.SOLVED, ""
    zero_loads = not np.any(network.loads) and not np.any(network.torques)
    if network.cell is not None and cell_stress == "fixed" and zero_loads:
        _, _, ok = _verify(full, np.ones(n_p, dtype=bool), fr, cell_stress, tol)
        if ok:
            keep, rounds = np.ones(n_p, dtype=bool), np.zeros(n_p, dtype=np.int64)
        else:
            keep, rounds = np.zeros(n_p, dtype=bool), np.ones(n_p, dtype=np.int64)
            status = Status.INFEASIBLE
            message = ("no backbone: with zero particle loads feasibility is monotone in the particles, so no "
                       "subset carries the fixed cell stress that the whole network cannot; use "
                       "cell_stress='carried'")
    elif method == "milp":
        if not (full.m <= 2 or pyramid >= 3):
            raise OptionError("backbone: pyramid must be >= 3")
        if force_cap is None:
            sol = _slack_program(full, np.ones(n_p, dtype=bool), np.ones(n_p, dtype=bool))
            rmax = float(np.max(sol.r.reshape(-1, full.m)[:, 0], initial=0.0)) if sol.ok else 0.0
            cap = max(100.0 * rmax, 100.0 * sol.nbar)
        else:
            cap = float(force_cap) / full.problem.f_ref
        info["force_cap"] = cap * full.problem.f_ref
        found, bound = _milp_method(full, cap, time_limit, pyramid, False, info)
        if full.m == 3:
            _, bound_o = _milp_method(full, cap, time_limit, pyramid, True, {})
            bound = bound_o
        if bound is not None:
            upper = int(np.floor(bound + 1e-6))
        keep = np.zeros(n_p, dtype=bool) if found is None else found
        rounds = np.where(keep, 0, -1).astype(np.int64)
        if found is None and info["milp_status"] == 2:
            status = Status.INFEASIBLE
            message = (f"no backbone with every normal force <= {info['force_cap']:.4g} {network.force_unit} (the force "
                       f"cap): the mixed-integer program is infeasible ({info['milp_message']})")
        elif found is None:
            status = Status.MAX_ITER
            message = f"milp found no feasible set within its limits: {info['milp_message']}"
    elif method == "slack":
        keep, rounds, _ = _slack_method(full, fr, cell_stress, tol, drop_tol, lookahead, reweight, info)
        if "failed" in info:
            status = Status.INFEASIBLE
            message = ("no backbone: the loads of the boundaries (or the cell) cannot be balanced even with "
                       "slack on every particle" if rounds.max() == 0 else
                       "no backbone found: once the unbalanced particles are removed, the loads of the boundaries "
                       "(or the cell) cannot be balanced (the heuristic's verdict, not a proof: method='milp' "
                       "decides)")
            rounds[keep] = int(rounds.max()) + 1
            keep = np.zeros(n_p, dtype=bool)
    else:
        keep, rounds = _peel_method(full, fr, cell_stress, tol, info)
    if method != "milp" and refine and status is Status.SOLVED:
        before = keep.copy()
        keep = _refine(full, keep, fr, cell_stress, tol, info)
        rounds[keep & ~before] = 0
    isolated = _drop_isolated(full, keep)
    keep &= ~isolated
    rounds[isolated] = int(rounds.max()) + 1
    res, sub, ok = _verify(full, keep, fr, cell_stress, tol, formulation)
    if status is Status.MAX_ITER:
        pass
    elif status is Status.SOLVED and not ok and not keep.any():
        status = Status.INFEASIBLE
        message = ("no backbone found: with every particle removed, the loads of the boundaries (or the cell) "
                   "remain unbalanced" + ("" if method == "milp" else " (method='milp' decides whether a set exists)"))
    elif status is Status.SOLVED and not ok:
        status = Status.INACCURATE
        message = (f"the backbone does not verify: {res.message if res is not None else ''}"
                   + (f"; {info['failed']}" if "failed" in info else ""))
    if res is not None and res.status is Status.SOLVED:
        sub = res.network()
    reasons, missing = _reasons(full, keep, isolated) if keep.any() or status is Status.SOLVED else ({}, {})
    if not message:
        message = f"kept {int(keep.sum())} of {n_p} particles"
    return Backbone(network=network, kept=keep, kept_contacts=_contact_mask(network, keep), subnetwork=sub,
                    result=res, reasons=reasons, missing=missing, rounds=rounds, method=method, status=status,
                    message=message, time=time.perf_counter() - t0, upper_bound=upper, info=info)
