"""Counting: rank of H, force indeterminacy, mechanisms, rattlers, coordination.

Definitions (used everywhere in contactopt)
-------------------------------------------
* ``rank(H)``: numerical rank, ``#{s_k > tol}`` over the singular values of
  H, ``tol = max(shape) eps s_max`` (:func:`rank_report`). Up to
  ``DENSE_RANK_LIMIT`` entries: a dense SVD. Larger (``"sparse"``, scipy only):
  all-zero rows are null directions counted directly; the other rows and
  columns split into independent blocks (connected components of the
  row--column graph; rank is additive over blocks); a block of at most
  ``DENSE_RANK_LIMIT`` entries gets a dense SVD; on a larger one, ``C`` is the
  block or its transpose, whichever has fewer rows, and its rank is
  ``rows(C) - nullity(G)``, ``G = C C^T``, the null space of G being found by
  inverse iteration with ``G - sigma I`` factored once (``sigma =
  -RANK_SHIFT lambda_max(G)``) and certified by a Lanczos run on the
  deflated inverse. **Gap test**: every singular value the search computes
  (``s = ||C^T v||``) must be ``<= tol`` (zero) or ``>= RANK_GAP tol``
  (nonzero), so the counted-zero and the smallest nonzero eigenvalues of G
  are ``<= tol^2`` and ``>= 1e6 tol^2`` (with ``tol^2 ~ 1e-22 lambda_max`` on
  the Fig. 8 lattice). Where it fails the block gets a dense SVD (up to
  ``DENSE_FALLBACK_LIMIT`` entries) or :class:`RankGapError` names the gap; the
  rank is never guessed. **Dense rows** (the strain rows of a periodic cell
  touch every contact): where ``C`` would be ``H^T`` they would make G dense
  (n_c^2 entries), so rows with more than ``DENSE_ROW_FRACTION`` of the columns
  nonzero are split off, ``H = [S; D]``, and ``rank(H) = rank(S) + rank(D N)``
  with ``N`` an orthonormal basis of the null space of S (from the same search
  on ``S^T S``, or the SVD of small blocks), the singular values of the small
  ``D N`` under the same tolerance and gap test. ``"spqr"``: SuiteSparseQR (optional ``sparseqr``
  binding, GPL) of ``A = H^T``, its default tolerance ``20 (m + n) eps
  max_j ||A_:j||``; its rank detection (Heath's dead-column test) is not
  guaranteed.
* Degree of force indeterminacy ``h = n_c*m - rank(H)`` (dimension of the
  self-stress space, an upper bound on the dimension of the admissible force
  set); mechanisms ``k = n_dof - rank(H)``.
* A contact is *force-carrying* when ``r_n > FORCE_FLOOR * <N>``, ``<N>`` the
  mean normal force over contacts with ``r_n > 0``.
* A *rattler* is a particle left with fewer than ``z_min`` force-carrying
  contacts when such particles are removed repeatedly (removing one removes its
  contacts), ``z_min = d + 1`` frictionless (fewer central forces cannot balance
  a generic configuration) and ``z_min = 2`` frictional (two opposite forces are
  the least that balance); a particle with an external load balanced by a
  single contact (a disk resting on a floor) is kept. Before forces are known
  the same rule runs on the geometric contacts, those with
  ``gap <= GAP_TOL * <R>`` (listed near-contacts with a positive gap do not count).
* Coordination ``z = 2 n_pp / n_p'`` over particle--particle contacts, with
  ``n_p'`` all particles or non-rattlers; wall contacts are counted
  separately.
* One rattler rule per report (:func:`structure`): rattlers come from the
  force-carrying contacts when the network carries forces, else from the
  geometric contacts, with ``z_min`` from the friction of the counting
  (``friction=None``: as the network says); both coordination reports
  (geometric and force-carrying contacts) exclude that one set.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph
import scipy.sparse.linalg as spla
from numpy.typing import NDArray

from .assembly import dof_map, equilibrium_matrix
from .errors import RankGapError
from .network import ContactNetwork

__all__ = [
    "Structure",
    "structure",
    "numerical_rank",
    "rank_report",
    "RankReport",
    "RankGapError",
    "self_stress_basis",
    "force_carrying",
    "rattlers",
    "coordination",
    "FORCE_FLOOR",
    "DENSE_LIMIT",
    "DENSE_RANK_LIMIT",
    "DENSE_FALLBACK_LIMIT",
    "RANK_GAP",
    "GAP_TOL",
    "geometric_contacts",
]

FORCE_FLOOR = 1e-9
GAP_TOL = 1e-9
DENSE_LIMIT = 1_000_000
"""Largest ``n_dof * n_c*m`` for which dense self-stress bases are formed (:mod:`contactopt.static.nullspace`)."""
DENSE_FALLBACK_LIMIT = 25_000_000
"""Largest block (rows x columns) ranked by dense SVD when the sparse route's gap test fails."""
DENSE_RANK_LIMIT = 250_000
"""Largest H (entries) ranked by one dense SVD under ``method='auto'``, and largest block ranked by dense
SVD inside the sparse route (above it the sparse route is faster: 0.009 s against 0.18 s at 7.5e5
entries on a lattice H)."""
RANK_GAP = 1e3
"""Gap factor on singular values (1e6 on the eigenvalues of the Gram matrix)."""
DENSE_ROW_FRACTION = 0.1
"""Rows of H with more nonzeros than this fraction of its columns are split off (module docstring)."""
_DENSE_ROW_MIN = 100
RANK_SHIFT = 1e-10
"""Shift of the sparse route: ``sigma = -RANK_SHIFT * lambda_max(G)``."""
_FIRST_K = 8
_MAX_STEPS = 40
_VERIFY_TOL = 1e-3
_MAX_IDLE = 5
EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class RankReport:
    """Numerical rank of a matrix with how it was obtained.

    Attributes
    ----------
    rank : int
    method : str
        ``"dense SVD"``, ``"sparse shift-invert"`` or ``"SuiteSparseQR"``.
    tol : float
        Singular values ``<= tol`` count as zero.
    s_max : float
        Largest singular value (estimated to 1e-6 by Lanczos on large H).
    zero_max, nonzero_min : float or None
        Sparse route: the largest singular value counted zero and the smallest
        one found above ``tol`` (an upper bound on the smallest nonzero one;
        None when no block used the sparse route, or, for
        ``zero_max``, when no null direction was found).
    zero_rows : int
        All-zero rows of H (null directions of ``H^T`` counted directly).
    blocks, sparse_blocks, fallback_blocks : int
        Independent blocks of H; how many by the sparse route; how many
        failed the gap test and were ranked by dense SVD instead.
    dense_rows : int
        Dense rows split off before the blocks (a periodic cell's strain rows).
    """

    rank: int
    method: str
    tol: float
    s_max: float = 0.0
    zero_max: float | None = None
    nonzero_min: float | None = None
    zero_rows: int = 0
    blocks: int = 1
    sparse_blocks: int = 0
    fallback_blocks: int = 0
    dense_rows: int = 0

    def as_dict(self) -> dict[str, Any]:
        return {f: getattr(self, f) for f in self.__dataclass_fields__}


@contextlib.contextmanager
def _quiet_fd(fd: int = 1) -> Iterator[None]:
    """Silence a C library writing to stdout."""
    saved = os.dup(fd)
    with open(os.devnull, "w") as null:
        os.dup2(null.fileno(), fd)
        try:
            yield
        finally:
            os.dup2(saved, fd)
            os.close(saved)


def numerical_rank(H: sp.spmatrix | NDArray[np.float64], method: str = "auto") -> tuple[int, str, float]:
    """Numerical rank of ``H`` with the method and tolerance used.

    Shorthand for :func:`rank_report`: returns ``(rank, method, tol)``.
    """
    rep = rank_report(H, method)
    return rep.rank, rep.method, rep.tol


def rank_report(H: sp.spmatrix | NDArray[np.float64], method: str = "auto") -> RankReport:
    """Numerical rank of ``H``: ``#{s_k > tol}``, ``tol = max(shape) eps s_max``.

    Parameters
    ----------
    H : sparse or dense matrix
    method : {"auto", "svd", "sparse", "spqr"}
        ``"auto"``: a dense SVD when ``H.size <= DENSE_RANK_LIMIT``, else
        ``"sparse"`` (scipy only: zero rows, independent blocks, Gram null
        space by shift-invert with the gap test of the module docstring; a
        block failing the test is ranked by dense SVD when it has at most
        ``DENSE_FALLBACK_LIMIT`` entries, else :class:`RankGapError` is
        raised). ``"spqr"``: SuiteSparseQR (optional ``sparseqr`` binding).

    Returns
    -------
    RankReport

    Examples
    --------
    >>> import numpy as np
    >>> rank_report(np.array([[1.0, 2.0], [2.0, 4.0]])).rank
    1
    """
    if method not in ("auto", "svd", "sparse", "spqr"):
        raise ValueError(
            f"numerical_rank: unknown method {method!r}; expected 'auto', 'svd', 'sparse' or 'spqr'")
    shape = H.shape
    if method == "auto":
        method = "svd" if shape[0] * shape[1] <= DENSE_RANK_LIMIT else "sparse"
    label = {"svd": "dense SVD", "sparse": "sparse shift-invert", "spqr": "SuiteSparseQR"}[method]
    if min(shape) == 0:
        return RankReport(0, label, 0.0)
    if method == "svd":
        s = sla.svdvals(H.toarray() if sp.issparse(H) else np.asarray(H, dtype=float))  # type: ignore[union-attr]
        tol = max(shape) * EPS * float(s[0])
        return RankReport(int(np.sum(s > tol)), label, tol, s_max=float(s[0]))
    if method == "spqr":
        return _rank_spqr(H)
    return _rank_sparse(sp.csr_matrix(H, dtype=float, copy=True))


def _rank_spqr(H: sp.spmatrix | NDArray[np.float64]) -> RankReport:
    """SuiteSparseQR of ``H^T`` with its default tolerance ``20 (m + n) eps max_j ||A_:j||``."""
    try:
        import sparseqr
    except ImportError as exc:
        raise ImportError(
            "rank method 'spqr' needs SuiteSparseQR: apt-get install libsuitesparse-dev && "
            "pip install 'contactopt[sparse]'; or call structure(net, rank_method='auto') (scipy only)"
        ) from exc
    shape = H.shape
    A = sp.coo_matrix(H).T  # see the module docstring: factor H^T
    colnorm = np.sqrt(np.asarray(A.multiply(A).sum(axis=0)).ravel())
    tol = 20.0 * (shape[0] + shape[1]) * EPS * float(colnorm.max())
    with _quiet_fd():
        _, _, _, rank = sparseqr.rz(A, np.zeros((shape[1], 1)), tolerance=tol)
    return RankReport(int(rank), "SuiteSparseQR", tol)


def _blocks(A: sp.csr_matrix) -> tuple[int, list[tuple[NDArray[np.int64], NDArray[np.int64]]]]:
    """Zero rows of ``A`` and its independent blocks (rows, columns): components of the row--column graph."""
    rows = np.flatnonzero(np.diff(A.indptr))
    cols = np.flatnonzero(np.bincount(A.indices, minlength=A.shape[1]))
    P = A[rows][:, cols]
    P.data[:] = 1.0
    nr = rows.size
    n_comp, lab = csgraph.connected_components(sp.bmat([[None, P], [P.T, None]], format="csr"), directed=False)
    r_lab, c_lab = lab[:nr], lab[nr:]
    r_ord, c_ord = np.argsort(r_lab, kind="stable"), np.argsort(c_lab, kind="stable")
    r_cut = np.searchsorted(r_lab[r_ord], np.arange(n_comp + 1))
    c_cut = np.searchsorted(c_lab[c_ord], np.arange(n_comp + 1))
    out = [(rows[r_ord[r_cut[b]:r_cut[b + 1]]], cols[c_ord[c_cut[b]:c_cut[b + 1]]]) for b in range(n_comp)]
    return A.shape[0] - nr, out


def _gram(B: sp.csr_matrix, columns: bool = False) -> tuple[sp.csr_matrix, sp.csc_matrix]:
    """``C`` (B or B^T, whichever has fewer rows; B^T when ``columns``) and ``G = C C^T``."""
    C = B if (B.shape[0] <= B.shape[1] and not columns) else B.T.tocsr()
    return C, (C @ C.T).tocsc()


def _lambda_max(G: sp.spmatrix) -> float:
    """Largest eigenvalue of the PSD matrix G to about 1e-6 (Lanczos)."""
    if G.shape[0] <= 2:
        return float(np.linalg.eigvalsh(G.toarray())[-1])
    v0 = np.random.default_rng(0).standard_normal(G.shape[0])
    return float(spla.eigsh(G, k=1, which="LA", tol=1e-6, v0=v0, return_eigenvectors=False)[0])


def _gram_nullity(C: sp.csr_matrix, G: sp.csc_matrix, lam_max: float, tol: float
                  ) -> tuple[int, float, float, NDArray[np.float64]]:
    """Nullity of ``G = C C^T`` with the gap test: (nullity, largest zero s, smallest nonzero s, basis).

    The basis is orthonormal, (rows of C, nullity): the null space of ``C^T``.

    ``G - sigma I`` (``sigma = -RANK_SHIFT lambda_max``, SPD) is factored once
    (SuperLU, symmetric ordering). Search: block inverse iteration on ``p``
    vectors orthogonal to the null vectors ``Z`` found so far (the solves of
    the last two steps refined once against G), with the Rayleigh--Ritz step
    done by an SVD of ``C^T V`` so that each vector's singular value
    ``s = ||C^T v||`` is accurate to ``~ eps s_max``; components along an
    eigenvalue ``mu`` shrink by ``|sigma| / (mu + |sigma|)`` per step. A vector
    with ``s <= tol`` joins Z; steps stop when every ``s`` is ``<= tol`` or
    ``>= RANK_GAP tol``. ``p`` doubles while every vector is null. Then a
    Lanczos run on the inverse restricted to the complement of Z checks that
    the smallest eigenvalue left is nonzero (else the search resumes): that
    certifies the count. Raises :class:`RankGapError` when a singular value
    stays between ``tol`` and ``RANK_GAP tol``.
    """
    n = G.shape[0]
    sigma = -RANK_SHIFT * lam_max
    # G - sigma I is SPD: symmetric ordering, no pivoting (a Cholesky in LU form; COLAMD with partial
    # pivoting fills 2-3x more on the Fig. 8 lattice)
    M = (G - sigma * sp.eye(n, format="csc")).tocsc()
    lu = spla.splu(M, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    rng = np.random.default_rng(0)
    Z = np.zeros((n, 0))
    zero_max, nonzero_min = 0.0, np.inf

    def deflate(X: NDArray[np.float64]) -> NDArray[np.float64]:
        return X - Z @ (Z.T @ X)

    p, idle = _FIRST_K, 0
    while True:
        p = min(p, n - Z.shape[1])
        if p < 1 or Z.shape[1] > n // 2:
            raise RankGapError(f"{Z.shape[1]} null directions of a {n}-row Gram block: too many for the search")
        V = np.linalg.qr(deflate(rng.standard_normal((n, p))))[0]
        n_zero, steady = -1, 0
        for _ in range(_MAX_STEPS):
            Y = lu.solve(V)
            if steady:  # refine once: removes the factorization's backward error from the null vectors
                Y += lu.solve(V - M @ Y)
            Q = np.linalg.qr(deflate(Y))[0]
            _, s, Wt = np.linalg.svd(C.T @ Q, full_matrices=False)
            V = Q @ Wt.T
            unclear = (s > tol) & (s < RANK_GAP * tol)
            zeros = int(np.sum(s <= tol))
            steady = steady + 1 if (not unclear.any() and zeros == n_zero) else 0
            n_zero = zeros
            if steady >= 2:
                break
        else:
            raise RankGapError(
                f"singular value {s[unclear].min() if unclear.any() else s.min():.3g} did not settle outside "
                f"the gap ({tol:.3g}, {RANK_GAP * tol:.3g}) between zero and nonzero in {_MAX_STEPS} steps")
        zero = s <= tol
        if np.any(~zero):
            nonzero_min = min(nonzero_min, float(s[~zero].min()))
        if zero.any():
            zero_max = max(zero_max, float(s[zero].max()))
            Z = np.hstack([Z, np.linalg.qr(deflate(V[:, zero]))[0]])
        if p == n - Z.shape[1] + int(zero.sum()):  # the search spanned the whole complement: nothing is left
            return Z.shape[1], zero_max, nonzero_min, Z
        if zero.all():
            p *= 2
            continue
        # check: the dominant eigenvector of the deflated inverse is not null
        op = spla.LinearOperator((n, n), matvec=lambda x: deflate(lu.solve(deflate(np.ravel(x)))), dtype=float)
        try:
            _, v = spla.eigsh(op, k=1, which="LM", v0=deflate(rng.standard_normal(n)), tol=_VERIFY_TOL)
        except spla.ArpackError as exc:
            raise RankGapError(f"Lanczos failed on a {n}-row Gram block: {exc}") from exc
        s1 = float(np.linalg.norm(C.T @ v))
        if s1 >= RANK_GAP * tol:
            return Z.shape[1], zero_max, min(nonzero_min, s1), Z
        idle += 1
        if idle > _MAX_IDLE:
            raise RankGapError(f"the null-space search of a {n}-row Gram block kept missing null directions")
        p = _FIRST_K


def _dense_rows(A: sp.csr_matrix) -> NDArray[np.bool_]:
    """Rows to split off before the sparse route (module docstring): more than ``DENSE_ROW_FRACTION`` of
    the columns nonzero (and at least ``_DENSE_ROW_MIN``), on an H with fewer columns than nonzero rows,
    whose Gram matrix H^T H those rows would make dense."""
    nnz = np.diff(A.indptr)
    dense = nnz > max(_DENSE_ROW_MIN, DENSE_ROW_FRACTION * A.shape[1])
    if not dense.any() or dense.all() or A.shape[1] >= int(np.count_nonzero(nnz)):
        return np.zeros(A.shape[0], dtype=bool)
    return dense


def _rank_split(A: sp.csr_matrix, dense: NDArray[np.bool_]) -> RankReport:
    """Rank of ``[S; D]`` (``D`` the dense rows) as ``rank(S) + rank(D N)``, ``N`` an orthonormal basis of
    the null space of ``S`` (module docstring): exact, since ``null([S; D]) = N null(D N)``."""
    S, D = A[~dense], A[dense]
    zero_rows, blocks = _blocks(S)
    op = spla.LinearOperator((A.shape[1], A.shape[1]), matvec=lambda x: A.T @ (A @ x), dtype=float)
    s_max = float(np.sqrt(_lambda_max(op)))
    tol = max(A.shape) * EPS * s_max
    rank, zero_max, nonzero_min, fallback = 0, None, None, 0
    pieces = []
    used = np.zeros(A.shape[1], dtype=bool)
    for rows, cols in blocks:
        used[cols] = True
        B = S[rows][:, cols]
        if B.shape[0] * B.shape[1] <= DENSE_RANK_LIMIT:
            _, sv, Vt = sla.svd(B.toarray(), full_matrices=True)
            rank_b = int(np.sum(sv > tol))
            N = Vt[rank_b:].T
        else:
            C, G = _gram(B, columns=True)
            try:
                nullity, z_max, nz_min, N = _gram_nullity(C, G, _lambda_max(G), tol)
            except RankGapError:
                if B.shape[0] * B.shape[1] > DENSE_FALLBACK_LIMIT:
                    raise
                _, sv, Vt = sla.svd(B.toarray(), full_matrices=True)
                rank_b = int(np.sum(sv > tol))
                N = Vt[rank_b:].T
                fallback += 1
            else:
                rank_b = C.shape[0] - nullity
                if nullity:
                    zero_max = z_max if zero_max is None else max(zero_max, z_max)
                if np.isfinite(nz_min):
                    nonzero_min = nz_min if nonzero_min is None else min(nonzero_min, nz_min)
        rank += rank_b
        pieces.append(D[:, cols] @ N)
    pieces.append(D[:, ~used].toarray())  # columns that S does not touch are null directions of S
    DN = np.hstack(pieces)
    sv = sla.svdvals(DN) if DN.size else np.zeros(0)
    if np.any((sv > tol) & (sv < RANK_GAP * tol)):
        raise RankGapError(f"the {int(dense.sum())} dense rows of H restricted to the null space of the others "
                           f"have a singular value in the gap ({tol:.3g}, {RANK_GAP * tol:.3g})")
    return RankReport(rank + int(np.sum(sv > tol)), "sparse shift-invert", tol, s_max=s_max, zero_max=zero_max,
                      nonzero_min=nonzero_min, zero_rows=zero_rows, blocks=len(blocks),
                      sparse_blocks=sum(1 for r, c in blocks if r.size * c.size > DENSE_RANK_LIMIT) - fallback,
                      fallback_blocks=fallback, dense_rows=int(dense.sum()))


def _rank_sparse(A: sp.csr_matrix) -> RankReport:
    """Rank by blocks: dense SVD for small blocks, :func:`_gram_nullity` for the others."""
    A.eliminate_zeros()
    dense = _dense_rows(A)
    if dense.any():
        try:
            return _rank_split(A, dense)
        except RankGapError:
            if A.shape[0] * A.shape[1] > DENSE_FALLBACK_LIMIT:
                raise
            sv = sla.svdvals(A.toarray())
            tol = max(A.shape) * EPS * float(sv[0])
            return RankReport(int(np.sum(sv > tol)), "dense SVD", tol, s_max=float(sv[0]), fallback_blocks=1,
                              dense_rows=int(dense.sum()))
    zero_rows, blocks = _blocks(A)
    small: list[NDArray[np.float64]] = []
    large: list[tuple[sp.csr_matrix, sp.csr_matrix, sp.csc_matrix, float]] = []
    for rows, cols in blocks:
        B = A[rows][:, cols]
        if B.shape[0] * B.shape[1] <= DENSE_RANK_LIMIT:
            small.append(sla.svdvals(B.toarray()))
        else:
            C, G = _gram(B)
            large.append((B, C, G, _lambda_max(G)))
    if not blocks:
        return RankReport(0, "sparse shift-invert", 0.0, zero_rows=zero_rows, blocks=0)
    s_max = max([float(s[0]) for s in small] + [float(np.sqrt(lam)) for *_, lam in large])
    tol = max(A.shape) * EPS * s_max
    rank = sum(int(np.sum(s > tol)) for s in small)
    zero_max: float | None = None
    nonzero_min: float | None = None
    fallback = 0
    for B, C, G, lam in large:
        try:
            nullity, z_max, nz_min, _ = _gram_nullity(C, G, lam, tol)
        except RankGapError as exc:
            if B.shape[0] * B.shape[1] > DENSE_FALLBACK_LIMIT:
                raise RankGapError(
                    f"numerical_rank: {exc} on a {B.shape[0]} x {B.shape[1]} block of H (too large for a dense "
                    f"SVD: more than DENSE_FALLBACK_LIMIT = {DENSE_FALLBACK_LIMIT} entries); the rank is ill-"
                    "determined at tol = max(shape) eps s_max") from exc
            rank += int(np.sum(sla.svdvals(B.toarray()) > tol))
            fallback += 1
            continue
        rank += C.shape[0] - nullity
        if nullity:
            zero_max = z_max if zero_max is None else max(zero_max, z_max)
        if np.isfinite(nz_min):
            nonzero_min = nz_min if nonzero_min is None else min(nonzero_min, nz_min)
    return RankReport(
        rank, "sparse shift-invert" if len(large) > fallback else "dense SVD", tol, s_max=s_max, zero_max=zero_max,
        nonzero_min=nonzero_min, zero_rows=zero_rows, blocks=len(blocks), sparse_blocks=len(large) - fallback,
        fallback_blocks=fallback)


def self_stress_basis(H: sp.spmatrix | NDArray[np.float64]) -> NDArray[np.float64]:
    """Orthonormal basis (n_c*m, h) of the null space of H (dense SVD; small problems)."""
    A = H.toarray() if sp.issparse(H) else np.asarray(H)  # type: ignore[union-attr]
    return sla.null_space(A)


def force_carrying(
    network: ContactNetwork, r: NDArray[np.float64] | None = None, floor: float = FORCE_FLOOR
) -> NDArray[np.bool_]:
    """Mask of force-carrying contacts: ``r_n > floor * <N>`` (see module docstring).

    ``floor`` defaults to :data:`FORCE_FLOOR`; statistics that let the user
    raise the numerical floor pass it here so that the definition stays one.
    """
    rn = (network.normal_forces if r is None else np.asarray(r, dtype=float).reshape(network.n_contacts, -1)[:, 0])
    pos = rn[rn > 0]
    if pos.size == 0:
        return np.zeros(network.n_contacts, dtype=bool)
    return rn > floor * float(pos.mean())


def geometric_contacts(network: ContactNetwork) -> NDArray[np.bool_]:
    """Mask of touching contacts: ``gap <= GAP_TOL * <R>``."""
    return network.gaps <= GAP_TOL * float(np.mean(network.radii))


def rattlers(
    network: ContactNetwork,
    active: NDArray[np.bool_] | None = None,
    friction: bool | None = None,
) -> NDArray[np.int64]:
    """Indices of rattler particles (module docstring).

    Parameters
    ----------
    active : (n_c,) bool, optional
        Contacts that count; default force-carrying ones when the network has
        forces, else :func:`geometric_contacts`.
    friction : bool, optional
        Selects ``z_min``; default: True when any contact has ``mu > 0``.
    """
    if active is None:
        active = force_carrying(network) if network.forces is not None else geometric_contacts(network)
    fr = bool(np.any(network.mu > 0)) if friction is None else friction
    z_min = 2 if fr else network.dim + 1
    n_p = network.n_particles
    loaded = np.linalg.norm(network.loads, axis=1) > 0
    alive = np.ones(n_p, dtype=bool)
    act = active.copy()
    i, j = network.pairs[:, 0], network.pairs[:, 1]
    pp = i < n_p
    while True:
        z = np.bincount(j[act], minlength=n_p) + np.bincount(i[act & pp], minlength=n_p)
        drop = alive & (z < z_min) & ~(loaded & (z >= 1))
        if not drop.any():
            break
        alive &= ~drop
        act &= alive[j] & np.where(pp, alive[np.where(pp, i, 0)], True)
    return np.flatnonzero(~alive)


def coordination(
    network: ContactNetwork,
    active: NDArray[np.bool_] | None = None,
    friction: bool | None = None,
    rattler_set: NDArray[np.int64] | None = None,
) -> dict[str, float]:
    """Coordination numbers over particle--particle contacts (module docstring).

    Parameters
    ----------
    active : (n_c,) bool, optional
        Contacts counted; default :func:`geometric_contacts`.
    friction : bool, optional
        Selects the rattler rule as in :func:`rattlers`.
    rattler_set : ndarray of int, optional
        Rattlers to exclude; default ``rattlers(network, active, friction)``.
        :func:`structure` passes its one rattler set to both its coordination
        reports.

    Returns
    -------
    dict
        ``z`` (all particles), ``z_nonrattler`` (rattlers excluded),
        ``n_contacts_pp``, ``n_contacts_wall``, ``n_rattlers``.
    """
    act = geometric_contacts(network) if active is None else active
    pp = ~network.is_wall_contact
    n_pp = int(np.sum(act & pp))
    rat = rattlers(network, act, friction) if rattler_set is None else rattler_set
    n_live = network.n_particles - rat.size
    # contacts between two non-rattlers
    alive = np.ones(network.n_particles, dtype=bool)
    alive[rat] = False
    i, j = network.pairs[:, 0], network.pairs[:, 1]
    live_pp = act & pp & alive[j] & alive[np.where(pp, i, 0)]
    return {
        "z": 2.0 * n_pp / max(network.n_particles, 1),
        "z_nonrattler": 2.0 * int(live_pp.sum()) / max(n_live, 1),
        "n_contacts_pp": float(n_pp),
        "n_contacts_wall": float(np.sum(act & ~pp)),
        "n_rattlers": float(rat.size),
    }


@dataclass
class Structure:
    """Counting report of a contact network (see the module docstring).

    Attributes
    ----------
    n_dof, n_contacts, m, n_unknowns, rank, h, k : int
    friction : bool
        The H counted: frictional (m = d, rotations) or frictionless; also
        selects ``z_min`` of the rattler rule.
    rank_method : str
    rank_tol : float
    rank_seconds : float
    rattlers : ndarray of int
        By the one rule of the module docstring: from the force-carrying
        contacts when the network carries forces, else from the geometric ones.
    coordination : dict
        Geometric contacts (:func:`geometric_contacts`), rattlers excluded by
        ``rattlers`` above (``n_rattlers == rattlers.size``).
    coordination_force : dict or None
        Force-carrying contacts, when the network carries forces (same rattlers).
    extra : dict
        ``"rank"``: :meth:`RankReport.as_dict` (blocks, zero rows, gap).
    """

    n_dof: int
    n_contacts: int
    m: int
    rank: int
    rank_method: str
    rank_tol: float
    rank_seconds: float
    rattlers: NDArray[np.int64]
    coordination: dict[str, float]
    coordination_force: dict[str, float] | None = None
    friction: bool = False
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def n_unknowns(self) -> int:
        return self.n_contacts * self.m

    @property
    def h(self) -> int:
        """Degree of force indeterminacy n_c*m - rank(H)."""
        return self.n_unknowns - self.rank

    @property
    def k(self) -> int:
        """Number of mechanisms n_dof - rank(H)."""
        return self.n_dof - self.rank

    def as_dict(self) -> dict[str, Any]:
        return {
            "n_dof": self.n_dof, "n_contacts": self.n_contacts, "m": self.m, "friction": self.friction,
            "n_unknowns": self.n_unknowns, "rank": self.rank, "h": self.h, "k": self.k,
            "rank_method": self.rank_method, "rank_tol": self.rank_tol,
            "rank_seconds": self.rank_seconds, "rank_detail": self.extra.get("rank"),
            "n_rattlers": int(self.rattlers.size),
            "coordination": self.coordination, "coordination_force": self.coordination_force,
        }

    def __str__(self) -> str:
        lines = [
            f"DOFs n_dof = {self.n_dof}, contacts n_c = {self.n_contacts} (m = {self.m}, "
            f"{'frictional' if self.friction else 'frictionless'}, {self.n_unknowns} unknowns)",
            f"rank(H) = {self.rank} ({self.rank_method}, tol {self.rank_tol:.3g}, {self.rank_seconds:.2f} s)",
            f"force indeterminacy h = {self.h}, mechanisms k = {self.k}",
            f"rattlers: {self.rattlers.size}; z = {self.coordination['z']:.3f} "
            f"(non-rattlers {self.coordination['z_nonrattler']:.3f})",
        ]
        if self.coordination_force is not None:
            lines.append(
                f"force-carrying z = {self.coordination_force['z']:.3f} "
                f"(non-rattlers {self.coordination_force['z_nonrattler']:.3f})"
            )
        return "\n".join(lines)


def structure(network: ContactNetwork, friction: bool | None = None, rank_method: str = "auto") -> Structure:
    """Counting report: n_dof, rank(H), h, k, rattlers, coordination numbers.

    Parameters
    ----------
    network : ContactNetwork
    friction : bool, optional
        Frictional (m = d, rotations) or frictionless (m = 1, translations)
        H, and ``z_min`` of the rattler rule. None (default): as the network
        says (:meth:`ContactNetwork.resolve_friction`: frictional when its
        ``mu > 0`` came from a source). An explicit True counts the frictional
        H whatever ``mu`` is (the rank does not depend on ``mu``).
    rank_method : {"auto", "svd", "sparse", "spqr"}
        See :func:`rank_report`.

    Examples
    --------
    >>> from contactopt.library import disk_in_corner
    >>> s = structure(disk_in_corner(), friction=False)
    >>> (s.h, s.k)
    (0, 0)
    """
    fr = network.resolve_friction(None, "structure") if friction is None else bool(friction)
    H = equilibrium_matrix(network, fr)
    t0 = time.perf_counter()
    rep = rank_report(H, rank_method)
    dt = time.perf_counter() - t0
    active = force_carrying(network) if network.forces is not None else geometric_contacts(network)
    rat = rattlers(network, active, fr)
    coord_force = None if network.forces is None else coordination(network, active, fr, rat)
    return Structure(
        n_dof=dof_map(network, fr).n_dof,
        n_contacts=network.n_contacts,
        m=network.dim if fr else 1,
        rank=rep.rank,
        rank_method=rep.method,
        rank_tol=rep.tol,
        rank_seconds=dt,
        rattlers=rat,
        coordination=coordination(network, geometric_contacts(network), fr, rat),
        coordination_force=coord_force,
        friction=fr,
        extra={"rank": rep.as_dict()},
    )
