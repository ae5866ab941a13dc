"""Finite strain: confined compression of the Eq. 2 solid to 20 % and the J -> n_s0 barrier.

Reference: Eq. 2 evaluated by hand for F = diag(1, 1, 0.8) (reference_solutions). At drained
equilibrium the deformation is homogeneous, which Q2 and P2 represent exactly, so the FE stress
must equal the closed form to the Newton tolerance, whatever the mesh.
"""

import numpy as np
import pytest
import ufl
from dolfinx import fem, mesh
from reference_solutions import neo_hookean_uniaxial_strain_stress

from cartilage_fem.boundary_conditions import ramp
from cartilage_fem.errors import CompactionLimitError
from cartilage_fem.materials import NeoHookeanMatrix, StrainDependentPermeability, compressible_neo_hookean_stress
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.studies.confined_compression import confined_column, stress_relaxation
from cartilage_fem.time_stepping import TimeStepping, run

G, N_S0, WIDTH = 0.7722, 0.2, 0.2  # Table 1 matrix modulus, n_f0 = 0.8


def compressed_column(comm, cell_type, stretch, t_ramp=10.0):
    # alpha 1000x Table 1 shortens consolidation (tau ~ 1 s); equilibrium does not depend on k.
    problem = BiphasicProblem(
        confined_column(comm, width=WIDTH, cells_z=3, cell_type=cell_type),
        NeoHookeanMatrix(G, N_S0),
        StrainDependentPermeability(alpha=0.1767, n_f0=1 - N_S0),
        stress_relaxation(ramp(stretch - 1.0, t_ramp)),
        petsc_options={"snes_atol": 1e-14},
    )
    return problem


@pytest.mark.parametrize("cell_type", ["hexahedron", "tetrahedron"])
def test_equilibrium_stress_at_20_percent_compression(comm, cell_type):
    stretch = 0.8
    problem = compressed_column(comm, cell_type, stretch)
    run(problem, 200.0, TimeStepping(dt_initial=0.5, dt_max=lambda t: 0.5 if t < 10 else 20.0))
    axial, lateral = neo_hookean_uniaxial_strain_stress(stretch, G, N_S0)
    # current areas: the top keeps WIDTH^2; a wall is WIDTH x (stretch x height)
    assert problem.boundary_force("top", 2) / WIDTH**2 == pytest.approx(axial, rel=1e-8)
    assert problem.boundary_force("x1", 0) / (WIDTH * stretch) == pytest.approx(lateral, rel=1e-8)
    assert axial < -0.2  # a genuinely nonlinear state: the linear estimate H_A * 0.2 is 0.35 MPa


def test_stress_grows_without_bound_as_J_approaches_n_s0(comm):
    # Eq. 2's volumetric term ~ -(Gm/6)(ln J/J) 3 n_s0 J ln J/(J - n_s0)^2 as J -> n_s0:
    # the axial stress scales like (J - n_s0)^-2 and is finite for every J > n_s0.
    msh = mesh.create_unit_cube(comm, 1, 1, 1)
    stretch = fem.Constant(msh, 1.0)
    F = ufl.as_matrix([[1, 0, 0], [0, 1, 0], [0, 0, stretch]])
    expr = fem.Expression(compressible_neo_hookean_stress(F, G, N_S0)[2, 2], np.zeros((1, 3)))
    gaps = np.array([1e-2, 1e-3, 1e-4])
    values = []
    for gap in gaps:
        stretch.value = N_S0 + gap
        values.append(expr.eval(msh, np.array([0], dtype=np.int32)).item())
        assert values[-1] == pytest.approx(neo_hookean_uniaxial_strain_stress(N_S0 + gap, G, N_S0)[0], rel=1e-10)
    values = np.array(values)
    assert np.all(np.isfinite(values)) and np.all(values < 0)
    slopes = np.diff(np.log(-values)) / np.diff(np.log(gaps))
    assert slopes == pytest.approx(-2.0, abs=0.05)


def test_compression_below_solid_volume_is_a_clear_error(comm):
    # Asking for stretch 0.15 < n_s0 = 0.2 is impossible; the run must stop with an error that
    # says so (not NaN, not a silent "converged" state).
    problem = compressed_column(comm, "hexahedron", stretch=0.15, t_ramp=1.0)
    with pytest.raises(CompactionLimitError, match="n_s0"):
        run(problem, 2.0, TimeStepping(dt_initial=0.1, dt_min=1e-4))
    # the last converged state is kept and is admissible
    assert problem.state_error() is None
    assert np.all(np.isfinite(problem.w.x.array))
