"""Reproduce the figures of Radjai, Roux & Moreau, Chaos 9, 544 (1999).

``reproduce("fig2", size="small", out="reproduce_output")`` (or
``contactopt reproduce fig2``) runs the paper's experiment for the figure
(docs/design.md section 6; protocol defaults pinned in
:mod:`contactopt.md.protocols`), writes the figure in the paper's style, the
raw networks (``networks/*.npz``) and ``report.md`` + ``report.json``, with
every measured number beside the paper's value, its uncertainty and fit range.
Figures sharing a packing share its run (``all`` makes each once). The
engine and force source of each figure are fixed as in the paper
(:mod:`contactopt.reproduce.figures`); sizes are :data:`SIZES`.

Long runs print progress lines, write checkpoints, and stop cleanly on Ctrl-C;
``resume=True`` continues them (:mod:`contactopt.reproduce.runs`).
"""

from __future__ import annotations

import os
import time
import warnings
from collections.abc import Callable, Sequence
from dataclasses import asdict
from pathlib import Path

from ..errors import OptionError
from .figures import ACCEPT, FIGURE_RUNS, FIGURES, Context
from .report import Report, Row, Section, write_report
from .runs import SIZES, Interrupted, Runs, Sizes, check_size

__all__ = ["reproduce", "FIGURES", "SIZES", "ACCEPT", "Report", "Section", "Row", "Sizes", "Interrupted"]


def reproduce(
    figures: str | Sequence[str] = "all",
    size: str | Sizes = "small",
    out: str | Path = "reproduce_output",
    seed: int = 0,
    resume: bool = False,
    log: Callable[[str], None] = print,
    workers: int | None = None,
) -> Report:
    """Run the experiments of some figures of the paper and write their report.

    Parameters
    ----------
    figures : str or sequence of str
        ``"fig1"`` ... ``"fig9"``, ``"eq89"`` (Eqs. 8-9 on every static packing), or ``"all"``.
    size : {"small", "paper"} or Sizes
        System sizes (:data:`SIZES`): ``small`` runs every figure in minutes, ``paper`` the paper's sizes;
        a :class:`Sizes` for others (its report says ``custom``).
    out : path
        Output folder: figures (PNG), ``networks/``, ``checkpoints/``, ``report.md``, ``report.json``.
    seed : int
        Seed of every protocol and random choice.
    resume : bool
        Read back the finished runs in ``out`` and continue the interrupted ones from their checkpoints.
    log : callable
        Receives the progress lines (those of runs made in worker processes go to stderr).
    workers : int, optional
        Runs made at the same time, each in its own process, before the figures are measured
        (default: the machine's cores; 1 makes them in turn in this process). Every run is seeded
        and made the same way in either case.

    Returns
    -------
    Report
        Also written to ``out`` (after every figure, so an interruption keeps the finished ones).
        Warnings raised while a figure is measured (e.g. a fit over too few contacts) are kept in its
        section's ``notes`` instead of being printed.

    Raises
    ------
    OptionError
        Unknown figure or size.
    Interrupted
        Ctrl-C during a run (its checkpoint is written; ``resume=True`` continues).
    """
    names = list(FIGURES) if figures == "all" else ([figures] if isinstance(figures, str) else list(figures))
    unknown = [f for f in names if f not in FIGURES]
    if unknown or not names:
        raise OptionError(f"figure: unknown figure {unknown or names!r}; expected one of {list(FIGURES)} or 'all'")
    sizes = check_size(size)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    runs = Runs(out, seed=seed, resume=resume, log=log)
    ctx = Context(runs, sizes, out, log)
    report = Report(size=size if isinstance(size, str) else "custom", seed=int(seed), sizes=asdict(sizes))
    t_all = time.perf_counter()
    keys = list(dict.fromkeys(k for name in names for k in FIGURE_RUNS[name]))
    if workers is None:
        workers = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    runs.prefetch([ctx.spec(k) for k in keys], min(workers, len(keys)))
    for name in names:
        log(f"{name}: start")
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:  # kept in the report, beside the rows they qualify
            warnings.simplefilter("always")
            sec = FIGURES[name](ctx)
        for w in caught:
            if str(w.message) not in sec.notes:
                sec.notes.append(str(w.message))
        sec.seconds = time.perf_counter() - t0
        report.sections.append(sec)
        report.runs = runs.summary()
        report.seconds = time.perf_counter() - t_all
        write_report(report, out)
        bad = [r for r in sec.rows if r.agrees is False]
        log(f"{name}: done in {sec.seconds:.0f} s, {len(sec.rows)} rows"
            + (f", {len(bad)} outside their acceptance range" if bad else ""))
    return report
