"""Static contact forces: problem records, the front door, backends, indeterminacy.

See :func:`contactopt.static.solve.solve_static` for the formulations, methods
and the meaning of ``tol``.
"""

from .backbone import Backbone, backbone, particle_subnetwork
from .certify import check_certificate, find_mechanism
from .problem import StaticProblem
from .result import Mechanism, RawSolution, StaticResult, Status
from .solve import FORMULATIONS, METHODS, default_method, solve_static

__all__ = [
    "StaticProblem",
    "StaticResult",
    "RawSolution",
    "Status",
    "Mechanism",
    "solve_static",
    "FORMULATIONS",
    "METHODS",
    "default_method",
    "check_certificate",
    "find_mechanism",
    "backbone",
    "Backbone",
    "particle_subnetwork",
]
