"""Figures in the paper's style: force chains, a 3D thin layer, P(N/<N>), q/p
versus xi, and weak/strong fabric roses.

Every function takes ``ax=None`` and returns the axes it drew on. Without an
``ax`` a new :class:`matplotlib.figure.Figure` is made (not registered with
pyplot, so nothing opens a window and nothing leaks between calls; reach it
as ``ax.figure``). :func:`save_figure` writes PNG or PDF atomically. This is
the only module that imports matplotlib.

Line widths of force pictures are in points and proportional to ``N``: the
largest force is drawn ``width`` mean particle spacings thick (the mean
centre-to-centre distance of the particle pairs in contact, measured in the
axes after its aspect is fixed), so the picture reads the same at any figure
size and neighbouring lines never merge. Lines have square (butt) ends and are
clipped to the container (the region inside the walls, the periodic cell). A
key beside the picture shows three sample widths, ``⟨N⟩``, a round force and
the largest, in the network's force unit
(:attr:`contactopt.ContactNetwork.force_unit`: N, or N/m for the per-unit-
thickness forces of LMGC90 2D); lengths are in m. Figures write the mean as
``⟨N⟩`` (a ``<N>`` in a label or title given to them is written so too);
plain text (docstrings, messages) as ``<N>``.

References
----------
Radjai, Roux & Moreau, Chaos 9, 544 (1999), Figs. 1-9, doi:10.1063/1.166428.
"""

from __future__ import annotations

import itertools
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.cm import ScalarMappable
from matplotlib.collections import Collection, EllipseCollection, LineCollection
from matplotlib.colors import LinearSegmentedColormap, Normalize
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon
from matplotlib.ticker import MaxNLocator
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
    "rose_bins",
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


def _wrapped_positions(network: ContactNetwork) -> NDArray[np.float64]:
    """Particle centres, brought into the periodic cell along its periodic directions (m)."""
    pos = np.array(network.positions, dtype=float)
    cell = network.cell
    if cell is not None:
        per = np.asarray(cell.periodic, dtype=bool)
        L = cell.hi - cell.lo
        pos[:, per] = cell.lo[per] + np.mod(pos[:, per] - cell.lo[per], L[per])
    return pos


def _segments(network: ContactNetwork, idx: NDArray[np.int64], pos: NDArray[np.float64] | None = None
              ) -> NDArray[np.float64]:
    """(k, 2, d) segments: centre to centre (through the periodic image) or centre to wall contact point,
    from the centres ``pos`` (default the network's)."""
    pos = network.positions if pos is None else pos
    i, j = network.pairs[idx, 0], network.pairs[idx, 1]
    pp = i < network.n_particles
    start = np.where(pp[:, None], pos[np.where(pp, i, 0)], pos[j])
    end = np.where(pp[:, None], start + network.branch_vectors[idx], start + network.points[idx] - network.positions[j])
    return np.stack([start, end], axis=1)


def _periodic_images(network: ContactNetwork, seg: NDArray[np.float64], plane: tuple[int, int]
                     ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Images of the segments (starting inside the periodic cell) whose far end leaves the cell along a
    periodic direction of ``plane``: the segment moved by whole cell lengths so that its end is inside
    (a contact across the boundary is then drawn from both of its particles). Returns the images and
    the positions in ``seg`` of the segments they copy."""
    cell = network.cell
    if cell is None or seg.shape[0] == 0:
        return np.zeros((0, 2, network.dim)), np.zeros(0, dtype=np.int64)
    dims = [k for k in plane if cell.periodic[k]]
    L = cell.hi - cell.lo
    shift = np.zeros((seg.shape[0], network.dim))
    shift[:, dims] = np.floor((seg[:, 1, dims] - cell.lo[dims]) / L[dims]) * L[dims]
    across = np.flatnonzero(np.any(shift != 0.0, axis=1))
    return seg[across] - shift[across][:, None, :], across


def _mean_spacing(network: ContactNetwork) -> float:
    """Mean centre-to-centre distance of the particle pairs in contact (m): the length scale of force
    pictures. A network without particle pairs falls back on the mean diameter."""
    pp = ~network.is_wall_contact
    if not pp.any():
        return 2.0 * float(network.radii.mean())
    return float(np.linalg.norm(network.branch_vectors[pp], axis=1).mean())


def _clip_half_plane(verts: list[NDArray[np.float64]], tags: list[str | None], a: NDArray[np.float64], b: float,
                     tag: str) -> tuple[list[NDArray[np.float64]], list[str | None]]:
    """Sutherland-Hodgman step: the convex polygon ``verts`` cut by ``a . x <= b``. ``tags[k]`` names the
    body the edge from vertex k to k+1 lies on (None for the drawing's own frame); the new edge gets ``tag``."""
    out_v: list[NDArray[np.float64]] = []
    out_t: list[str | None] = []
    n = len(verts)
    for k in range(n):
        p, q, t = verts[k], verts[(k + 1) % n], tags[k]
        fp, fq = float(a @ p - b), float(a @ q - b)
        if fp <= 0.0:
            out_v.append(p)
            out_t.append(t)
        if (fp <= 0.0) != (fq <= 0.0):
            out_v.append(p + (q - p) * (fp / (fp - fq)))
            out_t.append(tag if fp <= 0.0 else t)
    return out_v, out_t


def _container(network: ContactNetwork, plane: tuple[int, int], axis: int | None, depth: float,
               pts: NDArray[np.float64], rad: NDArray[np.float64]
               ) -> tuple[NDArray[np.float64], list[NDArray[np.float64]], list[NDArray[np.float64]], bool]:
    """The section of the region that holds the particles, in ``plane`` at ``x_axis = depth`` (2D: the plane).

    Starts from a frame around the particles and cuts it by the inner side of every planar wall, of a
    cylinder (its section: a strip when its axis lies in the plane, a disc when it is along ``axis``)
    and of the periodic cell's periodic directions. Returns the polygon's vertices (k, 2), the
    segments of its edges that lie on walls and on the cell (each a (2, 2) array), and whether the
    bodies and the cell close it (no edge of the frame is left).
    """
    u, v = plane
    lo = (pts - rad[:, None]).min(axis=0)
    hi = (pts + rad[:, None]).max(axis=0)
    m = 0.5 * float(np.max(hi - lo)) + 4.0 * float(rad.max())
    lo, hi = lo - m, hi + m
    verts = [np.array([lo[0], lo[1]]), np.array([hi[0], lo[1]]), np.array([hi[0], hi[1]]), np.array([lo[0], hi[1]])]
    tags: list[str | None] = [None] * 4

    for body in network.boundaries:
        if isinstance(body, Wall):
            n = np.array([body.normal[u], body.normal[v]])
            if np.linalg.norm(n) < 1e-9:
                continue  # parallel to the plane: no trace
            # inside: normal . (x - point) >= 0
            rhs = float(body.normal @ body.point) - (0.0 if axis is None else float(body.normal[axis]) * depth)
            verts, tags = _clip_half_plane(verts, tags, -n, -rhs, "wall")
        elif isinstance(body, Cylinder):
            a3 = np.asarray(body.axis, dtype=float)
            base = np.array([body.point[u], body.point[v]])
            if axis is not None and abs(a3[axis]) < 1e-9:
                # axis in the plane: the section is the strip |side . (x - base)| <= half chord
                offset = depth - float(body.point[axis])
                half = float(np.sqrt(max(body.radius**2 - offset**2, 0.0)))
                ad = np.array([a3[u], a3[v]]) / np.linalg.norm([a3[u], a3[v]])
                side = np.array([-ad[1], ad[0]])
                for s in (side, -side):
                    verts, tags = _clip_half_plane(verts, tags, s, float(s @ base) + half, "wall")
            elif axis is not None and abs(abs(a3[axis]) - 1.0) < 1e-9:
                # axis along the viewing direction: a disc, cut by 128 tangent half-planes
                for phi in np.linspace(0.0, 2 * np.pi, 128, endpoint=False):
                    s = np.array([np.cos(phi), np.sin(phi)])
                    verts, tags = _clip_half_plane(verts, tags, s, float(s @ base) + body.radius, "wall")
        if len(verts) < 3:
            break
    cell = network.cell
    if cell is not None and len(verts) >= 3:
        for k, ax_k in enumerate(plane):
            if cell.periodic[ax_k]:
                e = np.zeros(2)
                e[k] = 1.0
                verts, tags = _clip_half_plane(verts, tags, e, float(cell.hi[ax_k]), "cell")
                verts, tags = _clip_half_plane(verts, tags, -e, -float(cell.lo[ax_k]), "cell")
    if len(verts) < 3:  # the bodies leave no region (inconsistent input): draw none of them, clip nothing
        frame = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]]])
        return frame, [], [], False
    poly = np.array(verts)
    edges = {"wall": [], "cell": []}  # type: dict[str, list[NDArray[np.float64]]]
    for k, t in enumerate(tags):
        if t is not None:
            edges[t].append(np.array([poly[k], poly[(k + 1) % len(poly)]]))
    return poly, edges["wall"], edges["cell"], all(t is not None for t in tags)


def _nice_value(x: float) -> float:
    """The number of the 1-2-2.5-5 sequence nearest to ``x > 0`` (in ratio)."""
    e = np.floor(np.log10(x))
    cand = np.array([1.0, 2.0, 2.5, 5.0, 10.0]) * 10.0**e
    return float(cand[np.argmin(np.abs(np.log(cand / x)))])


def _force_key(ax: Axes, N: NDArray[np.float64], points_per_force: float, unit: str, color: Any,
               loc: str = "right") -> tuple[Legend, list[float]]:
    """Line-width key: three sample widths, ``⟨N⟩``, a round force between it and the largest, and the
    largest, each labelled in ``unit``; beside the axes (``loc="right"``) or below them."""
    mean, top = float(N.mean()), float(N.max())
    mid = _nice_value(float(np.sqrt(mean * top))) if top > mean else mean
    if not 1.15 * mean < mid < top / 1.15:
        mid = float(np.sqrt(mean * top))
    entries = [(mean, f"⟨N⟩ = {mean:.3g} {unit}")]
    if 1.15 * mean < mid < top / 1.15:
        entries.append((mid, f"N = {mid:.3g} {unit}"))
    entries.append((top, f"max N = {top:.3g} {unit}"))
    handles = [Line2D([], [], color=color, lw=f * points_per_force, solid_capstyle="butt", label=label)
               for f, label in entries]
    fs = 8.0
    height = max(0.7, 1.2 * top * points_per_force / fs)  # rows as tall as the thickest line
    where = (dict(loc="upper left", bbox_to_anchor=(1.02, 1.0)) if loc == "right" else
             dict(loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=len(handles)))
    key = ax.legend(handles=handles, fontsize=fs, borderaxespad=0.0, handlelength=2.5, handleheight=height,
                    title="line width ∝ N", title_fontsize=fs, **where)  # type: ignore[arg-type]
    return key, [f for f, _ in entries]


def _settle_widths(ax: Axes, lines: Sequence[Collection], forces: Sequence[NDArray[np.float64]],
                   key: tuple[Legend, list[float]] | None, width: float, spacing: float, top: float) -> float:
    """Lay the figure out (the key and colour bar take their room), then set the line widths from the
    axes' final scale: ``top`` is ``width * spacing`` thick. Returns points per unit force."""
    engine = ax.figure.get_layout_engine()
    if engine is not None:
        engine.execute(ax.figure)  # type: ignore[arg-type]
    scale = width * spacing * _points_per_unit(ax) / top
    for coll, N in zip(lines, forces):
        coll.set_linewidth(list(N * scale))
    if key is not None:
        for handle, f in zip(key[0].legend_handles, key[1]):
            handle.set_linewidth(f * scale)  # type: ignore[union-attr]
    return scale


def _finish_map(ax: Axes, pts: NDArray[np.float64], rad: NDArray[np.float64], extra: NDArray[np.float64]) -> None:
    allp = np.vstack([pts - rad[:, None], pts + rad[:, None], extra.reshape(-1, 2)])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.03 * float(np.max(hi - lo)) + float(rad.mean())
    ax.set_xlim(lo[0] - pad, hi[0] + pad)
    ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")


def _outline_offsets(network: ContactNetwork, pos: NDArray[np.float64]
                     ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Disc centres and radii of the particle outlines at the centres ``pos`` (2D), with the periodic
    images of the discs that cross the cell, so that the clipped cell is tiled."""
    rad = network.radii
    cell = network.cell
    if cell is None:
        return pos, rad
    L = cell.hi - cell.lo
    offs, rads = [pos], [rad]
    steps = [(-1, 0, 1) if cell.periodic[k] else (0,) for k in range(2)]
    for s0 in steps[0]:
        for s1 in steps[1]:
            if s0 == 0 and s1 == 0:
                continue
            img = pos + np.array([s0, s1]) * L
            hit = np.all((img + rad[:, None] > cell.lo) & (img - rad[:, None] < cell.hi), axis=1)
            offs.append(img[hit])
            rads.append(rad[hit])
    return np.vstack(offs), np.concatenate(rads)


def plot_force_chains(
    network: ContactNetwork,
    r: ArrayLike | None = None,
    ax: Axes | None = None,
    width: float = 0.4,
    outlines: bool = False,
    walls: bool = True,
    color: Any = "k",
    floor: float = FORCE_FLOOR,
    title: str | None = None,
) -> Axes:
    """Force-chain picture of a 2D network (the paper's Figs. 1, 6, 8).

    Each force-carrying contact is a segment between the centres of its two
    particles (or from the centre to the contact point on a wall), as thick as
    its normal force, with square (butt) ends: the largest force is ``width``
    mean particle spacings thick (the mean centre-to-centre distance of the
    particle pairs in contact), so neighbouring lines never merge whatever the
    number of particles. A key beside the axes shows three sample widths
    (``⟨N⟩``, a round force and the largest) in
    :attr:`ContactNetwork.force_unit`. Lines and outlines are clipped to the
    region inside the walls and, in a periodic cell (drawn dashed), to the
    cell: a contact across the boundary is drawn from both ends towards the
    images, and outlines of the discs that cross it are repeated on the other
    side.

    Parameters
    ----------
    network : ContactNetwork
        2D, with forces (or ``r``).
    r : (n_c, m) array_like, optional
        Local reactions; default the network's forces.
    ax : Axes, optional
    width : float
        Thickness of the largest force, in mean particle spacings.
    outlines : bool
        Draw the particles' outlines (thin grey circles).
    walls : bool
        Draw the planar walls (grey lines).
    color : matplotlib colour
    floor : float
        Contacts with ``N <= floor <N+>`` are not drawn
        (:func:`contactopt.structure.force_carrying`).
    title : str, optional

    Returns
    -------
    Axes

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
    pos = _wrapped_positions(network)
    seg = _segments(network, smp.contacts, pos)
    img, across = _periodic_images(network, seg, (0, 1))
    seg = np.concatenate([seg, img])
    N = np.concatenate([N, N[across]])
    poly, wall_segs, cell_segs, closed = _container(network, (0, 1), None, 0.0, pos, network.radii)
    if not walls:
        wall_segs = []
    extra = np.array(wall_segs + cell_segs) if wall_segs or cell_segs else np.zeros((0, 2))
    _finish_map(ax, poly if closed else pos, np.zeros(len(poly)) if closed else network.radii, extra)
    region = Polygon(poly, closed=True, fill=False, lw=0, transform=ax.transData)
    spacing = _mean_spacing(network)
    scale = width * spacing * _points_per_unit(ax) / float(N.max())  # provisional: the key takes room
    if outlines:
        offs, rads = _outline_offsets(network, pos)
        discs = ax.add_collection(EllipseCollection(
            2 * rads, 2 * rads, np.zeros(rads.size), units="xy", offsets=offs, offset_transform=ax.transData,
            facecolors="none", edgecolors="0.65", linewidths=0.4))
        discs.set_clip_path(region)
    chains = ax.add_collection(LineCollection(list(seg), linewidths=N * scale, colors=color, capstyle="butt"))
    chains.set_clip_path(region)
    if cell_segs:
        ax.add_collection(LineCollection(cell_segs, linewidths=1.0, colors="0.4", linestyles="--"))
    if wall_segs:
        ax.add_collection(LineCollection(wall_segs, linewidths=2.0, colors="0.4", capstyle="projecting"))
    key = _force_key(ax, N, scale, network.force_unit, color)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(_notation(title) if title is not None else
                 f"normal forces: {smp.n} contacts, line width ∝ N", fontsize=10)
    _settle_widths(ax, [chains], [N], key, width, spacing, float(N.max()))
    return ax


def _length(value: float, step: float) -> str:
    """``value`` (m) with the decimals that resolve ``step``, a true minus sign."""
    dec = max(0, int(-np.floor(np.log10(step)))) if step > 0 else 3
    text = f"{value:.{dec}f}"
    return text.lstrip("-") if float(text) == 0.0 else text.replace("-", "−")  # no "-0.00"


def plot_force_layer(
    network: ContactNetwork,
    r: ArrayLike | None = None,
    axis: int = 1,
    centre: float | None = None,
    thickness: float | None = None,
    ax: Axes | None = None,
    width: float = 0.4,
    floor: float = FORCE_FLOOR,
    title: str | None = None,
) -> Axes:
    """Forces in a thin layer of a 3D packing, projected, grey level by depth (Fig. 4).

    The layer is ``|x_axis - centre| <= thickness / 2`` (default: the median
    centre and 3 mean diameters). Contacts between two particles of the layer,
    and wall contacts of its particles, are projected on the plane of the other
    two axes, with square ends; segments and the particle centres (dots) are
    darker the nearer they are to the viewer (small coordinate along
    ``axis``), a colour bar below the axes giving the depth. The largest force
    is ``width`` mean particle spacings thick; a key beside the axes shows three
    sample widths in the network's force unit. The section of the container
    at the layer's centre is drawn: traces of planar walls and of a cylinder
    (its walls and lids meet at the chord of the cylinder), and the periodic
    cell (dashed); everything is clipped to it, and a contact across the
    periodic cell is drawn from both ends towards the images.

    Parameters
    ----------
    network : ContactNetwork
        3D, with forces (or ``r``).
    r : (n_c, m) array_like, optional
        Local reactions; default the network's forces.
    axis : {0, 1, 2}
        The viewing direction, normal to the layer.
    centre, thickness : float, optional
        The layer (m).
    ax : Axes, optional
    width : float
        Thickness of the largest force, in mean particle spacings.
    floor : float
        Contacts with ``N <= floor <N+>`` are not drawn.
    title : str, optional

    Returns
    -------
    Axes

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
    pos = _wrapped_positions(network)
    depth = pos[:, axis]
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
    seg3 = _segments(network, idx, pos)
    img3, across = _periodic_images(network, seg3, (u, v))
    seg3 = np.concatenate([seg3, img3])
    N = np.concatenate([N, N[across]])
    seg = seg3[:, :, [u, v]]
    seg_depth = seg3[:, :, axis].mean(axis=1)
    pts = pos[inside][:, [u, v]]
    rad = network.radii[inside]
    lo, hi = c - 0.5 * t, c + 0.5 * t
    poly, wall_segs, cell_segs, closed = _container(network, (u, v), axis, c, pts, rad)
    extra = np.array(wall_segs + cell_segs) if wall_segs or cell_segs else np.zeros((0, 2))
    _finish_map(ax, poly if closed else pts, np.zeros(len(poly)) if closed else rad, extra)
    region = Polygon(poly, closed=True, fill=False, lw=0, transform=ax.transData)
    depth_map = ScalarMappable(Normalize(lo, hi), LinearSegmentedColormap.from_list("depth", ["0.0", "0.7"]))
    names = "xyz"
    ax.figure.colorbar(depth_map, ax=ax, location="right", shrink=0.8, aspect=30, pad=0.02,
                       label=f"{names[axis]} (m): darker = nearer")
    spacing = _mean_spacing(network)
    order = np.argsort(-seg_depth)  # far first, near on top
    key = None
    lines = ax.add_collection(LineCollection(list(seg[order]), colors=depth_map.to_rgba(seg_depth[order]),
                                             capstyle="butt"))
    lines.set_clip_path(region)
    if N.size:
        key = _force_key(ax, N, width * spacing * _points_per_unit(ax) / float(N.max()), network.force_unit, "k",
                         loc="below")
    dots = ax.scatter(pts[:, 0], pts[:, 1], s=4.0, c=depth_map.to_rgba(pos[inside, axis]), zorder=3,
                      linewidths=0)
    dots.set_clip_path(region)
    if cell_segs:
        ax.add_collection(LineCollection(cell_segs, linewidths=1.0, colors="0.4", linestyles="--"))
    if wall_segs:
        ax.add_collection(LineCollection(wall_segs, linewidths=2.0, colors="0.4", capstyle="projecting"))
    ax.set_xlabel(f"{names[u]} (m)")
    ax.set_ylabel(f"{names[v]} (m)")
    n0 = names[axis]
    ax.set_title(_notation(title) if title is not None else
                 f"layer |{n0} − {n0}₀| ≤ {_length(t / 2, t / 20)} m, "
                 f"{n0}₀ = {_length(c, t / 20)} m ({idx.size} contacts)", fontsize=10)
    if N.size:
        _settle_widths(ax, [lines], [N[order]], key, width, spacing, float(N.max()))
    return ax


# ------------------------------------------------------------ distributions
_FIT_STYLE = {"exponential_tail": "--", "power_law": ":", "mueth": "-.", "two_branch": "-", "exponential": (0, (5, 5))}

_FIT_NAME = {"exponential_tail": "exponential tail (Eq. 1)", "power_law": "power law", "mueth": "Mueth (Eq. 2)",
             "two_branch": "two branches (Eqs. 3–4)", "exponential": "exponential"}

LOG_BAR_FLOOR = 0.1
"""On a logarithmic P axis a lower error bar ends at least at this fraction of its point's density
(one decade below it), so a bar that would reach zero is drawn to the floor instead of off the axis."""


def _notation(text: str) -> str:
    """Figure text in one notation: ``<N>`` (and ``<N+>``) written as ``⟨N⟩``, a true minus before digits."""
    return re.sub(r"<(N\+?)>", r"⟨\1⟩", text)


def _signed(value: float, fmt: str) -> str:
    return format(value, fmt).replace("-", "−")


def _fit_label(fit: FitResult) -> str:
    sym = {"alpha": "α", "beta": "β", "b": "b", "scale": "scale"}
    names = {"exponential_tail": ["beta"], "power_law": ["alpha"], "mueth": ["b", "beta"],
             "two_branch": ["alpha", "beta"], "exponential": ["scale"]}[fit.model]
    parts = [f"{sym[k]} = {_signed(fit.params[k], '.2f')} ± {fit.stderr.get(k, np.nan):.2f}" for k in names]
    return f"{_FIT_NAME.get(fit.model, fit.model.replace('_', ' '))}, " + ", ".join(parts)


def _clear_legend(ax: Axes, key: Legend, pts: NDArray[np.float64], tries: int = 4) -> None:
    """Lower a logarithmic y axis until the legend in its lower-left corner covers none of ``pts``
    (data coordinates), keeping the legend's share of the axes' height."""
    for _ in range(tries):
        ax.figure.draw_without_rendering()  # type: ignore[union-attr]  # lays out and places the legend
        box = key.get_window_extent().transformed(ax.transAxes.inverted())  # in axes fractions
        x0 = ax.transAxes.transform([(box.x0 - 0.03, 0.0), (box.x1 + 0.03, 0.0)])  # and a bar's cap
        (xa, _), (xb, _) = ax.transData.inverted().transform(x0)
        under = pts[(pts[:, 0] >= min(xa, xb)) & (pts[:, 0] <= max(xa, xb)) & (pts[:, 1] > 0)]
        lo, hi = ax.get_ylim()
        f = float(box.y1) + 0.02
        if under.size == 0 or f >= 0.9:
            return
        low = float(under[:, 1].min())
        if np.log(low / lo) / np.log(hi / lo) >= f:
            return
        # the legend's top at the fraction f of the height: log(low) = log(lo') + f (log(hi) - log(lo'))
        ax.set_ylim(np.exp((np.log(0.8 * low) - f * np.log(hi)) / (1.0 - f)), hi)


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
        The legend gives each sample's label, size and, for a ForceSample, its
        ``⟨N⟩`` in its network's force unit. Labels are meant to be words
        (a method's or a sample's name); ``<N>`` in them is written ``⟨N⟩``.
    ax : Axes, optional
    scale : {"linlog", "loglog"}
        ``"linlog"``: linear bins, logarithmic P; ``"loglog"``: logarithmic bins
        and both axes logarithmic.
    bins : int
    fits : mapping label -> FitResult or list of FitResult, optional
        Fitted densities overlaid (over each fit's range, clipped to the
        occupied bins); labels carry value ± bootstrap error. A sample with
        one fit draws it in the sample's colour; several fits of one sample
        each get a colour of their own (and a line style per model).
    title : str, optional

    Returns
    -------
    Axes

    Raises
    ------
    ContactoptError
        Unknown scale.

    Notes
    -----
    Error bars are the Poisson errors of :func:`contactopt.histogram`. The P
    axis is logarithmic, where a bar down to zero has no end: lower bars are
    drawn to at least ``LOG_BAR_FLOOR`` times the density, and the axis
    starts below the lowest bar and fitted curve, so nothing is cut.
    """
    if scale not in ("linlog", "loglog"):
        raise ContactoptError(f"plot_distribution: scale must be 'linlog' or 'loglog', got {scale!r}")
    ax = new_axes() if ax is None else ax
    data = samples if isinstance(samples, Mapping) else {"": samples}
    markers = "osd^vp<>"
    fits_of = {label: ([fl] if isinstance(fl, FitResult) else list(fl)) for label, fl in (fits or {}).items()}
    fits_of = {label: [f for f in fl if f.defined] for label, fl in fits_of.items()}
    colours = {label: f"C{k % 10}" for k, label in enumerate(data)}
    spare = (f"C{k % 10}" for k in itertools.count(len(data)))
    fit_colours: dict[tuple[str, int], str] = {}
    for label, fl in fits_of.items():
        for k in range(len(fl)):
            own = label in colours and len(fl) == 1
            fit_colours[label, k] = colours[label] if own else next(spare)
    several = len(data) + len([f for f in fits_of if f not in data]) > 1
    entries: dict[str, list[Any]] = {}  # legend: each sample, then its fits
    xmax, xmin, ymin = 0.0, np.inf, np.inf
    span: dict[str, tuple[float, float]] = {}  # occupied range of each sample's bins
    drawn: list[NDArray[np.float64]] = []  # lowest drawn point of every bar and curve vertex
    for k, (label, s) in enumerate(data.items()):
        x = s.x if isinstance(s, ForceSample) else np.asarray(s, dtype=float)
        h = histogram(x, bins=bins, scale="linear" if scale == "linlog" else "log")
        ok = h.counts > 0
        dens, err = h.density[ok], h.density_err[ok]
        lower = np.minimum(err, (1.0 - LOG_BAR_FLOOR) * dens)
        about = f"n = {x.size}" + (f", ⟨N⟩ = {s.mean_force:.4g} {s.force_unit}" if isinstance(s, ForceSample) else "")
        name = _notation(label)
        entries[label] = [ax.errorbar(h.centres[ok], dens, yerr=[lower, err], fmt=markers[k % len(markers)],
                    ms=4, capsize=2, lw=0.8, color=colours[label], label=f"{name} ({about})" if name else about)]
        span[label] = (float(h.edges[:-1][ok].min()), float(h.edges[1:][ok].max()))
        xmax = max(xmax, span[label][1])
        xmin = min(xmin, span[label][0])
        ymin = min(ymin, float((dens - lower).min()))
        drawn.append(np.column_stack([h.centres[ok], dens - lower]))
    for label, fl in fits_of.items():
        for k, fit in enumerate(fl):
            x0, x1 = span.get(label, (xmin, xmax))  # fitted curves stay where their sample has data
            lo = max(fit.fit_range[0], x0, 1e-6)
            hi = min(fit.fit_range[1], x1)
            if hi <= lo:
                continue
            grid = np.geomspace(lo, hi, 200) if scale == "loglog" else np.linspace(lo, hi, 200)
            pdf = np.asarray(fit.pdf(grid), dtype=float)
            good = np.isfinite(pdf) & (pdf > 0)
            if not good.any():
                continue
            ymin = min(ymin, float(pdf[good].min()))
            drawn.append(np.column_stack([grid[good], pdf[good]]))
            # a fit in its sample's colour needs no name; one in a colour of its own is named if need be
            named = bool(label) and several and fit_colours[label, k] != colours.get(label)
            entries.setdefault(label, []).extend(ax.plot(
                grid[good], pdf[good], ls=_FIT_STYLE.get(fit.model, "-"), lw=1.4, color=fit_colours[label, k],
                label=(f"{_notation(label)}: " if named else "") + _fit_label(fit)))
    ax.set_yscale("log")
    if np.isfinite(ymin):
        ax.set_ylim(bottom=0.6 * ymin)
    if scale == "loglog":
        ax.set_xscale("log")
    ax.axvline(1.0, color="0.7", lw=0.8, zorder=0)
    ax.set_xlabel("N / ⟨N⟩")
    ax.set_ylabel("P(N / ⟨N⟩)")
    handles = [h for hs in entries.values() for h in hs]
    # P(N/<N>) falls from the upper left: the lower-left corner is the empty one, made deep enough below
    # the lowest bar under the legend that nothing is hidden
    key = ax.legend(handles=handles, fontsize=8, loc="lower left")
    if drawn:
        _clear_legend(ax, key, np.vstack(drawn))
    if title:
        ax.set_title(_notation(title), fontsize=10)
    return ax


def plot_shear_contribution(curve: ShearCurve, ax: Axes | None = None, fabric: bool = True, pressure: bool = True,
                            title: str | None = None) -> Axes:
    """Contribution of the forces below xi to q/p versus xi (Fig. 9).

    The signed ``q(xi)/p`` (and, with ``fabric``, the fabric's
    ``q_phi(xi)/p_phi``) on the left axis, the total ``q/p`` as a dashed
    line; with ``pressure``, ``p(xi)/p`` on a right-hand twin axis from 0 to
    1, so that the small shear contributions stay readable. The curves end
    at the largest force, ``xi = max N/<N>``, where they reach their totals;
    the xi axis runs 6 % further, with the curves flat there (no force is
    above the largest), so the last step is seen off the spine.

    Parameters
    ----------
    curve : ShearCurve
        From :func:`contactopt.stress.shear_contribution`.
    ax : Axes, optional
    fabric, pressure : bool
        Draw the fabric's curve; draw ``p(xi)/p`` on the right.
    title : str, optional

    Returns
    -------
    Axes
        The left axes.
    """
    ax = new_axes() if ax is None else ax
    end = float(curve.xi[-1]) * 1.06 if curve.xi[-1] > 0 else 1.0
    xi = np.r_[curve.xi, end]

    def flat(y: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.r_[y, y[-1]]

    handles = ax.plot(xi, flat(curve.q_below), "-", lw=1.8, color="C0", label="q(ξ) / p  (left)")
    if fabric:
        handles += ax.plot(xi, flat(curve.fabric_below), ":", lw=1.6, color="C2", label="fabric q_φ(ξ) / p_φ  (left)")
    if np.isfinite(curve.q_over_p):
        handles.append(ax.axhline(curve.q_over_p, color="C0", lw=0.9, ls="--", alpha=0.7,
                                  label=f"total q / p = {curve.q_over_p:.3g}"))
    ax.axhline(0.0, color="0.5", lw=0.6)
    ax.axvline(1.0, color="0.7", lw=0.8)
    ax.set_xlabel("ξ / ⟨N⟩  (forces N < ξ counted)")
    ax.set_ylabel("q(ξ) / p  (signed)")
    ax.set_xlim(0, end)
    if pressure:
        right = ax.twinx()
        handles += right.plot(xi, flat(curve.p_below), "--", lw=1.2, color="C1", label="p(ξ) / p  (right)")
        right.set_ylim(0, 1.05)
        right.set_ylabel("p(ξ) / p")
    lo_q, hi_q = ax.get_ylim()
    ax.set_ylim(lo_q, hi_q + 0.06 * (hi_q - lo_q))  # the totals clear of the top spine
    ax.legend(handles=handles, fontsize=8, loc="lower right")
    ttl = _notation(title) if title is not None else f"contribution of the forces below ξ; total q/p = {curve.q_over_p:.3g}"
    if curve.message:
        ttl += "\n(" + curve.message.split(":")[0] + ")"
    ax.set_title(ttl, fontsize=10)
    return ax


ROSE_BINS = (8, 36)
"""Least and most bins of a fabric rose over [0, pi) when they are chosen from the sample."""


def rose_bins(angles: ArrayLike) -> int:
    """Number of bins over [0, pi) for a rose of the pi-periodic orientations ``angles`` (rad).

    The Freedman–Diaconis width ``2 IQR n^(-1/3)``, with the interquartile
    range taken about the sample's mean orientation (the angles are turned
    so that the mean of ``exp(2 i theta)`` points at pi/2, then folded into
    [0, pi)), so that it does not depend on where the angle origin falls;
    rounded to an even number, so that the bins are centred on 0 and pi/2
    (horizontal and vertical contacts, e.g. on walls, fall mid-bin), and
    clipped to :data:`ROSE_BINS`.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> rose_bins(rng.uniform(0, np.pi, 100)), rose_bins(rng.uniform(0, np.pi, 20000))
    (8, 28)
    """
    a = np.asarray(angles, dtype=float).ravel()
    lo, hi = ROSE_BINS
    if a.size < 2:
        return lo
    mean = 0.5 * float(np.angle(np.exp(2j * a).mean()))
    turned = np.mod(a - mean + 0.5 * np.pi, np.pi)
    q1, q3 = np.percentile(turned, [25, 75])
    h = 2.0 * float(q3 - q1) * a.size ** (-1.0 / 3.0)
    n = np.pi / h if h > 0 else hi
    return int(np.clip(2 * round(n / 2), lo, hi))


def plot_fabric_rose(
    network: ContactNetwork,
    r: ArrayLike | None = None,
    xi: float = 1.0,
    ax: Axes | None = None,
    bins: int | None = None,
    plane: tuple[int, int] = (0, 1),
    floor: float = FORCE_FLOOR,
    title: str | None = None,
) -> Axes:
    """Rose diagram (polar bar histogram) of contact orientations in the weak (``N < xi <N>``) and
    strong networks.

    Each bin of orientation holds two bars side by side, weak and strong;
    each bar is split into the particle–particle contacts (full colour) and,
    stacked above them, the contacts with walls (light, hatched), so that
    wall contacts, which sit at the walls' normals, are told apart. The
    radius is each subnetwork's angular density over its mean (a bar of
    radius 1 everywhere is an isotropic fabric), duplicated at theta + pi.
    The major principal stress direction is marked (dashed) and the radial
    labels sit in the direction with the fewest contacts.

    Parameters
    ----------
    network : ContactNetwork
        With forces (or ``r``); 3D: the normals are projected on ``plane``.
    r : (n_c, m) array_like, optional
        Local reactions; default the network's forces.
    xi : float
        Weak/strong threshold in units of ``<N>``.
    ax : Axes, optional
        Polar axes.
    bins : int, optional
        Bins over [0, pi); default :func:`rose_bins` of the contacts drawn
        (8 to 36, from their number and spread).
    plane : (int, int)
        The axes of the plane of the orientations (angle from the first).
    floor : float
        Contacts with ``N <= floor <N+>`` are left out.
    title : str, optional

    Returns
    -------
    Axes

    Raises
    ------
    ContactoptError
        If ``ax`` is not polar, or ``bins`` is below 1.
    """
    if ax is None:
        ax = new_axes(figsize=(6.4, 6.8), polar=True)
    if getattr(ax, "name", "") != "polar":
        raise ContactoptError("plot_fabric_rose: ax must be polar (projection='polar')")
    smp = force_sample(network, r, floor=floor)
    a, b = plane
    ang = np.mod(np.arctan2(network.normals[smp.contacts, b], network.normals[smp.contacts, a]), np.pi)
    nb = rose_bins(ang) if bins is None else int(bins)
    if nb < 1:
        raise ContactoptError(f"plot_fabric_rose: bins must be at least 1, got {bins}")
    w = np.pi / nb
    # bins centred on 0, w, 2w, ...: the first straddles the origin
    k = np.floor(np.mod(ang + 0.5 * w, np.pi) / w).astype(int) % nb
    centres = np.arange(nb) * w
    wall = network.is_wall_contact[smp.contacts]
    weak = smp.x < xi - TIE_TOL
    thr = "⟨N⟩" if xi == 1 else f"{xi:g} ⟨N⟩"
    groups = ((weak, f"weak (N < {thr})", "C0", "#9ecae1", -0.25), (~weak, f"strong (N ≥ {thr})", "C3", "#fcae91", 0.25))
    rmax = 0.0
    tops = np.zeros(nb)
    for sel, label, dark, light, shift in groups:
        if not sel.any():
            continue
        norm = nb / float(sel.sum())  # density / its mean
        rho_pp = np.bincount(k[sel & ~wall], minlength=nb) * norm
        rho_w = np.bincount(k[sel & wall], minlength=nb) * norm
        theta = np.r_[centres, centres + np.pi] + shift * w
        n_pp, n_w = int((sel & ~wall).sum()), int((sel & wall).sum())
        ax.bar(theta, np.r_[rho_pp, rho_pp], width=0.48 * w, color=dark, edgecolor="white", linewidth=0.4,
               label=f"{label}, particle–particle: {n_pp}")
        if n_w:
            ax.bar(theta, np.r_[rho_w, rho_w], width=0.48 * w, bottom=np.r_[rho_pp, rho_pp], color=light,
                   edgecolor=dark, linewidth=0.4, hatch="////", label=f"{label}, wall: {n_w}")
        tops = np.maximum(tops, rho_pp + rho_w)
        rmax = max(rmax, float((rho_pp + rho_w).max()))
    st = stress_state(network, r)
    e1 = st.principal_directions[:, 0]
    phi = float(np.arctan2(e1[b], e1[a]))
    for s in (phi, phi + np.pi):
        ax.plot([s, s], [0, rmax * 1.08], color="k", lw=1.0, ls="--")
    ax.plot([], [], color="k", lw=1.0, ls="--", label="major stress direction")
    top = rmax * 1.1 if rmax > 0 else 1.0
    ax.set_ylim(0, top)
    ax.plot(np.linspace(0, 2 * np.pi, 361), np.ones(361), color="0.35", lw=0.8, ls=":", zorder=3)
    ax.plot([], [], color="0.35", lw=0.8, ls=":", label="isotropic (radius 1)")
    # radial labels along the bin boundary with the lowest bars, away from the major stress direction,
    # and only beyond the bars there
    edges = centres + 0.5 * w
    local = np.maximum(tops, np.roll(tops, -1))
    near_phi = np.abs(np.cos(edges - phi)) > np.cos(1.5 * w)
    quiet = int(np.argmin(local + 10.0 * top * near_phi))
    ax.set_rlabel_position(float(np.degrees(edges[quiet])))  # type: ignore[attr-defined]
    ticks = [t for t in MaxNLocator(4).tick_values(0.0, top) if 0.0 < t < top]
    ax.set_yticks(ticks, [f"{t:g}" if t > 1.05 * local[quiet] else "" for t in ticks])
    ax.tick_params(axis="y", labelsize=8, colors="0.3")
    ax.legend(fontsize=8, loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=2,
              title=f"{nb} bins of {180 / nb:.3g}°, contacts per subnetwork", title_fontsize=8)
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
    width: float = 0.4,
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
        Thickness of the largest force, in mean contact spacings (as :func:`plot_force_chains`).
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


# ---------------------------------------------------------- solver comparison (contactopt.suite)
_METHOD_MARKERS = "osD^vP*Xh<>p"


def _method_style(k: int) -> dict[str, Any]:
    """Colour and marker of the ``k``-th method (the same in every comparison figure of one suite)."""
    return {"color": f"C{k % 10}", "marker": _METHOD_MARKERS[k % len(_METHOD_MARKERS)]}


def plot_time_vs_size(points: Mapping[str, tuple[Sequence[float], Sequence[float], Sequence[bool], Sequence[str]]],
                      ax: Axes | None = None, title: str | None = None) -> Axes:
    """Solve time versus problem size, one colour and marker per method, log--log.

    Parameters
    ----------
    points : mapping method -> (sizes, times, solved, series)
        Problem sizes (unknowns, contacts times unknowns per contact), times in
        seconds, whether contactopt's check passed, and the series of each
        problem (a generator family: problems of increasing size). Solved
        points are filled and joined in order of size within their series;
        the others are drawn hollow, unjoined.
    ax : Axes, optional
    title : str, optional

    Returns
    -------
    Axes
    """
    ax = new_axes() if ax is None else ax
    for k, (label, (sizes, times, solved, series)) in enumerate(points.items()):
        st = _method_style(k)
        n, t, ok = (np.asarray(sizes, dtype=float), np.asarray(times, dtype=float),
                    np.asarray(solved, dtype=bool))
        good = ok & np.isfinite(t) & (t > 0)
        group = np.asarray(series, dtype=object)
        for j, g in enumerate(dict.fromkeys(group[good])):
            sel = good & (group == g)
            order = np.argsort(n[sel], kind="stable")
            ax.plot(n[sel][order], t[sel][order], "-", lw=1.1, ms=5, label=label if j == 0 else "_nolegend_", **st)
        if not good.any():
            ax.plot([], [], "-", lw=1.1, ms=5, label=label, **st)
        bad = ~ok & np.isfinite(t) & (t > 0)
        if bad.any():
            ax.plot(n[bad], t[bad], ls="none", ms=6, mfc="none", mew=1.0, **st)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("problem size n (unknowns: contacts × components)")
    ax.set_ylabel("solve time (s)")
    ax.grid(True, which="major", lw=0.4, color="0.85")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0,
              title="filled: solved\nhollow: not solved", title_fontsize=7)
    if title is not None:
        ax.set_title(_notation(title), fontsize=10)
    return ax


def plot_residual_history(histories: Mapping[str, tuple[Sequence[float], Sequence[float]]],
                          tol: float | None = None, ax: Axes | None = None, ylabel: str = "residual",
                          title: str | None = None) -> Axes:
    """Residual versus iteration, one curve per method, logarithmic residual axis.

    Parameters
    ----------
    histories : mapping method -> (iterations, residuals)
        Each method's own iteration count (sweeps, convex solves, proximal
        iterations) and its residual there. Both axes are logarithmic: the
        start (iteration 0) is not drawn, zero residuals are drawn at the
        axis floor.
    tol : float, optional
        Target tolerance, drawn as a dashed line.
    ax : Axes, optional
    ylabel : str
        The residual's name (dimensionless).
    title : str, optional

    Returns
    -------
    Axes
    """
    ax = new_axes() if ax is None else ax
    positive = [float(v) for _, res in histories.values() for v in res if v > 0 and np.isfinite(v)]
    floor = min(positive + ([tol] if tol else [])) / 10 if positive else 1e-16
    for k, (label, (its, res)) in enumerate(histories.items()):
        st = _method_style(k)
        x = np.asarray(its, dtype=float)
        y = np.maximum(np.asarray(res, dtype=float), floor)[x >= 1]
        x = x[x >= 1]
        ax.plot(x, y, "-", lw=1.2, ms=3.5, markevery=0.1 if x.size > 2 else None, label=label,
                **st)
    if tol:
        ax.axhline(tol, color="0.3", lw=0.9, ls="--", label=f"tolerance {tol:g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("iteration (each method's own: sweeps, convex or proximal iterations)")
    ax.set_ylabel(_notation(ylabel))
    ax.grid(True, which="major", lw=0.4, color="0.85")
    ax.legend(fontsize=7, loc="upper right")
    if title is not None:
        ax.set_title(_notation(title), fontsize=10)
    return ax


def plot_performance_profile(tau: ArrayLike, rho: Mapping[str, ArrayLike], ax: Axes | None = None,
                             title: str | None = None) -> Axes:
    """Dolan--Moré performance profile: fraction of problems solved within a factor tau of the best time.

    Parameters
    ----------
    tau : (k,) array_like
        Increasing factors >= 1 (:func:`contactopt.suite.performance_profile`).
    rho : mapping method -> (k,) array_like
        ``rho_m(tau)`` in [0, 1], drawn as a step function (constant after each tau).
    ax : Axes, optional
    title : str, optional

    Returns
    -------
    Axes
    """
    ax = new_axes() if ax is None else ax
    t = np.asarray(tau, dtype=float)
    for k, (label, values) in enumerate(rho.items()):
        st = _method_style(k)
        ax.step(t, np.asarray(values, dtype=float), where="post", lw=1.4, color=st["color"], label=label)
    ax.set_xscale("log", base=2)
    ax.set_xlim(1.0, max(2.0, float(t.max()) if t.size else 2.0))
    ax.set_ylim(0.0, 1.03)
    ax.set_xlabel("τ (time within a factor τ of the best method's)")
    ax.set_ylabel("fraction of problems solved ρ(τ)")
    ax.grid(True, which="major", lw=0.4, color="0.85")
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0.0)
    if title is not None:
        ax.set_title(_notation(title), fontsize=10)
    return ax


__all__ += ["plot_time_vs_size", "plot_residual_history", "plot_performance_profile"]
