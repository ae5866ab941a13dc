"""Damage laws (Eqs. 11, 12, 14) and their effect on the stress (Eq. 13), by hand."""

import numpy as np
import pytest
from dolfinx import fem

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.errors import InputError
from cartilage_fem.geometry import create_box
from cartilage_fem.materials.composition import Composition, depth_from_coordinate
from cartilage_fem.materials.damage import (
    Damage,
    DamageParameters,
    collagen_damage,
    damage_from_history,
    deviatoric_strain,
)
from cartilage_fem.materials.fibres import FibreNetwork, fibre_densities
from cartilage_fem.materials.fibril import elastic_branch_stress, fibril_cauchy_stress, fibril_stress
from cartilage_fem.materials.frpves import FRPVESMaterial
from cartilage_fem.materials.neo_hookean import compressible_neo_hookean_stress
from cartilage_fem.problem import BiphasicProblem


def test_eq11_damage_law():
    # fibres: k0 = 0.06, kc = 0.22 -> D(0.14) = (0.22/0.14)(0.08/0.16) (the example)
    assert damage_from_history(0.14, 0.06, 0.22) == pytest.approx((0.22 / 0.14) * (0.08 / 0.16), rel=1e-15)
    values = damage_from_history([0.0, 0.06, 0.10, 0.22, 0.5], 0.06, 0.22)
    assert values == pytest.approx([0.0, 0.0, (0.22 / 0.10) * (0.04 / 0.16), 1.0, 1.0], rel=1e-15)
    # continuous at kc, monotonic in between
    assert damage_from_history(0.22 - 1e-12, 0.06, 0.22) == pytest.approx(1.0, abs=1e-10)
    kappa = np.linspace(0.06, 0.22, 50)
    assert np.all(np.diff(damage_from_history(kappa, 0.06, 0.22)) > 0)


def test_eq12_deviatoric_strain():
    # isotropic strain has none; pure shear-like (e, -e, 0): (1/3) sqrt(4e^2 + e^2 + e^2) = sqrt(6) e / 3
    assert deviatoric_strain([0.1, 0.1, 0.1]) == pytest.approx(0.0, abs=1e-16)
    assert deviatoric_strain([0.2, -0.2, 0.0]) == pytest.approx(np.sqrt(6) * 0.2 / 3, rel=1e-15)
    # uniaxial (e, 0, 0): (1/3) sqrt(2) e
    assert deviatoric_strain([[0.3, 0.0, 0.0]]) == pytest.approx([np.sqrt(2) * 0.1], rel=1e-15)


def test_eq14_collagen_damage_weighting():
    C = 3.0
    D = np.zeros(9)
    D[0] = 1.0  # one primary fibre broken: C / (2C + 7)
    assert collagen_damage(D, C) == pytest.approx(3 / 13)
    D = np.zeros(9)
    D[4] = 1.0  # one secondary fibre broken: 1 / (2C + 7)
    assert collagen_damage(D, C) == pytest.approx(1 / 13)
    assert collagen_damage(np.ones(9), C) == pytest.approx(1.0)


def test_bad_damage_parameters():
    with pytest.raises(InputError, match="onset"):
        DamageParameters(fibre_onset=0.3, fibre_failure=0.2)
    with pytest.raises(InputError, match="non-local length"):
        DamageParameters(length=-0.01)
    with pytest.raises(InputError, match="max_degradation"):
        DamageParameters(max_degradation=1.5)


def one_cell_stresses(comm, damage_parameters):
    """One homogeneous cell, no osmotic pressure (c_F = 0), deformed by a fixed F. Returns
    (damaged material, intact material, n_s0, rho, stress): stress(material, D, law=None) sets the
    damage of the damaged material to D (fibres 1..9, then the matrix) and returns law(F)
    (default: the material's Cauchy stress) at the first quadrature point."""
    domain = create_box(comm, (1.0, 1.0, 1.0), (1, 1, 1), "hexahedron")
    depth = depth_from_coordinate(domain.mesh, 1.0, 0.0)
    n_s0, rho = 0.2, 0.6
    composition = Composition.uniform(domain.mesh, 4, 1 - n_s0, rho, 0.0)
    fibres = FibreNetwork.arcade(depth)
    damaged = FRPVESMaterial(composition, fibres, damage=Damage(damage_parameters))
    intact = FRPVESMaterial(composition, fibres)
    conditions = [bc.Displacement("bottom"), bc.Drained("top")]
    problems = {m: BiphasicProblem(domain, m, m.permeability(), conditions, prefix=f"damage{i}_")
                for i, m in enumerate((damaged, intact))}
    F = np.array([[1.08, 0.02, 0.0], [0.0, 0.97, 0.01], [0.03, 0.0, 1.05]])
    points = damaged.damage.Q.element.interpolation_points

    def stress(material, D, law=None):
        damaged.damage.D.x.array.reshape(-1, 10)[:] = D
        problem = problems[material]
        problem.w.sub(0).interpolate(lambda x: (F - np.eye(3)) @ x)
        expr = fem.Expression((law or material.cauchy_stress)(problem.deformation_gradient), points)
        return expr.eval(domain.mesh, np.array([0], dtype=np.int32))[0, 0].reshape(3, 3)

    return damaged, intact, n_s0, rho, stress


def test_stress_at_a_given_damage_is_integrity_times_undamaged(comm):
    # With the fibre and matrix damage set by hand, the stress must be sum_k (1 - D_k) sigma_k of
    # the undamaged constituents (Eq. 13), recombined here from the constituent laws.
    damaged, intact, n_s0, rho, stress = one_cell_stresses(comm, DamageParameters(length=None))
    D = np.r_[np.linspace(0.1, 0.9, 9), 0.35]  # fibres 1..9, then the matrix
    p = intact.parameters

    def recombined(Fu):
        matrix = (1 - rho) * compressible_neo_hookean_stress(Fu, p.matrix_shear_modulus, n_s0)
        total = (1 - D[9]) * matrix
        isotropic = compressible_neo_hookean_stress(Fu, p.fibril_shear_modulus, n_s0)
        for i, (rho_i, a0, eps, P2) in enumerate(zip(fibre_densities(rho, p.primary_to_secondary),
                                                      intact.reference_directions(), intact.fibril_strains(Fu),
                                                      intact.viscous_stresses(Fu))):
            P_f = fibril_stress(elastic_branch_stress(eps, p.E1, p.S1), P2)
            total += (1 - D[i]) * rho_i * (fibril_cauchy_stress(Fu, a0, P_f) + isotropic)
        return n_s0 * total

    sigma_damaged = stress(damaged, D)
    sigma_expected = stress(intact, D, law=recombined)
    sigma_intact = stress(intact, D)
    assert np.abs(sigma_intact - sigma_damaged).max() > 0.1 * np.abs(sigma_intact).max()  # damage matters
    assert sigma_damaged == pytest.approx(sigma_expected, rel=1e-12, abs=1e-14)


@pytest.mark.parametrize("max_degradation", [0.999, 0.9, 1.0])
def test_a_fully_damaged_point_keeps_its_residual_stiffness(comm, max_degradation):
    # D = 1 in every constituent and no osmotic pressure: the stress is (1 - max_degradation)
    # times the intact one (Eq. 13 with the stress's damage capped), zero for max_degradation = 1.
    parameters = DamageParameters(length=None, max_degradation=max_degradation)
    damaged, intact, _, _, stress = one_cell_stresses(comm, parameters)
    sigma_intact = stress(intact, np.ones(10))
    assert np.abs(sigma_intact).max() > 1e-3
    assert stress(damaged, np.ones(10)) == pytest.approx((1 - max_degradation) * sigma_intact, rel=1e-12, abs=1e-15)
    # below the cap, Eq. 13 unchanged
    D = np.full(10, 0.5 * max_degradation)
    assert stress(damaged, D) == pytest.approx((1 - D[0]) * sigma_intact, rel=1e-12, abs=1e-15)


def stretched_bar(comm, damage_degree):
    """A bar stretched uniformly to lambda = 1.12 along x, fibres along x (superficial zone, split
    lines along x), in steps of 0.5 % (each damage increment under the 0.05 bound)."""
    import ufl

    from cartilage_fem.time_stepping import TimeStepping, run

    domain = create_box(comm, (1.0, 0.2, 0.2), (4, 1, 1), "hexahedron")
    composition = Composition.uniform(domain.mesh, 4, 0.8, 0.6, 0.0)
    depth = fem.Function(fem.functionspace(domain.mesh, ("Lagrange", 1)))
    fibres = FibreNetwork.arcade(depth, split_line=ufl.as_vector([1.0, 0.0, 0.0]))
    damage = Damage(DamageParameters(length=0.1, quadrature_degree=damage_degree))
    material = FRPVESMaterial(composition, fibres, damage=damage)
    conditions = [bc.Displacement("x0", component=0), bc.Displacement("y0", component=1),
                  bc.Displacement("bottom", component=2), bc.Displacement("x1", lambda t: 0.12 * t, component=0),
                  bc.Drained("y1"), bc.Drained("top")]
    problem = BiphasicProblem(domain, material, material.permeability(), conditions)
    run(problem, 1.0, TimeStepping(dt_initial=1 / 24, growth=1.0, dt_max=1 / 24))
    return damage, problem.boundary_force("x1", 0)


def test_homogeneous_stretch_damages_fibres_by_eq11(comm):
    # Every point has kappa = ln 1.12 for the fibres along x, so D = Eq. 11(ln 1.12) there, on
    # the forms' rule (degree 4) and on the lower rule (degree 2) alike, averaged or not (a
    # uniform field averages to itself); the stresses, hence the forces, then agree too, which
    # checks the transfer of the degree-2 damage to the forms' points.
    expected = damage_from_history(np.log(1.12), 0.06, 0.22)
    assert expected > 0.3
    forces = []
    for degree in (None, 2):
        damage, force = stretched_bar(comm, degree)
        D = damage.D.x.array.reshape(-1, 10)
        for i in (0, 1, 2):  # both primary fibres and the secondary e_x
            assert D[:, i] == pytest.approx(np.full(D.shape[0], expected), rel=1e-6)
        assert damage.summary()["collagen_damaged_volume_fraction"] == pytest.approx(1.0)
        forces.append(force)
    assert forces[1] == pytest.approx(forces[0], rel=1e-8)
