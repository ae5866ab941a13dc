"""Meshes with named boundaries: reading gmsh files, the checks every mesh passes, the normalised
depth of any layer by a Laplace solve, and builders
for the samples of cartilage tests (box, quarter cylinder, the graded indentation plug, the
layered hexahedral plug that resolves the non-local length under the indenter, and a curved
dome-shaped cap)."""

from cartilage_fem.geometry.depth import depth_from_surfaces, surface_normal
from cartilage_fem.geometry.dome import DomeParameters, dome, write_dome
from cartilage_fem.geometry.domain import BOX_FACES, Domain, check_mesh, create_box, read_gmsh
from cartilage_fem.geometry.layered_plug import LayeredPlugParameters, layered_plug, write_layered_plug
from cartilage_fem.geometry.plug import plug_statistics, quarter_plug, write_quarter_plug
from cartilage_fem.geometry.quarter_cylinder import QUARTER_CYLINDER_FACES, quarter_cylinder

__all__ = [
    "BOX_FACES",
    "QUARTER_CYLINDER_FACES",
    "DomeParameters",
    "Domain",
    "LayeredPlugParameters",
    "check_mesh",
    "create_box",
    "depth_from_surfaces",
    "dome",
    "layered_plug",
    "plug_statistics",
    "quarter_cylinder",
    "quarter_plug",
    "read_gmsh",
    "surface_normal",
    "write_dome",
    "write_layered_plug",
    "write_quarter_plug",
]
