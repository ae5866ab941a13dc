"""Free swelling in 0.15 M saline.

1. A homogeneous cube without fibres swells isotropically until the matrix stress balances the
   Donnan pressure: n_s0 sigma_nf(J) = dpi(c_F(J)) (Eqs. 1, 2, 7), solved here independently with
   scipy, for the default constant coefficients and for the c_F-dependent "activity" model (its
   fixed point by brentq, test_donnan.activity_dpi). The swollen state is homogeneous, which the
   elements represent exactly.
2. With the Eq. 9 depth-dependent composition, the back-computed reference composition makes the
   swollen tissue's fluid fraction and fixed charge density equal Eq. 9 at every quadrature point.
"""

import dataclasses

import numpy as np
import pytest
from dolfinx import fem
from scipy.optimize import brentq
from setups import SYMMETRY_AND_BATH
from test_donnan import activity_dpi

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.geometry import create_box
from cartilage_fem.kinematics import volume_ratio
from cartilage_fem.materials.composition import (
    Composition,
    depth_from_coordinate,
    fixed_charge_density_from_depth,
    fluid_fraction_from_depth,
)
from cartilage_fem.materials.fibres import FibreNetwork
from cartilage_fem.materials.frpves import FRPVESMaterial
from cartilage_fem.materials.parameters import TABLE_1
from cartilage_fem.parallel import evaluate_at_points
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.swelling import swell_to_equilibrium


def constant_coefficient_dpi(c_F, p=TABLE_1):
    """Eq. 7 with the default constant coefficients (gamma_ext/gamma_int = 1), by hand."""
    phi, RT, c_ext = p.internal_osmotic_coefficient, p.RT, p.external_concentration
    return phi * RT * np.sqrt(c_F**2 + 4 * c_ext**2) - 2 * phi * RT * c_ext


def equilibrium_volume_ratio(n_f0, c_F0, G, dpi):
    """J solving n_s0 sigma_vol(J) = dpi(c_F(J)) for F = J^(1/3) I, by hand and brentq."""
    n_s0 = 1 - n_f0

    def residual(J):
        lnJ = np.log(J)
        sigma_vol = -(G / 6) * (lnJ / J) * (-4 + 3 * n_s0 / (J - n_s0) * (J * lnJ / (J - n_s0) - 2))
        return n_s0 * sigma_vol - dpi(c_F0 * n_f0 / (n_f0 - 1 + J))

    return brentq(residual, 1.0 + 1e-12, 5.0, xtol=1e-15)


@pytest.mark.parametrize("c_F0, osmotic_model", [(0.1, "constant"), (0.3, "constant"), (0.2, "activity")])
def test_free_swelling_of_a_homogeneous_cube(comm, c_F0, osmotic_model):
    n_f0 = 0.8
    p = dataclasses.replace(TABLE_1, osmotic_model=osmotic_model)
    domain = create_box(comm, (1.0, 1.0, 1.0), (2, 2, 2), "hexahedron")
    composition = Composition.uniform(domain.mesh, 4, n_f0, 0.0, c_F0)
    material = FRPVESMaterial(composition, fibres=None, parameters=p)
    problem = BiphasicProblem(domain, material, material.permeability(), SYMMETRY_AND_BATH)
    swell_to_equilibrium(problem, given_composition="reference")
    dpi = constant_coefficient_dpi if osmotic_model == "constant" else (lambda c_F: activity_dpi(c_F, p.RT))
    J = equilibrium_volume_ratio(n_f0, c_F0, p.matrix_shear_modulus, dpi)
    corner = evaluate_at_points(problem.displacement, [[1.0, 1.0, 1.0]])[0]
    assert J > 1.01  # a real swelling
    assert 1.0 + corner == pytest.approx(np.full(3, J ** (1 / 3)), rel=1e-9)


def test_back_computed_composition_gives_eq9_in_the_swollen_state(comm):
    domain = create_box(comm, (0.4, 0.4, 1.0), (2, 2, 5), "tetrahedron")
    depth = depth_from_coordinate(domain.mesh, surface=1.0, bone=0.0)
    composition = Composition.from_depth(depth, 4)
    material = FRPVESMaterial(composition, FibreNetwork.arcade(depth))
    conditions = [bc.Displacement("bottom"), bc.Displacement("x0", component=0),
                  bc.Displacement("y0", component=1), bc.Drained("top"), bc.Drained("x1"), bc.Drained("y1")]
    problem = BiphasicProblem(domain, material, material.permeability(), conditions)
    result = swell_to_equilibrium(problem, tolerance=1e-9)
    assert result.volume_ratio_range[1] > 1.02  # it did swell

    Q = composition.fluid_fraction.function_space
    J = fem.Function(Q)
    J.interpolate(fem.Expression(volume_ratio(problem.deformation_gradient), Q.element.interpolation_points))
    z = 1.0 - Q.tabulate_dof_coordinates()[:, 2]  # reference depth of each quadrature point
    n_f0, c_F0 = composition.fluid_fraction.x.array, composition.fixed_charge_density.x.array
    n_f = (n_f0 - 1 + J.x.array) / J.x.array
    c_F = c_F0 * n_f0 / (n_f0 - 1 + J.x.array)
    assert n_f == pytest.approx(fluid_fraction_from_depth(z), abs=1e-8)
    assert c_F == pytest.approx(fixed_charge_density_from_depth(z), abs=1e-8)


def test_platen_displacement_is_measured_from_the_swollen_state(comm):
    # Swell with the top free in the bath, then bring back the platen: its prescribed motion
    # -0.05 t (mm) adds to the swollen height, and the symmetry supports keep holding.
    domain = create_box(comm, (1.0, 1.0, 1.0), (1, 1, 1), "hexahedron")
    material = FRPVESMaterial(Composition.uniform(domain.mesh, 4, 0.8, 0.0, 0.2), fibres=None)
    platen = bc.Displacement("top", lambda t: -0.05 * t, component=2)
    problem = BiphasicProblem(domain, material, material.permeability(), SYMMETRY_AND_BATH[:3] + [platen])
    swell_to_equilibrium(problem, SYMMETRY_AND_BATH, given_composition="reference")
    swollen = evaluate_at_points(problem.displacement, [[1.0, 1.0, 1.0]])[0]
    assert swollen[2] > 0.02
    problem.set_time(1.0, 1.0)
    assert problem.solve().converged
    loaded = evaluate_at_points(problem.displacement, [[1.0, 1.0, 1.0]])[0]
    assert loaded[2] == pytest.approx(swollen[2] - 0.05, abs=1e-12)
    assert evaluate_at_points(problem.displacement, [[0.0, 0.0, 0.0]])[0] == pytest.approx(np.zeros(3), abs=1e-14)
