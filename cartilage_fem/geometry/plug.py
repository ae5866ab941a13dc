"""Quarter of a cylindrical cartilage plug, refined under a spherical indenter (gmsh, rank 0).

The indentation study (Párraga Quiroga et al. 2017) models a cartilage plug of radius 2.75 mm and
thickness 1 mm on a rigid bone, indented on the axis by a rigid 1 mm-radius hemisphere to 0.3 mm
depth: the contact radius reaches ~0.7-0.8 mm and the damage zone ~0.6 mm in radius and ~0.3 mm in
depth. By symmetry a quarter (x >= 0, y >= 0) is meshed, axis along z through the origin, bone at
z = 0 and the articular surface at z = thickness, with the faces named as in
QUARTER_CYLINDER_FACES.

The element size -- the mean edge length -- is `fine_size` in the refinement region under the
indenter, r <= refine_radius and z >= thickness - refine_depth, and grows linearly with the
distance d from that region, up to `coarse_size` far away. gmsh's 3-D Delaunay mesher makes
edges longer than its size field asks, by a nearly constant factor c = EDGE_PER_TARGET (1.3 for
tetrahedra; 0.39 for the hexahedra split from them), so the size field (gmsh MathEval) is
    h(d) = min(fine_size / c + size_gradient * d, coarse_size / c),
and fine_size is the mean edge length actually found under the indenter (plug_statistics
measures it). size_gradient is the relative change of the size from one element to the next
(0.3: neighbours differ by about 30 % at most). coarse_size is an upper bound: the mesh reaches
it only where the ramp does, and then its edges on the faces are shorter (the mean edge at
r > 2.2 mm, z < 0.3 mm is 0.5-0.8 coarse_size on the named levels).

Named refinement levels (LEVELS) give about 5k, 10k and 20k cells, as in the paper's refinement
study (4855, 9812 and 19431 hexahedra), for tetrahedra and for hexahedra, plus a "coarse" level
for quick tests. Hexahedra are made by gmsh's all-hex subdivision of a tetrahedral mesh (each
tetrahedron split into four hexahedra through its edge midpoints, face centroids and centroid,
new boundary nodes placed on the CAD surfaces): valid, but less regular than a structured hex
mesh, with edges between about 0.2 and 0.5 of the tetrahedron's edge.
"""

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import gmsh
import numpy as np
import ufl
from dolfinx import fem
from dolfinx import mesh as dmesh
from mpi4py import MPI

from cartilage_fem.errors import InputError
from cartilage_fem.geometry.domain import Domain
from cartilage_fem.geometry.quarter_cylinder import (
    QUARTER_CYLINDER_FACES,
    add_quarter_cylinder,
    distribute,
    on_rank0,
    write_msh,
)

PLUG_RADIUS = 2.75  # mm
PLUG_THICKNESS = 1.0  # mm
REFINE_RADIUS = 1.0  # mm, beyond the ~0.8 mm contact radius
REFINE_DEPTH = 0.5  # mm, beyond the ~0.3 mm deep damage zone
SIZE_GRADIENT = 0.3  # d(size-field target)/d(distance from the refinement region)
CELL_TYPES = ("tetrahedron", "hexahedron")
# Mean edge length of the cells in the refinement region / the size field's target there, as
# measured with gmsh 4.15 (3-D Delaunay; 1.29-1.32 for tetrahedra and 0.39-0.40 for their
# hexahedral subdivision on the 5k-20k levels).
EDGE_PER_TARGET = {"tetrahedron": 1.3, "hexahedron": 0.39}

# fine_size / coarse_size (mm, see above) per level and cell type; they scale together from level
# to level (coarse = 5 x fine, as far as the plug allows). Cells with the default plug and gmsh
# 4.15: tetrahedra 1581 / 4920 / 9839 / 19981, hexahedra 1640 / 5152 / 9796 / 19680 (coarse, 5k,
# 10k, 20k); each takes < 0.5 s to generate.
LEVELS = {
    "coarse": {
        "tetrahedron": {"fine_size": 0.2, "coarse_size": 0.9},
        "hexahedron": {"fine_size": 0.12, "coarse_size": 0.39},
    },
    "5k": {
        "tetrahedron": {"fine_size": 0.12, "coarse_size": 0.6},
        "hexahedron": {"fine_size": 0.064, "coarse_size": 0.32},
    },
    "10k": {
        "tetrahedron": {"fine_size": 0.09, "coarse_size": 0.45},
        "hexahedron": {"fine_size": 0.048, "coarse_size": 0.24},
    },
    "20k": {
        "tetrahedron": {"fine_size": 0.068, "coarse_size": 0.34},
        "hexahedron": {"fine_size": 0.036, "coarse_size": 0.18},
    },
}
# Cell counts the levels aim at (each within +-15 %); "coarse" is for CI.
LEVEL_TARGETS = {"coarse": 1500, "5k": 5000, "10k": 10000, "20k": 20000}


@dataclass(frozen=True)
class PlugParameters:
    """Resolved, checked parameters of a quarter-plug mesh (mm).

    Attributes:
        radius: the plug's radius (mm).
        thickness: the plug's thickness (mm).
        cell_type: "tetrahedron" or "hexahedron".
        fine_size: the mean edge length under the indenter (mm).
        coarse_size: the upper bound of the element size far away (mm).
        refine_radius: the refinement region's radius about the axis (mm).
        refine_depth: its depth below the top (mm).
        size_gradient: the relative change of the size from one element to the next (-).
        level: the refinement level the sizes came from (LEVELS), or None.
        order: the geometry's degree: 1 (straight-sided cells, the circular faces faceted) or
            2 (curved cells whose nodes lie on the cylinder: gmsh places the edge midpoints on
            the CAD surfaces).
    """

    radius: float
    thickness: float
    cell_type: str
    fine_size: float
    coarse_size: float
    refine_radius: float
    refine_depth: float
    size_gradient: float
    level: str | None = None
    order: int = 1


def plug_parameters(
    level: str | None = "coarse",
    *,
    radius: float = PLUG_RADIUS,
    thickness: float = PLUG_THICKNESS,
    cell_type: str = "tetrahedron",
    refine_radius: float = REFINE_RADIUS,
    refine_depth: float = REFINE_DEPTH,
    fine_size: float | None = None,
    coarse_size: float | None = None,
    size_gradient: float = SIZE_GRADIENT,
    order: int = 1,
) -> PlugParameters:
    """The parameters of a level (LEVELS), with explicit sizes overriding the level's.

    Args:
        level: a key of LEVELS ("coarse", "5k", "10k", "20k"); None: fine_size and coarse_size
            must be given.
        radius: the plug's radius (mm).
        thickness: the plug's thickness (mm).
        cell_type: "tetrahedron" or "hexahedron".
        refine_radius: the refinement region's radius about the axis (mm).
        refine_depth: the refinement region's depth below the top (mm).
        fine_size: the mean edge length in the refinement region (mm), or None for the level's.
        coarse_size: the upper bound of the element size (mm), or None for the level's.
        size_gradient: the relative change of the size from one element to the next (-).
        order: the geometry's degree, 1 or 2 (curved cells).

    Returns:
        The checked PlugParameters.

    Raises:
        InputError: anything that cannot make a mesh (an unknown level, cell type or order, sizes that
            are not positive numbers, fine_size > coarse_size, a coarse_size too large for the
            plug, or a refinement region larger than the plug).
    """
    if cell_type not in CELL_TYPES:
        raise InputError(f"cell_type must be one of {CELL_TYPES}, got {cell_type!r}")
    if order not in (1, 2):
        raise InputError(f"the geometry's order must be 1 or 2, got {order!r}")
    if level is not None:
        if not isinstance(level, str) or level not in LEVELS:
            raise InputError(f"unknown refinement level {level!r}; levels are {sorted(LEVELS)} "
                             "(or level=None with fine_size and coarse_size)")
        sizes = LEVELS[level][cell_type]
        fine_size = sizes["fine_size"] if fine_size is None else fine_size
        coarse_size = sizes["coarse_size"] if coarse_size is None else coarse_size
    elif fine_size is None or coarse_size is None:
        raise InputError("without a refinement level, give both fine_size and coarse_size")
    values = {"radius": radius, "thickness": thickness, "fine_size": fine_size,
              "coarse_size": coarse_size, "refine_radius": refine_radius,
              "refine_depth": refine_depth, "size_gradient": size_gradient}
    for name, value in values.items():
        try:
            value = float(value)
        except (TypeError, ValueError):
            raise InputError(f"{name} must be a number, got {value!r}") from None
        if not (math.isfinite(value) and value > 0):
            raise InputError(f"{name} must be positive and finite, got {value}")
        values[name] = value
    v = values
    if v["fine_size"] > v["coarse_size"]:
        raise InputError(f"fine_size ({v['fine_size']}) must not exceed coarse_size ({v['coarse_size']})")
    largest = EDGE_PER_TARGET[cell_type] * min(v["radius"], v["thickness"])
    if v["coarse_size"] > largest:
        raise InputError(f"coarse_size ({v['coarse_size']}) must not exceed {largest:.4g} mm for "
                         f"{cell_type} cells (a size-field target of at most min(radius, "
                         f"thickness) = {min(v['radius'], v['thickness'])} mm)")
    if v["refine_radius"] > v["radius"]:
        raise InputError(f"the refinement region is wider than the plug: refine_radius "
                         f"{v['refine_radius']} > radius {v['radius']}")
    if v["refine_depth"] > v["thickness"]:
        raise InputError(f"the refinement region is deeper than the plug: refine_depth "
                         f"{v['refine_depth']} > thickness {v['thickness']}")
    return PlugParameters(cell_type=cell_type, level=level, order=order, **v)


def _build_model(p: PlugParameters) -> None:
    """Geometry, physical groups, size field and 3-D mesh in the current gmsh session."""
    add_quarter_cylinder("quarter_plug", p.radius, p.thickness)
    gmsh.option.setNumber("General.NumThreads", 1)  # the same mesh on every run

    # h = fine + gradient * (distance from the region r <= R_f, z >= T - D_f), <= coarse
    fine, coarse = (size / EDGE_PER_TARGET[p.cell_type] for size in (p.fine_size, p.coarse_size))
    field = gmsh.model.mesh.field
    size = field.add("MathEval")
    distance = (f"Sqrt(Max(Sqrt(x*x + y*y) - {p.refine_radius!r}, 0)^2"
                f" + Max({p.thickness - p.refine_depth!r} - z, 0)^2)")
    field.setString(size, "F", f"Min({fine!r} + {p.size_gradient!r} * {distance}, {coarse!r})")
    field.setAsBackgroundMesh(size)
    gmsh.option.setNumber("Mesh.Algorithm", 6)  # Frontal-Delaunay surfaces
    gmsh.option.setNumber("Mesh.Algorithm3D", 1)  # Delaunay (EDGE_PER_TARGET was measured with it)
    gmsh.option.setNumber("Mesh.MeshSizeExtendFromBoundary", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromPoints", 0)
    gmsh.option.setNumber("Mesh.MeshSizeFromCurvature", 0)
    gmsh.option.setNumber("Mesh.MeshSizeMin", fine)
    gmsh.option.setNumber("Mesh.MeshSizeMax", coarse)
    if p.cell_type == "hexahedron":
        gmsh.option.setNumber("Mesh.SubdivisionAlgorithm", 2)  # every tetrahedron -> 4 hexahedra
    gmsh.model.mesh.generate(3)
    if p.order > 1:
        gmsh.model.mesh.setOrder(p.order)  # the new nodes on the CAD surfaces: curved faces


def quarter_plug(comm: MPI.Comm, level: str | None = "coarse", **sizes) -> Domain:
    """The quarter plug (x, y >= 0, 0 <= z <= thickness), built on rank 0 and distributed.

    Args:
        comm: the communicator to distribute the mesh over.
        level: a key of LEVELS ("coarse", "5k", "10k", "20k"), or None with fine_size and
            coarse_size given.
        **sizes: radius, thickness, cell_type, refine_radius, refine_depth, fine_size,
            coarse_size, size_gradient, order, as for plug_parameters (mm); explicit sizes
            override the level's.

    Returns:
        A Domain with the faces of QUARTER_CYLINDER_FACES and the cells tagged 1 ("cartilage").

    Raises:
        InputError: parameters that cannot make a mesh (plug_parameters).
        RuntimeError: gmsh failed (raised on every rank).
    """
    p = plug_parameters(level, **sizes)
    on_rank0(comm, lambda: _build_model(p), "quarter-plug")
    return distribute(comm, QUARTER_CYLINDER_FACES)


def write_quarter_plug(path: str | Path, level: str | None = "coarse", *,
                       comm: MPI.Comm = MPI.COMM_WORLD, **kwargs) -> Path:
    """Write the quarter plug to a .msh file (rank 0 of comm), readable by geometry.read_gmsh.

    With its physical groups: facet tags as in QUARTER_CYLINDER_FACES, cells "cartilage".

    Args:
        path: the file, ending in .msh (its directory is created).
        level: a key of LEVELS, or None with fine_size and coarse_size given.
        comm: the communicator whose rank 0 writes.
        **kwargs: as for quarter_plug (mm).

    Returns:
        The path, on every rank.

    Raises:
        InputError: a path not ending in .msh, or parameters that cannot make a mesh.
        RuntimeError: gmsh failed (raised on every rank).
    """
    p = plug_parameters(level, **kwargs)
    return write_msh(comm, path, lambda: _build_model(p), "quarter-plug")


@dataclass(frozen=True)
class PlugStatistics:
    """Cell counts and element sizes (edge lengths, mm) of a plug mesh, over all ranks.

    Attributes:
        cell_type: the cells' type name.
        num_cells: cells in the whole mesh.
        num_vertices: vertices in the whole mesh.
        volume: the mesh's volume (mm^3).
        edge_min: the shortest edge of the whole mesh (mm).
        edge_max: the longest edge of the whole mesh (mm).
        region_cells: cells with all vertices in the refinement region.
        region_edge_min: the shortest edge with both ends in the refinement region (mm).
        region_edge_mean: the mean of those edges (mm).
        region_edge_max: the longest of those edges (mm).
        region_diameter_max: the largest cell diameter (longest vertex-vertex distance) there (mm).
        refine_radius: the refinement region's radius about the axis (mm).
        refine_depth: its depth below the top (mm).
    """

    cell_type: str
    num_cells: int
    num_vertices: int
    volume: float
    edge_min: float  # whole mesh
    edge_max: float
    region_cells: int  # cells with all vertices in the refinement region
    region_edge_min: float  # edges with both ends in the refinement region
    region_edge_mean: float
    region_edge_max: float
    region_diameter_max: float  # largest cell diameter (longest vertex-vertex distance) there
    refine_radius: float
    refine_depth: float

    def as_dict(self) -> dict:
        """The fields as a dict."""
        return asdict(self)

    def summary(self, nonlocal_length: float | None = None) -> str:
        """One line of text describing the mesh.

        With the damage model's non-local length l (mm), the mean edge under the indenter also in
        units of l.

        Args:
            nonlocal_length: l (mm), or None.

        Returns:
            The line.
        """
        in_l = (f" = {self.region_edge_mean / nonlocal_length:.2f} l, l = {nonlocal_length} mm"
                if nonlocal_length else "")
        return (f"{self.num_cells} {self.cell_type} cells, {self.num_vertices} vertices, "
                f"volume {self.volume:.5f} mm^3; edges {self.edge_min:.4f}-{self.edge_max:.4f} mm; "
                f"under the indenter (r <= {self.refine_radius}, depth <= {self.refine_depth}): "
                f"{self.region_cells} cells, edges min/mean/max "
                f"{self.region_edge_min:.4f}/{self.region_edge_mean:.4f}/{self.region_edge_max:.4f} mm"
                f"{in_l}, max cell diameter {self.region_diameter_max:.4f} mm")


def plug_statistics(domain: Domain, refine_radius: float = REFINE_RADIUS,
                    refine_depth: float = REFINE_DEPTH) -> PlugStatistics:
    """Cell count and element sizes, overall and in the refinement region. Collective over the mesh's comm.

    The refinement region is r <= refine_radius, z >= top - refine_depth (top: the largest z of
    the mesh).

    Args:
        domain: the plug mesh (axis along z through the origin).
        refine_radius: the region's radius (mm).
        refine_depth: the region's depth below the top (mm).

    Returns:
        The PlugStatistics, the same on every rank.
    """
    msh = domain.mesh
    comm = msh.comm
    tdim = msh.topology.dim
    msh.topology.create_entities(1)
    msh.topology.create_connectivity(1, tdim)
    cell_map, edge_map, vertex_map = (msh.topology.index_map(d) for d in (tdim, 1, 0))
    x = msh.geometry.x
    top = comm.allreduce(float(x[:, 2].max()) if x.size else -np.inf, op=MPI.MAX)

    def in_region(points):  # points (..., 3) -> (...)
        r = np.hypot(points[..., 0], points[..., 1])
        tol = 1e-9 * max(refine_radius, refine_depth)
        return (r <= refine_radius + tol) & (points[..., 2] >= top - refine_depth - tol)

    edges = np.arange(edge_map.size_local, dtype=np.int32)  # owned edges: each counted once
    ends = x[dmesh.entities_to_geometry(msh, 1, edges)[:, :2]]  # (n, 2, 3), vertex nodes
    lengths = np.linalg.norm(ends[:, 1] - ends[:, 0], axis=1)
    region = np.all(in_region(ends), axis=1)

    cells = np.arange(cell_map.size_local, dtype=np.int32)
    corners = x[dmesh.entities_to_geometry(msh, tdim, cells)]
    cells_in = np.all(in_region(corners), axis=1)
    pairs = corners[cells_in][:, :, None, :] - corners[cells_in][:, None, :, :]
    diameters = np.linalg.norm(pairs, axis=-1).max(axis=(1, 2)) if pairs.size else np.zeros(0)

    volume = comm.allreduce(fem.assemble_scalar(fem.form(fem.Constant(msh, 1.0) * ufl.dx)), op=MPI.SUM)

    def reduce(values, op, empty):
        local = float(op(values)) if values.size else empty
        return comm.allreduce(local, op=MPI.MIN if op is np.min else MPI.MAX)

    n_region = comm.allreduce(int(region.sum()), op=MPI.SUM)
    region_sum = comm.allreduce(float(lengths[region].sum()), op=MPI.SUM)
    return PlugStatistics(
        cell_type=msh.topology.cell_type.name,
        num_cells=cell_map.size_global,
        num_vertices=vertex_map.size_global,
        volume=volume,
        edge_min=reduce(lengths, np.min, np.inf),
        edge_max=reduce(lengths, np.max, -np.inf),
        region_cells=comm.allreduce(int(cells_in.sum()), op=MPI.SUM),
        region_edge_min=reduce(lengths[region], np.min, np.inf),
        region_edge_mean=region_sum / n_region if n_region else float("nan"),
        region_edge_max=reduce(lengths[region], np.max, -np.inf),
        region_diameter_max=reduce(diameters, np.max, -np.inf),
        refine_radius=refine_radius,
        refine_depth=refine_depth,
    )
