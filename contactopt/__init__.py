"""contactopt: contact forces in granular packings.

Static forces on a given contact network (the transfer relaxation of Radjai,
Roux & Moreau, Chaos 9, 544 (1999), doi:10.1063/1.166428, and the equivalent
convex programs), their indeterminacy, molecular dynamics that generates
networks, file formats of the DEM codes, and the statistics of the force
network. ``contactopt.plotting`` (matplotlib) is imported on demand only.
"""

from . import library
from .assembly import (
    DofMap,
    body_residuals,
    delassus,
    dof_map,
    equilibrium_matrix,
    load_vector,
    mass_vector,
    relative_velocity,
)
from .bodies import Cylinder, Wall
from .contact import ContactProblem, ContactResult, cd_step, solve_contact
from .detect import detect_contacts, detect_pairs
from .distribution import (
    FitResult,
    ForceSample,
    compare_models,
    fit_exponential_tail,
    fit_mueth,
    fit_power_law,
    fit_two_branch,
    force_sample,
    histogram,
    strong_network,
    two_branch_pressure_share,
    two_branch_unit_mean_beta,
    two_branch_weak_moment,
    weak_strong,
)
from .errors import ContactoptError, FormatError, NetworkError, OptionError, RankGapError
from .frames import local_basis
from .io import nearest_admissible, read, static_imbalance, write
from .io.fclib import read_fclib, write_fclib
from .io.graph import from_networkx, to_networkx
from .network import ContactNetwork, PeriodicCell
from .static import Mechanism, StaticProblem, StaticResult, Status, solve_static
from .static.backbone import Backbone, backbone
from .static.bounds import ForceBounds, force_bounds
from .static.ensemble import Ensemble, sample_forces
from .static.nullspace import SelfStress, self_stress
from .stress import (
    StressState,
    fabric_split,
    pressure_from_mean_force,
    shear_contribution,
    stress_state,
    stress_tensor,
)
from .structure import (
    RankReport,
    Structure,
    coordination,
    force_carrying,
    geometric_contacts,
    numerical_rank,
    rank_report,
    rattlers,
    self_stress_basis,
    structure,
)

__version__ = "0.1.0"

__all__ = [
    "library",
    # model
    "ContactNetwork", "PeriodicCell", "Wall", "Cylinder", "detect_contacts", "detect_pairs", "local_basis",
    # assembly
    "equilibrium_matrix", "load_vector", "mass_vector", "delassus", "dof_map", "DofMap",
    "relative_velocity", "body_residuals",
    # counting
    "structure", "Structure", "numerical_rank", "rank_report", "RankReport", "rattlers", "coordination", "force_carrying",
    "geometric_contacts", "self_stress_basis",
    # static forces
    "solve_contact", "ContactResult", "ContactProblem", "cd_step",
    "solve_static", "StaticProblem", "StaticResult", "Status", "Mechanism", "force_bounds", "ForceBounds",
    "sample_forces", "Ensemble", "self_stress", "SelfStress", "backbone", "Backbone",
    # files
    "read", "write", "read_fclib", "write_fclib", "to_networkx", "from_networkx", "static_imbalance", "nearest_admissible",
    # statistics
    "force_sample", "ForceSample", "histogram", "FitResult", "fit_exponential_tail", "fit_power_law",
    "fit_mueth", "fit_two_branch", "compare_models", "weak_strong", "strong_network",
    "two_branch_unit_mean_beta", "two_branch_weak_moment", "two_branch_pressure_share", "stress_tensor",
    "stress_state", "StressState", "pressure_from_mean_force",
    "shear_contribution", "fabric_split",
    # errors
    "ContactoptError", "NetworkError", "FormatError", "OptionError", "RankGapError",
]
