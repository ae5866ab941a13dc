"""Donnan osmotic pressure of the fixed charges (Eq. 7).

   dpi = phi_int R T sqrt(c_F^2 + 4 (gamma_ext/gamma_int)^2 c_ext^2) - 2 phi_ext R T c_ext

c_F: fixed charge density of the extrafibrillar fluid in the current state (mEq/ml), c_ext the
bath's salt concentration. Coefficient models (FRPVESParameters.osmotic_model)::

  "ideal"     phi_int = phi_ext = 1, gamma_ext/gamma_int = 1 (ideal Donnan)
  "constant"  phi_int, phi_ext, gamma_ext/gamma_int constants (default 0.93, 0.93, 1)
  "activity"  c_F-dependent phi_int and gamma_int (Huyghe/Wilson lineage, see activity_osmotic_pressure)

The osmotic pressure is a property of the fluid's ions, not of the solid: damage leaves it alone.
"""

import ufl


def donnan_osmotic_pressure(c_F, c_ext, RT, phi_int=1.0, phi_ext=1.0, activity_ratio=1.0):
    """Eq. 7 (MPa for c in mEq/ml and RT in MPa per mEq/ml).

    Args:
        c_F: the fixed charge density of the extrafibrillar fluid in the current state (mEq/ml).
        c_ext: the bath's salt concentration (mEq/ml).
        RT: R T (MPa per mEq/ml, FRPVESParameters.RT).
        phi_int: the internal osmotic coefficient (-).
        phi_ext: the external osmotic coefficient (-).
        activity_ratio: gamma_ext / gamma_int (-).

    Returns:
        The osmotic pressure difference dpi (MPa).
    """
    return phi_int * RT * (c_F**2 + 4.0 * activity_ratio**2 * c_ext**2) ** 0.5 - 2.0 * phi_ext * RT * c_ext


def current_fixed_charge_density(J, c_F0, n_f0):
    """c_F = c_F0 n_f0 / (n_f0 - 1 + J): the charges stay with the solid, the fluid volume changes.

    Args:
        J: the volume ratio (-).
        c_F0: the fixed charge density in the reference state (mEq/ml).
        n_f0: the fluid fraction in the reference state (-).

    Returns:
        c_F (mEq/ml).
    """
    return c_F0 * n_f0 / (n_f0 - 1.0 + J)


# Mobile-ion activity fit gamma_MM(c) = A exp(-B c^n) + D (c: salt concentration, mEq/ml), and the
# polyion-mobile ion corrections gamma_PM = exp(-K X), phi_PM = 1 - K X with X = c_F/(c_F + c_tot),
# K = 0.5 x 0.99 (Manning-type; constants as used in public Wilson-lineage UMATs, which cite
# Wilson et al. 2005/2007 and Schroeder et al. 2007).
ACTIVITY_FIT = (0.3507, 3.1211, 0.506, 0.6447)  # A, B, n, D
POLYION_FACTOR = 0.5 * 0.99  # K
MOBILE_OSMOTIC_COEFFICIENT = 0.93  # phi_MM (and phi_ext)
# The fixed point contracts 30-50 times per iteration: with 10, dpi is within 1e-14 (relative) of
# the converged value for 0.05 <= c_F <= 0.5 mEq/ml and 3e-11 at 0.01 (Eq. 9: 0.035-0.175). Not
# more: from 12 on, FFCx's compilation of the Jacobian blows up (one P2 cell: 10 iterations 4 s
# and 0.16 GB, 12 more than 6 min and 7 GB; the indentation study never finished compiling).
FIXED_POINT_ITERATIONS = 10


def mobile_ion_activity(c):
    """gamma_MM(c): mean activity coefficient of NaCl at concentration c (mEq/ml).

    Args:
        c: the salt concentration (mEq/ml).

    Returns:
        gamma_MM (-), A exp(-B c^n) + D with ACTIVITY_FIT.
    """
    A, B, n, D = ACTIVITY_FIT
    return A * ufl.exp(-B * c**n) + D


def activity_osmotic_pressure(c_F, c_ext, RT, iterations=FIXED_POINT_ITERATIONS):
    """Eq. 7 with c_F-dependent coefficients [choice, from public Wilson-lineage code]:

    gamma_ext = gamma_MM(c_ext); iterate from the ideal gamma_ext/gamma_int = 1:
      c_tot = sqrt(c_F^2 + 4 (gamma_ext/gamma_int)^2 c_ext^2),  X = c_F / (c_F + c_tot),
      gamma_int = gamma_MM(c_tot / 2) exp(-K X);

    then phi_int = phi_MM (1 - K X), phi_ext = phi_MM, and dpi = RT (phi_int c_tot - 2 phi_ext c_ext).
    The fixed point is unrolled a fixed number of times so that UFL can differentiate it; it
    contracts fast (see FIXED_POINT_ITERATIONS).

    Args:
        c_F: the fixed charge density in the current state (mEq/ml).
        c_ext: the bath's salt concentration (mEq/ml).
        RT: R T (MPa per mEq/ml).
        iterations: the fixed-point iterations unrolled.

    Returns:
        dpi (MPa).
    """
    gamma_ext = mobile_ion_activity(c_ext)
    ratio = 1.0
    for _ in range(iterations):
        c_tot = (c_F**2 + 4.0 * ratio**2 * c_ext**2) ** 0.5
        X = c_F / (c_F + c_tot)
        ratio = gamma_ext / (mobile_ion_activity(0.5 * c_tot) * ufl.exp(-POLYION_FACTOR * X))
    c_tot = (c_F**2 + 4.0 * ratio**2 * c_ext**2) ** 0.5
    X = c_F / (c_F + c_tot)
    phi_int = MOBILE_OSMOTIC_COEFFICIENT * (1.0 - POLYION_FACTOR * X)
    return RT * (phi_int * c_tot - 2.0 * MOBILE_OSMOTIC_COEFFICIENT * c_ext)


def osmotic_pressure(J, c_F0, n_f0, parameters):
    """Eq. 7 for the deformed mixture with the coefficient model chosen in parameters.

    Args:
        J: the volume ratio (-).
        c_F0: the fixed charge density in the reference state (mEq/ml).
        n_f0: the fluid fraction in the reference state (-).
        parameters: FRPVESParameters (osmotic_model, c_ext, T and the coefficients).

    Returns:
        dpi (MPa).
    """
    c_F = current_fixed_charge_density(J, c_F0, n_f0)
    p = parameters
    if p.osmotic_model == "ideal":
        return donnan_osmotic_pressure(c_F, p.external_concentration, p.RT)
    if p.osmotic_model == "constant":
        return donnan_osmotic_pressure(c_F, p.external_concentration, p.RT, p.internal_osmotic_coefficient,
                                       p.external_osmotic_coefficient, p.activity_coefficient_ratio)
    return activity_osmotic_pressure(c_F, p.external_concentration, p.RT)

