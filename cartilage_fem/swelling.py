"""Free swelling in saline: the pre-step that starts every study from osmotic equilibrium.

The Eq. 9 composition describes the *swollen* tissue (Wilson et al.). The mesh is the stress-free
reference state, so its composition is back-computed: after the tissue swells to J(X),

  n_f0 = 1 + J (n_f,eq - 1),   c_F0 = c_F,eq (n_f0 - 1 + J) / n_f0          (docs/model.md)

and since J depends on n_f0 and c_F0, swelling and back-computation alternate until the swollen
fluid fraction matches Eq. 9 everywhere [choice: start of every study]. With
given_composition="reference" the composition is taken as that of the stress-free mesh instead,
and the tissue simply swells.

Equilibrium is reached with one very long backward-Euler step per load level (the fluid pressure
relaxes to the bath's, the fibril dashpots relax), the fixed charges ramped up from zero.
"""

import logging
from dataclasses import dataclass

import numpy as np
from dolfinx import fem

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.errors import ConvergenceError, InputError
from cartilage_fem.kinematics import current_fluid_fraction, volume_ratio
from cartilage_fem.materials.base import OsmoticSolid
from cartilage_fem.parallel import function_range, global_max, owned_values
from cartilage_fem.problem import LOADS
from cartilage_fem.profiling import stage

logger = logging.getLogger(__name__)

GIVEN_COMPOSITIONS = ("swollen", "reference")


@dataclass(frozen=True)
class SwellingResult:
    """What the pre-step reached.

    Attributes:
        iterations: swelling / back-computation passes.
        fluid_fraction_error: max ``|n_f(J) - n_f,eq|`` at the quadrature points (-).
        volume_ratio_range: (min, max) of J in the swollen state (-).
        solid_report: what the solid reports at the swollen state (e.g. its damage), or None.
    """

    iterations: int  # swelling / back-computation passes
    fluid_fraction_error: float  # max |n_f(J) - n_f,eq| at the quadrature points
    volume_ratio_range: tuple[float, float]  # min, max J of the swollen state
    solid_report: object = None  # what the solid reports at the swollen state (e.g. its damage)


def solve_equilibrium(problem, *, load_steps: int = 4, equilibrium_dt: float = 1.0e7,
                      settling_steps: int = 2) -> None:
    """Drained equilibrium of problem.solid (an OsmoticSolid), the fixed charges ramped from 0 to 1.

    The charges rise in load_steps (halved on failure), then settling_steps more long steps at
    full load follow: each divides what is left of the fluid pressure by ~ dt k H_A / L^2, so that the
    state is the equilibrium to roundoff.

    Args:
        problem: a BiphasicProblem whose solid is an OsmoticSolid, with a drained face.
        load_steps: equal increments of the fixed charges from 0 to 1.
        equilibrium_dt: the backward-Euler step of each load level (s).
        settling_steps: further steps at full load.

    Raises:
        ConvergenceError: a load increment fails even below 0.1 % of the fixed charges.
    """
    loads = list(np.linspace(0.0, 1.0, load_steps + 1)[1:]) + [1.0] * settling_steps
    done = 0.0
    while loads:
        target = loads[0]
        problem.solid.set_osmotic_loading(target)
        problem.set_time(0.0, equilibrium_dt)
        with stage("Newton"):  # every Newton solve is in this phase, its assemblies nested in it
            result = problem.solve()
        if result.converged and problem.state_error() is None:
            problem.commit()
            done = loads.pop(0)
            logger.debug("  swelling: fixed charges at %.0f %%, Newton %d", 100 * target, result.iterations)
            continue
        problem.restore()
        if target - done < 1e-3:
            raise ConvergenceError(f"free swelling did not converge at {target:.1%} of the fixed charges")
        loads.insert(0, 0.5 * (done + target))


def swell_to_equilibrium(problem, conditions=None, *, given_composition: str = "swollen",
                         tolerance: float = 1e-8, max_iterations: int = 20) -> SwellingResult:
    """Swell a problem whose solid has fixed charges (an OsmoticSolid) to equilibrium in the bath.

    Args:
        problem: a BiphasicProblem built with the loading conditions.
        conditions: the supports and drained faces while swelling (e.g. without the loading
            platen); default: the problem's own. Afterwards the problem's conditions are
            restored and its prescribed displacements are measured from the swollen state.
        given_composition: "swollen" (default): the solid's composition is that of the swollen
            tissue (Eq. 9), and the reference composition is back-computed so that swelling
            reaches it; "reference": it is the composition of the stress-free mesh, kept as
            given.
        tolerance: the largest ``|n_f - n_f,eq|`` accepted by the back-computation.
        max_iterations: swelling / back-computation passes at most.

    Returns:
        The passes made, the fluid-fraction error and the range of J of the swollen state, and
        what the solid reports there (SwellingResult).

    Raises:
        InputError: a solid without fixed charges (not an OsmoticSolid), an unknown
            given_composition, or no drained face while swelling.
        ConvergenceError: free swelling did not converge, or the back-computation did not within
            max_iterations passes.
    """
    solid = problem.solid
    if not isinstance(solid, OsmoticSolid):
        raise InputError(f"free swelling needs a solid with fixed charges (an OsmoticSolid), got "
                         f"{type(solid).__name__}")
    if given_composition not in GIVEN_COMPOSITIONS:
        raise InputError(f"given_composition must be one of {GIVEN_COMPOSITIONS}, got {given_composition!r}")
    loading = problem.boundary_conditions
    if conditions is not None:
        problem.use_conditions(conditions)
    if not any(isinstance(c, bc.Drained) for c in problem.boundary_conditions):
        raise InputError("free swelling needs a drained face: fluid must be able to enter the tissue")
    with stage("free swelling"):
        return _swell(problem, solid, conditions, loading, given_composition, tolerance, max_iterations)


def _swell(problem, solid, conditions, loading, given_composition, tolerance, max_iterations) -> SwellingResult:
    """Equilibrium and back-computation passes (swell_to_equilibrium, its checks done)."""
    composition = solid.composition
    target_n_f = composition.fluid_fraction.x.array.copy()
    target_c_F = composition.fixed_charge_density.x.array.copy()
    Q = composition.fluid_fraction.function_space
    J = fem.Function(Q)
    J_of_state = volume_ratio(problem.deformation_gradient)
    J_expr = fem.Expression(J_of_state, Q.element.interpolation_points)
    n_f_expr = fem.Expression(current_fluid_fraction(J_of_state, composition.fluid_fraction),
                              Q.element.interpolation_points)
    n_f = fem.Function(Q)
    comm = problem.domain.mesh.comm

    solve_equilibrium(problem)
    for iteration in range(1, max_iterations + 1):
        n_f.interpolate(n_f_expr)
        owned = owned_values(n_f)
        error = global_max(comm, np.abs(owned - target_n_f[: owned.size]), empty=0.0)
        logger.debug("swelling pass %d: max |n_f - n_f,eq| = %.2e", iteration, error)
        if given_composition == "reference" or error < tolerance:
            break
        J.interpolate(J_expr)
        n_f0 = 1.0 + J.x.array * (target_n_f - 1.0)
        composition.set_values(fluid_fraction=n_f0, fixed_charge_density=target_c_F * (n_f0 - 1.0 + J.x.array) / n_f0)
        solve_equilibrium(problem, load_steps=1)
    else:
        raise ConvergenceError(f"swelling back-computation did not converge in {max_iterations} passes "
                               f"(max |n_f - n_f,eq| = {error:.2e})")
    if conditions is not None:
        problem.use_conditions([c for c in loading if not isinstance(c, LOADS)])
    problem.measure_displacements_from_current_state()
    J.interpolate(J_expr)
    problem.t.value = 0.0
    report = solid.at_swollen_state(problem.deformation_gradient)
    return SwellingResult(iteration, error, function_range(J), report)
