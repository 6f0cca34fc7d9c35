"""Contact dynamics to rest: the paper's 2D biaxial compression, LMGC90's protocol, and 3D steps vs Siconos.

Three parts, all in one run (``python benchmarks/cd_biaxial.py``; ``--parts``
picks some; results to ``benchmarks/results/cd_biaxial.json``):

``paper``
    :class:`~contactopt.md.protocols.BiaxialCompression` (4000 disks, the
    paper's material, ``--n`` to change) with ``engine="cd"`` and the
    protocol's stopping rule: steps, NSGS sweeps per step (median, mean, max),
    ns per contact-sweep (solve time over the sum of sweeps times contacts)
    and the time split detection / assembly / solve / update. With
    ``--checkpoint FILE`` the run writes a checkpoint every 200 steps (the
    per-step records inside it) and a rerun resumes it.
``lmgc90``
    The protocol of the LMGC90 run in ``../shared/data/peers/lmgc90_2d_N1000``
    (its ``summary.json``): 1000 disks, radii [3.7, 7.5] mm, density 2650,
    mu 0.4 between disks and 0 with the walls, no gravity, e = 0, dt 1e-4,
    theta 0.5, the top wall loaded by 1e4 Pa times the width and the three
    others fixed, sweep cap 5000, to rest. LMGC90's tolerance 1e-4 is in its
    ``Quad`` norm (a relative change of the impulses between checks);
    contactopt's is its Siconos-scaled error at the same value, a stricter
    test (the error is zero only at a solution). Reported beside LMGC90's
    figures (2180 steps; sweeps per step mean 284, median 10). The initial
    state is contactopt's lattice, not LMGC90's deposit, so the step counts
    compare protocols, not trajectories.
``3d``
    A 3D :class:`~contactopt.md.protocols.UniaxialCompression` (cylinder) run
    by contact dynamics for ``--steps-3d`` steps (or to rest) with its step
    problems dumped as FCLIB files; a
    sample of them is solved by contactopt's ``nsgs`` and, when Debian's
    ``python3-siconos`` is installed, by Siconos's sparse fc3d NSGS, both to
    the error 1e-8 (Siconos scaling) in the same run; the ratio of the total
    times is the speed target (at least 2x). Siconos's fc2d solvers need a
    dense W, so 2D has no fair Siconos peer and none is timed.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

HERE = Path(__file__).resolve().parent
RESULTS = HERE / "results" / "cd_biaxial.json"
LMGC90 = HERE.parent.parent.parent / "shared" / "data" / "peers" / "lmgc90_2d_N1000" / "summary.json"
LMGC90_REFERENCE = {"steps": 2180, "sweeps_mean": 283.75, "sweeps_median": 10.0, "sweep_cap": 5000, "n": 1000,
                    "tolerance": "1e-4 (Quad norm)", "loop_seconds": 96.0}
"""The LMGC90 figures, used when ``../shared`` is absent (they are copied from its summary.json)."""


def _stats(per_step: list[dict[str, float]], wall: float) -> dict[str, Any]:
    """Steps, sweeps per step and the time split of a run's per-step records."""
    solved = [s for s in per_step if s["contacts"] > 0]
    sweeps = [s["sweeps"] for s in solved]
    work = sum(s["sweeps"] * s["contacts"] for s in solved)
    split = {k: sum(s[k] for s in per_step) for k in ("detect", "assemble", "solve", "update")}
    return {
        "steps": len(per_step), "steps_with_contacts": len(solved),
        "sweeps_median": statistics.median(sweeps) if sweeps else 0.0,
        "sweeps_mean": statistics.fmean(sweeps) if sweeps else 0.0, "sweeps_max": max(sweeps, default=0),
        "steps_at_cap": sum(1 for s in solved if not s["solved"]),
        "contacts_mean": statistics.fmean(s["contacts"] for s in solved) if solved else 0.0,
        "ns_per_contact_sweep": 1e9 * split["solve"] / work if work else float("nan"),
        "seconds": split, "wall_seconds": wall,
        "other_seconds": wall - sum(split.values()),
    }


def _recorder(per_step: list[dict[str, float]]):  # type: ignore[no-untyped-def]
    def record(state: Any) -> None:
        last = state.cd_last
        res = last.result
        row = {"contacts": float(last.network.n_contacts), "sweeps": float(res.iterations if res else 0),
               "solved": bool(res is None or res.status.value == "solved"), **last.seconds}
        per_step.append(row)
        if "cd_bench_steps" in state.meta:  # kept in the checkpoint, so that a resumed run has them all
            state.meta["cd_bench_steps"].append(row)
    return record


def _progress(label: str):  # type: ignore[no-untyped-def]
    t0 = time.perf_counter()

    def show(p: Any) -> None:
        print(f"  [{label} {p.phase}] step {p.step}  t={p.time:.4g} s  contacts={p.n_contacts}  "
              f"E_k/E_el={p.kinetic / p.elastic if p.elastic else float('inf'):.3g}  "
              f"{time.perf_counter() - t0:.0f} s", flush=True)
    return show


def part_paper(n: int, seed: int, checkpoint: Path | None, tol: float | None) -> dict[str, Any]:
    from contactopt.md.protocols import BiaxialCompression, generate

    proto = BiaxialCompression(n=n)
    resume = checkpoint is not None and checkpoint.is_file()
    per_step: list[dict[str, float]] = []
    record = _recorder(per_step)

    def snap(state: Any) -> None:
        if checkpoint is not None and "cd_bench_steps" not in state.meta:
            state.meta["cd_bench_steps"] = []
        record(state)

    t0 = time.perf_counter()
    res = generate(proto, seed, engine="cd", cd_tol=tol, callback=_progress("paper"), progress_every=250,
                   snapshot_every=1, on_snapshot=snap, checkpoint=checkpoint, checkpoint_every=200 if checkpoint else 0,
                   resume=resume)
    if res.status in ("interrupted", "stopped"):
        raise SystemExit(f"paper: {res.status} at step {res.state.step}; rerun with the same --checkpoint to resume")
    rows = res.state.meta.get("cd_bench_steps", per_step)
    out = _stats(rows, time.perf_counter() - t0)
    out.update(n=n, seed=seed, status=res.status, check=res.check.describe(), dt=res.state.dt,
               tol=res.state.cd_tol, e_n=proto.e_n, n_contacts=res.network.n_contacts, resumed=resume)
    return out


def _lmgc90_state(n: int, seed: int) -> tuple[Any, Any]:
    """contactopt's biaxial initial state with LMGC90's material, load and walls (module docstring)."""
    from contactopt.md.boundaries import set_wall
    from contactopt.md.protocols import BiaxialCompression

    proto = BiaxialCompression(n=n, density=2650.0, pressure=1e4, mu_pp=0.4, mu_pw=0.0)
    st = proto.initial_state(seed, integrator="moreau_jean")
    set_wall(st, "x+", "fixed")
    st.dt, st.cd_theta, st.cd_e_n, st.cd_tol, st.cd_max_iter = 1e-4, 0.5, 0.0, 1e-4, 5000
    return st, proto


def part_lmgc90(n: int, seed: int, max_steps: int) -> dict[str, Any]:
    from contactopt.md.equilibrium import static_check
    from contactopt.md.simulation import run

    st, proto = _lmgc90_state(n, seed)
    per_step: list[dict[str, float]] = []
    t0 = time.perf_counter()
    res = run(st, max_steps, until=lambda s: static_check(s, proto.ke_tol, proto.force_tol).met, check_every=10,
              callback=_progress("lmgc90"), progress_every=250, snapshot_every=1, on_snapshot=_recorder(per_step))
    out = _stats(per_step, time.perf_counter() - t0)
    ref = dict(LMGC90_REFERENCE)
    if LMGC90.is_file():
        summ = json.loads(LMGC90.read_text())
        ref.update(steps=summ["steps"], sweeps_mean=summ["nlgs"]["iter_mean"], sweeps_median=summ["nlgs"]["iter_median"],
                   loop_seconds=summ["timing_s"]["loop"])
    out.update(n=n, seed=seed, status="static" if res.status == "until" else res.status,
               check=static_check(st, proto.ke_tol, proto.force_tol).describe(), dt=st.dt, tol=st.cd_tol,
               reference=ref)
    return out


def part_3d(n: int, seed: int, steps_cap: int, sample: int, repeat: int) -> dict[str, Any]:
    sys.path.insert(0, str(HERE))
    import cd_fclib

    import contactopt as co
    from contactopt.md.protocols import UniaxialCompression, generate

    out: dict[str, Any] = {"n": n, "seed": seed, "tol": cd_fclib.TOL, "steps_cap": steps_cap}
    with tempfile.TemporaryDirectory(prefix="cd_steps3d_") as tmpdir:
        tmp = Path(tmpdir)
        steps = tmp / "steps"
        per_step: list[dict[str, float]] = []
        t0 = time.perf_counter()
        res = generate(UniaxialCompression(n=n, max_steps=steps_cap), seed, engine="cd", dump_steps=steps,
                       dump_every=max(1, steps_cap // 200),
                       callback=_progress("3d"), progress_every=250, snapshot_every=1,
                       on_snapshot=_recorder(per_step))
        out["run"] = _stats(per_step, time.perf_counter() - t0)
        out["run"].update(status=res.status, check=res.check.describe())
        files = sorted(steps.glob("step_*.hdf5"))
        # the sample: the largest problems among steps spread evenly over the run
        spread = [(co.read_fclib(f).n_contacts, f) for f in files[:: max(1, len(files) // (4 * sample))]]
        chosen = sorted(sorted(spread, key=lambda s: -s[0])[:sample], key=lambda s: s[1])
        have, why = (False, "not run (--no-siconos)") if os.environ.get("CD_NO_SICONOS") else cd_fclib.siconos_available()
        out["siconos"] = why
        driver = tmp / "driver.py"
        driver.write_text(cd_fclib.DRIVER)
        rows = []
        for nc, f in chosen:
            prob = co.read_fclib(f)
            row: dict[str, Any] = {"file": f.name, "n_contacts": nc,
                                   "nsgs": cd_fclib.run_contactopt(prob, "nsgs", 20000, repeat)}
            if have:
                row["siconos_nsgs"] = cd_fclib.run_siconos(prob, "NSGS", 20000, repeat, 600.0, tmp, driver)
            rows.append(row)
            sn = row.get("siconos_nsgs", {})
            print(f"  {f.name}: {nc} contacts  nsgs {row['nsgs'].get('seconds', float('nan')):.4g} s "
                  f"({row['nsgs'].get('iterations')} sweeps, {row['nsgs'].get('error_siconos', float('nan')):.1e})  "
                  f"Siconos NSGS {sn.get('seconds', float('nan')):.4g} s ({sn.get('iterations')} sweeps, "
                  f"{sn.get('error_siconos', float('nan')):.1e})", flush=True)
        out["problems"] = rows
        both = [r for r in rows if "siconos_nsgs" in r and "seconds" in r["nsgs"] and "seconds" in r["siconos_nsgs"]]
        if both:
            t_co = sum(r["nsgs"]["seconds"] for r in both)
            t_si = sum(r["siconos_nsgs"]["seconds"] for r in both)
            out["speedup_vs_siconos"] = t_si / t_co
            out["target_met"] = bool(t_si / t_co >= 2.0 and all(
                r["nsgs"]["error_siconos"] <= max(cd_fclib.TOL, r["siconos_nsgs"]["error_siconos"]) for r in both))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    ap.add_argument("--parts", default="paper,lmgc90,3d", help="comma-separated: paper, lmgc90, 3d")
    ap.add_argument("--n", type=int, default=4000, help="disks of the paper part (default 4000)")
    ap.add_argument("--n-lmgc90", type=int, default=1000, help="disks of the LMGC90 part (default 1000)")
    ap.add_argument("--n-3d", type=int, default=500, help="spheres of the 3D part (default 500)")
    ap.add_argument("--max-steps", type=int, default=30000, help="step cap of the LMGC90 part (LMGC90's: 30000)")
    ap.add_argument("--steps-3d", type=int, default=3000, help="step cap of the 3D run (its steps are the sample)")
    ap.add_argument("--sample", type=int, default=8, help="3D step problems timed against Siconos")
    ap.add_argument("--repeat", type=int, default=3, help="most runs of a 3D timing (the best is kept)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--tol", type=float, default=None,
                    help="paper part: tolerance of every step (Siconos error; default: the engine's, 1e-6)")
    ap.add_argument("--checkpoint", default=None, help="paper part: checkpoint file; an existing one is resumed")
    ap.add_argument("--out", default=str(RESULTS))
    args = ap.parse_args(argv)
    parts = [p for p in args.parts.split(",") if p]
    data: dict[str, Any] = {"created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
                            "python": sys.version.split()[0], "loadavg_start": os.getloadavg()[0]}
    out = Path(args.out)
    if out.is_file():  # keep the parts not rerun
        data = {**json.loads(out.read_text()), **data}
    from contactopt.io._files import atomic_write

    def save() -> None:
        out.parent.mkdir(parents=True, exist_ok=True)
        atomic_write(out, lambda fh: fh.write(json.dumps(data, indent=1, default=float)))

    for part in parts:
        print(f"== {part}", flush=True)
        if part == "paper":
            data["paper"] = part_paper(args.n, args.seed, Path(args.checkpoint) if args.checkpoint else None, args.tol)
        elif part == "lmgc90":
            data["lmgc90"] = part_lmgc90(args.n_lmgc90, args.seed, args.max_steps)
        elif part == "3d":
            data["3d"] = part_3d(args.n_3d, args.seed, args.steps_3d, args.sample, args.repeat)
        else:
            raise SystemExit(f"--parts: unknown part {part!r}")
        data["loadavg_last"] = os.getloadavg()[0]
        save()
        print(json.dumps({k: v for k, v in data[part].items() if k not in ("problems",)}, indent=1, default=float),
              flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
