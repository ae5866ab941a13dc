"""The normalised depth of any cartilage layer, and its local normal, from the mesh alone.

The composition (Eq. 9) and the arcade fibres are given as functions of the normalised depth z:
0 at the articular surface, 1 at the bone. On a flat plug z is a coordinate
(materials.composition.depth_from_coordinate); on a curved layer (a condyle, a tibial plateau, a
patella) it is the solution of Laplace's equation

    -div grad z = 0 in the cartilage,   z = 0 on the articular surface,   z = 1 on the bone,

with no flux through the other faces (cuts and symmetry planes). z rises monotonically from the
surface to the bone, and its level sets are the layers of equal depth; -grad z / ``|grad z|`` is the
local normal, pointing from the bone to the surface (e_z on a flat plug). On a flat layer of
uniform thickness the solution is the linear coordinate itself, which P1 elements represent
exactly.
"""

import ufl
from dolfinx import fem
from dolfinx.fem.petsc import LinearProblem

from cartilage_fem.errors import InputError
from cartilage_fem.geometry.domain import Domain


def depth_from_surfaces(domain: Domain, surface: str | int, bone: str | int, degree: int = 1,
                        petsc_options: dict | None = None) -> fem.Function:
    """The normalised depth z by a Laplace solve between the articular surface and the bone.

    Args:
        domain: the cartilage mesh with its named facet tags.
        surface: the articular surface's facet name or tag (z = 0).
        bone: the cartilage-bone interface's facet name or tag (z = 1).
        degree: the Lagrange degree of z (1 or 2).
        petsc_options: options of the linear solve (default: conjugate gradients with GAMG,
            relative tolerance 1e-12).

    Returns:
        z as a Lagrange Function named "depth" (0 <= z <= 1 up to the solver tolerance).

    Raises:
        InputError: an unknown facet name or tag, the same face for both, or a degree not 1 or 2.
    """
    if degree not in (1, 2):
        raise InputError(f"the depth's Lagrange degree must be 1 or 2, got {degree}")
    surface_tag, bone_tag = domain.tag(surface), domain.tag(bone)
    if surface_tag == bone_tag:
        raise InputError(f"the articular surface and the bone must be different faces, got tag {surface_tag} "
                         "for both")
    msh = domain.mesh
    V = fem.functionspace(msh, ("Lagrange", degree))
    conditions = []
    for tag, value in ((surface_tag, 0.0), (bone_tag, 1.0)):
        dofs = fem.locate_dofs_topological(V, msh.topology.dim - 1, domain.facets(tag))
        conditions.append(fem.dirichletbc(fem.Constant(msh, value), dofs, V))
    z, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    dx = ufl.Measure("dx", domain=msh, metadata={"quadrature_degree": 2 * (degree - 1)})
    a = ufl.inner(ufl.grad(z), ufl.grad(v)) * dx
    L = fem.Constant(msh, 0.0) * v * dx
    options = {"ksp_type": "cg", "pc_type": "gamg", "ksp_rtol": 1e-12, "ksp_atol": 1e-14,
               "ksp_error_if_not_converged": True, **(petsc_options or {})}
    problem = LinearProblem(a, L, bcs=conditions, petsc_options=options, petsc_options_prefix="cartilage_depth_")
    depth = problem.solve()
    depth.name = "depth"
    return depth


def surface_normal(depth: fem.Function):
    """The local normal of the layers of equal depth, n = -grad z / ``|grad z|`` (UFL unit vector),
    pointing from the bone towards the articular surface."""
    gradient = ufl.grad(depth)
    return -gradient / ufl.sqrt(ufl.dot(gradient, gradient))
