"""Moreau--Jean steps against closed-form mechanics: impacts, resting columns, rolling and sliding."""

from __future__ import annotations

import math

import numpy as np
import pytest

from contactopt import ContactNetwork, OptionError, Wall
from contactopt.contact.stepping import cd_step

G = 9.81


def _floor(normal=(0.0, 1.0)) -> Wall:
    return Wall([0.0, 0.0], list(normal), name="floor")


@pytest.mark.parametrize("e_n", [0.0, 0.5, 1.0])
def test_dropped_disk_rebounds_at_e_n_times_the_impact_speed(e_n):
    dt = 1e-3
    net = ContactNetwork([[0.0, 0.5 + 0.02]], [0.5], None, masses=[1.0], boundaries=[_floor()],
                         loads=[[0.0, -G]], velocities=[[0.0, -1.0]])
    step = None
    for _ in range(200):
        before = float(net.velocities[0, 1])
        step = cd_step(net, dt, e_n=e_n, method="lemke" if e_n else "nsgs", previous=step)
        net = step.network
        if step.result is not None:  # the impact step
            assert step.result.status.value == "solved"
            assert float(net.velocities[0, 1]) == pytest.approx(-e_n * before, rel=1e-9, abs=1e-12)
            break
    else:
        pytest.fail("no impact")


def test_column_of_disks_at_rest_carries_the_weights():
    dt = 1e-3
    x = [[0.0, 0.5], [0.0, 1.5], [0.0, 2.5]]
    net = ContactNetwork(x, [0.5] * 3, None, masses=[1.0, 2.0, 3.0], boundaries=[_floor()],
                         loads=[[0.0, -G], [0.0, -2 * G], [0.0, -3 * G]])
    step = cd_step(net, dt, method="nsgs", tol=1e-12)
    out = step.network
    assert out.n_contacts == 3
    got = {tuple(p): float(f) for p, f in zip(out.pairs.tolist(), out.forces[:, 0])}
    assert got[(3, 0)] == pytest.approx(6 * G, rel=1e-9)  # floor carries all three
    assert got[(0, 1)] == pytest.approx(5 * G, rel=1e-9)
    assert got[(1, 2)] == pytest.approx(3 * G, rel=1e-9)
    assert np.abs(out.velocities).max() < 1e-12  # nothing moves


@pytest.mark.parametrize("angle, mu, rolls", [(20.0, 0.5, True), (60.0, 0.2, False)])
def test_disk_on_a_slope_rolls_or_slides(angle, mu, rolls):
    th = math.radians(angle)
    n = np.array([-math.sin(th), math.cos(th)])
    R, mass, dt, steps = 0.1, 2.0, 1e-3, 200
    net = ContactNetwork([R * n], [R], None, masses=[mass], inertia=[0.5 * mass * R * R],
                         boundaries=[Wall([0.0, 0.0], n, name="slope")], loads=[[0.0, -mass * G]])
    step = None
    for _ in range(steps):
        step = cd_step(net, dt, mu=mu, method="nsgs", tol=1e-12, previous=step)
        net = step.network
    t = np.array([-n[1], n[0]])  # the contact tangent, (-cos, -sin): down the slope
    a = float(net.velocities[0] @ t) / (steps * dt)
    want = (2.0 / 3.0) * G * math.sin(th) if rolls else G * (math.sin(th) - mu * math.cos(th))
    assert a == pytest.approx(want, rel=1e-6)
    # the contact point (lever -R n) moves at v.t - omega R along t: zero when rolling
    slip = float(net.velocities[0] @ t) - float(net.spins[0, 0]) * R
    if rolls:
        assert abs(slip) < 1e-9 * abs(a * steps * dt)
    else:
        assert slip > 0.1 * abs(a * steps * dt)
    assert abs(float(net.velocities[0] @ n)) < 1e-9  # stays on the slope


def test_bad_step_options():
    net = ContactNetwork([[0.0, 0.5]], [0.5], None, boundaries=[_floor()])
    with pytest.raises(OptionError, match=r"theta must be in \[0.5, 1\]"):
        cd_step(net, 1e-3, theta=0.2)
    with pytest.raises(OptionError, match="dt must be a positive number"):
        cd_step(net, -1.0)


def test_sphere_on_a_slope_rolls_at_five_sevenths():
    th = math.radians(25.0)
    n = np.array([-math.sin(th), 0.0, math.cos(th)])
    R, mass, dt, steps, mu = 0.1, 1.5, 1e-3, 150, 0.3  # tan 25 = 0.47 <= 7/2 mu = 1.05: rolls
    net = ContactNetwork([R * n], [R], None, masses=[mass], inertia=[0.4 * mass * R * R],
                         boundaries=[Wall([0.0, 0.0, 0.0], n, name="slope")], loads=[[0.0, 0.0, -mass * G]])
    step = None
    for _ in range(steps):
        step = cd_step(net, dt, mu=mu, method="nsgs", tol=1e-12, previous=step)
        net = step.network
    down = np.array([-math.cos(th), 0.0, -math.sin(th)])
    a = float(net.velocities[0] @ down) / (steps * dt)
    assert a == pytest.approx(5.0 / 7.0 * G * math.sin(th), rel=1e-6)
    # rolling: the contact point (lever -R n) is at rest
    v_contact = net.velocities[0] + np.cross(net.spins[0], -R * n)
    assert np.linalg.norm(v_contact) < 1e-9 * abs(a * steps * dt)


@pytest.mark.parametrize("dim, ratio", [(2, 2.0 / 3.0), (3, 5.0 / 7.0)])
def test_launched_without_spin_it_slides_at_mu_g_then_rolls(dim, ratio):
    R, mass, mu, v0, dt = 0.1, 1.0, 0.4, 2.0, 1e-3
    up = np.eye(dim)[dim - 1]
    inertia = (0.5 if dim == 2 else 0.4) * mass * R * R
    net = ContactNetwork([R * up], [R], None, masses=[mass], inertia=[inertia],
                         boundaries=[Wall(np.zeros(dim), up, name="floor")], loads=[-mass * G * up],
                         velocities=[v0 * np.eye(dim)[0]])
    t_roll = (1.0 - ratio) * v0 / (mu * G)  # sliding decelerates by mu g until v = ratio v0
    n_slide = int(0.5 * t_roll / dt)
    step = None
    for _ in range(n_slide):
        step = cd_step(net, dt, mu=mu, method="nsgs", tol=1e-12, previous=step)
        net = step.network
    assert float(net.velocities[0, 0]) == pytest.approx(v0 - mu * G * n_slide * dt, rel=1e-9)
    for _ in range(int(t_roll / dt) + 20 - n_slide):
        step = cd_step(net, dt, mu=mu, method="nsgs", tol=1e-12, previous=step)
        net = step.network
    assert float(net.velocities[0, 0]) == pytest.approx(ratio * v0, rel=1e-6)


@pytest.mark.parametrize("method", ["lemke", "nsgs"])
def test_row_of_touching_balls_gives_the_simultaneous_impact_lcp(method):
    # three equal touching disks, the first at v0 into the others, e = 1, both contacts at once: the LCP
    # 0 <= r perp u~ = W r + q >= 0 with W = [[2, -1], [-1, 2]] / m, q = (-2 v0, -v0) gives r = m (5/3, 4/3) v0
    # and velocities (-v0/3, 2v0/3, 2v0/3), not Newton's cradle (0, 0, v0)
    v0 = 1.0
    net = ContactNetwork([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]], [0.5] * 3, None, masses=[1.0] * 3,
                         velocities=[[v0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    out = cd_step(net, 1e-4, e_n=1.0, method=method, tol=1e-12).network
    np.testing.assert_allclose(out.velocities[:, 0], [-v0 / 3, 2 * v0 / 3, 2 * v0 / 3], rtol=1e-9, atol=1e-12)


def test_separated_balls_collide_in_turn():
    # gaps larger than v dt: pairwise impacts, e = 1 between equal masses exchanges velocities, one at a time
    v0, dt = 1.0, 1e-3
    net = ContactNetwork([[0.0, 0.0], [1.05, 0.0], [2.10, 0.0]], [0.5] * 3, None, masses=[1.0] * 3,
                         velocities=[[v0, 0.0], [0.0, 0.0], [0.0, 0.0]])
    step = None
    for _ in range(400):
        step = cd_step(net, dt, e_n=1.0, method="lemke", tol=1e-12, previous=step)
        net = step.network
    np.testing.assert_allclose(net.velocities[:, 0], [0.0, 0.0, v0], atol=1e-12)


def test_cd_run_relaxed_to_rest_is_a_static_solution_inside_the_force_bounds():
    import contactopt as co

    rng = np.random.default_rng(3)
    n = 12
    R = rng.uniform(0.04, 0.06, n)
    x = np.column_stack([0.1 + 0.13 * (np.arange(n) % 4) + rng.uniform(-0.01, 0.01, n),
                         0.08 + 0.13 * (np.arange(n) // 4)])
    walls = [Wall([0, 0], [0, 1], name="floor"), Wall([0, 0], [1, 0], name="left"),
             Wall([0.55, 0], [-1, 0], name="right")]
    mass = 2600 * np.pi * R**2
    net = ContactNetwork(x, R, None, masses=mass, boundaries=walls, loads=np.column_stack([np.zeros(n), -G * mass]))
    step = None
    still = False
    for k in range(4000):
        step = cd_step(net, 1e-3, mu=0.3, method="nsgs", tol=1e-10, previous=step)
        net = step.network
        # at rest before and after the step: a plastic impact can stop everything in one step, and that
        # step's impulses balance the momentum it took away, not the loads
        was_still, still = still, np.abs(net.velocities).max() < 1e-10 and np.abs(net.spins).max() < 1e-8
        if k > 50 and still and was_still:
            break
    else:
        pytest.fail("the packing did not come to rest in 4000 steps")
    N = net.forces[:, 0]
    assert np.abs(co.body_residuals(net, net.forces)).max() <= 1e-6 * N.mean()  # H (r/dt) + F = 0 at rest
    lo, hi = co.force_bounds(net, friction=True)
    assert np.all(N >= lo - 1e-6 * N.mean()) and np.all(N <= hi + 1e-6 * N.mean())
    assert np.any(hi - lo > 1e-3 * N.mean())  # hyperstatic: the bounds are not all tight, so the check bites


@pytest.mark.parametrize("theta", [0.5, 1.0])
def test_driven_floor_moves_and_carries_a_disk(theta):
    # a floor driven up at V under a resting disk (no gravity): from the first step on the disk moves with it
    # (e_n = 0) and the floor's point advances by V t; in that first step the disk moves by
    # dt ((1 - theta) 0 + theta V), so it ends (1 - theta) V dt inside the floor: the theta-method's overlap
    V, dt, steps = 0.5, 1e-3, 50
    floor = Wall([0.0, 0.0], [0.0, 1.0], dofs="driven", velocity=[0.0, V], name="floor")
    net = ContactNetwork([[0.0, 0.5]], [0.5], None, masses=[1.0], boundaries=[floor])
    step = None
    for _ in range(steps):
        step = cd_step(net, dt, theta=theta, method="nsgs", tol=1e-12, previous=step)
        net = step.network
    assert float(net.velocities[0, 1]) == pytest.approx(V, rel=1e-9)
    assert float(net.boundaries[0].point[1]) == pytest.approx(V * steps * dt, rel=1e-9)
    gap = float(net.positions[0, 1] - net.boundaries[0].point[1]) - 0.5
    assert gap == pytest.approx(-(1.0 - theta) * V * dt, abs=1e-12)


def _pile(dim: int) -> ContactNetwork:
    """Disks (2D, box) or spheres (3D, cylinder) on a jittered grid, nearly touching, under gravity."""
    from contactopt import Cylinder

    rng = np.random.default_rng(1)
    grid = np.stack(np.meshgrid(*[np.arange(4)] * dim, indexing="ij"), -1).reshape(-1, dim) * 1.002
    x = grid + 0.5 + rng.uniform(-1e-3, 1e-3, grid.shape)
    if dim == 2:
        bounds = [Wall([0.0, 0.0], [0.0, 1.0], name="floor"), Wall([0.0, 0.0], [1.0, 0.0], name="left"),
                  Wall([4.01, 0.0], [-1.0, 0.0], name="right")]
    else:
        x[:, :2] -= 2.0
        bounds = [Wall([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], name="floor"), Cylinder([0.0, 0.0, 0.0], [0.0, 0.0, 1.0], 2.9)]
    g = np.zeros(dim)
    g[-1] = -G
    return ContactNetwork(x, rng.uniform(0.45, 0.5, len(x)), None, masses=np.ones(len(x)), boundaries=bounds,
                          loads=np.tile(g, (len(x), 1)))


@pytest.mark.parametrize("dim", [2, 3])
def test_unchecked_step_networks_give_the_validated_trajectory(dim, monkeypatch):
    """The step's networks skip ContactNetwork's checks (ContactNetwork._derived): the trajectory is bit for
    bit the one of validated networks (2D walls; 3D floor and cylinder, with friction and rotations)."""

    def trajectory() -> list:  # type: ignore[type-arg]
        net, step, out = _pile(dim), None, []
        for _ in range(60):
            step = cd_step(net, 1e-2, mu=0.4, e_n=0.2, previous=step)
            net = step.network
            out.append((net.positions, net.velocities, net.spins, step.impulses))
        assert step is not None and step.network.n_contacts >= len(net.positions)  # a pile in contact
        return out

    fast = trajectory()
    monkeypatch.setattr(ContactNetwork, "_derived", lambda self, **changes: self.replace(**changes))
    for a, b in zip(fast, trajectory()):
        for u, v in zip(a, b):
            np.testing.assert_array_equal(u, v)


def test_derived_network_equals_the_validated_one_in_a_periodic_cell():
    from contactopt import PeriodicCell

    rng = np.random.default_rng(3)
    x = rng.uniform(0, 4, (30, 3))
    net = ContactNetwork(x, np.full(30, 0.45), None, cell=PeriodicCell([0, 0, 0], [4, 4, 4], [True, True, True]))
    from contactopt import detect_pairs

    pairs, shifts = detect_pairs(net.positions, net.radii, net.boundaries, net.cell, 0.2)
    assert np.any(shifts)  # contacts across the cell
    kw = dict(pairs=pairs, shifts=shifts, normals=None, points=None, gaps=None, forces=None, mu=0.3)
    a, b = net._derived(**kw), net.replace(**kw)
    moved = dict(positions=np.mod(x + 0.01, 4.0), normals=None, points=None, gaps=None, forces=np.ones(len(pairs)))
    for u, v in ((a, b), (a._derived(**moved), b.replace(**moved))):
        for name in ("pairs", "normals", "points", "gaps", "mu", "shifts", "forces", "positions"):
            np.testing.assert_array_equal(getattr(u, name), getattr(v, name), err_msg=name)
        assert not u.positions.flags.writeable
