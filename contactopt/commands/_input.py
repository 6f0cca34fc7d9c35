"""The input arguments shared by the commands that read a network.

``FILE...`` is one or more files or a folder (a DEM export), read by
:func:`contactopt.io.read`; ``--from FORMAT`` forces the format and
``--option KEY=VALUE`` (repeatable) passes reader options, the value parsed
as JSON when it parses (``--option timestep=1000``,
``--option loaded='["top"]'``, ``--option gravity='[0, 0, -9.81]'``).

``--friction`` / ``--no-friction`` (default: as the file says) and
``--detect`` / ``--detect-gap`` are shared by the commands that solve.
"""

from __future__ import annotations

import argparse
import json
from typing import Any

import numpy as np

from ..errors import ContactoptError, FormatError, NetworkError, OptionError
from ..network import ContactNetwork
from ..structure import GAP_TOL

__all__ = ["add_input_arguments", "add_friction_argument", "add_detect_arguments", "parse_options", "read_input",
           "resolve_friction", "describe_friction", "detect", "require_contacts", "require_load"]


def add_input_arguments(p: argparse.ArgumentParser, help: str, optional: bool = False) -> None:
    """Add ``files`` (positional), ``--from`` and ``--option`` to ``p``."""
    from ..io import FORMATS

    readable = ", ".join(sorted(k for k, f in FORMATS.items() if f.reader is not None))
    p.add_argument("files", nargs="*" if optional else "+", metavar="FILE", help=help)
    p.add_argument("--from", dest="format_in", default=None, metavar="FORMAT",
                   help=f"input format, one of {readable} (default: inferred from the files)")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="reader option, value as JSON when it parses (repeatable), e.g. --option mu=0.4")


def add_friction_argument(p: argparse.ArgumentParser) -> None:
    """Add ``--friction`` / ``--no-friction`` (default None: as the network says)."""
    p.add_argument("--friction", action=argparse.BooleanOptionalAction, default=None,
                   help="Coulomb friction with the network's mu, or none; default: as the input says (friction "
                        "when its mu > 0 came from the file, a parameter file or --option mu=)")


def add_detect_arguments(p: argparse.ArgumentParser) -> None:
    """Add ``--detect`` and ``--detect-gap``."""
    p.add_argument("--detect", action="store_true",
                   help="find the contacts from the particle positions (replacing the file's contacts and forces)")
    p.add_argument("--detect-gap", type=float, default=GAP_TOL, metavar="GAP",
                   help=f"with --detect: largest surface gap still a contact, in units of the mean radius "
                        f"(default {GAP_TOL:g})")


def parse_options(items: list[str]) -> dict[str, Any]:
    """``["k=v", ...]`` -> ``{k: json(v) or v}``; ``ignore_columns`` lists become tuples."""
    out: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise OptionError(f"--option: expected KEY=VALUE, got {item!r}")
        try:
            out[key] = json.loads(value)
        except ValueError:
            out[key] = value
    if isinstance(out.get("ignore_columns"), list):
        out["ignore_columns"] = tuple(out["ignore_columns"])
    return out


def read_input(files: list[str], format_in: str | None, options: list[str]) -> ContactNetwork:
    """Read the network the input arguments name; a ContactoptError names the input."""
    from .. import io as cio

    try:
        net = cio.read(files if len(files) > 1 else files[0], format=format_in, **parse_options(options))
    except ContactoptError as exc:
        raise type(exc)(f"{' '.join(files)}: {exc}") from exc
    if not isinstance(net, ContactNetwork):
        raise FormatError(f"{' '.join(files)}: an FCLIB file holds one contact problem, not a contact network; "
                          "read it with contactopt.read_fclib")
    return net


def resolve_friction(network: ContactNetwork, requested: bool | None, options: list[str]
                     ) -> tuple[bool, dict[str, Any]]:
    """The friction a command uses, and the record of why.

    ``requested`` is ``--friction`` (True), ``--no-friction`` (False) or
    neither (None); ``options`` the ``--option`` items (``mu=`` among them
    names the command line as the source of mu).

    Returns
    -------
    friction : bool
        :meth:`ContactNetwork.resolve_friction` of ``requested``.
    record : dict
        ``enabled``, ``requested`` (None: as the file says), ``mu_source``
        (:attr:`ContactNetwork.friction_source`, or None), ``mu_min``,
        ``mu_max`` (None without contacts) and ``reason``, one readable phrase.
    """
    used = network.resolve_friction(requested, "--friction")
    src = network.friction_source
    flag = {None: "as the input says", True: "--friction", False: "--no-friction"}[requested]
    where = src
    if src == "argument":
        where = "the command line (--option mu=)" if "mu" in parse_options(options) else "the network's stored mu"
    if used:
        reason = f"{flag}: mu from {where}"
    elif requested is False:
        reason = flag + (f" (the input's mu from {where} is not used)" if src else "")
    else:
        reason = "the input gives no friction coefficient; --option mu=VALUE gives one"
    mu = network.mu
    record = {"enabled": used, "requested": requested, "mu_source": src,
              "mu_min": float(mu.min()) if mu.size else None, "mu_max": float(mu.max()) if mu.size else None,
              "reason": reason}
    return used, record


def describe_friction(record: dict[str, Any]) -> str:
    """One line of text for a :func:`resolve_friction` record."""
    if not record["enabled"]:
        return f"friction: off ({record['reason']})"
    lo, hi = record["mu_min"], record["mu_max"]
    mu = f"mu = {lo:g}" if lo == hi else f"mu {lo:g} to {hi:g}"
    return f"friction: on, {mu} ({record['reason']})"


def detect(network: ContactNetwork, gap: float) -> ContactNetwork:
    """``network`` with its contacts found from the positions (:func:`contactopt.detect_pairs`).

    ``gap`` is the largest surface gap still listed, in units of the mean
    radius. The file's contacts and forces are dropped; a uniform ``mu`` (and
    its source) is kept for the new contacts.
    """
    from ..detect import detect_pairs

    tol = gap * float(network.radii.mean())
    pairs, shifts = detect_pairs(network.positions, network.radii, network.boundaries, network.cell, tol)
    mu = network.mu
    changes: dict[str, Any] = {"pairs": pairs, "forces": None,
                               "meta": {**network.meta, "contacts": f"detected from the positions (gap <= {tol:.3g})"}}
    if network.cell is not None:
        changes["shifts"] = shifts
    if mu.size and np.all(mu == mu[0]):
        changes["mu"] = float(mu[0])
    return network.replace(**changes)


def require_contacts(network: ContactNetwork) -> None:
    """NetworkError when the network has no contacts: nothing to solve (``--detect`` finds them)."""
    if network.n_contacts == 0:
        hint = network.meta.get("contacts")
        raise NetworkError(
            f"nothing to solve: the network has no contacts{f' ({hint})' if hint else ''}; "
            "find them from the particle positions with --detect (and --detect-gap GAP)"
        )


def require_load(network: ContactNetwork, friction: bool) -> None:
    """NetworkError when the network carries no load: every force would be zero."""
    from ..assembly import load_vector

    if not np.any(load_vector(network, friction)):
        raise NetworkError(
            "nothing to solve: the network carries no load (no particle or wall load, no gravity, no cell "
            "stress), so every contact force is zero; give a load to the reader (--option KEY=VALUE, e.g. gravity=)"
        )
