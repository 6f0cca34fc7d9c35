"""The streaming dump reader (contactopt.io._dump): snapshots, line numbers in errors, memory."""

from __future__ import annotations

import tracemalloc
from pathlib import Path

import numpy as np
import pytest

import contactopt as co
from contactopt.assembly import _contact_resultants, body_residuals, dof_map, equilibrium_matrix, load_vector
from contactopt.errors import FormatError
from contactopt.io import _dump
from contactopt.io._dump import read_dump
from contactopt.library import fcc_network, fig8_network

DATA = Path(__file__).parent / "data"
HEADER_LINES = 9


def snapshot(step: int, rows: list[str], columns: str = "a b c", box: str = "pp ff pp") -> str:
    return (f"ITEM: TIMESTEP\n{step}\nITEM: NUMBER OF ENTRIES\n{len(rows)}\nITEM: BOX BOUNDS {box}\n"
            f"0 1\n-1 2.5\n0 3\nITEM: ENTRIES {columns}\n" + "".join(r + "\n" for r in rows))


def rows_of(values: np.ndarray) -> list[str]:
    return [" ".join(repr(float(v)) for v in row) for row in values]


@pytest.fixture(params=[64, _dump.BLOCK], ids=["small-blocks", "default-blocks"])
def block(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> int:
    """Run with blocks of 64 bytes too, so that rows, snapshots and errors fall across block boundaries."""
    monkeypatch.setattr(_dump, "BLOCK", request.param)
    return int(request.param)


def test_multi_snapshot_picks_the_right_rows_and_lines(tmp_path: Path, block: int) -> None:
    rng = np.random.default_rng(3)
    sizes, steps = [4, 7, 5], [0, 500, 1000]
    values = [rng.normal(size=(n, 3)) for n in sizes]
    path = tmp_path / "c.dump"
    path.write_text("".join(snapshot(s, rows_of(v)) for s, v in zip(steps, values)))
    start = 0
    for s, v in zip(steps, values):
        snap = read_dump(path, s)
        assert snap.timestep == s and snap.timesteps == steps and snap.kind == "ENTRIES"
        assert np.array_equal(snap.data, v)
        assert snap.first_line == start + HEADER_LINES + 1
        lines = path.read_text().splitlines()
        assert [float(x) for x in lines[snap.line_of(len(v) - 1) - 1].split()] == v[-1].tolist()
        assert np.array_equal(snap.column("b"), v[:, 1])
        assert snap.boundary == ("pp", "ff", "pp") and snap.periodic.tolist() == [True, False, True]
        assert snap.lo.tolist() == [0, -1, 0] and snap.hi.tolist() == [1, 2.5, 3]
        start += HEADER_LINES + len(v)
    assert read_dump(path).timestep == 1000


def test_line_ends_and_blank_tail(tmp_path: Path, block: int) -> None:
    values = np.arange(12.0).reshape(4, 3) / 7
    text = snapshot(1, rows_of(values))
    crlf, tail = tmp_path / "crlf.dump", tmp_path / "tail.dump"
    crlf.write_bytes(text.replace("\n", "\r\n").encode())
    tail.write_text(text.rstrip("\n") + "   \n\n \t\n\u00a0\n")
    for p in (crlf, tail):
        snap = read_dump(p)
        assert np.array_equal(snap.data, values) and snap.first_line == 10


def test_python_float_spellings_are_accepted(tmp_path: Path, block: int) -> None:
    """What the whole-list float conversion accepted (underscores, non-ASCII digits) is still read."""
    path = tmp_path / "c.dump"
    path.write_text(snapshot(1, ["1_000 2 3", "4 \u0665 6", "7 8 9"]), encoding="utf-8")
    assert read_dump(path).data.tolist() == [[1000, 2, 3], [4, 5, 6], [7, 8, 9]]


def write_rows(tmp_path: Path, rows: list[str], n: int | None = None, more: str = "") -> Path:
    text = snapshot(7, rows)
    if n is not None:
        text = text.replace(f"NUMBER OF ENTRIES\n{len(rows)}\n", f"NUMBER OF ENTRIES\n{n}\n")
    path = tmp_path / "c.dump"
    path.write_text(text + more)
    return path


GOOD = [f"{k}.5 {k + 1} {k + 2}e-3" for k in range(40)]


def with_row(k: int, row: str) -> list[str]:
    rows = list(GOOD)
    rows[k] = row
    return rows


@pytest.mark.parametrize("rows,n,more,message", [
    (GOOD[:30], 40, "", r"timestep 7 declares 40 rows \(line 4\) but the file ends after 30 rows \(line 39\); "
                        r"truncated file\?"),
    (GOOD[:30], 40, snapshot(8, GOOD[:2]), r"timestep 7 declares 40 rows \(line 4\) but the file has the next "
                                           r"snapshot after 30 rows \(line 39\)"),
    (GOOD[:30], 0, "", r"declares 0 rows \(line 4\) but the file ends after 30 rows \(line 39\)"),
    (with_row(25, "1 2"), None, "", r"c\.dump: line 35: 2 fields, expected 3 \(columns a b c\)$"),
    (with_row(25, ""), None, "", r"c\.dump: line 35: 0 fields, expected 3"),
    (with_row(31, "1 2 3 4"), None, "", r"c\.dump: line 41: 4 fields, expected 3"),
    (with_row(39, "1-2 3"), None, "", r"c\.dump: line 49: 2 fields, expected 3"),
    (with_row(33, "1 abc 3"), None, "", r"c\.dump: line 43, column 'b': 'abc' is not a number$"),
    (with_row(12, "1 2 nan(7)"), None, "", r"c\.dump: line 22, column 'c': 'nan\(7\)' is not a number$"),
    (with_row(20, "1-2 3 4"), None, "", r"c\.dump: line 30, column 'a': '1-2' is not a number$"),
    (with_row(37, "1 2 NaN"), None, "", r"c\.dump: line 47, column 'c': value 'NaN'; expected a finite number "
                                        r"\(1 non-finite value\(s\) in the snapshot\)"),
    (with_row(36, "-inf 2 1e999")[:38] + ["1 nan 3"] + GOOD[38:], None, "",
     r"c\.dump: line 46, column 'a': value '-inf'; expected a finite number \(3 non-finite value\(s\)"),
])
def test_row_errors_name_the_line(tmp_path: Path, block: int, rows: list[str], n: int | None, more: str,
                                  message: str) -> None:
    with pytest.raises(FormatError, match=message):
        read_dump(write_rows(tmp_path, rows, n, more), 7)


def test_field_count_is_checked_before_numbers(tmp_path: Path, block: int) -> None:
    """A bad field count anywhere wins over an earlier non-number (all rows are counted first)."""
    rows = with_row(3, "1 x 3")
    rows[35] = "1 2"
    with pytest.raises(FormatError, match=r"line 45: 2 fields, expected 3"):
        read_dump(write_rows(tmp_path, rows))
    rows[35] = GOOD[35]
    rows[30] = "1 2 inf"
    with pytest.raises(FormatError, match=r"line 13, column 'b': 'x' is not a number"):
        read_dump(write_rows(tmp_path, rows))


@pytest.mark.parametrize("text,message", [
    (snapshot(1, GOOD[:2], box="pp pp pp xy xz yz"), r"line 5: triclinic or malformed box"),
    (snapshot(1, GOOD[:2])[:40], r"line 4: file ends where the number of rows was expected \(truncated file\?\)"),
    (snapshot(1, GOOD[:2]).split("ITEM: BOX")[0], r"line 5: file ends where 'ITEM: BOX BOUNDS' was expected"),
    ("ITEM: TIMESTEP\n1\nITEM: NUMBER OF ENTRIES\n2\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n",
     r"line 8: file ends inside the box bounds"),
    (snapshot(1, GOOD[:2]).replace("-1 2.5", "-1 x"), r"line 7: expected two box bounds \(lo hi\), got '-1 x'"),
    (snapshot(1, GOOD[:2], columns="a b a"), r"line 9: column 'a' appears twice in the header"),
    (snapshot(1, GOOD[:2]) + "ITEM: TIMESTEP\nlate\n", r"line 13: expected the timestep \(an integer\), got 'late'"),
    ("x\n" + snapshot(1, GOOD[:2]), r"line 1: expected 'ITEM: TIMESTEP'; not a LAMMPS/LIGGGHTS text dump"),
    ("", r"line 1: expected 'ITEM: TIMESTEP'"),
])
def test_header_errors_name_the_line(tmp_path: Path, block: int, text: str, message: str) -> None:
    path = tmp_path / "c.dump"
    path.write_text(text)
    with pytest.raises(FormatError, match=r"c\.dump: " + message):
        read_dump(path)


def test_file_errors(tmp_path: Path, block: int) -> None:
    path = tmp_path / "c.dump"
    path.write_text(snapshot(100, GOOD[:3]) + snapshot(200, GOOD[:1]))
    with pytest.raises(FormatError, match=r"timestep 7 is not in the file; it holds timesteps \[100, 200\]"):
        read_dump(path, 7)
    binary = tmp_path / "b.dump"
    binary.write_bytes(snapshot(1, GOOD).encode() + b"\xff\xfe\x00\x01" * 50)
    with pytest.raises(FormatError, match=r"b\.dump: not a text file; expected a LAMMPS/LIGGGHTS dump"):
        read_dump(binary)
    with pytest.raises(FormatError, match=r"missing\.dump: no such file"):
        read_dump(tmp_path / "missing.dump")


# ----------------------------------------------------------- large dump
@pytest.fixture(scope="module")
def written(tmp_path_factory: pytest.TempPathFactory) -> tuple[co.ContactNetwork, Path]:
    """An FCC network of about 2e5 particle contacts with random forces, written as a LAMMPS dump pair."""
    net = fcc_network(36, 36, 30)
    net = net.subset_contacts(~net.is_wall_contact)
    rng = np.random.default_rng(0)
    net = net.with_forces(np.column_stack([rng.uniform(0.5, 1.5, net.n_contacts),
                                           rng.uniform(-0.2, 0.2, (net.n_contacts, 2))]))
    folder = tmp_path_factory.mktemp("fcc_dump")
    co.write(net, folder, format="lammps")
    return net, folder


def test_large_dump_reads_back_equal(written: tuple[co.ContactNetwork, Path]) -> None:
    net, folder = written
    assert net.n_contacts > 1.9e5
    back = co.read(folder)
    assert isinstance(back, co.ContactNetwork) and back.forces is not None and net.forces is not None
    assert np.array_equal(back.positions, net.positions) and np.array_equal(back.radii, net.radii)
    assert np.array_equal(back.masses, net.masses) and np.array_equal(back.pairs, net.pairs)
    assert np.allclose(back.forces, net.forces, rtol=0, atol=1e-12 * np.abs(net.forces).max())
    assert np.allclose(back.gaps, net.gaps, rtol=0, atol=1e-15)
    again = back.replace()  # the full validation gives the same network
    for name in ("pairs", "normals", "points", "gaps", "shifts", "forces", "loads", "mu"):
        assert np.array_equal(getattr(again, name), getattr(back, name)), name


def test_large_dump_memory_is_bounded(written: tuple[co.ContactNetwork, Path]) -> None:
    net, folder = written
    local = folder / "contacts.dump"
    size = local.stat().st_size
    tracemalloc.start()
    try:
        snap = read_dump(local)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert snap.data.shape == (net.n_contacts, 7)
    assert peak < 3 * size, f"peak traced memory {peak / size:.2f} x the file size ({peak} of {size} bytes)"


# ------------------------------------------------- matrix-free residuals
@pytest.mark.parametrize("case", ["lammps_3d", "lammps_2d", "fcc_walls", "fig8_walls"])
def test_body_residuals_equal_the_matrix_product(case: str) -> None:
    """The static imbalance of a read network uses H r computed contact by contact; it must be H r + F."""
    rng = np.random.default_rng(1)
    if case.startswith("lammps"):
        read = co.read(DATA / ("lammps_3d_N500" if case == "lammps_3d" else "lammps_2d_N500"), mu=0.4)
        assert isinstance(read, co.ContactNetwork)
        net = read
    else:
        base = fcc_network(4, 4, 4) if case == "fcc_walls" else fig8_network(8, 6)
        net = base.with_forces(rng.uniform(-1, 1, (base.n_contacts, base.dim)))
    assert net.forces is not None
    for friction in (False, True):
        r = net.forces[:, :net.dim if friction else 1]
        Hr = equilibrium_matrix(net, friction) @ r.ravel()
        want = (Hr + load_vector(net, friction)) / dof_map(net, friction).scale
        got = body_residuals(net, r, friction)
        assert got.shape == want.shape
        scale = np.abs(net.forces).max()
        assert np.allclose(got, want, rtol=0, atol=1e-12 * scale)
        assert np.allclose(_contact_resultants(net, r, friction, chunk=7), Hr, rtol=0, atol=1e-12 * scale)
