"""Non-local averaging (Eq. 10) against closed forms of the continuous Gaussian average.

References (docs/verification.md §5): with the normalised weight, on a segment [0, L] the normaliser
is V(x) = l √(π/2) [erf(x/(l√2)) + erf((L - x)/(l√2))], so V(0)/V∞ = 0.5, V(l)/V∞ = 0.841345,
V(2l)/V∞ = 0.977250; a constant field averages to itself everywhere; a linear field ξ averages at
x = 0 to l √(2/π) = 0.797885 l and at x = l to 1.287600 l (half-space, untruncated kernel).

In 3-D the operator truncates the kernel at the sphere |x - ξ| = R. For a point at depth a below
a plane face (and farther than R from every other face) the average of a field that varies along
the face normal only is a 1-D average with the effective kernel (integrate the Gaussian over the
disc of radius √(R² - s²) parallel to the face):

  g(s) = exp(-s²/(2l²)) - exp(-R²/(2l²)),   -min(a, R) <= s <= R,

so the references below are 1-D integrals of g, computed with scipy's adaptive quadrature.

The discrete operator is a quadrature of those integrals with the mesh's points, whose spacing is
comparable with l at the meshes used here (h = 2 l and 1.33 l), and the kernel's 1.1 % jump at R
cuts through cells, so the error is no clean power of h: the tolerances are the errors measured on
each mesh (given next to them) with a margin of about 1.5, and the tests assert that refinement
reduces the error.
"""

import basix
import numpy as np
import pytest
from dolfinx import fem, mesh
from mpi4py import MPI
from scipy import integrate, special, stats
from scipy.sparse import csr_matrix
from scipy.spatial import cKDTree

from cartilage_fem.errors import InputError
from cartilage_fem.nonlocal_averaging import NonlocalAverage
from cartilage_fem.quadrature import quadrature_space

LENGTH = 0.025  # mm, l
RADIUS = 3 * LENGTH  # the default truncation


# -- continuous references ------------------------------------------------------------------------
def segment_normaliser_ratio(x, L, l):
    """V(x)/V∞ on [0, L], untruncated Gaussian (notes §5)."""
    return 0.5 * (special.erf(x / (l * np.sqrt(2))) + special.erf((L - x) / (l * np.sqrt(2))))


def segment_linear_mean(x, L, l):
    """Average of the field ξ at x on [0, L], untruncated: the mean of a normal distribution
    N(x, l²) truncated to [0, L]."""
    a, b = -x / l, (L - x) / l
    return x + l * (stats.norm.pdf(a) - stats.norm.pdf(b)) / (stats.norm.cdf(b) - stats.norm.cdf(a))


def half_space(depth, l, R):
    """(normaliser / interior normaliser, average of the field ξ) at a point at the given depth
    below a plane face, kernel truncated at the sphere of radius R (effective 1-D kernel g)."""
    def g(s):
        return np.exp(-0.5 * (s / l) ** 2) - np.exp(-0.5 * (R / l) ** 2)

    def quad(f, lo):
        return integrate.quad(f, lo, R, epsabs=0.0, epsrel=1e-12, limit=200)[0]

    lo = -min(depth, R)
    weight = quad(g, lo)
    return weight / quad(g, -R), depth + quad(lambda s: s * g(s), lo) / weight


def ball_normaliser(l, R):
    """Σ α0 V of an interior point: the Gaussian integrated over the ball of radius R."""
    return (2 * np.pi * l**2) ** 1.5 * stats.chi.cdf(R / l, 3)


def test_closed_forms_reproduce_the_verification_notes():
    # The references themselves, against the numbers in the notes (given to 6 digits).
    L, l = 1.0, LENGTH
    assert segment_normaliser_ratio(np.array([0, l, 2 * l]), L, l) == pytest.approx([0.5, 0.841345, 0.977250], abs=1e-6)
    assert segment_linear_mean(0.0, L, l) / l == pytest.approx(0.797885, abs=1e-6)
    assert segment_linear_mean(l, L, l) / l == pytest.approx(1.287600, abs=1e-6)
    # the truncated half-space reference tends to them as R grows (exp(-50) is below roundoff)
    assert half_space(0.0, l, 10 * l)[0] == pytest.approx(0.5, abs=1e-12)
    assert half_space(0.0, l, 10 * l)[1] / l == pytest.approx(np.sqrt(2 / np.pi), abs=1e-10)
    assert half_space(l, l, 10 * l)[1] == pytest.approx(segment_linear_mean(l, L, l), abs=1e-12)


# -- 1-D segment: the notes' case itself ----------------------------------------------------------
def segment_errors(cells, degree, L=1.0, l=0.05):
    """Max errors of the normaliser ratio and of the average of ξ (in units of l) on [0, L].
    cutoff 8: the truncated tail, exp(-32) ~ 1e-14, is below every tolerance here."""
    Q = quadrature_space(mesh.create_interval(MPI.COMM_SELF, cells, [0.0, L]), degree)
    average = NonlocalAverage(Q, l, cutoff=8.0)
    x = Q.tabulate_dof_coordinates()[:, 0]
    normaliser = average.normaliser / (l * np.sqrt(2 * np.pi))
    assert np.abs(average.average(np.ones_like(x)) - 1).max() < 1e-14
    return (np.abs(normaliser - segment_normaliser_ratio(x, L, l)).max(),
            np.abs(average.average(x) - segment_linear_mean(x, L, l)).max() / l)


def test_segment_matches_the_closed_forms():
    # [0, 1], l = 0.05: the point sums are Gauss quadratures of smooth integrals, so they converge
    # at the rules' order. 3-point rules, 200 cells (h = l/10): measured 1.1e-12, 5.8e-12 l.
    normaliser, mean = segment_errors(200, 4)
    assert normaliser < 5e-12 and mean < 2e-11
    # 2-point rules converge as h^4: measured 2.0e-7 -> 1.3e-8 (normaliser), 8.3e-7 -> 5.4e-8 (mean)
    coarse, fine = segment_errors(100, 2), segment_errors(200, 2)
    assert np.log2(coarse[0] / fine[0]) == pytest.approx(4, abs=0.2)
    assert np.log2(coarse[1] / fine[1]) == pytest.approx(4, abs=0.2)


# -- 3-D boxes ------------------------------------------------------------------------------------
def box(side, cells, degree=2):
    msh = mesh.create_box(MPI.COMM_SELF, [[0.0] * 3, [side] * 3], [cells] * 3, mesh.CellType.tetrahedron)
    return quadrature_space(msh, degree)


@pytest.fixture(scope="module")
def coarse():
    """h = 0.05 = 2 l, quadrature degree 2 (4 points a tetrahedron): 12288 points."""
    Q = box(0.4, 8)
    return Q, NonlocalAverage(Q, LENGTH)


@pytest.fixture(scope="module")
def fine():
    """h = 0.033 = 1.33 l: 17496 points, ~850 neighbours each."""
    Q = box(0.3, 9)
    return Q, NonlocalAverage(Q, LENGTH)


def test_point_volumes_are_quadrature_weights_times_cell_volume(coarse):
    # every tetrahedron of create_box has volume h³/6 and basix's weights sum to 1/6
    Q, average = coarse
    h = 0.4 / 8
    _, weights = basix.make_quadrature(basix.CellType.tetrahedron, 2)
    assert np.abs(average.volumes[Q.dofmap.list] - weights * h**3).max() < 1e-15 * h**3
    assert average.volumes.sum() == pytest.approx(0.4**3, rel=1e-14)


def test_constant_field_is_reproduced_everywhere(coarse):
    # normalised rows sum to 1: what is left is roundoff (measured 6.7e-15), boundaries included
    Q, average = coarse
    f, f_bar = fem.Function(Q), fem.Function(Q)
    f.x.array[:] = 3.0
    average.apply(f, f_bar)
    assert np.abs(f_bar.x.array - 3.0).max() < 1e-14 * 3.0


@pytest.mark.parametrize("mesh_fixture, linear_tol, normaliser_tol", [
    ("coarse", 1.0e-2, 6.0e-3),   # measured 7.3e-3 l, 4.0e-3
    ("fine", 2.5e-3, 5.0e-4),     # measured 1.6e-3 l, 2.6e-4
])
def test_linear_field_is_reproduced_in_the_interior(mesh_fixture, linear_tol, normaliser_tol, request):
    # farther than R from every face the neighbourhood is a whole ball: the Gaussian is symmetric,
    # so a linear field comes back unchanged and the normaliser is the ball integral
    Q, average = request.getfixturevalue(mesh_fixture)
    x = Q.tabulate_dof_coordinates()
    side = x.max()
    interior = np.all((x > RADIUS) & (x < side - RADIUS), axis=1)
    assert interior.sum() > 1000
    error = np.abs(average.average(x) - x)[interior].max() / LENGTH
    assert error < linear_tol
    assert np.abs(average.normaliser[interior] / ball_normaliser(LENGTH, RADIUS) - 1).max() < normaliser_tol


def boundary_errors(Q, average):
    """Max errors of the normaliser ratio and of the average of f = x (in units of l) at the
    points within 2 l of the face x = 0 and farther than R from the other faces."""
    x = Q.tabulate_dof_coordinates()
    side = x.max()
    near = (x[:, 0] < 2 * LENGTH) & np.all((x[:, 1:] > RADIUS) & (x[:, 1:] < side - RADIUS), axis=1)
    reference = np.array([half_space(depth, LENGTH, RADIUS) for depth in x[near, 0]])
    normaliser = average.normaliser[near] / ball_normaliser(LENGTH, RADIUS)
    mean = average.average(x[:, 0].copy())[near]
    return np.abs(normaliser - reference[:, 0]).max(), np.abs(mean - reference[:, 1]).max() / LENGTH, near.sum()


def test_boundary_average_matches_the_half_space(coarse, fine):
    # measured: coarse 4.1e-3 (normaliser), 1.23e-2 l (mean); fine 7.2e-4, 1.8e-3 l
    normaliser_coarse, mean_coarse, points_coarse = boundary_errors(*coarse)
    normaliser_fine, mean_fine, points_fine = boundary_errors(*fine)
    assert min(points_coarse, points_fine) > 500
    assert normaliser_coarse < 6e-3 and mean_coarse < 2e-2
    assert normaliser_fine < 1.2e-3 and mean_fine < 3e-3
    # refinement reduces both (measured by 5.7 and 7)
    assert normaliser_fine < normaliser_coarse / 3 and mean_fine < mean_coarse / 3
    # what the test resolves: at the face the average of x is shifted inwards by 0.772 l (0.798 l
    # untruncated), hundreds of times the error
    assert half_space(0.0, LENGTH, RADIUS)[1] / LENGTH > 100 * mean_fine


def test_kernel_is_symmetric(coarse):
    # W_ij N_i / V_j = α0(|x_i - x_j|): symmetric in i, j to roundoff (a few ulp of values <= 1)
    Q, average = coarse
    indptr, columns, values = average.matrix.getValuesCSR()
    n = len(average.volumes)
    W = csr_matrix((values, columns, indptr), shape=(n, n))
    kernel = csr_matrix(W.multiply(average.normaliser[:, None]).multiply(1 / average.volumes[None, :]))
    assert abs(kernel - kernel.T).max() < 1e-15  # kernel values >= exp(-4.5): the pattern too
    assert kernel.diagonal() == pytest.approx(np.ones(n), abs=1e-15)


def test_sizes_count_the_pairs_within_the_radius(coarse):
    Q, average = coarse
    x = Q.tabulate_dof_coordinates()
    tree = cKDTree(x)
    pairs = int(tree.count_neighbors(tree, RADIUS))  # ordered pairs, self-pairs included
    assert average.nonzeros == pairs
    assert average.points == len(x)
    assert average.mean_nonzeros_per_row == pytest.approx(pairs / len(x))
    assert average.bytes_per_point == pytest.approx(12 * pairs / len(x) + 4)


def test_block_functions_average_each_component(coarse):
    # 3 components at once (one product with a dense block) == 3 scalar averages, to roundoff
    Q, average = coarse
    msh = Q.mesh
    Q3 = quadrature_space(msh, 2, (3,))
    x = Q.tabulate_dof_coordinates()
    fields = np.stack([np.sin(20 * x[:, 0]), x[:, 1] * x[:, 2], np.exp(x[:, 2])], axis=1)
    f3, f3_bar = fem.Function(Q3), fem.Function(Q3)
    f3.x.array[:] = fields.ravel()
    average.apply(f3, f3_bar)
    f, f_bar = fem.Function(Q), fem.Function(Q)
    for component in range(3):
        f.x.array[:] = fields[:, component]
        average.apply(f, f_bar)
        assert np.abs(f3_bar.x.array[component::3] - f_bar.x.array).max() < 1e-14
    average.apply(f, f)  # in place
    assert np.abs(f.x.array - f_bar.x.array).max() == 0.0
    assert np.abs(average.average(fields) - f3_bar.x.array.reshape(-1, 3)).max() == 0.0
    # the dense work block is kept between calls: a second call must see the new values
    assert np.abs(average.average(2 * fields) - 2 * f3_bar.x.array.reshape(-1, 3)).max() < 1e-14


def test_bad_input_is_an_input_error(coarse):
    Q, average = coarse
    for length, cutoff in [(0.0, 3.0), (-0.025, 3.0), (np.nan, 3.0), (0.025, 0.0), (0.025, -1.0)]:
        with pytest.raises(InputError):
            NonlocalAverage(Q, length, cutoff)
    with pytest.raises(InputError, match="scalar quadrature space"):
        NonlocalAverage(fem.functionspace(Q.mesh, ("Lagrange", 1)), LENGTH)
    with pytest.raises(InputError, match="scalar quadrature space"):
        NonlocalAverage(quadrature_space(Q.mesh, 2, (3,)), LENGTH)
    with pytest.raises(InputError, match="quadrature points"):  # another degree: other points
        other = fem.Function(quadrature_space(Q.mesh, 1))
        average.apply(other, other)
    with pytest.raises(InputError, match="shape"):
        average.average(np.zeros(7))
    # a rule with a negative weight would give a point a negative measure (basix's degree-3
    # rule on tetrahedra: -2/15); the hexahedra's degree 3 is Gauss' 2x2x2
    with pytest.raises(InputError, match="degree 3 on a tetrahedron has a negative weight.*degree 2 or 4"):
        quadrature_space(Q.mesh, 3)
    hexahedra = mesh.create_unit_cube(MPI.COMM_SELF, 1, 1, 1, mesh.CellType.hexahedron)
    assert quadrature_space(hexahedra, 3).dofmap.index_map.size_local == 8


# -- parallel -------------------------------------------------------------------------------------
MPI_LENGTH = 0.05  # R = 0.15: three element layers of the h = 0.05 mesh, the ghosts are one


def averaged_on(comm):
    """A non-trivial scalar and 2-component field averaged on a bar partitioned over comm (long
    enough that a rank's neighbourhood holds only part of the other ranks' points):
    (owned point coordinates, averages, 2-component averages, coordinates and averages at the
    ghost points, the operator)."""
    msh = mesh.create_box(comm, [[0.0] * 3, [1.2, 0.3, 0.3]], [24, 6, 6], mesh.CellType.tetrahedron)
    Q, Q2 = quadrature_space(msh, 1), quadrature_space(msh, 1, (2,))
    average = NonlocalAverage(Q, MPI_LENGTH)
    x = Q.tabulate_dof_coordinates()
    field = np.sin(9 * x[:, 0]) * np.cos(5 * x[:, 1]) + x[:, 2] ** 2
    f, f_bar = fem.Function(Q), fem.Function(Q)
    f.x.array[:] = field
    average.apply(f, f_bar)
    f2, f2_bar = fem.Function(Q2), fem.Function(Q2)
    f2.x.array[:] = np.stack([field, np.exp(x[:, 0] + x[:, 1])], axis=1).ravel()
    average.apply(f2, f2_bar)
    owned = Q.dofmap.index_map.size_local
    return (x[:owned], f_bar.x.array[:owned].copy(), f2_bar.x.array.reshape(-1, 2)[:owned].copy(),
            x[owned:], f_bar.x.array[owned:].copy(), average)


def columns_beyond_the_ghosts(average) -> int:
    """Matrix columns of this rank that are neither owned nor ghost points: neighbours that only
    the bounding-box exchange can have brought."""
    index_map = average.space.dofmap.index_map
    lo, hi = index_map.local_range
    columns = np.unique(average.matrix.getValuesCSR()[1])
    outside = columns[(columns < lo) | (columns >= hi)]
    return int(np.setdiff1d(outside, index_map.ghosts).size)


@pytest.mark.mpi
def test_average_is_independent_of_the_number_of_ranks():
    # Reference: the same operator on MPI.COMM_SELF. Sums over the same neighbours in another
    # order differ by roundoff only (values are O(1)): < 1e-12.
    world = MPI.COMM_WORLD
    x_n, f_n, f2_n, x_ghost, f_ghost, average_n = averaged_on(world)
    assert world.allreduce(int(len(x_n) > 0), op=MPI.SUM) == world.size  # really distributed
    assert world.allreduce(columns_beyond_the_ghosts(average_n), op=MPI.SUM) > 0
    # and only what can be needed: every rank receives fewer points than the others own
    others = average_n.points - len(x_n)
    assert world.allreduce(int(average_n.halo_size < others), op=MPI.MIN) == 1

    x_1, f_1, f2_1, _, _, average_1 = averaged_on(MPI.COMM_SELF)
    assert average_n.nonzeros == average_1.nonzeros
    assert world.allreduce(len(x_n), op=MPI.SUM) == len(x_1)
    tree = cKDTree(x_1)
    distance, match = tree.query(x_n)
    assert distance.max(initial=0.0) < 1e-12
    assert np.abs(f_n - f_1[match]).max(initial=0.0) < 1e-12
    assert np.abs(f2_n - f2_1[match]).max(initial=0.0) < 1e-12
    # and the ghosts were updated from their owners
    distance, match = tree.query(x_ghost)
    assert distance.max(initial=0.0) < 1e-12
    assert np.abs(f_ghost - f_1[match]).max(initial=0.0) < 1e-12


@pytest.mark.mpi
def test_a_rank_without_points_takes_part_in_the_build():
    # all points on rank 0 (random, unit volumes): the others still join every collective call
    from dolfinx import common

    from cartilage_fem.nonlocal_averaging import averaging_matrix, exchange_halo, weight_blocks

    world = MPI.COMM_WORLD
    owned = 50 if world.rank == 0 else 0
    points = np.random.default_rng(0).random((owned, 3))
    indices, volumes = np.arange(owned, dtype=np.int64), np.ones(owned)
    halo = exchange_halo(world, points, indices, volumes, 0.3)
    assert len(halo[1]) == 0
    blocks = list(weight_blocks(points, points, indices, volumes, 50, 1.0, 0.3))
    A = averaging_matrix(world, common.IndexMap(world, owned), blocks)
    ones, rows = A.createVecs()
    ones.set(1.0)
    A.mult(ones, rows)
    assert np.abs(rows.array - 1).max(initial=0.0) < 1e-14
    assert A.getSize() == (50, 50)
