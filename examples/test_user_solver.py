"""Testing your own force solver with contactopt.testing.

A researcher has written a frictionless static force solver -- here a dozen
lines of non-negative least squares on the equilibrium matrix, ``min ||H r + F||``
over ``r >= 0`` (scipy's Lawson--Hanson ``nnls``) -- and wants to know that it
is right on networks whose answers are known by hand. contactopt's pytest
plugin gives every test the fixture ``contactopt_case`` (the test runs once
per registered case, narrowed by ``@pytest.mark.contactopt_cases``) and the
assertions ``assert_admissible`` (equilibrium and cones, with a report of the
worst bodies and contacts when it fails) and ``assert_same_force_set`` (two
answers differ only by a self-stress). Run it with::

    python -m pytest examples/test_user_solver.py -v

(an installed contactopt registers the plugin with pytest; in a source
checkout that is not installed, add ``-p contactopt_pytest``), and make
``my_forces`` return ``1.01 * r`` to see the reports of a wrong answer.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import nnls

from contactopt import ContactNetwork, equilibrium_matrix, load_vector, solve_static

TOL = 1e-8


def my_forces(network: ContactNetwork) -> tuple[np.ndarray, float]:
    """The user's solver: frictionless normal forces r >= 0 minimising ||H r + F||, and that minimum.

    H is scaled column by column (unit columns) for the active-set solve; the
    minimum is in force units, 0 for a load that the contacts can balance.
    """
    H = equilibrium_matrix(network, friction=False).toarray()
    F = load_vector(network, friction=False)
    norms = np.linalg.norm(H, axis=0)
    y, _ = nnls(H / norms, -F, maxiter=50 * H.shape[1])
    r = np.clip(y / norms, 0.0, None)
    return r, float(np.linalg.norm(H @ r + F))


@pytest.mark.contactopt_cases("feasible", friction=False)
def test_my_solver_balances_every_feasible_case(contactopt_case, assert_admissible):
    net = contactopt_case.network()
    r, _ = my_forces(net)
    assert_admissible(net, r, tol=TOL)


@pytest.mark.contactopt_cases("infeasible", friction=False)
def test_my_solver_leaves_infeasible_loads_unbalanced(contactopt_case, assert_admissible):
    net = contactopt_case.network()
    r, residual = my_forces(net)
    assert residual > 1e-3 * np.abs(load_vector(net)).max()
    with pytest.raises(AssertionError, match="equilibrium: worst body"):
        assert_admissible(net, r)


@pytest.mark.contactopt_cases("hyperstatic", friction=False)
def test_my_forces_and_contactopts_differ_by_a_self_stress(contactopt_case, assert_same_force_set):
    """A hyperstatic network has many answers; any two balance the same loads."""
    net = contactopt_case.network()
    r, _ = my_forces(net)
    theirs = solve_static(net, "min_norm", "clarabel", friction=False, tol=1e-10).r
    assert_same_force_set(net, r, theirs, tol=TOL, admissible=True)


@pytest.mark.contactopt_cases("feasible", friction=False)
def test_my_forces_lie_inside_the_hand_bounds(contactopt_case):
    """Where the registry knows every force's range in closed form (isostatic cases: the force itself)."""
    if contactopt_case.bounds is None:
        pytest.skip("no closed-form bounds for this case")
    net = contactopt_case.network()
    r, _ = my_forces(net)
    lo, hi = contactopt_case.expected_bounds(net)
    assert np.all(r >= lo - 1e-9) and np.all(r <= hi + 1e-9)
