"""Unconfined compression of a biphasic cylinder against Armstrong, Lai & Mow (1984).

The problem of benchmarks/unconfined_compression.py (the peer comparison,
studies.unconfined_compression.ArmstrongTest): radius 1 mm, E = 1 MPa,
nu = 0.15, k = 1e-3 mm^4/(N s), ramp to 1e-4 axial strain over 100 s, hold to 2000 s, frictionless
sealed platens, drained side; the standard compressible neo-Hookean solid (linear at this strain),
290 steps (100 of 1 s, then growing geometrically). The quarter cylinder is one layer of Q2/Q1
hexahedra with curved geometry on a structured O-grid.

Measured max errors of the platen force over all steps, relative to the peak (reached at the end
of the ramp, where the errors are largest): level 1 (3 hexahedra, 185 DOFs) 8.45e-3, level 2 (12,
587 DOFs) 2.41e-3, level 3 1.20e-3, level 4 7.7e-4; level 3 with twice the steps 1.05e-3 (the
time-discretisation share is ~1e-4). Runs in ~7 s with the kernels cached, ~17 s compiling them.
"""

import numpy as np
import pytest
from reference_solutions import armstrong_laplace_force, armstrong_ramp_force, armstrong_step_coefficients

from cartilage_fem.studies.unconfined_compression import ArmstrongTest, armstrong_problem, platen_forces

A, E, NU, K, EPS, T0 = 1.0, 1.0, 0.15, 1.0e-3, 1.0e-4, 100.0


def talbot(transform, t, M=32):
    """Inverse Laplace transform at t > 0 by the fixed Talbot contour (Abate & Valkó 2004)."""
    r = 2 * M / (5 * t)
    theta = np.arange(1, M) * np.pi / M
    cot = 1 / np.tan(theta)
    s = r * theta * (cot + 1j)
    sigma = theta + (theta * cot - 1) * cot
    return r / M * (0.5 * (transform(r) * np.exp(r * t)).real
                    + np.sum((np.exp(t * s) * transform(s) * (1 + 1j * sigma)).real))


def test_armstrong_series_matches_numerical_laplace_inversion():
    # F = pi a^2 eps/t0 [R(t) - R(t - t0)], R = L^-1[E_app(s) / s^2]: measured agreement 6e-11.
    def R(t):
        return talbot(lambda s: armstrong_laplace_force(s, A, E, NU, K) / s**2, t) if t > 0 else 0.0

    times = np.array([0.5, 10.0, 50.0, 100.0, 101.0, 150.0, 500.0, 2000.0])
    inverted = [np.pi * A**2 * EPS / T0 * (R(t) - R(t - T0)) for t in times]
    series = armstrong_ramp_force(times, A, E, NU, K, EPS, T0, n_roots=4000)
    assert np.allclose(inverted, series, rtol=1e-9, atol=0)


def test_armstrong_limits():
    mu = E / (2 * (1 + NU))
    _, B = armstrong_step_coefficients(E, NU, n_roots=4000)
    assert E + B.sum() == pytest.approx(3 * mu, rel=1e-4)  # instantaneous: incompressible, 3 mu
    assert armstrong_laplace_force(1e12, A, E, NU, K).real == pytest.approx(3 * mu, rel=1e-5)
    # equilibrium: E eps pi a^2 (Hooke's law, drained)
    assert armstrong_ramp_force(1e7, A, E, NU, K, EPS, T0) == pytest.approx(E * EPS * np.pi, rel=1e-12)
    peak = armstrong_ramp_force(T0, A, E, NU, K, EPS, T0)
    assert peak / (E * EPS * np.pi) == pytest.approx(1.21220, abs=1e-5)  # measured; the peak is at t0
    assert armstrong_ramp_force(T0 + 1, A, E, NU, K, EPS, T0) < peak


def test_force_history_against_armstrong_1984(comm):
    test = ArmstrongTest()
    times = test.step_times()
    reference = armstrong_ramp_force(times, A, E, NU, K, EPS, T0)
    errors = {}
    for cells in (1, 2):
        forces, _ = platen_forces(armstrong_problem(comm, cells, test=test), times)
        errors[str(cells)] = np.max(np.abs(forces - reference)) / np.max(reference)
    assert errors["2"] < 3.0e-3
    assert errors["1"] > 2.5 * errors["2"]  # converging (measured 3.5x)
