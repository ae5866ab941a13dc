"""Newton's method on a finite-strain step converges quadratically (consistent UFL tangent).

Reference: for an exact Jacobian, ||r_{k+1}|| <= C ||r_k||^2 near the solution, i.e. the
convergence order log(r_{k+1}/r_k) / log(r_k/r_{k-1}) tends to 2.
"""

import numpy as np

from cartilage_fem.materials import NeoHookeanMatrix, StrainDependentPermeability
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.studies.confined_compression import confined_column, stress_relaxation


def test_newton_converges_quadratically_on_a_large_compression_step(comm):
    # One 20 % compression step from rest, 3-D tetrahedral mesh, Eq. 2 + Eq. 8: strongly nonlinear.
    # Full Newton steps (no line search) so the iteration itself is what is measured.
    problem = BiphasicProblem(
        confined_column(comm, width=0.5, cells_z=4, cells_xy=2, cell_type="tetrahedron"),
        NeoHookeanMatrix(0.7722, 0.2),
        StrainDependentPermeability(),
        stress_relaxation(-0.2),
        petsc_options={"snes_linesearch_type": "basic", "snes_rtol": 1e-14, "snes_atol": 1e-13},
    )
    problem.set_time(1.0e4, 1.0e4)  # dt >> consolidation time (~600 s): a nearly drained step
    result = problem.solve()
    r = result.residuals
    print("Newton residual norms:", " ".join(f"{x:.3e}" for x in r))
    assert result.converged
    assert 4 <= r.size <= 10
    # r[0] is mostly the not-yet-imposed platen displacement (lifted in the first solve), so the
    # order is measured from r[1] on; residuals below 1e-13 are at roundoff for this problem.
    useful = r[1:][r[1:] > 1e-13]
    orders = np.log(useful[2:] / useful[1:-1]) / np.log(useful[1:-1] / useful[:-2])
    constants = useful[1:] / useful[:-1] ** 2
    print("observed orders:", np.round(orders, 2), "r_k+1 / r_k^2:", np.round(constants, 3))
    assert orders.size >= 1 and orders.min() > 1.8
    assert constants.max() < 10 * constants.min()  # one constant C in r_k+1 <= C r_k^2
    assert r[-1] < 1e-12 * r[0]
