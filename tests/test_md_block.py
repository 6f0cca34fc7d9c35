"""Steps run by compiled blocks equal steps run one by one, bit for bit."""

import copy

import numpy as np
import pytest

from contactopt.md.integrators import advance, step
from contactopt.md.kernels import numba_available
from contactopt.md.protocols import BiaxialCompression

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
