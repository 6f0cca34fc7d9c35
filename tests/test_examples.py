"""The example scripts run to completion (each prints its figures of merit)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


@pytest.mark.parametrize("script, expect", [
    ("infeasible_mechanism.py", "infeasible"),
    ("hyperstatic_bounds.py", "ensemble"),
    ("read_dem_packing.py", "nearest admissible"),
    ("contact_force_bounds.py", "self-stress"),
    ("weak_strong_sheared.py", "weak network"),
    ("conventions_picture.py", "H r + F"),
])
def test_example_runs(script: str, expect: str, tmp_path: Path) -> None:
    args = [sys.executable, str(EXAMPLES / script)]
    if script == "infeasible_mechanism.py":
        args += ["--out", str(tmp_path)]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run(args, capture_output=True, text=True, timeout=300, cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert expect in proc.stdout
    if script == "infeasible_mechanism.py":
        assert (tmp_path / "mechanism.png").stat().st_size > 0



def test_user_solver_example_passes_under_pytest(tmp_path: Path) -> None:
    """examples/test_user_solver.py: a user's solver tested with the contactopt.testing plugin, one test per
    frictionless case of each selection (the hand-bounds test skips the cases without closed-form bounds)."""
    from contactopt.testing import cases

    feasible = cases.select("feasible", friction=False)
    with_bounds = sum(c.bounds is not None for c in feasible)
    passed = (len(feasible) + len(cases.select("infeasible", friction=False))
              + len(cases.select("hyperstatic", friction=False)) + with_bounds)
    args = [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "contactopt_pytest",
            str(EXAMPLES / "test_user_solver.py")]
    proc = subprocess.run(args, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert f"{passed} passed, {len(feasible) - with_bounds} skipped" in proc.stdout


README = EXAMPLES.parent / "README.md"


def test_readme_tour_runs(tmp_path: Path) -> None:
    """The README's Python tour, as written there, runs and prints what its comments say."""
    text = README.read_text()
    tour = text.split("## A short tour", 1)[1].split("```python", 1)[1].split("```", 1)[0]
    env = {**os.environ, "MPLBACKEND": "Agg"}
    proc = subprocess.run([sys.executable, "-c", tour], capture_output=True, text=True, timeout=600, cwd=tmp_path,
                          env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = proc.stdout
    assert "ContactNetwork(dim=2, n_particles=2400" in out
    assert "rank(H) =" in out and "force indeterminacy h =" in out
    assert "infeasible" in out  # the disk on a slope has no static solution


@pytest.mark.parametrize("script", sorted(p.name for p in EXAMPLES.glob("fig*.py")))
def test_figure_example_reproduces_its_figure(script: str) -> None:
    """One script per figure of the paper (run in full by the slow ``reproduce all`` test): it names a
    figure ``contactopt reproduce`` knows, the one of its file name, under a gallery title."""
    import ast

    from contactopt.reproduce import FIGURES

    tree = ast.parse((EXAMPLES / script).read_text())
    doc = ast.get_docstring(tree) or ""
    title, underline = doc.splitlines()[:2]
    assert title.startswith("Fig. ") and underline == "=" * len(title)
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and getattr(n.func, "id", "") == "reproduce"]
    assert len(calls) == 1
    figure = calls[0].args[0].value  # type: ignore[attr-defined]
    assert figure in FIGURES and script.startswith(figure + "_")
    assert len(FIGURES) - 1 == len(list(EXAMPLES.glob("fig*.py")))  # every figure but eq89 has its script
