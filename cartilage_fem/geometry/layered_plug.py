"""Structured, layered hexahedral mesh of the quarter plug, fine enough to resolve l under the indenter.

Párraga Quiroga et al. (2017) indent a cartilage plug (radius 2.75 mm, thickness 1 mm) with a
1 mm-radius sphere to 0.3 mm. Their non-local damage length is l = 0.025 mm, their superficial
zone the top 2.5 % (0.025 mm), and they refined their quarter-plug mesh (9811 C3D8P hexahedra)
"until the element size was smaller than the characteristic length": that is only possible with
elements thin in the depth direction under the indenter, i.e. a layered mesh. The graded
tetrahedra of geometry.plug (~0.09 mm edges on the 10k level) are 4-8x too coarse there; this
module makes the layered mesh.

Layout (axis along z through the origin, bone at z = 0, articular surface at z = thickness,
x, y >= 0, faces named as in QUARTER_CYLINDER_FACES, cells "cartilage" = 1):

* In the x-y plane, a structured quadrilateral quarter disc of five transfinite blocks:

  - a core near the axis, the kite O (0, 0), A (s, 0), C (s at 45 deg), B (0, s) with
    s = CORE_FRACTION * fine_radius, split into n x n cells;
  - an inner ring from the core to the arc r = fine_radius, two blocks (0-45 and 45-90 deg), n
    cells around each and m equal cells radially;
  - an outer ring from r = fine_radius to the lateral arc r = radius, two blocks, n cells around
    each, the radial sizes growing geometrically (ratio <= growth) from the inner ring's.

  The n cells per 45 deg make the cells fine for r <= fine_radius (edges <= in_plane_size); the
  cells keep their angular count outwards, so their angular size grows with r (to
  pi radius / (4 n) at r = radius) while their radial size grows by the growth ratio.
* In z, the quarter disc is extruded in layers: equal layers of height <= layer_height in the
  top fine_depth, then layers growing geometrically (ratio <= growth) towards the bone.

The cells are hexahedra with vertical edges and horizontal top and bottom faces. The lateral face
r = radius is faceted: its nodes lie on the arc, its faces are the vertical planes through
neighbouring nodes (first-order geometry, as the other meshes of the package).

In-plane size: the default fine region has in-plane edges <= 0.05 mm = 2 l under 0.025 mm
layers (cells 2:1 flat). The depth direction is where the solution changes fastest (the
0.025 mm superficial zone, depth-dependent composition and fibres, damage starting at the
surface), while the contact radius (~0.7 mm) sets the in-plane scale. The non-local average,
truncated at 3 l = 0.075 mm (DamageParameters.cutoff), still reaches 1.5 cells to each side
in-plane and 3 layers in depth: with the degree-4 rule (3 x 3 x 3 Gauss points per hexahedron)
~4-5 quadrature points to each side in-plane and ~9 in depth. Halving the in-plane size would
quadruple the cell count, which the paper's 9811 cells could not have afforded either.

Named levels (LEVELS) "l1", "l2", "l3" divide both fine sizes by 1.2-1.26 from one to the next
(about doubling the cells under the indenter), a refinement sequence at fixed l for a
mesh-independence check; "l3" meets the requirement (layers <= l = 0.025 mm in the top 0.3 mm
within 1.2 mm of the axis), "l1" is coarser than l (0.0375 mm layers, 0.079 mm in-plane).
The coarsening parts are made with the same growth ratio on every level, so they refine much
less than the fine region: the sequence tests the resolution under the indenter.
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
    CELL_TAG,
    QUARTER_CYLINDER_FACES,
    distribute,
    on_rank0,
    write_msh,
)

PLUG_RADIUS = 2.75  # mm
PLUG_THICKNESS = 1.0  # mm
FINE_RADIUS = 1.2  # mm: beyond the ~0.8 mm contact radius at 0.3 mm indentation
FINE_DEPTH = 0.3  # mm: the depth of the damage zone, and the indentation depth
LAYER_HEIGHT = 0.025  # mm: the non-local length l (and the superficial zone's thickness)
IN_PLANE_SIZE = 0.05  # mm: 2 l (see the module docstring)
GROWTH = 1.25  # largest ratio of neighbouring cell sizes in the coarsening parts
# Side of the core kite / fine_radius: below pi/4, so that its n edges along each side are
# <= in_plane_size (s / n <= (3/4) / (pi/4) in_plane_size = 0.95 in_plane_size), leaving a ring
# of 1/4 fine_radius for the change from the kite's straight sides to the arc.
CORE_FRACTION = 0.75
MAX_CELLS = 2_000_000  # refuse parameters that would make a mesh far beyond this machine

# Fine sizes (mm) per level. In-plane sizes are 2^(1/3) apart (n = 12, 15, 19 cells per 45 deg
# of the arc r = 1.2 mm); layer heights 1.25 and 1.2 apart, as the top 0.3 mm holds a whole
# number of layers (8, 10, 12). Cells under the indenter about double from level to level; the
# graded parts gain a cell or two. With the default plug: 7200 / 12150 / 21945 hexahedra and
# 194k / 324k / 578k Q2-Q1 Taylor-Hood DOFs (layered_plug_counts).
#
# Levels "r1", "r2", "r3" all meet the requirement (layers <= l in the top 0.3 mm) at a cost one
# rate can afford on 2 cores: in-plane 6 l down to 4 l (0.15 / 0.125 / 0.1 mm) under layers of
# l down to l / 1.5 (0.025 / 0.0208 / 0.0167 mm), both 1.2 apart, and coarsening by up to 1.5
# outside the fine region: 2898 / 4224 / 7500 hexahedra, 80k / 115k / 202k DOFs. They keep the
# depth direction resolved and test the in-plane and depth resolution together.
LEVELS = {
    "l1": {"layer_height": 0.0375, "in_plane_size": 0.079},
    "l2": {"layer_height": 0.03, "in_plane_size": 0.063},
    "l3": {"layer_height": 0.025, "in_plane_size": 0.05},  # layers of l = 0.025 mm
    "r1": {"layer_height": 0.025, "in_plane_size": 0.15, "growth": 1.5},
    "r2": {"layer_height": 0.025 / 1.2, "in_plane_size": 0.125, "growth": 1.5},
    "r3": {"layer_height": 0.025 / 1.5, "in_plane_size": 0.1, "growth": 1.5},
}


@dataclass(frozen=True)
class LayeredPlugParameters:
    """Checked parameters of a layered quarter-plug mesh (lengths in mm).

    Attributes:
        radius, thickness: the plug (mm).
        fine_radius, fine_depth: the fine region r <= fine_radius, z >= thickness - fine_depth (mm).
        layer_height: the largest layer height in the fine region (mm).
        in_plane_size: the largest in-plane edge in the fine region (mm).
        growth: the largest ratio of neighbouring cell sizes where the mesh coarsens (1-2).
        level: the LEVELS key the sizes came from, or None.

    Raises:
        InputError: a parameter (named in the message) that cannot make a mesh, or sizes that
            would make more than MAX_CELLS cells.
    """

    radius: float = PLUG_RADIUS
    thickness: float = PLUG_THICKNESS
    fine_radius: float = FINE_RADIUS
    fine_depth: float = FINE_DEPTH
    layer_height: float = LAYER_HEIGHT
    in_plane_size: float = IN_PLANE_SIZE
    growth: float = GROWTH
    level: str | None = None

    def __post_init__(self):
        for name in ("radius", "thickness", "fine_radius", "fine_depth", "layer_height",
                     "in_plane_size", "growth"):
            object.__setattr__(self, name, _positive_number(name, getattr(self, name)))
        if not 1.0 <= self.growth <= 2.0:
            raise InputError(f"growth must be between 1 (no coarsening) and 2 (neighbouring cells "
                             f"at most twice as large), got {self.growth}")
        if self.fine_radius >= self.radius:
            raise InputError(f"fine_radius ({self.fine_radius}) must be smaller than the radius "
                             f"({self.radius}): the outer ring lies between them")
        if self.fine_depth > self.thickness:
            raise InputError(f"fine_depth ({self.fine_depth}) must not exceed the thickness "
                             f"({self.thickness})")
        if self.layer_height > self.fine_depth:
            raise InputError(f"layer_height ({self.layer_height}) must not exceed fine_depth "
                             f"({self.fine_depth})")
        if self.in_plane_size > self.fine_radius / 2:
            raise InputError(f"in_plane_size ({self.in_plane_size}) must not exceed fine_radius / 2 "
                             f"({self.fine_radius / 2}): the fine region needs cells across it")
        # (first a lower bound, the core's n^2 cells in one layer, cheap for absurd sizes)
        core_cells = (math.pi * self.fine_radius / 4 / self.in_plane_size) ** 2
        cells = core_cells if core_cells > MAX_CELLS else layered_plug_counts(self).cells
        if cells > MAX_CELLS:
            raise InputError(f"these sizes would make {cells:.0f} cells (more than {MAX_CELLS}): "
                             "increase layer_height or in_plane_size")


def _positive_number(name: str, value) -> float:
    """value as a float; InputError naming the parameter unless it is a positive finite number."""
    if isinstance(value, bool):
        raise InputError(f"{name} must be a number, got {value!r}")
    try:
        number = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if not (math.isfinite(number) and number > 0):
        raise InputError(f"{name} must be positive and finite, got {value!r}")
    return number


def layered_plug_parameters(level: str | None = "l1", **overrides) -> LayeredPlugParameters:
    """The parameters of a named level, with explicit values overriding the level's.

    Args:
        level: a key of LEVELS ("l1", "l2", "l3"), or None for the defaults (those of "l3").
        **overrides: radius, thickness, fine_radius, fine_depth, layer_height, in_plane_size
            (mm) and growth, as the fields of LayeredPlugParameters.

    Returns:
        The checked parameters.

    Raises:
        InputError: an unknown level or parameter name, or a value that cannot make a mesh (the
            message names the parameter).
    """
    if level is not None and (not isinstance(level, str) or level not in LEVELS):
        raise InputError(f"unknown layered-plug level {level!r}; levels are {sorted(LEVELS)} (or None)")
    fields = set(LayeredPlugParameters.__dataclass_fields__) - {"level"}
    unknown = sorted(set(overrides) - fields)
    if unknown:
        raise InputError(f"unknown layered-plug parameter(s) {unknown}; parameters are {sorted(fields)}")
    values = {**(LEVELS[level] if level else {}), **overrides}
    return LayeredPlugParameters(level=level, **values)


# ---------------------------------------------------------------------------------------------
# The layout: cell counts and sizes, computed here (not by gmsh) so they can be stated and checked.


def _geometric_total(previous: float, q: float, k: int) -> float:
    """previous (q + q^2 + ... + q^k), summed (the closed form loses digits near q = 1)."""
    return previous * float(np.sum(q ** np.arange(1, k + 1, dtype=float)))


def _graded_count(length: float, previous: float, growth: float) -> int:
    """The fewest cells, each at most growth times the one before, that fill length next to a
    cell of size previous (0 for length <= 0)."""
    if length <= 0:
        return 0
    short = length * (1 - 1e-12)  # no extra cell for round-off
    if growth - 1 < 1e-12:
        k = math.ceil(length / previous)
    else:  # previous growth (growth^k - 1) / (growth - 1) >= length
        k = math.ceil(math.log(1 + length * (growth - 1) / (previous * growth)) / math.log(growth))
    k = max(k, 1)  # (the estimate may be one off by round-off; the sums decide)
    while _geometric_total(previous, growth, k) < short:
        k += 1
    while k > 1 and _geometric_total(previous, growth, k - 1) >= short:
        k -= 1
    return k


def graded_sizes(length: float, previous: float, growth: float) -> list[float]:
    """Cell sizes filling a length next to a cell of a given size, growing by at most `growth`.

    The sizes are previous q, previous q^2, ..., previous q^k: k is the fewest cells that growth
    allows, and q <= growth solves previous (q + ... + q^k) = length (q < 1, shrinking cells,
    only where length < k previous).

    Args:
        length: the length to fill (mm); <= 0 gives no cells.
        previous: the size of the cell before the first (mm).
        growth: the largest ratio of a size to the one before (>= 1).

    Returns:
        The sizes (mm), from the one next to `previous` on; they sum to length.
    """
    k = _graded_count(length, previous, growth)
    if k == 0:
        return []
    low, high = 0.0, growth
    for _ in range(200):  # bisection: the total increases with q
        q = 0.5 * (low + high)
        low, high = (q, high) if _geometric_total(previous, q, k) < length else (low, q)
    q = 0.5 * (low + high)
    sizes = [previous * q**i for i in range(1, k + 1)]
    return [size * length / sum(sizes) for size in sizes]  # the sum exactly length


def _equal_count(length: float, largest: float) -> int:
    """The fewest equal cells, each <= largest, that fill length."""
    return max(1, math.ceil(length / largest - 1e-9))


@dataclass(frozen=True)
class LayeredPlugLayout:
    """Cell counts and sizes of the layered plug (mm); see the module docstring for the blocks."""

    angular_cells: int  # n: cells around each 45 deg sector (and along each side of the core)
    core_side: float  # s: the core kite's corners are (s, 0), (0, s) and s at 45 deg
    ring_sizes: tuple[float, ...]  # m equal radial sizes from the core to fine_radius, on the
    # symmetry lines and the diagonal (up to 1 / cos(pi/8) = 1.08 times longer mid-sector)
    outer_sizes: tuple[float, ...]  # radial cell sizes from fine_radius to radius, growing
    layer_heights: tuple[float, ...]  # from the bone (z = 0) to the articular surface


def _ring_thickness(fine_radius: float, core_side: float, n: int) -> float:
    """The longest line of the inner ring's mesh (mm): the transfinite mesh joins node j of the
    kite's side (equally spaced on the chord from (s, 0) to s at 45 deg) to node j of the arc
    (equally spaced in angle), and divides that straight line into m equal cells."""
    u = np.arange(n + 1) / n
    corner, diagonal = np.array([core_side, 0.0]), core_side * np.array([1.0, 1.0]) / math.sqrt(2)
    chord = (1 - u)[:, None] * corner + u[:, None] * diagonal
    arc = fine_radius * np.stack([np.cos(u * math.pi / 4), np.sin(u * math.pi / 4)], axis=1)
    return float(np.linalg.norm(arc - chord, axis=1).max())


@dataclass(frozen=True)
class _CellNumbers:
    """The numbers of cells of each part of the layout, and the sizes the graded parts grow from."""

    angular: int  # n
    core_side: float  # s (mm)
    ring: int  # m
    ring_size: float  # mm, on the symmetry lines
    outer: int
    fine_layers: int
    fine_height: float  # mm
    deep_layers: int


def _cell_numbers(p: LayeredPlugParameters) -> _CellNumbers:
    """The cell counts of the layout, without the lists of sizes (cheap for any parameters)."""
    # n cells on the 45 deg arc r = fine_radius, each <= in_plane_size
    n = _equal_count(math.pi * p.fine_radius / 4, p.in_plane_size)
    core_side = CORE_FRACTION * p.fine_radius
    # The ring is thickest where the kite's straight side is farthest from the arc (mid-sector):
    # the ring's m cells are <= in_plane_size there; on the symmetry lines and the diagonal they
    # are (fine_radius - s) / m, and the outer ring grows from those.
    ring = _equal_count(_ring_thickness(p.fine_radius, core_side, n), p.in_plane_size)
    ring_size = (p.fine_radius - core_side) / ring
    fine_layers = _equal_count(p.fine_depth, p.layer_height)
    fine_height = p.fine_depth / fine_layers
    return _CellNumbers(
        angular=n, core_side=core_side, ring=ring, ring_size=ring_size,
        outer=_graded_count(p.radius - p.fine_radius, ring_size, p.growth),
        fine_layers=fine_layers, fine_height=fine_height,
        deep_layers=_graded_count(p.thickness - p.fine_depth, fine_height, p.growth))


def layered_plug_layout(p: LayeredPlugParameters) -> LayeredPlugLayout:
    """The cell counts and sizes that the parameters make (no mesh is built).

    Args:
        p: the parameters.

    Returns:
        The layout: n, the core's side, the radial sizes and the layer heights (mm).
    """
    c = _cell_numbers(p)
    outer = graded_sizes(p.radius - p.fine_radius, c.ring_size, p.growth)
    deep_layers = graded_sizes(p.thickness - p.fine_depth, c.fine_height, p.growth)
    return LayeredPlugLayout(c.angular, c.core_side, (c.ring_size,) * c.ring, tuple(outer),
                             tuple(deep_layers[::-1]) + (c.fine_height,) * c.fine_layers)


@dataclass(frozen=True)
class MeshCounts:
    """Entity and degree-of-freedom counts of a hexahedral mesh."""

    cells: int
    vertices: int
    q2_nodes: int  # nodes of a degree-2 Lagrange (full Q2) space: vertices + edges + faces + cells
    taylor_hood_dofs: int  # Q2 displacement (3 components) + Q1 pressure: 3 q2_nodes + vertices

    def as_dict(self) -> dict:
        return asdict(self)


def layered_plug_counts(p: LayeredPlugParameters) -> MeshCounts:
    """Counts of the mesh the parameters make, by counting entities of the layout (no mesh built).

    The quarter disc has F quadrilaterals, E edges and V vertices; extruding it in L layers gives
    F L cells, V (L + 1) vertices, E (L + 1) + V L edges and F (L + 1) + E L faces, hence
    (V + E + F) (2 L + 1) Q2 nodes.

    Args:
        p: the parameters.

    Returns:
        Cells, vertices, Q2 nodes and Q2-Q1 Taylor-Hood DOFs (3 Q2 nodes + vertices).
    """
    c = _cell_numbers(p)
    n, radial = c.angular, c.ring + c.outer
    quads = n * n + 2 * n * radial  # core, then two sectors of n x radial cells
    boundary_edges = 2 * (n + radial) + 2 * n  # the two symmetry lines and the arc
    edges = (4 * quads + boundary_edges) // 2  # every interior edge is shared by two quads
    vertices = 1 + edges - quads  # Euler's formula for a disc: V - E + F = 1
    layers = c.fine_layers + c.deep_layers
    q2_nodes = (vertices + edges + quads) * (2 * layers + 1)
    return MeshCounts(cells=quads * layers, vertices=vertices * (layers + 1), q2_nodes=q2_nodes,
                      taylor_hood_dofs=3 * q2_nodes + vertices * (layers + 1))


# ---------------------------------------------------------------------------------------------
# The gmsh model (rank 0)


def _add_blocks(p: LayeredPlugParameters, layout: LayeredPlugLayout) -> list[int]:
    """The five transfinite, recombined blocks of the quarter disc at z = 0; their surface tags."""
    geo = gmsh.model.geo
    n = layout.angular_cells
    s, rf, R = layout.core_side, p.fine_radius, p.radius
    diagonal = (math.cos(math.pi / 4), math.sin(math.pi / 4))

    def point(r, direction):
        return geo.addPoint(r * direction[0], r * direction[1], 0.0)

    origin = geo.addPoint(0.0, 0.0, 0.0)
    # corners of the core (0), the arc r = fine_radius (1) and the lateral arc (2), along the
    # x axis, the diagonal and the y axis
    x_axis, y_axis = (1.0, 0.0), (0.0, 1.0)
    corners = [[point(r, d) for d in (x_axis, diagonal, y_axis)] for r in (s, rf, R)]

    def straight(a, b, cells):
        tag = geo.addLine(a, b)
        geo.mesh.setTransfiniteCurve(tag, cells + 1)
        return tag

    def arc(a, b, cells):
        tag = geo.addCircleArc(a, origin, b)
        geo.mesh.setTransfiniteCurve(tag, cells + 1)  # nodes equally spaced in angle
        return tag

    def graded(a, b, sizes):  # from a (inside) to b: sizes grow geometrically from a
        tag = geo.addLine(a, b)
        ratio = sizes[1] / sizes[0] if len(sizes) > 1 else 1.0
        geo.mesh.setTransfiniteCurve(tag, len(sizes) + 1, "Progression", ratio)
        return tag

    (a0, c0, b0), (a1, c1, b1), (a2, c2, b2) = corners
    m = len(layout.ring_sizes)
    core_x, core_y = straight(origin, a0, n), straight(origin, b0, n)
    core_a, core_b = straight(a0, c0, n), straight(c0, b0, n)
    ring = [straight(c, d, m) for c, d in ((a0, a1), (c0, c1), (b0, b1))]
    outer = [graded(c, d, layout.outer_sizes) for c, d in ((a1, a2), (c1, c2), (b1, b2))]
    fine_arcs = [arc(a1, c1, n), arc(c1, b1, n)]
    lateral_arcs = [arc(a2, c2, n), arc(c2, b2, n)]

    loops = [
        [core_x, core_a, core_b, -core_y],
        [ring[0], fine_arcs[0], -ring[1], -core_a],
        [ring[1], fine_arcs[1], -ring[2], -core_b],
        [outer[0], lateral_arcs[0], -outer[1], -fine_arcs[0]],
        [outer[1], lateral_arcs[1], -outer[2], -fine_arcs[1]],
    ]
    surfaces = [geo.addPlaneSurface([geo.addCurveLoop(loop)]) for loop in loops]
    for surface in surfaces:
        geo.mesh.setTransfiniteSurface(surface)
        geo.mesh.setRecombine(2, surface)
    return surfaces


def _extrude(surfaces: list[int], p: LayeredPlugParameters, layout: LayeredPlugLayout) -> list[int]:
    """Extrude the blocks from z = 0 to the thickness in the layout's layers; the volume tags."""
    heights = np.cumsum(layout.layer_heights) / p.thickness
    heights[-1] = 1.0
    extruded = gmsh.model.geo.extrude([(2, s) for s in surfaces], 0.0, 0.0, p.thickness,
                                      numElements=[1] * len(heights), heights=heights.tolist(),
                                      recombine=True)
    return [tag for dim, tag in extruded if dim == 3]


def _face_of(coordinates: np.ndarray, p: LayeredPlugParameters) -> str | None:
    """The name of the face on which all the points (k, 3) lie, or None."""
    tol = 1e-9 * max(p.radius, p.thickness)
    x, y, z = coordinates.T
    tests = {"bottom": np.abs(z) < tol, "top": np.abs(z - p.thickness) < tol,
             "symmetry_x": np.abs(x) < tol, "symmetry_y": np.abs(y) < tol,
             "lateral": np.abs(np.hypot(x, y) - p.radius) < tol}
    matches = [name for name, on_face in tests.items() if np.all(on_face)]
    return matches[0] if len(matches) == 1 else None


def _tag_faces(volumes: list[int], p: LayeredPlugParameters) -> None:
    """Physical groups: the cells ("cartilage") and each boundary surface by the face its nodes
    lie on (a surface whose nodes lie on no single face is an error)."""
    gmsh.model.addPhysicalGroup(3, volumes, CELL_TAG, name="cartilage")
    faces = {name: [] for name in QUARTER_CYLINDER_FACES}
    boundary = gmsh.model.getBoundary([(3, v) for v in volumes], combined=True, oriented=False)
    for _, surface in boundary:
        _, coordinates, _ = gmsh.model.mesh.getNodes(2, surface, includeBoundary=True)
        name = _face_of(coordinates.reshape(-1, 3), p)
        if name is None:
            raise RuntimeError(f"layered plug: boundary surface {surface} lies on no single face")
        faces[name].append(surface)
    for name, surfaces in faces.items():
        if not surfaces:
            raise RuntimeError(f"layered plug: no surface on the {name} face")
        gmsh.model.addPhysicalGroup(2, surfaces, QUARTER_CYLINDER_FACES[name], name=name)


def _build_model(p: LayeredPlugParameters) -> None:
    """The layered plug's geometry, mesh and physical groups in the current gmsh session."""
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.option.setNumber("General.NumThreads", 1)  # the same mesh on every run
    gmsh.model.add("layered_quarter_plug")
    layout = layered_plug_layout(p)
    volumes = _extrude(_add_blocks(p, layout), p, layout)
    gmsh.model.geo.synchronize()
    gmsh.model.mesh.generate(3)
    _tag_faces(volumes, p)


def layered_plug(comm: MPI.Comm, level: str | None = "l1", **parameters) -> Domain:
    """The layered hexahedral quarter plug (x, y >= 0, 0 <= z <= thickness), built on rank 0 and
    distributed; a drop-in replacement for geometry.plug.quarter_plug.

    Args:
        comm: the communicator to distribute the mesh over.
        level: a key of LEVELS ("l1" ... "l3", "r1" ... "r3"), or None for the default sizes.
        **parameters: radius, thickness, fine_radius, fine_depth, layer_height, in_plane_size
            (mm) and growth, overriding the level's (layered_plug_parameters).

    Returns:
        A Domain with the faces of QUARTER_CYLINDER_FACES and the cells tagged 1 ("cartilage").

    Raises:
        InputError: bad parameters (layered_plug_parameters).
        RuntimeError: gmsh failed (on every rank).
    """
    p = layered_plug_parameters(level, **parameters)
    on_rank0(comm, lambda: _build_model(p), "layered quarter-plug")
    return distribute(comm, QUARTER_CYLINDER_FACES)


def write_layered_plug(path: str | Path, level: str | None = "l1", *,
                       comm: MPI.Comm = MPI.COMM_WORLD, **parameters) -> Path:
    """Write the layered plug to a .msh file (on rank 0 of comm), readable by geometry.read_gmsh.

    Args:
        path: the file to write, ending in .msh.
        level: as for layered_plug.
        comm: the communicator whose rank 0 writes.
        **parameters: as for layered_plug.

    Returns:
        The path, on every rank.

    Raises:
        InputError: a path not ending in .msh, or bad parameters.
    """
    p = layered_plug_parameters(level, **parameters)
    return write_msh(comm, path, lambda: _build_model(p), "layered quarter-plug")


# ---------------------------------------------------------------------------------------------
# Statistics of a built mesh


@dataclass(frozen=True)
class LayeredPlugStatistics:
    """Counts and element sizes (mm) of a plug mesh, over all ranks. The fine region is
    r <= fine_radius, z >= top - fine_depth (as geometry.plug's refinement region); a cell or edge
    is in it when all its vertices are."""

    cell_type: str
    num_cells: int
    num_vertices: int
    volume: float
    fine_radius: float
    fine_depth: float
    fine_cells: int
    fine_height_max: float  # largest element height (z extent of a cell) in the fine region
    fine_in_plane_max: float  # largest horizontal extent (x-y projection) of an edge there
    axis_heights: tuple[float, ...]  # distances between the vertices on the axis, bone to top
    surface_radial_sizes: tuple[float, ...]  # ... between the vertices on y = 0, z = top, outwards

    def as_dict(self) -> dict:
        return asdict(self)

    def summary(self, nonlocal_length: float | None = None) -> str:
        """One line of text; with the non-local length l (mm), the fine sizes also in units of l."""
        def in_l(size):
            return f" = {size / nonlocal_length:.2f} l" if nonlocal_length else ""
        return (f"{self.num_cells} {self.cell_type} cells, {self.num_vertices} vertices, volume "
                f"{self.volume:.5f} mm^3, {len(self.axis_heights)} layers on the axis "
                f"({min(self.axis_heights):.4f}-{max(self.axis_heights):.4f} mm); in the fine region "
                f"(r <= {self.fine_radius}, depth <= {self.fine_depth}): {self.fine_cells} cells, "
                f"heights <= {self.fine_height_max:.4f} mm{in_l(self.fine_height_max)}, in-plane "
                f"edges <= {self.fine_in_plane_max:.4f} mm{in_l(self.fine_in_plane_max)}")


def _spacing_along(on_line: np.ndarray, coordinate: np.ndarray, comm) -> tuple:
    """Sorted distinct values of coordinate where on_line (gathered over ranks): their differences."""
    values = np.concatenate(comm.allgather(coordinate[on_line]))
    values = np.unique(np.round(values, 12))  # nodes shared by ranks counted once
    return tuple(float(d) for d in np.diff(values))


def layered_plug_statistics(domain: Domain, fine_radius: float = FINE_RADIUS,
                            fine_depth: float = FINE_DEPTH) -> LayeredPlugStatistics:
    """Cell counts and element heights and in-plane sizes, overall and in the fine region.

    Args:
        domain: a plug mesh (layered or not; the axis is x = y = 0, the top its largest z).
        fine_radius, fine_depth: the region r <= fine_radius, z >= top - fine_depth (mm).

    Returns:
        The statistics, on every rank (collective over the mesh's communicator).
    """
    msh = domain.mesh
    comm = msh.comm
    tdim = msh.topology.dim
    msh.topology.create_entities(1)
    msh.topology.create_connectivity(1, tdim)
    x = msh.geometry.x
    top = comm.allreduce(float(x[:, 2].max()) if x.size else -np.inf, op=MPI.MAX)
    tol = 1e-9 * max(fine_radius, fine_depth, top)

    def in_region(points):  # (..., 3) -> (...)
        r = np.hypot(points[..., 0], points[..., 1])
        return (r <= fine_radius + tol) & (points[..., 2] >= top - fine_depth - tol)

    cells = np.arange(msh.topology.index_map(tdim).size_local, dtype=np.int32)
    corners = x[dmesh.entities_to_geometry(msh, tdim, cells)]
    fine_cells = corners[np.all(in_region(corners), axis=1)]
    heights = np.ptp(fine_cells[..., 2], axis=1)

    edges = np.arange(msh.topology.index_map(1).size_local, dtype=np.int32)  # owned: once each
    ends = x[dmesh.entities_to_geometry(msh, 1, edges)[:, :2]]
    fine_ends = ends[np.all(in_region(ends), axis=1)]
    in_plane = np.linalg.norm(fine_ends[:, 1, :2] - fine_ends[:, 0, :2], axis=1)

    def largest(values):
        return comm.allreduce(float(values.max()) if values.size else -np.inf, op=MPI.MAX)

    axis = np.hypot(x[:, 0], x[:, 1]) < tol
    surface_line = (np.abs(x[:, 1]) < tol) & (np.abs(x[:, 2] - top) < tol)
    volume = fem.assemble_scalar(fem.form(fem.Constant(msh, 1.0) * ufl.dx(domain=msh)))
    return LayeredPlugStatistics(
        cell_type=msh.topology.cell_type.name,
        num_cells=msh.topology.index_map(tdim).size_global,
        num_vertices=msh.topology.index_map(0).size_global,
        volume=comm.allreduce(volume, op=MPI.SUM),
        fine_radius=fine_radius,
        fine_depth=fine_depth,
        fine_cells=comm.allreduce(len(fine_cells), op=MPI.SUM),
        fine_height_max=largest(heights),
        fine_in_plane_max=largest(in_plane),
        axis_heights=_spacing_along(axis, x[:, 2], comm),
        surface_radial_sizes=_spacing_along(surface_line, x[:, 0], comm),
    )


def count_entities(domain: Domain) -> MeshCounts:
    """The counts of a built mesh from its entities (collective over the mesh's communicator).

    A degree-2 Lagrange space has a node on every vertex, edge, quadrilateral face and
    hexahedron (on tetrahedra: on the vertices and edges).

    Args:
        domain: a tetrahedral or hexahedral mesh.

    Returns:
        Its cells, vertices, Q2 (P2) nodes and Q2-Q1 (P2-P1) Taylor-Hood DOFs.
    """
    msh = domain.mesh
    for dim in (1, 2):
        msh.topology.create_entities(dim)
    sizes = [msh.topology.index_map(dim).size_global for dim in range(4)]
    hexahedra = msh.topology.cell_type == dmesh.CellType.hexahedron
    q2_nodes = sum(sizes) if hexahedra else sizes[0] + sizes[1]
    return MeshCounts(cells=sizes[3], vertices=sizes[0], q2_nodes=q2_nodes,
                      taylor_hood_dofs=3 * q2_nodes + sizes[0])
