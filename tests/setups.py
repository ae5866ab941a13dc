"""Boundary-condition sets and small studies shared by several tests."""

from cartilage_fem import boundary_conditions as bc

# A box (geometry.create_box) on symmetry planes x = 0, y = 0 and z = 0, its other faces in a
# saline bath: it swells freely and homogeneously.
SYMMETRY_AND_BATH = [
    bc.Displacement("x0", component=0), bc.Displacement("y0", component=1), bc.Displacement("bottom", component=2),
    bc.Drained("x1"), bc.Drained("y1"), bc.Drained("top"),
]

# The small plug of test_resume (402 cells, quarter_plug(comm, None, **SMALL_PLUG)) and, as the
# [study] and [damage] tables of a configuration on it written to plug.msh, a short run at
# 120 mm/min to 4 % compression with damage strains from the stress-free mesh, so that it damages.
SMALL_PLUG = {"fine_size": 0.4, "coarse_size": 1.0}
SMALL_STUDY_TOML = """\
[study]
rates = [120.0]
indentation_depth = 0.04
min_steps = 8
mesh = "plug.msh"
[damage]
strain_reference = "reference"
"""


def run_edited_config(comm, source, replacements, path) -> None:
    """Run `cartilage-fem run` on the configuration file source with each (old, new) text
    replaced (each old must occur: the demo's file still says what the test assumes), written to
    path (rank 0) and run from there."""
    from cartilage_fem.cli import main as cli

    text = source.read_text()
    for old, new in replacements:
        assert old in text, old
        text = text.replace(old, new)
    if comm.rank == 0:
        path.write_text(text)
    comm.barrier()
    assert cli(["run", str(path)]) == 0
