"""Unconfined compression of a cylindrical plug between smooth, impermeable platens.

Quarter model (geometry.quarter_cylinder): symmetry planes x = 0 and y = 0, the bottom platen
holds u_z = 0, the top platen prescribes u_z; both platens are frictionless and sealed, and the
lateral surface is free and free-draining.
"""

from cartilage_fem import boundary_conditions as bc


def supports() -> list:
    """Symmetry planes and the bottom platen.

    Returns:
        The boundary conditions (faces of geometry.QUARTER_CYLINDER_FACES).
    """
    return [
        bc.Displacement("bottom", component=2),
        bc.Displacement("symmetry_x", component=0),
        bc.Displacement("symmetry_y", component=1),
    ]


def free_swelling() -> list:
    """Before the top platen touches: in the bath, top and lateral surfaces free-draining.

    Returns:
        The supports, the drained top and lateral surfaces and the sealed bottom.
    """
    return supports() + [bc.Drained("lateral"), bc.Drained("top"), bc.Sealed("bottom")]


def unconfined_compression(top_displacement) -> list:
    """Boundary conditions of unconfined compression between smooth, impermeable platens.

    Args:
        top_displacement: u_z of the top in mm (negative = compression), a number or a function
            of t (s), measured from the state the loading starts in (e.g. free-swollen).

    Returns:
        The supports, the top's displacement, the drained lateral surface and the sealed platens.
    """
    return supports() + [
        bc.Displacement("top", top_displacement, component=2),
        bc.Drained("lateral"),
        bc.Sealed("top"), bc.Sealed("bottom"),
    ]
