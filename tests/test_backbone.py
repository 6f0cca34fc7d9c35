"""The load-bearing backbone of a packing with no static solution (issue 15).

Cases with answers known by hand: a balanced pile plus a disk on a steep
frictionless slope (the disk goes, with too few contacts); a network plus a
disk hanging from a ceiling (it would need tension); a disk pushed into a
corner that only friction above mu could hold; a feasible packing (nothing
removed). Real data: the LAMMPS 2D periodic sample solved frictionless (its
425-particle mechanism is every particle with a contact) and the LIGGGHTS pile
dumped while it was still settling.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import contactopt as co
from contactopt import ContactNetwork, Wall, library
from contactopt.errors import OptionError
from contactopt.static import Status
from contactopt.static.backbone import REASONS, backbone, particle_subnetwork

DATA = Path(__file__).parent / "data"
METHODS = ("slack", "peel", "milp")


def _pile_and_slope(angle_deg: float = 60.0) -> ContactNetwork:
    """``library.three_disks_in_box`` (balanced) plus a unit disk on a frictionless slope far from it."""
    pile = library.three_disks_in_box(mu=0.0)
    t = np.deg2rad(angle_deg)
    n = np.array([-np.sin(t), np.cos(t)])
    base = np.array([10.0, 0.0])
    walls = [*pile.boundaries, Wall(base, n, name="slope")]
    n_p = pile.n_particles + 1
    pairs = [[i + (1 if i >= pile.n_particles else 0), j] for i, j in pile.pairs.tolist()] + [[n_p + 3, 3]]
    return ContactNetwork(np.vstack([pile.positions, base + n]), [1.0] * n_p, pairs, masses=[1.0] * n_p,
                          boundaries=walls, loads=[[0.0, -1.0]] * n_p)


def _hanging() -> ContactNetwork:
    floor = Wall([0.0, 0.0], [0.0, 1.0], name="floor")
    ceiling = Wall([0.0, 3.0], [0.0, -1.0], name="ceiling")
    return ContactNetwork([[0.0, 1.0], [3.0, 2.0]], [1.0, 1.0], [[2, 0], [3, 1]], boundaries=[floor, ceiling],
                          loads=[[0.0, -1.0], [0.0, -1.0]])


def _corner(mu: float) -> ContactNetwork:
    """A unit disk on a floor against a wall on its right, loaded left and down by (-0.5, -1).

    Balance needs the floor's friction to push it right, and the torque of that
    friction is balanced only by friction on the wall: |T_wall| / N_wall =
    (0.5 + N_wall) / N_wall > 1, so no mu <= 1 holds it; with unlimited
    friction and compressive normals it is static.
    """
    floor = Wall([0.0, 0.0], [0.0, 1.0], name="floor")
    right = Wall([2.0, 0.0], [-1.0, 0.0], name="right")
    return ContactNetwork([[1.0, 1.0]], [1.0], [[1, 0], [2, 0]], boundaries=[floor, right],
                          loads=[[-0.5, -1.0]], mu=mu)


@pytest.mark.parametrize("method", METHODS)
def test_pile_plus_disk_on_frictionless_slope(method):
    net = _pile_and_slope()
    assert co.solve_static(net, "feasibility", friction=False).status is Status.INFEASIBLE
    bb = backbone(net, friction=False, method=method)
    assert bb.status is Status.SOLVED
    assert bb.kept.tolist() == [True, True, True, False]
    assert bb.reasons == {3: "too_few_contacts"}
    assert bb.kept_contacts.sum() == 7 and not bb.kept_contacts[-1]
    # the missing force is the weight's component along the slope, sin(60 deg)
    assert bb.missing[3] == pytest.approx(np.sin(np.deg2rad(60.0)), rel=1e-5)
    # the backbone's forces are those of the pile alone
    alone = co.solve_static(library.three_disks_in_box(mu=0.0), "min_norm", friction=False)
    assert bb.result is not None and bb.result.success
    np.testing.assert_allclose(bb.result.r, alone.r, rtol=1e-5, atol=1e-7)
    assert bb.forces.shape == (8, 1) and bb.forces[-1, 0] == 0.0


@pytest.mark.parametrize("method", METHODS)
def test_contact_that_would_need_tension(method):
    bb = backbone(_hanging(), friction=False, method=method)
    assert bb.kept.tolist() == [True, False]
    assert bb.reasons == {1: "needs_tension"}
    assert bb.result is not None and bb.result.r[:, 0] == pytest.approx([1.0])


def test_friction_saturated_and_enough_friction():
    bb = backbone(_corner(0.3), friction=True)
    assert bb.reasons == {0: "friction_saturated"} and bb.n_kept == 0
    assert backbone(_corner(1.5), friction=True).removed.size == 0


def test_disk_on_frictional_slope_rolls_too_few_contacts():
    # one contact balances neither the weight's moment nor (frictionless) its slope component
    for mu in (0.0, 0.5):
        bb = backbone(library.disk_on_slope(30.0, mu), friction=mu > 0)
        assert bb.reasons == {0: "too_few_contacts"}


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("friction", [False, True])
def test_feasible_packing_is_its_own_backbone(method, friction):
    net = library.random_network(n=16, dim=2, seed=0, mu=0.4, load="consistent", friction_load=friction)
    bb = backbone(net, friction=friction, method=method)
    assert bb.status is Status.SOLVED
    assert bb.removed.size == 0 and bb.kept_contacts.all() and bb.reasons == {}
    assert bb.result is not None and bb.result.success
    assert bb.subnetwork.n_particles == net.n_particles


def test_lammps_2d_frictionless_has_no_load_bearing_part():
    # frictionless, the LAMMPS sample's mechanism moves all 425 particles that have a contact;
    # a periodic cell carries stress only through a spanning network, and no subset of them
    # has one: the exact program proves it (its bound is the 75 contact-free particles)
    net = co.read(DATA / "lammps_2d_N500")
    res = co.solve_static(net, "feasibility", friction=False)
    assert res.status is Status.INFEASIBLE and res.mechanism.moving_particles.size == 425
    has_contact = np.zeros(net.n_particles, dtype=bool)
    has_contact[net.pairs.ravel()] = True
    exact = backbone(net, friction=False, method="milp")
    assert exact.upper_bound == 75 and exact.n_kept == 75
    assert np.array_equal(exact.kept, ~has_contact)
    for method in ("slack", "peel"):
        bb = backbone(net, friction=False, method=method, refine=False)
        assert bb.status is Status.SOLVED and bb.n_kept == 75 and bb.kept_contacts.sum() == 0
        assert set(bb.reasons.values()) <= set(REASONS) - {"friction_saturated"}
        assert bb.load_share() == pytest.approx(1.0)
    # with its own friction the sample is static: nothing removed
    assert backbone(net).removed.size == 0


def test_fixed_cell_stress_with_zero_loads_has_no_backbone():
    net = co.read(DATA / "lammps_2d_N500")
    bb = backbone(net, friction=False, cell_stress="fixed")
    assert bb.status is Status.INFEASIBLE and bb.n_kept == 0
    assert "monotone" in bb.message


def test_particle_subnetwork_keeps_loads_contacts_and_carried_stress():
    net = co.read(DATA / "lammps_2d_N500")
    keep = np.arange(net.n_particles) < 300
    sub, idx = particle_subnetwork(net, keep, cell_stress="carried")
    assert sub.n_particles == 300
    ends = net.pairs[idx]
    assert np.all(ends < 300)
    np.testing.assert_allclose(sub.forces, net.forces[idx])
    full, _ = particle_subnetwork(net, np.ones(net.n_particles, dtype=bool), cell_stress="carried")
    np.testing.assert_allclose(full.cell.stress, net.cell.stress, rtol=1e-9)


def test_summary_statistics_and_text():
    net = _pile_and_slope().with_forces(np.ones((8, 1)))
    bb = backbone(net, friction=False)
    s = bb.summary()
    assert s["n_kept"] == 3 and s["n_removed"] == 1 and s["n_contacts_removed"] == 1
    assert s["reason_counts"]["too_few_contacts"] == 1
    assert s["load_share_removed"] == pytest.approx(1 / 8)
    assert set(s["statistics"]) == {"with", "without"}
    assert "kept 3 of 4 particles" in str(bb)


def test_bad_input_messages():
    net = _hanging()
    with pytest.raises(OptionError, match="unknown method 'greedy'; available: slack, peel, milp"):
        backbone(net, method="greedy")
    with pytest.raises(OptionError, match="cell_stress must be 'carried' or 'fixed'"):
        backbone(net, cell_stress="free")
    with pytest.raises(OptionError, match="friction=True"):
        backbone(net, friction=True)


def test_liggghts_pile_dumped_while_settling():
    # tests/data/liggghts_settling_3d: 250 spheres poured into a box under gravity, dumped at step
    # 70 000 of the settling (README there); the frictional problem is infeasible with a mechanism of
    # 93 particles, yet 245 of them form a static backbone (the exact program's optimum, docs/backbone.md)
    net = co.read(DATA / "liggghts_settling_3d")
    res = co.solve_static(net, "feasibility")
    assert res.status is Status.INFEASIBLE and res.mechanism.moving_particles.size == 93
    bb = backbone(net, refine=False)
    assert bb.status is Status.SOLVED and bb.n_kept == 245 and bb.kept_contacts.sum() == 567
    assert sorted(net.ids[bb.removed].tolist()) == [123, 128, 134, 175, 194]
    assert set(bb.reasons.values()) == {"too_few_contacts"}
    assert bb.result.success and bb.result.equilibrium_residual() <= 1e-6
    assert 0.002 < bb.load_share() < 0.003
    st = bb.statistics()
    assert st["with"]["n"] == 576 and st["without"]["n"] <= 567
    from contactopt.plotting import plot_backbone

    ax = plot_backbone(bb)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels == ["too few contacts (5)"] and "245 of 250 particles kept" in ax.get_title()
    # the particles the file's own forces leave most unbalanced are among those removed
    worst = [name for name, _ in net.meta["static_imbalance"]["worst"][:3]]
    assert all(f"(id {i})" in " ".join(worst) for i in (128, 134, 123))


def test_loaded_wall_that_nothing_can_carry_has_no_backbone():
    # frictionless, the top load of library.hole_in_load_path cannot reach the floor, and the loaded
    # wall is never relaxed: no set of particles is static
    net = library.hole_in_load_path()
    for method in METHODS:
        bb = backbone(net, friction=False, method=method)
        assert bb.status is Status.INFEASIBLE and bb.n_kept == 0, method


def test_cli_solve_and_analyse_backbone(tmp_path, capsys):
    import json

    from contactopt.cli import main

    fig = tmp_path / "bb.png"
    out = tmp_path / "bb.npz"
    assert main(["solve", str(DATA / "lammps_2d_N500"), "--no-friction", "--no-structure", "--backbone",
                 "--backbone-figure", str(fig), "--backbone-out", str(out), "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)["backbone"]
    assert rep["n_kept"] == 75 and rep["n_removed"] == 425 and rep["n_contacts_kept"] == 0
    assert rep["figure"] == str(fig) and fig.stat().st_size > 0
    assert main(["solve", str(DATA / "liggghts_settling_3d"), "--formulation", "feasibility", "--no-structure",
                 "--backbone", "--backbone-out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "kept 245 of 250 particles" in text and "too few contacts: 5 (ids" in text
    assert co.read(out).n_particles == 245
    assert main(["analyse", str(DATA / "lammps_2d_N500"), "--backbone", "--n-boot", "10",
                 "--figures", str(tmp_path / "figs")]) == 0
    text = capsys.readouterr().out
    assert "particles kept / removed" in text and "500 / 0 of 500" in text
    assert (tmp_path / "figs" / "backbone.png").stat().st_size > 0
