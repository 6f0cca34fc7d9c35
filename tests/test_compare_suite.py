"""``contactopt compare --suite``: the runner's checks, the performance profile, the figures, the CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

import contactopt.suite as cs  # noqa: E402
from contactopt.cli import main  # noqa: E402
from contactopt.contact import ContactProblem, solve_contact  # noqa: E402
from contactopt.errors import OptionError  # noqa: E402
from contactopt.plotting import plot_performance_profile, plot_residual_history, plot_time_vs_size  # noqa: E402

FCLIB = Path(__file__).resolve().parent / "data" / "fclib"


@pytest.fixture(scope="module")
def small() -> cs.SuiteRun:
    return cs.run_suite(cs.suite_problems(["small"]), ["small"])


def test_small_suite_every_row_checked(small: cs.SuiteRun) -> None:
    assert small.complete
    assert {p["kind"] for p in small.problems} == {"static", "contact"}
    by = {p["name"]: p for p in small.problems}
    for p in small.problems:
        labels = [r["method"] for r in small.rows if r["problem"] == p["name"]]
        assert labels == cs.method_labels(p["kind"])  # every method ran (or said why not) on every problem
    for r in small.rows:
        if r["status"] == "unsupported":
            assert r["error"] and not r["solved"] and r["residual"] is None
            continue
        tol = small.tol[r["kind"]]
        assert math.isfinite(r["residual"]) and r["time"] >= 0 and r["iterations"] >= 0
        assert r["solved"] == (r["residual"] <= tol)  # solved means contactopt's check passed, nothing else
        assert r["agreement"] is not None  # measured against the reference or the bounds
        p = by[r["problem"]]
        if r["solved"] and p["agreement_measure"] == "bounds":
            assert r["agreement"] <= 100 * tol  # an admissible answer lies in the admissible set's bounds
        if r["solved"] and p["agreement_measure"] == "u":
            assert r["agreement"] <= 1e-4  # u is unique
    for p in small.problems:
        ref = [r for r in small.rows if r["problem"] == p["name"] and r["method"] == p["reference"]]
        assert ref and ref[0]["solved"]
        assert ref[0]["residual"] == min(r["residual"] for r in small.rows if r["problem"] == p["name"]
                                         and r["solved"])


def test_small_suite_contact_residual_is_recomputed(small: cs.SuiteRun) -> None:
    """The contact residual is contactopt's error of the returned impulses, here recomputed once more."""
    probs = {p.name: p for p in cs.suite_problems(["small"]) if p.kind == "contact"}
    for r in (r for r in small.rows if r["kind"] == "contact" and r["solver"] == "nsgs"):
        prob = probs[r["problem"]].problem
        assert isinstance(prob, ContactProblem)
        res = solve_contact(prob, "nsgs", tol=small.tol["contact"], max_iter=r["iterations"])
        assert prob.error(res.r) == pytest.approx(r["residual"], rel=1e-6, abs=1e-15)


def _first_static() -> list[cs.SuiteProblem]:
    return [p for p in cs.suite_problems(["small"]) if p.kind == "static"][:1]


def test_a_wrong_answer_is_not_solved(monkeypatch: pytest.MonkeyPatch) -> None:
    real = cs.solve_static

    def corrupt(problem, formulation, method, **kw):  # type: ignore[no-untyped-def]
        res = real(problem, formulation=formulation, method=method, **kw)
        if method == "clarabel" and formulation == "feasibility":
            res.r = res.r * 1.5  # the backend's status stays "solved"
        return res

    monkeypatch.setattr(cs, "solve_static", corrupt)
    run = cs.run_suite(_first_static(), methods=["clarabel/feasibility", "clarabel/min_norm"])
    rows = {r["method"]: r for r in run.rows}
    bad, good = rows["clarabel/feasibility"], rows["clarabel/min_norm"]
    assert bad["status"] == "solved" and not bad["solved"] and bad["residual"] > 0.1
    assert good["solved"] and run.problems[0]["reference"] == "clarabel/min_norm"
    # the per-contact bounds alone do not catch it (1.5 times these forces stay inside them): the residual does
    assert run.times("static")["clarabel/feasibility"] == [math.inf]


def test_a_loose_solve_is_not_solved_at_the_suite_tol(monkeypatch: pytest.MonkeyPatch) -> None:
    real = cs.solve_contact

    def loose(problem, method, tol, **kw):  # type: ignore[no-untyped-def]
        return real(problem, method=method, tol=1e-2 if method == "nsgs" else tol, **kw)

    monkeypatch.setattr(cs, "solve_contact", loose)
    probs = [p for p in cs.suite_problems(["small"]) if p.name.startswith("cd_fig8")]
    run = cs.run_suite(probs, methods=["nsgs", "newton"])
    rows = {r["method"]: r for r in run.rows}
    assert rows["nsgs"]["status"] == "solved"  # solved at the 1e-2 it was given ...
    assert not rows["nsgs"]["solved"] and rows["nsgs"]["residual"] > run.tol["contact"]  # ... not at the suite's
    assert rows["newton"]["solved"] and run.problems[0]["reference"] == "newton"
    assert rows["nsgs"]["agreement"] > 1e-6


def test_ctrl_c_keeps_the_problems_finished(monkeypatch: pytest.MonkeyPatch) -> None:
    real = cs.solve_static
    calls = {"n": 0}

    def interrupt(problem, formulation, method, **kw):  # type: ignore[no-untyped-def]
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(problem, formulation=formulation, method=method, **kw)

    monkeypatch.setattr(cs, "solve_static", interrupt)
    probs = [p for p in cs.suite_problems(["small"]) if p.kind == "static"][:2]
    run = cs.run_suite(probs, methods=["clarabel/feasibility", "clarabel/min_norm"])
    assert not run.complete
    assert [p["name"] for p in run.problems] == [probs[0].name]
    assert {r["problem"] for r in run.rows} == {probs[0].name} and len(run.rows) == 2
    assert "Interrupted" in cs.markdown(run)
    assert run.problems[0]["history_plotted"]  # the residual figure shows the largest problem finished


def test_performance_profile_hand_table() -> None:
    inf = math.inf
    times = {"a": [1.0, 2.0, inf, 4.0, inf], "b": [2.0, 1.0, 3.0, inf, inf], "c": [inf] * 5}
    tau, rho = cs.performance_profile(times)
    # ratios: a = 1, 2, -, 1, -; b = 2, 1, 1, -, -; the fifth problem no one solved counts in n_p = 5
    assert tau.tolist() == [1.0, 2.0, 2.1]
    assert rho["a"].tolist() == [0.4, 0.6, 0.6]
    assert rho["b"].tolist() == [0.4, 0.6, 0.6]
    assert rho["c"].tolist() == [0.0, 0.0, 0.0]
    _, at = cs.performance_profile({"a": [1.0, 3.0], "b": [1.4, 1.0]}, taus=[1.0, 1.5, 3.0])
    assert at["a"].tolist() == [0.5, 0.5, 1.0] and at["b"].tolist() == [0.5, 1.0, 1.0]
    _, nan = cs.performance_profile({"a": [float("nan"), 0.0], "b": [1.0, 1.0]}, taus=[1.0])
    assert nan["a"].tolist() == [0.5] and nan["b"].tolist() == [0.5]  # nan: not solved; 0 s: the floor


def test_nsgs_history_is_its_own_run() -> None:
    prob = [p for p in cs.suite_problems(["small"]) if p.name.startswith("cd_fig8")][0].problem
    assert isinstance(prob, ContactProblem)
    run = cs.run_suite([p for p in cs.suite_problems(["small"]) if p.name.startswith("cd_fig8")], methods=["nsgs"])
    row = run.rows[0]
    once = solve_contact(prob, "nsgs", tol=run.tol["contact"])
    hist = row["history"]
    assert hist["iteration"][0] == 0 and hist["iteration"][-1] == once.iterations == row["iterations"]
    assert hist["residual"][0] == pytest.approx(prob.error(np.zeros(prob.n)), rel=1e-12)
    assert hist["residual"][-1] == pytest.approx(once.error_siconos, rel=1e-6)
    assert all(b > a for a, b in zip(hist["iteration"], hist["iteration"][1:]))


def _inside(ax) -> None:  # type: ignore[no-untyped-def]
    x0, x1 = sorted(ax.get_xlim())
    y0, y1 = sorted(ax.get_ylim())
    for line in ax.get_lines():
        x, y = np.asarray(line.get_xdata(), float), np.asarray(line.get_ydata(), float)
        if x.size and line.get_label().startswith("tolerance"):
            continue
        assert np.all((x >= x0 * (1 - 1e-9)) & (x <= x1 * (1 + 1e-9)))
        assert np.all((y >= y0 * (1 - 1e-9)) & (y <= y1 * (1 + 1e-9)))


def test_plot_time_vs_size() -> None:
    ax = plot_time_vs_size({"a": ([10, 100, 1000, 50], [1e-3, 1e-2, 2e-1, 3e-3], [True, True, False, True],
                                  ["fig8", "fig8", "fig8", "file.hdf5"]),
                            "b": ([10, 100], [2e-3, 5e-3], [True, True], ["fig8", "fig8"])}, title="t")
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    assert "size" in ax.get_xlabel() and "(s)" in ax.get_ylabel()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["a", "b"]
    lines = [ln for ln in ax.get_lines() if isinstance(ln, Line2D)]
    # a: the fig8 series joined (2 points), the file alone, 1 hollow; b: one series of 2
    assert sorted(len(ln.get_xdata()) for ln in lines) == [1, 1, 2, 2]
    hollow = [ln for ln in lines if ln.get_markerfacecolor() == "none"]
    assert len(hollow) == 1 and hollow[0].get_xdata()[0] == 1000
    _inside(ax)


def test_plot_residual_history() -> None:
    ax = plot_residual_history({"nsgs": ([0, 10, 20], [1.0, 1e-4, 1e-9]), "newton": ([0, 1, 2], [1.0, 1e-3, 0.0])},
                               tol=1e-8, ylabel="Coulomb error")
    assert ax.get_yscale() == "log" and ax.get_ylabel() == "Coulomb error" and "iteration" in ax.get_xlabel()
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["nsgs", "newton", "tolerance 1e-08"]
    newton = [ln for ln in ax.get_lines() if ln.get_label() == "newton"][0]
    assert np.all(np.asarray(newton.get_ydata()) > 0)  # the exact zero is drawn at the floor
    _inside(ax)


def test_plot_performance_profile() -> None:
    tau, rho = cs.performance_profile({"a": [1.0, 3.0, math.inf], "b": [2.0, 1.0, 1.0]})
    ax = plot_performance_profile(tau, rho)
    assert "τ" in ax.get_xlabel() and "fraction" in ax.get_ylabel()
    assert ax.get_ylim() == (0.0, 1.03) and ax.get_xscale() == "log"
    assert [t.get_text() for t in ax.get_legend().get_texts()] == ["a", "b"]
    b = [ln for ln in ax.get_lines() if ln.get_label() == "b"][0]
    assert np.asarray(b.get_ydata())[-1] == 1.0
    _inside(ax)


def test_cli_end_to_end(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "cmp"
    argv = ["compare", "--suite", "small", "--out", str(out), "--methods", "clarabel", "nsgs", "transfer_accel"]
    assert main(argv) == 0
    text = capsys.readouterr()
    assert "clarabel/min_norm" in text.out and "[1/" in text.err  # the table on stdout, progress on stderr
    data = json.loads((out / "compare.json").read_text())
    assert set(data) >= {"suite", "tol", "max_iter", "complete", "problems", "rows", "summary", "profile", "figures"}
    assert data["complete"] and data["suite"] == ["small"]
    assert {r["method"] for r in data["rows"]} == {"clarabel/nnls", "clarabel/feasibility", "clarabel/min_norm",
                                                   "transfer_accel/nnls", "clarabel", "nsgs"}
    for f in data["figures"]:
        assert (out / f).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert {"time_static.png", "profile_contact.png", "residual_static.png"} <= set(data["figures"])
    md = (out / "compare.md").read_text()
    assert "## static: per method" in md and "rho(2)" in md
    fclib = str(FCLIB / "LMGC_GlobalFrictionContactProblem00046.hdf5")
    assert main(["compare", "--suite", fclib, "--json", "--methods", "nsgs", "clarabel"]) == 0
    got = json.loads(capsys.readouterr().out)
    assert [p["kind"] for p in got["problems"]] == ["contact"] and got["rows"][0]["solved"]
    assert got["max_iter"]["contact"]["nsgs"] == 20000 and got["max_iter"]["static"]["clarabel"] is None


def test_the_same_file_twice_gets_two_names() -> None:
    f = str(FCLIB / "CubeH8.hdf5")
    assert [p.name for p in cs.suite_problems([f, f])] == ["CubeH8.hdf5", "CubeH8.hdf5#2"]


@pytest.mark.parametrize("argv, says", [
    (["--suite", "smal"], "no such file or folder"),
    (["--suite", "small", "--methods", "simplex"], "unknown method 'simplex'"),
    (["--suite", "small", "--tol", "-1"], "positive"),
    (["--suite", str(FCLIB / "Chute-ndof-768-nc-4-3.hdf5")], "Chute"),
    (["--out", "x"], "applies to a suite"),
])
def test_cli_errors(argv: list[str], says: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["compare", *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("contactopt compare: ") and says in err and "\n" not in err


def test_cli_bad_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bad = tmp_path / "junk.csv"
    bad.write_text("not,a\nnetwork\n")
    assert main(["compare", "--suite", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("contactopt compare: ") and "junk.csv" in err and "\n" not in err


def test_unknown_method_is_an_option_error() -> None:
    with pytest.raises(OptionError, match="available"):
        cs.check_options(["fastest"], None)


def test_a_verified_mechanism_is_the_answer_without_equilibrium() -> None:
    from contactopt.library import disk_on_slope

    net = disk_on_slope(mu=0.0)  # a frictionless disk on a slope: no static solution
    assert net.meta["expected"]["feasible"] is False
    prob = cs._static("slope", "static", "disk_on_slope()", net, None)
    run = cs.run_suite([prob], methods=["clarabel/feasibility", "clarabel/nnls", "transfer"])
    for r in run.rows:
        assert r["status"] == "infeasible" and r["solved"] and r["residual"] > 1e-3
    assert run.problems[0]["reference"] is None
