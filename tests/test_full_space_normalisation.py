"""Eq. 10 as printed (NonlocalAverage normalisation "full_space") against closed forms.

A uniform field averages to the share of the (truncated) kernel inside the body. At a depth d
below a flat free face (farther than R from every other free face) that share is the half-space
closed form 1 - cap(d/l) / P(χ₃ < R/l) (nonlocal_averaging.half_space_share, Φ-based); checked
here against an independent adaptive quadrature of the kernel and, for a large cutoff, against
Φ(d/l). At a symmetry plane the mirror images restore the missing half: the share is 1.

Two meshes: hexahedra of edge l (resolved: the share is the discrete sum) and hexahedra 6 l wide
in plane (the r1 plug's 0.15 mm; not resolved: the analytic share of the distance to the free
surface).
"""

import numpy as np
import pytest
from dolfinx import mesh
from mpi4py import MPI
from scipy import integrate, stats
from scipy.spatial import cKDTree

from cartilage_fem.errors import InputError
from cartilage_fem.nonlocal_averaging import NonlocalAverage, half_space_share
from cartilage_fem.quadrature import quadrature_space

LENGTH = 0.025  # mm
RADIUS = 3 * LENGTH


def quadrature_share(depth, l, R):
    """The kernel truncated at R inside the half space at the given depth, by adaptive quadrature
    of the Gaussian over the discs parallel to the face (independent of the closed form)."""
    def disc(s):
        return np.exp(-0.5 * (s / l) ** 2) - np.exp(-0.5 * (R / l) ** 2)

    lo = -min(depth, R)
    return (integrate.quad(disc, lo, R, epsabs=0, epsrel=1e-12)[0]
            / integrate.quad(disc, -R, R, epsabs=0, epsrel=1e-12)[0])


def test_half_space_share_is_the_closed_form():
    depths = np.array([0.0, 0.3, 1.0, 2.0, 2.9, 3.0, np.inf])
    reference = [quadrature_share(d * LENGTH, LENGTH, RADIUS) if np.isfinite(d) else 1.0 for d in depths]
    assert half_space_share(depths, 3.0) == pytest.approx(reference, abs=1e-12)
    # untruncated limit (exp(-50) is below roundoff): Φ(d/l)
    assert half_space_share(depths[:5], 10.0) == pytest.approx(stats.norm.cdf(depths[:5]), abs=1e-12)


def box_average(comm, cells, side, symmetry=True):
    """A uniform field averaged with "full_space" on [0, side] (cells per direction), the face
    x = 0 a symmetry plane (or free): (owned points, averages, operator)."""
    msh = mesh.create_box(comm, [[0.0] * 3, list(side)], list(cells), mesh.CellType.hexahedron)
    Q = quadrature_space(msh, 2)
    facets = mesh.locate_entities_boundary(msh, 2, lambda x: np.isclose(x[0], 0.0))
    average = NonlocalAverage(Q, LENGTH, normalisation="full_space", symmetry_facets=[facets] if symmetry else [])
    x = Q.tabulate_dof_coordinates()[: Q.dofmap.index_map.size_local]
    return x, average.average(np.ones(len(x))), average


def near_faces(x, side):
    """Points within 2 l of the free face z = 0 and within 2 l of the symmetry plane x = 0, each
    farther than R from every other face."""
    inner = lambda k: (x[:, k] > RADIUS) & (x[:, k] < side[k] - RADIUS)  # noqa: E731
    free = (x[:, 2] < 2 * LENGTH) & (x[:, 0] < side[0] - RADIUS) & inner(1)
    mirror = (x[:, 0] < 2 * LENGTH) & inner(1) & inner(2)
    return free, mirror


@pytest.mark.parametrize("cells, side, resolved, tolerance", [
    # edge l: the discrete sum; measured 8.9e-4 (free face), 1.3e-3 (symmetry plane), the
    # quadrature error of 2 x 2 x 2 Gauss points on cells of edge l (cf. the per-point operator's
    # normaliser, 2.6e-4 at 1.33 l tetrahedra in test_nonlocal_averaging)
    ((10, 10, 10), (0.25, 0.25, 0.25), True, 2.5e-3),
    # 6 l in plane, l through the thickness: the analytic share, exact but for roundoff
    ((4, 4, 12), (0.6, 0.6, 0.3), False, 1e-13),
])
def test_uniform_field_gives_the_half_space_share_and_one_at_symmetry(cells, side, resolved, tolerance):
    x, averaged, average = box_average(MPI.COMM_SELF, cells, side)
    assert average.resolved.all() if resolved else not average.resolved.any()
    free, mirror = near_faces(x, side)
    assert free.sum() > 100 and mirror.sum() > 50
    expected = half_space_share(x[free, 2] / LENGTH, 3.0)
    assert np.abs(averaged[free] - expected).max() < tolerance
    assert np.abs(averaged[mirror] - 1.0).max() < tolerance
    # what the test resolves: the share at the face's nearest points is far from 1
    assert expected.min() < 0.65
    assert np.abs(average.share - averaged).max() < 1e-14  # the row sums


def test_without_the_symmetry_plane_its_face_is_free():
    x, averaged, _ = box_average(MPI.COMM_SELF, (4, 4, 12), (0.6, 0.6, 0.3), symmetry=False)
    _, mirror = near_faces(x, (0.6, 0.6, 0.3))
    assert np.abs(averaged[mirror] - half_space_share(x[mirror, 0] / LENGTH, 3.0)).max() < 1e-13


def test_bad_symmetry_planes_are_input_errors():
    msh = mesh.create_box(MPI.COMM_SELF, [[0.0] * 3, [0.2, 0.2, 0.2]], [2, 2, 2], mesh.CellType.hexahedron)
    Q = quadrature_space(msh, 2)
    plane = lambda k: mesh.locate_entities_boundary(msh, 2, lambda x: np.isclose(x[k], 0.0))  # noqa: E731
    bent = np.concatenate([plane(0), plane(1)])
    with pytest.raises(InputError, match="plane"):
        NonlocalAverage(Q, LENGTH, normalisation="full_space", symmetry_facets=[bent])
    with pytest.raises(InputError, match="perpendicular"):
        far = mesh.locate_entities_boundary(msh, 2, lambda x: np.isclose(x[0], 0.2))
        NonlocalAverage(Q, LENGTH, normalisation="full_space", symmetry_facets=[plane(0), far])
    with pytest.raises(InputError, match="full_space"):
        NonlocalAverage(Q, LENGTH, symmetry_facets=[plane(0)])
    with pytest.raises(InputError, match="normalisation"):
        NonlocalAverage(Q, LENGTH, normalisation="printed")


@pytest.mark.mpi
@pytest.mark.parametrize("cells, side", [((10, 4, 4), (0.25, 0.1, 0.1)), ((8, 2, 6), (1.2, 0.3, 0.15))])
def test_full_space_is_independent_of_the_number_of_ranks(cells, side):
    # Reference: the same operator on MPI.COMM_SELF (resolved, then not: mirror images and the
    # free-surface triangles from other ranks). Sums in another order: roundoff.
    world = MPI.COMM_WORLD
    x_n, f_n, average_n = box_average(world, cells, side)
    assert world.allreduce(int(len(x_n) > 0), op=MPI.SUM) == world.size
    x_1, f_1, average_1 = box_average(MPI.COMM_SELF, cells, side)
    assert average_n.nonzeros == average_1.nonzeros
    distance, match = cKDTree(x_1).query(x_n)
    assert distance.max(initial=0.0) < 1e-12
    assert np.abs(f_n - f_1[match]).max(initial=0.0) < 1e-12
    assert np.abs(f_1 - 1).max() > 0.3  # the shares are not trivial


def test_the_indentation_study_mirrors_its_symmetry_planes():
    # A column of the study's (0.3 mm box, 0.15 mm = 6 l wide cells: the analytic share) with
    # the quarter plug's boundary names: next to x = 0 and y = 0 nothing is lost, so the share
    # is the plate's, s(z/l) + s((H - z)/l) - 1 of the bone and the top (the probe,
    # truncated kernel), to roundoff.
    from cartilage_fem.geometry import create_box
    from cartilage_fem.geometry.domain import Domain
    from cartilage_fem.materials.damage import DamageParameters
    from cartilage_fem.studies.indentation import IndentationStudy, build

    box = create_box(MPI.COMM_SELF, (0.3, 0.3, 0.3), (2, 2, 12), "hexahedron")
    names = {"bottom": "bottom", "top": "top", "lateral": "x1", "symmetry_x": "x0", "symmetry_y": "y0"}
    domain = Domain(box.mesh, box.facet_tags, {k: box.boundaries[v] for k, v in names.items()})
    study = IndentationStudy(thickness=0.3, indentation_depth=0.1, indenter_radius=0.05, plug_radius=0.3,
                             displacement_degree=1, quadrature_degree=2, cell_type="hexahedron",
                             damage=DamageParameters(normalisation="full_space"))
    damage = build(study, MPI.COMM_SELF, domain).problem.solid.damage
    x, share = damage.points, damage.averaging.share
    column = (x[:, 0] < 0.15) & (x[:, 1] < 0.15)  # farther than R from x = 0.3 and y = 0.3
    assert np.any(np.all(x[column, :2] < 1.5 * LENGTH, axis=1))  # points whose kernel both planes cut
    plate = half_space_share(x[:, 2] / LENGTH, 3.0) + half_space_share((0.3 - x[:, 2]) / LENGTH, 3.0) - 1
    assert np.abs(share - plate)[column].max() < 1e-13
    assert plate[column].min() < 0.6
