"""The simulations behind the figures: sizes, cached networks, checkpoints and resume.

Each figure asks :class:`Runs` for the packings it needs by a key
(``"biaxial_cd"``, ``"uniaxial_cd_mu0.4"``, ...). A run is made once per
output folder and kept there:

* ``networks/KEY.npz`` — the final network (:func:`contactopt.io.native.write_npz`),
  with ``networks/KEY.json`` (status, steps, seconds, the stopping-rule check)
  written last, so a folder holding both is a finished run;
* ``networks/KEY/record_NNNNNNNN.npz`` — the networks recorded during a shear,
  written as they are recorded;
* ``checkpoints/KEY.npz`` — the protocol's checkpoint, every ``checkpoint_every``
  steps and on Ctrl-C.

With ``resume=True`` a finished run is read back and an unfinished one
continues from its checkpoint (bit for bit: :func:`contactopt.md.protocols.generate`);
without it every run starts anew. Progress lines go to ``log``.
"""

from __future__ import annotations

import json
import multiprocessing
import shutil
import sys
import time
from collections.abc import Callable
from concurrent.futures import ProcessPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..errors import OptionError
from ..io._files import atomic_write
from ..io.native import read_npz, write_npz
from ..md.protocols import Protocol, generate
from ..network import ContactNetwork

__all__ = ["Sizes", "SIZES", "Run", "RunSpec", "Runs", "Interrupted"]


@dataclass(frozen=True)
class Sizes:
    """System sizes of one ``--size``.

    Attributes
    ----------
    biaxial : int
        Disks of Figs. 1-2 (paper: 4000).
    uniaxial : int
        Spheres of Figs. 3-5 (paper: 4000).
    shear : int
        Disks of each shear system A, B, C of Figs. 6-7 (paper: 3000).
    lattice : tuple of int
        ``(nx, ny)`` disks of the Fig. 8 lattice (paper: about 15 000; pinned 150 x 100).
    simple_shear : int
        Disks of the Fig. 9 simple shear (not given in the paper).
    periods : int
        Lees--Edwards periods of the Fig. 9 shear (one recorded network each).
    bounds_sample : int
        Contacts of the Fig. 8 lattice whose force bounds are computed (2 LPs each).
    cd_tol : float or None
        Tolerance of every contact-dynamics step (Siconos error); None: the engine's default
        (:data:`contactopt.md.state.CD_TOL`).
    """

    biaxial: int
    uniaxial: int
    shear: int
    lattice: tuple[int, int]
    simple_shear: int
    periods: int
    bounds_sample: int
    cd_tol: float | None = None


SIZES: dict[str, Sizes] = {
    "small": Sizes(biaxial=500, uniaxial=200, shear=300, lattice=(60, 40), simple_shear=400, periods=4,
                   bounds_sample=100),
    "paper": Sizes(biaxial=4000, uniaxial=4000, shear=3000, lattice=(150, 100), simple_shear=1000, periods=8,
                   bounds_sample=100),
}
"""``small``: every figure in minutes on 2 cores (``reproduce all --size small`` in at most 15 min is the
target, met: docs/reproduce.md); ``paper``: the paper's sizes (hours by contact dynamics;
resumable). Both solve their contact-dynamics steps to the engine's 1e-6: at 1e-4 the stopping rule's
force residual (1e-3 <N> on the worst particle) is out of reach of the step solutions, and the 3D runs
never stop (docs/reproduce.md)."""


@dataclass(frozen=True)
class RunSpec:
    """One run: its key, the protocol, the engine, checkpoint and progress intervals (steps), options.

    ``options`` go to :func:`contactopt.md.protocols.generate` (e.g. ``cd_tol``).
    """

    key: str
    protocol: Protocol
    engine: str
    checkpoint_every: int
    progress_every: int
    options: dict[str, Any] = field(default_factory=dict)


class Interrupted(Exception):
    """A run was stopped by Ctrl-C; its checkpoint is written (``--resume`` continues it)."""


@dataclass
class Run:
    """A finished run: its final network, recorded networks and figures of merit."""

    key: str
    network: ContactNetwork
    records: list[ContactNetwork] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)


class Runs:
    """Make or read back the runs of one output folder.

    Parameters
    ----------
    out : path
        Output folder (``networks/`` and ``checkpoints/`` are made under it).
    seed : int
        Seed of every protocol.
    resume : bool
        Read back finished runs and continue unfinished ones (module docstring).
    log : callable
        Receives one line of progress at a time.
    """

    def __init__(self, out: str | Path, seed: int = 0, resume: bool = False,
                 log: Callable[[str], None] = print) -> None:
        self.out = Path(out)
        self.seed = int(seed)
        self.resume = bool(resume)
        self.log = log
        self._done: dict[str, Run] = {}

    def _paths(self, key: str) -> tuple[Path, Path, Path, Path]:
        nets = self.out / "networks"
        return nets / f"{key}.npz", nets / f"{key}.json", nets / key, self.out / "checkpoints" / f"{key}.npz"

    def _read(self, key: str) -> Run | None:
        net_path, info_path, rec_dir, _ = self._paths(key)
        if not (net_path.is_file() and info_path.is_file()):
            return None
        info = json.loads(info_path.read_text())
        records = [read_npz(p) for p in sorted(rec_dir.glob("record_*.npz"))] if rec_dir.is_dir() else []
        self.log(f"{key}: read back from {net_path} ({info.get('status')}, {info.get('steps')} steps)")
        return Run(key, read_npz(net_path), records, info)

    def get(self, spec: RunSpec) -> Run:
        """The run of ``spec`` (made, read back, or resumed).

        Raises
        ------
        Interrupted
            On Ctrl-C (the checkpoint is written).
        OptionError
            ``resume`` finds a finished run of the key made with other parameters.
        """
        if spec.key in self._done:
            return self._done[spec.key]
        run = self._finished(spec) if self.resume else None
        if run is None:
            run = self._make(spec)
        self._done[spec.key] = run
        return run

    def _finished(self, spec: RunSpec) -> Run | None:
        run = self._read(spec.key)
        if run is not None and (run.info.get("parameters"), run.info.get("options")) != (
                _jsonable(asdict(spec.protocol)), _jsonable(spec.options)):
            raise OptionError(f"resume: the finished run {spec.key} in {self.out} was made with other parameters "
                              f"({run.info.get('parameters')}, {run.info.get('options')}); use another --out, or "
                              "rerun without --resume")
        return run

    def prefetch(self, specs: list[RunSpec], workers: int) -> None:
        """Make the runs of ``specs`` not yet made, ``workers`` at a time in separate processes.

        Each worker writes its run's files (module docstring); they are then read back. With
        ``workers <= 1`` or a single run to make, nothing is done here (:meth:`get` makes them in turn).
        Longest first: contact-dynamics runs before MD ones.

        Raises
        ------
        Interrupted
            On Ctrl-C: every worker writes its checkpoint first.
        """
        todo = []
        for s in specs:
            run = self._finished(s) if self.resume and s.key not in self._done else None
            if run is not None:  # read once, kept for get()
                self._done[s.key] = run
            elif s.key not in self._done:
                todo.append(s)
        if workers <= 1 or len(todo) <= 1:
            return
        todo.sort(key=lambda s: (s.engine != "cd", -getattr(s.protocol, "n", 0)))
        self.log(f"making {len(todo)} runs on {workers} worker processes: {', '.join(s.key for s in todo)}")
        ctx = multiprocessing.get_context("fork" if "fork" in multiprocessing.get_all_start_methods() else None)
        stop = ctx.Event()
        with ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_init_worker,
                                 initargs=(stop,)) as pool:
            futures = [pool.submit(_make_in_worker, self.out, self.seed, self.resume, s) for s in todo]
            try:
                for f in futures:
                    f.result()
            except (KeyboardInterrupt, Interrupted):
                # the workers got the SIGINT too and are writing their checkpoints; a run already queued to a
                # worker cannot be cancelled, so the workers are told not to start it
                stop.set()
                pool.shutdown(wait=True, cancel_futures=True)
                raise Interrupted("interrupted; the checkpoints are written (rerun with --resume to continue)"
                                  ) from None
        for s in todo:
            run = self._read(s.key)
            if run is not None:
                self._done[s.key] = run

    def _make(self, spec: RunSpec) -> Run:
        key, protocol, engine, options = spec.key, spec.protocol, spec.engine, spec.options
        net_path, info_path, rec_dir, ckpt = self._paths(key)
        resume = self.resume and ckpt.is_file()
        if not resume:
            for p in (net_path, info_path):
                p.unlink(missing_ok=True)
            shutil.rmtree(rec_dir, ignore_errors=True)
        rec_dir.mkdir(parents=True, exist_ok=True)
        ckpt.parent.mkdir(parents=True, exist_ok=True)
        name = type(protocol).__name__
        self.log(f"{key}: {'resuming' if resume else 'running'} {name} by {engine} "
                 f"(n = {protocol.n}, seed {self.seed}; checkpoint {ckpt})")
        t0 = time.perf_counter()

        def show(p: Any) -> None:
            ratio = p.kinetic / p.elastic if p.elastic else float("inf")
            self.log(f"{key} [{p.phase}] step {p.step}  contacts {p.n_contacts}  E_k/E_el {ratio:.3g}  "
                     f"{time.perf_counter() - t0:.0f} s")

        def keep(net: ContactNetwork) -> None:
            write_npz(net, rec_dir / f"record_{int(net.meta.get('phase_step', 0)):08d}.npz")

        res = generate(protocol, self.seed, engine=engine, checkpoint=ckpt, checkpoint_every=spec.checkpoint_every,
                       resume=resume, callback=show, progress_every=spec.progress_every, on_record=keep, **options)
        if res.status in ("interrupted", "stopped"):
            raise Interrupted(f"{key}: {res.status} at step {res.state.step}; checkpoint {ckpt} "
                              "(rerun with --resume to continue)")
        seconds = time.perf_counter() - t0
        info = {"key": key, "protocol": name, "engine": engine, "status": res.status, "steps": int(res.state.step),
                "seconds": seconds, "resumed": resume, "n_particles": res.network.n_particles,
                "n_contacts": res.network.n_contacts, "check": res.check.describe(), "warnings": res.warnings,
                "parameters": _jsonable(asdict(protocol)), "options": _jsonable(options)}
        if res.status == "max_steps":
            self.log(f"{key}: the step cap was reached before the stopping rule held: {res.check.describe()}")
        write_npz(res.network, net_path)
        text = json.dumps(info, indent=1, default=float)
        atomic_write(info_path, lambda fh: fh.write(text))
        records = [read_npz(p) for p in sorted(rec_dir.glob("record_*.npz"))]
        self.log(f"{key}: {res.status} after {res.state.step} steps, {res.network.n_contacts} contacts, "
                 f"{seconds:.0f} s")
        return Run(key, res.network, records, info)

    def summary(self) -> dict[str, dict[str, Any]]:
        """The ``info`` of every run used so far, by key."""
        return {k: r.info for k, r in self._done.items()}


def _log_stderr(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


_STOP: Any = None
"""In a worker process: the event by which :meth:`Runs.prefetch` says that no run may start."""
_WORKER_INTERRUPTED = False
"""In a worker process: a run of this worker was interrupted (Ctrl-C), so it starts no other."""


def _init_worker(stop: Any) -> None:
    global _STOP
    _STOP = stop


def _make_in_worker(out: Path, seed: int, resume: bool, spec: RunSpec) -> str:
    """Make one run in a worker process (:meth:`Runs.prefetch`); its files are the result.

    After a Ctrl-C (this worker's run interrupted, or the parent's stop event set) a run queued to the
    worker is not started.
    """
    global _WORKER_INTERRUPTED
    if _WORKER_INTERRUPTED or (_STOP is not None and _STOP.is_set()):
        raise Interrupted(f"{spec.key}: not started (interrupted)")
    try:
        Runs(out, seed=seed, resume=resume, log=_log_stderr).get(spec)
    except (Interrupted, KeyboardInterrupt):  # KeyboardInterrupt: a SIGINT before the run's own handler was set
        _WORKER_INTERRUPTED = True
        raise
    return spec.key


def _jsonable(obj: Any) -> Any:
    """``obj`` as it reads back from JSON (tuples as lists)."""
    return json.loads(json.dumps(obj))


def check_size(size: str | Sizes) -> Sizes:
    """The :class:`Sizes` of ``size`` (a name of :data:`SIZES`, or sizes), or an :class:`OptionError`."""
    if isinstance(size, Sizes):
        return size
    if size not in SIZES:
        raise OptionError(f"size: unknown size {size!r}; expected one of {list(SIZES)}")
    return SIZES[size]
