"""Reusing an LU factorisation as GMRES's preconditioner (NewtonSolver factorisation_reuse) does
not change Newton's iterates.

Reference: Newton's method with a factorisation of every Jacobian, on the same problem. GMRES
solves each Newton system to 1e-10 relative, so the iterates agree to about that (measured: the
residual histories to 1e-9 relative down to 1e-10 of the first; the states to ~1e-13 mm).
"""

import numpy as np
import pytest

from cartilage_fem.errors import InputError
from cartilage_fem.materials import NeoHookeanMatrix, StrainDependentPermeability
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.studies.confined_compression import confined_column, stress_relaxation
from cartilage_fem.time_stepping import TimeStepping, run

# the states of two Newton runs whose linear solves differ by 1e-10 relative, on ~0.1 mm
STATE_TOLERANCE = 1e-9


def compression(comm, reuse, top_displacement=-0.2, lag=1, **options):
    return BiphasicProblem(
        confined_column(comm, width=0.5, cells_z=4, cells_xy=2, cell_type="tetrahedron"),
        NeoHookeanMatrix(0.7722, 0.2),
        StrainDependentPermeability(),
        stress_relaxation(top_displacement),
        petsc_options={"snes_linesearch_type": "basic", **options},
        factorisation_lag=lag, factorisation_reuse=reuse,
    )


def one_large_step(comm, reuse, lag=1, **options):
    # one 20 % compression step from rest, drained: strongly nonlinear, the platen lifted in the
    # first residual
    problem = compression(comm, reuse, lag=lag, **options)
    problem.set_time(1.0e4, 1.0e4)
    return problem, problem.solve()


def test_one_factorisation_serves_every_iteration_of_a_large_step(comm):
    newton_problem, newton = one_large_step(comm, None)
    problem, reused = one_large_step(comm, 30)
    print("residuals:", " ".join(f"{r:.3e}" for r in reused.residuals),
          "factorisations:", problem.newton.factorisations)
    assert newton.converged and reused.converged
    assert reused.iterations == newton.iterations >= 3
    significant = newton.residuals > 1e-10 * newton.residuals[0]
    np.testing.assert_allclose(reused.residuals[significant], newton.residuals[significant], rtol=1e-6)
    assert problem.newton.factorisations == 1
    assert np.abs(problem.w.x.array - newton_problem.w.x.array).max() < STATE_TOLERANCE


def test_a_lag_factorises_at_the_first_and_every_lag_th_iteration(comm):
    _, newton = one_large_step(comm, None)
    problem, lagged = one_large_step(comm, None, lag=2)
    assert lagged.iterations == newton.iterations
    significant = newton.residuals > 1e-10 * newton.residuals[0]
    np.testing.assert_allclose(lagged.residuals[significant], newton.residuals[significant], rtol=1e-6)
    assert problem.newton.factorisations == (newton.iterations + 1) // 2


def test_a_ramp_keeps_newtons_history_with_fewer_factorisations(comm):
    # the platen ramped over 10 steps, then relaxation: the factorisation is kept across steps
    forces, counts = [], []
    for reuse in (None, 30):
        problem = compression(comm, reuse, lambda t: -0.05 * min(t / 100.0, 1.0))
        history = []
        steps = run(problem, 400.0, TimeStepping(dt_initial=10.0, dt_max=40.0),
                    on_step=lambda info: history.append(problem.boundary_force("top", 2)))
        forces.append(np.array(history))
        counts.append((sum(s.newton_iterations for s in steps), problem.newton.factorisations))
        print(f"factorisation_reuse {reuse}: {len(steps)} steps, Newton iterations and factorisations {counts[-1]}")
    assert forces[0].shape == forces[1].shape
    assert np.abs(forces[1] - forces[0]).max() < 1e-8 * np.abs(forces[0]).max()
    assert counts[1][0] == counts[0][0]  # Newton's iterations
    assert counts[1][1] < 0.3 * counts[1][0]


def test_a_solve_whose_reused_factorisation_fails_is_repeated_with_new_ones(comm):
    # GMRES limited to 2 iterations cannot solve the second Newton system with the first
    # iteration's factorisation: the solve fails, and is repeated from its initial guess with a
    # factorisation at every iteration (then 1 GMRES iteration each), taking Newton's path; so
    # is the next solve (here of the converged state again: one forced iteration).
    _, newton = one_large_step(comm, None)
    problem, result = one_large_step(comm, 1000, ksp_max_it=2)
    assert result.converged
    assert result.iterations > newton.iterations
    np.testing.assert_allclose(result.residuals, newton.residuals, rtol=1e-6, atol=1e-10 * newton.residuals[0])
    # the next solve factorises at every iteration too, the one after it reuses again
    for fresh in (True, False):
        before = problem.newton.factorisations
        again = problem.solve()
        assert again.converged
        assert (problem.newton.factorisations - before == again.jacobians) is fresh


@pytest.mark.parametrize("reuse, lag, message", [(0, 1, "factorisation_reuse"), (-3, 1, "factorisation_reuse"),
                                                 (None, 0, "lag"), (10, 3, "choose one")])
def test_impossible_reuse_rules_are_refused(comm, reuse, lag, message):
    with pytest.raises(InputError, match=message):
        compression(comm, reuse, lag=lag)
