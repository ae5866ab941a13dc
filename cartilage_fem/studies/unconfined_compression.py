"""Unconfined compression of a cylindrical plug between smooth, impermeable platens.

Quarter model (geometry.quarter_cylinder): symmetry planes x = 0 and y = 0, the bottom platen
holds u_z = 0, the top platen prescribes u_z; both platens are frictionless and sealed, and the
lateral surface is free and free-draining.
"""

from cartilage_fem import boundary_conditions as bc


def supports() -> list:
    """Symmetry planes and the bottom platen."""
    return [
        bc.Displacement("bottom", component=2),
        bc.Displacement("symmetry_x", component=0),
        bc.Displacement("symmetry_y", component=1),
    ]


def free_swelling() -> list:
    """Before the top platen touches: in the bath, top and lateral surfaces free-draining."""
    return supports() + [bc.Drained("lateral"), bc.Drained("top"), bc.Sealed("bottom")]


def unconfined_compression(top_displacement) -> list:
    """Boundary conditions; top_displacement in mm (negative = compression), number or f(t),
    measured from the state the loading starts in (e.g. free-swollen)."""
    return supports() + [
        bc.Displacement("top", top_displacement, component=2),
        bc.Drained("lateral"),
        bc.Sealed("top"), bc.Sealed("bottom"),
    ]
