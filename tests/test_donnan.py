"""Donnan osmotic pressure (Eq. 7) and the fixed charge density of the deformed mixture.

References: Eq. 7 evaluated by hand,
  dpi = phi_int RT sqrt(c_F^2 + 4 (gamma_ext/gamma_int)^2 c_ext^2) - 2 phi_ext RT c_ext,
for the ideal model against docs/verification.md §4 (RT = 2.477572 MPa per mEq/ml, T = 298 K) and for the
package default ("constant", phi = 0.93, T = 293 K); the "activity" model against an independent
brentq solve of its fixed point (constants re-typed here from the docstring of
activity_osmotic_pressure); c_F = c_F0 n_f0 / (n_f0 - 1 + J) by hand.
"""

import dataclasses
import math

import numpy as np
import pytest
from dolfinx import fem, mesh
from mpi4py import MPI
from scipy.optimize import brentq

from cartilage_fem.errors import InputError
from cartilage_fem.materials.donnan import (
    activity_osmotic_pressure,
    current_fixed_charge_density,
    donnan_osmotic_pressure,
    osmotic_pressure,
)
from cartilage_fem.materials.parameters import TABLE_1, FRPVESParameters

C_EXT = 0.15  # mEq/ml (0.15 M NaCl)
RT_298 = 2.477572  # MPa per mEq/ml (docs/verification.md §4)
RT_293 = 8.3145 * 293.0e-3  # = 2.4361485, the package default (T = 293 K, R = 8.3145 J/(mol K))


def ideal_dpi(c_F, RT, c_ext=C_EXT):
    return RT * (math.sqrt(c_F**2 + 4.0 * c_ext**2) - 2.0 * c_ext)


def activity_dpi(c_F, RT, c_ext=C_EXT):
    """Independent reference for the "activity" model: its fixed point solved by brentq.

    gamma_MM(c) = 0.3507 exp(-3.1211 c^0.506) + 0.6447, K = 0.495, phi_MM = phi_ext = 0.93;
    r = gamma_ext/gamma_int solves r = gamma_MM(c_ext) / (gamma_MM(c_tot/2) exp(-K X)) with
    c_tot = sqrt(c_F^2 + 4 r^2 c_ext^2), X = c_F/(c_F + c_tot); dpi = RT (phi_int c_tot - 2 phi_ext c_ext),
    phi_int = phi_MM (1 - K X).
    """
    def gamma(c):
        return 0.3507 * math.exp(-3.1211 * c**0.506) + 0.6447

    def c_tot(r):
        return math.sqrt(c_F**2 + 4.0 * r**2 * c_ext**2)

    def fixed_point(r):
        X = c_F / (c_F + c_tot(r))
        return r - gamma(c_ext) / (gamma(0.5 * c_tot(r)) * math.exp(-0.495 * X))

    r = brentq(fixed_point, 0.1, 10.0, xtol=1e-15, rtol=1e-15)
    X = c_F / (c_F + c_tot(r))
    return RT * (0.93 * (1.0 - 0.495 * X) * c_tot(r) - 2.0 * 0.93 * c_ext)


@pytest.mark.parametrize("c_F, expected", [(0.0, 0.0), (0.05, 0.010253), (0.1, 0.040205), (0.2, 0.150030),
                                           (0.3, 0.307873)])
def test_ideal_donnan_pressure_matches_verification_table(c_F, expected):
    # The table is Eq. 7 rounded to 6 decimals (hand values 0.0102525, 0.0402055, 0.1500297,
    # 0.3078732); the package evaluates the same formula, so it matches the hand value to
    # rounding (measured < 1e-15 relative; asserted at 1e-13).
    assert ideal_dpi(c_F, RT_298) == pytest.approx(expected, abs=5e-7)
    dpi = donnan_osmotic_pressure(c_F, C_EXT, RT_298)
    assert dpi == pytest.approx(ideal_dpi(c_F, RT_298), rel=1e-13, abs=1e-15)


@pytest.mark.parametrize("c_F, expected", [(0.1, 0.03676592), (0.2, 0.13719479), (0.3, 0.28153492)])
def test_default_constant_model_at_293_K(c_F, expected):
    # Hand: 0.93 x 2.4361485 x (sqrt(c_F^2 + 0.09) - 0.3), rounded to 8 decimals (abs 5e-9); the
    # default parameters route there through osmotic_pressure at J = 1 (c_F = c_F0).
    p = FRPVESParameters()
    assert p.osmotic_model == "constant"
    assert p.RT == pytest.approx(RT_293, rel=1e-15)
    assert 0.93 * ideal_dpi(c_F, RT_293) == pytest.approx(expected, abs=5e-9)
    assert donnan_osmotic_pressure(c_F, C_EXT, p.RT, 0.93, 0.93, 1.0) == pytest.approx(expected, abs=5e-9)
    assert osmotic_pressure(1.0, c_F, 0.8, p) == pytest.approx(expected, abs=5e-9)


@pytest.mark.parametrize("c_F", [0.0, 0.05, 0.1, 0.2, 0.3, 0.5])
def test_activity_model_against_independent_fixed_point(c_F):
    # The package unrolls 10 fixed-point iterations (donnan.FIXED_POINT_ITERATIONS: 1e-14 for
    # 0.05 <= c_F <= 0.5); measured agreement with the brentq solution <= 1.2e-14 relative (c_F = 0.05),
    # asserted at 1e-12. c_F = 0: r = 1 and phi_int = phi_ext, so dpi = 0 (measured exactly 0.0).
    dpi = activity_osmotic_pressure(c_F, C_EXT, RT_293)
    if c_F == 0.0:
        assert dpi == pytest.approx(0.0, abs=1e-15)
    else:
        assert dpi == pytest.approx(activity_dpi(c_F, RT_293), rel=1e-12)
    if c_F == 0.2:
        assert dpi == pytest.approx(0.107, abs=5e-4)  # the known sanity value, 0.10662 MPa


def test_activity_model_lies_between_ideal_and_zero():
    # Sanity on the physics: activity corrections lower the pressure below the ideal Donnan
    # value, and it grows with c_F (measured 0.0343, 0.1066, 0.2054 against 0.0395, 0.1475, 0.3027).
    values = [activity_osmotic_pressure(c_F, C_EXT, RT_293) for c_F in (0.1, 0.2, 0.3)]
    assert np.all(np.diff(values) > 0)
    assert all(0 < v < ideal_dpi(c_F, RT_293) for v, c_F in zip(values, (0.1, 0.2, 0.3)))


@pytest.mark.parametrize("J, expected", [(0.9, 0.16 / 0.7), (1.0, 0.2), (1.25, 0.16 / 1.05)])
def test_current_fixed_charge_density(J, expected):
    # Hand: the charges c_F0 n_f0 = 0.2 x 0.8 = 0.16 stay with the solid, the fluid volume is
    # n_f0 - 1 + J: 0.7 (compressed, c_F = 0.22857), 0.8, 1.05 (swollen, c_F = 0.15238).
    assert current_fixed_charge_density(J, 0.2, 0.8) == pytest.approx(expected, rel=1e-15)


# Non-default coefficients, so that a wrong route (or a coefficient used by the wrong model) shows.
# At J = 0.9: "constant" 0.2253 MPa against ideal 0.1880, activity 0.1325; with phi_int and phi_ext
# swapped it would be 0.3138, with the ratio inverted 0.0437.
COEFFICIENTS = dict(internal_osmotic_coefficient=0.85, external_osmotic_coefficient=0.9,
                    activity_coefficient_ratio=1.2)


def expected_osmotic_pressure(model, J, c_F0, n_f0, RT):
    c_F = c_F0 * n_f0 / (n_f0 - 1.0 + J)
    if model == "ideal":
        return ideal_dpi(c_F, RT)
    if model == "constant":
        return RT * (0.85 * math.sqrt(c_F**2 + 4.0 * 1.2**2 * C_EXT**2) - 2.0 * 0.9 * C_EXT)
    return activity_dpi(c_F, RT)


@pytest.mark.parametrize("model", ["ideal", "constant", "activity"])
def test_osmotic_pressure_routes_to_the_chosen_model(model):
    # Evaluated both with Python floats and as compiled UFL with J in a fem.Constant (as
    # FRPVESMaterial uses it). Hand formulas above; measured agreement <= 1.1e-15 relative for
    # "ideal"/"constant" and <= 2.1e-15 for "activity" (vs brentq), asserted at 1e-12.
    # The "activity" model uses the default coefficients: it takes phi_int, phi_ext from its own
    # fit (phi_MM = 0.93) and ignores the *_coefficient fields [finding: parameters.py documents
    # external_osmotic_coefficient as used by "activity" too; the code does not use it].
    p = FRPVESParameters(osmotic_model=model, **({} if model == "activity" else COEFFICIENTS))
    c_F0, n_f0 = 0.2, 0.8
    msh = mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1)
    J = fem.Constant(msh, 1.0)
    expr = fem.Expression(osmotic_pressure(J, c_F0, n_f0, p), np.zeros((1, 3)))
    for J_value in (0.9, 1.0, 1.25):
        expected = expected_osmotic_pressure(model, J_value, c_F0, n_f0, p.RT)
        J.value = J_value
        compiled = expr.eval(msh, np.array([0], dtype=np.int32)).item()
        assert compiled == pytest.approx(expected, rel=1e-12)
        assert osmotic_pressure(J_value, c_F0, n_f0, p) == pytest.approx(expected, rel=1e-12)
    # the models really differ at this state, so the comparison above pins the route
    others = [expected_osmotic_pressure(m, 0.9, c_F0, n_f0, p.RT) for m in ("ideal", "constant", "activity")
              if m != model]
    assert all(abs(o / osmotic_pressure(0.9, c_F0, n_f0, p) - 1) > 0.05 for o in others)


def test_default_parameters_are_table_1():
    assert TABLE_1 == FRPVESParameters()
    assert dataclasses.replace(TABLE_1, osmotic_model="ideal").osmotic_model == "ideal"


@pytest.mark.parametrize("model", ["nonsense", "Ideal", ""])
def test_unknown_osmotic_model_is_an_input_error(model):
    with pytest.raises(InputError, match="osmotic_model"):
        FRPVESParameters(osmotic_model=model)
    with pytest.raises(InputError, match="osmotic_model"):
        dataclasses.replace(TABLE_1, osmotic_model=model)
