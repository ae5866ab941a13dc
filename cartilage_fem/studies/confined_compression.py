"""Confined compression of a column: the textbook biphasic test (Mow et al. 1980).

The column sits in an impermeable, frictionless confining chamber (lateral rollers, sealed),
on an impermeable base, and is loaded through a free-draining porous platen on top: by a
prescribed displacement (stress relaxation) or a traction (creep, Terzaghi consolidation).
"""

from mpi4py import MPI

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.geometry import Domain, create_box


def confined_column(
    comm: MPI.Comm = MPI.COMM_WORLD,
    height: float = 1.0,
    width: float = 0.2,
    cells_z: int = 10,
    cells_xy: int = 1,
    cell_type: str = "hexahedron",
) -> Domain:
    """Square column width x width x height (mm), z up, faces tagged as in geometry.BOX_FACES.

    Args:
        comm: the communicator to distribute the mesh over.
        height: mm.
        width: mm.
        cells_z: cells along the height.
        cells_xy: cells along each side.
        cell_type: "tetrahedron" or "hexahedron".

    Returns:
        The Domain (create_box).
    """
    return create_box(comm, (width, width, height), (cells_xy, cells_xy, cells_z), cell_type)


def confinement() -> list:
    """Lateral rollers on the chamber walls and a fixed, sealed base.

    Returns:
        The boundary conditions (faces of geometry.BOX_FACES).
    """
    return [
        bc.Displacement("bottom"),
        bc.Displacement("x0", component=0),
        bc.Displacement("x1", component=0),
        bc.Displacement("y0", component=1),
        bc.Displacement("y1", component=1),
        bc.Sealed("x0"), bc.Sealed("x1"), bc.Sealed("y0"), bc.Sealed("y1"), bc.Sealed("bottom"),
    ]


def stress_relaxation(top_displacement) -> list:
    """Prescribed axial platen displacement (mm, negative = compression; number or f(t)).

    Args:
        top_displacement: u_z of the top (mm), a number or a function of t (s).

    Returns:
        The confinement, the top's displacement and the drained top.
    """
    return confinement() + [bc.Displacement("top", top_displacement, component=2), bc.Drained("top")]


def creep(top_stress) -> list:
    """Prescribed axial platen stress (MPa, negative = compression; number or f(t)).

    Args:
        top_stress: the axial nominal traction on the top (MPa), a number or a function of t (s).

    Returns:
        The confinement, the top's traction and the drained top.
    """
    value = (lambda t: (0.0, 0.0, top_stress(t))) if callable(top_stress) else (0.0, 0.0, top_stress)
    return confinement() + [bc.Traction("top", value), bc.Drained("top")]
