"""A dome-shaped cartilage cap on a rigid bone: a curved layer for the indentation study.

A quarter (x, y >= 0) of a spherical shell of uniform thickness, its articular surface a sphere
of radius surface_radius and the bone a concentric sphere thickness below it, cut at a polar
angle rim_angle by a cone through the spheres' centre, so that the rim is perpendicular to the
layers. The centre lies on the z axis at z = thickness - surface_radius: the bone's apex is at
z = 0 and the surface's apex at z = thickness, where the plug's are, so the study's indenter,
its axis and its regions apply unchanged. The faces carry the plug's names
(QUARTER_CYLINDER_FACES): "bottom" the bone, "top" the articular surface, "lateral" the rim,
"symmetry_x" / "symmetry_y" the planes x = 0 / y = 0.

On a curved layer the depth is not a coordinate: the study takes it from the mesh by a Laplace
solve between "top" and "bottom" and lays the arcade along its gradient
(IndentationStudy.depth_from = "mesh", geometry.depth).

The tetrahedra are fine_size within fine_radius of the surface's apex (the contact and damage
zone) and grow to coarse_size beyond (gmsh distance field). With order 1 the spherical faces are
faceted; order 2 gives curved cells whose nodes lie on the spheres.
"""

import math
from dataclasses import dataclass
from pathlib import Path

import gmsh
from mpi4py import MPI

from cartilage_fem.errors import InputError
from cartilage_fem.geometry.domain import Domain
from cartilage_fem.geometry.quarter_cylinder import CELL_TAG, QUARTER_CYLINDER_FACES, distribute, on_rank0, write_msh


@dataclass(frozen=True)
class DomeParameters:
    """A dome's sizes (mm) and rim angle (degrees).

    Attributes:
        surface_radius: the articular surface's radius of curvature (a bovine or porcine condyle:
            5-15 mm; a flat plug is the limit of an infinite radius).
        thickness: the cartilage thickness, uniform.
        rim_angle: the polar angle of the rim from the axis (degrees), < 90.
        fine_size, coarse_size: tetrahedron edges near the apex and far from it.
        fine_radius: the distance from the surface's apex within which the cells are fine.
        order: the geometry's degree, 1 (straight-sided) or 2 (curved cells).

    Raises:
        InputError: a size that is not positive, a thickness not below the surface radius, a rim
            angle outside (0, 90) degrees, fine_size > coarse_size, or an order other than 1
            or 2 (the message names it).
    """

    surface_radius: float = 6.0
    thickness: float = 1.0
    rim_angle: float = 30.0
    fine_size: float = 0.2
    coarse_size: float = 0.5
    fine_radius: float = 1.2
    order: int = 1

    def __post_init__(self):
        for name in ("surface_radius", "thickness", "rim_angle", "fine_size", "coarse_size", "fine_radius"):
            value = getattr(self, name)
            number = isinstance(value, int | float) and not isinstance(value, bool)
            if not (number and math.isfinite(value) and value > 0):
                raise InputError(f"dome {name} must be a positive number, got {value!r}")
        if self.thickness >= self.surface_radius:
            raise InputError(f"dome thickness ({self.thickness} mm) must be below the surface radius "
                             f"({self.surface_radius} mm): the bone is the sphere thickness below the surface")
        if self.rim_angle >= 90:
            raise InputError(f"dome rim_angle must be below 90 degrees (a cap), got {self.rim_angle}")
        if self.fine_size > self.coarse_size:
            raise InputError(f"dome fine_size ({self.fine_size}) must not exceed coarse_size ({self.coarse_size})")
        if self.order not in (1, 2):
            raise InputError(f"dome order must be 1 or 2, got {self.order!r}")

    @property
    def centre_z(self) -> float:
        """z of the spheres' centre (mm): the surface's apex is at z = thickness."""
        return self.thickness - self.surface_radius

    @property
    def bone_radius(self) -> float:
        return self.surface_radius - self.thickness


def _build_model(p: DomeParameters) -> None:
    """The dome's gmsh model with its groups, meshed (rank 0, inside a gmsh session)."""
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add("dome")
    occ = gmsh.model.occ
    zc, reach = p.centre_z, p.surface_radius + 1.0
    outer = occ.addSphere(0, 0, zc, p.surface_radius)
    inner = occ.addSphere(0, 0, zc, p.bone_radius)
    cone = occ.addCone(0, 0, zc, 0, 0, reach, 0.0, reach * math.tan(math.radians(p.rim_angle)))
    quadrant = occ.addBox(0, 0, zc, reach, reach, reach)
    shell, _ = occ.cut([(3, outer)], [(3, inner)])
    cap, _ = occ.intersect(shell, [(3, cone)])
    volumes, _ = occ.intersect(cap, [(3, quadrant)])
    occ.synchronize()
    if len(volumes) != 1:
        raise RuntimeError(f"dome: expected one volume, got {volumes}")
    gmsh.model.addPhysicalGroup(3, [volumes[0][1]], CELL_TAG, name="cartilage")
    for face, tags in _faces(volumes, p).items():
        if len(tags) != 1:
            raise RuntimeError(f"dome: expected one {face} face, found {tags}")
        gmsh.model.addPhysicalGroup(2, tags, QUARTER_CYLINDER_FACES[face], name=face)
    apex = occ.addPoint(0, 0, p.thickness)
    occ.synchronize()
    distance = gmsh.model.mesh.field.add("Distance")
    gmsh.model.mesh.field.setNumbers(distance, "PointsList", [apex])
    threshold = gmsh.model.mesh.field.add("Threshold")
    for name, value in (("InField", distance), ("SizeMin", p.fine_size), ("SizeMax", p.coarse_size),
                        ("DistMin", p.fine_radius), ("DistMax", p.fine_radius + 4 * p.coarse_size)):
        gmsh.model.mesh.field.setNumber(threshold, name, value)
    gmsh.model.mesh.field.setAsBackgroundMesh(threshold)
    for option in ("Mesh.MeshSizeExtendFromBoundary", "Mesh.MeshSizeFromPoints", "Mesh.MeshSizeFromCurvature"):
        gmsh.option.setNumber(option, 0)
    gmsh.model.mesh.generate(3)
    if p.order > 1:
        gmsh.model.mesh.setOrder(p.order)  # the new nodes on the spheres and planes: curved faces


def _faces(volumes, p: DomeParameters) -> dict:
    """The dome's boundary surfaces by name: spheres by their radius, planes by their normal, the cone."""
    faces = {face: [] for face in QUARTER_CYLINDER_FACES}
    for dim, tag in gmsh.model.getBoundary(volumes, oriented=False):
        kind = gmsh.model.getType(dim, tag)
        if kind == "Sphere":
            low, high = gmsh.model.getParametrizationBounds(dim, tag)
            x, y, z = gmsh.model.getValue(dim, tag, [(a + b) / 2 for a, b in zip(low, high)])
            r = math.sqrt(x * x + y * y + (z - p.centre_z) ** 2)
            faces["top" if abs(r - p.surface_radius) < abs(r - p.bone_radius) else "bottom"].append(tag)
        elif kind == "Plane":
            x, y, _ = gmsh.model.occ.getCenterOfMass(dim, tag)
            faces["symmetry_x" if abs(x) < abs(y) else "symmetry_y"].append(tag)
        else:
            faces["lateral"].append(tag)
    return faces


def dome(comm: MPI.Comm, **sizes) -> Domain:
    """The quarter dome (module docstring), built on rank 0 and distributed.

    Args:
        comm: the communicator to distribute the mesh over.
        **sizes: the fields of DomeParameters (mm, degrees).

    Returns:
        A Domain with the faces of QUARTER_CYLINDER_FACES and the cells tagged 1 ("cartilage").

    Raises:
        InputError: bad sizes (DomeParameters), an unknown name among them.
        RuntimeError: gmsh failed (on every rank).
    """
    p = dome_parameters(**sizes)
    on_rank0(comm, lambda: _build_model(p), "dome")
    return distribute(comm, QUARTER_CYLINDER_FACES)


def write_dome(path: str | Path, comm: MPI.Comm = MPI.COMM_WORLD, **sizes) -> Path:
    """Write the quarter dome to a .msh file (rank 0), readable by geometry.read_gmsh and usable as
    a study's mesh (study.mesh, with study.depth_from = "mesh").

    Returns:
        The path, on every rank.
    """
    p = dome_parameters(**sizes)
    return write_msh(comm, path, lambda: _build_model(p), "dome")


def dome_parameters(**sizes) -> DomeParameters:
    """DomeParameters from keyword sizes, an unknown name refused with the allowed ones."""
    allowed = set(DomeParameters.__dataclass_fields__)
    unknown = sorted(set(sizes) - allowed)
    if unknown:
        raise InputError(f"unknown dome parameter(s) {unknown}; parameters are {sorted(allowed)}")
    return DomeParameters(**sizes)
