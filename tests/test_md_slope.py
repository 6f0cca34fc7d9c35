"""A disk (sphere) on a slope: rolling without slipping below tan(theta) = 3 mu (7/2 mu), sliding above."""

import math

import numpy as np
import pytest

from contactopt.md.boundaries import PlaneWall
from contactopt.md.contact_law import ContactLaw
from contactopt.md.simulation import new_state, run

G = 9.81
R = 5e-3
MU = 0.2


def roll(theta: float, dim: int, integrator: str = "verlet"):
    """Particle resting on the wall y = 0 under gravity tilted by theta; returns fitted (a, alpha_z)."""
    m = 2600.0 * (math.pi * R**2 if dim == 2 else 4.0 / 3.0 * math.pi * R**3)
    k_n = 4e5 * m  # overlap g cos(theta) / 4e5 ~ 0.5 % of R
    law = ContactLaw("linear", k_n, 0.3, mu=MU)
    g = np.zeros(dim)
    g[0], g[1] = G * math.sin(theta), -G * math.cos(theta)
    x = np.zeros((1, dim))
    x[0, 1] = R - m * G * math.cos(theta) / k_n
    wall = PlaneWall(tuple(np.zeros(dim)), tuple(np.eye(dim)[1]), name="slope")
    st = new_state(x, [R], law_pp=law, law_pw=law, walls=[wall], gravity=g, box=(-np.ones(dim), np.ones(dim)),
                   integrator=integrator)
    ts, xs, ws = [], [], []

    def record(s):
        ts.append(s.time)
        xs.append(s.x[0, 0])
        ws.append(s.w[0, -1])

    run(st, int(0.1 / st.dt), snapshot_every=2, on_snapshot=record, progress_every=0)
    t, xx, ww = np.array(ts), np.array(xs), np.array(ws)
    late = t > 0.02
    a = 2.0 * np.polyfit(t[late], xx[late], 2)[0]
    alpha = np.polyfit(t[late], ww[late], 1)[0]
    return a, alpha


@pytest.mark.parametrize("dim, factor, roll_coef", [(2, 3.0, 2.0 / 3.0), (3, 3.5, 5.0 / 7.0)])
def test_rolls_without_slipping(dim, factor, roll_coef):
    theta = math.atan(0.6 * factor * MU)
    a, alpha = roll(theta, dim)
    expect = roll_coef * G * math.sin(theta)
    assert a == pytest.approx(expect, rel=0.02)
    assert alpha == pytest.approx(-expect / R, rel=0.02)  # w = -v / R when rolling along +x


@pytest.mark.parametrize("dim, spin_coef", [(2, 2.0), (3, 2.5)])
def test_slides_and_spins_up(dim, spin_coef):
    theta = math.atan(2.0 * 3.5 * MU)
    a, alpha = roll(theta, dim)
    assert a == pytest.approx(G * (math.sin(theta) - MU * math.cos(theta)), rel=0.02)
    # friction torque mu m g cos(theta) R over I: 2 mu g cos / R (disk), 5/2 mu g cos / R (sphere)
    assert alpha == pytest.approx(-spin_coef * MU * G * math.cos(theta) / R, rel=0.02)


def test_rolling_with_gear():
    theta = math.atan(0.5 * 3.0 * MU)
    a, _ = roll(theta, 2, integrator="gear")
    assert a == pytest.approx(2.0 / 3.0 * G * math.sin(theta), rel=0.02)
