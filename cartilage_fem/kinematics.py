"""Finite-strain kinematics of the mixture in the reference (total Lagrangian) configuration."""

import ufl


def deformation_gradient(u):
    """F = I + Grad u."""
    return ufl.Identity(len(u)) + ufl.grad(u)


def volume_ratio(F):
    """J = det F: current over reference volume of the mixture."""
    return ufl.det(F)


def left_cauchy_green(F):
    """b = F F^T."""
    return F * F.T


def right_cauchy_green(F):
    """C = F^T F."""
    return F.T * F


def current_fluid_fraction(J, n_f0):
    """n_f = (n_f0 - 1 + J) / J: fluid volume per unit current mixture volume.

    Both constituents are intrinsically incompressible, so all volume change J is fluid gained or
    lost: the solid keeps its reference volume n_s0 = 1 - n_f0 per unit reference volume.
    """
    return (n_f0 - 1.0 + J) / J


def nominal_stress(sigma, F):
    """First Piola–Kirchhoff stress P = J sigma F^-T (what the reference-configuration weak form needs)."""
    return ufl.det(F) * sigma * ufl.inv(F).T
