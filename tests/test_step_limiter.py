"""The Newton step limiter that keeps J - n_s0 > 0 (solver.FractionToBoundary).

References: for a homogeneous compression u = (0, 0, -e z) of a unit cube, J(lambda) = 1 - e lambda
along the step, so the step the rule allows is known in closed form; and the drained equilibrium of
a confined column under a compressive traction T solves sigma_zz(J) = -T with Eq. 2 written by hand
(reference_solutions), found here by bisection.
"""

import numpy as np
import pytest
from reference_solutions import neo_hookean_uniaxial_strain_stress
from scipy.optimize import brentq

from cartilage_fem.errors import InputError
from cartilage_fem.materials import NeoHookeanMatrix, StrainDependentPermeability
from cartilage_fem.parallel import evaluate_at_points
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.solver import FractionToBoundary
from cartilage_fem.studies.confined_compression import confined_column, creep

G, N_S0 = 0.7722, 0.2  # Table 1 matrix modulus, n_f0 = 0.8
PERMEABILITY = StrainDependentPermeability(alpha=0.1767, n_f0=1 - N_S0)


def unit_cube_problem(comm):
    return BiphasicProblem(confined_column(comm, height=1.0, width=1.0, cells_z=1), NeoHookeanMatrix(G, N_S0),
                           PERMEABILITY)


@pytest.mark.parametrize("strain, expected", [
    (0.5, 1.0),    # J = 0.5 at the full step: margin 0.3 >= 0.1 x 0.8, the step is kept
    (0.95, 0.5),   # the rule 0.8 - 0.95 lam >= 0.08 allows lam <= 0.758: 1/2
    (1.5, 0.25),   # J < 0 at the full step; lam <= 0.48: 1/4
])
def test_step_is_halved_until_a_tenth_of_the_margin_is_left(comm, strain, expected):
    problem = unit_cube_problem(comm)
    limiter = problem.newton.step_limiter
    target = problem.w.copy()  # the full Newton step lands on u = (0, 0, -strain z)
    target.sub(0).interpolate(lambda x: np.vstack([0 * x[0], 0 * x[0], -strain * x[2]]))
    x = problem.w.x.petsc_vec.copy()  # u = 0, J = 1
    y = x.copy()
    y.waxpy(-1.0, target.x.petsc_vec, x)  # SNES steps to x - y
    limiter(x, y)
    assert limiter.last_step == expected
    assert y.norm() == pytest.approx(expected * target.x.petsc_vec.norm(), rel=1e-14)


def test_a_compressive_load_beyond_the_linear_range_reaches_equilibrium_in_one_solve(comm):
    # T = 2 MPa on the Eq. 2 solid: the first Newton step from J = 1 with the initial confined modulus
    # H_A = G (2 + n_s0 / (1 - n_s0)) = 1.74 MPa goes to J = 1 - 2 / 1.74 < 0, where Eq. 2 is NaN.
    # With full Newton steps (the indentation study's line search) the solve must still converge,
    # to the closed-form J. One long step: drained equilibrium (|p| < 1e-8 T, measured).
    T = 2.0

    def equilibrium_solve(limited: bool):
        problem = BiphasicProblem(confined_column(comm, width=0.2, cells_z=2), NeoHookeanMatrix(G, N_S0),
                                  PERMEABILITY, creep(-T), petsc_options={"snes_linesearch_type": "basic"})
        if not limited:
            problem.newton.snes.setLineSearchPreCheck(lambda x, y: None)  # full steps
        problem.set_time(1.0e7, 1.0e7)
        return problem, problem.solve()

    problem, result = equilibrium_solve(limited=True)
    assert result.converged
    expected = brentq(lambda J: neo_hookean_uniaxial_strain_stress(J, G, N_S0)[0] + T, N_S0 + 1e-12, 1.0,
                      xtol=1e-15)
    J = 1.0 + evaluate_at_points(problem.displacement, [[0.1, 0.1, 1.0]])[0, 2]  # homogeneous: J = 1 + u_z(top)
    assert J == pytest.approx(expected, abs=1e-9)  # Newton tolerance 1e-10 on a ~1 MPa residual
    assert expected < 0.6  # far beyond the linear range
    # the control: without the limiter the same solve fails
    _, unlimited = equilibrium_solve(limited=False)
    assert not unlimited.converged


def test_fraction_outside_the_unit_interval_is_refused(comm):
    problem = unit_cube_problem(comm)
    with pytest.raises(InputError, match="fraction to the boundary"):
        FractionToBoundary(problem.solid.compaction_margin(problem.deformation_gradient), problem.w, np.zeros((1, 3)), fraction=1.0)
