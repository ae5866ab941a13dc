"""The collagen network: 2 primary (arcade) and 7 secondary fibres per point, as vector fields.

Primary fibres follow Benninghoff's arcades: perpendicular to the bone in the deep zone, turning
through the middle zone and parallel to the surface in the superficial zone. In a plug the split
lines run radially, so the two primary fibres lie in the axial-radial plane:
e = ±sin(theta) e_r + cos(theta) e_z, theta from 0 (deep) to 90 degrees (superficial).
Secondary fibres point along e_x, e_y, e_z and the four body diagonals.
"""

from dataclasses import dataclass

import numpy as np
import ufl
from dolfinx import fem

from cartilage_fem.errors import InputError
from cartilage_fem.parallel import global_min

SECONDARY_DIRECTIONS = np.array(
    [[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [-1, 1, 1], [1, -1, 1], [1, 1, -1]], dtype=float
)
SECONDARY_DIRECTIONS /= np.linalg.norm(SECONDARY_DIRECTIONS, axis=1)[:, None]


@dataclass(frozen=True)
class ArcadeZones:
    """Zone boundaries in normalised height h = 1 - z (0 at the bone, 1 at the surface).

    Attributes:
        deep_end: top of the deep zone, in h (paper: 0.7).
        superficial_start: bottom of the superficial zone, in h (paper: 0.975).
        profile: how theta rises across the middle zone, "linear" in h, or "circular" (the fibre
            path is a quarter circle, sin(theta) linear in h).

    Raises:
        InputError: unless 0 < deep_end < superficial_start <= 1, or an unknown profile.
    """

    deep_end: float = 0.7
    superficial_start: float = 0.975
    profile: str = "linear"

    def __post_init__(self):
        if not 0.0 < self.deep_end < self.superficial_start <= 1.0:
            raise InputError(
                "arcade zones need 0 < deep_end < superficial_start <= 1 (heights from the bone), "
                f"got deep_end = {self.deep_end}, superficial_start = {self.superficial_start}"
            )
        if self.profile not in ("linear", "circular"):
            raise InputError(f"arcade profile must be 'linear' or 'circular', got {self.profile!r}")

    def angle(self, depth):
        """theta(z) in radians (UFL): 0 in the deep zone, pi/2 in the superficial zone.

        Args:
            depth: normalised depth z (0 at the surface, 1 at the bone), a Function or UFL.

        Returns:
            theta (rad, UFL), the angle of the primary fibres from the bone's normal e_z.
        """
        h = 1.0 - depth
        s = ufl.max_value(ufl.min_value((h - self.deep_end) / (self.superficial_start - self.deep_end), 1.0), 0.0)
        return s * np.pi / 2 if self.profile == "linear" else ufl.asin(s)


def fibre_densities(collagen_fraction, primary_to_secondary: float):
    """rho_i: rho_tot C/(2C + 7) for each primary fibre, rho_tot/(2C + 7) for each secondary.

    Args:
        collagen_fraction: rho_tot = rho_c,tot (-), a number, Function or UFL expression.
        primary_to_secondary: C, the density ratio of a primary to a secondary fibre (-).

    Returns:
        The 9 densities rho_i (-), the 2 primary fibres first.
    """
    C = primary_to_secondary
    return [collagen_fraction * C / (2 * C + 7)] * 2 + [collagen_fraction / (2 * C + 7)] * 7


def radial_direction(msh, axis_point=(0.0, 0.0)):
    """e_r about a vertical axis through axis_point (UFL).

    On the axis itself, e_x (a choice: the radial direction is undefined there, and any
    horizontal one is as good).

    Args:
        msh: the mesh.
        axis_point: (x, y) of the axis (mm).

    Returns:
        The horizontal unit vector e_r (UFL 3-vector).
    """
    x = ufl.SpatialCoordinate(msh)
    r_vec = ufl.as_vector([x[0] - axis_point[0], x[1] - axis_point[1], 0.0])
    r = ufl.sqrt(ufl.dot(r_vec, r_vec))
    return ufl.conditional(ufl.gt(r, 1e-12), r_vec / ufl.max_value(r, 1e-12), ufl.as_vector([1.0, 0.0, 0.0]))


@dataclass
class FibreNetwork:
    """Reference fibre directions as P1 vector Functions, primary fibres first.

    Not necessarily unit: the material normalises them.

    Attributes:
        directions: one P1 vector Function per fibre (the FRPVES network: 2 primary, 7 secondary).

    Raises:
        InputError: a direction of zero length somewhere (on any rank).
    """

    directions: list

    def __post_init__(self):
        for i, d in enumerate(self.directions):
            norms = np.linalg.norm(d.x.array.reshape(-1, 3), axis=1)
            shortest = global_min(d.function_space.mesh.comm, norms)
            if not shortest > 1e-8:
                raise InputError(f"fibre direction {i + 1} ({d.name}) has zero length somewhere")

    @classmethod
    def arcade(cls, depth: fem.Function, zones: ArcadeZones = ArcadeZones(), split_line=None,
               normal=None) -> "FibreNetwork":
        """The 9-fibre network: arcade primary fibres (Benninghoff) and 7 secondary ones.

        Args:
            depth: normalised depth z (0 at the surface, 1 at the bone), a Function on the mesh.
            zones: where the primary fibres turn (ArcadeZones; the paper's by default).
            split_line: the split-line direction, a UFL vector field (default: radial about the
                z axis); with a normal, its projection on the local tangent plane is used.
            normal: the local normal of the layer, a UFL unit vector field pointing to the
                surface (e.g. geometry.depth.surface_normal of a Laplace depth); default e_z,
                the flat plug.

        Returns:
            The network, the 2 primary fibres ±sin(theta) e_split + cos(theta) n first (n the
            normal, e_split the split line in the tangent plane), then the 7 secondary ones
            along SECONDARY_DIRECTIONS.
        """
        msh = depth.function_space.mesh
        V = fem.functionspace(msh, ("Lagrange", 1, (3,)))
        e_split = radial_direction(msh) if split_line is None else split_line
        if normal is None:
            n = ufl.as_vector([0.0, 0.0, 1.0])
        else:
            n = normal
            tangent = e_split - ufl.dot(e_split, n) * n
            e_split = tangent / ufl.sqrt(ufl.dot(tangent, tangent))
        theta = zones.angle(depth)
        primary = [ufl.sin(theta) * e_split + ufl.cos(theta) * n, -ufl.sin(theta) * e_split + ufl.cos(theta) * n]
        directions = [fem.Function(V, name=f"fibre_{i + 1}") for i in range(2 + len(SECONDARY_DIRECTIONS))]
        for f, expr in zip(directions, primary):
            f.interpolate(fem.Expression(expr, V.element.interpolation_points))
        for f, vector in zip(directions[2:], SECONDARY_DIRECTIONS):
            f.x.array.reshape(-1, 3)[:] = vector
        return cls(directions)
