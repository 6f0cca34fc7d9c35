"""contactopt: contact forces in granular packings.

Static forces on a given contact network (the transfer relaxation of Radjai,
Roux & Moreau, Chaos 9, 544 (1999), and the equivalent convex programs), their
indeterminacy, contact dynamics and molecular dynamics that generate networks,
and the statistics of the force network.
"""

from .assembly import (
    DofMap,
    body_residuals,
    cell_stress,
    delassus,
    dof_map,
    equilibrium_matrix,
    load_vector,
    mass_vector,
    relative_velocity,
)
from .bodies import Cylinder, Wall
from .detect import detect_contacts, detect_pairs
from .errors import ContactoptError, FormatError, NetworkError, OptionError
from .network import ContactNetwork, PeriodicCell
from .static import Mechanism, StaticProblem, StaticResult, Status, solve_static
from .structure import Structure, rattlers, structure

__version__ = "0.1.0"

__all__ = [
    "ContactNetwork",
    "PeriodicCell",
    "Wall",
    "Cylinder",
    "detect_contacts",
    "detect_pairs",
    "equilibrium_matrix",
    "load_vector",
    "mass_vector",
    "delassus",
    "dof_map",
    "DofMap",
    "relative_velocity",
    "body_residuals",
    "cell_stress",
    "structure",
    "Structure",
    "rattlers",
    "solve_static",
    "StaticProblem",
    "StaticResult",
    "Status",
    "Mechanism",
    "ContactoptError",
    "NetworkError",
    "FormatError",
    "OptionError",
]
