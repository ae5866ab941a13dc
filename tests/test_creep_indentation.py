"""Creep indentation of a bonded layer: a sudden force is first carried undrained, at long times drained.

Reference: the elastic force of a rigid sphere on a layer bonded to a rigid base, Hertz with
Dimitriadis et al.'s (2002) thickness correction (tests/test_hertz.py, docs/verification.md §8),
solved here for the depth at a given force, at the linearised matrix's drained Poisson ratio
ν = n_s0/2 = 0.1 (E = 2G(1 + ν)) and at ν = 0.5 for the undrained mixture (its constituents are
incompressible: E_u = 3G). The layer, matrix and sphere are test_hertz's (R = 4 mm, k = 1, the
coarse mesh, where its force is within 3.5 % of the reference: the depth then within 2.5 %), but
for the top, sealed: a drained top would drain the first element layer under the contact at
once (a P1 pressure cannot resolve the boundary layer of 1e-5 s). The fluid leaves through the
bottom and the lateral face. A force of 5 mN (drained chi = 0.19, as in test_hertz) is reached
in 1e-5 s, against a consolidation time of the layer h²/(H_A k) = 0.58 s: the first step is
undrained. 40 s later (70 consolidation times) the layer is drained. Asserted: the depth within
4 % of each reference (the 2.5 % above, and what drains in 1e-5 s), and the force held to the
secant's tolerance.
"""

import numpy as np
import pytest
from scipy.optimize import brentq
from test_hertz import COARSE, G, H, K, N_S0, PENALTY, dimitriadis_bonded

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.contact import RigidSphereContact
from cartilage_fem.force_control import Depth, ForceControl, creep_history, piecewise_linear
from cartilage_fem.geometry.plug import quarter_plug
from cartilage_fem.materials import ConstantPermeability, NeoHookeanMatrix
from cartilage_fem.problem import BiphasicProblem, Discretisation
from cartilage_fem.time_stepping import TimeStepping, run

R, FORCE, RAMP, HOLD = 4.0, 0.005, 1.0e-5, 40.0


def bonded_layer_depth(force, nu):
    """The depth (mm) at which the bonded layer of Poisson ratio nu carries force (N)."""
    modulus = 2 * G * (1 + nu)

    def excess(d):
        return 4 / 3 * modulus / (1 - nu**2) * np.sqrt(R) * d**1.5 * dimitriadis_bonded(np.sqrt(R * d) / H, nu) - force

    return brentq(excess, 1e-6, 0.1 * H)


@pytest.mark.slow  # ~10 min here: 22 steps of 3-4 Newton solves on test_hertz's coarse mesh
def test_a_sudden_force_is_carried_undrained_then_drained(comm):
    depth = Depth()
    contact = RigidSphereContact("top", R, lambda t: (0.0, 0.0, H + R - depth.value), PENALTY)
    problem = BiphasicProblem(
        quarter_plug(comm, None, **COARSE), NeoHookeanMatrix(G, N_S0), ConstantPermeability(K),
        [bc.Displacement("bottom"), bc.Displacement("symmetry_x", component=0),
         bc.Displacement("symmetry_y", component=1), contact,
         bc.Drained("lateral"), bc.Drained("bottom")],  # the top sealed: no drainage at the contact
        discretisation=Discretisation(quadrature_degree=2), petsc_options={"snes_linesearch_type": "basic"})
    term = problem.contacts[0]
    undrained, drained = bonded_layer_depth(FORCE, 0.5), bonded_layer_depth(FORCE, N_S0 / 2)
    controlled = ForceControl(problem, depth, piecewise_linear(creep_history(FORCE, RAMP, HOLD)),
                              force=lambda: -4 * term.force(), slope=FORCE / undrained)
    rows = []
    run(controlled, RAMP + HOLD, TimeStepping(dt_initial=RAMP, dt_min=1e-9, growth=2.0, easy_iterations=20),
        output_times=[RAMP], on_step=lambda info: rows.append((info.t, depth.value, -4 * term.force())))
    t, d, f = np.array(rows).T
    np.testing.assert_allclose(f, FORCE, rtol=1e-5)
    assert d[0] == pytest.approx(undrained, rel=0.04)
    assert d[-1] == pytest.approx(drained, rel=0.04)
    assert d[-1] / d[0] > 1.3  # the creep itself (the references differ by 1.50 x)
