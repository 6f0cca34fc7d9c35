"""FCLIB HDF5 files: the real Siconos/LMGC90 problems in tests/data/fclib, round trips in every storage,
exact solutions through files, frictionless problems, and the errors of broken files."""

from __future__ import annotations

from pathlib import Path

import h5py
import numpy as np
import pytest
import scipy.sparse as sp

import contactopt as co
from contactopt import FormatError, OptionError
from contactopt.contact import ContactProblem
from contactopt.io import sniff
from contactopt.io.fclib import FRICTIONLESS_ATTR, read_fclib, write_fclib

DATA = Path(__file__).parent / "data" / "fclib"
LOCAL_FILES = {"fclib_local_problem_test.hdf5": 48, "LMGC_100_PR_PerioBox-i00361-60-03000.hdf5": 60}
GLOBAL_FILES = {"CubeH8.hdf5": 1, "LMGC_GlobalFrictionContactProblem00046.hdf5": 9}
STORAGES = ("csc", "csr", "triplet")


def raw_matrix(g: h5py.Group) -> np.ndarray:
    """A dense copy of an FCLIB matrix group, decoded here independently of the reader."""
    m, n, nz = int(g["m"][0]), int(g["n"][0]), int(g["nz"][0])
    p, i, x = g["p"][()], g["i"][()], g["x"][()]
    A = np.zeros((m, n))
    if nz >= 0:
        np.add.at(A, (i[:nz], p[:nz]), x[:nz])
    else:
        major = n if nz == -1 else m
        for k in range(major):
            for e in range(p[k], p[k + 1]):
                if nz == -1:
                    A[i[e], k] += x[e]
                else:
                    A[k, i[e]] += x[e]
    return A


def same(A, B) -> bool:
    if A is None or B is None:
        return A is None and B is None
    A, B = sp.csr_matrix(A), sp.csr_matrix(B)
    return A.shape == B.shape and bool(np.array_equal(A.toarray(), B.toarray()))


def assert_identical(a: ContactProblem, b: ContactProblem) -> None:
    assert a.m == b.m and a.n == b.n
    assert same(a.W, b.W)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.mu, b.mu)
    assert same(a.M, b.M) and same(a.H, b.H)
    for x, y in ((a.f, b.f), (a.w, b.w)):
        assert (x is None and y is None) or np.array_equal(x, y)


# ---------------------------------------------------------------------------------------------- real files
@pytest.mark.parametrize("name, n_contacts", LOCAL_FILES.items())
def test_real_local_files(name, n_contacts):
    path = DATA / name
    p = read_fclib(path)
    assert p.m == 3 and p.n_contacts == n_contacts and p.W.shape == (3 * n_contacts,) * 2
    assert p.H is None and p.M is None
    with h5py.File(path, "r") as fh:
        g = fh["fclib_local"]
        assert np.array_equal(p.W.toarray(), raw_matrix(g["W"]))
        assert np.array_equal(p.q, g["vectors/q"][()]) and np.array_equal(p.mu, g["vectors/mu"][()])
        title = g["info/title"][()].decode()
    scale = abs(p.W).max()
    assert abs(p.W - p.W.T).max() <= 1e-12 * scale
    assert np.all(p.mu > 0)
    assert p.info["title"] == title and p.info["source"] == str(path)


def test_stored_solutions_are_zeros_not_references():
    p = read_fclib(DATA / "fclib_local_problem_test.hdf5")
    assert p.info["title"] == "Boxes Stack"
    sol = p.info["solution"]
    assert sol["r"].shape == (144,) and sol["u"].shape == (144,)
    assert p.info["solution_r_is_zero"] is True and not np.any(sol["r"])
    # not a reference: its error is far from zero, recomputed from r
    assert p.info["solution_error"]["siconos"] > 0.5
    assert p.info["solution_error"]["siconos"] == pytest.approx(p.error(sol["r"]))
    assert len(p.info["guesses"]) == 1 and p.info["guesses"][0]["r"].shape == (144,)


@pytest.mark.parametrize("name, n_contacts", GLOBAL_FILES.items())
def test_real_global_files(name, n_contacts):
    path = DATA / name
    p = read_fclib(path)
    assert p.m == 3 and p.n_contacts == n_contacts
    assert p.M is not None and p.H is not None and p.f is not None and p.w is not None
    with h5py.File(path, "r") as fh:
        g = fh["fclib_global"]
        M, H = raw_matrix(g["M"]), raw_matrix(g["H"])
        f, w = g["vectors/f"][()], g["vectors/w"][()]
        # LMGC90 stores the upper triangle of the symmetric M: FCLIB's M is symmetric, so it is mirrored
        assert not np.any(np.tril(M, -1)) and np.any(np.triu(M, 1))
        M = M + np.triu(M, 1).T
        assert p.info["symmetric_from_triangle"] == {"M": "upper"}
        assert np.array_equal(p.M.toarray(), M) and np.array_equal(p.H.toarray(), H)
        assert np.array_equal(p.f, f) and np.array_equal(p.w, w)
        assert np.array_equal(p.mu, g["vectors/mu"][()])
    assert p.H.shape == (M.shape[0], 3 * n_contacts)
    W = H.T @ np.linalg.solve(M, H)
    q = H.T @ np.linalg.solve(M, f) + w
    assert np.allclose(p.W.toarray(), W, rtol=1e-9, atol=1e-9 * abs(W).max())
    assert np.allclose(p.q, q, rtol=1e-9, atol=1e-9 * abs(q).max())
    assert abs(p.W - p.W.T).max() <= 1e-12 * abs(p.W).max()


def test_info_strings_that_are_not_utf8():
    p = read_fclib(DATA / "CubeH8.hdf5")
    assert p.info["title"] == "LMGC dump in hdf5" and p.info["math_info"] == "unknown"
    assert p.info["description"].startswith("\ufffdRewriting in hdf5")


def test_rolling_friction_is_refused_in_one_line():
    path = DATA / "Chute-ndof-768-nc-4-3.hdf5"
    with pytest.raises(FormatError, match="fclib_global_rolling: rolling friction is not supported") as exc:
        read_fclib(path)
    assert str(path) in str(exc.value) and "\n" not in str(exc.value)


# ---------------------------------------------------------------------------------------------- round trips
@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize("name", [*LOCAL_FILES, *GLOBAL_FILES])
def test_round_trip_is_identical(tmp_path, name, storage):
    a = read_fclib(DATA / name)
    out = write_fclib(a, tmp_path / "copy.hdf5", storage=storage)
    with h5py.File(out, "r") as fh:
        assert sorted(k for k in fh) == (["fclib_global", "fclib_local"] if a.H is not None else ["fclib_local"])
        nz = int(fh["fclib_local/W/nz"][0])
        assert nz == {"csc": -1, "csr": -2, "triplet": a.W.nnz}[storage]
        assert fh["fclib_local/W/i"].dtype == np.int32 and fh["fclib_local/W/p"].dtype == np.int32
        assert fh["fclib_local/info/title"].id.get_type().get_strpad() == h5py.h5t.STR_NULLTERM
    b = read_fclib(out)
    assert_identical(a, b)
    for key in ("title", "description", "math_info"):
        assert b.info[key] == a.info[key]
    if a.H is not None:  # global only: W and q recomputed from M, H, f, w, again the same
        c = read_fclib(write_fclib(a, tmp_path / "global.hdf5", storage=storage, form="global"))
        assert_identical(a, c)
        d = read_fclib(write_fclib(a, tmp_path / "local.hdf5", storage=storage, form="local"))
        assert d.H is None and same(d.W, a.W) and np.array_equal(d.q, a.q)


def known_problem(global_form: bool) -> tuple[ContactProblem, np.ndarray]:
    """A 3D problem whose exact solution r* is known: a sticking, a sliding and a separating contact."""
    mu = np.array([0.5, 0.5, 0.3])
    r_star = np.array([1.0, 0.1, -0.2,  1.0, -0.3, -0.4,  0.0, 0.0, 0.0])
    # sliding: r_t on the cone edge, u_t = 2 (0.3, 0.4) opposite to it, u_n = 0; separating: u_n > 0
    u_star = np.array([0.0, 0.0, 0.0,  0.0, 0.6, 0.8,  0.7, 0.1, -0.3])
    rng = np.random.default_rng(3)
    if global_form:
        M = sp.diags(rng.uniform(1.0, 2.0, 12)) + sp.diags(np.full(11, 0.1), 1) + sp.diags(np.full(11, 0.1), -1)
        H = sp.random(12, 9, density=0.5, random_state=4, format="csr") + sp.eye(12, 9)
        f = rng.standard_normal(12)
        base = ContactProblem.from_global(M, H, f, np.zeros(9), mu, 3)
        w = u_star - (base.W @ r_star + base.q)
        return ContactProblem.from_global(M, H, f, w, mu, 3), r_star
    B = rng.standard_normal((9, 9))
    W = sp.csr_matrix(B @ B.T + 9 * np.eye(9))
    return ContactProblem(W=W, q=u_star - W @ r_star, mu=mu, m=3), r_star


@pytest.mark.parametrize("storage", STORAGES)
@pytest.mark.parametrize("global_form", [False, True])
def test_exact_solution_survives_a_round_trip(tmp_path, storage, global_form):
    a, r_star = known_problem(global_form)
    assert a.error(r_star) < 1e-14
    b = read_fclib(write_fclib(a, tmp_path / "known.hdf5", storage=storage))
    assert_identical(a, b)
    for scaling in ("siconos", "fclib"):
        assert b.error(r_star, scaling) < 1e-14
    wrong = r_star.copy()
    wrong[4] += 0.05  # off the cone: the measure sees it
    assert b.error(wrong) > 1e-3


def frictionless_problem() -> tuple[ContactProblem, np.ndarray]:
    rng = np.random.default_rng(5)
    M = sp.diags(rng.uniform(1.0, 2.0, 6))
    H = sp.csr_matrix(rng.standard_normal((6, 3)))
    f = rng.standard_normal(6)
    base = ContactProblem.from_global(M, H, f, np.zeros(3), 0.0, 1)
    r_star, u_star = np.array([1.0, 0.0, 0.5]), np.array([0.0, 2.0, 0.0])
    w = u_star - (base.W @ r_star + base.q)
    return ContactProblem.from_global(M, H, f, w, 0.0, 1), r_star


@pytest.mark.parametrize("storage", STORAGES)
def test_frictionless_problems_round_trip_through_spacedim_2(tmp_path, storage):
    a, r_star = frictionless_problem()
    assert a.error(r_star) < 1e-14
    path = write_fclib(a, tmp_path / "lcp.hdf5", storage=storage)
    b = read_fclib(path)
    assert_identical(a, b)
    assert b.m == 1 and b.error(r_star) < 1e-14
    c = read_fclib(write_fclib(a, tmp_path / "lcp_global.hdf5", storage=storage, form="global"))
    assert_identical(a, c)  # W, q recomputed from the collapsed H and w
    # the file itself is a valid 2D FCLIB problem with mu = 0 and zero tangential parts
    with h5py.File(path, "r+") as fh:
        g = fh["fclib_local"]
        assert int(g["spacedim"][0]) == 2 and not np.any(g["vectors/mu"][()])
        W2 = raw_matrix(g["W"])
        assert W2.shape == (6, 6) and not np.any(W2[1::2]) and not np.any(W2[:, 1::2])
        assert not np.any(raw_matrix(fh["fclib_global/H"])[:, 1::2])
        del g.attrs[FRICTIONLESS_ATTR]
        del fh["fclib_global"].attrs[FRICTIONLESS_ATTR]
    as_2d = read_fclib(path)  # what any other FCLIB reader sees: the same problem
    assert as_2d.m == 2 and as_2d.n_contacts == 3 and not np.any(as_2d.mu)
    r2 = np.zeros(6)
    r2[0::2] = r_star
    # mu = 0: the cone is the ray r_t = 0, r_n >= 0, its dual u_n >= 0 (u_t free); natural map by hand
    R, U = r2.reshape(3, 2), as_2d.velocity(r2).reshape(3, 2)
    F = R - np.column_stack([np.maximum(R[:, 0] - U[:, 0], 0.0), np.zeros(3)])
    assert np.abs(F).max() < 1e-14
    R[1, 1] = 0.1  # a tangential reaction is not allowed
    assert np.abs(R - np.column_stack([np.maximum(R[:, 0] - U[:, 0], 0.0), np.zeros(3)])).max() > 0.05


def test_frictionless_marker_with_tangential_entries_is_refused(tmp_path):
    a, _ = frictionless_problem()
    path = write_fclib(a, tmp_path / "lcp.hdf5", form="local")
    with h5py.File(path, "r+") as fh:
        fh["fclib_local/vectors/q"][1] = 1.0
    with pytest.raises(FormatError, match=f"/fclib_local: attribute {FRICTIONLESS_ATTR}"):
        read_fclib(path)


def test_front_door_read_and_write(tmp_path):
    a, _ = known_problem(False)
    out = co.write(a, tmp_path / "x.hdf5", storage="triplet")
    assert sniff(out) == "fclib"
    b = co.read(out)
    assert isinstance(b, ContactProblem)
    assert_identical(a, b)
    assert co.read_fclib is read_fclib and co.write_fclib is write_fclib
    with pytest.raises(FormatError, match="written as FCLIB"):
        co.write(a, tmp_path / "x.npz")
    with pytest.raises(FormatError, match="cannot hold a ContactNetwork"):
        co.write(co.library.disk_in_corner(), tmp_path / "y.hdf5")


def test_writer_options_and_atomicity(tmp_path):
    a, _ = known_problem(False)
    with pytest.raises(OptionError, match="unknown storage 'dense'"):
        write_fclib(a, tmp_path / "x.hdf5", storage="dense")
    with pytest.raises(OptionError, match="unknown form"):
        write_fclib(a, tmp_path / "x.hdf5", form="both")
    with pytest.raises(FormatError, match="needs the global form"):
        write_fclib(a, tmp_path / "x.hdf5", form="global")
    with pytest.raises(FormatError, match="does not exist"):
        write_fclib(a, tmp_path / "missing" / "x.hdf5")
    # a failed write leaves the old file and no temporary behind
    good = write_fclib(a, tmp_path / "x.hdf5")
    before = good.read_bytes()
    bad = ContactProblem(W=a.W, q=a.q, mu=a.mu, m=3, info={"title": "x"})
    bad.q = np.array(["not", "numbers"], dtype=object)  # type: ignore[assignment]
    with pytest.raises(Exception):  # noqa: B017 - any error: the point is what is left on disk
        write_fclib(bad, good)
    assert good.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["x.hdf5"]


# ---------------------------------------------------------------------------------------------- raw files
def write_raw_local(path: Path, W: dict, q, mu, spacedim: int = 3) -> None:
    with h5py.File(path, "w") as fh:
        g = fh.create_group("fclib_local")
        g["spacedim"] = np.array([spacedim], dtype=np.int32)
        mg = g.create_group("W")
        for key, value in W.items():
            mg[key] = np.asarray(value, dtype=np.float64 if key == "x" else np.int32)
        g["vectors/q"] = np.asarray(q, dtype=float)
        g["vectors/mu"] = np.asarray(mu, dtype=float)


def test_triplet_duplicates_are_summed_and_compressed_tails_ignored(tmp_path):
    dense = np.array([[2.0, 0.0, 1.0], [0.0, 3.0, 0.0], [1.0, 0.0, 4.0]])
    # triplet: i rows, p columns; the (0, 0) entry given twice
    path = tmp_path / "t.hdf5"
    write_raw_local(path, {"m": [3], "n": [3], "nz": [6], "nzmax": [8], "i": [0, 0, 1, 2, 2, 0],
                           "p": [0, 2, 1, 0, 2, 0], "x": [1.5, 1.0, 3.0, 1.0, 4.0, 0.5]}, [0.0] * 3, [0.0], 3)
    assert np.array_equal(read_fclib(path).W.toarray(), dense)
    # compressed column with nzmax > nnz: the tail of i and x (garbage, even NaN) is not data
    path = tmp_path / "c.hdf5"
    write_raw_local(path, {"m": [3], "n": [3], "nz": [-1], "nzmax": [7], "p": [0, 2, 3, 5],
                           "i": [0, 2, 1, 0, 2, 99, 99], "x": [2.0, 1.0, 3.0, 1.0, 4.0, np.nan, np.nan]},
                    [0.0] * 3, [0.0], 3)
    assert np.array_equal(read_fclib(path).W.toarray(), dense)


def test_a_matrix_stored_as_one_triangle_is_mirrored(tmp_path):
    full = np.array([[4.0, 1.0, 0.5], [1.0, 3.0, 0.0], [0.5, 0.0, 2.0]])
    rows, cols = np.nonzero(np.triu(full))
    path = tmp_path / "tri.hdf5"
    write_raw_local(path, {"m": [3], "n": [3], "nz": [rows.size], "nzmax": [rows.size], "i": rows, "p": cols,
                           "x": np.triu(full)[rows, cols]}, [0.0] * 3, [0.3], 3)
    p = read_fclib(path)
    assert np.array_equal(p.W.toarray(), full) and p.info["symmetric_from_triangle"] == {"W": "upper"}
    # a genuinely full matrix is left alone, even when not symmetric
    rows, cols = np.nonzero(full + np.eye(3, k=1))
    write_raw_local(path, {"m": [3], "n": [3], "nz": [rows.size], "nzmax": [rows.size], "i": rows, "p": cols,
                           "x": (full + 0.25 * np.eye(3, k=1))[rows, cols]}, [0.0] * 3, [0.3], 3)
    p = read_fclib(path)
    assert np.array_equal(p.W.toarray(), full + 0.25 * np.eye(3, k=1)) and "symmetric_from_triangle" not in p.info


def _valid_file(tmp_path: Path, storage: str = "csc", global_form: bool = True) -> Path:
    a, r_star = known_problem(global_form)
    a.info["title"] = "known"
    path = write_fclib(a, tmp_path / "ok.hdf5", storage=storage)
    with h5py.File(path, "r+") as fh:
        s = fh.create_group("solution")
        s["r"], s["u"] = r_star, a.velocity(r_star)
    return path


def _set(name, value, dtype=None):
    def edit(fh):
        del fh[name]
        fh[name] = np.asarray(value, dtype=dtype)
    return edit


def _delete(name):
    def edit(fh):
        del fh[name]
    return edit


def _nan_at(name, k):
    def edit(fh):
        fh[name][k] = np.nan
    return edit


BROKEN = [
    (_delete("fclib_local/vectors/q"), "csc", "/fclib_local/vectors/q: missing dataset"),
    (_delete("fclib_local/W"), "csc", "/fclib_local/W: missing group"),
    (_delete("fclib_local/W/x"), "csr", "/fclib_local/W/x: missing dataset"),
    (_delete("fclib_local/spacedim"), "csc", "/fclib_local/spacedim: missing dataset"),
    (_delete("fclib_global/vectors/w"), "csc", "/fclib_global/vectors/w: missing dataset"),
    (_set("fclib_local/vectors/q", np.zeros(8)), "csc", "/fclib_local/vectors/q: has 8 entries, expected 9"),
    (_set("fclib_local/vectors/mu", np.zeros(2)), "csc", "/fclib_local/vectors/mu: has 2 entries, expected 3"),
    (_set("fclib_global/vectors/f", np.zeros(11)), "csc", "/fclib_global/vectors/f: has 11 entries, expected 12"),
    (_set("fclib_local/W/p", np.zeros(4), np.int32), "csc", "/fclib_local/W/p: has 4 entries, expected 10"),
    (_nan_at("fclib_local/vectors/q", 4), "csc", "/fclib_local/vectors/q: entry 4 is nan"),
    (_nan_at("fclib_local/W/x", 0), "triplet", "/fclib_local/W/x: entry 0 is nan"),
    (_nan_at("fclib_global/M/x", 2), "csr", "/fclib_global/M/x: entry 2 is nan"),
    (_nan_at("solution/r", 1), "csc", "/solution/r: entry 1 is nan"),
    (_set("solution/r", np.zeros(5)), "csc", "/solution/r: has 5 entries, expected 9"),
    (_set("fclib_local/W/i", np.full(81, 9), np.int32), "triplet", r"/fclib_local/W/i: row index 9 at entry 0 is out of range \[0, 9\)"),
    (_set("fclib_local/W/i", np.full(81, -1), np.int32), "csc", r"/fclib_local/W/i: row index -1 at entry 0 is out of range"),
    (_set("fclib_global/H/i", np.full(200, 40), np.int32), "csr", r"/fclib_global/H/i: column index 40 at entry 0 is out of range \[0, 9\)"),
    (_set("fclib_local/W/nz", [-3], np.int32), "csc", "/fclib_local/W/nz: nz = -3"),
    (_set("fclib_local/W/m", [1.5]), "csc", "/fclib_local/W/m: expected integers"),
    (_set("fclib_local/spacedim", [4], np.int32), "csc", "/fclib_local/spacedim: spacedim is 4, expected 2 or 3"),
    (_set("fclib_global/spacedim", [2], np.int32), "csc", "/fclib_global/spacedim: spacedim 2 differs"),
    (_set("fclib_global/vectors/mu", [0.5, 0.5, 0.4]), "csc", "/fclib_global/vectors/mu: differs from /fclib_local"),
]


@pytest.mark.parametrize("edit, storage, match", BROKEN)
def test_broken_files_name_the_dataset(tmp_path, edit, storage, match):
    path = _valid_file(tmp_path, storage)
    read_fclib(path)  # valid before the edit
    with h5py.File(path, "r+") as fh:
        edit(fh)
    with pytest.raises(FormatError, match=match) as exc:
        read_fclib(path)
    assert str(path) in str(exc.value) and "\n" not in str(exc.value)


def test_global_only_broken_files(tmp_path):
    a, _ = known_problem(True)
    path = write_fclib(a, tmp_path / "g.hdf5", form="global")
    with h5py.File(path, "r+") as fh:
        del fh["fclib_global/H"]
        fh["fclib_global/H/m"] = np.array([11], dtype=np.int32)
    with pytest.raises(FormatError, match="/fclib_global/H/n: missing dataset"):
        read_fclib(path)
    path = write_fclib(a, tmp_path / "g.hdf5", form="global", storage="triplet")
    with h5py.File(path, "r+") as fh:
        fh["fclib_global/M/x"][...] = 0.0  # a singular mass matrix
    with pytest.raises(FormatError, match="/fclib_global/M: not a valid problem"):
        read_fclib(path)


def test_files_that_are_not_fclib(tmp_path):
    text = tmp_path / "notes.hdf5"
    text.write_text("not an HDF5 file\n")
    with pytest.raises(FormatError, match="not an HDF5 file"):
        read_fclib(text)
    with pytest.raises(FormatError, match="not an HDF5 file"):
        co.read(text)
    other = tmp_path / "other.h5"
    with h5py.File(other, "w") as fh:
        fh["data"] = np.zeros(3)
    with pytest.raises(FormatError, match=r"no /fclib_local or /fclib_global group \(found \['data'\]\)"):
        read_fclib(other)
    rolling = tmp_path / "rolling.hdf5"
    with h5py.File(rolling, "w") as fh:
        fh["fclib_global_rolling/spacedim"] = np.array([5], dtype=np.int32)
    with pytest.raises(FormatError, match="rolling friction is not supported"):
        read_fclib(rolling)
    with pytest.raises(FormatError, match="no such file"):
        read_fclib(tmp_path / "absent.hdf5")
    mixed = write_fclib(known_problem(True)[0], tmp_path / "mixed.hdf5")
    with h5py.File(mixed, "r+") as fh:
        fh.create_group("fclib_global/G")
    with pytest.raises(FormatError, match="/fclib_global/G: mixed problems with equality constraints"):
        read_fclib(mixed)


def test_convert_changes_the_storage_and_refuses_other_targets(tmp_path, capsys):
    import json

    from contactopt.cli import main

    src = DATA / "LMGC_100_PR_PerioBox-i00361-60-03000.hdf5"
    out = tmp_path / "triplet.hdf5"
    assert main(["convert", str(src), str(out), "--storage", "triplet", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    a, b = read_fclib(src), read_fclib(out)
    assert rep["storage"] == "triplet" and rep["problem"]["n_contacts"] == a.n_contacts
    assert (a.W != b.W).nnz == 0 and np.array_equal(a.q, b.q) and np.array_equal(a.mu, b.mu)
    with h5py.File(out, "r") as fh:
        assert int(np.asarray(fh["fclib_local/W/nz"]).ravel()[0]) >= 0  # triplet storage: nz >= 0
    assert main(["convert", str(src), str(tmp_path / "x.npz")]) == 2
    assert "converts to FCLIB" in capsys.readouterr().err
