"""FCLIB files: frictional contact problems in HDF5 (Acary, Bremond, Koziara, Perignon, INRIA RT-0444, 2014).

One file holds one per-step problem (:class:`contactopt.contact.ContactProblem`),
in local form, in global form, or both.

Layout
------
``/fclib_local`` -- the local problem ``u = W r + q``:

* ``W`` (sparse matrix group, n x n), ``vectors/q`` (n), ``vectors/mu`` (n / spacedim),
* ``spacedim`` (int, 2 or 3: unknowns per contact, normal first ``[r_N, r_T1, r_T2]``),
* ``info/title``, ``info/description``, ``info/math_info`` (strings, optional).

``/fclib_global`` -- the global problem ``M v = H r + f``, ``u = H^T v + w``:

* ``M`` (n_dof x n_dof), ``H`` (n_dof x n), ``vectors/f`` (n_dof), ``vectors/w`` (n),
  ``vectors/mu`` (n / spacedim), ``spacedim``, ``info``.

``/solution`` and ``/guesses`` (``number_of_guesses``, groups ``1``, ``2``, ...) hold vectors
``r``, ``u`` (n), ``v`` (n_dof) and ``l``. Every integer is a 1-element int32 dataset.

Sparse matrices
---------------
A group with ``m``, ``n`` (rows, columns), ``nz``, ``nzmax``, ``p``, ``i``, ``x``; indices 0-based int32:

* ``nz >= 0``: triplet, ``nz`` entries, ``i`` row indices, ``p`` column indices (the files and CSparse;
  the comment in ``fclib.h`` says the opposite), duplicates summed;
* ``nz = -1``: compressed column, ``p`` column pointers (n + 1), ``i`` row indices;
* ``nz = -2``: compressed row, ``p`` row pointers (m + 1), ``i`` column indices.

Compressed ``i`` and ``x`` may be longer than ``p[-1]`` (``nzmax`` is a capacity): the tail is ignored.
FCLIB requires ``W`` and ``M`` symmetric; a ``W`` or ``M`` stored as one strict triangle plus the
diagonal (LMGC90's dumps store the upper triangle of ``M``: ``CubeH8.hdf5``,
``LMGC_GlobalFrictionContactProblem00046.hdf5``) cannot be, and is read as the symmetric matrix it
stands for, the triangle mirrored (``info["symmetric_from_triangle"]`` says which); the full matrix is
written back.
FCLIB has no dense storage. Matrix info datasets (``comment``, ``conditioning``, ``determinant``,
``rank``) and HDF5 attributes are kept in ``problem.info`` when read, not written back.

Reading
-------
:func:`read_fclib` builds the problem from ``/fclib_local``, or from ``/fclib_global`` with
:meth:`ContactProblem.from_global` (so both forms are there), or, when the file has both groups,
from the stored ``W``, ``q`` and ``M, H, f, w`` together. ``problem.info`` gets ``source``,
``fclib_groups``, ``title``/``description``/``math_info``, ``solution`` and ``guesses`` (dicts of
arrays) and ``solution_error`` (the natural-map error of the stored ``r``, both scalings, recomputed:
in the public FCLIB and Siconos files the stored ``r`` is all zeros: not a reference solution).
Strings that are not UTF-8 are decoded with U+FFFD replacements (``CubeH8.hdf5`` starts its
description with a stray byte). ``/fclib_global_rolling`` (rolling friction, spacedim 5) and the
mixed problems with equality constraints (``G``/``b``, ``V``/``R``/``s``) are refused. Every defect
(not HDF5, a missing group or dataset, a wrong size or type, a NaN, an index out of range, a
spacedim other than 2 or 3) is a one-line :class:`FormatError` naming the file and the dataset.

Writing
-------
:func:`write_fclib` writes the local form, and the global form when the problem has one
(``form="auto"``), in the chosen storage, atomically (a temporary file in the same folder, then
``os.replace``). Strings are written as null-terminated fixed-length strings, as the FCLIB C
library does.

Frictionless problems (``m = 1``) have no FCLIB spacedim. They are written as spacedim 2 with
``mu = 0`` and zero tangential rows and columns (``W``, ``q``, ``H``'s columns, ``w``), which is the
same problem for any FCLIB reader (``mu = 0`` forces ``r_T = 0`` and leaves ``u_T`` free), and the
group gets the attribute ``contactopt_frictionless = 1``; :func:`read_fclib` then checks that the
tangential parts are zero and gives back the ``m = 1`` problem exactly (its ``mu``, ignored by the
frictionless law, is read back as zeros).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse as sp
from numpy.typing import NDArray

from ..errors import FormatError, NetworkError, OptionError
from ._files import PathLike, atomic_path

if TYPE_CHECKING:
    import h5py

    from ..contact.problem import ContactProblem

__all__ = ["read_fclib", "write_fclib", "STORAGES", "FORMS", "HDF5_SIGNATURE", "FRICTIONLESS_ATTR"]

HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
"""The first 8 bytes of an HDF5 file (without a user block)."""

STORAGES = {"triplet": 0, "csc": -1, "csr": -2}
"""Sparse storages of :func:`write_fclib` and their ``nz`` code (triplet: the entry count)."""

FORMS = ("auto", "local", "global")

FRICTIONLESS_ATTR = "contactopt_frictionless"

_INT32_MAX = 2**31 - 1
_INFO_STRINGS = ("title", "description", "math_info")
_MATRIX_INFO = ("comment", "conditioning", "determinant", "rank", "sparsity")
_SOLUTION_KEYS = ("r", "u", "v", "l")


def _h5py() -> Any:
    import h5py

    return h5py


# ---------------------------------------------------------------------------------------------- reading
class _Reader:
    """Checked access to the datasets of one open file; every error names the file and the dataset."""

    def __init__(self, fh: h5py.File, path: Path) -> None:
        self.fh = fh
        self.path = path
        self.h5py = _h5py()

    def error(self, where: str, what: str) -> FormatError:
        return FormatError(f"{self.path}: {where}: {what}")

    def group(self, parent: h5py.Group, name: str) -> h5py.Group:
        where = f"{parent.name.rstrip('/')}/{name}"
        if name not in parent:
            raise self.error(where, "missing group")
        obj = parent[name]
        if not isinstance(obj, self.h5py.Group):
            raise self.error(where, f"expected a group, found a {type(obj).__name__}")
        return obj

    def dataset(self, parent: h5py.Group, name: str) -> h5py.Dataset:
        where = f"{parent.name.rstrip('/')}/{name}"
        if name not in parent:
            raise self.error(where, "missing dataset")
        obj = parent[name]
        if not isinstance(obj, self.h5py.Dataset):
            raise self.error(where, f"expected a dataset, found a {type(obj).__name__}")
        return obj

    def ints(self, parent: h5py.Group, name: str, size: int | None = None) -> NDArray[np.int64]:
        ds = self.dataset(parent, name)
        if ds.dtype.kind not in "iu":
            raise self.error(ds.name, f"expected integers, found dtype {ds.dtype}")
        arr = np.asarray(ds[()], dtype=np.int64).ravel()
        if size is not None and arr.size != size:
            raise self.error(ds.name, f"has {arr.size} entries, expected {size}")
        return arr

    def int_scalar(self, parent: h5py.Group, name: str) -> int:
        ds = self.dataset(parent, name)
        if ds.size != 1:
            raise self.error(ds.name, f"expected one integer, found shape {ds.shape}")
        return int(self.ints(parent, name)[0])

    def floats(self, parent: h5py.Group, name: str, size: int | None = None) -> NDArray[np.float64]:
        ds = self.dataset(parent, name)
        if ds.dtype.kind not in "fiu":
            raise self.error(ds.name, f"expected numbers, found dtype {ds.dtype}")
        arr = np.asarray(ds[()], dtype=np.float64).ravel()
        if size is not None and arr.size != size:
            raise self.error(ds.name, f"has {arr.size} entries, expected {size}")
        self.finite(ds.name, arr)
        return arr

    def finite(self, where: str, arr: NDArray[np.float64]) -> None:
        bad = np.flatnonzero(~np.isfinite(arr))
        if bad.size:
            raise self.error(where, f"entry {int(bad[0])} is {arr[bad[0]]} ({bad.size} non-finite); values must be finite")

    def string(self, ds: h5py.Dataset) -> str:
        value = ds[()]
        if isinstance(value, np.ndarray):
            value = value.ravel()[0] if value.size else b""
        if isinstance(value, bytes):
            return value.rstrip(b"\x00").decode("utf-8", errors="replace")
        if isinstance(value, str):
            return value.rstrip("\x00")
        raise self.error(ds.name, f"expected a string, found dtype {ds.dtype}")

    def index_range(self, where: str, idx: NDArray[np.int64], bound: int, what: str) -> None:
        bad = np.flatnonzero((idx < 0) | (idx >= bound))
        if bad.size:
            k = int(bad[0])
            raise self.error(where, f"{what} index {int(idx[k])} at entry {k} is out of range [0, {bound})")

    def matrix(self, parent: h5py.Group, name: str) -> tuple[sp.csr_matrix, dict[str, Any]]:
        g = self.group(parent, name)
        where = g.name
        m, n, nz = self.int_scalar(g, "m"), self.int_scalar(g, "n"), self.int_scalar(g, "nz")
        if m < 0 or n < 0:
            raise self.error(f"{where}/m", f"matrix shape ({m}, {n}) must be non-negative")
        nzmax = self.int_scalar(g, "nzmax") if "nzmax" in g else None
        if nz >= 0:
            rows = self.ints(g, "i", nz)
            cols = self.ints(g, "p", nz)
            x = self.floats(g, "x", nz)
            self.index_range(f"{where}/i", rows, m, "row")
            self.index_range(f"{where}/p", cols, n, "column")
            A = sp.coo_matrix((x, (rows, cols)), shape=(m, n)).tocsr()
        elif nz in (-1, -2):
            major, minor = (n, m) if nz == -1 else (m, n)
            p = self.ints(g, "p", major + 1)
            if p[0] != 0 or np.any(np.diff(p) < 0):
                raise self.error(f"{where}/p", "pointers must start at 0 and be non-decreasing")
            nnz = int(p[-1])
            idx = self.ints(g, "i")
            ds_x = self.dataset(g, "x")
            if idx.size < nnz or ds_x.size < nnz:
                raise self.error(f"{where}/i", f"i has {idx.size} and x {ds_x.size} entries; p[-1] = {nnz} needs at least that many")
            if nzmax is not None and nzmax < nnz:
                raise self.error(f"{where}/nzmax", f"nzmax = {nzmax} is less than the {nnz} stored entries (p[-1])")
            idx = idx[:nnz]
            x = self.floats(g, "x")[:nnz] if ds_x.size == nnz else self._float_head(ds_x, nnz)
            self.index_range(f"{where}/i", idx, minor, "row" if nz == -1 else "column")
            cls = sp.csc_matrix if nz == -1 else sp.csr_matrix
            A = cls((x, idx, p), shape=(m, n))
            A.sum_duplicates()
            A = sp.csr_matrix(A)
        else:
            raise self.error(f"{where}/nz", f"nz = {nz}; expected >= 0 (triplet), -1 (compressed column) "
                                            "or -2 (compressed row)")
        A.sort_indices()
        info: dict[str, Any] = {}
        for key in _MATRIX_INFO:
            if key in g and isinstance(g[key], self.h5py.Dataset):
                ds = g[key]
                info[key] = self.string(ds) if ds.dtype.kind in "SUO" else np.asarray(ds[()]).ravel()[0].item()
        return A, info

    def _float_head(self, ds: h5py.Dataset, nnz: int) -> NDArray[np.float64]:
        if ds.dtype.kind not in "fiu":
            raise self.error(ds.name, f"expected numbers, found dtype {ds.dtype}")
        x = np.asarray(ds[:nnz], dtype=np.float64).ravel()
        self.finite(ds.name, x)
        return x

    def spacedim(self, g: h5py.Group) -> int:
        d = self.int_scalar(g, "spacedim")
        if d not in (2, 3):
            raise self.error(f"{g.name}/spacedim", f"spacedim is {d}, expected 2 or 3")
        return d

    def info(self, g: h5py.Group) -> dict[str, str]:
        out: dict[str, str] = {}
        if "info" in g:
            ig = self.group(g, "info")
            for key in _INFO_STRINGS:
                if key in ig:
                    out[key] = self.string(self.dataset(ig, key))
        return out

    def refuse(self, g: h5py.Group, names: tuple[str, ...], what: str) -> None:
        for name in names:
            if name in g:
                raise self.error(f"{g.name}/{name}", f"{what} are not supported")


def _attrs(obj: Any) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for key, value in obj.attrs.items():
        arr = np.asarray(value)
        if arr.dtype.kind == "S":
            out[key] = arr.tolist() if arr.ndim else bytes(arr).decode("utf-8", errors="replace")
        else:
            out[key] = arr.tolist() if arr.ndim else arr.item()
    return out


def _zero_pattern(A: sp.spmatrix, keep_rows: bool, keep_cols: bool) -> bool:
    """True when every stored entry of A outside the even rows/columns is zero."""
    C = sp.coo_matrix(A)
    off = np.zeros(C.nnz, dtype=bool)
    if keep_rows:
        off |= C.row % 2 == 1
    if keep_cols:
        off |= C.col % 2 == 1
    return not np.any(C.data[off])


def _even(A: sp.spmatrix, rows: bool, cols: bool) -> sp.csr_matrix:
    C = sp.coo_matrix(A)
    keep = np.ones(C.nnz, dtype=bool)
    if rows:
        keep &= C.row % 2 == 0
    if cols:
        keep &= C.col % 2 == 0
    shape = ((C.shape[0] + 1) // 2 if rows else C.shape[0], (C.shape[1] + 1) // 2 if cols else C.shape[1])
    r = C.row[keep] // 2 if rows else C.row[keep]
    c = C.col[keep] // 2 if cols else C.col[keep]
    out = sp.csr_matrix((C.data[keep], (r, c)), shape=shape)
    out.sort_indices()
    return out


def _mirror_triangle(A: sp.csr_matrix) -> tuple[sp.csr_matrix, str | None]:
    """A square matrix stored as one strict triangle plus diagonal, as the symmetric matrix it stands for.

    FCLIB requires W and M symmetric, and a matrix with non-zero entries on one side of the diagonal
    only cannot be; LMGC90's dumps store M so (the upper triangle). Anything else is returned as is.
    """
    lower, upper = sp.tril(A, -1, format="csr"), sp.triu(A, 1, format="csr")
    has_lower, has_upper = bool(np.any(lower.data)), bool(np.any(upper.data))
    if has_lower == has_upper:
        return A, None
    tri = lower if has_lower else upper
    full = sp.csr_matrix(A + tri.T)
    full.sort_indices()
    return full, "lower" if has_lower else "upper"


def read_fclib(path: PathLike) -> ContactProblem:
    """Read one frictional contact problem from an FCLIB HDF5 file.

    Parameters
    ----------
    path : str or os.PathLike
        An FCLIB file (module docstring: layout, storages, what is kept in ``info``).

    Returns
    -------
    ContactProblem
        Local form ``W, q, mu, m`` (``m`` = the file's spacedim, or 1 for a frictionless problem
        written by :func:`write_fclib`); for a global file also ``M, H, f, w``, with ``W = H^T M^-1 H``
        and ``q = H^T M^-1 f + w`` computed by :meth:`ContactProblem.from_global` unless the file also
        holds the local form.

    Raises
    ------
    FormatError
        The file is not HDF5, holds no ``/fclib_local`` or ``/fclib_global`` group, holds a rolling
        friction or mixed (equality-constrained) problem, or any dataset is missing, of the wrong
        size or type, non-finite, or an index is out of range; the message names the dataset.
    """
    from ..contact.problem import ContactProblem

    p = Path(path)
    if not p.is_file():
        raise FormatError(f"{p}: no such file")
    h5py = _h5py()
    try:
        fh = h5py.File(p, "r")
    except OSError as exc:
        raise FormatError(f"{p}: not an HDF5 file, so not an FCLIB file ({exc})") from None
    with fh:
        rd = _Reader(fh, p)
        has_local, has_global = "fclib_local" in fh, "fclib_global" in fh
        if not (has_local or has_global):
            if "fclib_global_rolling" in fh:
                raise rd.error("/fclib_global_rolling", "rolling friction is not supported (spacedim 5)")
            raise rd.error("/", f"no /fclib_local or /fclib_global group (found {sorted(fh.keys())})")
        info: dict[str, Any] = {"source": str(p), "format": "fclib",
                                "fclib_groups": [g for g in ("fclib_local", "fclib_global") if g in fh]}
        attributes: dict[str, Any] = {}
        matrix_info: dict[str, Any] = {}
        local = glob = None
        spacedim = 0
        frictionless = False
        if has_local:
            g = rd.group(fh, "fclib_local")
            spacedim = rd.spacedim(g)
            rd.refuse(g, ("V", "R"), "mixed problems with equality constraints (V, R, s)")
            W, minfo = rd.matrix(g, "W")
            if W.shape[0] != W.shape[1]:
                raise rd.error(f"{g.name}/W", f"W must be square, got {W.shape[0]} x {W.shape[1]}")
            W, tri = _mirror_triangle(W)
            if tri:
                info["symmetric_from_triangle"] = {**info.get("symmetric_from_triangle", {}), "W": tri}
            if W.shape[0] % spacedim:
                raise rd.error(f"{g.name}/W/m", f"{W.shape[0]} rows is not a multiple of spacedim {spacedim}")
            vec = rd.group(g, "vectors")
            rd.refuse(vec, ("s",), "mixed problems with equality constraints (V, R, s)")
            q = rd.floats(vec, "q", W.shape[0])
            mu = rd.floats(vec, "mu", W.shape[0] // spacedim)
            local = (W, q, mu)
            info.update(rd.info(g))
            if minfo:
                matrix_info["W"] = minfo
            frictionless = bool(g.attrs.get(FRICTIONLESS_ATTR, 0))
            for obj in (g, g["W"], g["info"] if "info" in g else None):
                if obj is not None and obj.attrs:
                    attributes[obj.name] = _attrs(obj)
        if has_global:
            g = rd.group(fh, "fclib_global")
            d = rd.spacedim(g)
            if has_local and d != spacedim:
                raise rd.error(f"{g.name}/spacedim", f"spacedim {d} differs from /fclib_local/spacedim {spacedim}")
            spacedim = d
            rd.refuse(g, ("G",), "mixed problems with equality constraints (G, b)")
            M, minfo_m = rd.matrix(g, "M")
            if M.shape[0] != M.shape[1]:
                raise rd.error(f"{g.name}/M", f"M must be square, got {M.shape[0]} x {M.shape[1]}")
            M, tri = _mirror_triangle(M)
            if tri:
                info["symmetric_from_triangle"] = {**info.get("symmetric_from_triangle", {}), "M": tri}
            H, minfo_h = rd.matrix(g, "H")
            if H.shape[0] != M.shape[0]:
                raise rd.error(f"{g.name}/H/m", f"H has {H.shape[0]} rows, M has {M.shape[0]}")
            if H.shape[1] % spacedim:
                raise rd.error(f"{g.name}/H/n", f"{H.shape[1]} columns is not a multiple of spacedim {spacedim}")
            vec = rd.group(g, "vectors")
            rd.refuse(vec, ("b",), "mixed problems with equality constraints (G, b)")
            f = rd.floats(vec, "f", M.shape[0])
            w = rd.floats(vec, "w", H.shape[1])
            mu_g = rd.floats(vec, "mu", H.shape[1] // spacedim)
            if local is not None:
                if H.shape[1] != local[0].shape[0]:
                    raise rd.error(f"{g.name}/H/n", f"H has {H.shape[1]} columns, /fclib_local/W has {local[0].shape[0]} rows")
                if not np.array_equal(mu_g, local[2]):
                    raise rd.error(f"{g.name}/vectors/mu", "differs from /fclib_local/vectors/mu")
            glob = (M, H, f, w, mu_g)
            for key, value in rd.info(g).items():
                info.setdefault(key, value)
            for key, mi in (("M", minfo_m), ("H", minfo_h)):
                if mi:
                    matrix_info[key] = mi
            frictionless = frictionless or bool(g.attrs.get(FRICTIONLESS_ATTR, 0))
            for obj in (g, g["M"], g["H"], g["info"] if "info" in g else None):
                if obj is not None and obj.attrs:
                    attributes[obj.name] = _attrs(obj)
        if matrix_info:
            info["matrix_info"] = matrix_info
        if attributes:
            info["attributes"] = attributes

        m = spacedim
        if frictionless:
            where = "/fclib_local" if has_local else "/fclib_global"
            what = f"attribute {FRICTIONLESS_ATTR} = 1 (a frictionless problem embedded as spacedim 2)"
            if spacedim != 2:
                raise rd.error(where, f"{what} needs spacedim 2, found {spacedim}")
            if local is not None:
                W, q, mu = local
                if np.any(mu) or np.any(q[1::2]) or not _zero_pattern(W, True, True):
                    raise rd.error("/fclib_local", f"{what}, but mu or the tangential rows of W, q are not zero")
                local = (_even(W, True, True), q[0::2].copy(), mu)
            if glob is not None:
                M, H, f, w, mu_g = glob
                if np.any(mu_g) or np.any(w[1::2]) or not _zero_pattern(H, False, True):
                    raise rd.error("/fclib_global", f"{what}, but mu or the tangential columns of H, w are not zero")
                glob = (M, _even(H, False, True), f, w[0::2].copy(), mu_g)
            m = 1

        try:
            if local is not None:
                W, q, mu = local
                kw: dict[str, Any] = {}
                if glob is not None:
                    kw = dict(M=glob[0], H=glob[1], f=glob[2], w=glob[3])
                problem = ContactProblem(W=W, q=q, mu=mu, m=m, info=info, **kw)
            else:
                assert glob is not None
                M, H, f, w, mu_g = glob
                problem = ContactProblem.from_global(M, H, f, w, mu_g, m, info=info)
        except (NetworkError, RuntimeError, ValueError) as exc:
            where = "/fclib_global/M" if local is None else "/fclib_local"
            raise rd.error(where, f"not a valid problem: {exc}") from None

        n_file = problem.n * (2 if frictionless else 1)
        n_dof = glob[0].shape[0] if glob is not None else None
        _read_solutions(rd, problem, n_file, n_dof, frictionless)
    return problem


def _read_solution_group(rd: _Reader, g: h5py.Group, n: int, n_dof: int | None,
                         frictionless: bool) -> dict[str, NDArray[np.float64]]:
    out: dict[str, NDArray[np.float64]] = {}
    for key in _SOLUTION_KEYS:
        if key not in g:
            continue
        size = n if key in ("r", "u") else (n_dof if key == "v" else None)
        arr = rd.floats(g, key, size)
        if frictionless and key in ("r", "u"):
            arr = arr[0::2].copy()
        out[key] = arr
    return out


def _read_solutions(rd: _Reader, problem: ContactProblem, n: int, n_dof: int | None, frictionless: bool) -> None:
    fh = rd.fh
    if "solution" in fh:
        sol = _read_solution_group(rd, rd.group(fh, "solution"), n, n_dof, frictionless)
        problem.info["solution"] = sol
        if "r" in sol:
            problem.info["solution_error"] = {s: problem.error(sol["r"], s) for s in ("siconos", "fclib")}
            problem.info["solution_r_is_zero"] = not np.any(sol["r"])
    if "guesses" in fh:
        gg = rd.group(fh, "guesses")
        count = rd.int_scalar(gg, "number_of_guesses")
        guesses = []
        for k in range(1, count + 1):
            if str(k) not in gg:
                raise rd.error(f"{gg.name}/{k}", f"missing group (number_of_guesses = {count})")
            guesses.append(_read_solution_group(rd, rd.group(gg, str(k)), n, n_dof, frictionless))
        problem.info["guesses"] = guesses


# ---------------------------------------------------------------------------------------------- writing
def _int(group: h5py.Group, name: str, value: int) -> None:
    group.create_dataset(name, data=np.array([value], dtype=np.int32))


def _string(group: h5py.Group, name: str, text: str) -> None:
    """A scalar null-terminated fixed-length string, as ``H5LTmake_dataset_string`` writes it."""
    h5py = _h5py()
    raw = text.encode("utf-8")
    tid = h5py.h5t.C_S1.copy()
    tid.set_size(len(raw) + 1)
    tid.set_strpad(h5py.h5t.STR_NULLTERM)
    space = h5py.h5s.create(h5py.h5s.SCALAR)
    dset = h5py.h5d.create(group.id, name.encode(), tid, space)
    dset.write(h5py.h5s.ALL, h5py.h5s.ALL, np.array(raw + b"\x00", dtype=f"S{len(raw) + 1}"))
    dset.close()


def _check_int32(what: str, *values: int) -> None:
    if max(values, default=0) > _INT32_MAX:
        raise FormatError(f"write_fclib: {what} has more than 2^31 - 1 rows, columns or entries; "
                          "FCLIB indices are int32")


def _write_matrix(parent: h5py.Group, name: str, A: sp.spmatrix, storage: str) -> None:
    g = parent.create_group(name)
    A = sp.csr_matrix(A, dtype=np.float64)
    A.sum_duplicates()
    A.sort_indices()
    m, n = A.shape
    nnz = int(A.nnz)
    _check_int32(name, m + 1, n + 1, nnz)
    if storage == "triplet":
        C = A.tocoo()
        p, i, x, nz = C.col, C.row, C.data, nnz
    else:
        B = A.tocsc() if storage == "csc" else A
        B.sort_indices()
        p, i, x, nz = B.indptr, B.indices, B.data, STORAGES[storage]
    _int(g, "m", m)
    _int(g, "n", n)
    _int(g, "nz", nz)
    _int(g, "nzmax", nnz)
    g.create_dataset("p", data=np.asarray(p, dtype=np.int32))
    g.create_dataset("i", data=np.asarray(i, dtype=np.int32))
    g.create_dataset("x", data=np.asarray(x, dtype=np.float64))


def _spread(A: sp.spmatrix, rows: bool, cols: bool) -> sp.csr_matrix:
    """Embed a frictionless operator in spacedim 2: index k -> 2 k, the odd rows/columns zero."""
    C = sp.coo_matrix(A)
    shape = (2 * C.shape[0] if rows else C.shape[0], 2 * C.shape[1] if cols else C.shape[1])
    out = sp.csr_matrix((C.data, (2 * C.row if rows else C.row, 2 * C.col if cols else C.col)), shape=shape)
    out.sort_indices()
    return out


def _spread_vector(v: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.zeros(2 * v.size)
    out[0::2] = v
    return out


def _write_info(g: h5py.Group, info: dict[str, Any]) -> None:
    strings = {k: info[k] for k in _INFO_STRINGS if isinstance(info.get(k), str)}
    if strings:
        ig = g.create_group("info")
        for key, text in strings.items():
            _string(ig, key, text)


def write_fclib(problem: ContactProblem, path: PathLike, storage: str = "csc", form: str = "auto") -> Path:
    """Write a contact problem as an FCLIB HDF5 file, atomically.

    Parameters
    ----------
    problem : ContactProblem
    path : str or os.PathLike
        Destination file (``*.hdf5`` by convention); an existing file is replaced.
    storage : {"csc", "csr", "triplet"}
        Sparse storage of every matrix: compressed column (``nz = -1``), compressed row
        (``nz = -2``) or triplet (``nz`` = the entry count); the values read back are the same.
    form : {"auto", "local", "global"}
        ``"auto"``: ``/fclib_local`` always, ``/fclib_global`` too when the problem has
        ``M, H, f, w``; ``"local"``: only ``/fclib_local``; ``"global"``: only ``/fclib_global``
        (reading it recomputes ``W`` and ``q`` from ``M, H, f, w``).

    Returns
    -------
    Path
        The destination.

    Raises
    ------
    OptionError
        For an unknown ``storage`` or ``form``.
    FormatError
        If ``problem`` is not a ContactProblem, ``form="global"`` is asked of a problem without a
        global form, a size does not fit FCLIB's int32 indices, or the folder does not exist.

    Notes
    -----
    Title, description and math_info come from ``problem.info`` (strings); solutions, guesses,
    matrix info and attributes are not written. A frictionless problem (``m = 1``) is written as
    spacedim 2 with ``mu = 0`` and zero tangential parts (module docstring).
    """
    from ..contact.problem import ContactProblem

    if storage not in STORAGES:
        raise OptionError(f"write_fclib: unknown storage {storage!r}; expected one of {sorted(STORAGES)}")
    if form not in FORMS:
        raise OptionError(f"write_fclib: unknown form {form!r}; expected one of {list(FORMS)}")
    if not isinstance(problem, ContactProblem):
        raise FormatError(f"write_fclib: FCLIB files hold a per-step contact problem (ContactProblem), "
                          f"got a {type(problem).__name__}")
    has_global = all(x is not None for x in (problem.M, problem.H, problem.f, problem.w))
    if form == "global" and not has_global:
        raise FormatError("write_fclib: form='global' needs the global form (M, H, f, w); this problem "
                          "has only the local form; use form='local' or 'auto'")
    write_local = form in ("auto", "local")
    write_global = form == "global" or (form == "auto" and has_global)
    frictionless = problem.m == 1
    spacedim = 2 if frictionless else problem.m
    mu = np.zeros(problem.n_contacts) if frictionless else problem.mu

    h5py = _h5py()
    with atomic_path(path, suffix=".hdf5") as tmp:
        with h5py.File(tmp, "w") as fh:
            if write_local:
                g = fh.create_group("fclib_local")
                W, q = (_spread(problem.W, True, True), _spread_vector(problem.q)) if frictionless else (problem.W, problem.q)
                _int(g, "spacedim", spacedim)
                _write_matrix(g, "W", W, storage)
                vec = g.create_group("vectors")
                vec.create_dataset("q", data=np.asarray(q, dtype=np.float64))
                vec.create_dataset("mu", data=np.asarray(mu, dtype=np.float64))
                _write_info(g, problem.info)
                if frictionless:
                    g.attrs[FRICTIONLESS_ATTR] = np.int32(1)
            if write_global:
                assert problem.M is not None and problem.H is not None and problem.f is not None and problem.w is not None
                g = fh.create_group("fclib_global")
                H, w = (_spread(problem.H, False, True), _spread_vector(problem.w)) if frictionless else (problem.H, problem.w)
                _int(g, "spacedim", spacedim)
                _write_matrix(g, "M", problem.M, storage)
                _write_matrix(g, "H", H, storage)
                vec = g.create_group("vectors")
                vec.create_dataset("f", data=np.asarray(problem.f, dtype=np.float64))
                vec.create_dataset("w", data=np.asarray(w, dtype=np.float64))
                vec.create_dataset("mu", data=np.asarray(mu, dtype=np.float64))
                _write_info(g, problem.info)
                if frictionless:
                    g.attrs[FRICTIONLESS_ATTR] = np.int32(1)
        with open(tmp, "rb") as fsync_fh:
            os.fsync(fsync_fh.fileno())
    return Path(path)
