"""Step control: Newton's extrapolated initial guess and the damage-rate step prediction.

Both change how a step is found, not the equations it solves. References:
- extrapolation: the same run started from the last state (the second method); on a fixed step
  sequence the converged states agree to the Newton tolerance, and the solver needs fewer
  iterations;
- prediction: a homogeneous stretch at a constant rate, where the damage at the end is Eq. 11 of
  the final log stretch whatever the steps (damage depends on the history's maximum only); with
  prediction the steps stay within max_increment and fewer attempts are rejected.
"""

import numpy as np
import pytest
import ufl
from dolfinx import fem
from test_finite_strain import compressed_column

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.errors import InputError
from cartilage_fem.geometry import create_box
from cartilage_fem.materials import DamageParameters
from cartilage_fem.materials.composition import Composition
from cartilage_fem.materials.damage import Damage, damage_from_history
from cartilage_fem.materials.fibres import FibreNetwork
from cartilage_fem.materials.frpves import FRPVESMaterial
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.time_stepping import TimeStepping, run


def test_extrapolation_changes_newtons_path_not_the_solution(comm):
    # finite-strain confined compression to 20 %, ramp over 10 s, 20 fixed steps of 0.5 s
    runs = {}
    for extrapolate in (False, True):
        problem = compressed_column(comm, "hexahedron", 0.8)
        forces = []
        steps = run(problem, 10.0, TimeStepping(dt_initial=0.5, growth=1.0, extrapolate=extrapolate),
                    on_step=lambda info, p=problem, f=forces: f.append(p.boundary_force("top", 2)))
        runs[extrapolate] = (np.array([s.t for s in steps]), np.array(forces),
                             sum(s.newton_iterations for s in steps))
    (t0, f0, n0), (t1, f1, n1) = runs[False], runs[True]
    np.testing.assert_allclose(t1, t0, rtol=1e-14)
    # Newton converges each to snes_atol 1e-14 (N/mm^2 scale): the states agree far below 1e-9
    np.testing.assert_allclose(f1, f0, rtol=1e-9)
    assert n1 < n0  # measured: 35 against 41


def stretched_bar(comm, target_increment):
    """A bar stretched uniformly along its fibres at 0.12 / s to lambda = 1.12 (a damaging rate:
    dD/dt ~ 2.6 / s at the onset), steps starting at 1/24 s and growing by 1.5 after easy steps."""
    domain = create_box(comm, (1.0, 0.2, 0.2), (4, 1, 1), "hexahedron")
    composition = Composition.uniform(domain.mesh, 4, 0.8, 0.6, 0.0)
    depth = fem.Function(fem.functionspace(domain.mesh, ("Lagrange", 1)))
    fibres = FibreNetwork.arcade(depth, split_line=ufl.as_vector([1.0, 0.0, 0.0]))
    damage = Damage(DamageParameters(length=None, target_increment=target_increment))
    material = FRPVESMaterial(composition, fibres, damage=damage)
    conditions = [bc.Displacement("x0", component=0), bc.Displacement("y0", component=1),
                  bc.Displacement("bottom", component=2), bc.Displacement("x1", lambda t: 0.12 * t, component=0),
                  bc.Drained("y1"), bc.Drained("top")]
    problem = BiphasicProblem(domain, material, material.permeability(), conditions)
    increments = []
    steps = run(problem, 1.0, TimeStepping(dt_initial=1 / 24),
                on_step=lambda info: increments.append(damage.last_increment))
    return damage, steps, np.array(increments)


def test_damage_rate_prediction_avoids_rejected_steps(comm):
    expected = damage_from_history(np.log(1.12), 0.06, 0.22)  # fibres along x at the end
    rejected = {}
    for target in (None, 0.5):
        damage, steps, increments = stretched_bar(comm, target)
        D = damage.D.x.array.reshape(-1, damage.num_fibres + 1)
        assert D[:, 0].max() == pytest.approx(expected, rel=1e-6)
        assert D[:, 0].min() == pytest.approx(expected, rel=1e-6)
        assert increments.max() <= damage.parameters.max_increment
        rejected[target] = sum(s.rejected_newton_iterations for s in steps)
    assert rejected[None] > 0
    # measured: 9 rejected iterations against 19 (the accepted ones rise, 66 against 54: the
    # target keeps the steps below the bound)
    assert rejected[0.5] < 0.75 * rejected[None]


def test_the_prediction_is_the_step_that_reaches_the_target():
    damage = Damage(DamageParameters(max_increment=0.1, target_increment=0.5, snapback_time_step=1e-4))
    damage.last_increment = 0.2  # twice the bound: half the step, times the target 0.5
    assert damage.next_step_limit(0.01) == pytest.approx(0.0025, rel=1e-14)
    damage.last_increment = 0.0  # no damage growth: no limit
    assert damage.next_step_limit(0.01) == np.inf
    damage.last_increment = 1.0  # never below the snap-back step
    assert damage.next_step_limit(1e-4) == pytest.approx(1e-4)


@pytest.mark.parametrize("target", [0.0, 1.5, -0.1])
def test_a_target_increment_outside_0_1_is_refused(target):
    with pytest.raises(InputError, match="target_increment"):
        DamageParameters(target_increment=target)
