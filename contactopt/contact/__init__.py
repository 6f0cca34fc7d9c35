"""Contact dynamics: the per-step frictional contact problem, its solvers and Moreau--Jean steps (docs/contact.md)."""

from .problem import ERROR_SCALINGS, ContactProblem
from .result import ContactResult
from .solve import METHODS, solve_contact
from .stepping import StepResult, cd_step

__all__ = ["ContactProblem", "ERROR_SCALINGS", "ContactResult", "METHODS", "solve_contact", "StepResult", "cd_step"]
