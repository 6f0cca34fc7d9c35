"""Command-line errors: one line on stderr naming the cause and the fix, exit status 2,
a traceback only with --debug; --version; the io messages name the flags."""

from __future__ import annotations

import re
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import pytest

import contactopt
import contactopt.static
from contactopt.cli import main
from contactopt.commands._format import num, table
from contactopt.errors import OptionError
from contactopt.io import FORMATS

DATA = Path(__file__).parent / "data"


def _one_line_error(capsys: pytest.CaptureFixture[str], argv: list[str]) -> str:
    """Run ``argv``; check exit status 2, no traceback, one line on stderr; return it."""
    rc = main(argv)
    err = capsys.readouterr().err
    assert rc == 2, err
    assert "Traceback" not in err
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith(f"contactopt {argv[0]}: ")
    return lines[0]


def test_unknown_method_is_one_line_in_a_real_process() -> None:
    proc = subprocess.run([sys.executable, "-m", "contactopt", "solve", str(DATA / "lammps_2d_N500"), "--method",
                           "foo"], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    assert "'foo'" in line and "clarabel" in line and "transfer" in line  # the cause and the choices


def test_osqp_on_3d_cones_names_the_methods_that_can(capsys: pytest.CaptureFixture[str]) -> None:
    line = _one_line_error(capsys, ["solve", str(DATA / "yade_3d_N500"), "--method", "osqp", "--friction"])
    assert "osqp" in line and "clarabel" in line


def test_debug_shows_the_exception(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(OptionError, match="unknown method 'foo'"):
        main(["--debug", "solve", str(DATA / "lammps_2d_N500"), "--method", "foo"])


@pytest.mark.parametrize("extra,expect", [
    (["--formulation", "nope"], "nope"),
    (["--option", "timestpe=3"], "--option"),
    (["--option", "novalue"], "KEY=VALUE"),
])
def test_bad_options_are_one_line(capsys: pytest.CaptureFixture[str], extra: list[str], expect: str) -> None:
    line = _one_line_error(capsys, ["solve", str(DATA / "lammps_2d_N500"), *extra])
    assert expect in line


def test_missing_file(capsys: pytest.CaptureFixture[str], tmp_path: Path) -> None:
    line = _one_line_error(capsys, ["analyse", str(tmp_path / "absent.npz")])
    assert "absent.npz" in line and "no such file" in line


def test_unknown_format_offers_readable_formats_and_the_flag(capsys: pytest.CaptureFixture[str],
                                                              tmp_path: Path) -> None:
    src = tmp_path / "a.txt"
    src.write_text("hello\n")
    line = _one_line_error(capsys, ["solve", str(src)])
    assert "--from FORMAT" in line
    offered = set(re.findall(r"'([\w-]+)'", line.split("one of", 1)[1]))
    readable = {k for k, f in FORMATS.items() if f.reader is not None}
    assert offered == readable and "vtp" not in offered


def test_write_only_format_as_input(capsys: pytest.CaptureFixture[str]) -> None:
    line = _one_line_error(capsys, ["convert", str(DATA / "lammps_2d_N500"), "x.npz", "--from", "vtp"])
    assert "can be written but not read" in line and "--from" in line


def test_from_help_lists_readable_formats_only(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit):
        main(["solve", "--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert "lmgc90" in out and "vtp" not in out


def test_missing_optional_module_says_how_to_install(capsys: pytest.CaptureFixture[str],
                                                     monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    def solve_static(*args: object, **kwargs: object) -> None:
        import clarabel_not_installed  # type: ignore[import-not-found]  # noqa: F401

    monkeypatch.setattr(contactopt.static, "solve_static", solve_static)
    line = _one_line_error(capsys, ["solve", str(DATA / "lammps_2d_N500")])
    assert "clarabel_not_installed" in line and "pip install clarabel_not_installed" in line


def test_internal_error_is_one_line_with_status_1(capsys: pytest.CaptureFixture[str],
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    def solve_static(*args: object, **kwargs: object) -> None:
        raise KeyError("boom")

    monkeypatch.setattr(contactopt.static, "solve_static", solve_static)
    assert main(["solve", str(DATA / "lammps_2d_N500")]) == 1
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "internal error (KeyError" in err and "--debug" in err


def test_version(capsys: pytest.CaptureFixture[str]) -> None:
    try:
        expected = version("contactopt")
    except PackageNotFoundError:
        expected = contactopt.__version__
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.split() == ["contactopt", expected]


def test_num_never_prints_negative_zero() -> None:
    assert num(-0.0) == "0" and num(-1e-17, ".3f") == "0.000" and num(-4e-300, ".2e") == "-4.00e-300"
    assert num(-0.5, ".3f") == "-0.500" and num(float("nan")) == "n/a" and num(None) == "n/a"


def test_table_keeps_every_cell_whole() -> None:
    cells = [["a" * 40, "1.5"], ["b", "a long note " * 10 + "end"]]
    text = table(["name", "value"], cells)
    for row in cells:
        for cell in row:
            assert cell in text
    lines = text.splitlines()
    assert lines[2].index("1.5") == lines[0].index("value")  # columns as wide as the widest cell
