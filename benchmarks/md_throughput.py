"""MD throughput: particle-steps per second per core in the dense phase.

Packing (the same for contactopt and LAMMPS): a periodic box filled with a
hexagonal (2D) or face-centred cubic (3D) lattice of pitch 2 R, radii uniform
in [0.95, 1.05] R, so that about half of the nearest-neighbour pairs overlap
(a static dense phase, z ~ 3 in 2D and ~ 6 in 3D). Law: Hooke with tangential
history (``ContactLaw("linear", k_n, e_n=0.2, mu=0.4)``; LAMMPS
``gran/hooke/history`` with the same k_n, k_t = 2/7 k_n, gamma_n from e_n for the
mean pair, gamma_t = gamma_n / 2), velocity Verlet, dt = t_c / 50, skin 0.2 R.
Threads: numba, BLAS and OpenMP are pinned to one thread before anything is
imported. If ``lmp`` (Debian package ``lammps``) is on the PATH the same
packing runs there and the ratio is printed (the engines alternate
``--repeats`` times, the best of each is kept); otherwise the absolute figures
are printed and the peer is reported absent.

Protocol packings (``--cases protocol``): the final states of contactopt's own
protocols, seed 0 -- ``isotropic`` (:class:`~contactopt.md.protocols.IsotropicCompression`,
a periodic 3D cell at 1e4 Pa, radii 3.7-7.5 mm), ``isotropic_2d`` (the same
protocol in 2D, at 1e4 N/m) and ``biaxial`` (the 2D biaxial compression, its
four walls then held fixed) -- written with
:func:`contactopt.io.lammps_data.write_lammps_data`, so that both engines start
from the same positions, velocities, spins and masses with zero contact
history; the protocol's linear law with friction (LAMMPS ``gran/hooke/history``,
walls ``fix wall/gran hooke`` as contactopt's frictionless wall law) and without
(contactopt tangential ``"none"``, LAMMPS ``gran/hooke`` with ``xmu = 0``), and
on the periodic packing Hertz--Mindlin (contactopt ``"hertz"`` with the modulus
that gives the linear force at the mean overlap, e_n and mu of the protocol;
LAMMPS ``pair_style granular`` ``hertz/material`` with E = 2 E*, Poisson 0,
``damping tsuji`` with the restitution whose alpha is contactopt's beta,
``tangential mindlin`` with k_t = 2 kt_ratio E* and gamma_t/gamma_n = damping_t),
and the same Hertz law without friction (contactopt tangential ``"none"``, LAMMPS
``tangential linear_nohistory 0 0``: no tangential force and no history in either);
the time step of contactopt's state, skin 0.2 mean radius in both. The two engines
alternate ``--repeats`` times (contactopt, LAMMPS, contactopt, ...); the best
of each is kept. The packings are generated once and kept in ``--cache``.

Usage: ``python benchmarks/md_throughput.py [--cases lattice,protocol] [--large] [--steps S]
[--no-lammps] [--protocols isotropic,isotropic_2d,biaxial] [--laws friction,frictionless,hertz,hertz_frictionless] [--repeats K]
[--cache DIR] [--sizes 4000,...]`` (``--large`` adds N = 64 000 and 128 000 to the scaling sweep).
Writes ``benchmarks/results/md_throughput.json`` (the sections of the cases run replace those of
the file, the others are kept).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import contextlib  # noqa: E402
import copy  # noqa: E402
import json  # noqa: E402
import math  # noqa: E402
import re  # noqa: E402
import shutil  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from collections.abc import Callable, Iterator  # noqa: E402
from dataclasses import replace  # noqa: E402
from functools import partial  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.optimize import brentq  # noqa: E402

from contactopt.io._files import atomic_write  # noqa: E402
from contactopt.io.lammps_data import write_lammps_data  # noqa: E402
from contactopt.md.boundaries import PlaneWall  # noqa: E402
from contactopt.md.contact_law import P_DAMP, P_GT, P_KT, ContactLaw, linear_damping_ratio  # noqa: E402
from contactopt.md.export import to_network  # noqa: E402
from contactopt.md.protocols import PROTOCOLS, generate  # noqa: E402
from contactopt.md.simulation import new_state, run  # noqa: E402
from contactopt.md.state import MDState, load_checkpoint, save_checkpoint  # noqa: E402

R = 1e-3
DENSITY = 2600.0
K_N = 1e4
E_N = 0.2
MU = 0.4
# Figures quoted by issue 6 (particle-steps/s per core, N = 4000, measured elsewhere on a 2-core machine);
# they are references only: the ratio that counts is the one to LAMMPS run here in the same process tree.
YADE_REF = 1.3e6
LAMMPS_REF = 9e6


def lattice(n_target: int, dim: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Positions, radii and box size of the lattice packing with about ``n_target`` particles."""
    rng = np.random.default_rng(seed)
    a = 2.0 * R
    if dim == 2:
        nx = max(4, int(round(math.sqrt(n_target / 2.0))))
        ny = 2 * max(2, int(round(n_target / (2.0 * nx))))
        i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="xy")
        x = np.column_stack([(i + 0.5 * (j % 2)).ravel() * a, j.ravel() * a * math.sqrt(3) / 2])
        box = np.array([nx * a, ny * a * math.sqrt(3) / 2])
    else:
        m = max(3, int(round((n_target / 4.0) ** (1.0 / 3.0))))
        c = a * math.sqrt(2.0)
        base = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
        g = np.array(np.meshgrid(np.arange(m), np.arange(m), np.arange(m), indexing="ij")).reshape(3, -1).T
        x = ((g[:, None, :] + base[None, :, :]).reshape(-1, 3)) * c
        box = np.full(3, m * c)
    x = x + rng.uniform(-1e-3, 1e-3, x.shape) * R
    x = np.mod(x, box)
    radii = rng.uniform(0.95 * R, 1.05 * R, x.shape[0])
    return x, radii, box


def law() -> ContactLaw:
    return ContactLaw("linear", K_N, E_N, MU)


def timed(st: MDState, steps: int) -> dict[str, float]:
    """Time ``steps`` steps of ``st`` after 50 warm-up steps (compilation, settling)."""
    run(st, 50, progress_every=0)
    rebuilds = st.n_rebuilds
    t0 = time.perf_counter()
    run(st, steps, progress_every=0)
    sec = time.perf_counter() - t0
    return {"n": st.n, "steps": steps, "seconds": sec, "per_step": sec / steps,
            "particle_steps_per_s": st.n * steps / sec, "z": 2.0 * np.count_nonzero(st.overlap > 0) / st.n,
            "rebuilds": st.n_rebuilds - rebuilds, "dt": st.dt, "threads": st.threads}


def ours(x: np.ndarray, radii: np.ndarray, box: np.ndarray, steps: int, threads: int = 1) -> dict[str, float]:
    """Time ``steps`` steps of contactopt's MD on the lattice packing (after a warm-up)."""
    dim = x.shape[1]
    st = new_state(x, radii, law_pp=law(), density=DENSITY, box=(np.zeros(dim), box), periodic=[True] * dim,
                   skin=0.2 * R, kernel="numba", threads=threads)
    return timed(st, steps)


def lattice_lammps(x: np.ndarray, radii: np.ndarray, box: np.ndarray, steps: int, dt: float,
                   procs: int = 1) -> dict[str, float] | None:
    """Run the lattice packing in LAMMPS (gran/hooke/history) on ``procs`` MPI ranks; None if ``lmp`` is absent."""
    exe = lammps_exe()
    if exe is None:
        return None
    n, dim = x.shape
    vol = math.pi * radii**2 if dim == 2 else 4.0 / 3.0 * math.pi * radii**3
    mass = DENSITY * vol
    m_eff = 0.25 * float(np.mean(mass)) * 2.0
    zeta = linear_damping_ratio(E_N)
    gamma_n = 2.0 * zeta * math.sqrt(K_N / m_eff)
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "packing.data"
        zlo, zhi = (-R * 2, R * 2) if dim == 2 else (0.0, box[2])
        lines = ["contactopt md_throughput packing", "", f"{n} atoms", "1 atom types", "",
                 f"0 {float(box[0])!r} xlo xhi", f"0 {float(box[1])!r} ylo yhi", f"{float(zlo)!r} {float(zhi)!r} zlo zhi", "", "Atoms # sphere", ""]
        # LAMMPS takes a density and makes the mass of a sphere, 4/3 pi R^3 rho, in 2D too (checked on the
        # Debian build, 29 Sep 2021); contactopt.io.lammps_data writes it the same way
        for k in range(n):
            rho = mass[k] / (4.0 / 3.0 * math.pi * radii[k] ** 3)
            zc = 0.0 if dim == 2 else x[k, 2]
            lines.append(f"{k + 1} 1 {2 * radii[k]:.17g} {rho:.17g} {x[k, 0]:.17g} {x[k, 1]:.17g} {zc:.17g}")
        data.write_text("\n".join(lines) + "\n")
        styles = [f"pair_style gran/hooke/history {K_N!r} {2.0 / 7.0 * K_N!r} {gamma_n!r} {0.5 * gamma_n!r} {MU} 1",
                  "pair_coeff * *"]
        return run_lammps(exe, data, dim, "p p p", styles, 0.2 * R, dt, steps, procs)


def lammps_exe() -> str | None:
    return shutil.which("lmp") or shutil.which("lmp_serial")


def mpirun_exe() -> str | None:
    return shutil.which("mpirun") or shutil.which("mpiexec")


def run_lammps(exe: str, data: Path, dim: int, boundary: str, styles: list[str], skin: float, dt: float,
               steps: int, procs: int = 1) -> dict[str, float]:
    """Run ``steps`` steps (after 50) of the packing in ``data`` with the force styles ``styles``, on ``procs``
    MPI ranks (``mpirun -np procs``; an error row if mpirun is absent)."""
    script = data.parent / "in.bench"
    script.write_text("\n".join([
        "units si", f"dimension {dim}", "atom_style sphere", f"boundary {boundary}", "comm_modify vel yes",
        f"read_data {data}", *styles, f"neighbor {skin!r} bin", "neigh_modify delay 0 every 1 check yes",
        "fix 1 all nve/sphere" + (" disc" if dim == 2 else ""), *(["fix 2 all enforce2d"] if dim == 2 else []),
        f"timestep {dt!r}", "thermo 0", "run 50", f"run {steps}",
    ]) + "\n")
    env = dict(os.environ, OMP_NUM_THREADS="1")
    cmd = [exe, "-in", str(script), "-log", "none"]
    if procs > 1:
        mpi = mpirun_exe()
        if mpi is None:
            return {"error": "mpirun absent"}  # type: ignore[dict-item]
        # OpenMPI refuses root unless told; harmless elsewhere
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
        cmd = [mpi, "-np", str(procs), *cmd]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=data.parent, timeout=3600)
    if out.returncode != 0:
        return {"error": (out.stdout + out.stderr)[-800:]}  # type: ignore[dict-item]
    loops = re.findall(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", out.stdout)
    sec, ranks, nsteps, natoms = float(loops[-1][0]), int(loops[-1][1]), int(loops[-1][2]), int(loops[-1][3])
    return {"n": natoms, "steps": nsteps, "seconds": sec, "per_step": sec / nsteps,
            "particle_steps_per_s": natoms * nsteps / sec, "procs": ranks}


PACKINGS = {"isotropic": PROTOCOLS["isotropic"], "isotropic_2d": partial(PROTOCOLS["isotropic"], dim=2),
            "biaxial": PROTOCOLS["biaxial"]}
"""The protocol packings: name -> the protocol with its pinned defaults (``isotropic_2d``: the same, in 2D)."""


def protocol_state(name: str, n: int, cache: Path) -> MDState:
    """Final state of the packing ``name`` (:data:`PACKINGS`) with ``n`` particles, seed 0 (kept in ``cache``)."""
    path = cache / f"{name}_{n}.npz"
    if path.exists():
        return load_checkpoint(path)
    t0 = time.perf_counter()
    res = generate(replace(PACKINGS[name](), n=n), seed=0, kernel="numba", progress_every=0)
    print(f"  generated {name} N={n}: {res.status} after {res.state.step} steps, "
          f"{time.perf_counter() - t0:.0f} s", flush=True)
    cache.mkdir(parents=True, exist_ok=True)
    save_checkpoint(res.state, path)
    return res.state


def protocol_laws(name: str, law: str, final: MDState) -> tuple[ContactLaw, ContactLaw]:
    """The protocol's laws (``law``: ``friction``, ``frictionless``) or ``hertz``: Hertz--Mindlin with the
    protocol's e_n, mu and the modulus that gives the linear force at the packing's mean overlap
    (``hertz_frictionless``: the same Hertz law without a tangential force)."""
    proto = PACKINGS[name]()
    pp, pw = proto.laws() if hasattr(proto, "laws") else (proto.law(), proto.law())
    if law in ("frictionless", "hertz_frictionless"):
        pp = replace(pp, mu=0.0, tangential="none")
    if law in ("hertz", "hertz_frictionless"):
        on = final.overlap > 0
        i, j = final.pairs[on, 0], final.pairs[on, 1]
        r_eff = final.radius[i] * final.radius[j] / (final.radius[i] + final.radius[j])
        e_star = float(np.mean(3.0 * pp.k_n / (4.0 * np.sqrt(r_eff * final.overlap[on]))))
        pp = replace(pp, normal="hertz", k_n=e_star)
        pw = replace(pw, normal="hertz", k_n=e_star)
    return pp, pw


def fresh_state(final: MDState, law_pp: ContactLaw, law_pw: ContactLaw, threads: int = 1) -> MDState:
    """The packing of ``final`` with zero contact history, its walls fixed where they are."""
    walls = [PlaneWall(tuple(float(c) for c in p), tuple(float(c) for c in nrm), name=nm)
             for p, nrm, nm in zip(final.wall_points(), final.wall_normal, final.wall_names)]
    return new_state(final.x, final.radius, law_pp=law_pp, law_pw=law_pw, masses=final.mass, velocities=final.v,
                     spins=final.w, box=(final.box_lo, final.box_hi), periodic=final.periodic, walls=walls,
                     kernel="numba", threads=threads)


def _tsuji_alpha(e: float) -> float:
    """LAMMPS's ``damping tsuji`` coefficient alpha for restitution ``e`` (its polynomial fit)."""
    c = (1.2728, -4.2783, 11.087, -22.348, 27.467, -18.022, 4.8218)
    return float(sum(ck * e**k for k, ck in enumerate(c)))


def lammps_styles(st: MDState) -> tuple[str, list[str]]:
    """LAMMPS boundary and force styles for the laws and walls of ``st`` (damping matched at the mean mass)."""
    pp, pw = st.law_pp, st.law_pw
    flags = ["p" if p else "f" for p in st.periodic] + ([] if st.dim == 3 else ["p"])
    if pp.normal == "hertz":
        if st.n_walls:
            raise SystemExit("md_throughput: Hertz walls are not mapped to LAMMPS here")
        # E* = E / (2 (1 - nu^2)) with nu = 0; mindlin k_t a = kt_ratio 3/2 k delta^1/2 = 2 kt_ratio E* a;
        # LAMMPS makes tsuji's alpha from a restitution: the one whose alpha is contactopt's beta
        beta = float(pp.params()[P_DAMP])
        e_lmp = float(brentq(lambda e: _tsuji_alpha(e) - beta, 1e-6, 1.0))
        if pp.tangential == "none" or pp.mu == 0:  # no tangential force and no history in either engine
            tangential = "tangential linear_nohistory 0.0 0.0"
        else:
            tangential = f"tangential mindlin {2.0 * pp.kt_ratio * pp.k_n!r} {pp.damping_t!r} {pp.mu!r}"
        coeff = f"pair_coeff * * hertz/material {2.0 * pp.k_n!r} {e_lmp!r} 0.0 {tangential} damping tsuji"
        return " ".join(flags), ["pair_style granular", coeff]
    m = float(np.mean(st.mass))
    prm = pp.params()
    gamma_n = float(prm[P_DAMP]) * math.sqrt(pp.k_n / (0.5 * m))
    if pp.tangential == "spring" and pp.mu > 0:
        styles = [f"pair_style gran/hooke/history {pp.k_n!r} {float(prm[P_KT]) * pp.k_n!r} {gamma_n!r} "
                  f"{float(prm[P_GT]) * gamma_n!r} {pp.mu!r} 1"]
    else:
        styles = [f"pair_style gran/hooke {pp.k_n!r} 0.0 {gamma_n!r} 0.0 0.0 0"]
    styles.append("pair_coeff * *")
    gamma_w = float(pw.params()[P_DAMP]) * math.sqrt(pw.k_n / m)
    if pw.mu > 0 and st.n_walls:
        raise SystemExit("md_throughput: frictional walls are not mapped to LAMMPS here")
    names = list(st.wall_names)
    pts = st.wall_points()
    for a, ax in enumerate("xyz"[: st.dim]):
        if f"{ax}-" in names:
            lo, hi = pts[names.index(f"{ax}-"), a], pts[names.index(f"{ax}+"), a]
            styles.append(f"fix w{ax} all wall/gran hooke {pw.k_n!r} 0.0 {gamma_w!r} 0.0 0.0 0 {ax}plane "
                          f"{float(lo)!r} {float(hi)!r}")
    return " ".join(flags), styles


def protocol_case(name: str, n: int, law: str, steps: int, repeats: int, cache: Path,
                  use_lammps: bool) -> dict[str, object]:
    """Both engines on the protocol packing, alternated ``repeats`` times; best of each."""
    final = protocol_state(name, n, cache)
    base = fresh_state(final, *protocol_laws(name, law, final))
    exe = lammps_exe() if use_lammps else None
    ours_rows, peer_rows = [], []
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "packing.data"
        write_lammps_data(to_network(base), data)
        boundary, styles = lammps_styles(base)
        for _ in range(repeats):
            ours_rows.append(timed(copy.deepcopy(base), steps))
            if exe is not None:
                peer_rows.append(run_lammps(exe, data, base.dim, boundary, styles, base.skin, base.dt, steps))
    best = max(ours_rows, key=lambda r: float(r["particle_steps_per_s"]))
    entry: dict[str, object] = {"contactopt": best, "contactopt_all": [r["particle_steps_per_s"] for r in ours_rows],
                                "law": base.law_pp.to_dict(), "lammps_styles": styles}
    if exe is None:
        entry["lammps"] = "absent"
    elif any("error" in r for r in peer_rows):
        entry["lammps"] = next(r for r in peer_rows if "error" in r)
    else:
        peer = max(peer_rows, key=lambda r: float(r["particle_steps_per_s"]))
        entry["lammps"] = peer
        entry["lammps_all"] = [r["particle_steps_per_s"] for r in peer_rows]
        entry["ratio_to_lammps"] = float(best["particle_steps_per_s"]) / float(peer["particle_steps_per_s"])
    return entry


def lattice_cases(args: argparse.Namespace, results: dict[str, object]) -> None:
    cases = [("3d_4000", 3, 4000), ("3d_32000", 3, 32000), ("2d_4000", 2, 4000), ("2d_32000", 2, 32000)]
    main_rows = {}
    for name, dim, n in cases:
        x, radii, box = lattice(n, dim)
        steps = max(100, int(args.steps * 4000 / x.shape[0]))
        rows, peers = [], []
        for _ in range(args.repeats):  # alternated, best of each
            rows.append(ours(x, radii, box, steps))
            peers.append(None if args.no_lammps else lattice_lammps(x, radii, box, steps, rows[-1]["dt"]))
        row = max(rows, key=lambda r: r["particle_steps_per_s"])
        ok = [q for q in peers if q is not None and "error" not in q]
        peer = max(ok, key=lambda q: q["particle_steps_per_s"]) if ok else peers[0]
        entry: dict[str, object] = {"contactopt": row, "contactopt_all": [r["particle_steps_per_s"] for r in rows],
                                    "lammps_all": [q["particle_steps_per_s"] for q in ok]}
        line = f"{name:9s} N={row['n']:6d}  contactopt {row['particle_steps_per_s']:.3g} particle-steps/s  (z={row['z']:.2f})"
        if peer is None:
            entry["lammps"] = "absent"
            line += "  | LAMMPS absent"
        elif "error" in peer:
            entry["lammps"] = peer
            line += "  | LAMMPS failed"
        else:
            entry["lammps"] = peer
            ratio = row["particle_steps_per_s"] / peer["particle_steps_per_s"]
            entry["ratio_to_lammps"] = ratio
            line += f"  | LAMMPS {peer['particle_steps_per_s']:.3g}  ratio {ratio:.2f}"
        entry["ratio_to_yade_ref"] = row["particle_steps_per_s"] / YADE_REF
        entry["ratio_to_lammps_ref"] = row["particle_steps_per_s"] / LAMMPS_REF
        line += f"  | vs YADE ref {entry['ratio_to_yade_ref']:.2f}, vs LAMMPS ref {entry['ratio_to_lammps_ref']:.2f}"
        print(line, flush=True)
        main_rows[name] = entry
    results["cases"] = main_rows
    sizes = [1000, 2000, 4000, 8000, 16000, 32000] + ([64000, 128000] if args.large else [])
    sweep = []
    print("scaling (3D): N, time per step [ms], time per particle-step [ns]")
    for n in sizes:
        x, radii, box = lattice(n, 3)
        row = ours(x, radii, box, max(50, int(args.steps * 2000 / x.shape[0])))
        sweep.append({"n": row["n"], "per_step": row["per_step"]})
        print(f"  {row['n']:7d}  {1e3 * row['per_step']:9.3f}  {1e9 * row['per_step'] / row['n']:7.1f}", flush=True)
    results["scaling_3d"] = sweep


def protocol_cases(args: argparse.Namespace, results: dict[str, object]) -> None:
    rows: dict[str, object] = dict(results.get("protocol_cases", {}))  # type: ignore[call-overload]
    for name in args.protocols.split(","):
        for n in args.sizes:
            for law in args.laws.split(","):
                if law.startswith("hertz") and name == "biaxial":
                    continue  # its walls would need LAMMPS's granular walls
                key = f"{name}_{n}_{law}"
                steps = max(100, int(args.steps * 4000 / n))
                entry = protocol_case(name, n, law, steps, args.repeats, Path(args.cache), not args.no_lammps)
                rows[key] = entry
                ours_row = entry["contactopt"]
                assert isinstance(ours_row, dict)
                line = (f"{key:32s} contactopt {ours_row['particle_steps_per_s']:.3g} particle-steps/s "
                        f"(z={ours_row['z']:.2f}, {ours_row['rebuilds']} rebuilds)")
                if "ratio_to_lammps" in entry:
                    peer = entry["lammps"]
                    assert isinstance(peer, dict)
                    line += f"  | LAMMPS {peer['particle_steps_per_s']:.3g}  ratio {entry['ratio_to_lammps']:.2f}"
                else:
                    line += f"  | LAMMPS {entry['lammps'] if isinstance(entry['lammps'], str) else 'failed'}"
                print(line, flush=True)
    results["protocol_cases"] = rows


def thread_packings(args: argparse.Namespace, exe: str | None, stack: contextlib.ExitStack) -> Iterator[
        tuple[str, Callable[[int], dict[str, float]], Callable[[int, float], dict[str, float] | None]]]:
    """(name, contactopt at T threads, LAMMPS on T ranks with time step dt) for each packing of the threads cases."""
    for dim, n in ((3, 4000), (3, 32000), (2, 4000)):
        x, radii, box = lattice(n, dim)
        steps = max(100, int(args.steps * 4000 / x.shape[0]))
        yield (f"lattice_{dim}d_{n}", lambda t, x=x, radii=radii, box=box, steps=steps: ours(x, radii, box, steps, t),
               lambda t, dt, x=x, radii=radii, box=box, steps=steps:
               None if exe is None else lattice_lammps(x, radii, box, steps, dt, t))
    for name in args.protocols.split(","):
        for n in args.sizes:
            final = protocol_state(name, n, Path(args.cache))
            laws = protocol_laws(name, "friction", final)
            base = fresh_state(final, *laws)
            steps = max(100, int(args.steps * 4000 / base.n))
            data = Path(stack.enter_context(tempfile.TemporaryDirectory())) / "packing.data"
            write_lammps_data(to_network(base), data)
            boundary, styles = lammps_styles(base)
            yield (f"{name}_{n}_friction",
                   lambda t, final=final, laws=laws, steps=steps: timed(fresh_state(final, *laws, threads=t), steps),
                   lambda t, dt, base=base, data=data, boundary=boundary, styles=styles, steps=steps:
                   None if exe is None else run_lammps(exe, data, base.dim, boundary, styles, base.skin, dt, steps, t))


def thread_cases(args: argparse.Namespace, results: dict[str, object]) -> None:
    """contactopt at each of ``--thread-counts`` threads beside LAMMPS on as many MPI ranks, alternated
    ``--repeats`` times; best of each, speed-ups against the first count."""
    counts = [int(t) for t in args.thread_counts.split(",")]
    exe = None if args.no_lammps else lammps_exe()
    rows: dict[str, object] = {}
    with contextlib.ExitStack() as stack:
        for key, mine, peer in thread_packings(args, exe, stack):
            ours_rows: dict[int, list[dict[str, float]]] = {t: [] for t in counts}
            peer_rows: dict[int, list[dict[str, float]]] = {t: [] for t in counts}
            for _ in range(args.repeats):
                for t in counts:
                    ours_rows[t].append(mine(t))
                    q = peer(t, ours_rows[t][-1]["dt"])
                    if q is not None:
                        peer_rows[t].append(q)
            best = {t: max(r["particle_steps_per_s"] for r in ours_rows[t]) for t in counts}
            good = {t: [q["particle_steps_per_s"] for q in peer_rows[t] if "error" not in q] for t in counts}
            entry: dict[str, object] = {"n": ours_rows[counts[0]][0]["n"]}
            line = [f"{key:28s}"]
            for t in counts:
                row: dict[str, object] = {"contactopt": best[t], "contactopt_all": [r["particle_steps_per_s"]
                                                                                    for r in ours_rows[t]],
                                          "contactopt_speedup": best[t] / best[counts[0]]}
                text = f"T={t}: contactopt {best[t]:.3g} (x{best[t] / best[counts[0]]:.2f})"
                if good[t]:
                    top = max(good[t])
                    row.update(lammps=top, lammps_all=good[t], ratio_to_lammps=best[t] / top)
                    text += f"  LAMMPS -np {t} {top:.3g}"
                    if good[counts[0]]:
                        row["lammps_speedup"] = top / max(good[counts[0]])
                        text += f" (x{row['lammps_speedup']:.2f})"
                    text += f"  ratio {best[t] / top:.2f}"
                else:
                    row["lammps"] = next((q for q in peer_rows[t] if "error" in q), "absent")
                    text += "  LAMMPS " + ("failed" if peer_rows[t] else "absent")
                entry[str(t)] = row
                line.append(text)
            rows[key] = entry
            print(" | ".join(line), flush=True)
    results["thread_cases"] = {"cores": os.cpu_count(), "cases": rows}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default="lattice,protocol", help="comma-separated: lattice, protocol, threads")
    ap.add_argument("--thread-counts", default="1,2",
                    help="threads cases: contactopt threads = LAMMPS MPI ranks, comma-separated, first the reference")
    ap.add_argument("--large", action="store_true", help="add N = 64000 and 128000 to the scaling sweep")
    ap.add_argument("--steps", type=int, default=2000, help="timed steps at N = 4000 (fewer at larger N)")
    ap.add_argument("--no-lammps", action="store_true", help="do not run LAMMPS even if it is installed")
    ap.add_argument("--repeats", type=int, default=3, help="alternations of the two engines (best of each kept)")
    ap.add_argument("--protocols", default="isotropic,isotropic_2d,biaxial",
                    help=f"protocol cases: which packings, of {', '.join(PACKINGS)}")
    ap.add_argument("--laws", default="friction,frictionless,hertz,hertz_frictionless",
                    help="protocol cases: friction, frictionless (linear), hertz, hertz_frictionless (the periodic "
                         "packings only)")
    ap.add_argument("--sizes", default="4000", help="protocol cases: particle numbers, comma-separated")
    ap.add_argument("--cache", default=str(Path(tempfile.gettempdir()) / "contactopt_md_packings"),
                    help="protocol cases: where the generated packings are kept")
    args = ap.parse_args(argv)
    args.sizes = [int(v) for v in args.sizes.split(",")]
    chosen = set(args.cases.split(","))
    if not chosen <= {"lattice", "protocol", "threads"}:
        raise SystemExit(f"--cases: expected lattice, protocol and/or threads, got {args.cases!r}")
    out = Path(__file__).parent / "results" / "md_throughput.json"
    results: dict[str, object] = json.loads(out.read_text()) if out.exists() else {}
    results.update({"python": sys.version.split()[0], "threads": 1,
                    "references": {"yade": YADE_REF, "lammps": LAMMPS_REF}})
    if "lattice" in chosen:
        lattice_cases(args, results)
    if "protocol" in chosen:
        protocol_cases(args, results)
    if "threads" in chosen:
        thread_cases(args, results)
    out.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(out, lambda fh: fh.write(json.dumps(results, indent=2) + "\n"))
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
