"""Closed-form references for the verification tests (independent of the package's code).

Sources: Terzaghi (1925), series as in Verruijt, Soil Mechanics; Mow, Kuei, Lai & Armstrong (1980),
J Biomech Eng 102:73, ramp solution of confined compression; Armstrong, Lai & Mow (1984),
J Biomech Eng 106:165, unconfined compression (derived afresh in armstrong_step_coefficients);
Eq. 2 of Párraga Quiroga et al. (2017) evaluated by hand for a homogeneous deformation.
"""

import numpy as np

N_TERMS = 2000


def terzaghi_pressure(z_over_H, T):
    """p/q at distance z from the drained face in a layer of height H, time factor T = c_v t / H^2."""
    m = np.arange(N_TERMS)
    M = (2 * m + 1) * np.pi / 2
    return float(np.sum(2 / M * np.sin(M * z_over_H) * np.exp(-M**2 * T)))


def terzaghi_consolidation(T):
    """Degree of consolidation U(T) = settlement / final settlement."""
    m = np.arange(N_TERMS)
    M = (2 * m + 1) * np.pi / 2
    return float(1 - np.sum(2 / M**2 * np.exp(-M**2 * T)))


def mow_ramp_stress(t, t0, tau):
    """sigma / (H_A eps0) for confined compression ramped linearly to eps0 at t0, then held
    (tau = h^2 / (H_A k)). Compression negative."""

    def ramp(s):
        if s <= 0:
            return 0.0
        # sum_n (1 - e^(-n^2 pi^2 s/tau)) / (n^2 pi^2), with sum_n 1/(n^2 pi^2) = 1/6 taken exactly:
        # the remaining series decays like a Gaussian in n, so truncation error is nil.
        n = np.arange(1, N_TERMS + 1)
        series = 1 / 6 - np.sum(np.exp(-(n**2) * np.pi**2 * s / tau) / (n**2 * np.pi**2))
        return -(s / t0 + 2 * tau / t0 * series)

    return ramp(t) - ramp(t - t0)


def neo_hookean_uniaxial_strain_stress(stretch, G, n_s0):
    """(sigma_axial, sigma_lateral) of Eq. 2 for F = diag(1, 1, stretch), by hand."""
    J = stretch
    lnJ = np.log(J)
    vol = -(G / 6) * (lnJ / J) * (-4 + 3 * n_s0 / (J - n_s0) * (J * lnJ / (J - n_s0) - 2))
    return vol + G / J * (stretch**2 - J ** (2 / 3)), vol + G / J * (1 - J ** (2 / 3))


def armstrong_roots(poisson_ratio, n_roots=400):
    """The first n_roots positive roots alpha_n of J1(x) - C x J0(x) = 0, C = (1 - nu)/(1 - 2 nu).

    The poles of the unconfined-compression solution (armstrong_laplace_force). C > 1 for
    0 < nu < 0.5, so f(x) = J1(x)/x - C J0(x) starts at 1/2 - C < 0 and has exactly one root
    between consecutive zeros of J1 (where f = -C J0 alternates in sign): each is bracketed and
    found by bisection.
    """
    from scipy.optimize import brentq
    from scipy.special import j0, j1, jn_zeros

    C = (1 - poisson_ratio) / (1 - 2 * poisson_ratio)

    def f(x):
        return j1(x) / x - C * j0(x)

    edges = np.concatenate([[1e-12], jn_zeros(1, n_roots)])
    return np.array([brentq(f, lo, hi, xtol=1e-14, maxiter=200)
                     for lo, hi in zip(edges[:-1], edges[1:])])


def armstrong_laplace_force(s, radius, E, nu, k):
    """Laplace transform of the axial force per unit axial strain of a unit step, F(s)/(pi a^2),
    i.e. the modulus E_app(s) = mu (3 H_A I0(x) - 8 mu I1(x)/x) / (H_A I0(x) - 2 mu I1(x)/x),
    x = a sqrt(s / (H_A k)), for the force-over-strain transfer function (multiply by the
    transform of the strain history).

    Derivation (linear biphasic mixture, frictionless platens, drained side r = a): radial
    equilibrium gives p = H_A (e - e(a)) with e the volumetric strain, mass balance then makes e
    diffuse with c = H_A k, e = A I0(beta r); the traction-free side fixes A. Its limits are the
    incompressible instantaneous modulus 3 mu (s -> oo) and E (s -> 0). Complex s allowed.
    """
    from scipy.special import ive

    mu = E / (2 * (1 + nu))
    H = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    x = radius * np.sqrt(np.asarray(s, dtype=complex) / (H * k))
    i0, i1x = ive(0, x), ive(1, x) / x  # the common factor e^|Re x| cancels
    return mu * (3 * H * i0 - 8 * mu * i1x) / (H * i0 - 2 * mu * i1x)


def armstrong_step_coefficients(E, nu, n_roots=400):
    """(alpha_n, B_n) of the step response E_app(t) = E + sum_n B_n exp(-alpha_n^2 H_A k t / a^2).

    The residues of armstrong_laplace_force / s at s_n = -alpha_n^2 H_A k / a^2 (armstrong_roots):
    B_n = 4 mu^2 H_A / (H_A^2 alpha_n^2 - 4 mu (H_A - mu)); E + sum B_n = 3 mu (t = 0+).
    """
    mu = E / (2 * (1 + nu))
    H = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    alpha = armstrong_roots(nu, n_roots)
    return alpha, 4 * mu**2 * H / (H**2 * alpha**2 - 4 * mu * (H - mu))


def armstrong_ramp_force(t, radius, E, nu, k, strain, t0, n_roots=400):
    """Axial platen force (N, compressive positive) of unconfined compression of a biphasic
    cylinder (Armstrong, Lai & Mow 1984) ramped linearly to the axial strain `strain` at t0 and
    held; t a number or array (s).

    The step response E_app(t) (armstrong_step_coefficients) integrated over the ramp and
    superposed: F = pi a^2 strain / t0 [R(t) - R(t - t0)], R(t) = E t + sum_n B_n tau_n
    (1 - exp(-t/tau_n)) for t > 0, tau_n = a^2 / (alpha_n^2 H_A k). The series' terms fall like
    n^-4, so 400 roots leave < 1e-9 of the peak.
    """
    H = E * (1 - nu) / ((1 + nu) * (1 - 2 * nu))
    alpha, B = armstrong_step_coefficients(E, nu, n_roots)
    tau = radius**2 / (alpha**2 * H * k)
    t = np.asarray(t, dtype=float)

    def R(s):
        s = np.maximum(s, 0.0)[..., None]
        return E * s[..., 0] + np.sum(B * tau * -np.expm1(-s / tau), axis=-1)

    return np.pi * radius**2 * strain / t0 * (R(t) - R(t - t0))
