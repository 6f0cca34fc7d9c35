"""Figures: produced without error, non-empty images of the expected size (contactopt.plotting)."""

from __future__ import annotations

import re
import struct
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402

from contactopt.bodies import Cylinder, Wall  # noqa: E402
from contactopt.detect import detect_pairs  # noqa: E402
from contactopt.distribution import fit_exponential_tail, fit_power_law, force_sample  # noqa: E402
from contactopt.errors import ContactoptError  # noqa: E402
from contactopt.library import fig8_network, random_network  # noqa: E402
from contactopt.network import ContactNetwork  # noqa: E402
from contactopt.plotting import (  # noqa: E402
    _mean_spacing,
    _points_per_unit,
    new_axes,
    plot_distribution,
    plot_fabric_rose,
    plot_force_chains,
    plot_force_layer,
    plot_shear_contribution,
    rose_bins,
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


# ------------------------------------------------ what a printed figure needs
RAW_FLOAT = re.compile(r"\(\s*[-+]?\d+(\.\d+)?e[-+]?\d+")  # "(5e-15 ..." in a legend entry


def _outside(ax, xy: np.ndarray, tol: float = 1e-9) -> bool:
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    dx, dy = tol * (x1 - x0), tol * (y1 - y0)
    xy = np.asarray(xy, dtype=float).reshape(-1, 2)
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    return bool(np.any((xy[:, 0] < x0 - dx) | (xy[:, 0] > x1 + dx) | (xy[:, 1] < y0 - dy) | (xy[:, 1] > y1 + dy)))


def assert_inside_axes(ax) -> None:
    """Every data-space line, collection and patch lies within the axes' limits, or is clipped to a path
    that does (a contact drawn towards a periodic image is clipped to the cell)."""
    for art in list(ax.lines) + list(ax.collections) + list(ax.patches):
        if art.get_transform() != ax.transData and not isinstance(art, EllipseCollection):
            continue  # axhline/axvline and the like live in axes coordinates
        clip = art.get_clip_path()
        if clip is not None:
            path, trans = clip.get_transformed_path_and_affine()
            box = ax.transData.inverted().transform(trans.transform(path.vertices))
            assert not _outside(ax, box, 1e-6), f"{art}: clip path outside the axes"
            continue
        if isinstance(art, LineCollection):
            pts = np.concatenate([np.asarray(s) for s in art.get_segments()]) if art.get_segments() else np.zeros((0, 2))
        elif isinstance(art, EllipseCollection):
            pts = art.get_offsets()
        elif hasattr(art, "get_xydata"):
            pts = art.get_xydata()
        elif hasattr(art, "get_offsets") and not hasattr(art, "get_path"):
            pts = art.get_offsets()
        elif hasattr(art, "get_verts"):
            pts = ax.transData.inverted().transform(art.get_verts()) if art.get_verts().size else np.zeros((0, 2))
        else:
            continue
        assert not _outside(ax, pts), f"{art} draws outside the axes limits"


def clip_vertices(ax, art) -> np.ndarray:
    """The vertices of an artist's clip path, in data coordinates."""
    path, trans = art.get_clip_path().get_transformed_path_and_affine()
    return ax.transData.inverted().transform(trans.transform(path.vertices))


def legend_texts(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def colourbars(ax) -> list:
    return [a for a in ax.figure.axes if a.get_label() == "<colorbar>"]


def test_force_chains_units_key_caps_and_clipping(small):
    ax = plot_force_chains(small, outlines=True)
    assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
    key = legend_texts(ax)
    assert len(key) == 3 and key[0].startswith("⟨N⟩ = ") and key[2].startswith("max N = ")
    assert all(k.endswith(" N") for k in key) and ax.get_legend().get_title().get_text() == "line width ∝ N"
    chains = [c for c in ax.collections if isinstance(c, LineCollection)][0]
    assert chains.get_capstyle() == "butt"  # no round caps past the walls
    # lines and outlines clipped to the box inside the four walls
    discs = [c for c in ax.collections if isinstance(c, EllipseCollection)][0]
    for art in (chains, discs):
        box = clip_vertices(ax, art)
        lo, hi = box.min(axis=0), box.max(axis=0)
        walls = {b.name: float(b.point @ np.abs(b.normal)) for b in small.boundaries}
        assert lo == pytest.approx([walls["lo0"], walls["lo1"]]) and hi == pytest.approx([walls["hi0"], walls["hi1"]])
    assert_inside_axes(ax)


def test_force_chain_width_scales_with_the_spacing():
    net = random_network(n=100, seed=1)
    net = net.with_forces(np.array(net.meta["r0"]))
    ax = plot_force_chains(net)
    widths = np.asarray([c for c in ax.collections if isinstance(c, LineCollection)][0].get_linewidths())
    spacing_pt = _mean_spacing(net) * _points_per_unit(ax)
    assert widths.max() < spacing_pt  # lines never merge into a solid picture
    assert widths.max() == pytest.approx(0.4 * spacing_pt, rel=1e-6)  # the default width, after the layout
    # the key's thickest sample is the picture's thickest line
    assert ax.get_legend().legend_handles[-1].get_linewidth() == pytest.approx(widths.max())
    wide = plot_force_chains(net, width=0.8)
    w2 = np.asarray([c for c in wide.collections if isinstance(c, LineCollection)][0].get_linewidths())
    assert w2.max() == pytest.approx(0.8 * _mean_spacing(net) * _points_per_unit(wide), rel=1e-6)


def test_periodic_outlines_are_wrapped_into_the_cell():
    net = random_network(n=49, boundary="periodic", seed=2)
    net = net.with_forces(np.array(net.meta["r0"]))
    ax = plot_force_chains(net, outlines=True)
    discs = [c for c in ax.collections if isinstance(c, EllipseCollection)][0]
    assert len(discs.get_offsets()) > net.n_particles  # images of the discs that cross the cell
    cell = [c for c in ax.collections if isinstance(c, LineCollection)][1]
    assert len(cell.get_segments()) == 4 and cell.get_linestyle()[0][1] is not None  # dashed
    box = clip_vertices(ax, discs)
    assert box.min(axis=0) == pytest.approx(net.cell.lo) and box.max(axis=0) == pytest.approx(net.cell.hi)
    assert_inside_axes(ax)


def test_layer_titles_colour_bar_and_lids(tmp_path):
    g = np.stack(np.meshgrid(np.arange(4.0), np.arange(4.0), np.arange(5.0), indexing="ij"), -1).reshape(-1, 3)
    pos = g - np.array([1.5, 1.5, 0.0]) + np.array([0, 0, 0.5])
    R = float(np.hypot(1.5, 1.5) + 0.5)
    bnd = [Cylinder([0, 0, 0], [0, 0, 1], radius=R), Wall([0, 0, 0], [0, 0, 1], name="floor"),
           Wall([0, 0, 5], [0, 0, -1], name="lid")]
    rad = np.full(len(pos), 0.5)
    pairs, _ = detect_pairs(pos, rad, bnd, tol=1e-9)
    net = ContactNetwork(pos, rad, pairs, boundaries=bnd)
    net = net.with_forces(np.random.default_rng(1).uniform(0.1, 2.0, (net.n_contacts, 1)))
    ax = plot_force_layer(net, axis=1, centre=-0.5, thickness=2.2)
    assert ax.get_title() == "layer |y − y₀| ≤ 1.1 m, y₀ = −0.5 m (167 contacts)"
    assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "z (m)"
    (cb,) = colourbars(ax)
    assert cb.get_ylabel() == "y (m): darker = nearer"
    walls = [c for c in ax.collections if isinstance(c, LineCollection)][-1].get_segments()
    half = np.sqrt(R**2 - 0.5**2)
    lids = [s for s in walls if np.ptp(s[:, 1]) < 1e-12]
    sides = [s for s in walls if np.ptp(s[:, 0]) < 1e-12]
    # the lids run to the cylinder's wall (its chord at the layer), the walls from floor to lid
    assert len(lids) == 2 and all(sorted(s[:, 0]) == pytest.approx([-half, half]) for s in lids)
    assert len(sides) == 2 and all(sorted(s[:, 1]) == pytest.approx([0.0, 5.0]) for s in sides)
    assert ax.collections[0].get_capstyle() == "butt" and ax.collections[0].get_clip_path() is not None
    assert_inside_axes(ax)
    # seen along the axis the cylinder is a circle, the lids have no trace
    top = plot_force_layer(net, axis=2, centre=2.5, thickness=1.2)
    ring = np.concatenate([c.get_segments() for c in top.collections if isinstance(c, LineCollection)][-1])
    assert np.hypot(ring[:, 0], ring[:, 1]) == pytest.approx(R, rel=1e-3)
    assert png_size(save_figure(top, tmp_path / "top.png", dpi=50)) == (320, 240)


def test_layer_of_a_periodic_packing_stays_in_its_cell():
    import contactopt

    net = contactopt.read(Path(__file__).parent / "data" / "yade_3d_N500")
    ax = plot_force_layer(net)
    lines = [c for c in ax.collections if isinstance(c, LineCollection)]
    cell = [c for c in lines if c.get_linestyle()[0][1] is not None][0]
    corners = np.concatenate(cell.get_segments())
    assert corners.min(axis=0) == pytest.approx(net.cell.lo[[0, 2]])
    assert corners.max(axis=0) == pytest.approx(net.cell.hi[[0, 2]])
    clip = clip_vertices(ax, lines[0])
    assert clip.min(axis=0) == pytest.approx(net.cell.lo[[0, 2]]) and clip.max(axis=0) == pytest.approx(net.cell.hi[[0, 2]])
    assert "- -" not in ax.get_title() and "≤" in ax.get_title()
    assert len(colourbars(ax)) == 1
    assert_inside_axes(ax)


def test_distribution_legend_notation_colours_and_bars(small):
    from contactopt.commands.demo import _LEGEND

    x = force_sample(small)
    rng = np.random.default_rng(0)
    other = rng.exponential(1.0, 300)
    fits = {"one fit": fit_exponential_tail(other / other.mean(), n_boot=10),
            "random": [fit_exponential_tail(x, n_boot=10), fit_power_law(x, n_boot=10)]}
    for scale in ("linlog", "loglog"):
        ax = plot_distribution({"random": x, "one fit": other / other.mean()}, scale=scale, fits=fits,
                               title="P(N/<N>)")
        texts = legend_texts(ax)
        assert len(texts) == 5
        assert not any(RAW_FLOAT.search(t) for t in texts) and not any("<N>" in t for t in texts + [ax.get_title()])
        assert ax.get_title() == "P(N/⟨N⟩)" and ax.get_xlabel() == "N / ⟨N⟩" and ax.get_ylabel() == "P(N / ⟨N⟩)"
        # each sample, then its fits
        assert texts[0].startswith("random (n = ") and texts[3].startswith("one fit (n = 300)")
        assert texts[1].startswith("random: exponential tail (Eq. 1), β = ")
        assert texts[4].startswith("exponential tail (Eq. 1), β = ")  # in its sample's colour: no name
        colour = {ln.get_label(): matplotlib.colors.to_hex(ln.get_color()) for ln in ax.lines}
        own = [colour[t] for t in texts[1:3]]
        marks = [matplotlib.colors.to_hex(c.lines[0].get_color()) for c in ax.containers]
        assert len(set(own)) == 2 and not set(own) & set(marks)  # two fits of one sample: colours of their own
        assert colour[texts[4]] == marks[1]  # the only fit of a sample takes its colour
        # lower error bars end above zero and inside the axes
        bottom = ax.get_ylim()[0]
        for c in ax.containers:
            ends = np.concatenate([np.asarray(s)[:, 1] for s in c.lines[2][0].get_segments()])
            assert ends.min() > 0 and ends.min() >= bottom
        assert_inside_axes(ax)
        # the legend hides no point nor bar
        ax.figure.draw_without_rendering()
        box = ax.get_legend().get_window_extent()
        for c in ax.containers:
            xy = ax.transData.transform(np.concatenate([np.asarray(s) for s in c.lines[2][0].get_segments()]))
            assert not np.any((xy[:, 0] >= box.x0) & (xy[:, 0] <= box.x1) & (xy[:, 1] >= box.y0) & (xy[:, 1] <= box.y1))
    # the demo's legend entries are words
    assert not any(RAW_FLOAT.search(v) or "<N>" in v for v in _LEGEND.values())


def test_shear_curve_reaches_its_total_off_the_spine(small):
    curve = shear_contribution(small)
    ax = plot_shear_contribution(curve)
    q = ax.lines[0]
    assert ax.get_xlim()[1] > curve.xi[-1] * 1.05  # the last step is seen before the spine
    assert q.get_xdata()[-1] == pytest.approx(ax.get_xlim()[1]) and q.get_ydata()[-1] == pytest.approx(curve.q_below[-1])
    assert ax.get_ylim()[1] > max(curve.q_over_p, np.nanmax(curve.q_below)) + 0.03 * np.ptp(ax.get_ylim())
    assert f"total q / p = {curve.q_over_p:.3g}" in legend_texts(ax)
    assert ax.get_xlabel().startswith("ξ / ⟨N⟩") and ax.get_ylabel() == "q(ξ) / p  (signed)"
    assert_inside_axes(ax)


def test_fabric_rose_bars_bins_walls_and_labels():
    rng = np.random.default_rng(0)
    assert rose_bins(rng.uniform(0, np.pi, 167)) == 8
    assert rose_bins(rng.uniform(0, np.pi, 20000)) == 28
    assert rose_bins(rng.uniform(0, np.pi, 10**6)) == 36
    # a narrow fabric gets narrower bins than a uniform one of the same size
    assert rose_bins(np.mod(rng.normal(1.0, 0.2, 2000), np.pi)) > rose_bins(rng.uniform(0, np.pi, 2000))
    assert rose_bins(np.array([0.3, 0.3 + np.pi / 2]) % np.pi) == 8

    import contactopt

    net = contactopt.read(Path(__file__).parent / "data" / "lmgc90_2d_N1000")
    ax = plot_fabric_rose(net)
    smp = force_sample(net)
    ang = np.mod(np.arctan2(net.normals[smp.contacts, 1], net.normals[smp.contacts, 0]), np.pi)
    nb = rose_bins(ang)
    assert 8 < nb <= 36 and nb % 2 == 0
    bars = [p for p in ax.patches if isinstance(p, Rectangle)]
    assert len(bars) == 4 * 2 * nb  # weak and strong, particle-particle and wall stacked, at theta and theta + pi
    widths = {round(p.get_width(), 12) for p in bars}
    assert widths == {round(0.48 * np.pi / nb, 12)}
    texts = legend_texts(ax)
    assert any(t.startswith("weak (N < ⟨N⟩), wall: ") for t in texts)
    assert any(t.startswith("strong (N ≥ ⟨N⟩), particle–particle: ") for t in texts)
    assert ax.get_legend().get_title().get_text().startswith(f"{nb} bins of ")
    # radial labels where the bars are short, and none inside the bars
    theta = np.radians(ax.get_rlabel_position()) % np.pi
    heights = np.array([p.get_y() + p.get_height() for p in bars])
    starts = np.array([p.get_x() for p in bars]) % np.pi
    near = np.abs(((starts + 0.24 * np.pi / nb) - theta + np.pi / 2) % np.pi - np.pi / 2) < np.pi / nb
    labelled = [float(t.get_text()) for t in ax.get_yticklabels() if t.get_text()]
    assert labelled and min(labelled) > heights[near].max()
    assert heights[near].max() <= np.median(heights)
    # fewer contacts, fewer bins; an explicit count is kept
    assert len([p for p in plot_fabric_rose(net, bins=36).patches if isinstance(p, Rectangle)]) == 4 * 2 * 36
    tiny = random_network(n=16, seed=1)
    tiny = tiny.with_forces(np.array(tiny.meta["r0"]))
    assert plot_fabric_rose(tiny).get_legend().get_title().get_text().startswith("8 bins of 22.5°")
