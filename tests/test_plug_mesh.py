"""The quarter-plug mesh of the indentation study: exact geometry, tags, sizes and cell counts.

References are the exact quarter cylinder (radius R = 2.75 mm, thickness T = 1 mm): faces
pi R^2 / 4 (top, bottom), R T (symmetry planes), pi R T / 2 (lateral), volume pi R^2 T / 4. Where
the mesh replaces the arc r = R by chords, the tolerance is computed from the chords found in the
mesh (see arc_nodes and lateral_angular_span).
"""

import math

import numpy as np
import pytest
import ufl
from dolfinx import fem
from dolfinx import mesh as dmesh
from mpi4py import MPI

from cartilage_fem.errors import InputError
from cartilage_fem.geometry import check_mesh, read_gmsh
from cartilage_fem.geometry.plug import (
    LEVEL_TARGETS,
    LEVELS,
    plug_parameters,
    plug_statistics,
    quarter_plug,
    write_quarter_plug,
)
from cartilage_fem.geometry.quarter_cylinder import QUARTER_CYLINDER_FACES

R, T = 2.75, 1.0
CELL_TYPES = ["tetrahedron", "hexahedron"]


@pytest.fixture(scope="module", params=CELL_TYPES)
def coarse(request):
    return quarter_plug(MPI.COMM_WORLD, "coarse", cell_type=request.param)


def face_area(domain, name):
    ds = ufl.Measure("ds", domain=domain.mesh, subdomain_data=domain.facet_tags)
    area = fem.assemble_scalar(fem.form(fem.Constant(domain.mesh, 1.0) * ds(domain.tag(name))))
    return domain.mesh.comm.allreduce(area, op=MPI.SUM)


def volume(domain):
    v = fem.assemble_scalar(fem.form(fem.Constant(domain.mesh, 1.0) * ufl.dx(domain=domain.mesh)))
    return domain.mesh.comm.allreduce(v, op=MPI.SUM)


def arc_nodes(domain, z):
    """Polar angles (sorted, over all ranks) of the mesh nodes on the arc r = R at height z."""
    x = domain.mesh.geometry.x
    on_arc = (np.abs(np.hypot(x[:, 0], x[:, 1]) - R) < 1e-9) & (np.abs(x[:, 2] - z) < 1e-9)
    phi = np.arctan2(x[on_arc, 1], x[on_arc, 0])
    phi = np.concatenate(domain.mesh.comm.allgather(phi))
    return np.unique(np.round(phi, 12))  # nodes shared by ranks counted once


def polygon_area(phi):
    """Area of the quarter disc with its arc replaced by chords between the angles phi: each
    chord of angle d cuts off a circular segment of area R^2 (d - sin d) / 2."""
    d = np.diff(phi)
    return math.pi * R**2 / 4 - np.sum(R**2 * (d - np.sin(d)) / 2)


def lateral_angular_span(domain):
    """Largest angle subtended by one lateral facet (over all ranks)."""
    msh = domain.mesh
    msh.topology.create_connectivity(2, 3)
    facets = domain.facets(domain.tag("lateral"))
    x = msh.geometry.x[dmesh.entities_to_geometry(msh, 2, facets)]
    phi = np.arctan2(x[..., 1], x[..., 0])
    local = float(np.ptp(phi, axis=1).max()) if facets.size else 0.0
    return msh.comm.allreduce(local, op=MPI.MAX)


def mean_edge(domain, r_range, z_range):
    """Mean length of the edges with both ends in r_range x z_range (over all ranks)."""
    msh = domain.mesh
    msh.topology.create_entities(1)
    msh.topology.create_connectivity(1, 3)
    edges = np.arange(msh.topology.index_map(1).size_local, dtype=np.int32)  # owned: once each
    x = msh.geometry.x[dmesh.entities_to_geometry(msh, 1, edges)]
    r, z = np.hypot(x[..., 0], x[..., 1]), x[..., 2]
    inside = np.all((r >= r_range[0]) & (r <= r_range[1]) & (z >= z_range[0]) & (z <= z_range[1]), axis=1)
    lengths = np.linalg.norm(x[:, 1] - x[:, 0], axis=1)[inside]
    return msh.comm.allreduce(lengths.sum(), op=MPI.SUM) / msh.comm.allreduce(lengths.size, op=MPI.SUM)


def test_faces_and_volume_match_the_exact_plug(coarse):
    domain = coarse
    assert domain.boundaries == QUARTER_CYLINDER_FACES
    assert domain.present_tags() == set(QUARTER_CYLINDER_FACES.values())
    # Top and bottom are planar polygons whose curved side is the chords between the arc nodes
    # (gmsh puts boundary nodes on the CAD arc): their area is the exact quarter disc less the
    # circular segments, to round-off. The segments are a measurable deficit (> 1e-3 relative on
    # this coarse mesh), so the comparison would catch a missing or misplaced arc node.
    for name, z in [("top", T), ("bottom", 0.0)]:
        phi = arc_nodes(domain, z)
        assert phi[0] == pytest.approx(0.0, abs=1e-12) and phi[-1] == pytest.approx(math.pi / 2)
        assert 1 - polygon_area(phi) / (math.pi * R**2 / 4) > 1e-4
        assert face_area(domain, name) == pytest.approx(polygon_area(phi), rel=1e-11)
    # Symmetry faces: exact rectangles R x T (straight edges, corners on the geometry).
    assert face_area(domain, "symmetry_x") == pytest.approx(R * T, rel=1e-12)
    assert face_area(domain, "symmetry_y") == pytest.approx(R * T, rel=1e-12)
    # Lateral face and volume: every lateral facet spans at most an angle a, so (its vertices
    # lying on r = R, a facet being the convex hull -- or, for a bilinear quadrilateral, inside
    # the convex hull -- of them) the faceted side lies in R cos(a/2) <= r <= R. Hence the mesh
    # contains the quarter cylinder of radius R cos(a/2) and lies inside the exact one:
    #   pi (R cos(a/2))^2 T / 4 <= V <= pi R^2 T / 4.
    # For the area, a band of flat facets of angle a has area R T 2 sin(a/2)/a per radian, a
    # relative deficit 1 - sinc(a/2) ~ a^2/24; tilted facets differ from that band by less than
    # their own a^2 terms, so a^2/4 bounds the deficit (and any excess) with margin.
    a = lateral_angular_span(domain)
    assert 0 < a < 0.5
    exact_volume = math.pi * R**2 * T / 4
    assert math.cos(a / 2) ** 2 * exact_volume * (1 - 1e-12) <= volume(domain) <= exact_volume * (1 + 1e-12)
    assert face_area(domain, "lateral") == pytest.approx(math.pi * R * T / 2, rel=a**2 / 4)
    # The exact geometry, not just within bounds: the volume deficit is that of the chords.
    assert volume(domain) == pytest.approx(exact_volume, rel=0.01)


def test_cells_are_valid_tagged_and_distributed(coarse):
    msh = coarse.mesh
    check_mesh(msh)
    assert msh.topology.cell_type.name in CELL_TYPES
    cells = msh.topology.index_map(3).size_local
    assert np.all(coarse.cell_tags.values == 1) and coarse.cell_tags.indices.size == cells
    assert msh.comm.allreduce(int(cells > 0), op=MPI.SUM) == msh.comm.size


def test_hexahedra_fill_the_same_plug():
    # The all-hex subdivision puts its new boundary nodes on the CAD surfaces, so it is a finer
    # approximation of the same cylinder: its volume lies between the tetrahedral mesh's (made
    # of coarser chords, from the same level) and the exact volume.
    comm = MPI.COMM_WORLD
    tets = quarter_plug(comm, "coarse", cell_type="tetrahedron")
    hexes = quarter_plug(comm, "coarse", cell_type="hexahedron")
    assert hexes.mesh.topology.cell_type == dmesh.CellType.hexahedron
    exact = math.pi * R**2 * T / 4
    assert volume(tets) < volume(hexes) <= exact * (1 + 1e-12)
    assert volume(hexes) == pytest.approx(exact, rel=2e-3)


@pytest.mark.parametrize("cell_type", CELL_TYPES)
@pytest.mark.parametrize("level", list(LEVELS))
def test_levels_have_the_stated_cell_counts_and_sizes(level, cell_type):
    domain = quarter_plug(MPI.COMM_WORLD, level, cell_type=cell_type)
    stats = plug_statistics(domain)
    # The paper's refinement study: 4855, 9812, 19431 cells; a level within 15 % of its target.
    assert stats.num_cells == pytest.approx(LEVEL_TARGETS[level], rel=0.15)
    assert stats.num_cells == domain.mesh.topology.index_map(3).size_global
    # Under the indenter the mean edge is the requested fine size: within 10 % on 5k-20k, where
    # gmsh's ratio of edge length to target was calibrated (EDGE_PER_TARGET, 1.29-1.32 for
    # tetrahedra); on the coarse level the refinement region is only 2-4 elements deep, which
    # leaves more of the short edges gmsh makes near faces, so it may be up to 25 % smaller.
    fine = LEVELS[level][cell_type]["fine_size"]
    low = 0.75 if level == "coarse" else 0.9
    assert low * fine <= stats.region_edge_mean <= 1.1 * fine
    assert stats.region_edge_mean == pytest.approx(mean_edge(domain, (0, 1.0), (T - 0.5, T)), rel=1e-12)
    # No edge there far above the target. Measured max / mean: 1.5-1.6 for tetrahedra, 2.3-2.7
    # for hexahedra (whose edges range from ~0.2 to 0.5 of the parent tetrahedron's edge).
    assert stats.region_edge_max <= (2.0 if cell_type == "tetrahedron" else 3.5) * fine
    assert stats.region_cells > 0.1 * stats.num_cells
    # Far from the indenter (r >= 2.2, z <= 0.3: >= 1.2 mm from the refinement region) the mesh
    # is coarser, growing towards coarse_size but not beyond it (measured: 0.5-0.8 of it; it is
    # reached only where fine + gradient * distance exceeds it, and edges on faces are shorter).
    far = mean_edge(domain, (2.2, R), (0, 0.3))
    coarse_size = LEVELS[level][cell_type]["coarse_size"]
    assert 1.8 * stats.region_edge_mean < far <= 1.1 * coarse_size

def test_explicit_sizes_and_refinement_region():
    fine, coarse_size = 0.06, 0.3
    domain = quarter_plug(MPI.COMM_WORLD, None, fine_size=fine, coarse_size=coarse_size,
                          refine_radius=0.6, refine_depth=0.3)
    stats = plug_statistics(domain, refine_radius=0.6, refine_depth=0.3)
    assert 0.9 * fine <= stats.region_edge_mean <= 1.1 * fine
    # Outside the new region, in r in [1.2, 2] at the top (0.6-1.4 mm from it), elements are
    # much larger (measured: 4.4 x fine), as the level's refinement region would not have them.
    assert mean_edge(domain, (1.2, 2.0), (0.7, T)) > 3 * fine
    # An explicit size overrides one of the level's.
    p = plug_parameters("10k", fine_size=0.05)
    assert (p.fine_size, p.coarse_size) == (0.05, LEVELS["10k"]["tetrahedron"]["coarse_size"])


@pytest.mark.parametrize("cell_type", CELL_TYPES)
def test_a_written_mesh_reads_back_with_its_tags(tmp_path, cell_type):
    comm = MPI.COMM_WORLD
    path = comm.bcast(tmp_path / f"plug_{cell_type}.msh", root=0)  # rank 0 writes and reads
    assert write_quarter_plug(path, "coarse", comm=comm, cell_type=cell_type) == path
    built = quarter_plug(comm, "coarse", cell_type=cell_type)
    loaded = read_gmsh(path, comm)
    assert loaded.boundaries == QUARTER_CYLINDER_FACES
    assert loaded.mesh.topology.cell_type == built.mesh.topology.cell_type
    assert loaded.mesh.topology.index_map(3).size_global == built.mesh.topology.index_map(3).size_global
    assert comm.allreduce(int(np.all(loaded.cell_tags.values == 1)), op=MPI.MIN) == 1
    for name in QUARTER_CYLINDER_FACES:
        assert face_area(loaded, name) == pytest.approx(face_area(built, name), rel=1e-12)
    assert volume(loaded) == pytest.approx(volume(built), rel=1e-12)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(radius=0.0), "radius"),
        (dict(radius=-2.75), "radius"),
        (dict(thickness=0.0), "thickness"),
        (dict(thickness=float("nan")), "thickness"),
        (dict(level="50k"), "unknown refinement level"),
        (dict(level=None, fine_size=0.1), "coarse_size"),
        (dict(fine_size=0.5, coarse_size=0.3), "fine_size"),
        (dict(fine_size=-0.1), "fine_size"),
        (dict(coarse_size=2.0), "coarse_size"),
        (dict(cell_type="hexahedron", coarse_size=0.5), "coarse_size"),
        (dict(refine_radius=3.0), "wider than the plug"),
        (dict(refine_depth=1.5), "deeper than the plug"),
        (dict(radius=0.8), "wider than the plug"),  # default refine_radius 1 mm
        (dict(refine_radius=0.0), "refine_radius"),
        (dict(size_gradient=0.0), "size_gradient"),
        (dict(cell_type="prism"), "cell_type"),
        (dict(fine_size="fine"), "fine_size"),
    ],
)
def test_bad_input_is_refused(kwargs, message):
    kwargs = {"level": "coarse", **kwargs}
    level = kwargs.pop("level")
    with pytest.raises(InputError, match=message):
        quarter_plug(MPI.COMM_WORLD, level, **kwargs)


def test_a_bad_file_name_is_refused(tmp_path):
    with pytest.raises(InputError, match=".msh"):
        write_quarter_plug(tmp_path / "plug.xdmf")

