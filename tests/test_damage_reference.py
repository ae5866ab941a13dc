"""The strain reference of the damage strains ([choice], DamageParameters.strain_reference).

References: closed forms of homogeneous deformations. After a pre-stretch F_sw, a further
stretch F = F_rel F_sw gives, measured from the swollen state, the log of the relative stretch
for a fibre, ln(|F a0| / |F_sw a0|), and the principal Hencky strains of F F_sw^-1 = F_rel for the
matrix; measured from the mesh, ln|F a0| and those of F. And free swelling of a depth-dependent
column: from the swollen state every damage strain is zero there (no damage), while from the
stress-free mesh the swollen fibres are strained (docs/model.md §9.1).
"""

import numpy as np
import pytest
import ufl
from dolfinx import fem

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.errors import InputError
from cartilage_fem.geometry import create_box
from cartilage_fem.materials import Composition, Damage, DamageParameters, FibreNetwork, FRPVESMaterial
from cartilage_fem.materials.damage import deviatoric_strain
from cartilage_fem.materials.fibres import SECONDARY_DIRECTIONS
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.swelling import swell_to_equilibrium

F_SW = np.array([[1.02, 0.01, 0.0], [0.0, 1.03, 0.0], [0.02, 0.0, 1.04]])  # a pre-stretch (swelling)
F_REL = np.array([[1.10, 0.03, 0.0], [0.0, 0.97, 0.0], [0.0, 0.0, 1.0]])  # then a load


def damage_strains(comm, reference):
    """(fibre strains (points, 7), matrix deviatoric strain (points,)) at F = F_REL F_SW, the
    damage model bound to a one-cell box, the swollen state F_SW marked."""
    msh = create_box(comm, (1.0, 1.0, 1.0), (1, 1, 1)).mesh
    damage = Damage(DamageParameters(length=None, strain_reference=reference))
    damage.bind(msh, 2, len(SECONDARY_DIRECTIONS), 3.0)
    directions = [ufl.as_vector(a0) for a0 in SECONDARY_DIRECTIONS]
    F = fem.Constant(msh, F_SW)
    expression = damage.strain_expression(F, directions)
    damage.at_swollen_state(F, expression)
    F.value[:] = F_REL @ F_SW
    strains = damage.local_strains(expression)
    return strains[:, :-1], strains[:, -1], damage


@pytest.mark.parametrize("reference", ["reference", "swollen"])
def test_homogeneous_stretch_after_a_pre_stretch(comm, reference):
    fibres, matrix, _ = damage_strains(comm, reference)
    F_from = np.eye(3) if reference == "reference" else F_SW
    F = F_REL @ F_SW
    expected_fibres = [np.log(np.linalg.norm(F @ a0) / np.linalg.norm(F_from @ a0)) for a0 in SECONDARY_DIRECTIONS]
    F_measured = F @ np.linalg.inv(F_from)
    hencky = 0.5 * np.log(np.linalg.eigvalsh(F_measured.T @ F_measured))
    assert fibres == pytest.approx(np.tile(expected_fibres, (fibres.shape[0], 1)), abs=1e-14)
    assert matrix == pytest.approx(np.full(matrix.shape, deviatoric_strain(hencky)), abs=1e-14)
    if reference == "swollen":  # e_x: the relative stretch of F_REL alone
        assert fibres[0, 0] == pytest.approx(np.log(np.linalg.norm(F_REL @ F_SW[:, 0]) / np.linalg.norm(F_SW[:, 0])))


def test_an_unknown_strain_reference_is_refused():
    with pytest.raises(InputError, match="strain_reference"):
        DamageParameters(strain_reference="current")


def swollen_column(comm, reference):
    domain = create_box(comm, (0.4, 0.4, 1.0), (2, 2, 5), "tetrahedron")
    depth = fem.Function(fem.functionspace(domain.mesh, ("Lagrange", 1)))
    depth.interpolate(lambda x: 1.0 - x[2])
    material = FRPVESMaterial(Composition.from_depth(depth, 4), FibreNetwork.arcade(depth),
                              damage=Damage(DamageParameters(length=None, strain_reference=reference)))
    conditions = [bc.Displacement("bottom"), bc.Displacement("x0", component=0),
                  bc.Displacement("y0", component=1), bc.Drained("top"), bc.Drained("x1"), bc.Drained("y1")]
    problem = BiphasicProblem(domain, material, material.permeability(), conditions)
    result = swell_to_equilibrium(problem, tolerance=1e-9)
    return material.damage, result


def test_swelling_alone_leaves_no_damage_strain_from_the_swollen_state(comm):
    swollen, result = swollen_column(comm, "swollen")
    mesh_based, _ = swollen_column(comm, "reference")
    assert result.volume_ratio_range[1] > 1.02  # it did swell
    assert np.abs(swollen.kappa.x.array).max() < 1e-12 and np.abs(swollen.D.x.array).max() == 0.0
    assert result.solid_report["collagen_max_damage"] == 0.0
    # the same swelling strains the fibres when measured from the mesh (the superficial ones most)
    assert mesh_based.kappa.x.array.reshape(-1, 10)[:, :9].max() > 0.03
