"""Shared file helpers of the readers and writers: atomic writes, exact JSON.

Atomic writes
-------------
Every writer goes through :func:`atomic_write`: the content is written to a
temporary file in the destination folder, flushed and synced, then moved over
the destination with :func:`os.replace` (atomic on POSIX and Windows). A
crash or an exception while writing leaves the old file untouched and no
partial file behind.

Exact JSON
----------
:func:`to_json` / :func:`from_json` store floats with ``repr`` (exact float64
round trip). JSON has no infinities or NaN: a non-finite float is written as
the object ``{"$float": "inf"}`` (or ``"-inf"``, ``"nan"``) and read back as
the float. numpy arrays become nested lists, numpy scalars Python numbers,
tuples lists.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np

from ..errors import FormatError

__all__ = ["atomic_write", "atomic_path", "to_json", "from_json", "encode_json", "decode_json", "PathLike"]

PathLike = str | os.PathLike[str]

FLOAT_TAG = "$float"


@contextmanager
def atomic_path(path: PathLike, suffix: str = "") -> Iterator[Path]:
    """Yield a temporary path next to ``path``; on success move it over ``path``.

    For writers that only accept a file name (e.g. GraphML via networkx).
    """
    dest = Path(path)
    if not dest.parent.exists():
        raise FormatError(f"{dest}: cannot write, folder {dest.parent} does not exist")
    fd, tmp = tempfile.mkstemp(prefix=f".{dest.name}.", suffix=suffix + ".tmp", dir=dest.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp_path, 0o666 & ~mask)  # mkstemp makes the file private; give it the usual mode
        os.replace(tmp_path, dest)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise


def atomic_write(path: PathLike, write: Callable[[IO[Any]], object], binary: bool = False) -> Path:
    """Write ``path`` atomically: ``write(fh)`` fills a temporary file, which is
    then synced and moved over ``path`` with :func:`os.replace`.

    Parameters
    ----------
    path : str or os.PathLike
        Destination file.
    write : callable
        Called with the open temporary file (text mode, UTF-8, ``\\n`` line
        ends, unless ``binary``).
    binary : bool
        Open the temporary file in binary mode.

    Returns
    -------
    Path
        The destination.
    """
    with atomic_path(path) as tmp:
        if binary:
            with open(tmp, "wb") as fh:
                write(fh)
                fh.flush()
                os.fsync(fh.fileno())
        else:
            with open(tmp, "w", encoding="utf-8", newline="\n") as fh:
                write(fh)
                fh.flush()
                os.fsync(fh.fileno())
    return Path(path)


def encode_json(obj: Any) -> Any:
    """Turn ``obj`` into plain JSON types (see the module docstring)."""
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            if not isinstance(k, str):
                raise FormatError(f"JSON: dictionary key {k!r} is a {type(k).__name__}; keys must be strings")
            out[k] = encode_json(v)
        return out
    if isinstance(obj, (list, tuple)):
        return [encode_json(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return encode_json(obj.tolist())
    if isinstance(obj, np.generic):
        return encode_json(obj.item())
    if isinstance(obj, float) and not math.isfinite(obj):
        return {FLOAT_TAG: repr(obj)}
    if obj is None or isinstance(obj, (bool, int, float, str)):
        return obj
    raise FormatError(f"JSON: cannot store a value of type {type(obj).__name__} ({obj!r}); "
                      "metadata must be made of dicts, lists, strings, numbers, bools and None")


def strict_json(obj: Any) -> Any:
    """A copy of ``obj`` for strict JSON: numpy arrays and scalars to Python, NaN and inf to None.

    For reports read by people and other programs (``contactopt analyse --json``, ``report.json``,
    ``compare.json``), where a non-finite value means "not measured"; :func:`encode_json` is the
    lossless variant for contactopt's own files.
    """
    if isinstance(obj, dict):
        return {str(k): strict_json(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [strict_json(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return strict_json(obj.tolist())
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(float(obj)) else None
    return obj


def decode_json(obj: Any) -> Any:
    """Inverse of :func:`encode_json` (tagged non-finite floats back to floats)."""
    if isinstance(obj, dict):
        if set(obj) == {FLOAT_TAG}:
            return float(obj[FLOAT_TAG])
        return {k: decode_json(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [decode_json(v) for v in obj]
    return obj


def to_json(obj: Any, indent: int | None = None) -> str:
    """Exact JSON text of ``obj`` (strict JSON: no bare Infinity/NaN)."""
    return json.dumps(encode_json(obj), indent=indent, allow_nan=False)


def from_json(text: str, source: str) -> Any:
    """Parse JSON text; a syntax error (e.g. a truncated file) is a FormatError
    naming ``source`` and the line and column."""
    try:
        return decode_json(json.loads(text))
    except json.JSONDecodeError as exc:
        raise FormatError(
            f"{source}: not valid JSON at line {exc.lineno}, column {exc.colno} ({exc.msg}); "
            "the file is truncated or not a JSON file"
        ) from None
