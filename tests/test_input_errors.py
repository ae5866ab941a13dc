"""Bad input is refused with an error that names the problem, before any solve."""

import numpy as np
import pytest
from dolfinx import mesh
from mpi4py import MPI

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.errors import InputError
from cartilage_fem.geometry import check_mesh, create_box, read_gmsh
from cartilage_fem.materials import (
    Composition,
    ConstantPermeability,
    FRPVESMaterial,
    NeoHookeanMatrix,
    StrainDependentPermeability,
)
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.studies.confined_compression import confined_column, stress_relaxation
from cartilage_fem.time_stepping import TimeStepping


@pytest.fixture
def column(comm):
    return confined_column(comm, cells_z=2)


def make_problem(domain, conditions, **kwargs):
    return BiphasicProblem(domain, NeoHookeanMatrix(), ConstantPermeability(), conditions, **kwargs)


@pytest.mark.parametrize("boundary", ["lid", 99])
def test_unknown_facet_tag(column, boundary):
    with pytest.raises(InputError, match=str(boundary)):
        make_problem(column, stress_relaxation(-0.1) + [bc.Drained(boundary)])


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda: ConstantPermeability(-1e-3), "permeability k"),
        (lambda: ConstantPermeability(0.0), "permeability k"),
        (lambda: StrainDependentPermeability(alpha=-1.0), "alpha"),
        (lambda: StrainDependentPermeability(n_f0=1.2), "n_f0"),
        (lambda: NeoHookeanMatrix(shear_modulus=-0.5), "shear_modulus"),
        (lambda: NeoHookeanMatrix(shear_modulus=float("nan")), "shear_modulus"),
        (lambda: NeoHookeanMatrix(n_s0=0.0), "n_s0"),
    ],
)
def test_nonphysical_material_parameters(make, message):
    with pytest.raises(InputError, match=message):
        make()


def test_a_two_dimensional_mesh_is_refused(comm):
    with pytest.raises(InputError, match="3-D"):
        check_mesh(mesh.create_unit_square(comm, 2, 2))


def test_a_tangled_hexahedron_is_refused():
    domain = create_box(MPI.COMM_SELF, (1.0, 1.0, 1.0), (1, 1, 1), "hexahedron")
    x = domain.mesh.geometry.x
    corner = np.argmin(np.linalg.norm(x, axis=1))  # the vertex at the origin
    x[corner] = [0.9, 0.9, 0.9]  # pushed through the cell past its centre
    with pytest.raises(InputError, match="inverted"):
        check_mesh(domain.mesh)


@pytest.mark.mpi
def test_a_tangled_cell_is_refused_on_every_rank_also_by_ranks_without_cells():
    # one cell on N ranks: the others own none, and must still take part in the check
    domain = create_box(MPI.COMM_WORLD, (1.0, 1.0, 1.0), (1, 1, 1), "hexahedron")
    assert domain.mesh.comm.allgather(domain.mesh.topology.index_map(3).size_local).count(0) >= 1
    x = domain.mesh.geometry.x
    origin = np.flatnonzero(np.linalg.norm(x, axis=1) < 1e-12)
    x[origin] = [0.9, 0.9, 0.9]  # as above, on the rank that has the vertex
    with pytest.raises(InputError, match="1 inverted"):
        check_mesh(domain.mesh)


def test_a_flattened_tetrahedron_is_refused():
    domain = create_box(MPI.COMM_SELF, (1.0, 1.0, 1.0), (1, 1, 1), "tetrahedron")
    domain.mesh.geometry.x[:, 2] = 0.0  # every cell flat
    with pytest.raises(InputError, match="degenerate"):
        check_mesh(domain.mesh)


@pytest.mark.parametrize("dt", [0.0, -1.0])
def test_time_step_must_be_positive(column, dt):
    with pytest.raises(InputError, match="time step"):
        TimeStepping(dt_initial=dt)
    problem = make_problem(column, stress_relaxation(-0.1))
    with pytest.raises(InputError, match="time step"):
        problem.set_time(1.0, dt)


def test_a_broken_mesh_file_is_refused(comm, tmp_path):
    path = tmp_path / "broken.msh"
    if comm.rank == 0:
        path.write_text("$MeshFormat\n4.1 0 8\n$EndMeshFormat\n$Nodes\nthis is not a mesh\n")
    comm.barrier()
    with pytest.raises(InputError, match="broken.msh"):
        read_gmsh(path, comm)
    with pytest.raises(InputError, match="does not exist"):
        read_gmsh(tmp_path / "missing.msh", comm)


def test_a_composition_on_another_quadrature_rule_is_refused(comm):
    domain = create_box(comm, (1.0, 1.0, 1.0), (1, 1, 1))
    material = FRPVESMaterial(Composition.uniform(domain.mesh, 2, 0.8, 0.1, 0.1), None)
    with pytest.raises(InputError, match="quadrature degree 2"):
        BiphasicProblem(domain, material, material.permeability(), [])
