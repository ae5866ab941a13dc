"""Meshes with named boundaries: reading gmsh files, the checks every mesh passes, and builders
for the samples of cartilage tests (box, quarter cylinder, the graded indentation plug)."""

from cartilage_fem.geometry.domain import BOX_FACES, Domain, check_mesh, create_box, read_gmsh
from cartilage_fem.geometry.plug import plug_statistics, quarter_plug, write_quarter_plug
from cartilage_fem.geometry.quarter_cylinder import QUARTER_CYLINDER_FACES, quarter_cylinder

__all__ = [
    "BOX_FACES",
    "QUARTER_CYLINDER_FACES",
    "Domain",
    "check_mesh",
    "create_box",
    "plug_statistics",
    "quarter_cylinder",
    "quarter_plug",
    "read_gmsh",
    "write_quarter_plug",
]
