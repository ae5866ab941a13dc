"""Depth-dependent composition of articular cartilage (Eq. 9) as fields on the mesh.

Normalised depth z runs from 0 at the articular surface to 1 at the bone. (The paper's zones are
given in normalised height h = 1 - z.) The Eq. 9 values describe the free-swollen tissue; the
swelling pre-step (swelling.py) back-computes the reference values from them.
"""

from dataclasses import dataclass

import ufl
from dolfinx import fem

from cartilage_fem.errors import InputError
from cartilage_fem.quadrature import interpolate_expression, quadrature_space
from cartilage_fem.validation import value_range


def fluid_fraction_from_depth(z):
    """Eq. 9: n_f = 0.9 - 0.2 z.

    Args:
        z: normalised depth (0 at the surface, 1 at the bone): a number, array or UFL expression.

    Returns:
        The fluid volume fraction n_f (-), of the same kind as z.
    """
    return 0.9 - 0.2 * z


def collagen_fraction_from_depth(z):
    """Eq. 9: rho_c,tot = 1.4 z^2 - 1.1 z + 0.59 (collagen volume per solid volume).

    Args:
        z: normalised depth (0 at the surface, 1 at the bone): a number, array or UFL expression.

    Returns:
        rho_c,tot (-), of the same kind as z.
    """
    return 1.4 * z**2 - 1.1 * z + 0.59


def fixed_charge_density_from_depth(z):
    """Eq. 9: c_F = -0.1 z^2 + 0.24 z + 0.035 mEq/ml (per unit fluid volume).

    Args:
        z: normalised depth (0 at the surface, 1 at the bone): a number, array or UFL expression.

    Returns:
        The fixed charge density c_F in mEq/ml, of the same kind as z.
    """
    return -0.1 * z**2 + 0.24 * z + 0.035


def depth_from_coordinate(msh, surface: float, bone: float, axis: int = 2) -> fem.Function:
    """z = (surface - x_axis) / (surface - bone) as a P1 Function (a plug or slab, axis up).

    Args:
        msh: the mesh.
        surface: the coordinate of the articular surface along axis (mm).
        bone: the coordinate of the bone along axis (mm).
        axis: the coordinate across the thickness (0, 1 or 2).

    Returns:
        The normalised depth z (-), 0 at the surface and 1 at the bone, a P1 Function named "depth".

    Raises:
        InputError: surface == bone, or a depth outside [0, 1] (mesh points beyond the two).
    """
    if surface == bone:
        raise InputError("the articular surface and the bone must be at different heights")
    V = fem.functionspace(msh, ("Lagrange", 1))
    z = fem.Function(V, name="depth")
    z.interpolate(lambda x: (surface - x[axis]) / (surface - bone))
    check_depth(z)
    return z


def check_depth(z: fem.Function, tol: float = 1e-10) -> None:
    """A depth field must lie in [0, 1].

    Args:
        z: the normalised depth field.
        tol: how far beyond [0, 1] a value may lie (round-off).

    Raises:
        InputError: a value below -tol or above 1 + tol (on any rank).
    """
    lo, hi = value_range(z)
    if lo < -tol or hi > 1 + tol:
        raise InputError(f"normalised depth must lie in [0, 1] (0 surface, 1 bone), got [{lo:.3g}, {hi:.3g}]")


@dataclass
class Composition:
    """n_f0, rho_c,tot and c_F0 at the quadrature points (quadrature Functions).

    Built from Eq. 9 of a depth field, or from uniform values (homogeneous samples, tests).

    Attributes:
        fluid_fraction: n_f0, the fluid volume fraction (-).
        collagen_fraction: rho_c,tot, the collagen volume per solid volume (-).
        fixed_charge_density: c_F0, mEq/ml (per unit fluid volume).
    """

    fluid_fraction: fem.Function  # n_f0
    collagen_fraction: fem.Function  # rho_c,tot
    fixed_charge_density: fem.Function  # c_F0, mEq/ml

    @property
    def quadrature_degree(self) -> int:
        """The degree of the quadrature rule whose points carry the fields."""
        return self.fluid_fraction.function_space.ufl_element().degree

    @property
    def solid_fraction(self):
        """n_s0 = 1 - n_f0 (UFL)."""
        return 1.0 - self.fluid_fraction

    @classmethod
    def from_depth(cls, depth: fem.Function, quadrature_degree: int) -> "Composition":
        """Eq. 9 of a depth field, at the quadrature points.

        Args:
            depth: normalised depth z (0 at the surface, 1 at the bone), e.g. from
                depth_from_coordinate; round-off beyond [0, 1] is clipped.
            quadrature_degree: the degree of the forms' quadrature rule
                (Discretisation.quadrature_degree).

        Returns:
            The composition of Eq. 9, which describes the free-swollen tissue (module docstring).

        Raises:
            InputError: a depth outside [0, 1].
        """
        check_depth(depth)
        z = ufl.max_value(ufl.min_value(depth, 1.0), 0.0)
        return cls.from_expressions(depth.function_space.mesh, quadrature_degree, fluid_fraction_from_depth(z),
                                    collagen_fraction_from_depth(z), fixed_charge_density_from_depth(z))

    @classmethod
    def uniform(cls, msh, quadrature_degree: int, fluid_fraction: float, collagen_fraction: float,
                fixed_charge_density: float) -> "Composition":
        """Uniform values (homogeneous samples, tests).

        Args:
            msh: the mesh.
            quadrature_degree: the degree of the forms' quadrature rule.
            fluid_fraction: n_f0 (-), in (0, 1).
            collagen_fraction: rho_c,tot (-), in [0, 1].
            fixed_charge_density: c_F0 (mEq/ml), >= 0.

        Returns:
            The composition.

        Raises:
            InputError: a value outside its range.
        """
        values = (fluid_fraction, collagen_fraction, fixed_charge_density)
        return cls.from_expressions(msh, quadrature_degree, *(fem.Constant(msh, float(v)) for v in values))

    @classmethod
    def from_expressions(cls, msh, degree, n_f, rho_c, c_F) -> "Composition":
        """From any UFL expressions (e.g. of ufl.SpatialCoordinate) for n_f0, rho_c,tot and c_F0.

        Args:
            msh: the mesh.
            degree: the quadrature degree whose points carry the fields (the forms').
            n_f: n_f0 (-).
            rho_c: rho_c,tot (-).
            c_F: c_F0 (mEq/ml).

        Returns:
            The composition, its ranges checked (check).

        Raises:
            InputError: a field outside its range.
        """
        Q = quadrature_space(msh, degree)
        fields = []
        for name, expr in (("fluid_fraction", n_f), ("collagen_fraction", rho_c), ("fixed_charge_density", c_F)):
            f = fem.Function(Q, name=name)
            interpolate_expression(f, expr)
            fields.append(f)
        composition = cls(*fields)
        composition.check()
        return composition

    def set_values(self, *, fluid_fraction=None, fixed_charge_density=None) -> None:
        """Replace the values at the quadrature points, checked like a new composition.

        E.g. the reference composition back-computed by free swelling.

        Args:
            fluid_fraction: the new n_f0 (-), a local array incl. ghosts, or None to keep it.
            fixed_charge_density: the new c_F0 (mEq/ml), likewise.

        Raises:
            InputError: a field outside its range.
        """
        for function, values in ((self.fluid_fraction, fluid_fraction),
                                 (self.fixed_charge_density, fixed_charge_density)):
            if values is not None:
                function.x.array[:] = values
        self.check()

    def check(self) -> None:
        """The ranges 0 < n_f0 < 1, 0 <= rho_c,tot <= 1 and c_F0 >= 0, on all ranks.

        Raises:
            InputError: a field outside its range.
        """
        lo, hi = value_range(self.fluid_fraction)
        if not (0 < lo and hi < 1):
            raise InputError(f"fluid fraction n_f0 must lie in (0, 1), got [{lo:.3g}, {hi:.3g}]")
        lo, hi = value_range(self.collagen_fraction)
        if not (0 <= lo and hi <= 1):
            raise InputError(f"collagen fraction rho_c must lie in [0, 1], got [{lo:.3g}, {hi:.3g}]")
        lo, _ = value_range(self.fixed_charge_density)
        if lo < 0:
            raise InputError(f"fixed charge density c_F must be >= 0 mEq/ml, got minimum {lo:.3g}")
