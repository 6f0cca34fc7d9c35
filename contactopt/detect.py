"""Contact detection: particle pairs with scipy's cKDTree, particle--wall and
particle--cylinder contacts.

A pair is a contact when its surface gap ``|x_j - x_i| - R_i - R_j`` (minimum
image in periodic directions) is ``<= tol``; a particle touches a boundary body
when ``distance - R <= tol``. ``tol`` is absolute (a length); positive values
keep near-contacts (gap > 0), which the network flags as carrying no force.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.spatial import cKDTree

from .bodies import Boundary
from .errors import NetworkError
from .network import ContactNetwork, PeriodicCell

__all__ = ["detect_contacts", "detect_pairs"]


def detect_pairs(
    positions: ArrayLike,
    radii: ArrayLike,
    boundaries: Sequence[Boundary] = (),
    cell: PeriodicCell | None = None,
    tol: float = 0.0,
) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Contact pairs and periodic shifts, ordered as :class:`ContactNetwork` wants.

    Returns
    -------
    pairs : (n_c, 2) int
        Particle pairs (i < j) sorted, then particle--boundary pairs
        (boundary index ``n_p + k`` first).
    shifts : (n_c, d) int
        Periodic image of j relative to i.
    """
    x = np.asarray(positions, dtype=float)
    rad = np.asarray(radii, dtype=float)
    if x.ndim != 2 or rad.shape != (x.shape[0],):
        raise NetworkError(f"detect_contacts: positions (n, d) and radii (n,) expected, got {x.shape}, {rad.shape}")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(rad))):
        raise NetworkError("detect_contacts: positions and radii must be finite")
    n_p, d = x.shape
    reach = 2.0 * float(rad.max(initial=0.0)) + max(tol, 0.0)
    if cell is not None and np.any(cell.periodic):
        L = cell.lengths
        box = np.where(cell.periodic, L, 0.0)
        xr = x - cell.lo
        xr[:, cell.periodic] = np.mod(xr[:, cell.periodic], L[cell.periodic])
        # guard against mod returning L for values within round-off below 0
        xr[:, cell.periodic] = np.where(xr[:, cell.periodic] >= L[cell.periodic], 0.0, xr[:, cell.periodic])
        if np.any(L[cell.periodic] < 2.0 * reach):
            raise NetworkError(
                f"detect_contacts: periodic cell lengths {L.tolist()} are less than twice the contact reach "
                f"{reach:.4g}; minimum images would be ambiguous"
            )
        tree = cKDTree(xr, boxsize=box)
    else:
        tree = cKDTree(x)
    cand = tree.query_pairs(reach, output_type="ndarray")
    cand = np.sort(cand, axis=1) if cand.size else cand.reshape(0, 2)
    delta = x[cand[:, 1]] - x[cand[:, 0]]
    shifts = np.zeros((cand.shape[0], d), dtype=np.int64)
    if cell is not None:
        shifts = cell.minimum_image(delta)
        delta = delta + shifts * cell.lengths
    gap = np.linalg.norm(delta, axis=1) - rad[cand[:, 0]] - rad[cand[:, 1]]
    keep = gap <= tol
    pp = cand[keep]
    order = np.lexsort((pp[:, 1], pp[:, 0]))
    pairs = [pp[order]]
    shf = [shifts[keep][order]]
    for k, b in enumerate(boundaries):
        gapw = b.signed_distance(x) - rad
        hit = np.flatnonzero(gapw <= tol)
        pairs.append(np.column_stack([np.full(hit.size, n_p + k), hit]))
        shf.append(np.zeros((hit.size, d), dtype=np.int64))
    return np.vstack(pairs).astype(np.int64), np.vstack(shf)


def detect_contacts(
    positions: ArrayLike,
    radii: ArrayLike,
    boundaries: Sequence[Boundary] = (),
    cell: PeriodicCell | None = None,
    tol: float = 0.0,
    **network_kwargs: Any,
) -> ContactNetwork:
    """Build a :class:`ContactNetwork` whose contacts are found from the geometry.

    Parameters
    ----------
    positions : (n_p, d) array_like
    radii : (n_p,) array_like
    boundaries : sequence of Wall or Cylinder
    cell : PeriodicCell, optional
    tol : float
        Largest gap (length) still listed as a contact.
    **network_kwargs
        Passed to :class:`ContactNetwork` (``mu``, ``masses``, ``loads``, ...).

    Examples
    --------
    >>> import numpy as np
    >>> from contactopt import Wall
    >>> net = detect_contacts([[0.0, 1.0], [0.0, 3.0]], [1.0, 1.0],
    ...                       boundaries=[Wall([0, 0], [0, 1])], tol=1e-12)
    >>> net.pairs.tolist()
    [[0, 1], [2, 0]]
    """
    pairs, shifts = detect_pairs(positions, radii, boundaries, cell, tol)
    return ContactNetwork(
        positions, radii, pairs, boundaries=boundaries, cell=cell,
        shifts=shifts if cell is not None else None, **network_kwargs,
    )
