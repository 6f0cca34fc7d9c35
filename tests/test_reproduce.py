"""``contactopt reproduce``: reports computed from the networks it writes, resumable runs, clear errors."""

from __future__ import annotations

import json
import math
import multiprocessing
import os
import signal
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import contactopt as co
from contactopt.cli import main
from contactopt.errors import OptionError
from contactopt.io.native import read_npz
from contactopt.reproduce import Interrupted, Row, Sizes, reproduce
from contactopt.reproduce.report import Report, Section, markdown, write_report

TINY = Sizes(biaxial=30, uniaxial=40, shear=40, lattice=(10, 8), simple_shear=40, periods=1, bounds_sample=6,
             cd_tol=1e-4)


def quiet(line: str) -> None:
    pass


def test_row_verdicts_and_report_files(tmp_path: Path) -> None:
    inside = Row("beta", "s", 1.45, 0.05, "~1.4", (1.1, 1.7))
    outside = Row("beta", "s", 2.1, 0.05, "~1.4", (1.1, 1.7), note="few contacts")
    unjudged = Row("z", "s", 3.9)
    missing = Row("beta", "s", math.nan, accept=(1.1, 1.7))
    assert (inside.agrees, outside.agrees, unjudged.agrees, missing.agrees) == (True, False, None, None)
    rep = Report("custom", 3, sections=[Section("fig2", "t", rows=[inside, outside, unjudged, missing])])
    md, js = write_report(rep, tmp_path)
    text = md.read_text()
    assert "**no** ([1.1, 1.7])" in text and "few contacts" in text and text == markdown(rep)
    assert text.count("Analysis time of fig2:") == 1 and text.count("Total time, runs included:") == 1
    doc = json.loads(js.read_text())  # NaN must be null, not the invalid token NaN
    rows = doc["sections"][0]["rows"]
    assert [r["agrees"] for r in rows] == [True, False, None, None] and rows[3]["value"] is None


def test_fig8_report_is_computed_from_the_network_it_writes(tmp_path: Path) -> None:
    rep = reproduce("fig8", size=TINY, out=tmp_path, log=quiet, workers=1)
    sec = rep.sections[0]
    net = read_npz(tmp_path / "networks" / "fig8_transfer.npz")
    assert net.n_particles == 80
    # the relaxation is in equilibrium to the paper's precision, checked here independently of the solver
    res = co.body_residuals(net, net.forces)
    mean_n = co.force_sample(net).mean_force
    assert np.abs(res).max() <= 1.5e-3 * mean_n
    beta = co.fit_exponential_tail(co.force_sample(net)).params["beta"]
    row = next(r for r in sec.rows if r.quantity.startswith("beta (") and r.system.startswith("transfer"))
    assert row.value == pytest.approx(beta)
    table = next(iter(sec.tables.values()))
    assert {t["selection"].split(" (")[0] for t in table} == {"transfer", "clarabel feasibility", "min_norm",
                                                              "highs feasibility"}
    assert all(t["residual / <N>"] <= 1.5e-3 for t in table)
    for name in ("fig8_force_chains.png", "fig8_distribution.png", "report.md", "report.json"):
        assert (tmp_path / name).stat().st_size > 0
    doc = json.loads((tmp_path / "report.json").read_text())
    assert doc["size"] == "custom" and doc["sizes"]["lattice"] == [10, 8]


def _interrupt_at(step: int):  # type: ignore[no-untyped-def]
    def log(line: str) -> None:
        if f"] step {step} " in line:
            os.kill(os.getpid(), signal.SIGINT)
    return log


def test_fig1_fig2_and_an_interrupted_cd_run_resumed_to_the_same_network(tmp_path: Path) -> None:
    # fig1 and fig2 need two runs (CD and MD): made by two worker processes here, in this process below
    whole = reproduce(["fig1", "fig2"], size=TINY, out=tmp_path / "a", log=quiet, workers=2)
    # fig2: CD and MD forces of the same protocol, each row computed from the network written
    fig2 = whole.sections[1]
    assert {r.system for r in fig2.rows} == {"CD biaxial", "MD biaxial"}
    assert whole.runs["biaxial_cd"]["engine"] == "cd" and whole.runs["biaxial_md"]["engine"] == "md"
    assert whole.runs["biaxial_cd"]["options"] == {"cd_tol": 1e-4}
    md_net = read_npz(tmp_path / "a" / "networks" / "biaxial_md.npz")
    weak = next(r for r in fig2.rows if r.system == "MD biaxial" and r.quantity.startswith("weak"))
    assert weak.value == pytest.approx(np.mean(co.force_sample(md_net).x < 1.0))
    assert (tmp_path / "a" / "fig2_distribution_linlog.png").stat().st_size > 0
    # Ctrl-C in the CD run leaves a checkpoint; --resume finishes it bit for bit as the uninterrupted run
    with pytest.raises(Interrupted, match="--resume"):
        reproduce("fig1", size=TINY, out=tmp_path / "b", log=_interrupt_at(250), workers=1)
    assert (tmp_path / "b" / "checkpoints" / "biaxial_cd.npz").is_file()
    assert not (tmp_path / "b" / "networks" / "biaxial_cd.json").exists()
    again = reproduce("fig1", size=TINY, out=tmp_path / "b", resume=True, log=quiet)
    a = read_npz(tmp_path / "a" / "networks" / "biaxial_cd.npz")
    b = read_npz(tmp_path / "b" / "networks" / "biaxial_cd.npz")
    np.testing.assert_array_equal(a.positions, b.positions)
    np.testing.assert_array_equal(a.forces, b.forces)
    assert again.runs["biaxial_cd"]["resumed"] and whole.runs["biaxial_cd"]["steps"] == again.runs["biaxial_cd"]["steps"]
    # a finished run is read back, not rerun ...
    lines: list[str] = []
    reproduce("fig1", size=TINY, out=tmp_path / "b", resume=True, log=lines.append)
    assert any("read back" in line for line in lines)
    # ... unless it was made with other parameters
    with pytest.raises(OptionError, match="other parameters"):
        reproduce("fig1", size=Sizes(**{**TINY.__dict__, "cd_tol": 1e-5}), out=tmp_path / "b", resume=True,
                  log=quiet)


@pytest.mark.parametrize("argv, expect", [
    (["reproduce", "fig10"], "unknown figure"),
    (["reproduce", "fig2", "--size", "huge"], "unknown size"),
])
def test_cli_refuses_unknown_figure_or_size(argv: list[str], expect: str, tmp_path: Path,
                                            capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expect in err[0]


def test_cli_fig9_writes_report(tmp_path: Path, monkeypatch: pytest.MonkeyPatch,
                                capsys: pytest.CaptureFixture[str]) -> None:
    import contactopt.reproduce.runs as runs

    monkeypatch.setitem(runs.SIZES, "small", TINY)
    assert main(["reproduce", "fig9", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "share of q/p carried by N < <N>" in out
    doc = json.loads((tmp_path / "report.json").read_text())
    assert doc["runs"]["simple_shear_md"]["engine"] == "md" and (tmp_path / "fig9_q_over_p.png").is_file()


@pytest.mark.slow
def test_small_size_meets_the_acceptance(tmp_path: Path) -> None:
    """``reproduce all --size small``: beta within 0.3 of 1.4 and weak fraction in [0.5, 0.7] (Fig. 2)."""
    rep = reproduce("all", size="small", out=tmp_path, log=print)
    rows = [r for r in rep.sections[1].rows if r.quantity.startswith(("beta", "weak"))]
    assert len(rows) == 4 and all(r.agrees for r in rows), [(r.system, r.quantity, r.value) for r in rows]


def test_ctrl_c_with_workers_starts_no_queued_run(tmp_path: Path) -> None:
    """Ctrl-C (SIGINT to the parent and its workers) while two workers make the first two of three runs: both
    write their checkpoints, and the third run, already queued to a worker, is never started."""
    out = tmp_path / "c"

    def interrupt_when_running() -> None:
        deadline = time.monotonic() + 120.0
        while time.monotonic() < deadline and not all(
                (out / "networks" / key).is_dir() for key in ("shear_cd_A", "shear_cd_B")):
            time.sleep(0.02)
        time.sleep(0.5)
        for child in multiprocessing.active_children():
            os.kill(child.pid, signal.SIGINT)
        os.kill(os.getpid(), signal.SIGINT)

    thread = threading.Thread(target=interrupt_when_running, daemon=True)
    thread.start()
    with pytest.raises(Interrupted, match="--resume"):
        reproduce("fig7", size=TINY, out=out, log=quiet, workers=2)
    thread.join()
    for key in ("shear_cd_A", "shear_cd_B"):
        assert (out / "checkpoints" / f"{key}.npz").is_file()
        assert not (out / "networks" / f"{key}.json").exists()
    assert not (out / "networks" / "shear_cd_C").exists() and not (out / "checkpoints" / "shear_cd_C.npz").exists()
