"""force_bounds: progress reports, Ctrl-C ending cleanly, and the grouped zero lower bounds."""

from __future__ import annotations

import re

import numpy as np
import pytest

from contactopt import OptionError, library
from contactopt.static import Status
from contactopt.static import bounds as bounds_mod
from contactopt.static.bounds import force_bounds


def lattice():
    return library.fig8_network(nx=6, ny=6, seed=1)


def test_progress_callable_gets_done_total_elapsed():
    net = lattice()
    seen: list[dict] = []
    b = force_bounds(net, contacts=range(10), friction=False, progress=seen.append)
    per_contact = [s for s in seen if s["done"] > 0]
    assert [s["done"] for s in per_contact] == list(range(1, 11))
    assert all(s["total"] == 10 and s["elapsed"] >= 0 and s["n_solves"] >= 1 for s in seen)
    assert per_contact[-1]["remaining"] == 0.0 and b.report.done.tolist() == list(range(10))
    assert not b.report.interrupted and b.report.status is Status.SOLVED


def test_progress_true_prints_on_stderr(monkeypatch, capsys):
    monkeypatch.setattr(bounds_mod, "PROGRESS_EVERY", 0.0)
    force_bounds(lattice(), contacts=range(3), friction=False, progress=True)
    err = capsys.readouterr().err.splitlines()
    assert re.fullmatch(r"force_bounds: 1/3 contacts, \d+ s elapsed, ~\d+ s remaining \(\d+ solves\)", err[-4])
    assert re.fullmatch(r"force_bounds: done, 3/3 contacts in [\d.]+ s \(\d+ solves\)", err[-1])
    force_bounds(lattice(), contacts=range(3), friction=False)
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("method", ["highs", "clarabel"])
def test_keyboard_interrupt_returns_the_bounds_so_far(method):
    net = lattice()
    full = force_bounds(net, friction=False, method=method)

    def stop(state):
        if state["done"] == 4:
            raise KeyboardInterrupt

    b = force_bounds(net, friction=False, method=method, progress=stop)
    rep = b.report
    assert rep.interrupted and rep.status is Status.STOPPED and "interrupted after 4 of" in rep.message
    np.testing.assert_array_equal(rep.done, np.arange(4))
    np.testing.assert_allclose(b.lo[:4], full.lo[:4], atol=1e-6)
    np.testing.assert_allclose(b.hi[:4], full.hi[:4], atol=1e-6)
    assert np.isnan(b.lo[4:]).all() and np.isnan(b.hi[4:]).all()
    # the per-bound statuses say which bounds were completed (and checked) and which were not reached
    assert set(rep.lo_status[:4]) <= {"verified", "shortcut"} and set(rep.hi_status[:4]) <= {"verified", "unbounded"}
    assert set(rep.lo_status[4:]) == {""} and set(rep.hi_status[4:]) == {""}
    assert rep.n_verified == rep.n_checked and rep.max_residual <= rep.check_tol


def test_progress_must_be_bool_or_callable():
    with pytest.raises(OptionError, match="progress must be True, False or a callable taking a dict, got 'yes'"):
        force_bounds(lattice(), friction=False, progress="yes")


@pytest.mark.parametrize("method", ["highs", "clarabel"])
def test_grouped_zero_lower_bounds_match_per_contact_minimisation(method):
    """lo = 0 from the group LP is checked against one LP per contact (scipy's linprog)."""
    from scipy.optimize import linprog

    from contactopt.static import StaticProblem
    from contactopt.static.highs_ import lp_data

    net = lattice()
    p = StaticProblem.from_network(net, False)
    b = force_bounds(p, method=method)
    assert b.report.n_shortcuts >= np.count_nonzero(b.lo == 0)
    _, _, bounds = lp_data(p)
    for a in range(0, net.n_contacts, 7):
        c = np.zeros(p.n_contacts)
        c[a] = 1.0
        res = linprog(c, A_eq=p.H, b_eq=-p.F, bounds=bounds, method="highs")
        assert res.status == 0
        assert b.lo[a] == pytest.approx(res.fun * p.f_ref, abs=2e-6 * p.f_ref)
