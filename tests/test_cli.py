"""Command line: --help, solve, compare and the demo (small sizes)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import contactopt as co
from contactopt.cli import main
from contactopt.library import disk_on_slope, fig8_network, square_packing


def test_help_lists_the_front_door_commands(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exc:
        main(["--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for name in ("demo", "solve", "analyse", "convert", "generate", "compare"):
        assert name in out


def test_python_dash_m_runs() -> None:
    proc = subprocess.run([sys.executable, "-m", "contactopt", "--help"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0 and "solve" in proc.stdout


def test_solve_json_recomputes_and_writes_forces(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    net = fig8_network(nx=8, ny=6, seed=2)
    src = tmp_path / "net.npz"
    co.write(net, src)
    out = tmp_path / "solved.npz"
    rc = main(["solve", str(src), "--method", "clarabel", "--formulation", "feasibility", "--json",
               "--out", str(out), "--bounds"])
    assert rc == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["result"]["status"] == "solved"
    assert rep["structure"]["h"] == co.structure(net).h
    solved = co.read(out)
    # the written forces are static for the network we wrote, recomputed here
    res = co.body_residuals(solved, solved.forces[:, :1])
    assert np.abs(res).max() <= 1e-6 * solved.normal_forces[solved.normal_forces > 0].mean()
    assert rep["result"]["equilibrium_residual"] <= 1e-6
    assert rep["bounds"]["n_unbounded"] == 0  # the top wall is loaded: every force is bounded


def test_solve_reports_infeasible_with_mechanism(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "slope.json"
    co.write(disk_on_slope(30.0), src)
    rc = main(["solve", str(src), "--json"])
    assert rc == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["result"]["status"] == "infeasible"
    assert rep["result"]["mechanism"]["work"] > 0
    assert rep["result"]["mechanism"]["moving_bodies"] == [0]


def test_compare_rows_are_admissible(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    src = tmp_path / "sq.npz"
    co.write(square_packing(3), src)
    assert main(["compare", str(src), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    solved = [r for r in rep["rows"] if r["status"] == "solved"]
    assert len(solved) >= 6
    for r in solved:
        assert r["equilibrium_residual"] <= 1e-6
    # hyperstatic (h = 6): at least two methods pick different forces
    spreads = [r["spread"] for r in solved if r["spread"] is not None]
    assert max(spreads) > 1e-3
    assert main(["compare", str(src), "--json", "--max-iter", "2"]) == 0
    capped = {r["method"]: r for r in json.loads(capsys.readouterr().out)["rows"] if r["formulation"] == "nnls"}
    assert capped["transfer"]["iterations"] <= 2 and capped["transfer"]["status"] == "max_iter"


def test_demo_small_writes_figures_and_a_consistent_report(tmp_path: Path) -> None:
    from contactopt.commands.demo import run_demo

    rep = run_demo(tmp_path, nx=12, ny=8, removal=0.1, seed=1, bounds_sample=5)
    for name in ("force_chains.png", "distribution.png", "report.md", "report.json", "network.npz"):
        assert (tmp_path / name).stat().st_size > 0
    assert (tmp_path / "force_chains.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    on_disk = json.loads((tmp_path / "report.json").read_text())
    assert on_disk["structure"]["h"] == rep["structure"]["h"] == co.structure(fig8_network(12, 8, 0.1, 1)).h
    runs = {r["method"]: r for r in on_disk["runs"]}
    assert runs["transfer"]["equilibrium_residual"] <= 1e-3
    # the saved network carries the relaxation's forces: recompute their residual
    net = co.read(tmp_path / "network.npz")
    rn = net.normal_forces
    res = np.abs(co.body_residuals(net, net.forces[:, :1]))
    assert res.max() / rn[rn > 0].mean() <= 1e-3
    assert all(v == 1.0 for v in on_disk["bounds"]["fraction_inside"].values())
    md = (tmp_path / "report.md").read_text()
    assert "transfer" in md
    # forces carry the network's unit, in both reports
    assert (on_disk["force_unit"], on_disk["stress_unit"]) == (net.force_unit, net.stress_unit)
    assert f"| <N> ({net.force_unit}) |" in md


def test_solve_progress_and_clean_interrupt(tmp_path: Path) -> None:
    """--progress prints the residual while the relaxation runs; Ctrl-C stops it after
    the sweep, reports the stopped iterate (exit 130) and writes it with --out."""
    src = tmp_path / "fig8.npz"
    co.write(fig8_network(150, 100, seed=0), src)  # long enough that the first progress line (2 s) comes mid-run
    out = tmp_path / "stopped.npz"
    proc = subprocess.Popen([sys.executable, "-m", "contactopt.cli", "solve", str(src), "--method", "transfer", "--progress", "--tol",
                             "1e-15", "--max-iter", "100000000", "--out", str(out), "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "MPLBACKEND": "Agg"})
    assert proc.stderr is not None
    line = proc.stderr.readline()  # the first progress line: the solve is under way
    assert "residual" in line, line
    proc.send_signal(signal.SIGINT)
    t0 = time.monotonic()
    stdout, stderr = proc.communicate(timeout=120)
    assert time.monotonic() - t0 < 60
    assert proc.returncode == 130, stderr
    assert "interrupted" in stderr
    doc = json.loads(stdout)
    assert doc["result"]["status"] == "stopped" and doc["result"]["iterations"] > 0
    back = co.read(out)
    res = co.body_residuals(back, back.forces[:, :1])
    assert np.isfinite(res).all() and back.forces[:, 0].max() > 0  # the iterate, not zeros
