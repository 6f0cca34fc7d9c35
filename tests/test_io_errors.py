"""Bad DEM files: each error names the file, the line or column, and what was expected."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest

from contactopt.errors import FormatError, OptionError
from contactopt.io import nearest_admissible, read

DATA = Path(__file__).parent / "data"


def _copy(case: str, tmp: Path) -> Path:
    dest = tmp / case
    shutil.copytree(DATA / case, dest)
    for p in dest.iterdir():
        p.chmod(0o644)
    return dest


def _edit(path: Path, line: int, new: str) -> None:
    """Replace 1-based line ``line`` of ``path``."""
    lines = path.read_text().splitlines()
    lines[line - 1] = new
    path.write_text("\n".join(lines) + "\n")


def test_missing_column(tmp_path: Path) -> None:
    d = _copy("lammps_3d_N500", tmp_path)
    p = d / "particles.dump"
    text = p.read_text().replace("ITEM: ATOMS id x y z radius mass vx vy vz", "ITEM: ATOMS id x y z rad mass vx vy vz")
    p.write_text(text)
    with pytest.raises(FormatError, match=r"particles\.dump: line 9: unknown atom column 'rad'"):
        read(d)
    with pytest.raises(FormatError, match=r"particles\.dump: line 9: column 'radius' \(or 'diameter'\) is missing"):
        read(d, ignore_columns=("rad",))


def test_missing_csv_column(tmp_path: Path) -> None:
    d = _copy("yade_3d_N500", tmp_path)
    p = d / "contacts_raw.csv"
    lines = p.read_text().splitlines()
    p.write_text("\n".join(",".join(r.split(",")[:5]) for r in lines) + "\n")
    with pytest.raises(FormatError, match=r"contacts_raw\.csv: line 1: missing column\(s\) \['ftz'\]"):
        read(d)


def test_unknown_local_column(tmp_path: Path) -> None:
    d = _copy("lammps_2d_N500", tmp_path)
    p = d / "contacts.dump"
    p.write_text(p.read_text().replace("c_pl[5]", "c_xx[1]"))
    with pytest.raises(FormatError, match=r"contacts\.dump: line 9: unknown column 'c_xx\[1\]'.*computes="):
        read(d)


def test_computes_describe_columns(tmp_path: Path) -> None:
    """A wrong compute description is caught by the distance check."""
    with pytest.raises(FormatError, match=r"contacts\.dump: line 10, column 'c_pl\[2\]': distance .* but the atom "
                                          r"positions give"):
        read(DATA / "lammps_3d_N500", computes={"pr": "patom1 patom2", "pl": "force dist p1 p2 p3"})


def test_unknown_id_in_contacts(tmp_path: Path) -> None:
    d = _copy("lammps_3d_N500", tmp_path)
    p = d / "contacts.dump"
    row = p.read_text().splitlines()[11].split()
    _edit(p, 12, " ".join(["9999"] + row[1:]))
    with pytest.raises(FormatError, match=r"contacts\.dump: line 12, column 'c_pr\[1\]': id 9999 is not in the "
                                          r"particle table .*particles\.dump"):
        read(d)


def test_unknown_body_lmgc90(tmp_path: Path) -> None:
    d = _copy("lmgc90_2d_N1000", tmp_path)
    p = d / "contacts.csv"
    row = p.read_text().splitlines()[4].split(",")
    row[2] = "5000"
    _edit(p, 5, ",".join(row))
    with pytest.raises(FormatError, match=r"contacts\.csv: line 5, column 'cd_body': id 5000 is not in the particle "
                                          r"table"):
        read(d)


def test_nan_value(tmp_path: Path) -> None:
    d = _copy("liggghts_3d_N500", tmp_path)
    p = d / "particles.dump"
    row = p.read_text().splitlines()[20].split()
    row[2] = "nan"
    _edit(p, 21, " ".join(row))
    with pytest.raises(FormatError, match=r"particles\.dump: line 21, column 'y': value 'nan'; expected a finite"):
        read(d)


def test_nan_csv(tmp_path: Path) -> None:
    d = _copy("lmgc90_2d_N1000", tmp_path)
    p = d / "contacts.csv"
    row = p.read_text().splitlines()[7].split(",")
    row[12] = "NaN"
    _edit(p, 8, ",".join(row))
    with pytest.raises(FormatError, match=r"contacts\.csv: line 8, column 'fn': value 'NaN'; expected a finite"):
        read(d)


def test_mismatched_snapshots(tmp_path: Path) -> None:
    d = _copy("lammps_3d_N500", tmp_path)
    p = d / "contacts.dump"
    p.write_text(p.read_text().replace("ITEM: TIMESTEP\n46802\n", "ITEM: TIMESTEP\n46700\n", 1))
    with pytest.raises(FormatError, match=r"mismatched snapshots: .*particles\.dump \(last timestep 46802\) and "
                                          r".*contacts\.dump \(last timestep 46700\)"):
        read(d)
    with pytest.raises(FormatError, match=r"contacts\.dump: timestep 46802 is not in the file; it holds timesteps "
                                          r"\[46700\]"):
        read(d, timestep=46802)


def test_truncated_dump(tmp_path: Path) -> None:
    d = _copy("lammps_2d_N500", tmp_path)
    p = d / "contacts.dump"
    lines = p.read_text().splitlines()
    p.write_text("\n".join(lines[:300]) + "\n" + lines[300][:15])
    with pytest.raises(FormatError, match=r"contacts\.dump: timestep 102350 declares 700 rows \(line 4\) but the "
                                          r"file ends after 292 rows .*truncated"):
        read(d)


def test_truncated_row(tmp_path: Path) -> None:
    d = _copy("lammps_2d_N500", tmp_path)
    p = d / "contacts.dump"
    lines = p.read_text().splitlines()
    lines[-1] = lines[-1][:12]
    p.write_text("\n".join(lines))
    with pytest.raises(FormatError, match=r"contacts\.dump: line 709: \d fields, expected 7"):
        read(d)


def test_truncated_csv(tmp_path: Path) -> None:
    d = _copy("yade_3d_N500", tmp_path)
    p = d / "contacts_raw.csv"
    text = p.read_text()
    p.write_text(text[: len(text) - 30])
    with pytest.raises(FormatError, match=r"contacts_raw\.csv: line 949: .*truncated"):
        read(d)


def test_csv_cut_inside_the_last_number(tmp_path: Path) -> None:
    # every field is still present, only the last number is shorter: caught by the missing line end
    d = _copy("yade_3d_N500", tmp_path)
    p = d / "contacts_raw.csv"
    text = p.read_text()
    p.write_text(text[: len(text) - 3])
    with pytest.raises(FormatError, match=r"contacts_raw\.csv: line \d+: the last line has no line end"):
        read(d)


def test_csv_rows_with_a_missing_field(tmp_path: Path) -> None:
    d = _copy("yade_3d_N500", tmp_path)
    p = d / "contacts_raw.csv"
    lines = p.read_text().splitlines()
    lines[5] = ",".join(lines[5].split(",")[:-1])
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError, match=r"contacts_raw\.csv: line 6: 5 fields, expected 6"):
        read(d)


def test_truncated_header(tmp_path: Path) -> None:
    d = _copy("lammps_3d_N500", tmp_path)
    p = d / "particles.dump"
    p.write_text("\n".join(p.read_text().splitlines()[:6]) + "\n")
    with pytest.raises(FormatError, match=r"particles\.dump: line 7: file ends inside the box bounds"):
        read(d)


def test_3d_read_as_2d() -> None:
    with pytest.raises(FormatError, match=r"particles\.dump: line \d+, column 'z': value .* differs from the first "
                                          r"row's .*a 3D file read as 2D"):
        read(DATA / "lammps_3d_N500", dim=2)
    with pytest.raises(FormatError, match=r"particles\.dump: line \d+, column 'z'.*3D file read as 2D"):
        read(DATA / "liggghts_3d_N500", dim=2)


def test_duplicate_contact(tmp_path: Path) -> None:
    d = _copy("yade_3d_N500", tmp_path)
    p = d / "contacts_raw.csv"
    lines = p.read_text().splitlines()
    a, b, *rest = lines[3].split(",")
    lines.append(",".join([b, a, *rest]))
    p.write_text("\n".join(lines) + "\n")
    with pytest.raises(FormatError, match=r"contacts_raw\.csv: lines 4 and 950 list the same contact"):
        read(d)


def test_cannot_infer(tmp_path: Path) -> None:
    (tmp_path / "a.txt").write_text("1 2 3\n")
    with pytest.raises(FormatError, match=r"cannot infer the format .*a\.txt: unknown.*pass format="):
        read(tmp_path)
    d = _copy("yade_3d_N500", tmp_path)
    shutil.copy(DATA / "lammps_3d_N500" / "contacts.dump", d / "contacts.dump")
    with pytest.raises(FormatError, match=r"several formats \['lammps', 'yade'\]"):
        read(d)


def test_only_one_dump(tmp_path: Path) -> None:
    shutil.copy(DATA / "lammps_3d_N500" / "particles.dump", tmp_path / "particles.dump")
    with pytest.raises(FormatError, match=r"expected one atom dump \(ITEM: ATOMS\) and one local dump of contacts "
                                          r"\(ITEM: ENTRIES\), got 1 and 0"):
        read(tmp_path)


def test_unknown_option_and_wall() -> None:
    with pytest.raises(OptionError, match=r"unknown option\(s\) \['timestpe'\]; valid options: \['timestep'"):
        read(DATA / "lammps_3d_N500", timestpe=3)
    with pytest.raises(FormatError, match=r"loaded: wall\(s\) \['roof'\] not in .*particles\.csv; its walls are "
                                          r"\['bottom', 'top', 'left', 'right'\]"):
        read(DATA / "lmgc90_2d_N1000", loaded="roof")


def test_nearest_admissible_forces() -> None:
    """The file's forces are near-static: the nearest admissible forces are close,
    satisfy equilibrium, and the distance is measured (reported, not asserted to 0)."""
    net = read(DATA / "lmgc90_2d_N1000")
    out = nearest_admissible(net, friction=True)
    assert out["status"] == "solved"
    assert out["equilibrium_residual"] < 1e-6
    assert 0 < out["distance"] < 0.01
    r = out["r"]
    assert np.all(r[:, 0] >= -1e-9 * r[:, 0].max())
    assert np.all(np.abs(r[:, 1]) <= net.mu * r[:, 0] + 1e-6 * r[:, 0].max())


def test_triclinic_box(tmp_path: Path) -> None:
    d = _copy("lammps_3d_N500", tmp_path)
    p = d / "particles.dump"
    p.write_text(p.read_text().replace("ITEM: BOX BOUNDS pp pp pp", "ITEM: BOX BOUNDS xy xz yz pp pp pp", 1))
    with pytest.raises(FormatError, match=r"particles\.dump: line 5: triclinic or malformed box"):
        read(d)


def test_unknown_liggghts_keyword() -> None:
    with pytest.raises(FormatError, match=r"computes\['pgl'\]: unknown pair/gran/local keyword 'forces'"):
        read(DATA / "liggghts_3d_N500", computes={"pgl": "pos id forces"})


def test_not_a_number(tmp_path: Path) -> None:
    d = _copy("yade_3d_N500", tmp_path)
    p = d / "particles_raw.csv"
    row = p.read_text().splitlines()[9].split(",")
    row[4] = "big"
    _edit(p, 10, ",".join(row))
    with pytest.raises(FormatError, match=r"particles_raw\.csv: line 10, column 'radius': 'big' is not a number"):
        read(d)
