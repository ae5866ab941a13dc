"""Newton's convergence test does not depend on the units of the load.

Reference: a scaling law. A bar whose moduli are multiplied by 2e4 and its permeability divided
by 2e4 obeys the same equations with forces and pressures multiplied by 2e4 (the mass balance
is unchanged), so Newton's iterates are the same and a criterion free of units takes as many
iterations at both moduli, and the reactions scale by 2e4. The fixed absolute tolerance this
replaces (snes_atol = 1e-11 N) stalled at the stiff modulus, at the residual's roundoff, with a
line-search failure (DIVERGED_LINE_SEARCH), whose reason every failure path must name.
"""

import pytest

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.errors import ConvergenceError
from cartilage_fem.geometry import create_box
from cartilage_fem.materials import ConstantPermeability, NeoHookeanMatrix
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.time_stepping import TimeStepping, run

STIFF = 2.0e4  # MPa, the user's bar of issue 25


def bar(comm, modulus, petsc_options=None):
    # 2 x 2 x 20 mm, symmetry planes x = 0, y = 0, on the bottom; the top pressed down by a
    # compressive strain of 1e-7 per second: tiny increments, whose first residual times
    # snes_rtol lies below the stiff bar's roundoff, so the absolute floor decides
    conditions = [bc.Displacement("x0", component=0), bc.Displacement("y0", component=1),
                  bc.Displacement("bottom", component=2),
                  bc.Displacement("top", lambda t: -2.0e-6 * t, component=2),
                  bc.Drained("x1"), bc.Drained("y1")]
    return BiphasicProblem(create_box(comm, (2.0, 2.0, 20.0), (2, 2, 10), "hexahedron"),
                           NeoHookeanMatrix(modulus / 3.0, 0.2), ConstantPermeability(0.1 / modulus),
                           conditions, petsc_options=petsc_options)


def steps(problem, count=2):
    results = []
    for k in range(1, count + 1):
        problem.set_time(float(k), 1.0)
        results.append(problem.solve())
        assert results[-1].converged, results[-1]
        problem.commit()
    return results, problem.boundary_force("top", 2)


def test_a_bar_converges_in_the_same_iterations_at_any_modulus(comm):
    soft, soft_force = steps(bar(comm, 1.0))
    stiff, stiff_force = steps(bar(comm, STIFF))
    assert [r.iterations for r in stiff] == [r.iterations for r in soft]
    # the scaling law to far within the Newton tolerance (the floor is 2e-14 of the reference
    # force, ~1e-7 of these reactions)
    assert stiff_force / soft_force == pytest.approx(STIFF, rel=1e-6)


def test_a_stalled_newton_names_the_line_search_failure(comm):
    # a fixed absolute tolerance below the stiff bar's roundoff (~1e-11 N): ||F|| stalls there and
    # the backtracking line search, allowed no step below 1e-2, fails (without that bound it creeps
    # on by 1e-5 per iteration to the iteration limit)
    problem = bar(comm, STIFF, petsc_options={"snes_atol": 1.0e-13, "snes_linesearch_minlambda": 1.0e-2})
    assert problem.newton.fixed_atol and problem.newton.absolute_tolerance == 1.0e-13
    problem.set_time(1.0, 1.0)
    result = problem.solve()
    assert result.reason == -6 and not result.converged
    assert "reason=DIVERGED_LINE_SEARCH (-6)" in repr(result)
    problem.restore()  # the same step through the time stepper: its error names the reason
    with pytest.raises(ConvergenceError, match=r"DIVERGED_LINE_SEARCH \(-6\)"):
        run(problem, 1.0, TimeStepping(dt_initial=1.0, dt_min=1.0, extrapolate=False))
