"""``contactopt sweep CONFIG.toml``: a chain of stages over a grid of parameters and seeds, on Dask.

The config (:mod:`contactopt.sweep`; an example in ``examples/sweep.toml``)
names the stages (``generate``, ``library`` or ``read``, then ``solve``,
``analyse``, ``python``), their fixed parameters, a ``[grid]`` of varied ones
and the seeds. Each task runs as an independent Dask task and writes its
result atomically to ``OUT/tasks/HASH.json``; a rerun runs only the tasks
without a complete result. By default the tasks run on a local cluster of
``--workers`` processes (default: the cores); ``--scheduler ADDRESS`` sends them
to a running Dask scheduler (whose workers see OUT), ``--serial`` runs them in
this process. Progress goes to stderr (a tqdm bar when tqdm is installed, else
a line every few seconds; ``--no-progress`` hides it).

Written into OUT (default ``sweep.out`` of the config, else the config's name
next to it): ``results.csv`` (``results.parquet`` with pyarrow), one row per
task; ``pooled.csv``, ``pooled.npz`` and ``pooled_distribution.png`` with an
``analyse`` stage; ``failures.json``; ``tasks.json`` (every task's parameters
by hash).

``--json`` prints one object: ``folder``, ``n_tasks``, ``n_skipped``
(complete before this run), ``n_run``, ``n_complete``, ``recomputed``
(corrupt results run again: ``hash``, ``seed``, ``params``, ``reason``),
``failures`` (``hash``, ``seed``, ``params``, ``error``), ``files``,
``seconds``, ``scheduler``, ``n_workers``.

Exit status 0 when every task has a complete result, 1 when some failed (they
are listed with their parameters; the others are in the table), 2 on a bad
config or option.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

HELP = "run a chain (generate/read, solve, analyse) over a grid of parameters and seeds on Dask"

__all__ = ["HELP", "add_arguments", "run", "format_summary"]


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", metavar="CONFIG.toml", help="sweep config (see contactopt.sweep, examples/sweep.toml)")
    p.add_argument("--out", metavar="DIR", default=None, help="result folder (default: the config's sweep.out)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="address of a running Dask scheduler (default: a local cluster)")
    where.add_argument("--serial", action="store_true", help="run the tasks one by one in this process")
    p.add_argument("--workers", type=int, default=None, help="local cluster: worker processes (default: the cores)")
    p.add_argument("--no-progress", action="store_true", help="no progress on stderr")
    p.add_argument("--json", action="store_true", help="print one JSON object (keys in the module docs)")


def _params(p: dict[str, Any], seed: int) -> str:
    return ", ".join([f"{k}={v}" for k, v in p.items()] + [f"seed={seed}"])


def format_summary(s: dict[str, Any]) -> str:
    """The text report of :meth:`contactopt.sweep.SweepResult.summary`."""
    where = f" ({s['scheduler']}, {s['n_workers']} worker(s))" if s["n_run"] else ""
    lines = [f"sweep: {s['n_tasks']} tasks, {s['n_skipped']} already complete, {s['n_run']} run{where}, "
             f"{s['n_complete']} complete, "
             f"{len(s['failures'])} failed, {s['seconds']:.1f} s"]
    if s["recomputed"]:
        lines.append(f"recomputed {len(s['recomputed'])} incomplete or corrupt result(s):")
        lines += [f"  {r['hash']} ({_params(r['params'], r['seed'])}): {r['reason']}" for r in s["recomputed"]]
    if s["failures"]:
        lines.append(f"failed tasks ({len(s['failures'])}; details in {s['files']['failures']}):")
        lines += [f"  {f['hash']} ({_params(f['params'], f['seed'])}): {f['error']}" for f in s["failures"]]
    files = s["files"]
    lines.append(f"results: {files['results_csv']}" + (f", {files['results_parquet']}"
                                                       if "results_parquet" in files else ""))
    if "pooled_csv" in files:
        lines.append(", ".join(["pooled: " + files["pooled_csv"], files["pooled_npz"]]
                               + ([files["figure"]] if "figure" in files else [])))
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    from ..sweep import run_sweep

    scheduler = "serial" if args.serial else args.scheduler
    res = run_sweep(args.config, out=args.out, scheduler=scheduler, n_workers=args.workers,
                    progress=not args.no_progress)
    s = res.summary()
    if args.json:
        from ..io._files import encode_json

        json.dump(encode_json(s), sys.stdout, indent=1, allow_nan=False)
        sys.stdout.write("\n")
    else:
        print(format_summary(s))
    return 0 if res.ok else 1
