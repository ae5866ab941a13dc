"""The same problem on N ranks and on 1 rank gives the same answer (run under `mpiexec -n 2`).

Reference: the serial solution, computed inside the same test on MPI.COMM_SELF. With a direct
solver and Newton converged to 1e-10, the two may differ only by roundoff and the last Newton
correction: < 1e-8 relative.
"""

import numpy as np
import pytest
from mpi4py import MPI

from cartilage_fem.boundary_conditions import ramp
from cartilage_fem.materials import NeoHookeanMatrix, StrainDependentPermeability
from cartilage_fem.parallel import evaluate_at_points
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.studies.confined_compression import confined_column, stress_relaxation
from cartilage_fem.time_stepping import TimeStepping, run


def reaction_history(comm):
    problem = BiphasicProblem(
        confined_column(comm, width=0.4, cells_z=6, cells_xy=2, cell_type="tetrahedron"),
        NeoHookeanMatrix(0.7722, 0.2),
        StrainDependentPermeability(),
        stress_relaxation(ramp(-0.1, 10.0)),
    )
    forces, pressures = [], []

    def record(info):
        forces.append(problem.boundary_force("top", 2))
        pressures.append(evaluate_at_points(problem.pressure, [[0.2, 0.2, 0.3]])[0])

    # growth 1: the same steps on every communicator, whatever Newton does
    run(problem, 20.0, TimeStepping(dt_initial=1.0, growth=1.0), on_step=record)
    return np.array(forces), np.array(pressures), problem.domain.mesh.topology.index_map(3).size_local


@pytest.mark.mpi
def test_reaction_history_is_independent_of_the_number_of_ranks():
    world = MPI.COMM_WORLD
    forces_n, pressures_n, local_cells = reaction_history(world)
    assert world.allreduce(int(local_cells > 0), op=MPI.SUM) == world.size  # really distributed
    forces_1, pressures_1, _ = reaction_history(MPI.COMM_SELF)
    assert forces_n.size == 20 and forces_n[-1] < 0
    assert np.max(np.abs(forces_n / forces_1 - 1)) < 1e-8
    assert np.max(np.abs(pressures_n - pressures_1)) < 1e-8 * np.max(np.abs(pressures_1))


def full_model_history(comm):
    from cartilage_fem.geometry.quarter_cylinder import quarter_cylinder
    from cartilage_fem.materials.composition import Composition, depth_from_coordinate
    from cartilage_fem.materials.fibres import FibreNetwork
    from cartilage_fem.materials.frpves import FRPVESMaterial
    from cartilage_fem.studies.unconfined_compression import free_swelling, unconfined_compression
    from cartilage_fem.swelling import swell_to_equilibrium

    domain = quarter_cylinder(comm, 0.5, 0.5, 0.2)
    depth = depth_from_coordinate(domain.mesh, surface=0.5, bone=0.0)
    material = FRPVESMaterial(Composition.from_depth(depth, 4), FibreNetwork.arcade(depth))
    problem = BiphasicProblem(domain, material, material.permeability(), unconfined_compression(ramp(-0.02, 1.0)))
    swell_to_equilibrium(problem, free_swelling(), tolerance=1e-10)
    forces = [problem.boundary_force("top", 2)]
    run(problem, 1.0, TimeStepping(dt_initial=0.2, growth=1.0),
        on_step=lambda info: forces.append(problem.boundary_force("top", 2)))
    return np.array(forces)


@pytest.mark.mpi
def test_full_model_is_independent_of_the_number_of_ranks():
    # Free swelling (fibres, Donnan, Eq. 8; top in the bath), then the platen compresses 4 % in 5 steps.
    forces_n = full_model_history(MPI.COMM_WORLD)
    forces_1 = full_model_history(MPI.COMM_SELF)
    # the first entry is the platen force in the free-swollen state: zero up to roundoff
    assert forces_n.size == 6 and forces_n[-1] < forces_n[1] < 0
    assert np.max(np.abs(forces_n - forces_1)) < 1e-8 * np.max(np.abs(forces_1))
