"""transfer_spread: how the relaxation's answer depends on its start and sweep order."""

from __future__ import annotations

import numpy as np
import pytest

from contactopt import OptionError, equilibrium_matrix, load_vector
from contactopt.assembly import dof_map
from contactopt.library import disk_in_corner, fig8_network, hole_in_load_path, square_packing, three_disks_in_box
from contactopt.static import Status
from contactopt.static.bounds import force_bounds
from contactopt.static.spread import transfer_spread


def test_hyperstatic_lattice_spreads_inside_the_bounds():
    net = fig8_network(nx=6, ny=6, seed=1)
    rep = transfer_spread(net, n_starts=3, orders=("natural", "reversed", "coloring"))
    assert len(rep.runs) == 9 and rep.converged.all()
    # every run balances the network: H r + F recomputed from the network's own H and F, per body
    H, F = equilibrium_matrix(net, False), load_vector(net, False)
    body = dof_map(net, False).body
    for row in rep.forces:
        assert np.all(row >= 0) and row.max() > 0
        resid = H @ row + F
        per_body = np.sqrt(np.bincount(body[body >= 0], weights=resid[body >= 0] ** 2))
        assert per_body.max() <= 1e-8 * row[row > 0].mean() * (1 + 1e-6)
    assert rep.outside == 0
    lo, hi = force_bounds(net)
    np.testing.assert_allclose(rep.bounds_lo, lo)
    assert np.all(rep.run_lo >= lo - 1e-6 * rep.mean_normal) and np.all(rep.run_hi <= hi + 1e-6 * rep.mean_normal)
    # the answer depends on the start: some contacts vary, but the runs do not cover the whole range
    assert rep.spread.max() > 1e-2 * rep.mean_normal
    cov = rep.coverage
    assert cov is not None and np.nanmax(cov) <= 1 + 1e-6
    s = rep.summary()
    assert s["n_converged"] == 9 and s["outside_bounds"] == 0 and 0 < s["mean_coverage"] <= 1


def test_isostatic_case_has_no_spread():
    rep = transfer_spread(disk_in_corner(), n_starts=3, friction=False)
    assert rep.converged.all()
    assert rep.spread.max() <= 1e-7 * rep.mean_normal
    np.testing.assert_allclose(rep.run_lo, 2 ** -0.5, atol=1e-7)


def test_unbounded_and_frictional_cases_report_inf_bounds():
    rep = transfer_spread(three_disks_in_box(), friction=True, n_starts=2, orders=("natural", "random"))
    assert rep.converged.all() and rep.outside == 0
    assert rep.bounds_hi is not None and np.isinf(rep.bounds_hi).any()
    assert rep.summary()["n_unbounded"] == int(np.isinf(rep.bounds_hi).sum())


def test_spread_without_bounds_and_infeasible():
    rep = transfer_spread(square_packing(2, mu=0.0), n_starts=2, orders=("natural",), bounds=False)
    assert rep.bounds_lo is None and rep.coverage is None and "bounds=False" in rep.bounds_message
    bad = transfer_spread(hole_in_load_path(), n_starts=2, orders=("natural",))
    assert all(s is Status.INFEASIBLE for s in bad.status)
    assert bad.bounds_lo is None and "no run reached equilibrium" in bad.bounds_message
    assert np.isnan(bad.run_lo).all()


def test_random_starts_are_seeded():
    a = transfer_spread(square_packing(3, mu=0.0), n_starts=3, orders=("random",), seed=7, bounds=False)
    b = transfer_spread(square_packing(3, mu=0.0), n_starts=3, orders=("random",), seed=7, bounds=False)
    c = transfer_spread(square_packing(3, mu=0.0), n_starts=3, orders=("random",), seed=8, bounds=False)
    np.testing.assert_array_equal(a.forces, b.forces)
    assert np.abs(a.forces - c.forces).max() > 1e-6


def test_bad_arguments():
    net = disk_in_corner()
    with pytest.raises(OptionError, match="n_starts must be a positive integer, got 0"):
        transfer_spread(net, n_starts=0)
    with pytest.raises(OptionError, match="orders must be a non-empty tuple of natural, reversed, random, coloring"):
        transfer_spread(net, orders=("spiral",))
    with pytest.raises(OptionError, match="method must be 'transfer' or 'transfer_accel', got 'clarabel'"):
        transfer_spread(net, method="clarabel")
