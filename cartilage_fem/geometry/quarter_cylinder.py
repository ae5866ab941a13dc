"""The quarter of a cylindrical sample, in gmsh: its geometry and named faces, built once.

Axis along z through the origin, 0 <= z <= height, in x >= 0, y >= 0 (symmetry planes x = 0 and
y = 0). Both the uniform mesh here and the graded indentation plug (geometry.plug) are made from
`add_quarter_cylinder`, so their faces carry the same names and tags.
"""

from pathlib import Path

import gmsh
from dolfinx.io import gmsh as gmshio
from mpi4py import MPI

from cartilage_fem.errors import InputError
from cartilage_fem.geometry.domain import Domain

QUARTER_CYLINDER_FACES = {"bottom": 1, "top": 2, "lateral": 3, "symmetry_x": 4, "symmetry_y": 5}
CELL_TAG = 1  # the physical group "cartilage"


def add_quarter_cylinder(name: str, radius: float, height: float) -> None:
    """Add the quarter cylinder to gmsh as a new model, with its cell and facet groups.

    The cell group "cartilage" and the facet groups of QUARTER_CYLINDER_FACES: bottom (z = 0),
    top (z = height), lateral (r = radius), symmetry_x (x = 0), symmetry_y (y = 0). gmsh must be
    initialised.

    Args:
        name: the gmsh model's name.
        radius: mm.
        height: mm.

    Raises:
        RuntimeError: the intersection did not give one face of each name.
    """
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add(name)
    occ = gmsh.model.occ
    cylinder = occ.addCylinder(0, 0, 0, 0, 0, height, radius)
    box = occ.addBox(0, 0, 0, radius, radius, height)
    (volume,), _ = occ.intersect([(3, cylinder)], [(3, box)])
    occ.synchronize()
    gmsh.model.addPhysicalGroup(3, [volume[1]], CELL_TAG, name="cartilage")
    faces = _faces_by_position([volume], radius, height)
    for face, tags in faces.items():
        if len(tags) != 1:
            raise RuntimeError(f"quarter cylinder: expected one {face} face, found {tags}")
        gmsh.model.addPhysicalGroup(2, tags, QUARTER_CYLINDER_FACES[face], name=face)


def _faces_by_position(volumes, radius: float, height: float) -> dict:
    """The boundary surfaces of gmsh volumes sorted into QUARTER_CYLINDER_FACES by their centres.

    Args:
        volumes: (3, tag) pairs of the OCC model (synchronised).
        radius, height: the cylinder's (mm).

    Returns:
        Face name -> the surface tags.
    """
    faces = {face: [] for face in QUARTER_CYLINDER_FACES}
    tol = 1e-8 * max(radius, height)
    for dim, tag in gmsh.model.getBoundary(volumes, oriented=False):
        x, y, z = gmsh.model.occ.getCenterOfMass(dim, tag)
        if abs(z) < tol:
            faces["bottom"].append(tag)
        elif abs(z - height) < tol:
            faces["top"].append(tag)
        elif abs(x) < tol:
            faces["symmetry_x"].append(tag)
        elif abs(y) < tol:
            faces["symmetry_y"].append(tag)
        else:
            faces["lateral"].append(tag)
    return faces


def on_rank0(comm: MPI.Comm, work, what: str) -> None:
    """Run work() on rank 0 inside a gmsh session, left open for the caller to read or distribute the model.

    Args:
        comm: the communicator.
        work: a function of no arguments that builds the model.
        what: what is being made, for the error message.

    Raises:
        RuntimeError: work failed (raised on every rank, naming what was being made).
    """
    error = None
    if comm.rank == 0:
        gmsh.initialize()
        try:
            work()
        except Exception as exc:  # gmsh raises bare Exceptions
            error = f"{type(exc).__name__}: {exc}"
    error = comm.bcast(error, root=0)
    if error:
        if comm.rank == 0:
            gmsh.finalize()
        raise RuntimeError(f"{what} mesh generation failed: {error}")


def write_msh(comm: MPI.Comm, path, build, what: str) -> Path:
    """Build a gmsh model on rank 0 (build(): into the current session) and write it to a .msh
    file with its physical groups; returns the path on every rank.

    Raises:
        InputError: a path not ending in .msh.
        RuntimeError: gmsh failed (raised on every rank).
    """
    path = Path(path)
    if path.suffix != ".msh":
        raise InputError(f"the mesh file must end in .msh, got {path}")

    def work():
        build()
        path.parent.mkdir(parents=True, exist_ok=True)
        gmsh.write(str(path))

    on_rank0(comm, work, what)
    if comm.rank == 0:
        gmsh.finalize()
    comm.barrier()
    return path


def distribute(comm: MPI.Comm, boundaries: dict) -> Domain:
    """The current gmsh model (open on rank 0 after on_rank0) as a distributed Domain; closes gmsh.

    Args:
        comm: the communicator to distribute the mesh over.
        boundaries: boundary name to facet tag (e.g. QUARTER_CYLINDER_FACES).

    Returns:
        The Domain, with the model's facet and cell tags.
    """
    try:
        data = gmshio.model_to_mesh(gmsh.model, comm, 0, gdim=3)
    finally:
        if comm.rank == 0:
            gmsh.finalize()
    return Domain(data.mesh, data.facet_tags, dict(boundaries), data.cell_tags)


def quarter_cylinder(comm: MPI.Comm, radius: float, height: float, element_size: float) -> Domain:
    """A uniform tetrahedral mesh of the quarter cylinder (unconfined compression, tests).

    Args:
        comm: the communicator to distribute the mesh over (built on rank 0).
        radius, height: mm.
        element_size: the target edge length, mm (gmsh MeshSizeMax; MeshSizeMin is half of it).

    Returns:
        A Domain with the faces of QUARTER_CYLINDER_FACES and the cell tag 1 ("cartilage").

    Raises:
        InputError: unless radius, height > 0 and 0 < element_size <= min(radius, height).
        RuntimeError: gmsh failed (raised on every rank).
    """
    if not (radius > 0 and height > 0 and 0 < element_size <= min(radius, height)):
        raise InputError(f"need radius, height > 0 and 0 < element_size <= min(radius, height), "
                         f"got {radius}, {height}, {element_size}")

    def work():
        add_quarter_cylinder("quarter_cylinder", radius, height)
        gmsh.option.setNumber("Mesh.MeshSizeMax", element_size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", 0.5 * element_size)
        gmsh.model.mesh.generate(3)

    on_rank0(comm, work, "quarter-cylinder")
    return distribute(comm, QUARTER_CYLINDER_FACES)


def add_structured_quarter_cylinder(name: str, radius: float, height: float, cells: int,
                                    layers: int, cell_type: str, order: int,
                                    ring_cells: int | None = None, rim_ratio: float = 1.0) -> None:
    """Add a structured (O-grid) mesh of the quarter cylinder to gmsh, with the groups of
    add_quarter_cylinder; gmsh must be initialised.

    The quarter disk is a core quadrilateral with corners (0, 0), (R/2, 0), (0.45 R, 0.45 R),
    (0, R/2) and two curved quadrilaterals between it and the arc, each cut into cells x cells
    (the core's sides and each half of the arc into `cells`, the ring's radial edges into
    `ring_cells`, default `cells`, their lengths in geometric progression from the core to the
    rim with the outermost rim_ratio times the innermost: < 1 refines towards the drained side),
    extruded over the height in `layers` layers: (cells^2 + 2 cells ring_cells) layers hexahedra,
    or each split into six tetrahedra by gmsh (cell_type "tetrahedron"). order 2 makes the
    geometry quadratic (27-node hexahedra, 10-node tetrahedra), the arc then curved within a cell.
    """
    ring_cells = cells if ring_cells is None else ring_cells
    gmsh.option.setNumber("General.Terminal", 0)
    gmsh.model.add(name)
    occ = gmsh.model.occ
    R = radius
    c45 = R * 0.5**0.5
    p = [occ.addPoint(*xy, 0.0) for xy in
         [(0, 0), (0.5 * R, 0), (0.45 * R, 0.45 * R), (0, 0.5 * R), (R, 0), (c45, c45), (0, R)]]
    O, A, B, C, D, E, G = p
    lines = [occ.addLine(O, A), occ.addLine(A, B), occ.addLine(B, C), occ.addLine(C, O),
             occ.addLine(A, D), occ.addCircleArc(D, O, E), occ.addLine(E, B),
             occ.addCircleArc(E, O, G), occ.addLine(G, C)]
    OA, AB, BC, CO, AD, DE, EB, EG, GC = lines
    loops = [[OA, AB, BC, CO], [AD, DE, EB, -AB], [-EB, EG, GC, -BC]]
    surfaces = [occ.addPlaneSurface([occ.addCurveLoop(loop)]) for loop in loops]
    occ.synchronize()
    # the ring's radial edges: AD runs from the core to the rim, EB and GC from the rim to the core
    growth = rim_ratio ** (1.0 / (ring_cells - 1)) if ring_cells > 1 else 1.0
    for line in lines:
        if line in (AD, EB, GC):
            coefficient = growth if line == AD else 1.0 / growth
            gmsh.model.mesh.setTransfiniteCurve(line, ring_cells + 1, "Progression", coefficient)
        else:
            gmsh.model.mesh.setTransfiniteCurve(line, cells + 1)
    hexahedra = cell_type == "hexahedron"
    for surface in surfaces:
        gmsh.model.mesh.setTransfiniteSurface(surface)
        if hexahedra:
            gmsh.model.mesh.setRecombine(2, surface)
    extruded = occ.extrude([(2, s) for s in surfaces], 0, 0, height, numElements=[layers],
                           recombine=hexahedra)
    occ.synchronize()
    volumes = [tag for dim, tag in extruded if dim == 3]
    gmsh.model.addPhysicalGroup(3, volumes, CELL_TAG, name="cartilage")
    faces = _faces_by_position([(3, v) for v in volumes], radius, height)
    for face, tags in faces.items():
        gmsh.model.addPhysicalGroup(2, tags, QUARTER_CYLINDER_FACES[face], name=face)
    gmsh.model.mesh.generate(3)
    if order > 1:
        gmsh.option.setNumber("Mesh.SecondOrderIncomplete", 0)
        gmsh.model.mesh.setOrder(order)


def structured_quarter_cylinder(comm: MPI.Comm, radius: float, height: float, cells: int,
                                layers: int = 1, cell_type: str = "hexahedron",
                                order: int = 2, ring_cells: int | None = None,
                                rim_ratio: float = 1.0) -> Domain:
    """A structured O-grid mesh of the quarter cylinder (add_structured_quarter_cylinder).

    For unconfined compression between smooth platens, whose linear solution does not vary
    along the axis, one layer suffices.

    Args:
        comm: the communicator to distribute the mesh over (built on rank 0).
        radius, height: mm.
        cells: the cells along the core's sides and each half of the arc.
        ring_cells: the cells across the ring between the core and the rim (default cells).
        rim_ratio: the radial size of the ring's outermost cells over its innermost.
        layers: the cell layers along the axis.
        cell_type: "hexahedron" or "tetrahedron".
        order: the geometry's degree, 1 (straight-sided cells) or 2 (curved).

    Returns:
        A Domain with the faces of QUARTER_CYLINDER_FACES and the cell tag 1 ("cartilage").

    Raises:
        InputError: non-positive sizes or counts, an unknown cell type or order.
        RuntimeError: gmsh failed (raised on every rank).
    """
    ring_cells = cells if ring_cells is None else ring_cells
    if not (radius > 0 and height > 0 and cells >= 1 and layers >= 1 and ring_cells >= 1
            and rim_ratio > 0):
        raise InputError(f"need radius, height, rim_ratio > 0 and cells, layers, ring_cells >= 1, "
                         f"got {radius}, {height}, {rim_ratio}, {cells}, {layers}, {ring_cells}")
    if cell_type not in ("hexahedron", "tetrahedron") or order not in (1, 2):
        raise InputError(f"cell_type must be 'hexahedron' or 'tetrahedron' and order 1 or 2, got "
                         f"{cell_type!r}, {order!r}")
    on_rank0(comm, lambda: add_structured_quarter_cylinder(
        "structured_quarter_cylinder", radius, height, cells, layers, cell_type, order,
        ring_cells, rim_ratio),
        "structured quarter-cylinder")
    return distribute(comm, QUARTER_CYLINDER_FACES)
