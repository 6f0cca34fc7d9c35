"""friction=None: the static entry points use the friction the network's source gives.

Coulomb cones when the network's mu > 0 came from a source (a file, a parameter
file, an argument), frictionless otherwise; friction=True without a source of
mu is an OptionError naming the reader's ``mu=`` option; a prebuilt
StaticProblem fixes the friction.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from contactopt import OptionError, equilibrium_matrix, force_bounds, library, load_vector, read, solve_static
from contactopt.static import StaticProblem, Status
from contactopt.static.ensemble import sample_forces
from contactopt.static.spread import transfer_spread

SAMPLE = "tests/data/lammps_2d_N500"
NO_MU = [f"{SAMPLE}/particles.dump", f"{SAMPLE}/contacts.dump"]  # the same dumps without params.json


def test_dem_sample_with_params_json_is_frictional_and_solved_by_clarabel():
    net = read(SAMPLE)
    assert net.friction_source == "params.json" and np.all(net.mu == 0.4)
    res = solve_static(net, method="clarabel")
    assert res.friction and res.r.shape == (net.n_contacts, 2)
    assert res.status is Status.SOLVED, res.message
    # the record says what was used, and the forces balance the network's own frictional H and F
    s = res.summary()
    assert (s["friction"], s["friction_source"], s["method"], s["r_source"]) == (True, "params.json", "clarabel",
                                                                                  "clarabel")
    resid = equilibrium_matrix(net, True) @ res.r.ravel() + load_vector(net, True)
    assert np.abs(resid).max() <= 1e-6 * res.mean_normal
    assert np.all(np.linalg.norm(res.r[:, 1:], axis=1) <= 0.4 * res.r[:, 0] + 1e-6 * res.mean_normal)
    assert "frictional, mu from params.json" in str(res)


def test_same_dumps_without_mu_are_frictionless_and_refuse_friction():
    net = read(NO_MU)
    assert net.friction_source is None and net.meta["mu_source"].startswith("default")
    res = solve_static(net, method="clarabel")
    assert not res.friction and res.r.shape == (net.n_contacts, 1)
    assert res.summary()["friction_source"] is None
    with pytest.raises(OptionError, match=r"solve_static: friction=True \(--friction\) but the network read from .*particles\.dump"
                                          r".*has no friction coefficient.*contactopt\.read\(path, mu=0\.4\) "
                                          r"\(command line: --option mu=0\.4\)"):
        solve_static(net, friction=True)
    with pytest.raises(OptionError, match=r"force_bounds: friction=True .*mu="):
        force_bounds(net, contacts=[0], friction=True)
    # mu given to the reader: frictional by default
    assert solve_static(read(NO_MU, mu=0.4), method="clarabel").friction


def test_python_built_network_with_mu_is_frictional_by_default():
    net = library.disk_in_corner()  # mu = 0.5, given as an argument
    assert net.friction_source == "argument"
    assert solve_static(net, "feasibility", "clarabel").r.shape == (2, 2)
    assert solve_static(net, "feasibility", "clarabel", friction=False).r.shape == (2, 1)
    b = force_bounds(net)
    assert b.report.friction and b.report.friction_source == "argument"
    assert not force_bounds(net, friction=False).report.friction
    zero = library.disk_in_corner(mu=0.0)
    assert zero.friction_source is None and not solve_static(zero, "feasibility", "clarabel").friction
    with pytest.raises(OptionError, match="its mu is 0 on every contact.*mu="):
        solve_static(zero, friction=True)


def test_prebuilt_problem_fixes_friction():
    net = library.disk_in_corner()
    frictional = StaticProblem.from_network(net, True)
    assert solve_static(frictional, "feasibility", "clarabel").friction
    assert solve_static(frictional, "feasibility", "clarabel", friction=True).friction
    with pytest.raises(OptionError, match=r"solve_static: friction=False but the prebuilt StaticProblem is "
                                          r"frictional; pass friction=None"):
        solve_static(frictional, "feasibility", "clarabel", friction=False)
    frictionless = StaticProblem.from_network(net, False)
    with pytest.raises(OptionError, match="force_bounds: friction=True but the prebuilt StaticProblem is frictionless"):
        force_bounds(frictionless, friction=True)
    with pytest.raises(OptionError, match="transfer_spread: friction=True but the prebuilt StaticProblem"):
        transfer_spread(frictionless, friction=True)
    with pytest.raises(OptionError, match="sample_forces: friction=True but the prebuilt StaticProblem"):
        sample_forces(frictionless, friction=True)


def test_spread_and_ensemble_follow_the_network():
    net = library.square_packing(2)  # mu = 0.5 from the argument: 2D Coulomb cones
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        rep = transfer_spread(net, n_starts=1, orders=("natural",), bounds=False)
    assert rep.forces.shape == (1, net.n_contacts)
    ens = sample_forces(library.disk_in_corner(), n_samples=3)
    assert ens.samples.shape[2] == 2  # frictional: (r_n, r_t) per contact
    with pytest.raises(OptionError, match=r"3D Coulomb cones are not polyhedral.*friction=False"):
        sample_forces(library.sphere_in_corner())


def test_self_stress_follows_the_network():
    from contactopt.static.nullspace import self_stress

    net = library.disk_four_walls()  # mu = 0.5 from the argument: frictional count, h = 5 (DESIGN section 2)
    assert self_stress(net).h == 5 and self_stress(net, friction=False).h == 2
    assert self_stress(library.disk_four_walls(mu=0.0)).h == 2
