"""What a user setting up a problem of their own needs: any matrix law in the FRPVES solid, free
swelling of any solid with fixed charges, a standard neo-Hookean law, and a Newton solver that
takes loads of any size and says why it failed.

References: the free swelling of a homogeneous cube with a standard neo-Hookean matrix, whose
equilibrium n_s0 sigma(J) = dpi(c_F(J)) is solved here with scipy and checked against the value
tabulated in docs/verification.md §4 (mu = lambda = 0.5 MPa: J = 1.157634); the Lamé parameters
of E and nu in closed form; linearity of the response to a load 1e6 times smaller.
"""

import numpy as np
import pytest
from dolfinx import fem
from scipy.optimize import brentq
from setups import SYMMETRY_AND_BATH

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.errors import ConvergenceError, InputError
from cartilage_fem.geometry import create_box
from cartilage_fem.materials import (
    TABLE_1,
    Composition,
    CompressibleNeoHookean,
    ConstantPermeability,
    FRPVESMaterial,
    NeoHookeanMatrix,
)
from cartilage_fem.parallel import evaluate_at_points
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.studies.confined_compression import confined_column, creep
from cartilage_fem.swelling import swell_to_equilibrium
from cartilage_fem.time_stepping import TimeStepping, run


def test_young_poisson_gives_the_lame_parameters():
    law = CompressibleNeoHookean.from_young_poisson(1.0, 0.15)
    assert law.shear_modulus == pytest.approx(1.0 / 2.3, rel=1e-15)
    assert law.lame_lambda == pytest.approx(0.15 / (1.15 * 0.7), rel=1e-15)
    with pytest.raises(InputError, match="Poisson"):
        CompressibleNeoHookean.from_young_poisson(1.0, 0.5)


def test_a_standard_neo_hookean_matrix_swells_to_the_tabulated_equilibrium(comm):
    # docs/verification.md §4: sigma = (mu/J)(b - I) + (lambda ln J / J) I, c_F0 = 0.2 mEq/ml,
    # n_f0 = 0.8, c_ext = 0.15 mEq/ml, ideal Donnan at 298 K; mu = lambda = 0.5 MPa for the
    # mixture, i.e. 0.5 / n_s0 for the matrix, which the solid weighs by n_s0.
    n_f0, c_F0, mu = 0.8, 0.2, 0.5
    n_s0 = 1 - n_f0
    parameters = TABLE_1.with_overrides({"osmotic_model": "ideal", "temperature": 298.0})
    domain = create_box(comm, (1.0, 1.0, 1.0), (1, 1, 1), "hexahedron")
    composition = Composition.uniform(domain.mesh, 4, n_f0, 0.0, c_F0)
    material = FRPVESMaterial(composition, None, parameters, matrix=CompressibleNeoHookean(mu / n_s0, mu / n_s0))
    problem = BiphasicProblem(domain, material, material.permeability(), SYMMETRY_AND_BATH)
    swell_to_equilibrium(problem, given_composition="reference")

    RT, c = parameters.RT, parameters.external_concentration

    def residual(J):
        c_F = c_F0 * n_f0 / (n_f0 - 1 + J)
        return (mu * (J ** (2 / 3) - 1) + mu * np.log(J)) / J - RT * (np.sqrt(c_F**2 + 4 * c**2) - 2 * c)

    J = brentq(residual, 1.0 + 1e-12, 3.0, xtol=1e-15)
    corner = evaluate_at_points(problem.displacement, [[1.0, 1.0, 1.0]])[0]
    assert 1.0 + corner == pytest.approx(np.full(3, J ** (1 / 3)), rel=1e-9)
    # the tabulated value used R = 8.314 J/(mol K) (we use 8.3145): 6e-5 in RT, 1e-5 in J
    assert J == pytest.approx(1.157634, rel=2e-5)


def test_the_default_matrix_is_eq2_given_explicitly(comm):
    domain = create_box(comm, (1.0, 1.0, 1.0), (1, 1, 1), "tetrahedron")
    composition = Composition.uniform(domain.mesh, 4, 0.8, 0.3, 0.1)
    default = FRPVESMaterial(composition, None)
    explicit = FRPVESMaterial(composition, None, matrix=NeoHookeanMatrix(TABLE_1.matrix_shear_modulus,
                                                                        composition.solid_fraction))
    F = np.array([[1.05, 0.02, 0.0], [0.0, 0.97, 0.01], [0.03, 0.0, 1.02]])
    stresses = []
    for i, material in enumerate((default, explicit)):
        problem = BiphasicProblem(domain, material, material.permeability(), [bc.Displacement("bottom")],
                                  prefix=f"matrix{i}_")
        problem.w.sub(0).interpolate(lambda x: (F - np.eye(3)) @ x)
        expr = fem.Expression(material.cauchy_stress(problem.deformation_gradient),
                              composition.fluid_fraction.function_space.element.interpolation_points)
        stresses.append(expr.eval(domain.mesh, np.array([0], dtype=np.int32)))
    assert np.abs(stresses[0]).max() > 0.01
    np.testing.assert_allclose(stresses[1], stresses[0], rtol=1e-14, atol=1e-16)


def test_free_swelling_refuses_a_solid_without_fixed_charges(comm):
    problem = BiphasicProblem(create_box(comm, (1.0, 1.0, 1.0), (1, 1, 1)), NeoHookeanMatrix(),
                              ConstantPermeability(), SYMMETRY_AND_BATH)
    with pytest.raises(InputError, match="OsmoticSolid"):
        swell_to_equilibrium(problem)


def settlement_after_one_step(comm, stress):
    problem = BiphasicProblem(confined_column(comm, cells_z=4), NeoHookeanMatrix(1 / 3, 0.5),
                              ConstantPermeability(1e-3), creep(stress))
    problem.set_time(10.0, 10.0)
    result = problem.solve()
    assert result.converged
    return -evaluate_at_points(problem.displacement, [[0.1, 0.1, 1.0]])[0, 2], result.iterations


def test_a_load_below_the_absolute_tolerance_still_moves_the_body(comm):
    # 1e-12 MPa on the 0.04 mm^2 platen: a first residual of ~1e-14, below snes_atol (1e-11).
    # Newton must still take its step; the response is linear, so it scales with the load.
    small, iterations = settlement_after_one_step(comm, -1e-12)
    reference, _ = settlement_after_one_step(comm, -1e-6)
    assert iterations >= 1
    assert small / 1e-12 == pytest.approx(reference / 1e-6, rel=1e-5)


def test_a_failed_step_names_the_snes_reason(comm):
    problem = BiphasicProblem(confined_column(comm, cells_z=2), NeoHookeanMatrix(1 / 3, 0.5),
                              ConstantPermeability(1e-3), creep(-0.2), petsc_options={"snes_max_it": 1})
    with pytest.raises(ConvergenceError, match="DIVERGED_MAX_IT"):
        run(problem, 1.0, TimeStepping(dt_initial=1.0, dt_min=0.6))
