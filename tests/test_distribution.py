"""Force distribution, fits and weak/strong partition (contactopt.distribution)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from scipy.integrate import quad

from contactopt.distribution import (
    MIN_FIT_CONTACTS,
    compare_models,
    fit_exponential_tail,
    fit_mueth,
    fit_power_law,
    fit_two_branch,
    force_sample,
    histogram,
    mueth_pdf,
    strong_network,
    two_branch_k,
    two_branch_pdf,
    two_branch_pressure_share,
    two_branch_unit_mean_beta,
    two_branch_weak_moment,
    weak_strong,
)
from contactopt.errors import ContactoptError
from contactopt.library import fig8_network, random_network


def sample_two_branch(alpha: float, beta: float, n: int, seed: int) -> np.ndarray:
    """Draw from Eq. 3 (k of Eq. 4) by inverse transform: the weak fraction is k/(1-alpha)."""
    rng = np.random.default_rng(seed)
    n_w = rng.binomial(n, two_branch_k(alpha, beta) / (1 - alpha))
    weak = rng.uniform(size=n_w) ** (1 / (1 - alpha))
    strong = 1 + rng.exponential(1 / beta, n - n_w)
    x = np.concatenate([weak, strong])
    return x / x.mean()


def within(fit, key: str, truth: float, n_sigma: float = 3.0) -> bool:
    return abs(fit.params[key] - truth) <= n_sigma * fit.stderr[key]


# ------------------------------------------------------------------ fits
def test_uniform_plus_exponential_gives_back_beta():
    x = sample_two_branch(0.0, 1.4, 20000, seed=1)
    tail = fit_exponential_tail(x, n_boot=100, seed=3)
    assert tail.defined and tail.fit_range == (1.0, np.inf)
    assert 0 < tail.stderr["beta"] < 0.05
    assert within(tail, "beta", 1.4)
    weak = fit_power_law(x, n_boot=100, seed=3)
    assert within(weak, "alpha", 0.0)
    assert weak.fit_range == (1e-3, 1.0)
    joint = fit_two_branch(x, n_boot=100, seed=3)
    assert within(joint, "alpha", 0.0) and within(joint, "beta", 1.4)
    # Eq. 4: the amplitude matching the histogram is k of Eq. 4 (all contacts are in range)
    assert abs(joint.params["k"] - two_branch_k(0.0, 1.4)) <= 3 * joint.stderr["k"]


def test_eq3_form_alpha_03_gives_back_alpha_and_eq5():
    beta = two_branch_unit_mean_beta(0.3)
    assert beta == pytest.approx(1.091, abs=5e-4)
    x = sample_two_branch(0.3, beta, 20000, seed=7)
    weak = fit_power_law(x, n_boot=100, seed=0)
    assert within(weak, "alpha", 0.3)
    joint = fit_two_branch(x, n_boot=100, seed=0)
    assert within(joint, "alpha", 0.3) and within(joint, "beta", beta)
    assert abs(joint.derived["eq5_relative_residual"]) < 0.05
    # a sample on the Eq. 5 curve passes the check within its bootstrap spread
    assert abs(joint.derived["eq5_relative_residual"]) < 3 * joint.derived_stderr["eq5_relative_residual"]
    assert joint.derived["k_eq4"] == pytest.approx(two_branch_k(joint["alpha"], joint["beta"]))


def test_bootstrap_is_seeded_and_seed_matters():
    x = sample_two_branch(0.0, 1.4, 3000, seed=2)
    a = fit_exponential_tail(x, n_boot=50, seed=5)
    b = fit_exponential_tail(x, n_boot=50, seed=5)
    c = fit_exponential_tail(x, n_boot=50, seed=6)
    assert a.stderr == b.stderr
    assert a.stderr != c.stderr
    assert a.params == c.params


def test_mueth_fit_recovers_its_own_parameters():
    # sample Eq. 2 (b = 0.6, beta = 1.35) by rejection from exp(-beta x)
    rng = np.random.default_rng(4)
    cand = rng.exponential(1 / 1.35, 40000)
    keep = rng.uniform(size=cand.size) < 1 - 0.6 * np.exp(-cand**2)
    x = cand[keep][:15000]
    x = x / x.mean()
    # the sample mean renormalises x; refit the truth on the normalised scale
    scale = float(cand[keep][:15000].mean())
    fit = fit_mueth(x, n_boot=40, seed=1)
    assert fit.defined
    assert abs(fit["beta"] - 1.35 * scale) < 4 * fit.stderr["beta"] + 0.02
    assert abs(fit["b"] - 0.6) < 4 * fit.stderr["b"] + 0.03
    # its density integrates to ~1 over the sample
    grid = np.linspace(1e-3, 40, 200001)
    assert np.trapezoid(fit.pdf(grid), grid) == pytest.approx(1.0, abs=2e-3)
    assert mueth_pdf(0.0, 1.0, 0.6, 1.35) == pytest.approx(0.4)


def test_model_comparison_prefers_the_true_form():
    x = sample_two_branch(0.3, two_branch_unit_mean_beta(0.3), 10000, seed=11)
    cmp = compare_models(x, n_boot=0)
    assert cmp.best == "two_branch"
    assert cmp.delta_aic["exponential"] > 10
    assert "AIC" in cmp.criterion


# ------------------------------------------------------------------ Eq. 9
def numerical_share(alpha: float, beta: float, xi: float = 1.0) -> float:
    def xp(v: float) -> float:
        return v * float(two_branch_pdf(v, alpha, beta, k=1.0))  # the ratio does not need k

    top = quad(xp, 0, min(xi, 1.0), epsabs=1e-13, epsrel=1e-12)[0] + (quad(xp, 1.0, xi)[0] if xi > 1 else 0.0)
    return top / (quad(xp, 0, 1.0)[0] + quad(xp, 1.0, np.inf)[0])


def test_eq9_weak_moment_on_the_eq5_curve():
    for alpha in (0.0, 0.3, -0.2, 0.6):
        beta = two_branch_unit_mean_beta(alpha)
        num = numerical_share(alpha, beta)
        assert num == pytest.approx(two_branch_weak_moment(alpha, beta), rel=1e-7)
        assert num == pytest.approx(two_branch_pressure_share(alpha, beta), rel=1e-7)
    assert two_branch_weak_moment(0.3, 1.091) == pytest.approx(numerical_share(0.3, 1.091), rel=1e-3)
    # paper: p_w ~ 0.29 p for alpha = 0, beta = 1.4
    assert two_branch_pressure_share(0.0, 1.4) == pytest.approx(0.29, abs=0.005)


def test_eq9_general_share_off_the_curve():
    for alpha, beta in ((0.0, 1.0), (0.3, 2.0), (0.5, 0.7), (1.2, 1.5)):
        assert numerical_share(alpha, beta) == pytest.approx(two_branch_pressure_share(alpha, beta), rel=1e-7)
    # the closed form of Eq. 9 is not general: it is the weak branch's first moment, p_w/p only at mean 1
    assert abs(two_branch_weak_moment(0.0, 1.0) - numerical_share(0.0, 1.0)) > 0.01
    for alpha, beta in ((0.0, 1.0), (0.3, 2.0), (0.5, 0.7)):
        weak = quad(lambda v, a=alpha, b=beta: v * float(two_branch_pdf(v, a, b)), 0, 1.0, epsabs=1e-13)[0]
        assert two_branch_weak_moment(alpha, beta) == pytest.approx(weak, rel=1e-7)
    for xi in (0.3, 1.0, 2.5):
        assert two_branch_pressure_share(0.3, 2.0, xi) == pytest.approx(numerical_share(0.3, 2.0, xi), rel=1e-7)


# ----------------------------------------------------------- partitions
def test_weak_strong_on_sampled_data():
    x = sample_two_branch(0.0, 1.4, 20000, seed=5)
    ws = weak_strong(x, alpha=0.0, beta=1.4)
    assert ws.weak_fraction == pytest.approx(two_branch_k(0.0, 1.4), abs=0.02)
    assert ws.pressure_share == pytest.approx(ws.predicted_general, abs=0.02)
    assert ws.predicted_eq9 == pytest.approx(two_branch_weak_moment(0.0, 1.4))


def test_equal_forces_are_documented_not_a_crash():
    net = random_network(n=25, seed=0)
    net = net.with_forces(np.ones((net.n_contacts, 1)))
    smp = force_sample(net)
    assert np.allclose(smp.x, 1.0)
    tail = fit_exponential_tail(smp)
    assert not tail.defined and np.isnan(tail.aic)
    assert "0 contact(s) with N/<N> > 1" in tail.message
    assert "power_law fit undefined" in fit_power_law(smp).message
    assert "all forces are equal" in fit_mueth(smp).message
    ws = weak_strong(smp, alpha=tail.params.get("beta"), beta=None)
    assert ws.n_weak == 0 and ws.weak_fraction == 0.0 and ws.pressure_share == 0.0
    assert "weak network is empty" in ws.message and "no prediction" in ws.message
    cmp = compare_models(smp, n_boot=0)
    assert cmp.best is None and "no model could be fitted" in cmp.message
    sn = strong_network(net, smp)
    assert sn["n_strong_contacts"] == net.n_contacts


def test_force_sample_exclusions_are_reported():
    net = random_network(n=36, seed=3)
    r = np.array(net.meta["r0"])[:, 0].copy()
    r[:3] = 0.0
    r[3] = 1e-12
    net = net.with_forces(r[:, None])
    s = force_sample(net)
    assert s.n_below_floor == 4 and s.n == net.n_contacts - 4
    assert s.mean_force == pytest.approx(r[r > 1e-6].mean())
    assert s.x.mean() == pytest.approx(1.0)
    sw = force_sample(net, exclude_walls=True)
    n_wall = int(net.is_wall_contact.sum())
    assert sw.n_wall_excluded == n_wall
    assert sw.n == int((~net.is_wall_contact & (r > 1e-6)).sum())
    big = force_sample(net, floor=0.9)
    assert big.n_below_floor > s.n_below_floor
    with pytest.raises(ContactoptError, match="floor must be >= 0"):
        force_sample(net, floor=-1)
    with pytest.raises(ContactoptError, match="carries no contact forces"):
        force_sample(random_network(n=9))


def test_histogram_linear_and_log():
    x = sample_two_branch(0.0, 1.4, 5000, seed=0)
    h = histogram(x, bins=25)
    assert h.counts.sum() == x.size
    assert np.sum(h.density * np.diff(h.edges)) == pytest.approx(1.0)
    assert np.all(h.density_err[h.counts > 0] > 0)
    hl = histogram(x, bins=20, scale="log")
    assert np.allclose(np.diff(np.log(hl.edges)), np.log(hl.edges[1] / hl.edges[0]))
    assert hl.centres[0] == pytest.approx(np.sqrt(hl.edges[0] * hl.edges[1]))
    # uniform weak branch: flat density below 1, close to k
    low = h.centres < 0.9
    assert np.allclose(h.density[low], two_branch_k(0.0, 1.4), atol=5 * h.density_err[low].max())
    with pytest.raises(ContactoptError, match="scale must be 'linear' or 'log'"):
        histogram(x, scale="cubic")  # type: ignore[arg-type]


def test_strong_network_connectivity_on_a_lattice():
    net = fig8_network(nx=8, ny=6, removal=0.0)
    # forces: strong vertical chains in column 0 contacts, weak elsewhere
    rn = np.full(net.n_contacts, 0.5)
    pp = ~net.is_wall_contact
    vertical = pp & (np.abs(net.normals[:, 1]) > 0.5)
    rn[vertical] = 3.0
    net = net.with_forces(rn[:, None])
    smp = force_sample(net)
    sn = strong_network(net, smp)
    assert sn["n_strong_contacts"] == int(vertical.sum())
    # inclined contacts of a triangular lattice alternate: the strong network spans the whole height
    assert sn["largest_extent"][1] == pytest.approx(np.ptp(net.positions[:, 1]))
    assert sn["n_components"] >= 1 and sn["largest_contacts"] <= sn["n_strong_contacts"]
    # a chain spanning 6 rows has at least 5 contacts end to end
    assert 5 <= sn["largest_chain_length"] <= sn["largest_contacts"]


def test_strong_network_chain_length_of_a_line():
    # one horizontal row of 6 disks between two walls, all contacts strong: a chain of 5 contacts
    from contactopt.bodies import Wall
    from contactopt.network import ContactNetwork

    pos = np.column_stack([1.0 + 2 * np.arange(6), np.ones(6)])
    walls = [Wall([0, 0], [1, 0], name="left"), Wall([12, 0], [-1, 0], name="right")]
    pairs = [[i, i + 1] for i in range(5)] + [[6, 0], [7, 5]]
    net = ContactNetwork(pos, np.ones(6), pairs, boundaries=walls, forces=np.ones((7, 1)))
    sn = strong_network(net, force_sample(net))
    assert sn["largest_chain_length"] == 5 and sn["largest_walls"] == ["left", "right"]
    assert sn["n_components"] == 1 and sn["largest_extent"] == [10.0, 0.0]


def test_mueth_bootstrap_newton_matches_lbfgsb(monkeypatch):
    import contactopt.distribution as dist

    rng = np.random.default_rng(9)
    x = rng.exponential(1.0, 3000) + rng.uniform(0, 0.5, 3000)
    fast = dist.fit_mueth(x / x.mean(), n_boot=10, seed=2)
    monkeypatch.setattr(dist, "_newton_2d", lambda *a, **k: None)
    slow = dist.fit_mueth(x / x.mean(), n_boot=10, seed=2)
    assert fast.params == slow.params
    for k in ("b", "beta"):
        assert fast.stderr[k] == pytest.approx(slow.stderr[k], rel=1e-3)


# ------------------------------------------------------- degenerate samples
def test_fits_on_few_contacts_warn_and_record_it():
    x = sample_two_branch(0.0, 1.4, 110, seed=3)  # about 64 weak and 46 strong contacts
    n_strong = int(np.sum(x >= 1 - 1e-9))
    assert x.size - n_strong >= MIN_FIT_CONTACTS > n_strong
    with pytest.warns(UserWarning, match=rf"exponential_tail fit: {int(np.sum(x > 1))} contacts with N/<N> > 1 "
                                         rf"\(fewer than {MIN_FIT_CONTACTS}\)"):
        tail = fit_exponential_tail(x, n_boot=20)
    assert tail.defined and len(tail.warnings) == 1 and "1/sqrt(n)" in tail.warnings[0]
    assert tail.as_dict()["warnings"] == tail.warnings and "warnings=[" in repr(tail)
    with pytest.warns(UserWarning, match=rf"two_branch fit: {n_strong} strong contacts"):
        joint = fit_two_branch(x, n_boot=20)
    assert len(joint.warnings) == 1  # the weak branch alone would not warn
    with pytest.warns(UserWarning, match="power_law fit: .* contacts with 0.001 <= N/<N> < 1"):
        fit_power_law(x[::2], n_boot=0)  # about 32 weak contacts
    # enough contacts: no warning at all
    big = sample_two_branch(0.0, 1.4, 2000, seed=3)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        fits = [fit_exponential_tail(big, n_boot=0), fit_power_law(big, n_boot=0), fit_mueth(big, n_boot=0),
                fit_two_branch(big, n_boot=0)]
    assert all(f.defined and f.warnings == [] for f in fits)


def test_sample_without_a_force_network_warns_in_every_fit():
    # 60 disks each pinched between a floor and a lid, no two touching: 120 wall forces, no network
    from contactopt.bodies import Wall
    from contactopt.network import ContactNetwork

    n = 60
    pos = np.column_stack([3.0 * np.arange(n), np.ones(n)])
    walls = [Wall([0, 0], [0, 1], name="floor"), Wall([0, 2], [0, -1], name="lid")]
    pairs = [[n, k] for k in range(n)] + [[n + 1, k] for k in range(n)]
    rn = np.random.default_rng(0).exponential(1.0, n)
    net = ContactNetwork(pos, np.ones(n), pairs, boundaries=walls, forces=np.r_[rn, rn][:, None])
    smp = force_sample(net)
    assert smp.n == 2 * n and smp.z_force_carrying == 0.0
    assert len(smp.warnings) == 1 and "no load-bearing network: 0 force-carrying particle-particle" in smp.warnings[0]
    assert smp.as_dict()["warnings"] == list(smp.warnings)
    for fit in (fit_exponential_tail, fit_power_law, fit_mueth, fit_two_branch):
        with pytest.warns(UserWarning) as caught:
            res = fit(smp, n_boot=0)
        assert res.warnings[0] == smp.warnings[0]
        assert [str(w.message) for w in caught] == [f"{res.model} fit: {w}" for w in res.warnings]
    # a plain array carries no network: only the count rule applies
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert fit_mueth(smp.x, n_boot=0).warnings == []
