"""Rows of measured figures beside the paper's values, and the report files.

A :class:`Row` is one number a figure of the paper shows: the value measured
by contactopt, its uncertainty (bootstrap standard error, or the spread over
records or over the admissible force set), the fit range it was read over, the
paper's value and the acceptance range it is judged against. A row whose
measurement falls outside that range says so (``agrees = False``) with the
measured cause in ``note``; nothing is tuned to make it agree.
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from ..io._files import atomic_write, strict_json

__all__ = ["Row", "Section", "Report", "write_report"]


@dataclass
class Row:
    """One measured figure beside the paper's.

    Attributes
    ----------
    quantity : str
        What is measured, e.g. ``"beta (exponential tail, N > <N>)"``.
    system : str
        Which packing or selection, e.g. ``"CD, 4000 disks"``.
    value : float
        The measured value.
    error : float
        Its uncertainty (NaN if none); ``error_kind`` says which.
    paper : str
        The paper's value as the paper states it (``"~1.4"``), or ``"-"``.
    accept : tuple of float, optional
        The closed range ``[lo, hi]`` the value is judged against (None: not judged).
    fit_range : tuple of float, optional
        The range of ``N/<N>`` (or of the records) the value was read over.
    n : int
        Sample size (contacts, records, ...).
    note : str
        Cause of a mismatch, or how the value was obtained.
    error_kind : str
        ``"bootstrap"``, ``"records"`` (standard error over recorded networks), ``"set"``
        (spread over the admissible force set), ``"counting"`` (binomial) or ``""``.
    """

    quantity: str
    system: str
    value: float
    error: float = math.nan
    paper: str = "-"
    accept: tuple[float, float] | None = None
    fit_range: tuple[float, float] | None = None
    n: int = 0
    note: str = ""
    error_kind: str = ""

    @property
    def agrees(self) -> bool | None:
        """Whether ``value`` lies in ``accept`` (None when not judged or not measured)."""
        if self.accept is None or not math.isfinite(self.value):
            return None
        return bool(self.accept[0] <= self.value <= self.accept[1])

    def as_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["agrees"] = self.agrees
        return d


@dataclass
class Section:
    """The outcome of one figure: its rows, figure files, networks and timings."""

    figure: str
    title: str
    rows: list[Row] = field(default_factory=list)
    figures: list[str] = field(default_factory=list)
    networks: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    tables: dict[str, list[dict[str, Any]]] = field(default_factory=dict)
    seconds: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return {"figure": self.figure, "title": self.title, "rows": [r.as_dict() for r in self.rows],
                "figures": self.figures, "networks": self.networks, "notes": self.notes, "tables": self.tables,
                "seconds": self.seconds}


@dataclass
class Report:
    """All sections of one ``reproduce`` run."""

    size: str
    seed: int
    sizes: dict[str, Any] = field(default_factory=dict)
    sections: list[Section] = field(default_factory=list)
    runs: dict[str, dict[str, Any]] = field(default_factory=dict)
    seconds: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        return {"paper": "Radjai, Roux & Moreau, Chaos 9, 544 (1999), doi:10.1063/1.166428", "size": self.size,
                "sizes": self.sizes, "seed": self.seed, "seconds": self.seconds, "runs": self.runs,
                "sections": [s.as_dict() for s in self.sections]}

    def rows(self) -> list[Row]:
        return [r for s in self.sections for r in s.rows]


def _num(x: float | None, spec: str = ".3g") -> str:
    if x is None or not math.isfinite(x):
        return "-" if x is None or math.isnan(x) else ("inf" if x > 0 else "-inf")
    return format(x, spec)


def _value(r: Row) -> str:
    v = _num(r.value)
    if math.isfinite(r.error):
        v += f" ± {_num(r.error, '.2g')}"
    return v


def _verdict(r: Row) -> str:
    if r.agrees is None:
        return "-"
    lo, hi = r.accept  # type: ignore[misc]
    return f"{'yes' if r.agrees else '**no**'} ([{_num(lo)}, {_num(hi)}])"


def _table(rows: list[dict[str, Any]]) -> list[str]:
    if not rows:
        return []
    keys = list(rows[0])
    out = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
    for row in rows:
        out.append("| " + " | ".join(_num(v) if isinstance(v, float) else str(v) for v in row.values()) + " |")
    return out


def markdown(report: Report) -> str:
    """``report.md``: one table per figure, the paper's value beside each measured one."""
    lines = [f"# Radjai, Roux & Moreau (1999) reproduced by contactopt ({report.size} size, seed {report.seed})", "",
             "Every value below is measured in this run; `±` is its uncertainty (bootstrap standard error of the "
             "fit, or the spread named in the row); `agrees` compares the value with the acceptance range given "
             "beside it. A row that does not agree is reported with its measured cause, not tuned away.", ""]
    for s in report.sections:
        lines += [f"## {s.figure}: {s.title}", "",
                  "| quantity | system | measured | uncertainty | fit range | n | paper | agrees | note |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for r in s.rows:
            fr = "-" if r.fit_range is None else f"{_num(r.fit_range[0])}–{_num(r.fit_range[1])}"
            lines.append(f"| {r.quantity} | {r.system} | {_value(r)} | {r.error_kind or '-'} | {fr} | {r.n} | "
                         f"{r.paper} | {_verdict(r)} | {r.note} |")
        for name, rows in s.tables.items():
            lines += ["", f"**{name}**", ""] + _table(rows)
        if s.notes:
            lines += [""] + [f"* {n}" for n in s.notes]
        if s.figures:
            lines += ["", "Figures: " + ", ".join(f"`{Path(f).name}`" for f in s.figures) + "."]
        lines += ["", f"Analysis time of {s.figure}: {s.seconds:.1f} s (runs made beforehand are in the runs "
                      "table).", ""]
    if report.runs:
        lines += ["## Runs", "",
                  "| run | engine | protocol | options | particles | contacts | status | steps | seconds |",
                  "|---|---|---|---|---|---|---|---|---|"]
        for name, info in report.runs.items():
            opts = ", ".join(f"{k} = {v}" for k, v in (info.get("options") or {}).items()) or "defaults"
            lines.append(f"| {name} | {info.get('engine')} | {info.get('protocol')} | {opts} | "
                         f"{info.get('n_particles')} | {info.get('n_contacts')} | {info.get('status')} | "
                         f"{info.get('steps')} | {_num(info.get('seconds'), '.1f')} |")
        lines.append("")
    lines += [f"Total time, runs included: {report.seconds:.1f} s.", ""]
    return "\n".join(lines)


def write_report(report: Report, out: str | Path) -> tuple[Path, Path]:
    """Write ``report.md`` and ``report.json`` (NaN and inf as null) into ``out``, atomically."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    text = json.dumps(strict_json(report.as_dict()), indent=1, default=float) + "\n"
    j = atomic_write(out / "report.json", lambda fh: fh.write(text))
    m = atomic_write(out / "report.md", lambda fh: fh.write(markdown(report)))
    return m, j
