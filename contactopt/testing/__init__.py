"""Cases and assertions for testing static force solvers, contactopt's and anyone's.

``import contactopt.testing`` (explicit, as ``numpy.testing``) gives:

* :mod:`contactopt.testing.cases`: a registry of hyperstatic, isostatic and
  degenerate contact networks (infeasible loads, one-sided supports,
  rattlers, a hole in the load path, lattices; 2D and 3D; frictionless and
  Coulomb), each with its hand-derived counts ``h``, ``k``, rattlers,
  feasibility and, where known in closed form, per-contact force bounds;
  ``cases.parametrize(...)`` turns a selection into a
  ``pytest.mark.parametrize``.
* :func:`assert_admissible`: equilibrium and cones, with a report of the
  worst bodies and contacts.
* :func:`assert_same_force_set`: two answers differ only by a self-stress.
* :func:`assert_counts`: h, k and rattlers of :func:`contactopt.structure`.
* ``contactopt_pytest``: the pytest plugin (fixtures
  ``contactopt_case``, ``assert_admissible``, ``assert_same_force_set``,
  ``assert_counts``; marker ``contactopt_cases``), loaded by pytest
  automatically once contactopt is installed (docs/testing.md).

Examples
--------
>>> from contactopt.testing import assert_admissible, cases
>>> case = cases.get("disk_in_corner-frictionless")
>>> lo, hi = case.expected_bounds()
>>> assert_admissible(case.network(), lo)
"""

from . import cases
from .asserts import assert_admissible, assert_counts, assert_same_force_set
from .cases import Case

__all__ = ["cases", "Case", "assert_admissible", "assert_same_force_set", "assert_counts"]
