"""Figures in the paper's style: force chains, a 3D thin layer, P(N/<N>), q/p
versus xi, and weak/strong fabric roses.

Every function takes ``ax=None`` and returns the axes it drew on. Without an
``ax`` a new :class:`matplotlib.figure.Figure` is made (not registered with
pyplot, so nothing opens a window and nothing leaks between calls; reach it
as ``ax.figure``). :func:`save_figure` writes PNG or PDF atomically. This is
the only module that imports matplotlib.

Line widths of force pictures are in points and proportional to ``N``: the
largest force is drawn ``width`` mean particle diameters thick (measured in
the axes after its aspect is fixed), so the picture reads the same at any
figure size. A key beside the picture shows the widths of ``⟨N⟩`` and of the
largest force with their values in the network's force unit
(:attr:`contactopt.ContactNetwork.force_unit`: N, or N/m for the per-unit-
thickness forces of LMGC90 2D); lengths are in m. Figures write the mean as
``⟨N⟩``; plain text (docstrings, messages) as ``<N>``.

References
----------
Radjai, Roux & Moreau, Chaos 9, 544 (1999), Figs. 1-9, doi:10.1063/1.166428.
"""

from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Rectangle
from numpy.typing import ArrayLike, NDArray

from .bodies import Cylinder, Wall
from .distribution import TIE_TOL, FitResult, ForceSample, force_sample, histogram
from .errors import ContactoptError
from .io._files import atomic_write
from .network import ContactNetwork
from .stress import ShearCurve, stress_state
from .structure import FORCE_FLOOR

__all__ = [
    "plot_force_chains",
    "plot_force_layer",
    "plot_distribution",
    "plot_shear_contribution",
    "plot_fabric_rose",
    "plot_backbone",
    "save_figure",
    "new_axes",
]

FIGSIZE = (6.4, 4.8)
"""Default figure size (inches) of a new figure."""


def new_axes(figsize: tuple[float, float] = FIGSIZE, dpi: float = 100.0, polar: bool = False) -> Axes:
    """A fresh axes on a new (pyplot-free) figure of ``figsize`` inches, constrained layout
    (labels are never clipped; the pixel size stays ``figsize * dpi``)."""
    fig = Figure(figsize=figsize, dpi=dpi, layout="constrained")
    return fig.add_subplot(projection="polar" if polar else None)


def save_figure(obj: Axes | Figure, path: str | os.PathLike[str], dpi: float = 150.0) -> Path:
    """Save the figure of ``obj`` to ``path`` (format from the suffix: .png, .pdf, .svg),
    atomically (temporary file in the same folder, then ``os.replace``).

    The image is ``figsize * dpi`` pixels (no tight bounding box, so the size is
    predictable).

    Raises
    ------
    ContactoptError
        For an unsupported suffix.
    """
    fig = obj if isinstance(obj, Figure) else obj.figure
    out = Path(path)
    fmt = out.suffix.lower().lstrip(".")
    if fmt not in ("png", "pdf", "svg"):
        raise ContactoptError(f"save_figure: unsupported file type {out.suffix!r} for {out}; use .png, .pdf or .svg")
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out, lambda fh: fig.savefig(fh, format=fmt, dpi=dpi), binary=True)  # type: ignore[union-attr]
    return out


# ---------------------------------------------------------- force pictures
def _points_per_unit(ax: Axes) -> float:
    """Display points per data unit along x after the aspect is applied."""
    ax.apply_aspect()
    (x0, _), (x1, _) = ax.transData.transform([(0.0, 0.0), (1.0, 0.0)])
    return float(abs(x1 - x0) * 72.0 / ax.figure.dpi)


def _normal_forces(network: ContactNetwork, r: ArrayLike | None) -> NDArray[np.float64]:
    if r is None:
        return network.normal_forces
    return np.asarray(r, dtype=float).reshape(network.n_contacts, -1)[:, 0]


def _segments(network: ContactNetwork, idx: NDArray[np.int64]) -> NDArray[np.float64]:
    """(k, 2, d) segments: centre to centre (through the periodic image) or centre to wall contact point."""
    i, j = network.pairs[idx, 0], network.pairs[idx, 1]
    pp = i < network.n_particles
    start = np.where(pp[:, None], network.positions[np.where(pp, i, 0)], network.positions[j])
    end = np.where(pp[:, None], start + network.branch_vectors[idx], network.points[idx])
    return np.stack([start, end], axis=1)


def _wall_segment(wall: Wall, pts: NDArray[np.float64], rad: NDArray[np.float64], u: int, v: int
                  ) -> NDArray[np.float64] | None:
    """The wall's trace in the (u, v) plane, spanning the particles' extent; None if it has none."""
    n2 = np.array([wall.normal[u], wall.normal[v]])
    if np.linalg.norm(n2) < 1e-9:
        return None
    n2 = n2 / np.linalg.norm(n2)
    t2 = np.array([-n2[1], n2[0]])
    p2 = np.array([wall.point[u], wall.point[v]])
    s = (pts - p2) @ t2
    lo, hi = float((s - rad).min()), float((s + rad).max())
    return np.array([p2 + lo * t2, p2 + hi * t2])


def _force_key(ax: Axes, N: NDArray[np.float64], points_per_force: float, unit: str, color: Any) -> None:
    """Legend beside the axes: the line widths of ``⟨N⟩`` and of the largest force, with their values."""
    mean, top = float(N.mean()), float(N.max())
    handles = [Line2D([], [], color=color, lw=mean * points_per_force, solid_capstyle="butt",
                      label=f"⟨N⟩ = {mean:.3g} {unit}"),
               Line2D([], [], color=color, lw=top * points_per_force, solid_capstyle="butt",
                      label=f"max N = {top:.3g} {unit}")]
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), fontsize=8, borderaxespad=0.0,
              handlelength=2.5, title="line width ∝ N", title_fontsize=8)


def _finish_map(ax: Axes, pts: NDArray[np.float64], rad: NDArray[np.float64], extra: NDArray[np.float64]) -> None:
    allp = np.vstack([pts - rad[:, None], pts + rad[:, None], extra.reshape(-1, 2)])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.02 * float(np.max(hi - lo)) + float(rad.mean())
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")


def plot_force_chains(
    network: ContactNetwork,
    r: ArrayLike | None = None,
    ax: Axes | None = None,
    width: float = 0.5,
    outlines: bool = False,
    walls: bool = True,
    color: Any = "k",
    floor: float = FORCE_FLOOR,
    title: str | None = None,
) -> Axes:
    """Force-chain picture of a 2D network (the paper's Figs. 1, 6, 8).

    Each force-carrying contact is a segment between the centres of its two
    particles (or from the centre to the contact point on a wall), as thick as
    its normal force: the largest force is ``width`` mean diameters thick; a
    key beside the axes gives the widths of ``⟨N⟩`` and of the largest force
    in :attr:`ContactNetwork.force_unit`. In a periodic cell (drawn dashed) a
    contact across the boundary is drawn from both ends towards the images,
    clipped to the cell.

    Parameters
    ----------
    network : ContactNetwork
        2D, with forces (or ``r``).
    r : (n_c, m) array_like, optional
        Local reactions; default the network's forces.
    ax : Axes, optional
    width : float
        Thickness of the largest force, in mean particle diameters.
    outlines : bool
        Draw the particles' outlines (thin grey circles).
    walls : bool
        Draw the planar walls (grey lines).
    color : matplotlib colour
    floor : float
        Contacts with ``N <= floor <N+>`` are not drawn
        (:func:`contactopt.structure.force_carrying`).
    title : str, optional

    Raises
    ------
    ContactoptError
        For a 3D network (use :func:`plot_force_layer`).
    """
    if network.dim != 2:
        raise ContactoptError(f"plot_force_chains: the network is {network.dim}D; use plot_force_layer for 3D")
    ax = new_axes() if ax is None else ax
    smp = force_sample(network, r, floor=floor)
    N = _normal_forces(network, r)[smp.contacts]
    seg = _segments(network, smp.contacts)
    cell_patch = None
    if network.cell is not None:
        # a contact through a periodic boundary is drawn at both of its ends, clipped to the cell
        across = np.flatnonzero(np.any(network.shifts[smp.contacts] != 0, axis=1))
        j = network.pairs[smp.contacts[across], 1]
        xj = network.positions[j]
        seg = np.concatenate([seg, np.stack([xj - network.branch_vectors[smp.contacts[across]], xj], axis=1)])
        N = np.concatenate([N, N[across]])
        lo, hi = network.cell.lo, network.cell.hi
        cell_patch = Rectangle((float(lo[0]), float(lo[1])), float(hi[0] - lo[0]), float(hi[1] - lo[1]),
                               fill=False, ls="--", lw=1.0, ec="0.4")
    wall_segs = []
    if walls:
        for b in network.boundaries:
            if isinstance(b, Wall):
                s = _wall_segment(b, network.positions, network.radii, 0, 1)
                if s is not None:
                    wall_segs.append(s)
    extra = np.array(wall_segs) if wall_segs else np.zeros((0, 2))
    _finish_map(ax, network.positions, network.radii, extra)
    ppu = _points_per_unit(ax)
    scale = width * 2.0 * float(network.radii.mean()) * ppu / float(N.max())
    if outlines:
        ax.add_collection(EllipseCollection(
            2 * network.radii, 2 * network.radii, np.zeros(network.n_particles), units="xy",
            offsets=network.positions, offset_transform=ax.transData, facecolors="none",
            edgecolors="0.65", linewidths=0.4))
    chains = ax.add_collection(LineCollection(list(seg), linewidths=N * scale, colors=color, capstyle="round"))
    if cell_patch is not None:
        ax.add_patch(cell_patch)
        chains.set_clip_path(cell_patch)
    if wall_segs:
        ax.add_collection(LineCollection(wall_segs, linewidths=2.0, colors="0.4"))
    _force_key(ax, N, scale, network.force_unit, color)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title if title is not None else
                 f"normal forces ({smp.n} contacts, line width ∝ N, max {N.max():.3g} {network.force_unit})",
                 fontsize=10)
    return ax


def plot_force_layer(
    network: ContactNetwork,
    r: ArrayLike | None = None,
    axis: int = 1,
    centre: float | None = None,
    thickness: float | None = None,
    ax: Axes | None = None,
    width: float = 0.5,
    floor: float = FORCE_FLOOR,
    title: str | None = None,
) -> Axes:
    """Forces in a thin layer of a 3D packing, projected, grey level by depth (Fig. 4), with a key of the
    line widths in the network's force unit.

    The layer is ``|x_axis - centre| <= thickness / 2`` (default: the median
    centre and 3 mean diameters). Contacts between two particles of the layer,
    and wall contacts of its particles, are projected on the plane of the other
    two axes; segments and the particle centres (dots) are darker the nearer
    they are to the viewer (small coordinate along ``axis``). The traces of
    planar walls and of a cylinder whose axis lies in the plane are drawn.

    Raises
    ------
    ContactoptError
        For a 2D network, a bad axis, or an empty layer.
    """
    if network.dim != 3:
        raise ContactoptError(f"plot_force_layer: the network is {network.dim}D; use plot_force_chains for 2D")
    if axis not in (0, 1, 2):
        raise ContactoptError(f"plot_force_layer: axis must be 0, 1 or 2, got {axis}")
    ax = new_axes() if ax is None else ax
    u, v = (k for k in range(3) if k != axis)
    depth = network.positions[:, axis]
    c = float(np.median(depth)) if centre is None else float(centre)
    t = 6.0 * float(network.radii.mean()) if thickness is None else float(thickness)
    inside = np.abs(depth - c) <= 0.5 * t
    if not inside.any():
        raise ContactoptError(f"plot_force_layer: no particle centre within {t / 2:g} of {c:g} along axis {axis}")
    smp = force_sample(network, r, floor=floor)
    i, j = network.pairs[smp.contacts, 0], network.pairs[smp.contacts, 1]
    pp = i < network.n_particles
    keep = inside[j] & np.where(pp, inside[np.where(pp, i, 0)], True)
    idx = smp.contacts[keep]
    N = _normal_forces(network, r)[idx]
    seg3 = _segments(network, idx)
    seg = seg3[:, :, [u, v]]
    seg_depth = seg3[:, :, axis].mean(axis=1)
    pts = network.positions[inside][:, [u, v]]
    rad = network.radii[inside]
    lo, hi = c - 0.5 * t, c + 0.5 * t
    grey = lambda z: np.clip(0.7 * (z - lo) / (hi - lo), 0.0, 0.7)  # noqa: E731
    wall_segs = []
    for b in network.boundaries:
        if isinstance(b, Wall):
            s = _wall_segment(b, pts, rad, u, v)
            if s is not None:
                wall_segs.append(s)
        elif isinstance(b, Cylinder) and abs(b.axis[axis]) < 1e-9:
            off = c - b.point[axis]
            half = np.sqrt(max(b.radius**2 - off**2, 0.0))
            ax_dir = np.array([b.axis[u], b.axis[v]])
            side = np.array([-ax_dir[1], ax_dir[0]])
            base = np.array([b.point[u], b.point[v]])
            s_ax = (pts - base) @ ax_dir
            a0, a1 = float((s_ax - rad).min()), float((s_ax + rad).max())
            for sgn in (-1.0, 1.0):
                q = base + sgn * half * side
                wall_segs.append(np.array([q + a0 * ax_dir, q + a1 * ax_dir]))
    extra = np.array(wall_segs) if wall_segs else np.zeros((0, 2))
    _finish_map(ax, pts, rad, extra)
    ppu = _points_per_unit(ax)
    if N.size:
        scale = width * 2.0 * float(network.radii.mean()) * ppu / float(N.max())
        order = np.argsort(-seg_depth)  # far first, near on top
        g = grey(seg_depth[order])
        ax.add_collection(LineCollection(list(seg[order]), linewidths=N[order] * scale,
                                         colors=np.column_stack([g, g, g]), capstyle="round"))
        _force_key(ax, N, scale, network.force_unit, "k")
    gp = grey(network.positions[inside, axis])
    ax.scatter(pts[:, 0], pts[:, 1], s=4.0, c=np.column_stack([gp, gp, gp]), zorder=3, linewidths=0)
    if wall_segs:
        ax.add_collection(LineCollection(wall_segs, linewidths=2.0, colors="0.4"))
    names = "xyz"
    ax.set_xlabel(f"{names[u]} (m)")
    ax.set_ylabel(f"{names[v]} (m)")
    ax.set_title(title if title is not None else
                 f"layer |{names[axis]} - {c:.3g}| <= {t / 2:.3g} m: {idx.size} contacts, "
                 "width ∝ N, darker = nearer", fontsize=10)
    return ax


# ------------------------------------------------------------ distributions
_FIT_STYLE = {"exponential_tail": "--", "power_law": ":", "mueth": "-.", "two_branch": "-", "exponential": (0, (5, 5))}


def _fit_label(fit: FitResult) -> str:
    sym = {"alpha": "α", "beta": "β", "b": "b", "scale": "scale"}
    names = {"exponential_tail": ["beta"], "power_law": ["alpha"], "mueth": ["b", "beta"],
             "two_branch": ["alpha", "beta"], "exponential": ["scale"]}[fit.model]
    parts = [f"{sym[k]}={fit.params[k]:.2f}±{fit.stderr.get(k, np.nan):.2f}" for k in names]
    return f"{fit.model.replace('_', ' ')}: " + ", ".join(parts)


def plot_distribution(
    samples: Mapping[str, ArrayLike | ForceSample] | ArrayLike | ForceSample,
    ax: Axes | None = None,
    scale: str = "linlog",
    bins: int = 30,
    fits: Mapping[str, FitResult | Sequence[FitResult]] | None = None,
    title: str | None = None,
) -> Axes:
    """P(N/<N>) of one or several networks on lin-log or log-log axes (Figs. 2, 3, 5, 7).

    Parameters
    ----------
    samples : mapping label -> ForceSample or array of N/<N>, or one of them
        The legend gives each sample's size and, for a ForceSample, its
        ``⟨N⟩`` in its network's force unit.
    ax : Axes, optional
    scale : {"linlog", "loglog"}
        ``"linlog"``: linear bins, logarithmic P; ``"loglog"``: logarithmic bins
        and both axes logarithmic.
    bins : int
    fits : mapping label -> FitResult or list of FitResult, optional
        Fitted densities overlaid (over each fit's range, clipped to the
        occupied bins; the P axis starts just below the smallest density);
        labels carry value ± bootstrap error.
    title : str, optional

    Raises
    ------
    ContactoptError
        Unknown scale.
    """
    if scale not in ("linlog", "loglog"):
        raise ContactoptError(f"plot_distribution: scale must be 'linlog' or 'loglog', got {scale!r}")
    ax = new_axes() if ax is None else ax
    data = samples if isinstance(samples, Mapping) else {"": samples}
    markers = "osd^vp<>"
    colours = {label: f"C{k % 10}" for k, label in enumerate(list(data) + [f for f in (fits or {}) if f not in data])}
    xmax, xmin, ymin = 0.0, np.inf, np.inf
    for k, (label, s) in enumerate(data.items()):
        x = s.x if isinstance(s, ForceSample) else np.asarray(s, dtype=float)
        h = histogram(x, bins=bins, scale="linear" if scale == "linlog" else "log")
        ok = h.counts > 0
        dens, err = h.density[ok], h.density_err[ok]
        # on a log axis a lower error bar reaching zero would run off the plot: cap it at 90 %
        about = f"n={x.size}" + (f", ⟨N⟩ = {s.mean_force:.4g} {s.force_unit}" if isinstance(s, ForceSample) else "")
        ax.errorbar(h.centres[ok], dens, yerr=[np.minimum(err, 0.9 * dens), err], fmt=markers[k % len(markers)],
                    ms=4, capsize=2, lw=0.8, color=colours[label], label=f"{label} ({about})" if label else about)
        xmax = max(xmax, float(h.edges[1:][ok].max()))
        xmin = min(xmin, float(h.edges[:-1][ok].min()))
        ymin = min(ymin, float(dens.min()))
    for label, fl in (fits or {}).items():
        for fit in ([fl] if isinstance(fl, FitResult) else list(fl)):
            if not fit.defined:
                continue
            lo = max(fit.fit_range[0], xmin, 1e-6)  # fitted curves stay where there are data
            hi = min(fit.fit_range[1], xmax)
            if hi <= lo:
                continue
            grid = np.geomspace(lo, hi, 200) if scale == "loglog" else np.linspace(lo, hi, 200)
            ax.plot(grid, fit.pdf(grid), ls=_FIT_STYLE.get(fit.model, "-"), lw=1.4, color=colours[label],
                    label=(f"{label}: " if label else "") + _fit_label(fit))
    ax.set_yscale("log")
    if np.isfinite(ymin):
        ax.set_ylim(bottom=0.3 * ymin)
    if scale == "loglog":
        ax.set_xscale("log")
    ax.axvline(1.0, color="0.7", lw=0.8, zorder=0)
    ax.set_xlabel("N / ⟨N⟩")
    ax.set_ylabel("P(N / ⟨N⟩)")
    ax.legend(fontsize=8, loc="upper right" if scale == "linlog" else "lower left")
    if title:
        ax.set_title(title, fontsize=10)
    return ax


def plot_shear_contribution(curve: ShearCurve, ax: Axes | None = None, fabric: bool = True, pressure: bool = True,
                            title: str | None = None) -> Axes:
    """Contribution of the forces below xi to q/p versus xi (Fig. 9).

    The signed ``q(xi)/p`` (and, with ``fabric``, the fabric's
    ``q_phi(xi)/p_phi``) on the left axis; with ``pressure``, ``p(xi)/p`` on a
    right-hand twin axis from 0 to 1, so that the small shear contributions
    stay readable. Returns the left axes.
    """
    ax = new_axes() if ax is None else ax
    handles = ax.plot(curve.xi, curve.q_below, "-", lw=1.8, color="C0", label="q(ξ) / p  (left)")
    if fabric:
        handles += ax.plot(curve.xi, curve.fabric_below, ":", lw=1.6, color="C2", label="fabric q_φ(ξ) / p_φ  (left)")
    if np.isfinite(curve.q_over_p):
        ax.axhline(curve.q_over_p, color="C0", lw=0.7, alpha=0.6)
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.axvline(1.0, color="0.7", lw=0.8)
    ax.set_xlabel("ξ / ⟨N⟩  (forces N < ξ counted)")
    ax.set_ylabel("q(ξ) / p  (signed)")
    ax.set_xlim(0, float(curve.xi[-1]))
    if pressure:
        right = ax.twinx()
        handles += right.plot(curve.xi, curve.p_below, "--", lw=1.2, color="C1", label="p(ξ) / p  (right)")
        right.set_ylim(0, 1.05)
        right.set_ylabel("p(ξ) / p")
    ax.legend(handles=handles, fontsize=8, loc="upper left")
    ttl = title if title is not None else f"contribution of the forces below ξ; total q/p = {curve.q_over_p:.3g}"
    if curve.message:
        ttl += "\n(" + curve.message.split(":")[0] + ")"
    ax.set_title(ttl, fontsize=10)
    return ax


def plot_fabric_rose(
    network: ContactNetwork,
    r: ArrayLike | None = None,
    xi: float = 1.0,
    ax: Axes | None = None,
    bins: int = 36,
    plane: tuple[int, int] = (0, 1),
    floor: float = FORCE_FLOOR,
    title: str | None = None,
) -> Axes:
    """Rose diagram of contact orientations in the weak (``N < xi <N>``) and strong networks.

    Each subnetwork's histogram of normal angles in ``plane`` (3D: the normals
    projected on it) is normalised to unit mean, duplicated at theta + pi, and
    drawn as a closed curve on polar axes; the major principal stress direction
    is marked.

    Raises
    ------
    ContactoptError
        If ``ax`` is not polar.
    """
    if ax is None:
        ax = new_axes(figsize=(6.4, 6.4), polar=True)
    if getattr(ax, "name", "") != "polar":
        raise ContactoptError("plot_fabric_rose: ax must be polar (projection='polar')")
    smp = force_sample(network, r, floor=floor)
    a, b = plane
    ang = np.mod(np.arctan2(network.normals[smp.contacts, b], network.normals[smp.contacts, a]), np.pi)
    weak = smp.x < xi - TIE_TOL
    edges = np.linspace(0, np.pi, bins + 1)
    centres = 0.5 * (edges[1:] + edges[:-1])
    th = np.r_[centres, centres + np.pi, centres[:1]]
    rmax = 0.0
    thr = "⟨N⟩" if xi == 1 else f"{xi:g} ⟨N⟩"
    for sel, label, style in ((weak, f"weak (N < {thr})", "C0"), (~weak, f"strong (N ≥ {thr})", "C3")):
        if not sel.any():
            continue
        cnt, _ = np.histogram(ang[sel], edges)
        rho = cnt / cnt.mean()
        rr = np.r_[rho, rho, rho[:1]]
        rmax = max(rmax, float(rr.max()))
        ax.plot(th, rr, color=style, lw=1.6, label=f"{label}, {int(sel.sum())} contacts")
        ax.fill(th, rr, color=style, alpha=0.15)
    st = stress_state(network, r)
    e1 = st.principal_directions[:, 0]
    phi = float(np.arctan2(e1[b], e1[a]))
    for s in (phi, phi + np.pi):
        ax.plot([s, s], [0, rmax * 1.05], color="k", lw=1.0, ls="--")
    ax.plot([], [], color="k", lw=1.0, ls="--", label="major stress direction")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=2)
    names = "xyz"
    ax.set_title(title if title is not None else
                 f"contact orientations in the {names[a]}{names[b]} plane\n(radius: angular density / its mean)",
                 fontsize=10, pad=14)
    return ax


# ------------------------------------------------------------ backbone
REASON_COLOURS = {"isolated": "tab:gray", "too_few_contacts": "tab:blue", "needs_tension": "tab:orange",
                  "friction_saturated": "tab:red", "collective": "tab:purple"}
"""Colour of each removal reason (:data:`contactopt.static.backbone.REASONS`) in :func:`plot_backbone`."""


def plot_backbone(
    backbone: Any,
    ax: Axes | None = None,
    width: float = 0.5,
    axis: int = 1,
    centre: float | None = None,
    thickness: float | None = None,
    title: str | None = None,
) -> Axes:
    """Force chains of a backbone with the removed particles marked by reason.

    2D: :func:`plot_force_chains` of the backbone's forces (zero on the removed
    contacts) with every removed particle filled in the colour of its reason
    (:data:`REASON_COLOURS`) and a key of the reasons beside the force key. 3D:
    the same on :func:`plot_force_layer`'s thin layer (``axis``, ``centre``,
    ``thickness`` as there), removed particles of the layer as coloured dots.

    Parameters
    ----------
    backbone : contactopt.Backbone
        The result of :func:`contactopt.backbone`.
    ax : Axes, optional
    width : float
        Thickness of the largest force, in mean particle diameters.
    axis, centre, thickness
        3D only: the layer (see :func:`plot_force_layer`).
    title : str, optional
    """
    net = backbone.network
    ax = new_axes() if ax is None else ax
    r = backbone.forces
    carrying = bool(np.any(r[:, 0] > 0))
    shown = net.with_forces(r)
    n_rm = int(backbone.removed.size)
    head = title if title is not None else (
        f"backbone: {backbone.n_kept} of {net.n_particles} particles kept, {n_rm} removed (coloured)")
    if net.dim == 2:
        if carrying:
            plot_force_chains(shown, ax=ax, width=width, title=head)
        else:
            _finish_map(ax, net.positions, net.radii, np.zeros((0, 2)))
            ax.set_title(head, fontsize=10)
            ax.set_xlabel("x (m)")
            ax.set_ylabel("y (m)")
        key = ax.get_legend()
        ax.add_collection(EllipseCollection(
            2 * net.radii, 2 * net.radii, np.zeros(net.n_particles), units="xy", offsets=net.positions,
            offset_transform=ax.transData, facecolors="none", edgecolors="0.7", linewidths=0.4))
        rm = backbone.removed
        if rm.size:
            cols = [REASON_COLOURS.get(backbone.reasons.get(int(p), ""), "k") for p in rm]
            ax.add_collection(EllipseCollection(
                2 * net.radii[rm], 2 * net.radii[rm], np.zeros(rm.size), units="xy", offsets=net.positions[rm],
                offset_transform=ax.transData, facecolors=cols, edgecolors="none", alpha=0.55))
    else:
        if carrying:
            plot_force_layer(shown, axis=axis, centre=centre, thickness=thickness, ax=ax, width=width, title=head)
        else:
            ax.set_title(head, fontsize=10)
        key = ax.get_legend()
        u, v = (k for k in range(3) if k != axis)
        depth = net.positions[:, axis]
        c = float(np.median(depth)) if centre is None else float(centre)
        t = 6.0 * float(net.radii.mean()) if thickness is None else float(thickness)
        rm = backbone.removed[np.abs(depth[backbone.removed] - c) <= 0.5 * t]
        if not carrying:
            inside = np.abs(depth - c) <= 0.5 * t
            _finish_map(ax, net.positions[inside][:, [u, v]], net.radii[inside], np.zeros((0, 2)))
        if rm.size:
            cols = [REASON_COLOURS.get(backbone.reasons.get(int(p), ""), "k") for p in rm]
            ax.scatter(net.positions[rm, u], net.positions[rm, v], s=30.0, c=cols, zorder=4, alpha=0.8,
                       linewidths=0)
    present = [k for k in REASON_COLOURS if k in set(backbone.reasons.values())]
    if present:
        if key is not None:
            ax.add_artist(key)
        counts = backbone.reason_counts()
        handles = [Line2D([], [], ls="none", marker="o", ms=7, color=REASON_COLOURS[k], alpha=0.7,
                          label=f"{k.replace('_', ' ')} ({counts[k]})") for k in present]
        ax.legend(handles=handles, loc="lower left", bbox_to_anchor=(1.02, 0.0), fontsize=8, borderaxespad=0.0,
                  title="removed: reason", title_fontsize=8)
    return ax
