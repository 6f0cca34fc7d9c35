"""The numba kernels and the numpy path give the same forces and trajectories."""

import copy

import numpy as np
import pytest

from contactopt.md.boundaries import box_walls
from contactopt.md.contact_law import ContactLaw
from contactopt.md.forces import evaluate
from contactopt.md.kernels import numba_available
from contactopt.md.simulation import new_state, run

pytestmark = pytest.mark.skipif(not numba_available(), reason="numba not installed")


R = 1e-3


def packed(dim):
    """A dense lattice (pitch 2R, radii 0.95-1.05 R) pressed against walls, shaken for a few steps."""
    rng = np.random.default_rng(dim)
    g = np.arange(5) * 2 * R
    x = np.array(np.meshgrid(*[g] * dim, indexing="ij")).reshape(dim, -1).T + rng.uniform(-1e-2, 1e-2, (5**dim, dim)) * R
    radii = rng.uniform(0.95 * R, 1.05 * R, x.shape[0])
    lo, hi = x.min(axis=0) - 0.98 * R, x.max(axis=0) + 0.98 * R
    law_pw = ContactLaw("linear", 1e4, 0.3, 0.3)
    st = new_state(x, radii, law_pp=ContactLaw("linear", 1e4, 0.2, 0.4), law_pw=law_pw, box=(lo, hi),
                   walls=box_walls(lo, hi), velocities=rng.normal(0, 1e-2, x.shape), kernel="numba")
    run(st, 50, progress_every=0)
    assert np.count_nonzero(st.overlap > 0) > 10 and np.count_nonzero(st.wall_overlap > 0) > 4
    return st


def compare(a, b, rtol):
    for name in ("force", "torque", "fn", "ft", "xi", "wall_force", "wall_fn", "x", "v", "w"):
        x, y = getattr(a, name), getattr(b, name)
        scale = max(float(np.max(np.abs(x), initial=0.0)), 1e-300)
        assert np.allclose(x, y, rtol=0, atol=rtol * scale), name


@pytest.mark.parametrize("dim", [2, 3])
@pytest.mark.parametrize("law", [ContactLaw("linear", 1e4, 0.2, 0.4), ContactLaw("hertz", 1e6, 0.3, 0.3),
                                 ContactLaw("linear", 1e4, 0.5, 0.4, tangential="viscous"),
                                 ContactLaw("hertz", 1e6, 0.5, 0.4, tangential="viscous")])
def test_one_evaluation(dim, law):
    st = packed(dim)
    st.law_pp = law
    st.law_pw = law
    st.v += np.random.default_rng(0).normal(0, 1e-3, st.v.shape)
    st.w += np.random.default_rng(1).normal(0, 1e-1, st.w.shape)
    a, b = copy.deepcopy(st), copy.deepcopy(st)
    a.kernel, b.kernel = "numba", "numpy"
    evaluate(a)
    evaluate(b)
    compare(a, b, 1e-12)


@pytest.mark.parametrize("dim", [2, 3])
def test_short_trajectory(dim):
    st = packed(dim)
    a, b = copy.deepcopy(st), copy.deepcopy(st)
    a.kernel, b.kernel = "numba", "numpy"
    run(a, 200, progress_every=0)
    run(b, 200, progress_every=0)
    compare(a, b, 1e-8)


def test_lees_edwards_pairs():
    rng = np.random.default_rng(4)
    x = rng.uniform(0, 0.04, (40, 2))
    st = new_state(x, rng.uniform(2e-3, 3e-3, 40), law_pp=ContactLaw("linear", 1e5, 0.5, 0.4),
                   box=((0, 0), (0.04, 0.04)), periodic=(True, True), shear_rate=2.0, kernel="numba")
    run(st, 100, progress_every=0)
    a, b = copy.deepcopy(st), copy.deepcopy(st)
    b.kernel = "numpy"
    evaluate(a)
    evaluate(b)
    compare(a, b, 1e-12)
    # the cross-boundary pairs see the moving images: their velocity is not that of a plain periodic box
    c = copy.deepcopy(st)
    c.shear_rate, c.le_offset = 0.0, 0.0
    evaluate(c)
    assert not np.allclose(c.force, a.force)


def test_viscous_friction_scales_with_the_normal_tangent_stiffness():
    """gamma_t = viscous_t 2 sqrt(m k): for Hertz, k = 3/2 k_H delta^(1/2) (a stiffness in N/m)."""
    from contactopt.md.contact_law import contact_forces

    law = ContactLaw("hertz", 1e7, 0.5, 10.0, tangential="viscous", viscous_t=0.3)
    delta, r_eff, m_eff, u_t = 1e-6, 1e-3, 1e-3, 1e-4
    normal = np.array([[1.0, 0.0]])
    _, fn, ft, _ = contact_forces(law.params(), normal, np.array([delta]), np.array([[0.0, u_t]]),
                                  np.array([m_eff]), np.array([r_eff]), np.zeros((1, 2)), 1e-6)
    k_h = 4.0 / 3.0 * 1e7 * np.sqrt(r_eff)
    k_tan = 1.5 * k_h * np.sqrt(delta)
    assert abs(ft[0, 1]) == pytest.approx(0.3 * 2.0 * np.sqrt(m_eff * k_tan) * u_t, rel=1e-9)
