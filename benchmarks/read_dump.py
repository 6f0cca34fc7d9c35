"""Reading a LAMMPS dump pair of 10^6 contacts: time and peak memory of ``contactopt.read`` against ``numpy.loadtxt``.

The network: the FCC lattice of :func:`contactopt.library.fcc_network`, about
cubic, with ``--contacts`` particle--particle contacts (default 10^6, about
185 000 spheres); its wall contacts are dropped (a LAMMPS ``pair/local`` dump
has none) and it is given seeded random forces (normal in [0.5, 1.5],
tangential components in [-0.2, 0.2]). :func:`contactopt.write` writes its
dump pair (``particles.dump``, ``contacts.dump``) into a temporary folder.

Then, in the same run, each in a fresh subprocess that runs only that read:

* ``read``: ``contactopt.read(folder)``, the whole LAMMPS path (both dumps,
  the checks, the :class:`~contactopt.ContactNetwork` and its static
  imbalance);
* ``read_dump``: :func:`contactopt.io._dump.read_dump` of the local dump
  alone (the dump parser);
* ``loadtxt``: the reference, ``numpy.loadtxt`` of the local dump's rows
  (``skiprows=9``, no checks).

Per read: the wall time, and the memory: the subprocess's peak resident set
size (``resource.getrusage(RUSAGE_SELF).ru_maxrss``, a high-water mark) minus
the resident set size after the imports, over the size of the file(s) read.
The imports' own transient peak would hide a smaller read's, so the
high-water mark is reset after them (Linux: ``5`` written to
``/proc/self/clear_refs``; the record says whether that worked). A child
inherits its parent's high-water mark, which no reset clears: the network is
therefore built and written in a subprocess too, and the driver stays small. Ratios: each
time over the ``loadtxt`` time. ``--repeat`` runs each read that many times
(fresh subprocesses) and keeps the fastest time and the largest memory.

The script measures any checkout (``PYTHONPATH=<tree> python
benchmarks/read_dump.py --label before``). Results:
``benchmarks/results/read_dump.json``, one entry per label (the others are
kept), written atomically.

Usage::

    nice -n 10 python benchmarks/read_dump.py                    # 1e6 contacts, label "after"
    python benchmarks/read_dump.py --contacts 1e5 --label quick
    python benchmarks/read_dump.py --report                      # the tables of the JSON file again
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).resolve().parent / "results" / "read_dump.json"
READS = ("loadtxt", "read_dump", "read")
FCC_CONTACTS_PER_SPHERE = 5.4


def _peak_mib() -> float:
    import resource

    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _reset_peak() -> bool:
    """Reset the high-water mark of the resident set size to the current size (Linux)."""
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
    except OSError:
        return False
    return True


def write_dumps(contacts: float, seed: int, folder: Path) -> dict[str, Any]:
    """Write the dump pair of an FCC network of about ``contacts`` contacts into ``folder``."""
    import numpy as np

    import contactopt as co
    from contactopt.library import fcc_network

    side = max(2, round((contacts / FCC_CONTACTS_PER_SPHERE) ** (1 / 3)))
    nz = max(2, round(contacts / FCC_CONTACTS_PER_SPHERE / side**2))
    t0 = time.perf_counter()
    net = fcc_network(side, side, nz, seed=seed)
    net = net.subset_contacts(~net.is_wall_contact)
    rng = np.random.default_rng(seed)
    r = np.column_stack([rng.uniform(0.5, 1.5, net.n_contacts), rng.uniform(-0.2, 0.2, (net.n_contacts, 2))])
    net = net.with_forces(r)
    t_build = time.perf_counter() - t0
    t0 = time.perf_counter()
    co.write(net, folder, format="lammps")
    t_write = time.perf_counter() - t0
    return {"dims": [side, side, nz], "n_particles": net.n_particles, "n_contacts": net.n_contacts,
            "build_time": t_build, "write_time": t_write,
            "particles_bytes": (folder / "particles.dump").stat().st_size,
            "contacts_bytes": (folder / "contacts.dump").stat().st_size}


# ------------------------------------------------------------------ worker
def worker(kind: str, folder: Path) -> dict[str, Any]:
    """One measured read (run in a fresh subprocess)."""
    import numpy as np

    import contactopt as co
    from contactopt.io._dump import read_dump

    local = folder / "contacts.dump"
    reset = _reset_peak()
    rss0 = _peak_mib()
    t0 = time.perf_counter()
    if kind == "read":
        rows = co.read(folder).n_contacts
    elif kind == "read_dump":
        rows = read_dump(local).data.shape[0]
    else:
        rows = np.loadtxt(local, skiprows=9).shape[0]
    elapsed = time.perf_counter() - t0
    return {"kind": kind, "time": elapsed, "rows": int(rows), "rss_after_imports_mib": rss0, "peak_reset": reset,
            "peak_mib": _peak_mib() - rss0, "loadavg_1min": os.getloadavg()[0]}


def run_worker(kind: str, folder: Path, extra: tuple[str, ...] | list[str] = ()) -> dict[str, Any]:
    """:func:`worker` (``kind`` a read, or ``"write"``: :func:`write_dumps`) in a fresh subprocess."""
    cmd = [sys.executable, __file__, "--worker", kind, str(folder), *extra]
    env = {**os.environ, "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
    out = subprocess.run(cmd, capture_output=True, text=True, env=env)
    lines = [ln for ln in out.stdout.splitlines() if ln.startswith("{")]
    if out.returncode != 0 or not lines:
        tail = (out.stderr or out.stdout).strip().splitlines()[-1:] or ["no output"]
        raise SystemExit(f"read_dump: the {kind} worker failed: {tail[0]}")
    rec: dict[str, Any] = json.loads(lines[-1])
    return rec


# ------------------------------------------------------------------ report
def table(entry: dict[str, Any], label: str) -> str:
    files = entry["files"]
    out = [f"## {label} ({entry['created']}, {files['n_contacts']} contacts, {files['n_particles']} particles; "
           f"contacts.dump {files['contacts_bytes'] / 2**20:.1f} MiB, particles.dump "
           f"{files['particles_bytes'] / 2**20:.1f} MiB)", "",
           "| read | time (s) | time / loadtxt | peak RSS (MiB) | peak RSS / file size |",
           "|---|---|---|---|---|"]
    for kind in READS:
        r = entry["reads"][kind]
        out.append(f"| {kind} | {r['time']:.2f} | {r['time_ratio']:.2f} | {r['peak_mib']:.0f} "
                   f"| {r['memory_ratio']:.2f} |")
    return "\n".join(out)


def write_atomic(path: Path, data: Any) -> None:
    """The results file, written atomically by contactopt's own file helper."""
    from contactopt.io._files import atomic_write

    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write(path, lambda fh: json.dump(data, fh, indent=1))


# ------------------------------------------------------------------ driver
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--contacts", type=float, default=1e6, help="target number of contacts")
    ap.add_argument("--seed", type=int, default=0, help="seed of the contact removal and the forces")
    ap.add_argument("--repeat", type=int, default=1, help="runs of each read (best time, largest memory)")
    ap.add_argument("--label", default="after", help="name of this run's entry in --out")
    ap.add_argument("--out", default=str(RESULTS), help="JSON output file")
    ap.add_argument("--report", action="store_true", help="print the tables of --out and exit")
    ap.add_argument("--worker", nargs=2, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.worker:
        kind, folder = args.worker[0], Path(args.worker[1])
        rec = write_dumps(args.contacts, args.seed, folder) if kind == "write" else worker(kind, folder)
        print(json.dumps(rec))
        return 0
    out = Path(args.out)
    stored: dict[str, Any] = json.loads(out.read_text()) if out.exists() else {}
    if args.report:
        for label, entry in stored.items():
            print(table(entry, label), end="\n\n")
        return 0
    if args.repeat < 1:
        raise SystemExit(f"read_dump: --repeat must be >= 1, got {args.repeat}")
    with tempfile.TemporaryDirectory(prefix="read_dump.") as tmp:
        folder = Path(tmp)
        files = run_worker("write", folder, ["--contacts", repr(args.contacts), "--seed", str(args.seed)])
        print(f"wrote {files['n_contacts']} contacts in {files['write_time']:.1f} s", flush=True)
        reads: dict[str, Any] = {}
        for kind in READS:
            runs = [run_worker(kind, folder) for _ in range(args.repeat)]
            best = min(runs, key=lambda r: r["time"])
            best["peak_mib"] = max(r["peak_mib"] for r in runs)
            best["times"] = [r["time"] for r in runs]
            size = files["contacts_bytes"] + (files["particles_bytes"] if kind == "read" else 0)
            best["bytes_read"] = size
            best["memory_ratio"] = best["peak_mib"] * 2**20 / size
            reads[kind] = best
            print(f"{kind}: {best['time']:.2f} s, peak {best['peak_mib']:.0f} MiB "
                  f"({best['memory_ratio']:.2f} x the file size)", flush=True)
    for kind in READS:
        reads[kind]["time_ratio"] = reads[kind]["time"] / reads["loadtxt"]["time"]
    stored[args.label] = {
        "created": time.strftime("%Y-%m-%d %H:%M:%S UTC", time.gmtime()), "contacts": args.contacts,
        "seed": args.seed, "repeat": args.repeat, "cpus": os.cpu_count(), "files": files, "reads": reads,
        "memory": "peak RSS of the read's subprocess minus that after the imports "
                  "(resource.getrusage(RUSAGE_SELF).ru_maxrss), over the size of the file(s) read",
    }
    write_atomic(out, stored)
    print(table(stored[args.label], args.label))
    return 0


if __name__ == "__main__":
    sys.exit(main())
