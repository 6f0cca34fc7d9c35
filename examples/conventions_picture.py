"""Frames and signs
================

The conventions of contactopt drawn on a small network, with every vector taken from the network itself.

Two disks i = 0 and j = 1 rest under their weights in a box of fixed, frictionless walls (bodies 2, 3,
4: floor, left and right walls). For each contact a = (i, j):

* the unit normal n points **from i to j**; for a wall contact the wall is i, so n points from the wall
  into the particle;
* the tangent is n turned by +90 degrees, t = (-n_y, n_x) (3D: t1 = unit(n x e), t2 = n x t1);
* the contact point c lies on the line of centres; the branch vectors are l_i = c - x_i and
  l_j = c - x_j, and b = x_j - x_i is the centre-to-centre vector;
* the local reaction r = (r_n, r_t) is the force r_n n + r_t t **on j** (its opposite acts on i);
  r_n >= 0 is compressive: it pushes the bodies apart;
* static equilibrium on the free DOFs is H r + F = 0, with F the external loads (here the weights): the
  contact forces on each particle balance its load.

The picture shows the contact between the two disks and the floor contact in full; the forces are the
static solution of ``solve_static`` (the network is isostatic, h = 0, so it is unique).

Run: ``python examples/conventions_picture.py [--out DIR]``
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.patches import Circle

import contactopt as co
from contactopt import plotting


def network() -> co.ContactNetwork:
    """Disk 0 (R = 1) in the lower left corner, disk 1 (R = 0.8) on it against the right wall."""
    theta = np.radians(40.0)
    x0 = np.array([1.0, 1.0])
    x1 = x0 + 1.8 * np.array([np.cos(theta), np.sin(theta)])
    walls = [co.Wall([0.0, 0.0], [0.0, 1.0], name="floor"), co.Wall([0.0, 0.0], [1.0, 0.0], name="left"),
             co.Wall([x1[0] + 0.8, 0.0], [-1.0, 0.0], name="right")]
    masses = np.array([1.0, 0.64])
    return co.ContactNetwork([x0, x1], [1.0, 0.8], [[2, 0], [3, 0], [0, 1], [4, 1]], masses=masses,
                             boundaries=walls, loads=np.c_[np.zeros(2), -9.81 * masses])


def arrow(ax: plt.Axes, start: np.ndarray, vec: np.ndarray, color: str, label: str = "",
          at: tuple[float, float] = (0.0, 0.0), ls: str = "-", width: float = 1.8) -> None:
    """An arrow from ``start`` along ``vec``, its label ``at`` an offset from the tip."""
    end = start + vec
    ax.annotate("", xy=end, xytext=start, arrowprops={"arrowstyle": "-|>", "color": color, "lw": width,
                                                      "ls": ls, "shrinkA": 0, "shrinkB": 0})
    if label:
        ax.text(*(end + np.asarray(at)), label, color=color, fontsize=15, ha="center", va="center")


def scene(ax: plt.Axes, net: co.ContactNetwork, title: str) -> None:
    """Walls (hatched on their outer side) and disks."""
    x_right = float(net.boundaries[2].point[0])
    top = 3.35
    for w, (a, b) in zip(net.boundaries, [((-0.3, 0.0), (x_right + 0.3, 0.0)), ((0.0, 0.0), (0.0, top)),
                                          ((x_right, 0.0), (x_right, top))]):
        a, b = np.asarray(a), np.asarray(b)
        ax.plot(*np.c_[a, b], color="0.25", lw=2.5)
        out = -np.asarray(w.normal) * 0.13
        along = (b - a) / np.linalg.norm(b - a) * 0.08
        for u in np.linspace(0.03, 0.97, 16):
            q = a + u * (b - a)
            ax.plot(*np.c_[q, q + out + along], color="0.55", lw=0.8)
        mid = a + 0.5 * (b - a) + 2.2 * out
        ax.text(*mid, w.name, fontsize=11, color="0.35", ha="center", va="center",
                rotation=0 if w.normal[1] else 90)
    for x, R in zip(net.positions, net.radii):
        ax.add_patch(Circle(x, R, fc="0.94", ec="0.2", lw=1.2))
        ax.plot(*x, "k.", ms=6)
    ax.set_xlim(-0.45, x_right + 0.45)
    ax.set_ylim(-0.45, top + 0.05)
    ax.set_aspect("equal")
    ax.set_axis_off()
    ax.set_title(title, fontsize=16)


def main() -> None:
    parser = argparse.ArgumentParser(description=(__doc__ or "").split("\n", 1)[0])
    parser.add_argument("--out", default="examples_output")
    args = parser.parse_args()

    net = network()
    s = co.structure(net, friction=False)
    res = co.solve_static(net, formulation="feasibility", friction=False)
    H, F = co.equilibrium_matrix(net, friction=False), co.load_vector(net, friction=False)
    r = res.r
    residual = H @ r.ravel() + F
    print(f"h = {s.h}, k = {s.k}; {res.status.value}; r_n = {np.round(r[:, 0], 3).tolist()} N "
          "(floor, left, pair, right)")
    print(f"max |H r + F| = {np.abs(residual).max():.1e} N: the contact forces balance the weights")

    fig, (geo, frc) = plt.subplots(1, 2, figsize=(12.5, 6.2))
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.16, top=0.92, wspace=0.04)
    pair, floor = 2, 0
    x_i, x_j = net.positions[net.pairs[pair]]
    c = net.points[pair]
    n, t = net.basis[pair][0], net.basis[pair][1]
    l_i, l_j = (arm[pair] for arm in net.lever_arms())

    # geometry: frames and branch vectors
    scene(geo, net, "frames: contact a = (i, j), and a wall contact")
    geo.text(*(x_i + [-0.1, -0.25]), "$i = 0$", fontsize=15, ha="center")
    geo.text(*(x_j + [0.38, -0.3]), "$j = 1$", fontsize=15, ha="center")
    arrow(geo, x_i, l_i, "0.4", r"$\mathbf{l}_i = \mathbf{c} - \mathbf{x}_i$", at=(0.05, -0.5), ls="--", width=1.2)
    arrow(geo, x_j, l_j, "0.4", ls="--", width=1.2)
    geo.text(*(x_j + 0.5 * l_j - 0.25 * t), r"$\mathbf{l}_j$", color="0.4",
             fontsize=15, ha="left", va="center")
    shift = -0.8 * t
    arrow(geo, x_i + shift, net.branch_vectors[pair], "tab:olive", width=1.0)
    geo.text(*(x_i + shift + 0.55 * net.branch_vectors[pair] - 0.2 * t), r"$\mathbf{b} = \mathbf{x}_j - \mathbf{x}_i$",
             color="tab:olive", fontsize=15, ha="left", va="center")
    arrow(geo, c, 0.6 * n, "tab:blue", r"$\mathbf{n}$: from $i$ to $j$", at=(0.3, 0.45), width=2.2)
    arrow(geo, c, 0.6 * t, "tab:green", r"$\mathbf{t} = (-n_y, n_x)$", at=(-0.5, 0.1), width=2.2)
    geo.plot(*c, "o", color="k", ms=4)
    geo.text(c[0] - 0.22, c[1] - 0.08, r"$\mathbf{c}$", fontsize=15)
    cw, nw = net.points[floor], net.basis[floor][0]
    arrow(geo, cw, 0.6 * nw, "tab:blue", width=2.2)
    geo.text(*(cw + [-0.08, 0.5]), "$\\mathbf{n}$: wall ($i$)\ninto particle ($j$)", color="tab:blue", fontsize=12,
             ha="right", va="center")
    arrow(geo, cw, 0.6 * net.basis[floor][1], "tab:green", r"$\mathbf{t}$", at=(0.0, 0.13), width=2.2)

    # forces: the reaction on j and its opposite on i, the wall reactions, the loads
    scene(frc, net, "signs: forces of the static solution")
    scale = 0.55 / np.abs(r[:, 0]).max()
    for a in range(net.n_contacts):
        i, j = net.pairs[a]
        f = r[a, 0] * net.basis[a][0] * scale
        arrow(frc, net.points[a], f, "tab:red", width=3.0)  # on j, the particle side (on a wall: the particle)
        if not net.is_wall_contact[a]:
            arrow(frc, net.points[a], -f, "tab:red", width=3.0)
    frc.text(*(c + r[pair, 0] * n * scale + [-0.45, 0.3]), r"$r_n\,\mathbf{n}$ on $j$", color="tab:red",
             fontsize=15, ha="center")
    frc.text(*(c - r[pair, 0] * n * scale + [-0.5, -0.1]), r"$-r_n\,\mathbf{n}$ on $i$", color="tab:red",
             fontsize=15, ha="center")
    frc.text(*(cw + [0.12, 0.3]), r"$r_n\,\mathbf{n}$ on the particle", color="tab:red", fontsize=13,
             ha="left")
    for k, x in enumerate(net.positions):
        arrow(frc, x, net.loads[k] * scale, "tab:purple",
              f"$\\mathbf{{F}}_{k}$", at=(0.22, 0.1), width=2.0)
    fig.text(0.5, 0.03,
             r"$r_n \geq 0$ is compressive: it pushes $i$ and $j$ apart.   Equilibrium: $H r + F = 0$ "
             r"(the contact forces on each particle balance its load $\mathbf{F}$)." + "\n"
             f"Here $r_n$ = {', '.join(f'{v:.2f}' for v in r[:, 0])} N (floor, left, $i$-$j$, right); "
             f"max $|H r + F|$ = {np.abs(residual).max():.0e} N; $h$ = {s.h} (isostatic: the solution is unique).",
             fontsize=13, ha="center", va="bottom")
    print("wrote", plotting.save_figure(fig, Path(args.out) / "conventions.png"))


if __name__ == "__main__":
    main()
