"""One collagen fibril: the nonlinear standard linear solid of Eqs. 5-6, strain driven, and Eq. 4.

References (docs/verification.md §3, re-derived and re-checked here):
  ramp eps = r t:  P2 = E2 r (exp(S2 (r + c) t) - 1) / (r + c exp(S2 (r + c) t)),  c = E2 / eta
  step to e0:      P2 = E2 q / (1 - q),  q = (1 - exp(-S2 e0)) exp(-t / tau),  tau = eta / (E2 S2)
  P = P1 + P2,     P1 = E1 (exp(S1 eps) - 1).
Both closed forms are checked against a scipy Radau solve (rtol 1e-12) of the ODE
d(eps_v)/dt = E2 (exp(S2 (eps - eps_v)) - 1) / eta, and the docs/verification.md tables against both.
The default (exponential) update and the backward-Euler one of docs/model.md are both driven to the
closed forms; backward Euler is also checked against brentq on its own residual; Eq. 4 by hand.

The package's single-point update (the same UFL as FRPVESMaterial) is compiled once with
fem.Constant inputs and driven here step by step, storing (eps+, P2) like commit_step().
"""

import math

import numpy as np
import pytest
import ufl
from dolfinx import fem, mesh
from mpi4py import MPI
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from cartilage_fem.materials.fibril import (
    elastic_branch_stress,
    fibre_log_strain,
    fibril_cauchy_stress,
    fibril_stress,
    tensile_strain,
    viscous_branch_stress,
)
from cartilage_fem.materials.parameters import TABLE_1

E1, S1, E2, S2, ETA = TABLE_1.E1, TABLE_1.S1, TABLE_1.E2, TABLE_1.S2, TABLE_1.eta
TAU = ETA / (E2 * S2)  # 172.098 s
RATES = [0.083, 2.0]  # 1/s
RAMP_STRAINS = [0.02, 0.04, 0.06, 0.08, 0.10]
RAMP_TABLE = {  # docs/verification.md §3, P in MPa
    0.083: [29.945260, 100.091566, 264.236232, 640.902943, 1459.993184],
    2.0: [29.984656, 100.634539, 268.625011, 669.817890, 1628.395273],
}
E0 = 0.01
STEP_TIMES = [0.0, 50.0, 100.0, 500.0]
STEP_TABLE = [11.854848, 8.014417, 5.704339, 1.077160]  # and 0.675101 as t -> infinity


def elastic_stress(eps):
    return E1 * (math.exp(S1 * eps) - 1.0)


def ramp_stress(eps, rate):
    c = E2 / ETA
    growth = math.exp(S2 * (rate + c) * eps / rate)
    return elastic_stress(eps) + E2 * rate * (growth - 1.0) / (rate + c * growth)


def step_stress(t, e0=E0):
    q = (1.0 - math.exp(-S2 * e0)) * math.exp(-t / TAU)
    return elastic_stress(e0) + E2 * q / (1.0 - q)


def ode_stress(strain, t_end, t_eval):
    """P at t_eval from a Radau solve of d(eps_v)/dt = P2/eta, P2 = E2 (exp(S2 (eps - eps_v)) - 1)."""
    def viscous(t, eps_v):
        return E2 * (np.exp(S2 * (strain(t) - eps_v)) - 1.0)

    sol = solve_ivp(lambda t, y: viscous(t, y) / ETA, (0.0, t_end), [0.0], method="Radau",
                    rtol=1e-12, atol=1e-16, t_eval=t_eval)
    return np.array([elastic_stress(strain(t)) + viscous(t, y) for t, y in zip(sol.t, sol.y[0])])


class FibrilPoint:
    """The package's Eq. 5-6 update at one material point, compiled once, inputs in Constants."""

    def __init__(self, scheme):
        self.msh = mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1)
        self.eps, self.eps_old, self.P2_old, self.dt = (fem.Constant(self.msh, 0.0) for _ in range(4))
        eps = tensile_strain(self.eps)
        P1 = elastic_branch_stress(eps, E1, S1)
        P2 = viscous_branch_stress(eps, self.eps_old, self.P2_old, self.dt, E2, S2, ETA, scheme)
        self.expr = fem.Expression(ufl.as_vector([fibril_stress(P1, P2), P2, eps]), np.zeros((1, 3)))
        self.cells = np.array([0], dtype=np.int32)

    def evaluate(self, eps, eps_old, P2_old, dt):
        self.eps.value, self.eps_old.value, self.P2_old.value, self.dt.value = eps, eps_old, P2_old, dt
        return self.expr.eval(self.msh, self.cells).ravel()  # P_f, P2, eps+

    def run(self, times, strains):
        """Backward Euler from rest (t_0 = 0, eps_0 = 0) through (t_k, eps_k): P_f after each step."""
        eps_old, P2_old, stress = 0.0, 0.0, []
        for k in range(1, len(times)):
            P, P2_old, eps_old = self.evaluate(strains[k], eps_old, P2_old, times[k] - times[k - 1])
            stress.append(P)
        return np.array(stress)


@pytest.fixture(scope="module")
def fibril():
    return FibrilPoint("exponential")


@pytest.fixture(scope="module")
def backward_euler():
    return FibrilPoint("backward_euler")


def test_reference_solutions_match_the_ode_and_the_tables():
    # Radau at rtol 1e-12 and the closed forms agree to rounding (measured max 4e-15 relative for
    # the ramps, 2e-14 for the step); 1e-10 allows Radau a global error of 100 x its rtol. The
    # tables are the closed forms rounded to 6 decimals (measured max difference 4.9e-7).
    for rate in RATES:
        exact = [ramp_stress(e, rate) for e in RAMP_STRAINS]
        ode = ode_stress(lambda t, r=rate: r * t, 0.1 / rate, [e / rate for e in RAMP_STRAINS])
        assert ode == pytest.approx(exact, rel=1e-10)
        assert exact == pytest.approx(RAMP_TABLE[rate], abs=5e-7)
    exact = [step_stress(t) for t in STEP_TIMES]
    # the ODE starts just after the jump: eps_v(0+) = 0, eps = e0
    assert ode_stress(lambda t: E0, STEP_TIMES[-1], STEP_TIMES) == pytest.approx(exact, rel=1e-10)
    assert exact == pytest.approx(STEP_TABLE, abs=5e-7)
    assert step_stress(math.inf) == pytest.approx(0.675101, abs=5e-7)
    assert TAU == pytest.approx(172.098, abs=5e-4)


@pytest.mark.parametrize("eps, eps_old, P2_old, dt", [
    (1e-3, 0.0, 0.0, 1.0),        # loading from rest
    (0.05, 0.045, 10.0, 0.1),     # fast loading, P2 well up
    (0.03, 0.032, 50.0, 10.0),    # unloading: P2 drops
    (0.02, 0.02, 5.0, 100.0),     # hold: pure relaxation
    (0.0, 0.01, 2.0, 0.5),        # unloading to zero strain: P2 goes negative
])
def test_viscous_update_is_the_backward_euler_root(backward_euler, eps, eps_old, P2_old, dt):
    # dx/dt = S2 (x + E2)(deps/dt - x/eta) for x = P2 (from P2 = E2 (exp(S2 eps_e) - 1) and
    # d(eps_v)/dt = x/eta); backward Euler: R(x) = 0 below. R(-E2) < 0 and R -> +inf, so exactly one
    # root exceeds -E2 (the physical one, exp(S2 eps_e) > 0); brentq finds it to ~1e-15.
    # Measured agreement 9.4e-14 or better; the bound 1e-11 leaves room for the cancellation in
    # -b + sqrt(b^2 - 4c) (b ~ eta/(S2 dt) is much larger than the root).
    rate = (eps - eps_old) / dt

    def residual(x):
        return (x + E2) * (x - ETA * rate) + ETA / S2 * (x - P2_old) / dt

    upper = 1.0
    while residual(upper) < 0:
        upper *= 2
    x = brentq(residual, -E2, upper, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    P, P2, eps_plus = backward_euler.evaluate(eps, eps_old, P2_old, dt)
    assert P2 == pytest.approx(x, rel=1e-11, abs=1e-14)
    assert P == pytest.approx(max(elastic_stress(eps) + x, 0.0), rel=1e-11, abs=1e-14)


@pytest.mark.parametrize("rate", RATES)
def test_ramp_converges_to_closed_form_at_first_order(fibril, rate):
    # Default (exponential) scheme. Measured max relative error over e = 0.02..0.10:
    #   r = 0.083/s: n = 50 steps 5.07e-3, n = 100 2.52e-3;  r = 2.0/s: 2.36e-4, 1.17e-4
    # (ratio 2.01: first order). Richardson 2 P_100 - P_50 removes the first-order term.
    errors, stresses, exact = ramp_errors(fibril, rate, (50, 100))
    assert np.all((1.8 < errors[0] / errors[1]) & (errors[0] / errors[1] < 2.2))
    assert errors[1].max() < 3e-3
    assert 2 * stresses[1] - stresses[0] == pytest.approx(exact, rel=5e-5)


@pytest.mark.parametrize("rate", RATES)
def test_backward_euler_ramp_converges_at_first_order_but_slowly(backward_euler, rate):
    # Measured max relative error over e = 0.02..0.10 (largest at e = 0.10):
    #   r = 0.083/s: n = 3200 steps 2.55e-3, n = 6400 1.27e-3 (ratios 2.0013-2.0019)
    #   r = 2.0/s:   n = 3200 steps 3.02e-3, n = 6400 1.51e-3 (ratios 2.0019-2.0026)
    # Many steps are needed because backward Euler on P2 is first order in S2 * (strain increment):
    # in the nearly elastic limit dP2/deps = S2 (P2 + E2), whose one-step amplification is
    # 1/(1 - S2 deps) instead of exp(S2 deps) (n = 50 steps is 18-23 % off at e = 0.10).
    # Richardson extrapolation 2 P_6400 - P_3200 removes the first-order term: measured
    # agreement with the closed form 2.4e-6 (0.083/s) and 3.9e-6 (2.0/s) relative, asserted at 1e-5.
    errors, stresses, exact = ramp_errors(backward_euler, rate, (3200, 6400))
    assert np.all((1.8 < errors[0] / errors[1]) & (errors[0] / errors[1] < 2.2))
    assert errors[1].max() < 1.6e-3
    assert 2 * stresses[1] - stresses[0] == pytest.approx(exact, rel=1e-5)


def ramp_errors(model, rate, step_counts):
    """The ramp e = rate t to 0.1 in each number of steps: relative errors and stresses at
    RAMP_STRAINS against the closed form, and the closed form."""
    exact = np.array([ramp_stress(e, rate) for e in RAMP_STRAINS])
    errors, stresses = [], []
    for n in step_counts:
        times = np.linspace(0.0, 0.1 / rate, n + 1)
        P = model.run(times, rate * times)[n // 5 - 1::n // 5]
        errors.append(np.abs(P / exact - 1.0))
        stresses.append(P)
    return errors, stresses, exact


def step_history(m, h, t_load=1e-3):
    """The step to E0 as a ramp over t_load in m steps, then held with steps h to 500 s."""
    t = np.concatenate([np.linspace(0.0, t_load, m + 1), t_load + h * np.arange(1, round(500.0 / h) + 1)])
    return t, E0 * np.minimum(t / t_load, 1.0), [m - 1 + round(s / h) for s in STEP_TIMES]


def test_step_relaxation_is_exact_with_the_exponential_scheme(fibril):
    # A jump in one step is the exact elastic response and a hold is the exact relaxation, so only
    # the 1 ms loading time of step_history differs from the ideal step: measured 8.5e-6 relative
    # at most (at 0+), the same for hold steps of 1.25 s and 50 s.
    exact = np.array([step_stress(s) for s in STEP_TIMES])
    for h in (1.25, 50.0):
        t, eps, picks = step_history(1, h)
        assert fibril.run(t, eps)[picks] == pytest.approx(exact, rel=2e-5)


def test_backward_euler_step_relaxation_converges_at_first_order(backward_euler):
    # [finding] A jump in ONE step is not the exact instantaneous response: as dt -> 0 the update
    # tends to P2 = E2 S2 e0 / (1 - S2 e0) = 15.88 MPa (+42 % against E2 (exp(S2 e0) - 1) = 11.18),
    # and grows without bound once e0 >= 1/S2 = 0.0227. So the step is applied as a ramp over
    # 1 ms in m increments, then held with steps h; the closed form is compared at t_load + s.
    # Ramping over 1 ms instead of jumping shifts the reference by < 1e-5 relative (relaxation
    # rate at 0+ is 0.016/s, over ~0.5 ms).
    # [finding] t_load = 1e-6 s fails at m >= 400: b ~ eta/(S2 dt) ~ 1e12 and the + root
    # -b + sqrt(b^2 - 4c) loses ~1e-5 per step to cancellation (1.2 % off at m = 1600).
    # Measured relative errors at t = 0+, 50, 100, 500 s:
    #   m = 400, h = 1.25 s:   6.4e-4, 3.0e-3, 4.5e-3, 5.4e-3
    #   m = 800, h = 0.625 s:  3.2e-4, 1.5e-3, 2.3e-3, 2.7e-3   (ratios 1.997-2.013)
    # Richardson 2 P_fine - P_coarse: measured agreement 4e-6 to 6.3e-6 relative, asserted at 2e-5.
    errors, stresses = [], []
    exact = np.array([step_stress(s) for s in STEP_TIMES])
    for m, h in ((400, 1.25), (800, 0.625)):
        t, eps, picks = step_history(m, h)
        P = backward_euler.run(t, eps)[picks]
        errors.append(np.abs(P / exact - 1.0))
        stresses.append(P)
    ratio = errors[0] / errors[1]
    assert np.all((1.8 < ratio) & (ratio < 2.2))
    assert errors[1].max() < 3e-3
    assert 2 * stresses[1] - stresses[0] == pytest.approx(exact, rel=2e-5)


class FibreStress:
    """sigma_fib e (x) e of one fibre along a0 = e_z, for a homogeneous F held in a Constant."""

    def __init__(self, eps_old, P2_old, dt):
        self.msh = mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1)
        self.F = fem.Constant(self.msh, np.eye(3))
        a0 = ufl.as_vector([0.0, 0.0, 1.0])
        eps = tensile_strain(fibre_log_strain(self.F, a0))
        P_f = fibril_stress(elastic_branch_stress(eps, E1, S1),
                            viscous_branch_stress(eps, eps_old, P2_old, dt, E2, S2, ETA))
        self.expr = fem.Expression(fibril_cauchy_stress(self.F, a0, P_f), np.zeros((1, 3)))

    def __call__(self, F):
        self.F.value[:] = F
        return self.expr.eval(self.msh, np.array([0], dtype=np.int32)).reshape(3, 3)


@pytest.mark.parametrize("eps_old, P2_old", [(0.0, 0.0), (0.05, 30.0)])
def test_fibre_carries_no_compression(eps_old, P2_old):
    # Shortened along a0 (from rest, or from a stretched, stressed state): eps+ = 0, P1 = 0, and
    # P2 <= 0, so P_f = max(P1 + P2, 0) = 0 exactly (max_value returns an exact 0.0).
    stress = FibreStress(eps_old, P2_old, dt=1.0)
    for F in (np.diag([1.0, 1.0, 0.9]), np.array([[1.1, 0.0, 0.2], [0.0, 1.0, 0.0], [0.0, 0.0, 0.9]])):
        assert np.all(stress(F) == 0.0)


@pytest.mark.parametrize("F", [np.diag([1.0, 1.0, 1.05]),
                               np.array([[1.1, 0.0, 0.2], [0.0, 0.95, 0.0], [0.0, 0.0, 1.05]])],
                         ids=["uniaxial", "sheared"])
def test_fibre_cauchy_stress_in_tension(F):
    # Eq. 4 by hand: lambda = |F a0|, e = F a0 / lambda, sigma = (lambda / J) P_f e (x) e, with
    # P_f = P1 + P2 for eps = ln(lambda) and P2 after one step from rest in dt = 100 s by the
    # exponential scheme: elastic P2* = E2 (exp(S2 eps) - 1), then q = P2*/(P2* + E2) e^(-dt/tau),
    # P2 = E2 q / (1 - q). Same arithmetic in another order: asserted at 1e-12.
    dt = 100.0
    Fa = F[:, 2]
    lam = np.linalg.norm(Fa)
    e = Fa / lam
    eps = math.log(lam)
    elastic = E2 * (math.exp(S2 * eps) - 1.0)
    q = elastic / (elastic + E2) * math.exp(-dt / TAU)
    P2 = E2 * q / (1.0 - q)
    expected = lam / np.linalg.det(F) * (elastic_stress(eps) + P2) * np.outer(e, e)
    sigma = FibreStress(0.0, 0.0, dt)(F)
    assert expected[2, 2] > 20.0  # a genuinely loaded fibre, lambda/J != 1 for the sheared F
    assert sigma == pytest.approx(expected, rel=1e-12, abs=1e-12 * expected[2, 2])


@pytest.mark.parametrize("increment", [0.005, 0.01, math.log(1.05)], ids=["0.005", "0.01", "ln1.05"])
def test_one_large_strain_increment_stays_below_the_elastic_bound(fibril, backward_euler, increment):
    # A strain increment from rest within dt = 1 ms << tau: the exact response (the closed-form
    # ramp) is the nearly elastic P2 = E2 (exp(S2 eps) - 1), which no history can exceed (the
    # dashpot only relaxes). The exponential scheme is that elastic response relaxed over dt:
    # measured within 3.3e-5 of the closed form (which relaxes *during* the 1 ms), asserted at 1e-4. Backward Euler gives instead, as dt -> 0,
    # E2 S2 eps / (1 - S2 eps), and a root ~ eta (eps - 1/S2)/dt once eps >= 1/S2. Measured:
    #   eps = 0.005: 5.70 MPa (exact 4.98, +15 %);  0.01: 15.88 (11.18, +42 %);
    #   eps = ln 1.05: 3.99e6 MPa (152.7) -- why it is not the default.
    dt = 1e-3
    exact = ramp_stress(increment, increment / dt) - elastic_stress(increment)
    bound = E2 * (math.exp(S2 * increment) - 1.0)
    _, P2, _ = fibril.evaluate(increment, 0.0, 0.0, dt)
    assert P2 <= bound
    assert P2 == pytest.approx(exact, rel=1e-4)
    _, P2_backward_euler, _ = backward_euler.evaluate(increment, 0.0, 0.0, dt)
    assert P2_backward_euler > 1.1 * bound
