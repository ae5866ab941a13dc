"""The chord method (NewtonSolver jacobian_reuse) solves the same equations as Newton's method.

Reference: Newton's method on the same problem. Both stop at the same residual tolerance
(snes_rtol 1e-10 relative to the first residual), so their converged states differ by at most
what that residual allows; on these problems ||u|| ~ 0.1 mm and the differences are ~1e-12 mm.
"""

import numpy as np
import pytest

from cartilage_fem.errors import InputError
from cartilage_fem.materials import NeoHookeanMatrix, StrainDependentPermeability
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.studies.confined_compression import confined_column, stress_relaxation
from cartilage_fem.time_stepping import TimeStepping, run

# A state tolerance: 1e-10 of the first residual on problems of ~1e2 dofs and ~0.1 mm
# displacements; measured differences are 1e-13 to 1e-11.
STATE_TOLERANCE = 1e-8


def compression(comm, jacobian_reuse, top_displacement=-0.2, **options):
    return BiphasicProblem(
        confined_column(comm, width=0.5, cells_z=4, cells_xy=2, cell_type="tetrahedron"),
        NeoHookeanMatrix(0.7722, 0.2),
        StrainDependentPermeability(),
        stress_relaxation(top_displacement),
        petsc_options={"snes_linesearch_type": "basic", **options},
        jacobian_reuse=jacobian_reuse,
    )


def test_a_chord_step_reaches_newtons_state_with_fewer_jacobians(comm):
    # One 20 % compression step from rest (strongly nonlinear, the platen lifted in the first
    # residual), drained: Newton's method against the chord method with c = 0.5.
    states, results = [], []
    for reuse in (None, 0.5):
        problem = compression(comm, reuse)
        problem.set_time(1.0e4, 1.0e4)
        results.append(problem.solve())
        states.append(problem.w.x.array.copy())
    newton, chord = results
    print("Newton:", newton.iterations, "iterations,", newton.jacobians, "Jacobians; chord:",
          chord.iterations, "iterations,", chord.jacobians, "Jacobians; residuals",
          " ".join(f"{r:.2e}" for r in chord.residuals))
    assert newton.converged and chord.converged
    assert newton.jacobians == newton.iterations
    assert chord.jacobians < chord.iterations
    assert np.abs(states[1] - states[0]).max() < STATE_TOLERANCE


def test_chord_steps_keep_a_jacobian_across_steps_and_follow_newtons_history(comm):
    # A ramp of the platen over 10 steps, then relaxation: every chord step starts from the last
    # step's Jacobian; the reaction history must be Newton's.
    forces, jacobians = [], []
    for reuse in (None, 0.3):
        problem = compression(comm, reuse, lambda t: -0.05 * min(t / 100.0, 1.0))
        history = []
        steps = run(problem, 400.0, TimeStepping(dt_initial=10.0, dt_max=40.0),
                    on_step=lambda info: history.append(problem.boundary_force("top", 2)))
        forces.append(np.array(history))
        jacobians.append(problem.newton.assembled_jacobians)
        print(f"jacobian_reuse {reuse}: {len(steps)} steps, {sum(s.newton_iterations for s in steps)} "
              f"iterations, {problem.newton.assembled_jacobians} Jacobians")
    assert forces[0].shape == forces[1].shape
    assert np.abs(forces[1] - forces[0]).max() < 1e-8 * np.abs(forces[0]).max()
    assert jacobians[1] < 0.6 * jacobians[0]


def test_a_failing_chord_solve_is_repeated_with_newtons_method(comm):
    # With c = 0.99 the chord method keeps a Jacobian that barely contracts; within 6 iterations
    # it does not reach 1e-10 on the 20 % step (it takes 25 and more), so the solve must fall
    # back to Newton's method from the same initial guess, take Newton's iterations, and report
    # the work of both attempts.
    problem = compression(comm, 0.99, snes_max_it=6)
    problem.set_time(1.0e4, 1.0e4)
    result = problem.solve()
    reference = compression(comm, None, snes_max_it=6)
    reference.set_time(1.0e4, 1.0e4)
    newton = reference.solve()
    assert newton.converged
    assert result.converged
    assert result.iterations == 6 + newton.iterations
    np.testing.assert_allclose(result.residuals, newton.residuals, rtol=1e-8)
    assert np.abs(problem.w.x.array - reference.w.x.array).max() < STATE_TOLERANCE


@pytest.mark.parametrize("reuse", [0.0, 1.0, -0.5])
def test_a_contraction_outside_0_1_is_refused(comm, reuse):
    with pytest.raises(InputError, match="contraction"):
        compression(comm, reuse)
