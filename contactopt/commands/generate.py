"""``contactopt generate PROTOCOL --engine md|cd``: build a packing the way the paper did.

Protocols (:mod:`contactopt.md.protocols`, defaults pinned there):
``biaxial`` (2D biaxial compression, Figs. 1-2), ``uniaxial`` (3D cylinder
with a loaded lid, Figs. 3-5), ``shear`` (2D biaxial shear, systems A/B/C,
Figs. 6-7), ``simple_shear`` (Lees--Edwards, Fig. 9) and ``isotropic`` (a periodic
cell compressed to a target pressure, 3D). Progress (steps,
kinetic and elastic energy, wall positions, contacts) goes to stderr every
``--progress`` steps; the final network, with its MD forces and boundary
kinds and loads, is written by :func:`contactopt.io.write` to ``--out``
(format from the suffix; default ``PROTOCOL-md-seedS.npz``). With
``--checkpoint`` the run writes a checkpoint every ``--checkpoint-every``
steps and on Ctrl-C, and ``--resume`` continues it bit for bit (with the same
protocol options). ``--snapshots DIR`` writes the networks recorded during the
shear protocols, and with ``--snapshot-every K`` the network every K steps
(not for ``simple_shear``, whose networks exist only at whole Lees--Edwards
periods), as ``DIR/PROTOCOL-STEP.npz``.

``--engine cd`` runs the same protocol with rigid particles by contact
dynamics (Moreau--Jean; :mod:`contactopt.contact.engine`; not
``simple_shear``): ``--cd-method``, ``--cd-tol`` and ``--cd-max-iter`` set the
step solver, ``--dt`` the step (default ``d sqrt(rho / p) / 100``), and
``--dump-steps DIR`` writes every ``--dump-every``-th step problem as an FCLIB
file, so every step is a benchmark problem (``contactopt solve`` does not read
them; :func:`contactopt.read_fclib` and ``contactopt convert`` do).

``--threads T`` runs the MD pair loop on T threads (bit-identical run to run at
fixed T; :mod:`contactopt.md.kernels`, "Threads").

``--json`` prints one object with the keys ``protocol``, ``engine``, ``seed``, ``threads``,
``status`` (static, max_steps, sheared, interrupted, stopped), ``steps``,
``static_check`` (``ke_ratio``, ``residual``, ``ke_met``, ``force_met``,
``ke_tol``, ``force_tol``, ``z`` and ``warning``: why a state that meets the rule is still no packing, or
null), ``network`` (``n_particles``, ``n_contacts``,
``dim``), ``records`` (number of networks recorded on the way) and ``out``.
Exit status 0 on success, 130 when interrupted, 2 on a bad option.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path
from typing import Any

HELP = "generate a packing by MD or contact dynamics (biaxial, uniaxial, shear, simple_shear, isotropic)"

def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("protocol", choices=["biaxial", "uniaxial", "shear", "simple_shear", "isotropic"])
    p.add_argument("--engine", choices=["md", "cd"], default="md",
                   help="md: soft particles (springs); cd: rigid particles by contact dynamics (default md)")
    p.add_argument("--n", type=int, default=None, help="number of particles (default: the protocol's)")
    p.add_argument("--seed", type=int, default=0, help="seed of the initial state (default 0)")
    p.add_argument("--mu", type=float, default=None, help="particle friction (default: the protocol's)")
    p.add_argument("--system", choices=["A", "B", "C"], default=None, help="shear: the paper's system")
    p.add_argument("--out", default=None, help="output network file (default PROTOCOL-ENGINE-seedS.npz)")
    p.add_argument("--integrator", choices=["verlet", "gear"], default="verlet", help="md: time integrator")
    p.add_argument("--cd-method", default="nsgs", help="cd: step solver (solve_contact method, default nsgs)")
    p.add_argument("--cd-tol", type=float, default=None, help="cd: step tolerance, Siconos error (default 1e-6)")
    p.add_argument("--cd-max-iter", type=int, default=None, help="cd: sweep cap per step (default 5000)")
    p.add_argument("--dt", type=float, default=None, help="cd: time step [s] (default d sqrt(rho/p) / 100)")
    p.add_argument("--dump-steps", default=None, metavar="DIR", help="cd: write step problems as FCLIB files")
    p.add_argument("--dump-every", type=int, default=1, metavar="K", help="cd: with --dump-steps, every K-th step")
    p.add_argument("--kernel", choices=["auto", "numba", "numpy"], default="auto")
    p.add_argument("--threads", type=int, default=None,
                   help="md: threads of the compiled pair loop (default 1, or the checkpoint's on --resume)")
    p.add_argument("--checkpoint", default=None, help="checkpoint file (.npz)")
    p.add_argument("--checkpoint-every", type=int, default=10000, help="steps between checkpoints")
    p.add_argument("--resume", action="store_true", help="continue from --checkpoint")
    p.add_argument("--progress", type=int, default=5000, help="steps between progress lines (0: none)")
    p.add_argument("--snapshots", default=None, metavar="DIR", help="write recorded / periodic networks here")
    p.add_argument("--snapshot-every", type=int, default=0, metavar="K", help="also write the network every K steps")
    p.add_argument("--json", action="store_true", help="print one JSON object (keys in the module docs)")


def _protocol(args: argparse.Namespace) -> Any:
    from ..md.protocols import PROTOCOLS

    proto = PROTOCOLS[args.protocol]()
    changes: dict[str, Any] = {}
    if args.n is not None:
        changes["n"] = args.n
    if args.mu is not None:
        key = {"biaxial": "mu_pp", "uniaxial": "mu", "simple_shear": "mu", "isotropic": "mu"}.get(args.protocol)
        if key is None:
            proto = replace(proto, prepare=replace(proto.prepare, mu_pp=args.mu))
        else:
            changes[key] = args.mu
    if args.system is not None:
        if args.protocol != "shear":
            from ..errors import OptionError

            raise OptionError(f"--system: only for the 'shear' protocol, got protocol {args.protocol!r}")
        changes["system"] = args.system
    return replace(proto, **changes) if changes else proto


def run(args: argparse.Namespace) -> int:
    from .. import io as cio
    from ..errors import OptionError
    from ..md.export import to_network
    from ..md.protocols import generate

    proto = _protocol(args)
    if args.snapshot_every and (args.snapshots is None or args.protocol == "simple_shear"):
        raise OptionError("--snapshot-every: needs --snapshots DIR, and is not available for simple_shear "
                          "(its networks exist only at whole Lees-Edwards periods; they are recorded)")
    snap_dir = Path(args.snapshots) if args.snapshots else None
    if snap_dir is not None:
        snap_dir.mkdir(parents=True, exist_ok=True)

    def write_snapshot(state: Any) -> None:
        assert snap_dir is not None
        cio.write(to_network(state, proto.hold_as_loaded), snap_dir / f"{args.protocol}-{state.step:09d}.npz")

    def show(p: Any) -> None:
        walls = ", ".join(f"{s:.6g}" for s in p.wall_s)
        print(f"[{p.phase}] step {p.step}  t={p.time:.5g} s  E_k={p.kinetic:.4g} J  E_el={p.elastic:.4g} J  "
              f"walls=({walls})  contacts={p.n_contacts}", file=sys.stderr, flush=True)

    if args.engine != "cd" and (args.dump_steps or args.cd_tol is not None or args.cd_max_iter is not None
                               or args.dt is not None):
        raise OptionError("--dump-steps, --cd-tol, --cd-max-iter, --dt: only with --engine cd")
    res = generate(proto, seed=args.seed, engine=args.engine, kernel=args.kernel, threads=args.threads,
                   integrator=args.integrator, cd_method=args.cd_method, cd_tol=args.cd_tol, cd_max_iter=args.cd_max_iter, dt=args.dt,
                   dump_steps=args.dump_steps, dump_every=args.dump_every,
                   checkpoint=args.checkpoint, checkpoint_every=args.checkpoint_every if args.checkpoint else 0,
                   resume=args.resume, callback=show if args.progress else None,
                   progress_every=args.progress, snapshot_every=args.snapshot_every,
                   on_snapshot=write_snapshot if args.snapshot_every else None)
    if snap_dir is not None:
        for net in res.records:
            step = int(net.meta["md_step"] if "md_step" in net.meta else net.meta["cd_step"])
            cio.write(net, snap_dir / f"{args.protocol}-record-{step:09d}.npz")
    out = args.out or f"{args.protocol}-{args.engine}-seed{args.seed}.npz"
    written = cio.write(res.network, out)
    net, chk = res.network, res.check
    summary = {
        "protocol": args.protocol, "engine": args.engine, "seed": args.seed,
        "threads": res.state.threads, "status": res.status,
        "steps": res.state.step,
        "static_check": {"ke_ratio": chk.ke_ratio, "residual": chk.residual, "ke_met": chk.ke_met,
                         "force_met": chk.force_met, "ke_tol": chk.ke_tol, "force_tol": chk.force_tol,
                         "z": chk.z, "warning": chk.warning or None},
        "network": {"n_particles": net.n_particles, "n_contacts": net.n_contacts, "dim": net.dim},
        "records": len(res.records), "out": str(written),
    }
    if args.json:
        print(json.dumps(summary))
    else:
        print(f"{args.protocol} ({args.engine}, seed {args.seed}): {res.status} after {res.state.step} steps")
        print(f"  {chk.describe()}")
        print(f"  {net.n_particles} particles, {net.n_contacts} contacts -> {written}")
        if res.status == "interrupted" and args.checkpoint:
            same = [f"--{k.replace('_', '-')} {v}" for k, v in (("n", args.n), ("seed", args.seed), ("mu", args.mu),
                                                                  ("system", args.system), ("integrator", args.integrator),
                                                                  ("engine", args.engine))
                    if v is not None]
            print(f"  resume with: contactopt generate {args.protocol} {' '.join(same)} "
                  f"--checkpoint {args.checkpoint} --resume")
    return 130 if res.status == "interrupted" else 0
