"""Exception types.

Bad input raises a :class:`ValueError` subclass whose message names the
argument or item, what it got, what was expected, and a hint. Not converging,
or a static problem with no solution, is a *result* (a status), never an
exception.
"""

from __future__ import annotations

__all__ = ["ContactoptError", "NetworkError", "FormatError", "OptionError", "RankGapError"]


class ContactoptError(ValueError):
    """Base class of every error contactopt raises on bad input."""


class NetworkError(ContactoptError):
    """A contact network is malformed (bad arrays, pairs, normals, ids...)."""


class FormatError(ContactoptError):
    """A file cannot be read: foreign, truncated, or missing required fields."""


class OptionError(ContactoptError):
    """An unknown method, formulation or option key was given."""


class RankGapError(ContactoptError):
    """The spectrum of H has no clear gap at the rank tolerance and H is too large for a dense SVD
    (:func:`contactopt.structure.rank_report`)."""
