"""The compiled cell list finds the same Verlet list as the cKDTree search."""

import copy

import numpy as np
import pytest

from contactopt.md.contact_law import ContactLaw
from contactopt.md.kernels import numba_available
from contactopt.md.neighbors import rebuild
from contactopt.md.simulation import new_state

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("periodic", ["all", "none", "first"])
@pytest.mark.parametrize("cells", [2, 3, 5])  # 2: images of adjacent cells coincide (all adjacent cells searched); 3, 5: forward half
def test_cell_list_equals_kdtree(dim, periodic, cells):
    rng = np.random.default_rng(10 * dim + cells)
    r_max, skin = 1.0, 0.3
    side = cells * (2 * r_max + skin) * 1.01  # `cells` cells per periodic direction
    n = 15 * cells**dim
    x = rng.uniform(0.0, side, (n, dim))
    radii = rng.uniform(0.5, r_max, n)
    per = {"all": [True] * dim, "none": [False] * dim, "first": [True] + [False] * (dim - 1)}[periodic]
    st = new_state(x, radii, law_pp=ContactLaw("linear", 1e3, 0.5, 0.3), box=(np.zeros(dim), np.full(dim, side)),
                   periodic=per, skin=skin, dt=1e-4, kernel="numba")
    st.x += rng.uniform(-0.2, 0.2, st.x.shape) * side  # some particles out of the box: wrapped at the rebuild
    a, b = copy.deepcopy(st), copy.deepcopy(st)
    b.kernel = "numpy"
    rebuild(a)
    rebuild(b)
    assert a.pairs.shape[0] > n  # many pairs, across the periodic faces too
    assert np.array_equal(a.pairs, b.pairs)
    assert np.array_equal(a.x, b.x)


def test_sparse_packing_gets_few_cells():
    # two small clusters 1e4 reaches apart in a walled 3D box: the cell grid is capped, the list still exact
    rng = np.random.default_rng(3)
    x = np.vstack([rng.uniform(0.0, 6.0, (30, 3)), rng.uniform(0.0, 6.0, (30, 3)) + 2.5e4])
    radii = rng.uniform(0.5, 1.0, 60)
    st = new_state(x, radii, law_pp=ContactLaw("linear", 1e3, 0.5, 0.3), skin=0.3, dt=1e-4, kernel="numba")
    b = copy.deepcopy(st)
    b.kernel = "numpy"
    rebuild(b)
    assert st.pairs.shape[0] > 20 and np.array_equal(st.pairs, b.pairs)
