"""Terzaghi consolidation under a step load (docs/verification.md §1), small strain, constant k.

A column of height H = 1 mm, drained on top, sealed base and walls, loaded at t = 0+ by q.
Reference: Terzaghi (1925) series (reference_solutions), c_v = k H_A, T = c_v t / H^2.
"""

import numpy as np
from reference_solutions import terzaghi_consolidation, terzaghi_pressure

from cartilage_fem.materials import ConstantPermeability, NeoHookeanMatrix, neo_hookean_lame_parameters
from cartilage_fem.parallel import evaluate_at_points
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.studies.confined_compression import confined_column, creep
from cartilage_fem.time_stepping import TimeStepping, run

G, N_S0, K = 1.0 / 3.0, 0.5, 1.0e-3  # H_A = G (2 + n_s0/(1 - n_s0)) = 1 MPa, c_v = 1e-3 mm^2/s
Q = 1.0e-4  # MPa: strain 1e-4, so finite-strain effects (O(strain)) are far below the tolerance
TIME_FACTORS = [0.01, 0.05, 0.1, 0.2, 0.5, 1.0]


def consolidation_errors(comm, cells_z, dt_initial, dt_max):
    mu, lam = neo_hookean_lame_parameters(G, N_S0)
    H_A = lam + 2 * mu
    width = 0.1
    problem = BiphasicProblem(
        confined_column(comm, width=width, cells_z=cells_z),
        NeoHookeanMatrix(G, N_S0),
        ConstantPermeability(K),
        creep(-Q),
    )
    centre = width / 2
    errors = []

    def compare(info):
        if not info.is_output_time:
            return
        T = info.t * K * H_A
        p_mid, p_base = evaluate_at_points(problem.pressure, [[centre, centre, 0.5], [centre, centre, 0.0]])
        settlement = -evaluate_at_points(problem.displacement, [[centre, centre, 1.0]])[0, 2]
        errors.append([
            p_mid / Q - terzaghi_pressure(0.5, T),
            p_base / Q - terzaghi_pressure(1.0, T),
            settlement / (Q / H_A) - terzaghi_consolidation(T),
        ])

    run(problem, 1.0 / (K * H_A), TimeStepping(dt_initial, dt_max=dt_max),
        output_times=[T / (K * H_A) for T in TIME_FACTORS], on_step=compare)
    return np.abs(errors)


def test_terzaghi_pressure_and_settlement(comm):
    # Backward Euler dominates the error: halving h and all time steps together halves it
    # (measured max |error| in p/q and U: 8 cells 1.26e-2 / 5.7e-3; 16 cells 7.9e-3 / 4.0e-3;
    # 32 cells 4.3e-3 / 2.6e-3). The 16-cell run must be within 1 % of the series, as the
    # linear references promise, and clearly better than the 8-cell run.
    coarse = consolidation_errors(comm, cells_z=8, dt_initial=0.5, dt_max=20.0)
    fine = consolidation_errors(comm, cells_z=16, dt_initial=0.25, dt_max=10.0)
    assert fine.shape == (len(TIME_FACTORS), 3)
    assert fine.max() < 1.0e-2
    # convergence, leaving out the undrained instant T = 0.01 where both runs are near exact
    assert coarse[1:, :2].max() > 1.4 * fine[1:, :2].max()
