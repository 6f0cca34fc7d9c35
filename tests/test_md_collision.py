"""Binary collisions: restitution and contact duration against the closed forms."""

import math

import numpy as np
import pytest
from scipy.integrate import quad

from contactopt.errors import NetworkError, OptionError
from contactopt.md.contact_law import ContactLaw, contact_time, hertz_damping, hertz_restitution
from contactopt.md.simulation import new_state, run

R = 1e-3
V0 = 0.5


def collide(law: ContactLaw, integrator: str = "verlet", dim: int = 2, steps_per_contact: int = 400,
            kernel: str = "auto") -> tuple[float, float]:
    """Head-on collision of two equal particles; returns (restitution, contact duration)."""
    x = np.zeros((2, dim))
    x[1, 0] = 2 * R + 1e-6
    v = np.zeros((2, dim))
    v[0, 0], v[1, 0] = V0, -V0
    probe = new_state(x, [R, R], law_pp=law, velocities=v, box=(-np.ones(dim), np.ones(dim)))
    m_eff = 0.5 * probe.mass[0]
    t_c = contact_time(law, m_eff, 0.5 * R, 2 * V0)
    st = new_state(x, [R, R], law_pp=law, velocities=v, box=(-np.ones(dim), np.ones(dim)),
                   dt=t_c / steps_per_contact, integrator=integrator, kernel=kernel)
    times = []

    def watch(s):  # record the contact interval
        times.append((s.time, s.overlap[0] > 0))
        return bool(s.overlap[0] < 0 and s.v[0, 0] < 0)

    run(st, 20 * steps_per_contact, until=watch, check_every=1, progress_every=0)
    on = [t for t, touching in times if touching]
    e = (st.v[1, 0] - st.v[0, 0]) / (2 * V0)
    return e, on[-1] - on[0] + st.dt


@pytest.mark.parametrize("e_n", [0.2, 0.5, 0.9])
@pytest.mark.parametrize("integrator", ["verlet", "gear"])
def test_linear_restitution_and_duration(e_n, integrator):
    law = ContactLaw("linear", 1e6, e_n, mu=0.0, tangential="none")
    e, t = collide(law, integrator)
    assert e == pytest.approx(e_n, rel=0.01)
    probe_m = 2600.0 * math.pi * R**2
    assert t == pytest.approx(contact_time(law, 0.5 * probe_m, 0.5 * R, 2 * V0), rel=0.01)


@pytest.mark.parametrize("e_n", [0.2, 0.6])
def test_hertz_restitution(e_n):
    law = ContactLaw("hertz", 1e9, e_n, mu=0.0, tangential="none")
    e, _ = collide(law, dim=3)
    assert e == pytest.approx(e_n, rel=0.01)


def test_hertz_elastic_duration():
    law = ContactLaw("hertz", 1e9, 1.0, mu=0.0, tangential="none")
    e, t = collide(law, dim=3)
    assert e == pytest.approx(1.0, rel=1e-3)
    m = 2600.0 * 4.0 / 3.0 * math.pi * R**3
    # analytic: 2 int_0^dmax d(delta) / sqrt(v^2 - 4 k delta^(5/2) / (5 m_eff)), done by quadrature
    k = 4.0 / 3.0 * 1e9 * math.sqrt(0.5 * R)
    m_eff, v = 0.5 * m, 2 * V0
    dmax = (5 * m_eff * v**2 / (4 * k)) ** 0.4
    integral, _ = quad(lambda s: 1.0 / math.sqrt(1.0 - s**2.5), 0.0, 1.0, limit=200)
    assert t == pytest.approx(2.0 * dmax / v * integral, rel=0.01)


def test_unequal_masses_meet_e_n():
    """Damping from each pair's effective mass: e_n holds for unequal particles too."""
    law = ContactLaw("linear", 1e6, 0.3, mu=0.0, tangential="none")
    x = np.array([[0.0, 0.0], [3 * R + 1e-6, 0.0]])
    v = np.array([[V0, 0.0], [-V0, 0.0]])
    st = new_state(x, [R, 2 * R], law_pp=law, velocities=v, box=(-np.ones(2), np.ones(2)))
    st.dt /= 8
    run(st, 20000, until=lambda s: bool(s.overlap[0] < 0 and s.v[0, 0] < 0), check_every=1, progress_every=0)
    assert (st.v[1, 0] - st.v[0, 0]) / (2 * V0) == pytest.approx(0.3, rel=0.01)


def test_hertz_damping_roundtrip():
    for e in (0.5, 0.95):
        assert hertz_restitution(hertz_damping(e)) == pytest.approx(e, abs=1e-8)


def test_unstable_step_is_refused():
    law = ContactLaw("linear", 1e6, 0.5, mu=0.0, tangential="none")
    with pytest.raises(OptionError, match="unstable for this stiffness"):
        new_state([[0.0, 0.0], [2.1e-3, 0.0]], [R, R], law_pp=law, dt=1e-3, box=(-np.ones(2), np.ones(2)))


def test_bad_law_names():
    with pytest.raises(OptionError, match="unknown law 'hooke'"):
        ContactLaw(normal="hooke")
    with pytest.raises(OptionError, match="e_n: must be in"):
        ContactLaw(e_n=0.0)


@pytest.mark.parametrize("kwargs, match", [
    (dict(positions=[[0.0, 0.0], [np.nan, 0.0], [3.0, 0.0]]), r"positions: 1 NaN/inf value\(s\), first at index \(1, 0\)"),
    (dict(radii=[1.0, np.nan, 1.0]), r"radii: 1 NaN/inf value\(s\), first at index \(1,\)"),
    (dict(radii=[1.0, -1.0, 1.0]), r"radii: particle 1 has radius -1.0; radii must be > 0"),
    (dict(masses=[1.0, 1.0, 0.0]), r"masses: particle 2 has mass 0.0; masses must be > 0"),
    (dict(velocities=[[np.inf, 0.0], [0.0, 0.0], [0.0, 0.0]]), r"velocities: 1 NaN/inf value\(s\), first at index \(0, 0\)"),
    (dict(velocities=[[0.0, 0.0], [0.0, 0.0]]), r"velocities: expected shape \(3, 2\), got \(2, 2\)"),
    (dict(spins=[0.0, np.nan, 0.0]), r"spins: 1 NaN/inf value\(s\), first at index \(1, 0\)"),
    (dict(gravity=[0.0, np.nan]), r"gravity: 1 NaN/inf value\(s\)"),
    (dict(density=np.nan), r"density: must be positive and finite, got nan"),
    (dict(positions=[[0.0, 0.0], [3.0, 0.0], [0.0, 0.0]]),
     r"positions: particles 0 and 2 have the same centre \[0.0, 0.0\]; a contact between them would have no normal"),
    (dict(positions=[[0.5, 0.5], [3.0, 0.0], [10.5, 0.5]], box=([0.0, 0.0], [10.0, 10.0]), periodic=[True, True]),
     r"positions: particles 0 and 2 have the same centre \[0.5, 0.5\] \(modulo the periodic box\)"),
])
def test_bad_particles_are_refused_with_what_and_where(kwargs, match):
    # before: NaN positions and inf velocities ran to NaN states, coincident centres raised a bare
    # ZeroDivisionError from the compiled pair loop
    args = dict(positions=[[0.0, 0.0], [1.9, 0.0], [3.8, 0.0]], radii=[1.0, 1.0, 1.0])
    args.update(kwargs)
    law = ContactLaw("linear", 1e5, 0.2, mu=0.4)
    with pytest.raises(NetworkError, match=match):
        new_state(args.pop("positions"), args.pop("radii"), law_pp=law, **args)


@pytest.mark.parametrize("kernel", ["numpy", "auto"])
def test_a_run_that_blows_up_stops_and_names_the_particle(kernel, tmp_path):
    law = ContactLaw("linear", 1e5, 0.2, mu=0.4)
    st = new_state([[0.0, 0.0], [1.9, 0.0], [3.8, 0.0]], [1.0, 1.0, 1.0], law_pp=law, kernel=kernel)
    ck = tmp_path / "ck.npz"
    run(st, 20, checkpoint=ck, checkpoint_every=10)
    st.v[1, 0] = np.nan  # what an unstable step leaves behind
    # within one block the NaN reaches the particles in contact with particle 1 (compiled blocks)
    msg = r"MD state at step 30: the position of particle [0-2] is \[nan, [^]]*\] \([1-3] of 3 not finite\)"
    with pytest.raises(FloatingPointError, match=msg):
        run(st, 50, checkpoint=ck, checkpoint_every=10)
    from contactopt.md.state import load_checkpoint
    assert np.all(np.isfinite(load_checkpoint(ck).v))  # the last checkpoint is the last finite state
    st = new_state([[0.0, 0.0], [1.9, 0.0], [3.8, 0.0]], [1.0, 1.0, 1.0], law_pp=law, kernel=kernel)
    st.x[2, 1] = np.inf  # an infinite coordinate must not reach the cell list
    with pytest.raises(FloatingPointError, match=r"the position of particle 2 is \[3.8\d*, inf\]"):
        run(st, 50)
