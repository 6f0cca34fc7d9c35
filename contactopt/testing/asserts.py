"""Assertions on contact forces, in the spirit of ``numpy.testing``.

Each raises ``AssertionError`` with a readable report (the worst bodies and
contacts, the scales used) and returns None when the check passes.

Measures (contactopt's own, :class:`contactopt.static.StaticProblem`)
--------------------------------------------------------------------
With ``r`` the (n_c, m) local reactions, normal first (m = 1 frictionless,
m = d Coulomb), and the sign convention of static equilibrium ``H r + F = 0``:

.. math::

    e(r) = \\max_b \\max(\\|f_b\\|, \\|\\tau_b\\| / R_b) / \\langle N \\rangle, \\qquad
    c(r) = \\max_a \\max(0, -r_{a,n}, \\|r_{a,t}\\| - \\mu_a r_{a,n}) / \\langle N \\rangle,

with ``(f_b, tau_b)`` body b's rows of ``H r + F`` (a loaded wall's free
DOFs, a periodic cell's strain rows as one body) and ``<N>`` the mean normal
force over the contacts with ``r_n > 0`` (the load unit of
:meth:`StaticProblem.from_network` when the forces vanish). The same ``tol``
means the same thing as :func:`contactopt.solve_static`'s ``tol``.

Examples
--------
>>> import numpy as np
>>> from contactopt import library
>>> from contactopt.testing import assert_admissible, assert_same_force_set
>>> net = library.disk_four_walls(mu=0.0)           # floor, top, left, right; weight 1
>>> assert_admissible(net, [1.0, 0.0, 0.0, 0.0])
>>> assert_same_force_set(net, [1.0, 0.0, 0.0, 0.0], [1.5, 0.5, 0.2, 0.2])  # a self-stress apart
>>> try:
...     assert_admissible(net, [0.9, 0.0, 0.0, 0.0])
... except AssertionError as e:
...     print(str(e).splitlines()[1])
equilibrium: worst body 0.1111 <N> > tol 1e-06 (1 of 1 bodies above tol):
"""

from __future__ import annotations

import dataclasses

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..errors import OptionError
from ..network import ContactNetwork
from ..static.problem import StaticProblem

__all__ = ["assert_admissible", "assert_same_force_set", "assert_counts", "TOL", "N_WORST"]

TOL = 1e-6
"""Default tolerance, relative to <N> (the default ``tol`` of :func:`contactopt.solve_static`)."""
N_WORST = 5
"""Default number of bodies and contacts listed in a report."""
ROUND_OFF = 1e-12
"""Residual components below ``ROUND_OFF * <N>`` are printed as 0 in reports."""


def _reactions(network: ContactNetwork, r: ArrayLike, friction: bool | None, caller: str,
               name: str = "r") -> tuple[NDArray[np.float64], bool]:
    """``r`` as (n_c, m) with the friction switch it implies (checked against ``friction``)."""
    R = np.asarray(r, dtype=float)
    if R.ndim == 1:
        R = R[:, None]
    n_c, d = network.n_contacts, network.dim
    if R.ndim != 2 or R.shape[0] != n_c or R.shape[1] not in (1, d):
        raise OptionError(f"{caller}: {name} has shape {np.shape(r)}; expected ({n_c},), ({n_c}, 1) frictionless "
                          f"or ({n_c}, {d}) with friction (n_c x m local reactions, normal first)")
    implied = R.shape[1] > 1
    if friction is None:
        return R, implied
    if bool(friction) != implied:
        got = f"{R.shape[1]} column{'s' if R.shape[1] > 1 else ''}"
        want = f"{d} columns (normal, tangential)" if friction else "1 column (normal forces)"
        raise OptionError(f"{caller}: friction={friction} but {name} has {got}; pass {want} or friction=None")
    return R, implied


def _fmt(v: NDArray[np.float64] | float, floor: float = 0.0) -> str:
    """Numbers to 4 digits, a vector in parentheses; entries below ``floor`` in magnitude (round-off) as 0."""
    a = np.atleast_1d(np.asarray(v, dtype=float))
    a = np.where(np.abs(a) < floor, 0.0, a)
    s = ", ".join(f"{x:.4g}" for x in a)
    return s if a.size == 1 and np.ndim(v) == 0 else f"({s})"


def _body_where(network: ContactNetwork, b: int) -> str:
    if b < 0:
        return "cell strain rows"
    if b < network.n_particles:
        return f"{network.body_name(b)} at {_fmt(network.positions[b])}"
    bnd = network.boundaries[b - network.n_particles]
    point = getattr(bnd, "point", None)
    return network.body_name(b) + ("" if point is None else f" through {_fmt(point)}")


def _body_report(network: ContactNetwork, problem: StaticProblem, rows: NDArray[np.float64], scale: float,
                 tol: float, n_worst: int) -> tuple[float, str, list[str]]:
    """The worst body of the per-DOF vector ``rows`` (scaled force units), a count and lines for those above ``tol``.

    A body's value is the larger of the norms of its force rows and its
    torque / R rows, divided by ``scale`` (the grouping of
    :meth:`StaticProblem.body_residuals`).
    """
    dofs = problem.dofs
    uniq, inv = np.unique(problem.group, return_inverse=True)
    per_group = np.sqrt(np.bincount(inv, weights=rows**2, minlength=uniq.size)) / scale
    body = np.where(uniq < 0, -1, uniq // 2)
    bodies = np.unique(body)
    value = np.zeros(bodies.size)
    np.maximum.at(value, np.searchsorted(bodies, body), per_group)
    if value.size == 0:
        return 0.0, "no bodies", []
    above = np.flatnonzero(~(value <= tol))
    order = above[np.argsort(-np.nan_to_num(value[above], nan=np.inf), kind="stable")]
    lines = []
    unit = network.force_unit
    floor = ROUND_OFF * scale * problem.f_ref
    for b_idx in order[:n_worst]:
        b = int(bodies[b_idx])
        mine = dofs.body == b
        what = f"force {_fmt(rows[mine & (dofs.kind != 1)] * problem.f_ref, floor)} {unit}"
        torque = rows[mine & (dofs.kind == 1)] * problem.f_ref
        if torque.size:
            what += f", torque/R {_fmt(torque, floor)} {unit}"
        lines.append(f"  {_body_where(network, b)}: {value[b_idx]:.4g} <N>; {what}")
    if order.size > n_worst:
        lines.append(f"  ... and {order.size - n_worst} more")
    return float(value.max()), f"{above.size} of {bodies.size} bodies above tol", lines


def _contact_label(network: ContactNetwork, a: int) -> str:
    i, j = (int(x) for x in network.pairs[a])
    return f"contact {a} ({network.body_name(i)} - {network.body_name(j)})"


def _check_lines(network: ContactNetwork, problem: StaticProblem, R: NDArray[np.float64], tol: float,
                 n_worst: int) -> list[str]:
    """The failed parts of the admissibility check of ``R`` (empty when admissible)."""
    unit = network.force_unit
    rs = R.ravel() / problem.f_ref
    bad = np.flatnonzero(~np.isfinite(R).all(axis=1))
    if bad.size:
        shown = ", ".join(map(str, bad[:n_worst])) + (" ..." if bad.size > n_worst else "")
        return [f"{bad.size} contacts have non-finite forces (contacts {shown})"]
    mean = problem.mean_normal(rs)
    eq = problem.equilibrium_residual(rs)
    cone = problem.cone_violation(rs)
    out: list[str] = []
    if not eq <= tol:
        _, count, lines = _body_report(network, problem, problem.residual(rs), mean, tol, n_worst)
        out += [f"equilibrium: worst body {eq:.4g} <N> > tol {tol:g} ({count}):"] + lines
    if not cone <= tol:
        neg = np.maximum(0.0, -R[:, 0])
        outside = (np.maximum(0.0, np.linalg.norm(R[:, 1:], axis=1) - network.mu * R[:, 0])
                   if problem.friction else np.zeros(R.shape[0]))
        viol = np.maximum(neg, outside) / (mean * problem.f_ref)
        above = np.flatnonzero(viol > tol)
        order = above[np.argsort(-viol[above], kind="stable")]
        out.append(f"cones: worst contact {cone:.4g} <N> > tol {tol:g} ({above.size} of {R.shape[0]} contacts "
                   "above tol):")
        for a in order[:n_worst]:
            why = "negative normal force" if neg[a] >= outside[a] else "outside the Coulomb cone"
            s = f"  {_contact_label(network, int(a))}: {viol[a]:.4g} <N>, {why}; N = {R[a, 0]:.4g} {unit}"
            if problem.friction:
                s += f", |r_t| = {np.linalg.norm(R[a, 1:]):.4g} {unit}, mu N = {network.mu[a] * R[a, 0]:.4g} {unit}"
            out.append(s)
        if order.size > n_worst:
            out.append(f"  ... and {order.size - n_worst} more")
    return out


def _scale_line(network: ContactNetwork, problem: StaticProblem, R: NDArray[np.float64], tol: float) -> str:
    """The friction, tol and <N> of a report, with where <N> came from (:meth:`StaticProblem.mean_normal`)."""
    rn = R[:, 0] / problem.f_ref
    pos = rn[rn > 0]
    basis = (f"the mean over the {pos.size} contacts with N > 0" if pos.size and pos.mean() > 1e-6
             else "the load unit f_ref, as no contact is in compression")
    mean = problem.mean_normal(R.ravel() / problem.f_ref) * problem.f_ref
    fr = (f"Coulomb cones, mu in [{network.mu.min():.3g}, {network.mu.max():.3g}]" if problem.friction
          else "frictionless")
    return f"({fr}; tol {tol:g} relative to <N> = {mean:.4g} {network.force_unit}, {basis})"


def assert_admissible(
    network: ContactNetwork,
    r: ArrayLike,
    tol: float = TOL,
    friction: bool | None = None,
    n_worst: int = N_WORST,
) -> None:
    """Assert that ``r`` is a static solution: ``H r + F = 0`` and ``r`` in the cones, to ``tol``.

    Passes when ``e(r) <= tol`` and ``c(r) <= tol`` (module docstring: the
    largest per-body residual and the largest cone violation, both divided
    by ``<N>``).

    Parameters
    ----------
    network : ContactNetwork
        The network with its loads (particle loads and torques, loaded walls, cell stress).
    r : (n_c,) or (n_c, m) array_like
        Local reactions, normal first, in the network's contact order (wall contacts included).
    tol : float
        Tolerance relative to ``<N>``.
    friction : bool, optional
        None: Coulomb cones when ``r`` has d columns, frictionless with one.
        Given, it must agree with ``r``'s columns.
    n_worst : int
        How many bodies and contacts the report lists.

    Raises
    ------
    AssertionError
        With a report: the scale ``<N>`` and how it was obtained, the worst
        bodies (name, position, residual force and torque / R, relative
        residual) and the worst contacts (negative N, outside the cone).
    OptionError
        ``r`` of the wrong shape, or contradicting ``friction``.
    """
    R, fr = _reactions(network, r, friction, "assert_admissible")
    problem = StaticProblem.from_network(network, fr)
    lines = _check_lines(network, problem, R, tol, n_worst)
    if lines:
        head = f"assert_admissible: the forces are not admissible {_scale_line(network, problem, R, tol)}"
        raise AssertionError("\n".join([head] + lines))


def assert_same_force_set(
    network: ContactNetwork,
    r1: ArrayLike,
    r2: ArrayLike,
    tol: float = TOL,
    friction: bool | None = None,
    admissible: bool = False,
    n_worst: int = N_WORST,
) -> None:
    """Assert that ``r1`` and ``r2`` differ only by a self-stress: ``H (r1 - r2) = 0`` to ``tol``.

    Two answers to the same static problem may differ (a hyperstatic network
    has many), but only by a self-stress ``s``, ``H s = 0``: both then balance
    the same loads. Passes when ``max_b max(|(H s)_b|, |(H s)_b^rot| / R) <=
    tol <N>``, ``<N>`` the larger of the two answers' mean normal forces
    (module docstring).

    Parameters
    ----------
    network : ContactNetwork
    r1, r2 : (n_c,) or (n_c, m) array_like
        Two sets of local reactions with the same number of columns.
    tol : float
        Tolerance relative to ``<N>``.
    friction : bool, optional
        As in :func:`assert_admissible`.
    admissible : bool
        Also assert that each of them is admissible (:func:`assert_admissible`).
    n_worst : int
        How many bodies the report lists.

    Raises
    ------
    AssertionError
        With a report: the bodies where ``H (r1 - r2)`` is largest (name,
        position, the unbalanced force and torque / R), each answer's own
        equilibrium residual (which of them is off), and the scale.
    OptionError
        Shapes that differ or contradict ``friction``.
    """
    R1, fr = _reactions(network, r1, friction, "assert_same_force_set", "r1")
    R2, _ = _reactions(network, r2, fr, "assert_same_force_set", "r2")
    problem = StaticProblem.from_network(network, fr)
    report: list[str] = []
    if admissible:
        for name, R in (("r1", R1), ("r2", R2)):
            lines = _check_lines(network, problem, R, tol, n_worst)
            if lines:
                report += [f"{name} is not admissible {_scale_line(network, problem, R, tol)}"] + lines
    s1, s2 = R1.ravel() / problem.f_ref, R2.ravel() / problem.f_ref
    if not (np.isfinite(s1).all() and np.isfinite(s2).all()):
        report.append("r1 - r2 has non-finite entries")
    else:
        scale = max(problem.mean_normal(s1), problem.mean_normal(s2))
        unloaded = dataclasses.replace(problem, F=np.zeros_like(problem.F))
        worst, count, lines = _body_report(network, unloaded, unloaded.residual(s1 - s2), scale, tol, n_worst)
        if not worst <= tol:
            e1, e2 = problem.equilibrium_residual(s1), problem.equilibrium_residual(s2)
            report += [f"r1 - r2 is not a self-stress: H (r1 - r2) reaches {worst:.4g} <N> > tol {tol:g} "
                       f"(<N> = {scale * problem.f_ref:.4g} {network.force_unit}, the larger of the two; "
                       f"max |r1 - r2| = {np.abs(R1 - R2).max():.4g} {network.force_unit}); {count}:"] + lines
            report.append(f"own equilibrium residuals: r1 {e1:.4g} <N>, r2 {e2:.4g} <N> (each over its own <N>)")
    if report:
        raise AssertionError("\n".join(["assert_same_force_set: the two answers are not one force set"] + report))


def assert_counts(
    network: ContactNetwork,
    *,
    h: int | None = None,
    k: int | None = None,
    rattlers: ArrayLike | None = None,
    friction: bool | None = None,
) -> None:
    """Assert the counts of :func:`contactopt.structure` (the arguments not given are not checked).

    Parameters
    ----------
    network : ContactNetwork
    h, k : int, optional
        Expected force indeterminacy ``n_c m - rank(H)`` and mechanisms ``n_dof - rank(H)``.
    rattlers : array_like of int, optional
        Expected rattler particles (any order).
    friction : bool, optional
        The H counted (as :func:`contactopt.structure`; None: as the network says).

    Raises
    ------
    AssertionError
        Listing every count that differs, with n_dof, n_c m, rank(H) and how the rank was obtained.

    Examples
    --------
    >>> from contactopt import library
    >>> from contactopt.testing import assert_counts
    >>> assert_counts(library.disk_in_corner(), h=1, k=0, friction=True)
    """
    from ..structure import structure

    s = structure(network, friction)
    wrong = []
    if h is not None and s.h != h:
        wrong.append(f"h = {s.h}, expected {h}")
    if k is not None and s.k != k:
        wrong.append(f"k = {s.k}, expected {k}")
    if rattlers is not None:
        want = sorted(int(x) for x in np.atleast_1d(np.asarray(rattlers, dtype=np.int64)))
        if s.rattlers.tolist() != want:
            wrong.append(f"rattlers = {s.rattlers.tolist()}, expected {want}")
    if wrong:
        raise AssertionError(
            f"assert_counts ({'frictional' if s.friction else 'frictionless'} H): {'; '.join(wrong)} "
            f"(n_dof = {s.n_dof}, n_c m = {s.n_unknowns}, rank(H) = {s.rank} by {s.rank_method}, "
            f"tol {s.rank_tol:.3g})")
