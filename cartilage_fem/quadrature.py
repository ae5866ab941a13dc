"""Functions that live at the quadrature points: internal variables and composition."""

import basix.ufl
from dolfinx import fem

from cartilage_fem.errors import InputError

# The largest quadrature degree accepted: its rules have hundreds of points per cell already (a
# kernel that size takes minutes to compile), and basix has none beyond its own limit.
MAX_QUADRATURE_DEGREE = 20


def check_positive_weights(cell: basix.CellType, degree: int) -> None:
    """Refuse a quadrature rule with a weight <= 0 before anything is built on it.

    Internal variables live at the points, and Eq. 10 averages with the weights (times ``|J|``) as
    the measure of each point: both need positive weights. Some of basix's rules on tetrahedra
    have a negative one: degree 3 (Keast's five points, a weight of -2/15), 7 and 8.

    Raises:
        InputError: naming the cell, the degree and the nearest degrees with positive weights;
            a degree above MAX_QUADRATURE_DEGREE.
    """
    if degree > MAX_QUADRATURE_DEGREE:
        raise InputError(f"quadrature degree {degree} is beyond the largest accepted, {MAX_QUADRATURE_DEGREE}")

    def positive(d: int) -> bool:
        return bool(basix.make_quadrature(cell, d)[1].min() > 0)

    if degree >= 1 and not positive(degree):
        usable = [d for d in (degree - 1, degree + 1) if d >= 1 and positive(d)]
        raise InputError(f"quadrature degree {degree} on a {cell.name} has a negative weight, but internal "
                         f"variables and the non-local average need positive ones: use degree "
                         f"{' or '.join(map(str, usable))}")


def quadrature_space(msh, degree: int, shape: tuple[int, ...] = ()):
    """A space of values at the points of basix's quadrature rule of the given degree.

    What internal variables and the non-local average (NonlocalAverage) live on: one value (of
    the given shape) per quadrature point of each cell, at basix.make_quadrature(cell, degree)'s
    points. A quadrature Function in a form imposes its points on the integral, so use the
    forms' quadrature degree (Discretisation.quadrature_degree).

    Args:
        msh: the mesh.
        degree: the degree of the quadrature rule.
        shape: the value shape at each point: () scalar, (n,) a vector, (3, 3) a tensor.

    Returns:
        The dolfinx FunctionSpace of the quadrature element.

    Raises:
        InputError: a rule with a weight <= 0 (check_positive_weights).

    Example:
        ``Q = cartilage_fem.quadrature_space(domain.mesh, 4)`` and
        ``cartilage_fem.NonlocalAverage(Q, length=0.025, cutoff=3.0)``.
    """
    check_positive_weights(msh.basix_cell(), degree)
    element = basix.ufl.quadrature_element(msh.basix_cell(), value_shape=shape, degree=degree)
    return fem.functionspace(msh, element)


def interpolate_expression(function: fem.Function, expr) -> None:
    """function <- expr evaluated at function's own points (quadrature or nodal)."""
    points = function.function_space.element.interpolation_points
    function.interpolate(fem.Expression(expr, points))
