"""Boundary-condition sets shared by several tests."""

from cartilage_fem import boundary_conditions as bc

# A box (geometry.create_box) on symmetry planes x = 0, y = 0 and z = 0, its other faces in a
# saline bath: it swells freely and homogeneously.
SYMMETRY_AND_BATH = [
    bc.Displacement("x0", component=0), bc.Displacement("y0", component=1), bc.Displacement("bottom", component=2),
    bc.Drained("x1"), bc.Drained("y1"), bc.Drained("top"),
]
