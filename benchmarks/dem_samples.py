"""The DEM samples of ``tests/data`` that the static benchmarks read: name -> folder (one place for all)."""

from __future__ import annotations

from pathlib import Path

DATA = Path(__file__).resolve().parent.parent / "tests" / "data"
SAMPLES = {
    "lammps_2d_N500": "lammps_2d_N500",
    "lammps_3d_N500": "lammps_3d_N500",
    "liggghts_3d_N500": "liggghts_3d_N500",
    "liggghts_walls_3d": "liggghts_walls_3d",
    "yade_3d_N500": "yade_3d_N500",
    "yade_vtk_3d": "yade_vtk_3d/vtk",
    "lmgc90_2d_N1000": "lmgc90_2d_N1000",
}
