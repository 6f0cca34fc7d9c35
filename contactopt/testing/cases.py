"""Registered static cases with their hand counts, for anyone's test suite.

Each :class:`Case` is one contact network with one friction switch (the
frictionless and the Coulomb variant of a system are two cases) and what is
known about it by hand: the force indeterminacy ``h = n_c m - rank(H)``, the
mechanisms ``k = n_dof - rank(H)``, the rattlers, whether the load admits a
static solution, and, where they are known in closed form, the range
``[lo, hi]`` of every normal force over all static solutions. The counts are
derived in each case's ``derivation`` (a counting argument, written out; the
kit's own tests compare them with :func:`contactopt.structure`,
:func:`contactopt.force_bounds` and :func:`contactopt.solve_static`).

Counting rules used in the derivations
--------------------------------------
* Frictionless disks and spheres have translations only (m = 1, d DOFs per
  particle); a loaded wall adds its loaded DOFs. A line of ``n`` particles
  along one axis between two fixed bodies, with ``n + 1`` contacts along that
  axis, has rank ``n`` in that direction and one self-stress (equal forces
  along the line). A triangulated patch of frictionless disks is rigid: it
  can be built by adding one disk at a time, joined to two already placed
  disks along non-parallel lines (a Henneberg step, which keeps it
  infinitesimally rigid); every extra contact is one self-stress.
* Coulomb friction (m = d, rotations added): a sticking contact joins the two
  bodies at one point (a pin). A disk with two contact points on bodies at
  rest cannot move; a sphere needs three non-collinear ones. Pinning every
  body in turn from the fixed walls shows ``k = 0``, hence
  ``rank = n_dof`` and ``h = n_c d - n_dof``.
* Rattlers follow :mod:`contactopt.structure`: a particle with fewer than
  ``d + 1`` (frictionless) or 2 (frictional) contacts, removed repeatedly,
  unless it is loaded and has at least one contact.

Lengths are in units of the particle radius and forces in units of the
particle weight. ``kinds`` of a case: ``"feasible"`` (a static solution
exists), ``"isostatic"`` (feasible, ``h = 0``), ``"hyperstatic"`` (feasible,
``h > 0``), ``"infeasible"``, ``"mechanism"`` (``k > 0``), ``"rattlers"``,
``"bounded"`` / ``"unbounded"`` (admissible set, when the bounds are known),
plus declared ones (``"lattice"``, ``"one-sided"``, ``"load-path"``).

Examples
--------
>>> from contactopt.testing import cases
>>> case = cases.get("disk_four_walls-frictionless")
>>> case.h, case.k, case.feasible, sorted(case.kinds)
(2, 0, True, ['feasible', 'frictionless', 'hyperstatic', 'unbounded'])
>>> lo, hi = case.expected_bounds()
>>> lo.tolist(), hi.tolist()
([1.0, 0.0, 0.0, 0.0], [inf, inf, inf, inf])
>>> [c.name for c in cases.select("mechanism", dim=3)]
['sphere_pyramid-frictionless']

In a test module, ``@cases.parametrize("hyperstatic", dim=3)`` runs a test
``test_x(case)`` over these (pytest is imported by the helper only):

>>> mark = cases.parametrize("hyperstatic", dim=3)
>>> [p.id for p in mark.args[1]]  # doctest: +NORMALIZE_WHITESPACE
['sphere_in_corner-coulomb', 'sphere_six_walls-frictionless', 'sphere_six_walls-coulomb',
 'cubic_packing_2-frictionless', 'cubic_packing_2-coulomb', 'sphere_pyramid-coulomb']
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass, field
from functools import cached_property, partial
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .. import library
from ..bodies import Wall
from ..detect import detect_pairs
from ..errors import OptionError
from ..network import ContactNetwork

if TYPE_CHECKING:
    import pytest

__all__ = ["Case", "CASES", "KINDS", "get", "select", "parametrize", "loaded_box", "square_with_rattler",
           "sphere_six_walls", "cubic_packing", "triangular_lattice"]

Bounds = tuple[NDArray[np.float64], NDArray[np.float64]]

MU = 0.5
"""Friction coefficient of every Coulomb variant."""

KINDS = ("feasible", "isostatic", "hyperstatic", "infeasible", "mechanism", "rattlers", "bounded", "unbounded",
         "frictionless", "coulomb", "lattice", "one-sided", "load-path")
"""Every kind a case can have (:attr:`Case.kinds`)."""


@dataclass(frozen=True)
class Case:
    """One registered case: a network builder, its friction switch and its hand counts.

    Attributes
    ----------
    name : str
        ``"<system>-frictionless"`` or ``"<system>-coulomb"`` (the pytest id).
    build : callable () -> ContactNetwork
        Builds a fresh network (cheap; nothing is cached).
    friction : bool
        The H the counts are for: frictionless (m = 1) or Coulomb (m = d, ``mu = 0.5``).
    dim : int
    h, k : int
        Force indeterminacy and mechanisms of that H, by hand.
    feasible : bool
        Whether the load admits a static solution (N >= 0, inside the cones).
    rattlers : tuple of int
        Rattler particles (the rule of :mod:`contactopt.structure`, on the geometric contacts).
    derivation : str
        The counting argument behind ``h``, ``k``, ``rattlers``, ``feasible`` and the bounds.
    bounds : callable (ContactNetwork) -> (lo, hi), or None
        Closed-form normal-force bounds per contact (``hi = inf`` where a
        compressive self-stress makes the force unbounded); None where not
        known in closed form.
    tags : frozenset of str
        Declared kinds (``"lattice"``, ``"one-sided"``, ``"load-path"``).
    """

    name: str
    build: Callable[[], ContactNetwork] = field(repr=False)
    friction: bool
    dim: int
    h: int
    k: int
    feasible: bool
    derivation: str = field(repr=False)
    rattlers: tuple[int, ...] = ()
    bounds: Callable[[ContactNetwork], Bounds] | None = field(default=None, repr=False)
    tags: frozenset[str] = frozenset()

    def network(self) -> ContactNetwork:
        """A fresh copy of the case's network."""
        return self.build()

    @property
    def counts(self) -> dict[str, Any]:
        """``h``, ``k``, ``rattlers`` and ``friction``, as keywords of :func:`contactopt.testing.assert_counts`."""
        return {"h": self.h, "k": self.k, "rattlers": self.rattlers, "friction": self.friction}

    def expected_bounds(self, network: ContactNetwork | None = None) -> Bounds:
        """The hand bounds ``(lo, hi)`` of every normal force (of ``network``, default a fresh one).

        Raises
        ------
        OptionError
            When the case has no closed-form bounds.
        """
        if self.bounds is None:
            have = ", ".join(c.name for c in CASES.values() if c.bounds is not None)
            raise OptionError(f"case {self.name!r} has no closed-form force bounds; cases with bounds: {have}")
        return self.bounds(self.network() if network is None else network)

    @cached_property
    def kinds(self) -> frozenset[str]:
        """What the case exercises (module docstring)."""
        out = set(self.tags) | {"coulomb" if self.friction else "frictionless"}
        if not self.feasible:
            out.add("infeasible")
        else:
            out |= {"feasible", "hyperstatic" if self.h > 0 else "isostatic"}
        if self.k > 0:
            out.add("mechanism")
        if self.rattlers:
            out.add("rattlers")
        if self.bounds is not None:
            out.add("unbounded" if np.isinf(self.expected_bounds()[1]).any() else "bounded")
        return frozenset(out)


# ------------------------------------------------------------------ new systems
def loaded_box(P: float = 2.0, Q: float = 1.0, mu: float = MU) -> ContactNetwork:
    """2 x 2 unit disks (weight 1) in a box of side 4 whose top and left walls are loaded.

    The top wall is free vertically and pushed down by ``P``, the left wall is
    free horizontally and pushed right by ``Q``; the bottom and right walls are
    fixed. Every vertical line of contacts (top wall, two disks, floor) and
    every horizontal line (left wall, two disks, right wall) shares a load
    that can be split between the two lines in any proportion: a bounded
    hyperstatic set (the rectangle ``[0, P] x [0, Q]`` of the two splits).
    """
    pos = np.array([[1.0, 1.0], [1.0, 3.0], [3.0, 1.0], [3.0, 3.0]])
    walls = [Wall([0, 0], [0, 1], name="bottom"),
             Wall([0, 4], [0, -1], dofs=("fixed", "loaded"), load=[0, -P], mass=1.0, name="top"),
             Wall([0, 0], [1, 0], dofs=("loaded", "fixed"), load=[Q, 0], mass=1.0, name="left"),
             Wall([4, 0], [-1, 0], name="right")]
    pairs, _ = detect_pairs(pos, np.ones(4), walls, tol=1e-9)
    return ContactNetwork(pos, np.ones(4), pairs, masses=np.ones(4), boundaries=walls, mu=mu,
                          loads=np.tile([0.0, -1.0], (4, 1)), meta={"name": "loaded_box", "P": P, "Q": Q})


def square_with_rattler(mu: float = MU) -> ContactNetwork:
    """A 2 x 2 square packing (weight 1 each) in an open box, a fifth, weightless disk on top of disk 3.

    Disks 0 (1, 1), 1 (1, 3), 2 (3, 1), 3 (3, 3) touch the floor, the left
    and the right wall where they reach them (no top wall); disk 4 at (3, 5)
    touches only disk 3 and carries no load: a rattler.
    """
    pos = [[1.0, 1.0], [1.0, 3.0], [3.0, 1.0], [3.0, 3.0], [3.0, 5.0]]
    walls = [Wall([0, 0], [0, 1], name="bottom"), Wall([0, 0], [1, 0], name="left"),
             Wall([4, 0], [-1, 0], name="right")]
    pairs = [[0, 1], [0, 2], [1, 3], [2, 3], [3, 4], [5, 0], [5, 2], [6, 0], [6, 1], [7, 2], [7, 3]]
    loads = [[0.0, -1.0]] * 4 + [[0.0, 0.0]]
    return ContactNetwork(pos, np.ones(5), pairs, masses=np.ones(5), boundaries=walls, mu=mu, loads=loads,
                          meta={"name": "square_with_rattler"})


def sphere_six_walls(mu: float = MU) -> ContactNetwork:
    """A unit sphere (weight 1) touching the six fixed walls of a cube of side 2."""
    walls = []
    for ax in range(3):
        e = np.eye(3)[ax]
        walls += [Wall(-e, e, name=f"lo{ax}"), Wall(e, -e, name=f"hi{ax}")]
    return ContactNetwork([[0.0, 0.0, 0.0]], [1.0], [[b, 0] for b in range(1, 7)], masses=[1.0],
                          boundaries=walls, mu=mu, loads=[[0.0, 0.0, -1.0]], meta={"name": "sphere_six_walls"})


def cubic_packing(n: int = 2, mu: float = MU) -> ContactNetwork:
    """An n x n x n simple cubic packing of unit spheres (weight 1 each) in a fixed cube of side 2n."""
    if n < 1:
        raise OptionError(f"cubic_packing: n must be >= 1, got {n}")
    c = 1.0 + 2.0 * np.arange(n)
    pos = np.stack(np.meshgrid(c, c, c, indexing="ij"), axis=-1).reshape(-1, 3)
    walls = []
    for ax in range(3):
        e = np.eye(3)[ax]
        walls += [Wall(np.zeros(3), e, name=f"lo{ax}"), Wall(2.0 * n * e, -e, name=f"hi{ax}")]
    pairs, _ = detect_pairs(pos, np.ones(n**3), walls, tol=1e-9)
    return ContactNetwork(pos, np.ones(n**3), pairs, masses=np.ones(n**3), boundaries=walls, mu=mu,
                          loads=np.tile([0.0, 0.0, -1.0], (n**3, 1)), meta={"name": f"cubic_packing_{n}"})


def triangular_lattice(nx: int = 4, ny: int = 4, mu: float = MU) -> ContactNetwork:
    """The Fig. 8 lattice without removed contacts, unit disks, the lid pushed down by ``nx``.

    :func:`contactopt.library.fig8_network` with ``removal=0``, radius 1 and
    unit masses (no gravity: only the lid is loaded), with friction ``mu``.
    """
    net = library.fig8_network(nx=nx, ny=ny, removal=0.0, radius=1.0, density=1.0 / np.pi)
    return net.replace(mu=mu, meta={**net.meta, "name": f"triangular_lattice_{nx}x{ny}"})


# ------------------------------------------------------------------ bounds rules
def _weight_above(net: ContactNetwork) -> NDArray[np.float64]:
    """Per contact, the downward particle load stacked above its contact point (same column)."""
    out = np.zeros(net.n_contacts)
    x = net.positions
    for a, p in enumerate(net.points):
        col = np.all(np.abs(x[:, :-1] - p[:-1]) < 1e-9, axis=1) & (x[:, -1] > p[-1])
        out[a] = 0.0 - float(net.loads[col, -1].sum())
    return out


def _vertical(net: ContactNetwork) -> NDArray[np.bool_]:
    return np.abs(net.normals[:, -1]) > 0.99


def _stack_bounds(net: ContactNetwork) -> Bounds:
    """Columns and rows between fixed walls: vertical ``[weight above, inf)``, horizontal ``[0, inf)``."""
    return np.where(_vertical(net), _weight_above(net), 0.0), np.full(net.n_contacts, np.inf)


def _open_stack_bounds(net: ContactNetwork) -> Bounds:
    """Columns without a lid: vertical forces are the weight above; rows between fixed walls ``[0, inf)``."""
    w = _weight_above(net)
    v = _vertical(net)
    return np.where(v, w, 0.0), np.where(v, w, np.inf)


def _loaded_box_bounds(net: ContactNetwork) -> Bounds:
    P, Q = float(net.meta["P"]), float(net.meta["Q"])
    w = _weight_above(net)
    v = _vertical(net)
    return np.where(v, w, 0.0), np.where(v, w + P, Q)


def _free_bounds(net: ContactNetwork) -> Bounds:
    return np.zeros(net.n_contacts), np.full(net.n_contacts, np.inf)


def _constant(value: float) -> Callable[[ContactNetwork], Bounds]:
    return lambda net: (np.full(net.n_contacts, value), np.full(net.n_contacts, value))


def _corner_coulomb_bounds(net: ContactNetwork) -> Bounds:
    mu = float(net.mu[0])
    return (np.full(net.n_contacts, 1.0 / (np.sqrt(2.0) * (1.0 + mu))),
            np.full(net.n_contacts, 1.0 / (np.sqrt(2.0) * (1.0 - mu))))


def _three_disks_bounds(net: ContactNetwork) -> Bounds:
    top = net.pairs[:, 1] == 2
    floor = _vertical(net) & ~top
    wall = net.is_wall_contact & ~floor
    lo = np.where(top, 1.0 / np.sqrt(3.0), np.where(floor, 1.5, np.where(wall, 0.5 / np.sqrt(3.0), 0.0)))
    hi = np.where(top, 1.0 / np.sqrt(3.0), np.where(floor, 1.5, np.inf))
    return lo, hi


# ------------------------------------------------------------------ the registry
def _cases() -> Iterator[Case]:
    s2 = "disk_in_corner"
    yield Case(f"{s2}-frictionless", lambda: library.disk_in_corner(mu=0.0), False, 2, 0, 0, True,
               "2 DOFs (x, y); the two wall normals (1, 1)/sqrt2 and (-1, 1)/sqrt2 are independent: rank 2, "
               "h = 2 - 2 = 0, k = 0. Vertical balance 2 N / sqrt2 = 1: N = 1/sqrt2 on each wall.",
               bounds=_constant(1.0 / np.sqrt(2.0)))
    yield Case(f"{s2}-coulomb", lambda: library.disk_in_corner(mu=MU), True, 2, 1, 0, True,
               "3 DOFs (x, y, theta), 2 x 2 unknowns; two contact points on fixed walls pin the disk: k = 0, "
               "rank 3, h = 4 - 3 = 1. With t = n turned +90 degrees, t1 = n2 and t2 = -n1; every T has torque "
               "-R T, so T1 = -T2 = -tau and N1 = N2 = 1/sqrt2 + tau; the cones |tau| <= mu N give "
               "N in [1/(sqrt2 (1 + mu)), 1/(sqrt2 (1 - mu))].",
               bounds=_corner_coulomb_bounds)
    s2 = "disk_four_walls"
    yield Case(f"{s2}-frictionless", lambda: library.disk_four_walls(mu=0.0), False, 2, 2, 0, True,
               "2 DOFs, 4 normals (+-x, +-y) of rank 2: h = 4 - 2 = 2, k = 0. Each opposite pair carries any "
               "equal compression: floor N in [1, inf), the others [0, inf).",
               bounds=_stack_bounds)
    yield Case(f"{s2}-coulomb", lambda: library.disk_four_walls(mu=MU), True, 2, 5, 0, True,
               "3 DOFs, 8 unknowns; fixed walls pin the disk: k = 0, rank 3, h = 8 - 3 = 5. The side walls can "
               "hold the weight by friction (N >= 1/(2 mu) on both, T = 1/2 each, torques cancel), so even the "
               "floor force can vanish: every N in [0, inf).",
               bounds=_free_bounds)
    s2 = "three_disks_in_box"
    yield Case(f"{s2}-frictionless", lambda: library.three_disks_in_box(mu=0.0), False, 2, 1, 0, True,
               "6 DOFs, 7 contacts. The top disk's two contacts at 30 degrees from the vertical fix "
               "N = 1/(2 cos 30) = 1/sqrt3; the floor under each bottom disk carries 1 + 1/2; the horizontal "
               "chain left wall - disk - disk - right wall is the one self-stress: rank 6, h = 1, k = 0; the "
               "side walls carry at least the top disk's push 1/(2 sqrt3), the middle contact [0, inf).",
               bounds=_three_disks_bounds)
    yield Case(f"{s2}-coulomb", lambda: library.three_disks_in_box(mu=MU), True, 2, 5, 0, True,
               "9 DOFs, 14 unknowns; each bottom disk has two points on fixed walls, the top disk two on "
               "pinned disks: k = 0, rank 9, h = 14 - 9 = 5.")
    for n in (2, 3):
        s2 = f"square_packing_{n}"
        yield Case(f"{s2}-frictionless", partial(library.square_packing, n, mu=0.0), False, 2, 2 * n, 0, True,
                   f"2 n^2 = {2 * n * n} DOFs; x and y split into 2 n = {2 * n} lines of n disks and n + 1 contacts, "
                   f"rank n each: rank 2 n^2, k = 0, h = 2 n (n + 1) - 2 n^2 = 2 n = {2 * n}. Every line is "
                   "closed by fixed walls: a vertical contact carries the weight above it plus any compression, "
                   "[weight above, inf); horizontal ones [0, inf).",
                   bounds=_stack_bounds, tags=frozenset({"lattice"}))
        yield Case(f"{s2}-coulomb", partial(library.square_packing, n, mu=MU), True, 2,
                   4 * n * (n + 1) - 3 * n * n, 0, True,
                   f"3 n^2 = {3 * n * n} DOFs, 2 x 2 n (n + 1) = {4 * n * (n + 1)} unknowns; corner disks touch "
                   "two walls, every other disk two already pinned bodies: k = 0, "
                   f"h = 4 n (n + 1) - 3 n^2 = {4 * n * (n + 1) - 3 * n * n}.",
                   tags=frozenset({"lattice"}))
    s2 = "loaded_box"
    yield Case(f"{s2}-frictionless", lambda: loaded_box(mu=0.0), False, 2, 2, 0, True,
               "4 x 2 disk DOFs + the lid's y + the left wall's x = 10 DOFs, 12 contacts. y: two columns "
               "(lid, 2 disks, floor) joined by the lid: 5 DOFs, 6 contacts, one self-stress (+a in one column, "
               "-a in the other); x likewise with the left wall: rank 10, h = 2, k = 0. Column c carries "
               "a_c from the lid, a_c + 1 between its disks, a_c + 2 on the floor, a_1 + a_2 = P = 2, a_c >= 0; "
               "every row carries b_c on its three contacts, b_1 + b_2 = Q = 1: vertical "
               "[weight above, weight above + P], horizontal [0, Q].",
               bounds=_loaded_box_bounds)
    yield Case(f"{s2}-coulomb", lambda: loaded_box(mu=MU), True, 2, 10, 0, True,
               "4 x 3 + 2 = 14 DOFs, 12 x 2 = 24 unknowns. Disk (1, 1) sticks to the floor at (1, 0), which "
               "leaves it a turn about that point; the turn moves its left-wall point (0, 1) vertically, but "
               "the left wall moves only along x: the disk and the wall are at rest. Then every disk has two "
               "points on bodies at rest, and the lid rests on two of them: k = 0, h = 24 - 14 = 10.")
    s2 = "square_with_rattler"
    yield Case(f"{s2}-frictionless", lambda: square_with_rattler(mu=0.0), False, 2, 2, 1, True,
               "10 DOFs, 11 contacts. x: rows y = 1 and y = 3 (wall, 2 disks, wall) rank 2 each, one "
               "self-stress each; disk 4 has no x contact: a zero row, k = 1 (it slides, its load does no "
               "work). y: column x = 1 (floor, 2 disks) rank 2, column x = 3 (floor, 3 disks) rank 3: rank 9, "
               "h = 11 - 9 = 2. Disk 4 has 1 < d + 1 contacts and no load: the rattler. Columns have no lid: "
               "a vertical contact carries exactly the weight above it (0 under disk 4); rows [0, inf).",
               rattlers=(4,), bounds=_open_stack_bounds)
    yield Case(f"{s2}-coulomb", lambda: square_with_rattler(mu=MU), True, 2, 8, 1, True,
               "15 DOFs, 22 unknowns. Disks 0 and 2 have points on two walls, disks 1 and 3 on a wall and a "
               "pinned disk: pinned. Disk 4 has one point on disk 3: it can turn about it, k = 1, rank "
               "12 + 2 = 14, h = 22 - 14 = 8. Disk 4 has 1 < 2 contacts and no load: the rattler.",
               rattlers=(4,))
    s2 = "triangular_lattice_4x4"
    yield Case(f"{s2}-frictionless", lambda: triangular_lattice(4, 4, mu=0.0), False, 2, 12, 0, True,
               "16 disks x 2 + the lid's y = 33 DOFs. Contacts: 4 x 3 in rows + 3 x 7 between rows = 33, "
               "4 floor + 4 lid + 2 left + 2 right = 12: 45. The triangulated lattice is rigid (Henneberg "
               "steps), the floor and side walls hold it, the lid rests on it: k = 0, rank 33, "
               "h = 45 - 33 = 12.",
               tags=frozenset({"lattice"}))
    yield Case(f"{s2}-coulomb", lambda: triangular_lattice(4, 4, mu=MU), True, 2, 41, 0, True,
               "16 x 3 + 1 = 49 DOFs, 45 x 2 = 90 unknowns; the bottom-left disk touches floor and left wall, "
               "and row by row every disk touches two pinned bodies (two disks below, or at the end of a row one "
               "disk below and the side wall); the lid rests on pinned disks: k = 0, h = 90 - 49 = 41.",
               tags=frozenset({"lattice"}))
    s2 = "hole_in_load_path"
    yield Case(f"{s2}-frictionless", lambda: library.hole_in_load_path(6, 6), False, 2, 20, 1, False,
               "A 6 x 6 triangular lattice with the 2 x 6 - 1 = 11 contacts between rows 2 and 3 removed. "
               "36 x 2 + the lid's y = 73 DOFs; contacts 6 x 5 + 5 x 11 - 11 = 74 between disks, "
               "6 floor + 6 lid + 3 left + 3 right: 92. Each block of three rows is triangulated, hence rigid; "
               "the lower one is held by floor and side walls, the upper one only sideways (one left contact, "
               "two right ones at other heights): it and the lid sink together, k = 1, rank 72, "
               "h = 92 - 72 = 20. The lid's load does positive work along that motion: infeasible.",
               tags=frozenset({"lattice", "load-path"}))
    s2 = "disk_on_slope"
    yield Case(f"{s2}-frictionless", lambda: library.disk_on_slope(20.0, mu=0.0), False, 2, 0, 1, False,
               "One contact, 2 DOFs: rank 1, h = 0, k = 1 (sliding down the slope, along which the weight "
               "does positive work): infeasible.")
    yield Case(f"{s2}-coulomb", lambda: library.disk_on_slope(20.0, mu=MU), True, 2, 0, 1, False,
               "3 DOFs, 2 unknowns: rank 2, h = 0, k = 1 (rolling about the contact point). The tangential "
               "force that holds the disk has a torque about its centre that nothing balances: infeasible.")
    s2 = "one_sided_support"
    yield Case(f"{s2}-frictionless", library.one_sided_support, False, 2, 0, 1, False,
               "One contact (normal +x), 2 DOFs: rank 1, h = 0, k = 1. The pull (1, 0) away from the wall "
               "needs N = -1 < 0: infeasible; the separation v = (1, 0) is the mechanism.",
               tags=frozenset({"one-sided"}))
    yield Case(f"{s2}-coulomb", lambda: library.one_sided_support().replace(mu=MU), True, 2, 0, 1, False,
               "3 DOFs, 2 unknowns: rank 2, h = 0, k = 1 (turning about the contact point); the pull still "
               "needs N = -1: infeasible.",
               tags=frozenset({"one-sided"}))
    s3 = "sphere_in_corner"
    yield Case(f"{s3}-frictionless", lambda: library.sphere_in_corner(mu=0.0), False, 3, 0, 0, True,
               "3 DOFs, three orthogonal wall normals: rank 3, h = 0, k = 0; each normal makes "
               "arccos(1/sqrt3) with the vertical, so N = 1/sqrt3 on each wall.",
               bounds=_constant(1.0 / np.sqrt(3.0)))
    yield Case(f"{s3}-coulomb", lambda: library.sphere_in_corner(mu=MU), True, 3, 3, 0, True,
               "6 DOFs, 9 unknowns; three non-collinear points on fixed walls pin the sphere: k = 0, rank 6, "
               "h = 9 - 6 = 3.")
    s3 = "sphere_six_walls"
    yield Case(f"{s3}-frictionless", lambda: sphere_six_walls(mu=0.0), False, 3, 3, 0, True,
               "3 DOFs, 6 normals (+-x, +-y, +-z) of rank 3: h = 3, k = 0; floor [1, inf), others [0, inf).",
               bounds=_stack_bounds)
    yield Case(f"{s3}-coulomb", lambda: sphere_six_walls(mu=MU), True, 3, 12, 0, True,
               "6 DOFs, 18 unknowns, six points on fixed walls: k = 0, h = 18 - 6 = 12. Two opposite side "
               "walls can hold the weight by friction (torques cancel): every N in [0, inf).",
               bounds=_free_bounds)
    s3 = "cubic_packing_2"
    yield Case(f"{s3}-frictionless", lambda: cubic_packing(2, mu=0.0), False, 3, 12, 0, True,
               "8 spheres x 3 = 24 DOFs; 3 n^2 = 12 lines of n = 2 spheres and 3 contacts each (36 contacts), "
               "rank 2 per line: rank 24, k = 0, h = 36 - 24 = 12. Lines closed by fixed walls: vertical "
               "[weight above, inf), horizontal [0, inf).",
               bounds=_stack_bounds, tags=frozenset({"lattice"}))
    yield Case(f"{s3}-coulomb", lambda: cubic_packing(2, mu=MU), True, 3, 60, 0, True,
               "48 DOFs, 36 x 3 = 108 unknowns; every sphere is a corner sphere with three non-collinear "
               "points on fixed walls: k = 0, h = 108 - 48 = 60.",
               tags=frozenset({"lattice"}))
    s3 = "sphere_pyramid"
    yield Case(f"{s3}-frictionless", lambda: library.sphere_pyramid(mu=0.0), False, 3, 0, 3, False,
               "4 spheres x 3 = 12 DOFs, 9 contacts (3 floor, 3 in the bottom triangle, 3 top - bottom), "
               "independent: rank 9, h = 0, k = 3 (the bottom triangle's horizontal translations and its "
               "turn about the vertical). The top sphere wedges the bottom ones apart and nothing resists "
               "the spreading: infeasible.")
    yield Case(f"{s3}-coulomb", lambda: library.sphere_pyramid(mu=MU), True, 3, 3, 0, True,
               "24 DOFs, 27 unknowns; each bottom sphere's floor point leaves it turning about that point, "
               "which the sticking contacts with its neighbours and the top sphere block (the vertical spins "
               "alternate round an odd cycle): k = 0, h = 27 - 24 = 3. Feasible for mu >= tan(theta/2) = "
               "0.318 and floor mu >= 0.0795 (theta = arcsin(1/sqrt3)).")
    yield Case("sphere_pyramid_slippery_floor-coulomb", lambda: library.sphere_pyramid(mu=MU, mu_floor=0.0), True,
               3, 3, 0, False,
               "The same H as sphere_pyramid-coulomb (counted with every tangential column): h = 3, k = 0; "
               "a frictionless floor cannot hold the bottom spheres' outward push: infeasible.")


CASES: dict[str, Case] = {c.name: c for c in _cases()}
"""Every registered case by name."""


def get(name: str) -> Case:
    """The registered case ``name``.

    Raises
    ------
    OptionError
        Unknown name (the message lists the registered ones).
    """
    try:
        return CASES[name]
    except KeyError:
        raise OptionError(f"unknown case {name!r}; registered: {', '.join(CASES)}") from None


def select(
    kind: str | Iterable[str] | None = None,
    *,
    dim: int | None = None,
    friction: bool | None = None,
    names: Iterable[str] | None = None,
) -> list[Case]:
    """The registered cases that have every kind in ``kind``, in registry order.

    Parameters
    ----------
    kind : str or iterable of str, optional
        Kinds a case must all have (:data:`KINDS`), e.g. ``"hyperstatic"`` or
        ``("infeasible", "coulomb")``.
    dim : {2, 3}, optional
    friction : bool, optional
    names : iterable of str, optional
        Only these cases.

    Raises
    ------
    OptionError
        An unknown kind or name.
    """
    wanted = set() if kind is None else ({kind} if isinstance(kind, str) else set(kind))
    bad = sorted(wanted - set(KINDS))
    if bad:
        raise OptionError(f"unknown case kind(s) {', '.join(map(repr, bad))}; known: {', '.join(KINDS)}")
    pool = list(CASES.values()) if names is None else [get(n) for n in names]
    return [c for c in pool if wanted <= c.kinds and (dim is None or c.dim == dim)
            and (friction is None or c.friction == friction)]


def parametrize(
    kind: str | Iterable[str] | None = None,
    *,
    dim: int | None = None,
    friction: bool | None = None,
    names: Iterable[str] | None = None,
    argname: str = "case",
) -> pytest.MarkDecorator:
    """``pytest.mark.parametrize`` over :func:`select`'s cases, with the case names as ids.

    The test receives :class:`Case` objects under ``argname``; networks are
    built by :meth:`Case.network` inside the test, not at collection.

    Raises
    ------
    OptionError
        No case matches (an empty parametrisation would skip silently).
    """
    import pytest

    chosen = select(kind, dim=dim, friction=friction, names=names)
    if not chosen:
        raise OptionError(f"cases.parametrize: no registered case has kind={kind!r}, dim={dim}, friction={friction}")
    return pytest.mark.parametrize(argname, [pytest.param(c, id=c.name) for c in chosen])
