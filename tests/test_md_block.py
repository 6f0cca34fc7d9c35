"""Steps run by compiled blocks equal steps run one by one, bit for bit, and the step composed in Python
(each compiled loop called alone) to round-off."""

import copy

import numpy as np
import pytest

from contactopt.md.contact_law import ContactLaw
from contactopt.md.integrators import _verlet, advance, step
from contactopt.md.kernels import numba_available
from contactopt.md.protocols import BiaxialCompression
from contactopt.md.simulation import new_state

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")

FIELDS = ("x", "v", "w", "force", "torque", "xi", "pairs", "fn", "ft", "overlap", "wall_s", "wall_v", "wall_force",
          "wall_xi", "wall_fn", "wall_pairs")


@pytest.mark.parametrize("gravity", [False, True])
def test_blocks_equal_single_steps(gravity):
    # loaded and fixed walls, a shaken packing: collisions, list rebuilds and moving walls on the way
    st = BiaxialCompression(n=60).initial_state(seed=5, kernel="numba")
    st.v[:] = np.random.default_rng(1).normal(0.0, 0.5, st.v.shape)
    if gravity:
        st.gravity = np.array([0.0, -9.81])
    a, b = copy.deepcopy(st), copy.deepcopy(st)
    for _ in range(1500):
        step(a)
    advance(b, 700)
    advance(b, 800)
    assert a.n_rebuilds > st.n_rebuilds + 1 and b.n_rebuilds == a.n_rebuilds
    assert np.count_nonzero(a.overlap > 0) > 0 and np.any(a.wall_s != st.wall_s)
    for name in FIELDS:
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert (a.time, a.step, a.phase_step) == (b.time, b.step, b.phase_step)


@pytest.mark.parametrize("dim", [2, 3])
def test_blocks_equal_the_step_composed_in_python_to_round_off(dim):
    # the block inlines the force loop, which the compiler may then fuse (FMA) differently than the loop
    # called alone: the same operations, another rounding
    if dim == 2:
        st = BiaxialCompression(n=60).initial_state(seed=5, kernel="numba")
    else:  # a compressed periodic cubic lattice, shaken: sliding, spinning, a list rebuild
        g = np.arange(6) * 2e-3
        x = np.array(np.meshgrid(g, g, g, indexing="ij")).reshape(3, -1).T
        st = new_state(x, np.random.default_rng(2).uniform(1.0e-3, 1.05e-3, x.shape[0]),
                       law_pp=ContactLaw("linear", 1e4, 0.2, 0.4), box=(np.zeros(3), np.full(3, 12e-3)),
                       periodic=[True] * 3, skin=2e-4, kernel="numba")
    st.v[:] = np.random.default_rng(1).normal(0.0, 0.5 if dim == 2 else 3.0, st.v.shape)
    a, b = copy.deepcopy(st), copy.deepcopy(st)
    for _ in range(300):
        _verlet(a)
        a.time += a.dt
    advance(b, 300)
    assert a.n_rebuilds > st.n_rebuilds and b.n_rebuilds == a.n_rebuilds
    assert np.count_nonzero(a.overlap > 0) > 0 and np.any(np.abs(a.xi) > 0)
    for name in ("x", "v", "w", "force", "torque", "fn", "xi"):
        x, y = getattr(a, name), getattr(b, name)
        err = float(np.max(np.abs(x - y)) / np.max(np.abs(x)))
        assert err <= 1e-9, name
