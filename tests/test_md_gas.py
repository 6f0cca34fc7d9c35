"""Elastic frictionless gas: energy conservation (velocity Verlet) and momentum with periodic walls."""

import numpy as np
import pytest

from contactopt.md.boundaries import box_walls
from contactopt.md.contact_law import ContactLaw
from contactopt.md.forces import elastic_energy
from contactopt.md.simulation import new_state, run

ELASTIC = ContactLaw("linear", 1e5, 1.0, mu=0.0, tangential="none")


def gas(seed: int, periodic: bool, n_side: int = 8, kernel: str = "auto"):
    rng = np.random.default_rng(seed)
    pitch = 4e-3
    g = np.arange(n_side) * pitch + pitch / 2
    x = np.array([(a, b) for a in g for b in g]) + rng.uniform(-3e-4, 3e-4, (n_side**2, 2))
    radii = rng.uniform(0.8e-3, 1.2e-3, n_side**2)
    v = rng.normal(0.0, 0.3, x.shape)
    lo, hi = np.zeros(2), np.full(2, n_side * pitch)
    walls = [] if periodic else box_walls(lo, hi)
    return new_state(x, radii, law_pp=ELASTIC, law_pw=ELASTIC, velocities=v, box=(lo, hi),
                     periodic=(periodic, periodic), walls=walls, kernel=kernel)


def total_energy(st) -> float:
    return st.kinetic_energy() + elastic_energy(st)


def _energy_error(seed: int, refine: int) -> tuple[float, int, int]:
    """Largest relative energy error over the same physical time at ``dt / refine``, rebuilds, contacts seen."""
    st = gas(seed, periodic=False)
    st.dt = st.dt / refine
    e0 = total_energy(st)
    energies, touching = [], []

    def record(p):
        energies.append(p.kinetic + p.elastic)
        touching.append(p.n_contacts)

    run(st, 10_000 * refine, callback=record, progress_every=10)
    return float(max(abs(np.array(energies) - e0)) / e0), st.n_rebuilds, sum(touching)


@pytest.mark.parametrize("seed", [0, 3])
def test_energy_error_of_velocity_verlet_is_second_order(seed):
    """Velocity Verlet conserves energy up to O(dt^2): bounded, and about 4x smaller at half the step.

    Measured for seeds 0-3: largest error 1.5e-4 to 3.2e-4 of E_0 at the default step, ratio 3.2 to 14.
    """
    coarse, rebuilds, touched = _energy_error(seed, 1)
    fine, _, _ = _energy_error(seed, 2)
    assert rebuilds > 5 and touched > 0  # the particles did move, and collided
    assert coarse < 1e-3
    assert fine < coarse / 2.5


def test_momentum_conserved_periodic():
    st = gas(1, periodic=True)
    st.v -= st.momentum() / st.mass.sum()
    st.v += np.array([0.05, -0.02])
    p0 = st.momentum()
    scale = float(np.sum(st.mass[:, None] * np.abs(st.v)))
    touched = 0
    for _ in range(10):
        run(st, 200, progress_every=0)
        touched += int(np.count_nonzero(st.overlap > 0))
        assert np.allclose(st.momentum(), p0, rtol=0, atol=1e-13 * scale)
    assert touched > 0
    # particles crossed the periodic boundaries and were wrapped back
    assert np.all((st.x >= st.box_lo - 0.01) & (st.x <= st.box_hi + 0.01))


def test_energy_gear_is_bounded():
    st = gas(2, periodic=True)
    st2 = new_state(st.x, st.radius, law_pp=ELASTIC, velocities=st.v, box=(st.box_lo, st.box_hi),
                    periodic=(True, True), integrator="gear")
    e0 = total_energy(st2)
    run(st2, 3000, progress_every=0)
    assert abs(total_energy(st2) - e0) / e0 < 1e-3


@pytest.mark.parametrize("periodic", [False, True])
def test_rebuild_keeps_every_contact(periodic):
    """With a small skin the list is rebuilt often; no contact is ever missed (checked by brute force)."""
    from contactopt.md.kernels import pair_geometry

    st = gas(3, periodic=periodic)
    st.skin = 1e-4
    for _ in range(20):
        run(st, 50, progress_every=0)
        n = st.n
        i, j = np.triu_indices(n, 1)
        delta, _, _ = pair_geometry(st.x, i, j, st.box_lengths, st.periodic, 0.0, 0.0, False)
        touching = np.linalg.norm(delta, axis=1) < st.radius[i] + st.radius[j]
        listed = set(map(tuple, st.pairs[st.overlap > 0].tolist()))
        assert set(zip(i[touching].tolist(), j[touching].tolist())) == listed
