"""The names a law-writer needs, from the top level: quadrature_space and NonlocalAverage.

References: basix's quadrature rule (the space has one value per rule point per cell, at the
rule's points), and Eq. 10's normalisation (the weights of a point sum to 1, so the average of
a uniform field is that field, at the boundary too).
"""

import basix
import numpy as np
import pytest
from dolfinx import fem

import cartilage_fem as cf


@pytest.mark.parametrize(("cell_type", "degree", "shape"), [("hexahedron", 4, ()), ("tetrahedron", 2, (9,)),
                                                             ("tetrahedron", 4, (3, 3))])
def test_quadrature_space_has_basix_rules_points(comm, cell_type, degree, shape):
    assert "quadrature_space" in cf.__all__ and "NonlocalAverage" in cf.__all__
    domain = cf.create_box(comm, (1.0, 1.0, 1.0), (2, 2, 2), cell_type)
    Q = cf.quadrature_space(domain.mesh, degree, shape)
    points, weights = basix.make_quadrature(domain.mesh.basix_cell(), degree)
    cells = domain.mesh.topology.index_map(3).size_global
    assert Q.dofmap.index_map.size_global == cells * len(points)  # exact: counts
    assert Q.dofmap.index_map_bs == int(np.prod(shape, dtype=int))
    assert Q.value_shape == shape
    np.testing.assert_array_equal(Q.element.interpolation_points, points)


def test_quadrature_space_refuses_a_rule_with_a_negative_weight(comm):
    domain = cf.create_box(comm, (1.0, 1.0, 1.0), (1, 1, 1), "tetrahedron")
    with pytest.raises(cf.InputError, match="negative weight"):
        cf.quadrature_space(domain.mesh, 3)  # Keast's five points, a weight of -2/15


def test_nonlocal_average_keeps_a_uniform_field(comm):
    domain = cf.create_box(comm, (1.0, 1.0, 1.0), (3, 3, 3), "hexahedron")
    Q = cf.quadrature_space(domain.mesh, 2)
    field, averaged = fem.Function(Q), fem.Function(Q)
    field.x.array[:] = 2.5
    cf.NonlocalAverage(Q, length=0.2, cutoff=3.0).apply(field, averaged)
    # roundoff of normalised sums of positive weights: 1e-14 of the value
    np.testing.assert_allclose(averaged.x.array, 2.5, rtol=1e-14, atol=0)
