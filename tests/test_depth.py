"""The normalised depth and the fibres of any layer from the mesh (geometry.depth).

References: on the flat plug the Laplace depth is the analytic 1 - z / thickness, which P1
represents exactly (asserted to the solver tolerance), its normal is e_z, and the arcade built
from them is the plug's analytic arcade. On an octant of a spherical shell (bone r = 1 mm,
surface r = 1.2 mm) the depth is the radial harmonic z = (1/r - 1/R_s) / (1/R_b - 1/R_s), the
normal e_r. Measured L2 errors of P1 at element sizes 0.1 / 0.05 / 0.025 mm: depth 3.4e-3 /
1.6e-3 / 4.4e-4 (rates 1.1, 1.9: h^2 once the 0.2 mm shell has more than two elements across),
normal 2.0e-2 / 1.7e-2 / 9.6e-3 (P1 gradients, first order, pre-asymptotic). Asserted on the two
finer sizes: a depth rate > 1.7 and a falling normal error.
"""

import gmsh
import numpy as np
import pytest
import ufl
from dolfinx import fem
from mpi4py import MPI

from cartilage_fem.errors import InputError
from cartilage_fem.geometry import depth_from_surfaces, quarter_plug, surface_normal
from cartilage_fem.geometry.quarter_cylinder import distribute, on_rank0
from cartilage_fem.materials import FibreNetwork, depth_from_coordinate
from cartilage_fem.parallel import global_max

R_BONE, R_SURFACE = 1.0, 1.2


def test_the_laplace_depth_of_the_flat_plug_is_its_coordinate(comm):
    domain = quarter_plug(comm, "coarse")
    depth = depth_from_surfaces(domain, surface="top", bone="bottom")
    analytic = depth_from_coordinate(domain.mesh, surface=1.0, bone=0.0)
    assert global_max(comm, np.abs(depth.x.array - analytic.x.array)) < 1e-9

    laplace = FibreNetwork.arcade(depth, normal=surface_normal(depth))
    flat = FibreNetwork.arcade(analytic)
    for ours, reference in zip(laplace.directions, flat.directions):
        assert global_max(comm, np.abs(ours.x.array - reference.x.array)) < 1e-7


def shell_octant(comm, size):
    """x, y, z >= 0 between the spheres r = R_BONE ("bone") and r = R_SURFACE ("surface")."""
    faces = {"bone": 1, "surface": 2, "cut": 3}

    def work():
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.add("shell")
        occ = gmsh.model.occ
        shell, _ = occ.cut([(3, occ.addSphere(0, 0, 0, R_SURFACE))], [(3, occ.addSphere(0, 0, 0, R_BONE))])
        (volume,), _ = occ.intersect(shell, [(3, occ.addBox(0, 0, 0, 2, 2, 2))])
        occ.synchronize()
        gmsh.model.addPhysicalGroup(3, [volume[1]], 1, name="cartilage")
        groups = {name: [] for name in faces}
        for _, tag in gmsh.model.getBoundary([volume], oriented=False):
            lo, hi = gmsh.model.getParametrizationBounds(2, tag)
            point = np.array(gmsh.model.getValue(2, tag, 0.5 * (np.array(lo) + np.array(hi))))
            r = np.linalg.norm(point)
            groups["bone" if abs(r - R_BONE) < 1e-6 else "surface" if abs(r - R_SURFACE) < 1e-6 else "cut"].append(tag)
        for name, tags in groups.items():
            gmsh.model.addPhysicalGroup(2, tags, faces[name], name=name)
        gmsh.option.setNumber("Mesh.MeshSizeMax", size)
        gmsh.option.setNumber("Mesh.MeshSizeMin", size)
        gmsh.model.mesh.generate(3)

    on_rank0(comm, work, "spherical-shell")
    return distribute(comm, faces)


def shell_errors(comm, size):
    """L2 errors (over the shell) of the depth and of the normal (its angle to e_r, rad)."""
    domain = shell_octant(comm, size)
    depth = depth_from_surfaces(domain, surface="surface", bone="bone")
    x = ufl.SpatialCoordinate(domain.mesh)
    r = ufl.sqrt(ufl.dot(x, x))
    exact = (1 / r - 1 / R_SURFACE) / (1 / R_BONE - 1 / R_SURFACE)
    dx = ufl.Measure("dx", domain=domain.mesh, metadata={"quadrature_degree": 4})

    def l2(expression):
        return np.sqrt(comm.allreduce(fem.assemble_scalar(fem.form(expression**2 * dx)), op=MPI.SUM))

    normal_error = ufl.sqrt(ufl.dot(surface_normal(depth) - x / r, surface_normal(depth) - x / r))
    return l2(depth - exact), l2(normal_error)


def test_the_laplace_depth_of_a_spherical_shell_converges_to_the_radial_harmonic(comm):
    (coarse, coarse_normal), (fine, fine_normal) = shell_errors(comm, 0.05), shell_errors(comm, 0.025)
    rate = np.log2(coarse / fine)
    print(f"depth L2 errors {coarse:.3e}, {fine:.3e} (rate {rate:.2f}); "
          f"normal {coarse_normal:.3e}, {fine_normal:.3e} (rate {np.log2(coarse_normal / fine_normal):.2f})")
    assert fine < 6e-4 and rate > 1.7
    assert fine_normal < 0.8 * coarse_normal


def test_the_same_face_for_surface_and_bone_is_refused(comm):
    domain = quarter_plug(comm, None, fine_size=0.4, coarse_size=1.0)
    with pytest.raises(InputError, match="different faces"):
        depth_from_surfaces(domain, surface="top", bone="top")
    with pytest.raises(InputError, match="unknown boundary"):
        depth_from_surfaces(domain, surface="articular", bone="bottom")
