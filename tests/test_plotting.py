"""Figures: produced without error, non-empty images of the expected size (contactopt.plotting)."""

from __future__ import annotations

import struct
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import LineCollection  # noqa: E402

from contactopt.bodies import Cylinder, Wall  # noqa: E402
from contactopt.detect import detect_pairs  # noqa: E402
from contactopt.distribution import fit_exponential_tail, fit_power_law, force_sample  # noqa: E402
from contactopt.errors import ContactoptError  # noqa: E402
from contactopt.library import fig8_network, random_network  # noqa: E402
from contactopt.network import ContactNetwork  # noqa: E402
from contactopt.plotting import (  # noqa: E402
    new_axes,
    plot_distribution,
    plot_fabric_rose,
    plot_force_chains,
    plot_force_layer,
    plot_shear_contribution,
    save_figure,
)
from contactopt.stress import shear_contribution  # noqa: E402


def png_size(path: Path) -> tuple[int, int]:
    """Width and height from the PNG header (IHDR), read without matplotlib."""
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG file"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


@pytest.fixture(scope="module")
def small() -> ContactNetwork:
    net = random_network(n=64, seed=3)
    return net.with_forces(np.array(net.meta["r0"]))


def test_force_chains_png_size_and_widths(small, tmp_path):
    ax = plot_force_chains(small, outlines=True)
    lines = [c for c in ax.collections if isinstance(c, LineCollection)]
    forces = lines[0]
    widths = np.asarray(forces.get_linewidths())
    N = small.normal_forces
    # thickness proportional to N, the largest half a mean diameter (default width)
    assert np.allclose(widths / widths.max(), N / N.max())
    assert len(lines) == 2 and len(lines[1].get_segments()) == 4  # the four walls
    out = save_figure(ax, tmp_path / "chains.png", dpi=100)
    assert out.stat().st_size > 5000
    assert png_size(out) == (640, 480)
    pdf = save_figure(ax, tmp_path / "chains.pdf")
    assert pdf.read_bytes()[:5] == b"%PDF-"


def test_distribution_and_shear_and_rose(small, tmp_path):
    x = force_sample(small)
    rng = np.random.default_rng(0)
    other = rng.exponential(1.0, 500)
    fits = {"random": [fit_exponential_tail(x, n_boot=10), fit_power_law(x, n_boot=10)]}
    for scale in ("linlog", "loglog"):
        ax = plot_distribution({"random": x, "exponential": other / other.mean()}, scale=scale, fits=fits)
        assert ax.get_yscale() == "log"
        assert ax.get_xscale() == ("log" if scale == "loglog" else "linear")
        assert len(ax.get_legend().get_texts()) == 4
        out = save_figure(ax, tmp_path / f"p_{scale}.png", dpi=50)
        assert png_size(out) == (320, 240) and out.stat().st_size > 2000
    ax = plot_shear_contribution(shear_contribution(small))
    assert "q/p" in ax.get_title()
    assert png_size(save_figure(ax, tmp_path / "q.png", dpi=80)) == (512, 384)
    ax = plot_fabric_rose(small)
    assert ax.name == "polar"
    assert png_size(save_figure(ax, tmp_path / "rose.png", dpi=50)) == (320, 340)
    with pytest.raises(ContactoptError, match="ax must be polar"):
        plot_fabric_rose(small, ax=new_axes())
    with pytest.raises(ContactoptError, match="scale must be 'linlog' or 'loglog'"):
        plot_distribution(x, scale="semilog")


def test_layer_of_a_3d_cylinder_packing(tmp_path):
    # a small cubic stack in a cylinder with floor and lid
    g = np.stack(np.meshgrid(np.arange(4.0), np.arange(4.0), np.arange(5.0), indexing="ij"), -1).reshape(-1, 3)
    pos = g - np.array([1.5, 1.5, 0.0]) + np.array([0, 0, 0.5])
    bnd = [Cylinder([0, 0, 0], [0, 0, 1], radius=float(np.hypot(1.5, 1.5) + 0.5)),
           Wall([0, 0, 0], [0, 0, 1], name="floor"), Wall([0, 0, 5], [0, 0, -1], name="lid")]
    rad = np.full(len(pos), 0.5)
    pairs, _ = detect_pairs(pos, rad, bnd, tol=1e-9)
    net = ContactNetwork(pos, rad, pairs, boundaries=bnd)
    net = net.with_forces(np.random.default_rng(1).uniform(0.1, 2.0, (net.n_contacts, 1)))
    ax = plot_force_layer(net, axis=1, centre=0.5, thickness=2.2)  # three planes of centres
    segs = [c for c in ax.collections if isinstance(c, LineCollection)]
    colours = segs[0].get_colors()
    assert np.ptp(colours[:, 0]) > 0.1  # grey levels vary with depth
    assert len(segs[-1].get_segments()) == 4  # two cylinder traces, floor and lid
    assert png_size(save_figure(ax, tmp_path / "layer.png", dpi=60)) == (384, 288)
    with pytest.raises(ContactoptError, match="use plot_force_chains for 2D"):
        flat = random_network(n=9)
        plot_force_layer(flat.with_forces(np.ones((flat.n_contacts, 1))))
    with pytest.raises(ContactoptError, match="no particle centre within"):
        plot_force_layer(net, centre=100.0)


def test_fig8_size_draws(tmp_path):
    # 15 000 disks: one LineCollection, so this stays fast (no timing asserted)
    net = fig8_network()
    net = net.with_forces(np.random.default_rng(2).exponential(1.0, (net.n_contacts, 1)))
    ax = plot_force_chains(net)
    assert len(ax.collections[0].get_segments()) == net.n_contacts
    assert save_figure(ax, tmp_path / "fig8.png", dpi=60).stat().st_size > 10000


def test_save_figure_rejects_unknown_suffix(small, tmp_path):
    ax = plot_force_chains(small)
    with pytest.raises(ContactoptError, match="unsupported file type '.bmp'"):
        save_figure(ax, tmp_path / "x.bmp")
    assert list(tmp_path.iterdir()) == []


def test_periodic_contacts_drawn_at_both_ends(tmp_path):
    net = random_network(n=49, boundary="periodic", seed=2)
    net = net.with_forces(np.array(net.meta["r0"]))
    across = int(np.any(net.shifts != 0, axis=1).sum())
    assert across > 0
    ax = plot_force_chains(net)
    chains = ax.collections[0]
    assert len(chains.get_segments()) == net.n_contacts + across
    assert chains.get_clip_box() is not None  # a Rectangle clip becomes a clip box in matplotlib
    assert png_size(save_figure(ax, tmp_path / "periodic.png", dpi=40)) == (256, 192)


def test_lmgc90_figures_label_forces_per_unit_thickness(tmp_path):
    import contactopt

    net = contactopt.read(Path(__file__).parent / "data" / "lmgc90_2d_N1000")
    assert net.force_unit == "N/m"
    ax = plot_force_chains(net)
    key = [t.get_text() for t in ax.get_legend().get_texts()]
    smp = force_sample(net)
    assert key == [f"⟨N⟩ = {smp.mean_force:.3g} N/m", "N = 250 N/m", f"max N = {net.normal_forces.max():.3g} N/m"]
    assert ax.get_title() == f"normal forces: {smp.n} contacts, line width ∝ N"  # values in the key
    # the key's line widths are those of the picture at <N> and at the largest force
    widths = np.asarray(ax.collections[0].get_linewidths())
    handles = ax.get_legend().legend_handles
    assert handles[2].get_linewidth() == pytest.approx(widths.max())
    assert handles[1].get_linewidth() == pytest.approx(widths.max() * 250.0 / net.normal_forces.max())
    assert handles[0].get_linewidth() == pytest.approx(widths.max() * smp.mean_force / net.normal_forces.max())
    legend = plot_distribution({"LMGC90": smp}).get_legend().get_texts()[0].get_text()
    assert legend == f"LMGC90 (n = {smp.n}, ⟨N⟩ = {smp.mean_force:.4g} N/m)"
    assert png_size(save_figure(ax, tmp_path / "lmgc90.png", dpi=100)) == (640, 480)
    # a network that says nothing about its unit is in N
    plain = random_network(n=16, seed=1)
    plain = plain.with_forces(np.ones((plain.n_contacts, 1)))
    assert [t.get_text() for t in plot_force_chains(plain).get_legend().get_texts()] == ["⟨N⟩ = 1 N", "max N = 1 N"]


def test_3d_layer_key_in_newton(tmp_path):
    import contactopt

    net = contactopt.read(Path(__file__).parent / "data" / "yade_3d_N500")
    assert net.force_unit == "N"
    ax = plot_force_layer(net)
    key = [t.get_text() for t in ax.get_legend().get_texts()]
    assert len(key) == 3 and all(k.endswith(" N") for k in key) and key[0].startswith("⟨N⟩ = ")
