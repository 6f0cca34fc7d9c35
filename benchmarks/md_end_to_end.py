"""The user's job end to end: ``contactopt generate biaxial`` to static equilibrium against LAMMPS.

contactopt runs ``contactopt generate biaxial --n N --seed S`` as a user would (a fresh process: import,
compiled-loop cache, the protocol's compression and relaxation phases, the stopping rule, the network
written). LAMMPS runs ``benchmarks/biaxial.lmp`` -- the same protocol (walls, loads, speeds, time step,
phases and stopping rule; the deck's header says where its rule is approximated) -- on the same initial
lattice, written here from :meth:`BiaxialCompression.initial_state`: radii, masses, laws (``gran/hooke/history``
with k_t, gamma_n, gamma_t matched at the mean mass as in ``md_throughput.py``; frictionless Hooke walls).
The two alternate ``--repeats`` times; the best wall-clock time of each is kept (the process from start to
exit), with its steps. The trajectories differ (the engines' arithmetic differs, granular flow is chaotic),
so the step counts differ too: the ratio of times per step is printed beside the ratio of times.

Usage: ``python benchmarks/md_end_to_end.py [--n 4000] [--seed 0] [--repeats 2] [--threads 1]``
(``--threads T``: contactopt with ``--threads T`` against ``mpirun -np T lmp``). Needs ``lmp`` on the
PATH (Debian package ``lammps``); adds the section ``end_to_end`` to ``benchmarks/results/md_throughput.json``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from contactopt.io._files import atomic_write
from contactopt.md.contact_law import P_DAMP, P_GT, P_KT
from contactopt.md.protocols import BiaxialCompression
from contactopt.md.state import MDState

HERE = Path(__file__).parent
RESULTS = HERE / "results" / "md_throughput.json"


def lammps_inputs(st: MDState, proto: BiaxialCompression, data: Path) -> dict[str, str]:
    """Write the initial state (grains type 1, the loaded wall's carrier type 2) and return the deck's -var values."""
    names = list(st.wall_names)
    ky, kx = names.index("y+"), names.index("x+")
    w0 = float(st.wall_points()[kx, 0])
    h0 = float(st.wall_points()[ky, 1])
    n = st.n
    rho = st.mass / (4.0 / 3.0 * math.pi * st.radius**3)  # LAMMPS makes a sphere's mass in 2D too
    r_c = float(st.radius.min())
    m_wall = float(st.wall_mass[ky])
    lines = ["contactopt biaxial initial lattice and the loaded wall's carrier", "", f"{n + 1} atoms", "2 atom types",
             "", f"{-0.1 * w0!r} {1.1 * w0!r} xlo xhi", f"{-0.1 * h0!r} {1.6 * h0!r} ylo yhi",
             f"{-r_c!r} {r_c!r} zlo zhi", "", "Atoms # sphere", ""]
    for k in range(n):
        lines.append(f"{k + 1} 1 {2 * st.radius[k]:.17g} {rho[k]:.17g} {st.x[k, 0]:.17g} {st.x[k, 1]:.17g} 0.0")
    lines.append(f"{n + 1} 2 {2 * r_c!r} {m_wall / (4.0 / 3.0 * math.pi * r_c**3)!r} {0.5 * w0!r} {h0!r} 0.0")
    data.write_text("\n".join(lines) + "\n")
    pp, pw = st.law_pp, st.law_pw
    m = float(np.mean(st.mass))
    prm = pp.params()
    gamma_n = float(prm[P_DAMP]) * math.sqrt(pp.k_n / (0.5 * m))
    return {
        "data": str(data), "idtop": str(n + 1), "w0": repr(w0), "h0": repr(h0), "skin": repr(st.skin),
        "kn": repr(pp.k_n), "kt": repr(float(prm[P_KT]) * pp.k_n), "gn": repr(gamma_n),
        "gt": repr(float(prm[P_GT]) * gamma_n), "mu": repr(pp.mu),
        "gw": repr(float(pw.params()[P_DAMP]) * math.sqrt(pw.k_n / m)), "dt": repr(st.dt),
        "vx": repr(float(st.wall_drive_v[kx])), "load": repr(float(st.wall_load[ky])), "drag": repr(float(st.wall_drag[ky])),
        "maxc": str(proto.max_compress_steps), "maxr": str(proto.max_relax_steps),
        "ketol": repr(proto.ke_tol), "ftol": repr(proto.force_tol), "progress": "20000",
    }


def run_lammps(exe: str, values: dict[str, str], cwd: Path, procs: int) -> dict[str, object]:
    cmd = [exe, "-in", str(HERE / "biaxial.lmp"), "-log", "none"]
    for k, v in values.items():
        cmd += ["-var", k, v]
    env = dict(os.environ, OMP_NUM_THREADS="1")
    if procs > 1:
        mpi = shutil.which("mpirun") or shutil.which("mpiexec")
        if mpi is None:
            return {"error": "mpirun absent"}
        env.update(OMPI_ALLOW_RUN_AS_ROOT="1", OMPI_ALLOW_RUN_AS_ROOT_CONFIRM="1")
        cmd = [mpi, "-np", str(procs), *cmd]
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, cwd=cwd, timeout=7200)
    sec = time.perf_counter() - t0
    if out.returncode != 0:
        return {"error": (out.stdout + out.stderr)[-1500:]}
    comp = re.search(r"COMPRESS_DONE steps (\d+)", out.stdout)
    relax = re.search(r"RELAX_DONE steps (\d+) ratio (\S+) resid (\S+)", out.stdout)
    if comp is None or relax is None:
        return {"error": out.stdout[-1500:]}
    loops = [float(t) for t in re.findall(r"Loop time of ([0-9.eE+-]+) on", out.stdout)]
    steps = int(relax.group(1))
    return {"seconds": sec, "loop_seconds": sum(loops), "steps": steps, "compress_steps": int(comp.group(1)),
            "ke_ratio": float(relax.group(2)), "residual": float(relax.group(3)), "per_step": sec / steps,
            "status": "static" if steps < int(values["maxc"]) + int(values["maxr"]) else "max_steps"}


def run_contactopt(n: int, seed: int, threads: int, cwd: Path) -> dict[str, object]:
    cmd = [sys.executable, "-m", "contactopt", "generate", "biaxial", "--n", str(n), "--seed", str(seed),
           "--progress", "0", "--json", "--out", str(cwd / "biaxial.npz")]
    if threads > 1:
        cmd += ["--threads", str(threads)]
    t0 = time.perf_counter()
    out = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, timeout=7200)
    sec = time.perf_counter() - t0
    if out.returncode != 0:
        return {"error": (out.stdout + out.stderr)[-1500:]}
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    steps = int(summary["steps"])
    chk = summary["static_check"]
    return {"seconds": sec, "steps": steps, "status": summary["status"], "ke_ratio": chk["ke_ratio"],
            "residual": chk["residual"], "per_step": sec / steps}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=4000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=2)
    ap.add_argument("--threads", type=int, default=1, help="contactopt threads = LAMMPS MPI ranks")
    args = ap.parse_args(argv)
    exe = shutil.which("lmp") or shutil.which("lmp_serial")
    proto = replace(BiaxialCompression(), n=args.n)
    st = proto.initial_state(args.seed, kernel="numba")
    ours, peer = [], []
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        values = lammps_inputs(st, proto, work / "biaxial.data")
        for k in range(args.repeats):
            ours.append(run_contactopt(args.n, args.seed, args.threads, work))
            print(f"repeat {k + 1}: contactopt {ours[-1]}", flush=True)
            if exe is not None:
                peer.append(run_lammps(exe, values, work, args.threads))
                print(f"repeat {k + 1}: LAMMPS {peer[-1]}", flush=True)
    good = [r for r in ours if "error" not in r]
    if not good:
        raise SystemExit(f"contactopt failed: {ours[0]['error']}")
    best = min(good, key=lambda r: float(r["seconds"]))  # type: ignore[arg-type]
    entry: dict[str, object] = {"n": args.n, "seed": args.seed, "threads": args.threads, "contactopt": best,
                                "contactopt_all": [r["seconds"] for r in good]}
    line = (f"biaxial N={args.n} T={args.threads}: contactopt {best['seconds']:.1f} s, {best['steps']} steps "
            f"({best['status']})")
    ok = [r for r in peer if "error" not in r]
    if exe is None:
        entry["lammps"] = "absent"
        line += " | LAMMPS absent"
    elif not ok:
        entry["lammps"] = peer[0]
        line += " | LAMMPS failed: " + str(peer[0]["error"])[-300:]
    else:
        top = min(ok, key=lambda r: float(r["seconds"]))  # type: ignore[arg-type]
        entry.update(lammps=top, lammps_all=[r["seconds"] for r in ok],
                     time_ratio=float(top["seconds"]) / float(best["seconds"]),  # type: ignore[arg-type]
                     per_step_ratio=float(top["per_step"]) / float(best["per_step"]))  # type: ignore[arg-type]
        line += (f" | LAMMPS {top['seconds']:.1f} s, {top['steps']} steps ({top['status']}) | LAMMPS/contactopt "
                 f"time {entry['time_ratio']:.2f}, per step {entry['per_step_ratio']:.2f}")
    print(line)
    results = json.loads(RESULTS.read_text()) if RESULTS.exists() else {}
    section = dict(results.get("end_to_end", {}))
    section[f"biaxial_{args.n}_threads{args.threads}"] = entry
    results["end_to_end"] = section
    atomic_write(RESULTS, lambda fh: fh.write(json.dumps(results, indent=2) + "\n"))
    print(f"wrote {RESULTS}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
