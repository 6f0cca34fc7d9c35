"""Parameter sweeps: a chain of stages over a grid of parameters and seeds, as independent Dask tasks.

A sweep is a config (a TOML file, or the same structure as a dict) that names a
chain of stages and their parameters, a grid of parameters to vary and a list
of seeds. Every point of the grid times every seed is one **task**: the chain
run once on one parameter set. Tasks are independent; they run on Dask
(``dask.distributed``): by default an in-process :class:`distributed.LocalCluster`
with one single-threaded worker process per core, or any cluster whose
scheduler address is given; ``scheduler="serial"`` runs the same task function
in this process, one task after the other.

Stages
------
The chain starts with one *source* stage that makes a network, followed by any
of the *step* stages, each at most once:

``generate`` (source)
    A packing by one of the paper's protocols (:func:`contactopt.md.protocols.generate`):
    ``protocol`` (a name of :data:`~contactopt.md.protocols.PROTOCOLS`), ``engine``
    (``md`` or ``cd``), any field of the protocol's dataclass (``n``, ``mu_pp``, ...) and
    the options ``integrator``, ``kernel``, ``cd_method``, ``cd_tol``, ``cd_theta``,
    ``cd_max_iter``, ``cd_e_n``, ``dt``. The task's seed is the protocol seed.
``library`` (source)
    A built-in network of :mod:`contactopt.library`: ``network`` (e.g.
    ``"fig8_network"``) and its keyword arguments; the task's seed is its ``seed``
    unless the section sets one.
``read`` (source)
    A file, a list of files or a folder (:func:`contactopt.read`): ``path``
    (relative to the config file), ``format``, and reader options (``mu``, ...).
``solve``
    Static forces, replacing the network's (:func:`contactopt.solve_static`):
    ``formulation``, ``method``, ``friction``, ``tol``, ``max_iter``, ``options``.
``analyse``
    Force-network statistics (:mod:`contactopt.distribution`, :mod:`contactopt.stress`):
    ``xi``, ``exclude_walls``, ``floor``, ``x_min``, ``n_boot``, ``boot_seed``,
    ``volume``, ``friction``; the normalised forces ``N/<N>`` are kept for the pooled
    distributions.
``python``
    A function of the user's: ``function = "package.module:name"`` is called as
    ``name(network, **other_keys)`` and returns a dict of figures (numbers, strings) or None.
    Its module must be importable on the workers.

Config
------
.. code-block:: toml

    [sweep]
    stages = ["library", "solve", "analyse"]
    seeds = 3                 # or a list [0, 1, 2]
    out = "fig8_sweep"        # result folder, relative to this file (--out overrides)
    save_networks = false     # also keep every task's final network (.npz)
    group_by = ["library.removal"]   # pooled distributions per value (default: every grid key)

    [library]                 # fixed parameters of a stage
    network = "fig8_network"
    nx = 20
    ny = 12

    [grid]                    # varied parameters: stage.key = [values]; the grid is their product
    library.removal = [0.05, 0.1, 0.2]
    solve.method = ["clarabel", "transfer"]

An unknown section, stage or key, a grid key of a stage not in the chain, or a
value of the wrong kind is an :class:`~contactopt.errors.OptionError` whose
one-line message names the file and the key.

Results
-------
A task's identity is the SHA-256 of the canonical JSON (sorted keys, no blanks)
of ``{"schema": SCHEMA, "stages": [...], "seed": s, "params": {stage: {key: value}}}``,
its full parameters, defaults not filled in; its first :data:`HASH_LENGTH` hex
digits name its files. A finished task writes ``tasks/HASH.json`` atomically
(:func:`contactopt.io._files.atomic_write`): the task, the figures of each stage, the
sample ``N/<N>``, the time, the worker, and a ``checksum``, the SHA-256 of the
canonical JSON of everything else; with ``save_networks`` the network
``networks/HASH.npz`` is written first and its SHA-256 recorded. A result is
*complete* when the file parses, its checksum, hash and task match, and its
network file (if asked for) has the recorded digest; a rerun runs only the
tasks without a complete result (never run, failed, killed, truncated or
altered) and reports the corrupt ones it recomputes. A task that raises is
reported with its parameters (``failures.json``, and the return value) and
does not stop the others.

The merged outputs are rebuilt from the complete results of the config's tasks
on every run, one row per task (a task is its hash, so no task is held
twice): ``results.csv`` (and ``results.parquet`` when pyarrow is installed) with
the columns ``hash``, ``seed``, the parameters as ``stage.key``, the figures
as ``stage.key`` (a figure of the ``python`` stage whose name is also one of its
parameters gets the suffix ``.result``), then ``seconds`` and ``worker``;
with an ``analyse`` stage also ``pooled.csv`` (per group: tasks, contacts,
beta and alpha of the pooled ``N/<N>`` with bootstrap errors, weak fraction;
tasks whose ``solve`` status is not ``solved``, e.g. infeasible ones whose forces
are a certificate, are counted in ``n_unsolved`` and left out),
``pooled.npz`` (the pooled ``N/<N>`` of each group, ``x_K`` with
``labels``) and the figure ``pooled_distribution.png`` (lin-log, the tail fit of
each group) drawn by :func:`contactopt.plotting.plot_distribution`.

A cluster other than the default local one must see the sweep folder at the
same path (a shared file system) and have contactopt installed: the workers
write the results.
"""

from __future__ import annotations

import csv
import dataclasses
import hashlib
import importlib
import inspect
import io
import itertools
import json
import logging
import math
import os
import socket
import sys
import time
import traceback
import warnings
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

import numpy as np

from .errors import OptionError
from .io._files import atomic_path, atomic_write, encode_json, from_json
from .network import ContactNetwork

__all__ = [
    "SCHEMA",
    "HASH_LENGTH",
    "SOURCES",
    "STEPS",
    "SweepConfig",
    "SweepResult",
    "load_config",
    "task_hash",
    "run_task",
    "load_result",
    "run_sweep",
    "read_table",
]

SCHEMA = 1
"""Version of the task schema; part of every task's hash (a change of what a task means changes it)."""
HASH_LENGTH = 16
"""Hex digits of the task hash in file names (64 bits)."""
SOURCES = ("generate", "library", "read")
"""Stages that make the network; a chain starts with exactly one."""
STEPS = ("solve", "analyse", "python")
"""Stages that work on the network of the stage before."""

_GENERATE_OPTIONS = ("protocol", "engine", "integrator", "kernel", "cd_method", "cd_tol", "cd_theta", "cd_max_iter",
                     "cd_e_n", "dt")
_SOLVE_KEYS = ("formulation", "method", "friction", "tol", "max_iter", "options")
_ANALYSE_KEYS = ("xi", "exclude_walls", "floor", "x_min", "n_boot", "boot_seed", "volume", "friction")
_SWEEP_KEYS = ("stages", "seeds", "out", "save_networks", "group_by", "name")
_TIMING = ("seconds", "worker")
_PROGRESS_EVERY = 2.0


# ------------------------------------------------------------------ config
@dataclass(frozen=True)
class SweepConfig:
    """A validated sweep (module docstring).

    Attributes
    ----------
    stages : tuple of str
        The chain: one of :data:`SOURCES`, then steps of :data:`STEPS`.
    fixed : dict
        Fixed parameters per stage, ``{stage: {key: value}}``.
    grid : dict
        Varied parameters, ``{"stage.key": [values]}``, in config order.
    seeds : tuple of int
    out : Path
        Result folder.
    save_networks : bool
    group_by : tuple of str
        ``stage.key`` names whose values define the pooled groups.
    source : str
        Where the config came from (file name, for messages).
    name : str
    """

    stages: tuple[str, ...]
    fixed: dict[str, dict[str, Any]]
    grid: dict[str, list[Any]]
    seeds: tuple[int, ...]
    out: Path
    save_networks: bool = False
    group_by: tuple[str, ...] = ()
    source: str = "<config>"
    name: str = "sweep"

    def tasks(self) -> list[dict[str, Any]]:
        """Every task of the sweep (grid product times seeds, seeds innermost), without repeats."""
        keys = list(self.grid)
        out: list[dict[str, Any]] = []
        seen: set[str] = set()
        for values in itertools.product(*(self.grid[k] for k in keys)):
            params = {s: dict(self.fixed.get(s, {})) for s in self.stages}
            for k, v in zip(keys, values):
                stage, key = k.split(".", 1)
                params[stage][key] = v
            for seed in self.seeds:
                task = {"schema": SCHEMA, "stages": list(self.stages), "seed": int(seed),
                        "params": json.loads(json.dumps(params))}
                h = task_hash(task)
                if h not in seen:
                    seen.add(h)
                    out.append(task)
        return out


def _err(source: str, key: str, msg: str) -> OptionError:
    return OptionError(f"{source}: {key}: {msg}")


def load_config(path: str | os.PathLike[str] | Mapping[str, Any], out: str | os.PathLike[str] | None = None
                ) -> SweepConfig:
    """Read and check a sweep config (module docstring).

    Parameters
    ----------
    path : str, PathLike or mapping
        A TOML file, or its content as a dict (paths then relative to the
        current folder).
    out : str or PathLike, optional
        Result folder, instead of the config's ``sweep.out`` (default: the
        config file's name without suffix, next to it).

    Returns
    -------
    SweepConfig

    Raises
    ------
    OptionError
        A missing or unreadable file, a TOML syntax error, an unknown
        section, stage or key, or a value of the wrong kind; the message names
        the file and the key.
    """
    if isinstance(path, Mapping):
        data, source, base, stem = dict(path), "<config>", Path.cwd(), "sweep"
    else:
        p = Path(path)
        source, base, stem = str(p), p.resolve().parent, p.stem
        try:
            text = p.read_text(encoding="utf-8")
        except OSError as exc:
            raise OptionError(f"{p}: cannot read the sweep config ({exc.strerror or exc})") from None
        if sys.version_info >= (3, 11):
            import tomllib
        else:  # pragma: no cover
            import tomli as tomllib
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise OptionError(f"{p}: not valid TOML ({exc})") from None
    return _parse(data, source, base, stem, out)


def _parse(data: dict[str, Any], source: str, base: Path, stem: str, out: str | os.PathLike[str] | None
           ) -> SweepConfig:
    sweep = data.get("sweep")
    if not isinstance(sweep, dict):
        raise _err(source, "[sweep]", "missing; it must give at least stages = [...]")
    for k in sweep:
        if k not in _SWEEP_KEYS:
            raise _err(source, f"sweep.{k}", f"unknown key; expected one of {', '.join(_SWEEP_KEYS)}")
    stages = sweep.get("stages")
    if not (isinstance(stages, list) and stages and all(isinstance(s, str) for s in stages)):
        raise _err(source, "sweep.stages", f"expected a non-empty list of stage names, got {stages!r}")
    if stages[0] not in SOURCES:
        raise _err(source, "sweep.stages", f"the chain must start with one of {', '.join(SOURCES)}, got {stages[0]!r}")
    for s in stages[1:]:
        if s not in STEPS:
            what = "a second source stage" if s in SOURCES else "unknown stage"
            raise _err(source, "sweep.stages", f"{what} {s!r}; after the source come steps of {', '.join(STEPS)}")
    if len(set(stages)) != len(stages):
        raise _err(source, "sweep.stages", f"a stage appears twice in {stages}")
    seeds_raw = sweep.get("seeds", [0])
    if isinstance(seeds_raw, int) and not isinstance(seeds_raw, bool) and seeds_raw >= 1:
        seeds: tuple[int, ...] = tuple(range(seeds_raw))
    elif (isinstance(seeds_raw, list) and seeds_raw
          and all(isinstance(s, int) and not isinstance(s, bool) for s in seeds_raw)):
        seeds = tuple(seeds_raw)
    else:
        raise _err(source, "sweep.seeds", f"expected a count >= 1 or a non-empty list of integers, got {seeds_raw!r}")
    save = sweep.get("save_networks", False)
    if not isinstance(save, bool):
        raise _err(source, "sweep.save_networks", f"expected true or false, got {save!r}")
    name = sweep.get("name", stem)
    if not isinstance(name, str):
        raise _err(source, "sweep.name", f"expected a string, got {name!r}")
    if out is not None:
        folder = Path(out)
    else:
        o = sweep.get("out", stem)
        if not isinstance(o, str) or not o:
            raise _err(source, "sweep.out", f"expected a folder name, got {o!r}")
        folder = base / o

    fixed: dict[str, dict[str, Any]] = {}
    grid: dict[str, list[Any]] = {}
    for section, value in data.items():
        if section in ("sweep", "grid"):
            continue
        if section not in SOURCES + STEPS:
            raise _err(source, f"[{section}]", f"unknown section; expected sweep, grid or a stage "
                                               f"({', '.join(SOURCES + STEPS)})")
        if section not in stages:
            raise _err(source, f"[{section}]", f"stage {section!r} is not in sweep.stages {stages}")
        if not isinstance(value, dict):
            raise _err(source, section, "expected a table of parameters")
        fixed[section] = dict(value)
    for key, values in _flatten_grid(data.get("grid", {}), source).items():
        stage = key.split(".", 1)[0]
        if stage not in stages:
            raise _err(source, f"grid.{key}", f"stage {stage!r} is not in sweep.stages {stages}")
        if stage in fixed and key.split(".", 1)[1] in fixed[stage]:
            raise _err(source, f"grid.{key}", f"also fixed in [{stage}]; give it in one place")
        grid[key] = values
    for stage in stages:
        fixed.setdefault(stage, {})
    if "read" in fixed:
        _absolute_paths(fixed["read"], base)
    if "read.path" in grid:
        grid["read.path"] = [_absolute_paths({"path": v}, base)["path"] for v in grid["read.path"]]

    group_raw = sweep.get("group_by", list(grid))
    if not (isinstance(group_raw, list) and all(isinstance(g, str) for g in group_raw)):
        raise _err(source, "sweep.group_by", f"expected a list of grid keys, got {group_raw!r}")
    for g in group_raw:
        if g not in grid:
            raise _err(source, "sweep.group_by", f"{g!r} is not a grid key; grid keys: {', '.join(grid) or 'none'}")
    cfg = SweepConfig(tuple(stages), fixed, grid, seeds, folder, save, tuple(group_raw), source, name)
    for task in cfg.tasks():
        _check_task(task, source, grid)
    return cfg


def _flatten_grid(g: Any, source: str) -> dict[str, list[Any]]:
    if not isinstance(g, dict):
        raise _err(source, "[grid]", "expected a table of stage.key = [values]")
    out: dict[str, list[Any]] = {}
    for k, v in g.items():
        if isinstance(v, dict):  # grid.library.removal = [...] parses as a nested table
            for kk, vv in v.items():
                if isinstance(vv, dict):
                    raise _err(source, f"grid.{k}.{kk}", "expected a list of values, got a table")
                out[f"{k}.{kk}"] = vv
        else:
            out[k] = v
    for k, v in out.items():
        if "." not in k:
            raise _err(source, f"grid.{k}", "expected stage.key (e.g. library.removal)")
        if not (isinstance(v, list) and v):
            raise _err(source, f"grid.{k}", f"expected a non-empty list of values, got {v!r}")
    return out


def _absolute_paths(section: dict[str, Any], base: Path) -> dict[str, Any]:
    p = section.get("path")
    if isinstance(p, str):
        section["path"] = str((base / p).resolve())
    elif isinstance(p, list):
        section["path"] = [str((base / q).resolve()) if isinstance(q, str) else q for q in p]
    return section


def _where(stage: str, key: str, grid: Mapping[str, Any]) -> str:
    return f"grid.{stage}.{key}" if f"{stage}.{key}" in grid else f"{stage}.{key}"


def _check_task(task: dict[str, Any], source: str, grid: Mapping[str, Any]) -> None:
    """Names and kinds of one task's parameters (values are checked by the functions they go to)."""
    from .static.solve import FORMULATIONS, METHODS

    for stage in task["stages"]:
        p = task["params"][stage]

        def bad(key: str, msg: str, stage: str = stage) -> OptionError:
            return _err(source, _where(stage, key, grid), msg)

        if stage == "generate":
            from .md.protocols import ENGINES, PROTOCOLS

            name = p.get("protocol")
            if name not in PROTOCOLS:
                raise bad("protocol", f"expected one of {', '.join(PROTOCOLS)}, got {name!r}")
            if p.get("engine", "md") not in ENGINES:
                raise bad("engine", f"expected one of {', '.join(ENGINES)}, got {p.get('engine')!r}")
            fields = [f.name for f in dataclasses.fields(PROTOCOLS[name])]
            for k in p:
                if k not in fields and k not in _GENERATE_OPTIONS:
                    raise bad(k, f"not a field of protocol {name!r} nor a generate option; fields: "
                                 f"{', '.join(fields)}; options: {', '.join(_GENERATE_OPTIONS)}")
        elif stage == "library":
            fn = _library_function(p.get("network"))
            if fn is None:
                from . import library

                names = [n for n in library.__all__ if callable(getattr(library, n, None))]
                raise bad("network", f"expected a function of contactopt.library ({', '.join(names)}), "
                                     f"got {p.get('network')!r}")
            sig = inspect.signature(fn).parameters
            for k in p:
                if k != "network" and k not in sig:
                    raise bad(k, f"not an argument of {p['network']}; expected one of {', '.join(sig)}")
        elif stage == "read":
            path = p.get("path")
            paths: list[Any] = [path] if isinstance(path, str) else path if isinstance(path, list) and path else [None]
            if not all(isinstance(q, str) for q in paths):
                raise bad("path", f"expected a file or folder name, or a list of them, got {path!r}")
        elif stage == "solve":
            for k in p:
                if k not in _SOLVE_KEYS:
                    raise bad(k, f"unknown key; expected one of {', '.join(_SOLVE_KEYS)}")
            if "formulation" in p and p["formulation"] not in FORMULATIONS:
                raise bad("formulation", f"expected one of {', '.join(FORMULATIONS)}, got {p['formulation']!r}")
            if "method" in p and p["method"] not in METHODS:
                raise bad("method", f"expected one of {', '.join(METHODS)}, got {p['method']!r}")
            if "options" in p and not isinstance(p["options"], dict):
                raise bad("options", f"expected a table of backend settings, got {p['options']!r}")
        elif stage == "analyse":
            for k in p:
                if k not in _ANALYSE_KEYS:
                    raise bad(k, f"unknown key; expected one of {', '.join(_ANALYSE_KEYS)}")
        elif stage == "python":
            fn_name = p.get("function")
            if not (isinstance(fn_name, str) and ":" in fn_name):
                raise bad("function", f"expected 'package.module:name', got {fn_name!r}")


def _library_function(name: Any) -> Callable[..., ContactNetwork] | None:
    from . import library

    if not isinstance(name, str) or name not in library.__all__:
        return None
    fn = getattr(library, name, None)
    return fn if callable(fn) else None


def task_hash(task: Mapping[str, Any]) -> str:
    """First :data:`HASH_LENGTH` hex digits of the SHA-256 of the task's canonical JSON.

    Examples
    --------
    >>> t = {"schema": 1, "stages": ["library"], "seed": 0, "params": {"library": {"network": "fig8_network"}}}
    >>> task_hash(t) == task_hash(dict(reversed(list(t.items()))))
    True
    """
    return hashlib.sha256(_canonical(task).encode()).hexdigest()[:HASH_LENGTH]


def _canonical(obj: Any) -> str:
    return json.dumps(encode_json(obj), sort_keys=True, separators=(",", ":"), allow_nan=False)


def _file_digest(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


# ------------------------------------------------------------------ stages
def _stage_generate(p: dict[str, Any], seed: int) -> tuple[ContactNetwork, dict[str, Any]]:
    from .md.protocols import PROTOCOLS, generate

    cls = PROTOCOLS[p["protocol"]]
    defaults = {f.name: f.default for f in dataclasses.fields(cls)}
    fields = {k: (tuple(v) if isinstance(defaults.get(k), tuple) and isinstance(v, list) else v)
              for k, v in p.items() if k not in _GENERATE_OPTIONS}
    options = {k: v for k, v in p.items() if k in _GENERATE_OPTIONS and k != "protocol"}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = generate(cls(**fields), seed=seed, record=False, **options)
    chk = res.check
    return res.network, {
        "status": res.status, "steps": int(res.state.step), "n_particles": res.network.n_particles,
        "n_contacts": res.network.n_contacts, "ke_ratio": chk.ke_ratio, "residual": chk.residual,
        "z": chk.z, "warnings": _joined(caught),
    }


def _stage_library(p: dict[str, Any], seed: int) -> tuple[ContactNetwork, dict[str, Any]]:
    fn = _library_function(p["network"])
    assert fn is not None
    kwargs = {k: v for k, v in p.items() if k != "network"}
    if "seed" in inspect.signature(fn).parameters:
        kwargs.setdefault("seed", seed)
    net = fn(**kwargs)
    return net, {"n_particles": net.n_particles, "n_contacts": net.n_contacts}


def _stage_read(p: dict[str, Any], seed: int) -> tuple[ContactNetwork, dict[str, Any]]:
    from .io import read

    opts = {k: v for k, v in p.items() if k not in ("path", "format")}
    net = read(p["path"], format=p.get("format"), **opts)
    if not isinstance(net, ContactNetwork):
        raise OptionError(f"read.path: {p['path']} holds a contact problem (FCLIB), not a network")
    return net, {"n_particles": net.n_particles, "n_contacts": net.n_contacts}


def _stage_solve(net: ContactNetwork, p: dict[str, Any]) -> tuple[ContactNetwork, dict[str, Any]]:
    from .static.solve import solve_static

    res = solve_static(net, **p)
    s = res.summary()
    fig = {"status": s["status"], "method_used": s["method"], "formulation_used": s["formulation"],
           "friction_used": bool(s["friction"]), "iterations": s["iterations"],
           "equilibrium_residual": s["equilibrium_residual"], "cone_violation": s["cone_violation"],
           "complementarity_gap": s["complementarity_gap"], "mean_normal_force": s["mean_normal_force"],
           "build_time": s["build_time"], "solve_time": s["solve_time"]}
    return res.network(), fig


def _stage_analyse(net: ContactNetwork, p: dict[str, Any]) -> tuple[dict[str, Any], np.ndarray]:
    from .distribution import X_MIN, fit_exponential_tail, fit_power_law, force_sample, weak_strong
    from .stress import stress_state
    from .structure import FORCE_FLOOR, coordination, force_carrying, geometric_contacts

    floor = p.get("floor", FORCE_FLOOR)
    n_boot, boot_seed = p.get("n_boot", 200), p.get("boot_seed", 0)
    fr = net.resolve_friction(p.get("friction"), "analyse")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        smp = force_sample(net, exclude_walls=p.get("exclude_walls", False), floor=floor)
        tail = fit_exponential_tail(smp, n_boot=n_boot, seed=boot_seed)
        weak = fit_power_law(smp, x_min=p.get("x_min", X_MIN), n_boot=n_boot, seed=boot_seed)
        ws = weak_strong(smp, p.get("xi", 1.0), alpha=weak.params.get("alpha"), beta=tail.params.get("beta"))
        st = stress_state(net, volume=p.get("volume", "auto"))
        z_fc = coordination(net, force_carrying(net, floor=floor), friction=fr)
        z_geo = coordination(net, geometric_contacts(net), friction=fr)
    fig = {
        "n_contacts": net.n_contacts, "n_used": smp.n, "mean_force": smp.mean_force, "force_unit": net.force_unit,
        "beta": tail.params.get("beta", math.nan), "beta_err": tail.stderr.get("beta", math.nan),
        "beta_n": tail.n_used, "alpha": weak.params.get("alpha", math.nan),
        "alpha_err": weak.stderr.get("alpha", math.nan), "weak_fraction": ws.weak_fraction,
        "weak_pressure_share": ws.pressure_share, "z": z_fc["z"], "z_nonrattler": z_fc["z_nonrattler"],
        "z_geometric": z_geo["z"], "n_rattlers": z_fc["n_rattlers"], "p": st.p, "q": st.q, "q_over_p": st.q_over_p,
        "stress_unit": net.stress_unit, "warnings": _joined(caught),
    }
    return fig, smp.x


def _stage_python(net: ContactNetwork, p: dict[str, Any]) -> dict[str, Any]:
    mod_name, _, attr = p["function"].partition(":")
    fn = getattr(importlib.import_module(mod_name), attr)
    out = fn(net, **{k: v for k, v in p.items() if k != "function"})
    if out is None:
        return {}
    if not isinstance(out, Mapping):
        raise OptionError(f"python.function: {p['function']} returned a {type(out).__name__}; expected a dict "
                          "of figures or None")
    return dict(out)


def _joined(caught: Sequence[warnings.WarningMessage]) -> str:
    seen: list[str] = []
    for w in caught:
        s = str(w.message)
        if s not in seen:
            seen.append(s)
    return "; ".join(seen)


def _run_chain(task: dict[str, Any]) -> tuple[ContactNetwork, dict[str, dict[str, Any]], np.ndarray | None]:
    seed = int(task["seed"])
    params = task["params"]
    src = task["stages"][0]
    make = {"generate": _stage_generate, "library": _stage_library, "read": _stage_read}[src]
    net, fig = make(dict(params[src]), seed)
    figures = {src: fig}
    x = None
    for stage in task["stages"][1:]:
        p = dict(params[stage])
        if stage == "solve":
            net, figures[stage] = _stage_solve(net, p)
        elif stage == "analyse":
            figures[stage], x = _stage_analyse(net, p)
        else:
            figures[stage] = _stage_python(net, p)
    return net, figures, x


# ------------------------------------------------------------- one task
def _result_path(folder: Path, h: str) -> Path:
    return folder / "tasks" / f"{h}.json"


def _network_path(folder: Path, h: str) -> Path:
    return folder / "networks" / f"{h}.npz"


def run_task(task: dict[str, Any], folder: str | os.PathLike[str], save_network: bool = False) -> dict[str, Any]:
    """Run one task's chain and write its result atomically under ``folder``.

    The function Dask runs on a worker (and ``scheduler="serial"`` in-process).

    Parameters
    ----------
    task : dict
        ``{"schema", "stages", "seed", "params"}`` (:meth:`SweepConfig.tasks`).
    folder : str or PathLike
        Sweep folder; the result goes to ``tasks/HASH.json`` (module docstring).
    save_network : bool
        Also write the final network to ``networks/HASH.npz`` (before the result,
        whose checksum covers the network's digest).

    Returns
    -------
    dict
        ``hash``, ``ok``, ``seconds``, and for a failure ``error`` (type and
        message) and ``traceback``. An exception in the chain is a failure, not
        an exception of this function.
    """
    root = Path(folder)
    h = task_hash(task)
    t0 = time.perf_counter()
    try:
        net, figures, x = _run_chain(task)
        network = None
        if save_network:
            from .io import write

            npz = _network_path(root, h)
            npz.parent.mkdir(parents=True, exist_ok=True)
            write(net, npz)
            network = {"file": f"networks/{h}.npz", "sha256": _file_digest(npz)}
        seconds = time.perf_counter() - t0
        payload = {
            "schema": SCHEMA, "hash": h, "task": task, "figures": figures,
            "x": None if x is None else np.asarray(x, dtype=float).tolist(), "network": network,
            "seconds": seconds, "worker": f"{socket.gethostname()}:{os.getpid()}",
            "finished": datetime.now(timezone.utc).isoformat(timespec="seconds"),
        }
        payload["checksum"] = hashlib.sha256(_canonical(payload).encode()).hexdigest()
        dest = _result_path(root, h)
        dest.parent.mkdir(parents=True, exist_ok=True)
        text = json.dumps(encode_json(payload), sort_keys=True, allow_nan=False)
        atomic_write(dest, lambda fh: fh.write(text))
        return {"hash": h, "ok": True, "seconds": seconds}
    except Exception as exc:
        return {"hash": h, "ok": False, "seconds": time.perf_counter() - t0,
                "error": f"{type(exc).__name__}: {exc}", "traceback": traceback.format_exc()}


def load_result(folder: str | os.PathLike[str], task: dict[str, Any], need_network: bool = False
                ) -> tuple[dict[str, Any] | None, str]:
    """The complete result of ``task`` under ``folder``, or None and why not.

    Returns
    -------
    result : dict or None
        The decoded result file (module docstring), None when incomplete.
    reason : str
        ``"complete"``, ``"missing"``, or what is wrong with the file
        (truncated, checksum, another task's, network file missing or altered).
    """
    root = Path(folder)
    h = task_hash(task)
    path = _result_path(root, h)
    if not path.exists():
        return None, "missing"
    try:
        data = from_json(path.read_text(encoding="utf-8"), str(path))
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        return None, f"unreadable ({exc})"
    if not isinstance(data, dict) or "checksum" not in data:
        return None, "no checksum (not a complete result)"
    body = {k: v for k, v in data.items() if k != "checksum"}
    if hashlib.sha256(_canonical(body).encode()).hexdigest() != data["checksum"]:
        return None, "checksum mismatch (file altered or partly written)"
    if data.get("schema") != SCHEMA or data.get("hash") != h or _canonical(data.get("task")) != _canonical(task):
        return None, "holds another task or schema"
    if need_network:
        net = data.get("network")
        npz = _network_path(root, h)
        if not net or not npz.exists():
            return None, "network file missing"
        if _file_digest(npz) != net["sha256"]:
            return None, "network file altered"
    return data, "complete"


# ------------------------------------------------------------------ the sweep
@dataclass
class SweepResult:
    """Outcome of :func:`run_sweep`.

    Attributes
    ----------
    folder : Path
    n_tasks : int
        Tasks of the sweep.
    n_skipped : int
        Tasks with a complete result before this run (not run again).
    n_run : int
        Tasks run now.
    recomputed : list of dict
        Tasks whose result file was corrupt or incomplete: ``hash``, ``params``, ``reason``.
    failures : list of dict
        Tasks that raised or whose worker died: ``hash``, ``seed``, ``params`` (``stage.key``
        values of the grid), ``error``, ``traceback``.
    rows : list of dict
        The merged table (one row per complete task, in task order).
    files : dict
        Paths written: ``results_csv``, ``results_parquet``, ``pooled_csv``, ``pooled_npz``,
        ``figure``, ``failures``.
    seconds : float
        Wall time of the run.
    scheduler : str
        ``"serial"``, ``"local"`` (a LocalCluster of ``n_workers``) or the address used.
    n_workers : int
    """

    folder: Path
    n_tasks: int
    n_skipped: int
    n_run: int
    recomputed: list[dict[str, Any]]
    failures: list[dict[str, Any]]
    rows: list[dict[str, Any]]
    files: dict[str, Any]
    seconds: float
    scheduler: str
    n_workers: int = 1

    @property
    def ok(self) -> bool:
        """Every task has a complete result."""
        return not self.failures and len(self.rows) == self.n_tasks

    def summary(self) -> dict[str, Any]:
        """A JSON-serialisable summary (no rows, no tracebacks)."""
        return {
            "folder": str(self.folder), "n_tasks": self.n_tasks, "n_skipped": self.n_skipped, "n_run": self.n_run,
            "n_complete": len(self.rows), "recomputed": self.recomputed,
            "failures": [{k: v for k, v in f.items() if k != "traceback"} for f in self.failures],
            "files": {k: str(v) for k, v in self.files.items()},
            "seconds": self.seconds, "scheduler": self.scheduler, "n_workers": self.n_workers,
        }


class _Progress:
    """tqdm bar when tqdm is installed, else a line on stderr every few seconds and at the end."""

    def __init__(self, total: int, enabled: bool) -> None:
        self.total, self.done, self.failed = total, 0, 0
        self.enabled = enabled and total > 0
        self.t0 = self.last = time.monotonic()
        self.bar: Any = None
        if self.enabled:
            try:
                from tqdm import tqdm
            except ImportError:
                pass
            else:
                self.bar = tqdm(total=total, unit="task", desc="sweep", file=sys.stderr)

    def update(self, ok: bool) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        if not self.enabled:
            return
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(failed=self.failed)
            return
        now = time.monotonic()
        if now - self.last >= _PROGRESS_EVERY or self.done == self.total:
            self.last = now
            print(f"sweep: {self.done}/{self.total} tasks done, {self.failed} failed, {now - self.t0:.1f} s",
                  file=sys.stderr, flush=True)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _grid_params(task: dict[str, Any], grid: Mapping[str, Any]) -> dict[str, Any]:
    out = {}
    for k in grid:
        stage, key = k.split(".", 1)
        out[k] = task["params"][stage][key]
    return out


def run_sweep(
    config: SweepConfig | str | os.PathLike[str] | Mapping[str, Any],
    out: str | os.PathLike[str] | None = None,
    scheduler: Any = None,
    n_workers: int | None = None,
    progress: bool = False,
) -> SweepResult:
    """Run every task of a sweep that has no complete result, then merge all results.

    Parameters
    ----------
    config : SweepConfig, path of a TOML file, or dict
        The sweep (:func:`load_config`).
    out : str or PathLike, optional
        Result folder (default: the config's).
    scheduler : None, "serial", str or distributed.Client
        None: a :class:`distributed.LocalCluster` started for this run and
        closed after it, ``n_workers`` processes of one thread; ``"serial"``: the
        tasks one after another in this process; an address such as
        ``"tcp://host:8786"``: that cluster's scheduler; a Client: its cluster
        (left open).
    n_workers : int, optional
        Workers of the local cluster (default ``os.cpu_count()``).
    progress : bool
        Show the progress over tasks on stderr (module :class:`_Progress`).

    Returns
    -------
    SweepResult

    Raises
    ------
    OptionError
        A bad config (:func:`load_config`), or ``n_workers < 1``.

    Examples
    --------
    >>> import tempfile
    >>> cfg = {"sweep": {"stages": ["library", "solve", "analyse"], "seeds": 2},
    ...        "library": {"network": "fig8_network", "nx": 6, "ny": 5},
    ...        "analyse": {"n_boot": 0}, "grid": {"library": {"removal": [0.0, 0.1]}}}
    >>> with tempfile.TemporaryDirectory() as d:
    ...     res = run_sweep(cfg, out=d, scheduler="serial")
    ...     again = run_sweep(cfg, out=d, scheduler="serial")
    >>> res.n_tasks, res.n_run, len(res.rows), again.n_run, again.n_skipped
    (4, 4, 4, 0, 4)
    """
    cfg = config if isinstance(config, SweepConfig) else load_config(config, out)
    folder = Path(out) if out is not None else cfg.out
    if n_workers is not None and n_workers < 1:
        raise OptionError(f"n_workers: must be >= 1, got {n_workers}")
    t0 = time.perf_counter()
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "tasks").mkdir(exist_ok=True)
    tasks = cfg.tasks()
    _write_json(folder / "tasks.json", {"name": cfg.name, "source": cfg.source, "schema": SCHEMA,
                                         "tasks": {task_hash(t): t for t in tasks}})
    todo, recomputed = [], []
    for t in tasks:
        res, reason = load_result(folder, t, cfg.save_networks)
        if res is None:
            todo.append(t)
            if reason != "missing":
                recomputed.append({"hash": task_hash(t), "seed": t["seed"], "params": _grid_params(t, cfg.grid),
                                   "reason": reason})
    records, label, workers = _execute(todo, folder, cfg.save_networks, scheduler, n_workers, progress)
    by_hash = {task_hash(t): t for t in todo}
    failures = []
    for rec in records:
        if not rec["ok"]:
            t = by_hash[rec["hash"]]
            failures.append({"hash": rec["hash"], "seed": t["seed"], "params": _grid_params(t, cfg.grid),
                             "error": rec["error"], "traceback": rec.get("traceback", "")})
    order = {task_hash(t): k for k, t in enumerate(todo)}
    failures.sort(key=lambda f: order[f["hash"]])
    files: dict[str, Any] = {"failures": _write_json(folder / "failures.json", failures)}
    results = []
    for t in tasks:
        res, _ = load_result(folder, t, cfg.save_networks)
        if res is not None:
            results.append(res)
    rows = _rows(results)
    files["results_csv"] = _write_csv(folder / "results.csv", rows)
    pq = _write_parquet(folder / "results.parquet", rows)
    if pq is not None:
        files["results_parquet"] = pq
    if "analyse" in cfg.stages and results:
        files.update(_pool(folder, cfg, results))
    return SweepResult(folder, len(tasks), len(tasks) - len(todo), len(todo), recomputed, failures, rows, files,
                       time.perf_counter() - t0, label, workers)


def _execute(todo: list[dict[str, Any]], folder: Path, save: bool, scheduler: Any, n_workers: int | None,
             progress: bool) -> tuple[list[dict[str, Any]], str, int]:
    bar = _Progress(len(todo), progress)
    records: list[dict[str, Any]] = []
    try:
        if scheduler == "serial":
            for t in todo:
                rec = run_task(t, folder, save)
                records.append(rec)
                bar.update(rec["ok"])
            return records, "serial", 1
        if not todo:
            return records, "local" if scheduler is None else str(scheduler), 0
        try:
            from distributed import Client, LocalCluster, as_completed
        except ImportError as exc:
            raise OptionError("scheduler: a Dask cluster needs the 'distributed' package (pip install "
                              "'dask[distributed]'); scheduler='serial' (--serial) runs without it") from exc

        cluster = client = None
        own = True
        if scheduler is None:
            workers = n_workers or os.cpu_count() or 1
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                                   silence_logs=logging.CRITICAL)  # failures are reported by the sweep
            client = Client(cluster)
            label = "local"
        elif isinstance(scheduler, Client):
            client, own, label = scheduler, False, str(scheduler.scheduler_info().get("address", "client"))
        elif isinstance(scheduler, str):
            client, label = Client(scheduler), scheduler
        else:
            raise OptionError(f"scheduler: expected None, 'serial', a scheduler address or a distributed.Client, "
                              f"got {scheduler!r}")
        try:
            workers = len(client.scheduler_info().get("workers", {})) if scheduler is not None else workers
            futures = {client.submit(run_task, t, str(folder), save, key=f"contactopt-sweep-{task_hash(t)}",
                                     pure=False): task_hash(t) for t in todo}
            for fut in as_completed(list(futures)):
                h = futures[fut]
                try:
                    rec = fut.result()
                except Exception as exc:  # the worker died (KilledWorker), or the task could not be run
                    rec = {"hash": h, "ok": False, "error": f"{type(exc).__name__}: {exc}",
                           "traceback": "".join(traceback.format_exception_only(type(exc), exc))}
                fut.release()
                records.append(rec)
                bar.update(rec["ok"])
        finally:
            if own:
                client.close()
                if cluster is not None:
                    cluster.close()
        return records, label, workers
    finally:
        bar.close()


# ------------------------------------------------------------------ merging
def _scalar(v: Any) -> Any:
    if isinstance(v, (dict, list)):
        return json.dumps(v, sort_keys=True)
    if isinstance(v, np.generic):
        return v.item()
    return v


def _rows(results: list[dict[str, Any]]) -> list[dict[str, Any]]:
    rows = []
    for res in results:
        task = res["task"]
        row: dict[str, Any] = {"hash": res["hash"], "seed": task["seed"]}
        for stage in task["stages"]:
            for k, v in sorted(task["params"][stage].items()):
                row[f"{stage}.{k}"] = _scalar(v)
        for stage in task["stages"]:
            for k, v in res["figures"].get(stage, {}).items():
                col = f"{stage}.{k}"
                row[f"{col}.result" if col in row else col] = _scalar(v)
        row["seconds"] = res["seconds"]
        row["worker"] = res["worker"]
        rows.append(row)
    return rows


def _columns(rows: list[dict[str, Any]]) -> list[str]:
    cols: dict[str, None] = {}
    for r in rows:
        for k in r:
            if k not in _TIMING:
                cols[k] = None
    return list(cols) + [k for k in _TIMING if any(k in r for r in rows)]


def _csv_cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    return str(v)


def _write_csv(path: Path, rows: list[dict[str, Any]]) -> Path:
    cols = _columns(rows)
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in rows:
        w.writerow([_csv_cell(r.get(c)) for c in cols])
    return atomic_write(path, lambda fh: fh.write(buf.getvalue()))


def _write_parquet(path: Path, rows: list[dict[str, Any]]) -> Path | None:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    cols = _columns(rows)
    data: dict[str, list[Any]] = {}
    for c in cols:
        vals = [r.get(c) for r in rows]
        kinds = {type(v) for v in vals if v is not None}
        if len(kinds) > 1 and not kinds <= {int, float}:
            vals = [None if v is None else _csv_cell(v) for v in vals]  # one type per column
        elif kinds == {int, float}:
            vals = [None if v is None else float(v) for v in vals]
        data[c] = vals
    table = pa.table(data)
    with atomic_path(path, ".parquet") as tmp:
        pq.write_table(table, tmp)
    return path


def _write_json(path: Path, obj: Any) -> Path:
    text = json.dumps(encode_json(obj), indent=1, sort_keys=True, allow_nan=False)
    return atomic_write(path, lambda fh: fh.write(text + "\n"))


def _label(values: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v}" for k, v in values.items()) or "all tasks"


def _pool(folder: Path, cfg: SweepConfig, results: list[dict[str, Any]]) -> dict[str, Any]:
    """Pooled N/<N> per group: table, arrays and figures (module docstring)."""
    from .distribution import fit_exponential_tail, fit_power_law, weak_strong

    groups: dict[str, dict[str, Any]] = {}
    for res in results:
        if res.get("x") is None:
            continue
        key = {g: _grid_params(res["task"], {g: None})[g] for g in cfg.group_by}
        label = _label(key)
        grp = groups.setdefault(label, {"params": key, "x": [], "n_tasks": 0, "n_unsolved": 0,
                                        "analyse": res["task"]["params"]["analyse"]})
        if res["figures"].get("solve", {}).get("status", "solved") != "solved":
            grp["n_unsolved"] += 1  # e.g. infeasible: its forces are a certificate, not a force network
            continue
        grp["x"].append(np.asarray(res["x"], dtype=float))
        grp["n_tasks"] += 1
    rows, arrays, fits, samples = [], {}, {}, {}
    for k, (label, grp) in enumerate(groups.items()):
        if not grp["x"]:
            rows.append({"group": label, **{k2: _scalar(v) for k2, v in grp["params"].items()}, "n_tasks": 0,
                         "n_unsolved": grp["n_unsolved"], "n_contacts": 0, "array": ""})
            continue
        x = np.concatenate(grp["x"])
        n_boot, seed = grp["analyse"].get("n_boot", 200), grp["analyse"].get("boot_seed", 0)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            tail = fit_exponential_tail(x, n_boot=n_boot, seed=seed)
            weak = fit_power_law(x, n_boot=n_boot, seed=seed)
            ws = weak_strong(x, grp["analyse"].get("xi", 1.0))
        rows.append({"group": label, **{k2: _scalar(v) for k2, v in grp["params"].items()},
                     "n_tasks": grp["n_tasks"], "n_unsolved": grp["n_unsolved"], "n_contacts": int(x.size),
                     "beta": tail.params.get("beta", math.nan),
                     "beta_err": tail.stderr.get("beta", math.nan), "alpha": weak.params.get("alpha", math.nan),
                     "alpha_err": weak.stderr.get("alpha", math.nan), "weak_fraction": ws.weak_fraction,
                     "weak_pressure_share": ws.pressure_share, "array": f"x_{k}", "warnings": _joined(caught)})
        arrays[f"x_{k}"] = x
        samples[label] = x
        fits[label] = [f for f in (tail,) if f.defined]
    out: dict[str, Any] = {"pooled_csv": _write_csv(folder / "pooled.csv", rows)}
    arrays["labels"] = np.array(list(groups), dtype=str)
    atomic_write(folder / "pooled.npz", lambda fh: np.savez(fh, **arrays), binary=True)  # type: ignore[arg-type]
    out["pooled_npz"] = folder / "pooled.npz"
    if samples:
        from . import plotting as cp

        ax = cp.plot_distribution(samples, scale="linlog", fits=fits, title=f"{cfg.name}: pooled P(N/⟨N⟩)")
        out["figure"] = cp.save_figure(ax, folder / "pooled_distribution.png")
    return out


def read_table(path: str | os.PathLike[str]) -> list[dict[str, str]]:
    """Rows of a CSV written by a sweep (``results.csv``, ``pooled.csv``), values as strings."""
    with open(path, newline="", encoding="utf-8") as fh:
        return list(csv.DictReader(fh))

