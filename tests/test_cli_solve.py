"""``contactopt solve / analyse / compare``: friction from the input, --detect, units,
--out before the optional reports, --no-structure, --bounds progress."""

from __future__ import annotations

import importlib
import json
import re
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import contactopt as co
from contactopt.cli import main
from contactopt.library import fig8_network, random_network
from contactopt.structure import GAP_TOL, coordination, geometric_contacts

DATA = Path(__file__).parent / "data"
# the modules (contactopt.structure is also the name of a function on the package)
STRUCTURE = importlib.import_module("contactopt.structure")
BOUNDS = importlib.import_module("contactopt.static.bounds")


@pytest.fixture(scope="module")
def dump_folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A LAMMPS 2D dump folder without params.json: the dumps hold no mu."""
    folder = tmp_path_factory.mktemp("l2d") / "dumps"
    folder.mkdir()
    for name in ("particles.dump", "contacts.dump"):
        shutil.copy(DATA / "lammps_2d_N500" / name, folder / name)
    return folder


def _json(capsys: pytest.CaptureFixture[str], argv: list[str], rc: int = 0) -> dict[str, Any]:
    assert main(argv) == rc
    out: dict[str, Any] = json.loads(capsys.readouterr().out)
    return out


def test_friction_acceptance(dump_folder: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "solved.npz"
    rep = _json(capsys, ["solve", str(dump_folder), "--option", "mu=0.4", "--friction", "--method", "clarabel",
                         "--json", "--out", str(out)])
    assert rep["result"]["status"] == "solved" and rep["result"]["friction"] is True
    assert rep["friction"]["enabled"] and rep["friction"]["requested"] is True
    assert rep["friction"]["mu_min"] == rep["friction"]["mu_max"] == 0.4
    assert "--option mu=" in rep["friction"]["reason"]
    assert rep["structure"]["m"] == 2  # the report counts the frictional H the solve used
    # the written forces: frictional, inside the cone, static (recomputed here)
    net = co.read(out)
    r = net.forces
    assert r is not None and r.shape == (net.n_contacts, 2)
    assert np.all(np.abs(r[:, 1]) <= 0.4 * r[:, 0] + 1e-8 * r[:, 0].max())
    N = r[:, 0]
    assert np.abs(co.body_residuals(net, r)).max() <= 1e-6 * N[N > 0].mean()

    assert main(["solve", str(dump_folder), "--friction", "--method", "clarabel", "--json"]) == 2
    cap = capsys.readouterr()
    assert cap.out == "" and "Traceback" not in cap.err
    (line,) = cap.err.strip().splitlines()
    assert "no friction coefficient" in line and "--option mu=" in line


def test_friction_default_is_the_files(capsys: pytest.CaptureFixture[str]) -> None:
    src = str(DATA / "lammps_2d_N500")  # params.json gives mu 0.4
    base = ["solve", src, "--method", "clarabel", "--json"]
    on = _json(capsys, base)
    assert on["friction"]["enabled"] and on["friction"]["requested"] is None
    assert on["friction"]["mu_source"] == "params.json" and on["result"]["friction"] is True
    off = _json(capsys, [*base, "--no-friction"])
    assert not off["friction"]["enabled"] and off["result"]["friction"] is False
    assert "--no-friction" in off["friction"]["reason"]
    # solve and analyse count rattlers by the same rule, the friction used
    net = co.read(src)
    for rep, fr in ((on, True), (off, False)):
        expected = coordination(net, geometric_contacts(net), friction=fr)["n_rattlers"]
        assert rep["structure"]["n_rattlers"] == expected
        assert rep["structure"]["m"] == (2 if fr else 1)
        an = _json(capsys, ["analyse", src, "--json", "--n-boot", "5"] + ([] if fr else ["--no-friction"]))
        assert an["friction"]["enabled"] is fr
        assert an["coordination"]["geometric"]["n_rattlers"] == expected


def test_text_output_says_which_friction_and_why(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", str(DATA / "lammps_2d_N500"), "--method", "clarabel", "--no-structure"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"friction: on, mu = 0\.4 \(as the input says: mu from params\.json\)", out), out
    assert "structure: skipped (--no-structure)" in out and "rank(H)" not in out


def test_no_structure_json(capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch) -> None:
    def never(*args: object, **kwargs: object) -> None:
        raise AssertionError("structure() ran with --no-structure")

    monkeypatch.setattr(STRUCTURE, "structure", never)
    rep = _json(capsys, ["solve", str(DATA / "lammps_2d_N500"), "--method", "clarabel", "--json", "--no-structure"])
    assert rep["structure"] is None and rep["result"]["status"] == "solved"


def test_out_is_written_before_reports_that_fail(tmp_path: Path, capsys: pytest.CaptureFixture[str],
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    src = tmp_path / "net.npz"
    co.write(fig8_network(nx=6, ny=4, seed=1), src)
    out = tmp_path / "solved.npz"
    seen: list[bool] = []

    def structure(*args: object, **kwargs: object) -> None:
        seen.append(out.exists())
        raise ImportError("the rank of a large H needs SuiteSparseQR")

    def force_bounds(*args: object, **kwargs: object) -> None:
        seen.append(out.exists())
        raise MemoryError("too many contacts")

    monkeypatch.setattr(STRUCTURE, "structure", structure)
    monkeypatch.setattr(BOUNDS, "force_bounds", force_bounds)
    argv = ["solve", str(src), "--method", "clarabel", "--bounds", "--out", str(out)]
    rep = _json(capsys, [*argv, "--json"])
    assert seen == [True, True]
    assert "SuiteSparseQR" in rep["structure"]["unavailable"]
    assert "too many contacts" in rep["bounds"]["unavailable"]
    assert rep["result"]["status"] == "solved" and rep["out"] == str(out)
    assert co.read(out).forces is not None
    assert main(argv) == 0
    text = capsys.readouterr().out
    assert "structure: unavailable (the rank of a large H needs SuiteSparseQR)" in text
    assert "force bounds: unavailable (" in text
    assert text.index("forces written to") < text.index("structure: unavailable")


@pytest.mark.parametrize("flag,want", [([], False), (["--progress"], True)])
def test_bounds_progress(tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch,
                         flag: list[str], want: bool) -> None:
    src = tmp_path / "net.npz"
    net = fig8_network(nx=5, ny=4, seed=1)
    co.write(net, src)
    calls: list[dict[str, Any]] = []
    real = BOUNDS.force_bounds

    def force_bounds(network: co.ContactNetwork, **kwargs: Any) -> Any:
        calls.append(kwargs)
        return real(network, **kwargs)

    monkeypatch.setattr(BOUNDS, "force_bounds", force_bounds)
    rep = _json(capsys, ["solve", str(src), "--method", "clarabel", "--bounds", "--json", "--no-structure", *flag])
    assert [c.get("progress", False) for c in calls] == [want]  # stderr is not a terminal under pytest
    assert calls[0]["friction"] is False
    lo, hi = real(net, friction=False)
    b = rep["bounds"]
    assert (b["n_contacts"], b["n_computed"], b["interrupted"]) == (net.n_contacts, net.n_contacts, False)
    assert b["n_unbounded"] == int(np.isposinf(hi).sum())
    fin = np.isfinite(hi)
    assert b["max_width"] == pytest.approx(float((hi[fin] - lo[fin]).max()), rel=1e-6)


def test_no_contacts_then_detect(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    data = tmp_path / "l2d.data"
    assert main(["convert", str(DATA / "lammps_2d_N500"), str(data)]) == 0
    capsys.readouterr()
    assert main(["solve", str(data)]) == 2
    cap = capsys.readouterr()
    assert "solved" not in cap.out
    (line,) = cap.err.strip().splitlines()
    assert "nothing to solve" in line and "no contacts" in line and "--detect" in line
    # contacts found, but a data file carries no load: still nothing to solve, and it says why
    assert main(["solve", str(data), "--detect"]) == 2
    assert "no load" in capsys.readouterr().err

    full = fig8_network(nx=8, ny=6, seed=1)
    bare = tmp_path / "bare.npz"
    co.write(full.replace(pairs=np.zeros((0, 2), dtype=np.int64)), bare)
    rep = _json(capsys, ["solve", str(bare), "--detect", "--method", "clarabel", "--json"])
    expected = co.detect_contacts(full.positions, full.radii, full.boundaries,
                                  tol=GAP_TOL * full.radii.mean())
    assert rep["detected"] is True and rep["result"]["status"] == "solved"
    assert rep["network"]["n_contacts"] == expected.n_contacts >= full.n_contacts
    an = _json(capsys, ["analyse", str(bare), "--detect", "--json", "--n-boot", "5"])
    assert an["network"]["n_contacts"] == expected.n_contacts
    assert an["solve"]["status"] == "solved" and an["sample"]["n_used"] > 0


def test_analyse_without_forces_says_how_to_get_them(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "net.npz"
    co.write(fig8_network(nx=5, ny=4, seed=1), src)
    assert main(["analyse", str(src)]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "no contact forces" in line and "contactopt solve" in line


def test_lmgc90_units(capsys: pytest.CaptureFixture[str]) -> None:
    src = str(DATA / "lmgc90_2d_N1000")
    net = co.read(src)
    assert (net.force_unit, net.stress_unit) == ("N/m", "Pa")  # per unit thickness
    rep = _json(capsys, ["solve", src, "--method", "clarabel", "--json", "--no-structure"])
    assert (rep["force_unit"], rep["stress_unit"]) == ("N/m", "Pa")
    assert main(["solve", src, "--method", "clarabel", "--no-structure"]) == 0
    out = capsys.readouterr().out
    mean = re.search(r"<N> = (\S+) (\S+)", out)
    assert mean is not None and mean.group(2) == "N/m"
    assert float(mean.group(1)) == pytest.approx(rep["result"]["mean_normal_force"], rel=1e-3)
    assert re.search(r"\(\S+ N/m\), \|\|H r \+ F\|\| = \S+ N/m", out)

    an = _json(capsys, ["analyse", src, "--json", "--n-boot", "5"])
    assert (an["force_unit"], an["stress_unit"]) == ("N/m", "Pa")
    assert main(["analyse", src, "--n-boot", "5"]) == 0
    text = capsys.readouterr().out
    assert re.search(r"<N>\s+\S+ N/m$", text, re.M)
    assert re.search(r"sigma \(Pa, compression > 0\)", text) and "p, q (Pa)" in text
    assert " N/m, compression" not in text


def test_lammps_2d_units(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["solve", str(DATA / "lammps_2d_N500"), "--method", "clarabel", "--no-structure"]) == 0
    assert re.search(r"<N> = \S+ N$", capsys.readouterr().out, re.M)
    assert main(["analyse", str(DATA / "lammps_2d_N500"), "--n-boot", "5"]) == 0
    assert "sigma (N/m, compression > 0)" in capsys.readouterr().out


def test_analyse_report_never_prints_negative_zero(tmp_path: Path) -> None:
    from contactopt.commands.analyse import analyse_network, format_report

    net = random_network(n=30, seed=2)
    rep = analyse_network(net.with_forces(np.array(net.meta["r0"])), n_boot=5)
    rep["stress"]["sigma"] = [[1.0, -0.0], [-1e-18, 2.0]]
    rep["stress"]["principal_values"] = [2.0, -0.0]
    rep["stress"]["major_angle_deg"] = -0.0
    text = format_report(rep)
    assert not re.search(r"(?<![\w.])-0(\.0*)?(?![\w.])", text), text


def test_compare_friction_and_whole_error_cells(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "r3.npz"
    co.write(random_network(n=27, dim=3, seed=3, mu=0.3), src)
    argv = ["compare", str(src), "--max-iter", "30"]
    rep = _json(capsys, [*argv, "--json"])
    assert rep["friction"]["enabled"] and rep["force_unit"] == "N"
    errors = [r["error"] for r in rep["rows"] if r["error"]]
    assert any("osqp" in e for e in errors)  # OSQP takes no 3D cones: a row, not a crash
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "friction: on, mu = 0.3" in out
    for e in errors:
        assert e in out
    assert main(["compare", "--nx", "4", "--ny", "3", "--friction"]) == 2  # the lattice has no mu
    assert "--option mu=" in capsys.readouterr().err
