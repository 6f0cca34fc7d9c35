"""IsotropicCompression: a periodic cell compressed to its target pressure, static."""

import numpy as np
import pytest

from contactopt.errors import OptionError
from contactopt.md.protocols import PROTOCOLS, IsotropicCompression, cell_pressure, generate
from contactopt.stress import invariants, stress_tensor


@pytest.mark.parametrize("dim, n", [(3, 100), (2, 150)])
def test_reaches_the_target_pressure_and_is_static(dim, n):
    proto = IsotropicCompression(n=n, dim=dim)  # the pinned rate and stopping rule
    res = generate(proto, seed=2, progress_every=0)
    assert res.status == "static" and res.check.met
    p = invariants(stress_tensor(res.network, volume="cell"))[0]
    assert abs(p / proto.pressure - 1.0) <= proto.pressure_tol
    assert p == pytest.approx(cell_pressure(res.state), rel=1e-9)
    st = res.state
    assert np.all(st.periodic) and st.n_walls == 0
    assert np.all(st.box_lengths < proto.initial_state(seed=2).box_lengths)  # the cell shrank
    phi = np.sum((np.pi if dim == 2 else 4.0 / 3.0 * np.pi) * st.radius**dim) / np.prod(st.box_lengths)
    assert (0.75 if dim == 2 else 0.5) < phi < (0.9 if dim == 2 else 0.7)


def test_seeded_and_registered():
    assert PROTOCOLS["isotropic"] is IsotropicCompression
    a = IsotropicCompression(n=30).initial_state(seed=4)
    b = IsotropicCompression(n=30).initial_state(seed=4)
    c = IsotropicCompression(n=30).initial_state(seed=5)
    assert np.array_equal(a.x, b.x) and np.array_equal(a.radius, b.radius)
    assert not np.array_equal(a.radius, c.radius)
    assert a.meta["protocol"] == "isotropic" and a.meta["params"]["pressure"] == 1.0e4


def test_bad_options():
    with pytest.raises(OptionError, match="dim"):
        IsotropicCompression(dim=4)
    with pytest.raises(OptionError, match="contact dynamics"):
        IsotropicCompression(n=30).initial_state(seed=0, integrator="moreau_jean")
