"""The layered hexahedral quarter plug: tags, exact faceted geometry, layer heights and sizes.

The mesh is a quarter disc of quadrilaterals extruded in z, so its cells are right prisms over
planar quadrilaterals and its lateral face is the vertical band over the chords between the arc
nodes. With the 2n arc nodes equally spaced by the angle a = pi / (4 n), the top, the bottom and
every horizontal section are the polygon O, P_0, ..., P_2n (2n triangles of area R^2 sin(a) / 2),
hence exactly (to round-off):
    area(top) = area(bottom) = (pi R^2 / 4) sin(a) / a,   volume = (pi R^2 T / 4) sin(a) / a,
    area(lateral) = 2n (2 R sin(a/2)) T = (pi R T / 2) sin(a/2) / (a/2),
and since sin(a)/a > 1 - a^2/6, the volume lies within a^2 / 6 below the exact quarter cylinder.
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
from cartilage_fem.geometry.layered_plug import (
    LEVELS,
    LayeredPlugParameters,
    count_entities,
    graded_sizes,
    layered_plug,
    layered_plug_counts,
    layered_plug_layout,
    layered_plug_parameters,
    layered_plug_statistics,
    write_layered_plug,
)
from cartilage_fem.geometry.quarter_cylinder import QUARTER_CYLINDER_FACES
from cartilage_fem.studies.indentation import REQUIRED_BOUNDARIES

# A small plug with its own fine region and a steeper growth, next to the coarsest level.
SMALL = dict(radius=1.0, thickness=0.5, fine_radius=0.4, fine_depth=0.1, layer_height=0.02,
             in_plane_size=0.1, growth=1.4)
CASES = {"l1": ("l1", {}), "small": (None, SMALL)}


@pytest.fixture(scope="module", params=list(CASES))
def case(request):
    """(parameters, domain, statistics) of the coarsest level and of the small plug."""
    level, overrides = CASES[request.param]
    p = layered_plug_parameters(level, **overrides)
    domain = layered_plug(MPI.COMM_WORLD, level, **overrides)
    return p, domain, layered_plug_statistics(domain, p.fine_radius, p.fine_depth)


def integral(domain, measure):
    value = fem.assemble_scalar(fem.form(fem.Constant(domain.mesh, 1.0) * measure))
    return domain.mesh.comm.allreduce(value, op=MPI.SUM)


def face_area(domain, name):
    ds = ufl.Measure("ds", domain=domain.mesh, subdomain_data=domain.facet_tags)
    return integral(domain, ds(domain.tag(name)))


def test_faces_and_cells_are_tagged_as_the_quarter_plug(case):
    _, domain, _ = case
    msh = domain.mesh
    assert domain.boundaries == QUARTER_CYLINDER_FACES
    assert domain.present_tags() == set(QUARTER_CYLINDER_FACES.values())
    assert set(REQUIRED_BOUNDARIES) <= set(domain.boundaries)  # a drop-in for the study's build
    assert msh.topology.cell_type == dmesh.CellType.hexahedron
    cells = msh.topology.index_map(3).size_local
    assert domain.cell_tags.indices.size == cells and np.all(domain.cell_tags.values == 1)
    check_mesh(msh)  # (Domain ran it too) every hexahedron valid: det J of one sign, nonzero


def test_volume_and_faces_are_the_faceted_quarter_cylinder(case):
    p, domain, stats = case
    R, T = p.radius, p.thickness
    n = layered_plug_layout(p).angular_cells
    a = math.pi / (4 * n)  # the angle between neighbouring nodes on the arc r = R
    x = domain.mesh.geometry.x
    on_arc = np.abs(np.hypot(x[:, 0], x[:, 1]) - R) < 1e-9
    phi = np.concatenate(MPI.COMM_WORLD.allgather(np.arctan2(x[on_arc, 1], x[on_arc, 0])))
    phi = np.unique(np.round(phi, 12))  # nodes shared by ranks counted once
    assert np.allclose(phi, a * np.arange(2 * n + 1), rtol=0, atol=1e-8)  # (gmsh: to ~1e-9 rad)
    sinc = math.sin(a) / a
    exact = math.pi * R**2 * T / 4
    assert stats.volume == pytest.approx(exact * sinc, rel=1e-12)
    assert 1 - a**2 / 6 < stats.volume / exact < 1
    for name in ("top", "bottom"):
        assert face_area(domain, name) == pytest.approx(math.pi * R**2 / 4 * sinc, rel=1e-12)
    for name in ("symmetry_x", "symmetry_y"):
        assert face_area(domain, name) == pytest.approx(R * T, rel=1e-12)
    lateral = math.pi * R * T / 2 * math.sin(a / 2) / (a / 2)
    assert face_area(domain, "lateral") == pytest.approx(lateral, rel=1e-12)


def test_elements_in_the_fine_region_are_as_small_as_asked(case):
    p, _, stats = case
    assert stats.fine_cells > 0
    assert stats.fine_height_max <= p.layer_height + 1e-9
    assert stats.fine_in_plane_max <= p.in_plane_size + 1e-9
    # The layers on the axis: equal ones of <= layer_height fill the top fine_depth exactly.
    heights = np.array(stats.axis_heights)
    assert heights.sum() == pytest.approx(p.thickness, rel=1e-12)
    fine = np.cumsum(heights[::-1]) <= p.fine_depth * (1 + 1e-9)
    assert heights[::-1][fine].sum() == pytest.approx(p.fine_depth, rel=1e-9)
    assert np.allclose(heights[::-1][fine], p.fine_depth / fine.sum(), rtol=1e-9)
    assert heights[::-1][fine].max() <= p.layer_height + 1e-9


def test_cells_coarsen_by_at_most_the_growth_ratio(case):
    p, _, stats = case
    # towards the bone, layer to layer; outwards along y = 0 on the top, cell to cell
    downwards = np.array(stats.axis_heights[::-1])
    outwards = np.array(stats.surface_radial_sizes)
    for sizes in (downwards, outwards):
        ratios = sizes[1:] / sizes[:-1]
        assert ratios.max() <= p.growth * (1 + 1e-9)
    # ... and they do coarsen: the bottom layer and the outermost cell are the largest
    assert downwards[-1] == downwards.max() > 2 * p.layer_height
    assert outwards[-1] == outwards.max() > 1.5 * p.in_plane_size


def test_counts_of_the_layout_are_those_of_the_mesh(case):
    p, domain, stats = case
    predicted = layered_plug_counts(p)
    assert count_entities(domain) == predicted
    assert (stats.num_cells, stats.num_vertices) == (predicted.cells, predicted.vertices)
    q2 = fem.functionspace(domain.mesh, ("Lagrange", 2, (3,)))
    q1 = fem.functionspace(domain.mesh, ("Lagrange", 1))
    assert q2.dofmap.index_map.size_global == predicted.q2_nodes
    assert 3 * predicted.q2_nodes + q1.dofmap.index_map.size_global == predicted.taylor_hood_dofs


def test_the_finest_level_resolves_l_and_the_levels_refine():
    # l3, measured on its mesh (22k cells, ~1 s): layers of <= l = 0.025 mm in the top 0.3 mm
    # and in-plane edges <= 0.05 mm within 1.2 mm of the axis.
    stats = layered_plug_statistics(layered_plug(MPI.COMM_WORLD, "l3"), fine_radius=1.2, fine_depth=0.3)
    assert stats.fine_height_max <= 0.025 + 1e-9 and stats.fine_in_plane_max <= 0.05 + 1e-9
    assert stats.num_cells == layered_plug_counts(layered_plug_parameters("l3")).cells
    for sequence in (("l1", "l2", "l3"), ("r1", "r2", "r3")):
        cells = [layered_plug_counts(layered_plug_parameters(level)).cells for level in sequence]
        assert cells == sorted(cells) and all(1.4 < b / a < 2.5 for a, b in zip(cells, cells[1:]))
        sizes = [(LEVELS[level]["layer_height"], LEVELS[level]["in_plane_size"]) for level in sequence]
        for coarse, fine in zip(sizes, sizes[1:]):
            assert all(1.15 < c / f < 1.3 for c, f in zip(coarse, fine))


def test_every_r_level_resolves_l_in_depth():
    # r1, measured on its mesh (2898 cells): layers of <= l = 0.025 mm in the top 0.3 mm within
    # 1.2 mm of the axis, at in-plane edges up to 0.15 mm; r2 and r3 have thinner layers still.
    stats = layered_plug_statistics(layered_plug(MPI.COMM_WORLD, "r1"), fine_radius=1.2, fine_depth=0.3)
    assert stats.fine_height_max <= 0.025 + 1e-9 and stats.fine_in_plane_max <= 0.15 + 1e-9
    assert stats.num_cells == layered_plug_counts(layered_plug_parameters("r1")).cells == 2898
    assert all(LEVELS[level]["layer_height"] <= 0.025 + 1e-12 for level in ("r1", "r2", "r3"))


@pytest.mark.parametrize("length, previous, growth", [(0.7, 0.025, 1.25), (1.55, 0.06, 1.3),
                                                      (0.01, 0.025, 1.25), (0.3, 0.05, 1.0)])
def test_graded_sizes_fill_the_length_with_the_fewest_cells(length, previous, growth):
    sizes = np.array(graded_sizes(length, previous, growth))
    assert sizes.sum() == pytest.approx(length, rel=1e-12)
    cells = np.concatenate([[previous], sizes])
    ratios = cells[1:] / cells[:-1]
    assert np.all(ratios <= growth * (1 + 1e-12)) and np.allclose(ratios, ratios[0])
    fewer = previous * sum(growth**i for i in range(1, sizes.size))  # one cell less, growing fastest
    assert fewer < length
    assert graded_sizes(0.0, previous, growth) == []


def test_a_written_mesh_reads_back_with_its_tags(tmp_path):
    comm = MPI.COMM_WORLD
    path = comm.bcast(tmp_path / "layered.msh", root=0)  # rank 0 writes and reads
    assert write_layered_plug(path, None, comm=comm, **SMALL) == path
    built = layered_plug(comm, None, **SMALL)
    loaded = read_gmsh(path, comm)
    assert loaded.boundaries == QUARTER_CYLINDER_FACES
    assert loaded.mesh.topology.cell_type == dmesh.CellType.hexahedron
    assert count_entities(loaded) == count_entities(built)
    for name in QUARTER_CYLINDER_FACES:
        assert face_area(loaded, name) == pytest.approx(face_area(built, name), rel=1e-12)
    with pytest.raises(InputError, match=".msh"):
        write_layered_plug(tmp_path / "layered.xdmf")


@pytest.mark.parametrize(
    "kwargs, message",
    [
        (dict(radius=0.0), "radius"),
        (dict(thickness=-1.0), "thickness"),
        (dict(thickness=float("nan")), "thickness"),
        (dict(fine_radius="wide"), "fine_radius"),
        (dict(fine_radius=2.75), "fine_radius"),
        (dict(radius=1.0), "fine_radius"),  # default fine_radius 1.2 mm
        (dict(fine_depth=1.5), "fine_depth"),
        (dict(fine_depth=0.0), "fine_depth"),
        (dict(layer_height=0.5), "layer_height"),
        (dict(layer_height=None), "layer_height"),
        (dict(in_plane_size=0.7), "in_plane_size"),
        (dict(in_plane_size=-0.05), "in_plane_size"),
        (dict(growth=0.9), "growth"),
        (dict(growth=2.5), "growth"),
        (dict(growth=True), "growth"),
        (dict(layer_height=1e-4, in_plane_size=1e-3), "cells"),
        (dict(level="l9"), "unknown layered-plug level"),
        (dict(cell_size=0.1), "cell_size"),
    ],
)
def test_bad_parameters_are_refused(kwargs, message):
    level = kwargs.pop("level", "l1")
    with pytest.raises(InputError, match=message):
        layered_plug(MPI.COMM_WORLD, level, **kwargs)


def test_parameters_are_checked_however_they_are_made():
    with pytest.raises(InputError, match="growth"):
        LayeredPlugParameters(growth=0.5)
    p = layered_plug_parameters("l2", growth=1.3)
    assert (p.layer_height, p.in_plane_size, p.growth, p.level) == (0.03, 0.063, 1.3, "l2")
    assert layered_plug_parameters(None) == LayeredPlugParameters()
