"""Number, table and error formatting shared by the commands' text output."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

from ..errors import ContactoptError

__all__ = ["num", "table", "error_line", "USER_ERRORS"]

USER_ERRORS = (ContactoptError, OSError, ImportError)
"""Exceptions that are the input's or the environment's fault: exit status 2."""


def num(v: Any, spec: str = ".4g") -> str:
    """``v`` formatted with ``spec``; ``"n/a"`` for None, NaN or inf; never ``-0``.

    A value that rounds to zero at ``spec``'s precision prints without a sign
    (``-1e-17`` at ``.3f`` is ``0.000``, ``-0.0`` is ``0``).

    Examples
    --------
    >>> num(-0.0), num(-1e-17, ".3f"), num(None), num(-2.5, ".2f")
    ('0', '0.000', 'n/a', '-2.50')
    """
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "n/a"
    s = format(v, spec)
    if s.startswith("-"):
        try:
            if float(s) == 0.0:
                return s[1:]
        except ValueError:
            pass
    return s


def table(headers: Sequence[str], rows: Sequence[Sequence[str]], right: Sequence[bool] | None = None) -> str:
    """A plain-text table whose columns are as wide as their widest cell (nothing is cut).

    ``right[k]`` right-aligns column ``k`` (numbers); default left. Trailing
    blanks are dropped, so a long last column (a note) runs on.

    Examples
    --------
    >>> print(table(["a", "value"], [["long name", "1"], ["b", "22"]], right=[False, True]))
    a         value
    ---------------
    long name     1
    b            22
    """
    right = [False] * len(headers) if right is None else list(right)
    widths = [max([len(h)] + [len(r[k]) for r in rows]) for k, h in enumerate(headers)]

    def line(cells: Sequence[str]) -> str:
        out = [c.rjust(w) if r else c.ljust(w) for c, w, r in zip(cells, widths, right)]
        return " ".join(out).rstrip()

    head = line(headers)
    return "\n".join([head, "-" * len(head)] + [line(r) for r in rows])


def error_line(exc: BaseException) -> str:
    """One line naming the cause of ``exc`` (its message, else its type) and, for a missing module, the fix."""
    text = " ".join(str(exc).split()) or type(exc).__name__
    if isinstance(exc, ModuleNotFoundError) and exc.name:
        text = f"{text}; install it: python -m pip install {exc.name.split('.')[0]}"
    elif isinstance(exc, OSError) and exc.filename is not None and str(exc.filename) not in text:
        text = f"{exc.filename}: {text}"
    return text
