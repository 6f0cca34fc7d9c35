"""Contact dynamics: the per-step frictional contact problem and its solvers (docs/contact.md)."""

from .problem import ERROR_SCALINGS, ContactProblem
from .result import ContactResult
from .solve import METHODS, solve_contact

__all__ = ["ContactProblem", "ERROR_SCALINGS", "ContactResult", "METHODS", "solve_contact"]
