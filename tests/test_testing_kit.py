"""contactopt.testing: the registered cases' hand counts against contactopt, the assertions on right
and wrong answers (and their reports), and the pytest plugin (through pytester, with and without its
entry point)."""

from __future__ import annotations

import importlib
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import contactopt
from contactopt import StaticProblem, Status, force_bounds, solve_static, structure
from contactopt.errors import OptionError
from contactopt.structure import self_stress_basis
from contactopt.testing import Case, assert_admissible, assert_counts, assert_same_force_set, cases

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parent.parent
PLUGIN = "contactopt_pytest"


def solved(net, friction: bool, formulation: str = "min_norm") -> np.ndarray:
    """contactopt's forces for a feasible case (a prebuilt problem fixes the friction)."""
    res = solve_static(StaticProblem.from_network(net, friction), formulation, "clarabel", tol=1e-9)
    assert res.status is Status.SOLVED, res.message
    return res.r


# ------------------------------------------------------------- the registry
def test_registry_names_and_kinds():
    assert len(cases.CASES) == len({c.name for c in cases.CASES.values()}) >= 25
    for name, c in cases.CASES.items():
        assert isinstance(c, Case) and c.name == name
        assert name.endswith("-coulomb" if c.friction else "-frictionless")
        assert c.kinds <= set(cases.KINDS) and len(c.derivation) > 40
        assert ("feasible" in c.kinds) == c.feasible != ("infeasible" in c.kinds)
    # every family the kit promises is there, in 2D and 3D
    for kind in ("isostatic", "hyperstatic", "infeasible", "mechanism", "rattlers", "bounded", "unbounded",
                 "lattice", "one-sided", "load-path"):
        assert cases.select(kind), kind
    for dim in (2, 3):
        for friction in (False, True):
            assert cases.select("hyperstatic", dim=dim, friction=friction)
            assert cases.select("infeasible", dim=dim, friction=friction)


@cases.parametrize()
def test_hand_counts_match_structure(case):
    net = case.network()
    assert net.dim == case.dim
    s = structure(net, case.friction)
    assert (s.h, s.k, s.rattlers.tolist()) == (case.h, case.k, list(case.rattlers))
    assert_counts(net, **case.counts)


@cases.parametrize()
def test_feasibility_matches_solve_static(case):
    net = case.network()
    method = "clarabel" if case.friction and case.dim == 3 else "highs"
    res = solve_static(StaticProblem.from_network(net, case.friction), "feasibility", method)
    assert res.status is (Status.SOLVED if case.feasible else Status.INFEASIBLE), res.message
    if case.feasible:
        assert_admissible(net, res.r)
    else:
        assert res.mechanism is not None
        with pytest.raises(AssertionError, match="equilibrium: worst body"):
            assert_admissible(net, res.r)  # the best-effort forces of an infeasible load


@pytest.mark.parametrize("case", [pytest.param(c, id=c.name) for c in cases.CASES.values() if c.bounds is not None])
def test_hand_bounds_match_force_bounds(case):
    net = case.network()
    lo, hi = case.expected_bounds(net)
    b = force_bounds(StaticProblem.from_network(net, case.friction))
    assert b.report.status is Status.SOLVED
    np.testing.assert_allclose(b.lo, lo, atol=1e-6)
    np.testing.assert_array_equal(np.isinf(b.hi), np.isinf(hi))
    np.testing.assert_allclose(b.hi[np.isfinite(hi)], hi[np.isfinite(hi)], atol=1e-6)
    if np.all(lo == hi):  # determinate: the hand forces are the solution
        assert_admissible(net, lo if not case.friction else np.column_stack([lo, np.zeros((lo.size, net.dim - 1))]))


@cases.parametrize(names=[n for n, c in cases.CASES.items() if "expected" in c.network().meta])
def test_hand_counts_agree_with_the_library_labels(case):
    """Two derivations by hand: the registry's and contactopt.library's meta["expected"]."""
    exp = case.network().meta["expected"]
    if "h0" in exp:  # hole_in_load_path is labelled infeasible only
        assert (case.h, case.k) == ((exp["h1"], exp["k1"]) if case.friction else (exp["h0"], exp["k0"]))
    feasible = exp["feasible"] if case.friction else exp.get("feasible_frictionless", exp["feasible"])
    assert case.feasible == feasible


def test_select_get_and_parametrize():
    assert [c.name for c in cases.select("mechanism", dim=3)] == ["sphere_pyramid-frictionless"]
    assert {c.name for c in cases.select(("rattlers", "coulomb"))} == {"square_with_rattler-coulomb"}
    assert cases.select(names=["loaded_box-coulomb"]) == [cases.get("loaded_box-coulomb")]
    mark = cases.parametrize("isostatic", argname="c")
    assert mark.args[0] == "c" and [p.id for p in mark.args[1]] == [c.name for c in cases.select("isostatic")]
    assert all(isinstance(p.values[0], Case) for p in mark.args[1])
    with pytest.raises(OptionError, match="unknown case kind\\(s\\) 'hyperstatc'; known: feasible, isostatic"):
        cases.select("hyperstatc")
    with pytest.raises(OptionError, match="unknown case 'disk'; registered: disk_in_corner-frictionless, "):
        cases.get("disk")
    with pytest.raises(OptionError, match="no registered case has kind='rattlers', dim=3"):
        cases.parametrize("rattlers", dim=3)
    with pytest.raises(OptionError, match="case 'loaded_box-coulomb' has no closed-form force bounds; cases with "
                                          "bounds: disk_in_corner-frictionless"):
        cases.get("loaded_box-coulomb").expected_bounds()


def test_pytest_stays_an_optional_import():
    code = ("import sys; sys.modules['pytest'] = None; from contactopt.testing import cases, assert_admissible; "
            "c = cases.get('disk_in_corner-frictionless'); assert_admissible(c.network(), c.expected_bounds()[0]); "
            "print(len(cases.select('hyperstatic')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr[-2000:]
    assert int(out.stdout) == len(cases.select("hyperstatic"))


def test_docs_table_lists_the_registry():
    text = (ROOT / "docs" / "testing.md").read_text()
    rows = re.findall(r"^\| `([\w-]+)` \| (\d) \| (\w+) \| (\d+) \| (\d+) \| ([\d, ]*|-) \| (yes|no) \| (\w+|-) \|",
                      text, flags=re.M)
    assert [r[0] for r in rows] == list(cases.CASES)
    for name, dim, fr, h, k, rat, feas, bounds in rows:
        c = cases.get(name)
        assert (int(dim), fr, int(h), int(k), feas) == (c.dim, "Coulomb" if c.friction else "none", c.h, c.k,
                                                        "yes" if c.feasible else "no"), name
        assert rat == (", ".join(map(str, c.rattlers)) or "-"), name
        assert bounds == ("-" if c.bounds is None else "unbounded" if "unbounded" in c.kinds else "bounded")


# ------------------------------------------------------------- assertions: right answers pass
@cases.parametrize("hyperstatic")
def test_two_solutions_of_a_hyperstatic_case_are_one_force_set(case):
    net = case.network()
    a, b = solved(net, case.friction, "min_norm"), solved(net, case.friction, "feasibility")
    assert_admissible(net, a)
    assert_admissible(net, b, friction=case.friction)
    assert_same_force_set(net, a, b, admissible=True)


def test_any_self_stress_keeps_the_force_set():
    case = cases.get("square_packing_3-frictionless")
    net = case.network()
    r = solved(net, False)[:, 0]
    S = self_stress_basis(contactopt.equilibrium_matrix(net))
    assert S.shape[1] == case.h
    s = S @ np.random.default_rng(0).normal(size=case.h)
    assert_same_force_set(net, r, r + 5 * s)  # not admissible (tension somewhere) but the same loads
    with pytest.raises(AssertionError, match=r"r2 is not admissible .*\ncones: worst contact"):
        assert_same_force_set(net, r, r - 50 * np.abs(s).max() * s / np.abs(s).max(), admissible=True)


def test_tol_is_relative_to_the_mean_normal_force():
    net = cases.get("disk_four_walls-frictionless").network()  # floor, top, left, right; weight 1
    assert_admissible(net, [1 + 0.5e-6, 0.0, 0.0, 0.0])  # imbalance 0.5e-6 against <N> = 1
    with pytest.raises(AssertionError, match="equilibrium: worst body 2e-06 <N> > tol 1e-06"):
        assert_admissible(net, [1 + 2e-6, 0.0, 0.0, 0.0])
    # the same absolute imbalance on a 10 x larger vertical self-stress: <N> = 9.5, 5e-6 / 9.5 < 1e-6
    r = [10 + 5e-6, 9.0, 0.0, 0.0]
    assert_admissible(net, r)
    with pytest.raises(AssertionError, match="tol 1e-07 relative to <N> = 9.5 N, the mean over the 2 contacts"):
        assert_admissible(net, r, tol=1e-7)


# ------------------------------------------------------------- assertions: wrong answers fail, readably
def test_one_perturbed_contact_names_its_two_particles():
    case = cases.get("triangular_lattice_4x4-frictionless")
    net = case.network()
    r = solved(net, False)
    a = int(np.flatnonzero(~net.is_wall_contact)[5])
    i, j = net.pairs[a]
    r[a, 0] += 0.2
    with pytest.raises(AssertionError) as err:
        assert_admissible(net, r)
    msg = str(err.value)
    lines = msg.splitlines()
    assert lines[0].startswith("assert_admissible: the forces are not admissible (frictionless; tol 1e-06 relative "
                               "to <N> = ")
    assert lines[1].startswith("equilibrium: worst body ") and "(2 of 17 bodies above tol):" in lines[1]
    for b in (i, j):  # both bodies of the contact, with their positions and the unbalanced force 0.2 n
        x, y = net.positions[b]
        assert any(ln.startswith(f"  particle {b} (id {b}) at ({x:.4g}, {y:.4g}):") for ln in lines[2:4]), msg
    f = 0.2 * net.normals[a]
    assert f"force ({f[0]:.4g}, {f[1]:.4g}) N" in lines[2] + lines[3]
    assert "cones" not in msg


def test_negative_force_is_reported_per_contact():
    net = cases.get("disk_four_walls-frictionless").network()
    with pytest.raises(AssertionError) as err:
        assert_admissible(net, [1.0, 0.0, -1.0, -1.0])  # balanced: a tensile horizontal self-stress
    lines = str(err.value).splitlines()
    assert lines[1] == "cones: worst contact 1 <N> > tol 1e-06 (2 of 4 contacts above tol):"
    assert lines[2] == "  contact 2 (boundary 2 (left) - particle 0 (id 0)): 1 <N>, negative normal force; N = -1 N"
    assert lines[3].startswith("  contact 3 (boundary 3 (right)")
    assert "equilibrium" not in str(err.value)


def test_cone_violation_is_reported_with_the_friction():
    case = cases.get("disk_in_corner-coulomb")  # N1 = N2 = 1/sqrt2 + tau, T1 = -tau, T2 = tau (Case.derivation)
    net = case.network()
    lo, hi = case.expected_bounds(net)
    for tau in (hi[0] - 2 ** -0.5, lo[0] - 2 ** -0.5):  # the two ends of the cone: admissible
        assert_admissible(net, [[2 ** -0.5 + tau, -tau], [2 ** -0.5 + tau, tau]], tol=1e-9)
    tau = 2.0
    with pytest.raises(AssertionError) as err:
        assert_admissible(net, [[2 ** -0.5 + tau, -tau], [2 ** -0.5 + tau, tau]])
    msg = str(err.value)
    assert "(Coulomb cones, mu in [0.5, 0.5]; tol 1e-06 relative to <N> = 2.707 N, the mean over the 2 " in msg
    assert "cones: worst contact 0.2388 <N> > tol 1e-06 (2 of 2 contacts above tol):" in msg
    assert ("contact 0 (boundary 0 (left) - particle 0 (id 0)): 0.2388 <N>, outside the Coulomb cone; N = 2.707 N, "
            "|r_t| = 2 N, mu N = 1.354 N") in msg
    assert "equilibrium" not in msg


def test_3d_report_has_torques_and_a_loaded_wall_body():
    net = cases.get("sphere_pyramid-coulomb").network()
    r = solved(net, True)
    r[6, 1] += 0.1  # a floor contact's tangential force: the sphere's force and torque
    with pytest.raises(AssertionError, match=r"  particle 0 \(id 0\) at \(1\.155, 0, 1\): 0\.\d+ <N>; force \(.*\) N, "
                                             r"torque/R \(.*\) N"):
        assert_admissible(net, r)
    box = cases.get("loaded_box-frictionless").network()
    rb = solved(box, False)
    lid = np.flatnonzero(box.pairs[:, 0] == box.n_particles + 1)  # contacts with the lid (boundary 1)
    rb[lid, 0] *= 0.5
    with pytest.raises(AssertionError, match=r"boundary 1 \(top\) through \(0, 4\): 0\.\d+ <N>; force \(-1\) N"):
        assert_admissible(box, rb)


def test_long_reports_are_cut_and_nan_is_named():
    net = cases.get("triangular_lattice_4x4-frictionless").network()
    r = solved(net, False) + np.random.default_rng(1).uniform(0.1, 0.2, (net.n_contacts, 1))
    with pytest.raises(AssertionError, match=r"\n  \.\.\. and \d+ more$"):
        assert_admissible(net, r, n_worst=3)
    r[[4, 7], 0] = np.nan
    with pytest.raises(AssertionError, match=r"2 contacts have non-finite forces \(contacts 4, 7\)"):
        assert_admissible(net, r)


def test_different_loads_are_not_one_force_set():
    case = cases.get("three_disks_in_box-frictionless")
    net = case.network()
    r1 = solved(net, False)
    r2 = r1.copy()
    r2[1, 0] += 0.3  # contact 1 joins disks 0 and 2: H (r1 - r2) = 0.3 n on both
    with pytest.raises(AssertionError) as err:
        assert_same_force_set(net, r1, r2)
    lines = str(err.value).splitlines()
    assert lines[0] == "assert_same_force_set: the two answers are not one force set"
    assert lines[1].startswith("r1 - r2 is not a self-stress: H (r1 - r2) reaches ")
    assert "max |r1 - r2| = 0.3 N); 2 of 3 bodies above tol:" in lines[1]
    assert {ln.split(" at ")[0] for ln in lines[2:4]} == {"  particle 0 (id 0)", "  particle 2 (id 2)"}
    assert lines[4].startswith("own equilibrium residuals: r1 ") and re.search(r"r2 0\.\d+ <N>", lines[4])


def test_bad_arguments_are_one_line_errors():
    net = cases.get("disk_in_corner-coulomb").network()
    with pytest.raises(OptionError, match=r"^assert_admissible: r has shape \(3,\); expected \(2,\), \(2, 1\) "
                                          r"frictionless or \(2, 2\) with friction"):
        assert_admissible(net, np.zeros(3))
    with pytest.raises(OptionError, match=r"friction=True but r has 1 column; pass 2 columns \(normal, tangential\)"):
        assert_admissible(net, np.zeros(2), friction=True)
    with pytest.raises(OptionError, match=r"^assert_same_force_set: friction=True but r2 has 1 column"):
        assert_same_force_set(net, np.zeros((2, 2)), np.zeros(2))


def test_assert_counts_lists_what_differs():
    net = cases.get("square_with_rattler-frictionless").network()
    assert_counts(net, h=2, k=1, rattlers=[4], friction=False)
    with pytest.raises(AssertionError, match=r"^assert_counts \(frictional H\): h = 8, expected 2; rattlers = \[4\], "
                                             r"expected \[\] \(n_dof = 15, n_c m = 22, rank\(H\) = 14 by dense SVD"):
        assert_counts(cases.square_with_rattler(), h=2, rattlers=[], friction=True)


# ------------------------------------------------------------- the pytest plugin
USER_TESTS = """
import numpy as np
import pytest
from contactopt import solve_static, StaticProblem

@pytest.mark.contactopt_cases("isostatic", friction=False)
def test_solver(contactopt_case, assert_admissible, assert_same_force_set, assert_counts):
    net = contactopt_case.network()
    assert_counts(net, **contactopt_case.counts)
    r = solve_static(StaticProblem.from_network(net, False), "feasibility", "highs").r
    assert_admissible(net, r)
    assert_same_force_set(net, r, contactopt_case.expected_bounds(net)[0])

@pytest.mark.contactopt_cases(names=["disk_four_walls-frictionless"])
def test_wrong(contactopt_case, assert_admissible):
    assert_admissible(contactopt_case.network(), [0.5, 0.0, 0.0, 0.0])

def test_all(contactopt_case):
    assert contactopt_case.h >= 0
"""


def _isostatic_frictionless() -> list[str]:
    return [c.name for c in cases.select("isostatic", friction=False)]


def _check_user_run(result) -> None:
    n_all = len(cases.CASES)
    result.assert_outcomes(passed=len(_isostatic_frictionless()) + n_all, failed=1)
    out = result.stdout.str()
    for name in _isostatic_frictionless():
        assert f"test_solver[{name}] PASSED" in out
    assert "test_wrong[disk_four_walls-frictionless] FAILED" in out
    assert "AssertionError: assert_admissible: the forces are not admissible" in out
    assert "particle 0 (id 0) at (0, 0): 1 <N>; force (0, -0.5) N" in out


def _fake_install(pytester: pytest.Pytester, monkeypatch: pytest.MonkeyPatch) -> None:
    """A dist-info on sys.path declaring pyproject.toml's pytest11 entry points (an installed contactopt)."""
    eps = _declared_entry_points()
    site = pytester.mkdir("site")
    info = site / "contactopt_entrypoints-0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text("Metadata-Version: 2.1\nName: contactopt-entrypoints\nVersion: 0\n")
    (info / "entry_points.txt").write_text("[pytest11]\n" + "".join(f"{k} = {v}\n" for k, v in eps.items()))
    monkeypatch.syspath_prepend(str(site))
    monkeypatch.delenv("PYTEST_DISABLE_PLUGIN_AUTOLOAD", raising=False)


def _declared_entry_points() -> dict[str, str]:
    if sys.version_info >= (3, 11):
        import tomllib
    else:
        import tomli as tomllib
    with open(ROOT / "pyproject.toml", "rb") as f:
        return dict(tomllib.load(f)["project"]["entry-points"]["pytest11"])


def test_entry_point_is_declared_in_pyproject():
    eps = _declared_entry_points()
    assert eps == {PLUGIN: PLUGIN}  # named as its module: -p or pytest_plugins on top of the autoload is one plugin
    module = importlib.import_module(eps[PLUGIN])
    for hook in ("pytest_configure", "pytest_generate_tests", "contactopt_case", "assert_admissible",
                 "assert_same_force_set", "assert_counts"):
        assert hasattr(module, hook), hook


def test_plugin_by_option_without_autoload(pytester, monkeypatch):
    monkeypatch.setenv("PYTEST_DISABLE_PLUGIN_AUTOLOAD", "1")
    pytester.makepyfile(test_user=USER_TESTS)
    _check_user_run(pytester.runpytest("-p", PLUGIN, "-v"))
    # without the plugin the fixtures do not exist
    result = pytester.runpytest("-v")
    assert "fixture 'contactopt_case' not found" in result.stdout.str()


@pytest.mark.parametrize("how", ["autoload", "autoload and -p", "autoload and pytest_plugins"])
def test_plugin_through_its_entry_point(pytester, monkeypatch, how):
    _fake_install(pytester, monkeypatch)
    pytester.makepyfile(test_user=USER_TESTS)
    args = ["-v"]
    if how == "autoload and -p":
        args += ["-p", PLUGIN]
    if how == "autoload and pytest_plugins":
        pytester.makeconftest(f"pytest_plugins = [{PLUGIN!r}]")
    _check_user_run(pytester.runpytest(*args))


def test_plugin_can_be_disabled(pytester, monkeypatch):
    _fake_install(pytester, monkeypatch)
    pytester.makepyfile(test_user=USER_TESTS)
    assert "fixture 'contactopt_case' not found" in pytester.runpytest("-p", f"no:{PLUGIN}").stdout.str()


def test_plugin_marker_is_declared_and_an_empty_selection_is_an_error(pytester, monkeypatch):
    monkeypatch.setenv("PYTEST_DISABLE_PLUGIN_AUTOLOAD", "1")
    pytester.makepyfile(test_empty="""
import pytest

@pytest.mark.contactopt_cases("rattlers", dim=3)
def test_none(contactopt_case):
    pass
""")
    result = pytester.runpytest("-p", PLUGIN, "test_empty.py")
    assert result.ret != 0
    assert ("test_empty.py::test_none: @pytest.mark.contactopt_cases('rattlers', dim=3) selects no registered case"
            in result.stdout.str() + result.stderr.str())
    markers = pytester.runpytest("-p", PLUGIN, "--markers").stdout.str()
    assert "@pytest.mark.contactopt_cases(kind=None, dim=None, friction=None, names=None):" in markers


def test_loading_the_plugin_does_not_import_contactopt():
    """Every pytest run where contactopt is installed loads the plugin: it must not import the package."""
    import subprocess

    code = f"import sys, {PLUGIN}; print('contactopt' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "False"
