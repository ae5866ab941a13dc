"""A rigid sphere indenting a thin elastic layer bonded to a rigid base: the contact force against
Hertz with the finite-thickness correction of Dimitriadis et al. (2002).

Set-up. The quarter plug (geometry.quarter_plug: radius 2.75 mm, thickness h = 1 mm), refined
under the indenter, bonded to a rigid base (bottom: u = 0), with symmetry planes x = 0 and y = 0 and
a free lateral face, is indented on its axis by a rigid, frictionless sphere of radius R
(contact.RigidSphereContact, penalty eps = 1e4 MPa/mm) to depths d with chi = sqrt(R d)/h = 0.1,
0.15, 0.2, 0.25 (after a first increment to chi = 0.05). The material is the Eq. 2 neo-Hookean
matrix alone (no fibres, no osmotic swelling) with a constant permeability. Linearised, Eq. 2 is
Hooke's law with mu = Gm and lambda = Gm n_s0/(1 - n_s0): nu = n_s0/2, E = 2 Gm (1 + nu); here
Gm = 0.7722 MPa and n_s0 = 0.2, so nu = 0.1 and E = 1.699 MPa. The drained equilibrium is reached
by draining the top, lateral and bottom faces (p = 0) and taking backward-Euler steps of >= 60 s,
against a consolidation time h^2/(H_A k) = 0.58 s (k = 1 mm^4/(N s)): the pore pressure left is
below 1e-5 of the contact pressure (checked).

Reference. Hertz for the full sphere, F_H = (4/3) E/(1 - nu^2) sqrt(R) d^(3/2); the quarter model
carries F/4 (SphereContactTerm.force() is the quarter's axial force, negative when pushing down,
so F = -4 force(); contact_area() is the quarter's pi a^2/4, against Hertz's a = sqrt(R d)).
The bonded-layer correction of Dimitriadis, Horkay, Maresca, Kachar & Chadwick, Biophys. J. 82
(2002) 2798-2810 (bonded case):

    F = F_H [1 - (2 a0/pi) chi + (4 a0^2/pi^2) chi^2 - (8/pi^3)(a0^3 + (4 pi^2/15) b0) chi^3
             + (16 a0/pi^4)(a0^3 + (3 pi^2/5) b0) chi^4],
    a0 = -(1.2876 - 1.4678 nu + 1.3442 nu^2)/(1 - nu),
    b0 = (0.6387 - 1.0277 nu + 1.5164 nu^2)/(1 - nu).

Formula and coefficients as implemented, term by term alike, in two public AFM-analysis codes:
AtomicJ (github.com/pawelHerm/AtomicJ, HertzianThinSampleParaboloidChadwick.java, bonded branch)
and github.com/bryantdoss/matlab-afm-indentation (dd_fit.m, 'dimitriadis-bonded'). At nu = 0.5
they give 1 + 1.133 chi + 1.283 chi^2 + 0.769 chi^3 - 0.0975 chi^4, the paper's Eq. 12 as quoted
elsewhere except for the sign of the chi^4 term (+0.0975); at nu = 0.1 and chi <= 0.25 that term
is -0.1 % of F (0.2 % between the two signs), below what is asserted. Here the correction is
1.088-1.247 (chi = 0.1-0.25).

What separates the finite-element force from the reference, measured (FE/reference ratios at
chi = 0.1, 0.15, 0.2, 0.25; coarse mesh, 0.08 mm edges under the indenter, 15.8k unknowns /
fine mesh, 0.04 mm edges, 47.7k unknowns):
- Finite strain. The reference is linear; the model is not (Eq. 2, the exact sphere, contact at the
  current position), and the difference grows with the strain under the indenter, ~ a/R. With the
  study's R = 1 mm (a/R = chi): 1.028 1.044 1.061 1.079 / 1.028 1.044 1.060 1.078. With R = 4 mm
  at the same chi (same a/h, a/R four times smaller): 1.006 1.011 1.019 1.025 / 1.005 1.011 1.017
  1.024.
  Removing the O(a/R) term by extrapolating to a/R -> 0, r_0 = (4 r_4 - r_1)/3: 0.998 1.000 1.004
  1.007 / 0.998 1.000 1.003 1.006, i.e. the linear limit agrees with Dimitriadis within 0.7 %
  (what remains: the truncated series -- Garcia & Garcia's later bonded-paraboloid coefficients,
  Biophys. J. 2018, for nu = 0.5, 1.133 1.497 1.469 0.755, are larger from chi^2 on -- and the
  plug's finite radius, 2.75 h).
- Discretisation: coarse and fine meshes differ by <= 0.17 % at chi >= 0.1 (at chi = 0.05, a = 0.05
  mm, the coarse mesh is off by 1 %: not asserted). Quadrature degree 2 instead of the default 4
  changes F by <= 0.2 % (coarse mesh, R = 1) at 0.6 x the cost.
- Penalty: the penetration is p/eps; with the mean contact pressure F/(pi a^2) and Hertz's peak
  1.5 times that, it is at most 0.13 % of d; tripling eps changes F by <= 0.06 % (coarse, R = 1).
- Sphere against paraboloid (the reference's indenter): Hertz's force for a sphere is 0.1-0.6 %
  below at a/R = 0.1-0.25 (R = 1), 0.01-0.04 % at R = 4.

Asserted: r_4 within 3.5 % of 1 (measured <= 2.5 %), r_1 within 9 % (<= 7.9 %), r_0 within 1 %
(<= 0.7 %), on the coarse mesh (35 s serial, measured with both cores busy); on the fine mesh
(slow, ~6 min) the same, and the coarse mesh within 0.5 % of it (<= 0.17 %). Without the
correction F/F_H is 1.09-1.28 at R = 4: the correction is what makes r_4 pass. The contact
radius is checked loosely, within 15 % of sqrt(R d) (measured <= 8 %; contact_area() counts the
facet quadrature points in contact), the drained state by |p| < 1e-4 of the mean contact pressure
(measured <= 9e-6), the force by the bottom reaction (global equilibrium).

Loading: Newton with full steps (snes_linesearch_type basic; backtracking took ~3 x the
iterations), a linear extrapolation of the displacement in d as predictor, and the increment
halved if Newton fails: a large new overlap makes the consistent penalty tangent indefinite
(tangential part -p (I - n n)/|x - c|, with p = eps x overlap) and the first full step inverts
elements near the contact edge.
"""

import numpy as np
import pytest
from mpi4py import MPI

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.contact import RigidSphereContact
from cartilage_fem.geometry.plug import quarter_plug
from cartilage_fem.materials import (
    ConstantPermeability,
    NeoHookeanMatrix,
    neo_hookean_lame_parameters,
)
from cartilage_fem.problem import BiphasicProblem, Discretisation

G, N_S0, K, H = 0.7722, 0.2, 1.0, 1.0  # MPa, -, mm^4/(N s), mm
NU = N_S0 / 2  # Eq. 2 linearised: lambda = G n_s0/(1 - n_s0), mu = G
E = 2 * G * (1 + NU)
PENALTY = 1.0e4  # MPa/mm
SPEED = 1.0e-5  # mm/s: the increments (<= 0.0225 mm) take >= 60 s, >> h^2/(H_A k) = 0.58 s
CHIS = (0.1, 0.15, 0.2, 0.25)
FIRST_CHI = 0.05  # a first, small increment (Newton from the undeformed state); not asserted
COARSE = {"fine_size": 0.08, "coarse_size": 0.6, "refine_radius": 0.4, "refine_depth": 0.4}
FINE = {"fine_size": 0.04, "coarse_size": 0.6, "refine_radius": 0.35, "refine_depth": 0.35}
RADII = (1.0, 4.0)  # mm: the study's indenter, and one with a/R four times smaller


def hertz_force(R, d):
    """Full-sphere Hertz force (N) for a rigid paraboloid of radius R on the elastic half-space."""
    return 4.0 / 3.0 * E / (1 - NU**2) * np.sqrt(R) * d**1.5


def dimitriadis_bonded(chi, nu=NU):
    """F / F_H for a layer of thickness h bonded to a rigid base, chi = sqrt(R d)/h."""
    a0 = -(1.2876 - 1.4678 * nu + 1.3442 * nu**2) / (1 - nu)
    b0 = (0.6387 - 1.0277 * nu + 1.5164 * nu**2) / (1 - nu)
    pi = np.pi
    return (1 - 2 * a0 / pi * chi + 4 * a0**2 / pi**2 * chi**2
            - 8 / pi**3 * (a0**3 + 4 * pi**2 / 15 * b0) * chi**3
            + 16 * a0 / pi**4 * (a0**3 + 3 * pi**2 / 5 * b0) * chi**4)


def test_the_reference_at_nu_one_half_and_the_linearised_matrix():
    # the correction's coefficients for the incompressible case, as published (the paper's Eq. 12:
    # 1 + 1.133 chi + 1.283 chi^2 + 0.769 chi^3 + 0.0975 chi^4; the general formula gives -0.0975)
    chi = np.linspace(0.0, 1.0, 9)
    coefficients = np.polynomial.polynomial.polyfit(chi, dimitriadis_bonded(chi, 0.5), 4)
    assert coefficients[:4] == pytest.approx([1.0, 1.133, 1.283, 0.769], abs=1e-3)
    assert abs(coefficients[4]) == pytest.approx(0.0975, abs=1e-3)
    # nu = n_s0/2 is what Eq. 2 linearises to
    mu, lam = neo_hookean_lame_parameters(G, N_S0)
    assert (mu, lam / (2 * (lam + mu))) == pytest.approx((G, NU), rel=1e-12)


def _solve_to(problem, depth, history, u_dofs, halvings=5):
    """Quasi-static step from the last converged depth to `depth`; returns Newton iterations.

    Predictor: u extrapolated linearly in d from the last two converged states. A failed step is
    restored and done in two halves."""
    d0, u0 = history[-1]
    problem.set_time(depth / SPEED, (depth - d0) / SPEED)
    if len(history) > 1:
        d1, u1 = history[-2]
        problem.w.x.array[u_dofs] = u0 + (u0 - u1) * (depth - d0) / (d0 - d1)
        problem.w.x.scatter_forward()
    result = problem.solve()
    if result.converged:
        problem.commit()
        history.append((depth, problem.w.x.array[u_dofs].copy()))
        return result.iterations
    problem.restore()
    assert halvings > 0, f"Newton failed to reach d = {depth} mm (SNES reason {result.reason})"
    middle = 0.5 * (d0 + depth)
    return (result.iterations + _solve_to(problem, middle, history, u_dofs, halvings - 1)
            + _solve_to(problem, depth, history, u_dofs, halvings - 1))


def indentation(domain, R):
    """Drained indentation of the bonded plug by a sphere of radius R to each chi in CHIS; per
    depth: FE / reference force, contact radius / sqrt(R d), checks of drainage, penalty and
    equilibrium."""
    contact = RigidSphereContact("top", R, lambda t: (0.0, 0.0, H + R - SPEED * t), PENALTY)
    problem = BiphasicProblem(
        domain, NeoHookeanMatrix(G, N_S0), ConstantPermeability(K),
        [bc.Displacement("bottom"), bc.Displacement("symmetry_x", component=0),
         bc.Displacement("symmetry_y", component=1), contact,
         bc.Drained("top"), bc.Drained("lateral"), bc.Drained("bottom")],
        discretisation=Discretisation(quadrature_degree=2),
        petsc_options={"snes_linesearch_type": "basic"},
    )
    comm = domain.mesh.comm
    u_dofs = np.asarray(problem.W.sub(0).collapse()[1])
    p_dofs = np.asarray(problem.W.sub(1).collapse()[1])
    term = problem.contacts[0]
    history = [(0.0, np.zeros(u_dofs.size))]
    _solve_to(problem, FIRST_CHI**2 * H**2 / R, history, u_dofs)
    results = []
    for chi in CHIS:
        d = chi**2 * H**2 / R
        _solve_to(problem, d, history, u_dofs)
        force = -4 * term.force()
        area = 4 * term.contact_area()  # full contact area
        mean_pressure = force / area
        p_local = float(np.abs(problem.w.x.array[p_dofs]).max(initial=0.0))
        p_max = comm.allreduce(p_local, op=MPI.MAX)
        results.append({
            "chi": chi,
            "ratio": force / (hertz_force(R, d) * dimitriadis_bonded(chi)),
            "uncorrected": force / hertz_force(R, d),
            "radius": np.sqrt(area / np.pi) / np.sqrt(R * d),
            "penetration": 1.5 * mean_pressure / PENALTY / d,  # Hertz peak = 1.5 x mean pressure
            "pore_pressure": p_max / mean_pressure,
            "equilibrium": 4 * problem.boundary_force("bottom", 2) / force - 1,
        })
    return results


def run_both_radii(comm, mesh):
    domain = quarter_plug(comm, None, **mesh)
    return {R: indentation(domain, R) for R in RADII}


def check(results):
    r_1 = np.array([row["ratio"] for row in results[1.0]])
    r_4 = np.array([row["ratio"] for row in results[4.0]])
    r_0 = (4 * r_4 - r_1) / 3  # the O(a/R) finite-strain term removed (a/R = chi h / R)
    assert r_4 == pytest.approx(1.0, abs=0.035)  # measured 1.005-1.025
    assert r_1 == pytest.approx(1.0, abs=0.09)  # measured 1.028-1.079
    assert r_0 == pytest.approx(1.0, abs=0.01)  # measured 0.998-1.007
    uncorrected = np.array([row["uncorrected"] for row in results[4.0]])
    assert np.all(uncorrected > 1.07)  # F/F_H = 1.09-1.28: Hertz alone misses the thin layer
    for rows in results.values():
        for row in rows:
            assert row["radius"] == pytest.approx(1.0, abs=0.15)  # measured 0.97-1.08
            assert row["penetration"] < 2e-3  # measured <= 1.2e-3
            assert row["pore_pressure"] < 1e-4  # measured <= 1e-5: drained
            assert abs(row["equilibrium"]) < 1e-6
    return r_1, r_4


def test_sphere_on_a_bonded_layer_matches_hertz_with_the_thickness_correction(comm):
    check(run_both_radii(comm, COARSE))


@pytest.mark.slow
def test_sphere_on_a_bonded_layer_on_a_finer_mesh(comm):
    # ~ 6 min serial: the fine mesh, and the discretisation error of the coarse one
    fine = check(run_both_radii(comm, FINE))
    coarse = check(run_both_radii(comm, COARSE))
    for r_fine, r_coarse in zip(fine, coarse, strict=True):
        assert r_coarse == pytest.approx(r_fine, abs=5e-3)  # measured <= 1.7e-3
