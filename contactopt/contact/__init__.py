"""Contact dynamics: the per-step frictional contact problem (docs/design.md section 4)."""

from .problem import ERROR_SCALINGS, ContactProblem

__all__ = ["ContactProblem", "ERROR_SCALINGS"]
