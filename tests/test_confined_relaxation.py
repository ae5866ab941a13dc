"""Confined-compression stress relaxation after a ramp (docs/verification.md §2), small strain.

Reference: Mow, Kuei, Lai & Armstrong (1980) ramp solution (reference_solutions.mow_ramp_stress),
H_A = 1 MPa, k = 1e-3 mm^4/(N s), h = 1 mm (tau = 1000 s), ramp to eps0 at t0 = 100 s, then hold.
eps0 = 1e-3 instead of the table's 1e-2: the reference is linear and Eq. 2's nonlinearity is O(eps0).
(The spec's table lists ramp values 5e-4 below the exact series, from truncating it; the hold
values agree. We sum the series with its 1/6 limit taken exactly.)
"""

import numpy as np
import pytest
from reference_solutions import mow_ramp_stress, neo_hookean_uniaxial_strain_stress

from cartilage_fem.boundary_conditions import ramp
from cartilage_fem.materials import ConstantPermeability, NeoHookeanMatrix, neo_hookean_lame_parameters
from cartilage_fem.problem import BiphasicProblem, Discretisation
from cartilage_fem.studies.confined_compression import confined_column, stress_relaxation
from cartilage_fem.time_stepping import TimeStepping, run

G, N_S0, K, EPS0, T0 = 1.0 / 3.0, 0.5, 1.0e-3, 1.0e-4, 100.0
TIMES = [10.0, 25.0, 50.0, 100.0, 110.0, 150.0, 200.0, 300.0, 500.0, 1000.0]
WIDTH = 0.2


def axial_stress_history(comm, cells_z, cells_xy, cell_type, stepping, t_end=1000.0, times=TIMES,
                         petsc_options=None, discretisation=None):
    problem = BiphasicProblem(
        confined_column(comm, width=WIDTH, cells_z=cells_z, cells_xy=cells_xy, cell_type=cell_type),
        NeoHookeanMatrix(G, N_S0),
        ConstantPermeability(K),
        stress_relaxation(ramp(-EPS0, T0)),
        petsc_options=petsc_options,
        discretisation=discretisation or Discretisation(),
    )
    history = {}

    def record(info):
        if info.is_output_time:
            # lateral walls do not move, so the current top area is the reference one
            history[info.t] = problem.boundary_force("top", 2) / WIDTH**2

    run(problem, t_end, stepping, output_times=times, on_step=record)
    return history


def relative_errors(comm, cell_type, cells_z, dt_ramp, growth_rate, discretisation=None):
    """|sigma_FE / sigma_Mow - 1| at TIMES. Steps of dt_ramp up to the end of the ramp, then
    dt <= growth_rate (t - t0): the relaxation's time scale after the kink is t - t0."""
    mu, lam = neo_hookean_lame_parameters(G, N_S0)
    H_A = lam + 2 * mu
    tau = 1.0**2 / (H_A * K)
    stepping = TimeStepping(dt_initial=dt_ramp / 4, dt_max=lambda t: max(dt_ramp, growth_rate * (t - T0)))
    stress = axial_stress_history(comm, cells_z, 1, cell_type, stepping, discretisation=discretisation)
    reference = np.array([mow_ramp_stress(t, T0, tau) for t in TIMES])
    return np.abs(np.array([stress[t] for t in TIMES]) / (H_A * EPS0) / reference - 1)


def test_ramp_and_relaxation_against_mow_1980_hexahedra(comm):
    # Measured max relative errors over TIMES (all at t = 10 s, where the drained boundary layer
    # is sqrt(c_v t) = 0.1 mm thin), halving h and dt together:
    # 8 cells 5.8e-2, 16 cells 2.0e-2, 32 cells 8.0e-3; from t = 25 s on: 2.3e-2, 8.1e-3, 3.4e-3.
    coarse = relative_errors(comm, "hexahedron", 8, dt_ramp=2.0, growth_rate=0.1)
    fine = relative_errors(comm, "hexahedron", 16, dt_ramp=1.0, growth_rate=0.05)
    assert fine[0] < 2.5e-2
    assert fine[1:].max() < 1.0e-2
    assert coarse.max() > 2.0 * fine.max()  # the error falls at (at least) first order


def test_ramp_and_relaxation_against_mow_1980_tetrahedra(comm):
    # P2/P1 tetrahedra (six per hexahedron): within 2 % of the hexahedral errors above.
    fine = relative_errors(comm, "tetrahedron", 16, dt_ramp=1.0, growth_rate=0.05)
    assert fine[0] < 2.5e-2
    assert fine[1:].max() < 1.0e-2


def test_ramp_and_relaxation_against_mow_1980_equal_order_hexahedra(comm):
    # Q1/Q1 with 2 x 2 x 2 Gauss points, the paper's element (Abaqus C3D8P; the study's
    # displacement_degree = 1). Measured max relative errors at t = 10 s and from t = 25 s on:
    # 16 cells 2.0e-2 and 1.2e-2, 32 cells 1.1e-2 and 6.5e-3 (Q2/Q1 above: 2.0e-2 and 8.1e-3 at 16).
    q1 = Discretisation(displacement_degree=1, quadrature_degree=2)
    coarse = relative_errors(comm, "hexahedron", 16, dt_ramp=2.0, growth_rate=0.1, discretisation=q1)
    fine = relative_errors(comm, "hexahedron", 32, dt_ramp=1.0, growth_rate=0.05, discretisation=q1)
    assert fine[0] < 1.5e-2
    assert fine[1:].max() < 1.0e-2
    assert coarse.max() > 1.5 * fine.max()  # the error falls with the mesh


def test_relaxed_stress_is_aggregate_modulus_times_strain(comm):
    # The slowest mode relaxes with 4 tau / pi^2 = 405 s; backward Euler with dt <= 1000 s damps it
    # by >= 3.5x a step, so by 1e4 s the stress is the drained equilibrium to < 1e-9: H_A eps0 in
    # linear theory, and exactly Eq. 2 at stretch 1 - eps0 (homogeneous strain, which the elements
    # represent exactly, up to the Newton tolerance). The face force is
    # only 4e-6 N here, so the default absolute residual tolerance (1e-11 N) is tightened to
    # roundoff level for a 1e-7 comparison.
    stepping = TimeStepping(dt_initial=10.0, dt_max=1000.0)
    stress = axial_stress_history(comm, 4, 1, "hexahedron", stepping, t_end=10000.0, times=[10000.0],
                                  petsc_options={"snes_atol": 1e-15})
    exact = neo_hookean_uniaxial_strain_stress(1 - EPS0, G, N_S0)[0]
    mu, lam = neo_hookean_lame_parameters(G, N_S0)
    assert stress[10000.0] == pytest.approx(exact, rel=1e-7)
    assert stress[10000.0] == pytest.approx(-(lam + 2 * mu) * EPS0, rel=3 * EPS0)  # linearisation, O(eps0)
