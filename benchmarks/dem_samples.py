"""The DEM samples of ``tests/data`` that the static benchmarks read: name -> folder.

The list is the one of ``contactopt compare --suite static`` (:data:`contactopt.suite.DEM_SAMPLES`).
"""

from __future__ import annotations

from pathlib import PurePosixPath

from contactopt.suite import DATA, DEM_SAMPLES

__all__ = ["DATA", "SAMPLES"]

SAMPLES = {PurePosixPath(rel).parts[0]: rel for rel in DEM_SAMPLES}
