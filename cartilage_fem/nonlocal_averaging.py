"""Non-local averaging of quadrature-point fields (Eq. 10), the regularisation of the damage model.

Párraga Quiroga et al. (2017), after Pijaudier-Cabot & Bažant (1987): the strain that drives damage
at a point x_i is the weighted average of the local strain over a neighbourhood of size l,

  ``f̄_i = Σ_j w_ij f_j,   w_ij = α0(|x_i - x_j|) V_j / Σ_k α0(|x_i - x_k|) V_k,   α0(r) = exp(-r²/(2 l²))``,

summed over the quadrature points of the body within the truncation radius R = cutoff * l (the
Gaussian is 1.1 % of its peak at 3 l). V_j is the volume a point stands for (quadrature weight ×
``|det J|``), so the sum is a quadrature of the continuous average. Dividing each row by its own sum
makes a constant field come back exactly, also near the boundary, where the neighbourhood is cut
by the surface.

[choice] Normalisation (`normalisation`):

- ``"per_point"`` (the default): each row divided by its own sum, as above.
- ``"full_space"``: Eq. 10 as printed, w_ij = α0 V_j / ((2π)^{3/2} l³). The kernel's mass that
  falls outside the body is lost at free surfaces, and mirrored back at symmetry planes (the
  planes of a reduced model, `symmetry_facets`). The constant here is the mass of the kernel
  truncated at R, (2π)^{3/2} l³ P(χ₃ < R/l) (0.971 of the printed one at R = 3 l), so that the
  truncation itself takes nothing from the interior: a row's sum is then the share of the kernel
  inside the body (`share`), 1 in the interior and about 1/2 at a flat free surface. The rows
  are the per-point rows over the body and its mirror images, scaled by that share, which comes
  from one of two places, point by point:

  * where the mesh resolves l (the longest edge of the point's cell at most
    RESOLVED_EDGE l), the discrete sum itself, Σ_j α0 V_j over the points and their mirror
    images divided by the constant: it follows any shape of the surface;
  * where it does not, the analytic share of the truncated kernel inside the half space below
    the nearest free-surface point (`half_space_share` of the distance to the free surface,
    the boundary facets not on a symmetry plane): exact at a flat face farther than R from the
    others, an approximation at edges and curved faces. A mesh that does not resolve l cannot
    carry the discrete sum: with one point per l³ or fewer, Σ α0 V is dominated by the point's
    own volume.

  Mirror images are made for every set of symmetry planes (two planes: three images), so the
  planes must be flat and mutually perpendicular.

The weights are computed once, in the reference configuration, and kept as a PETSc AIJ matrix: one
row per owned quadrature point, columns in the global numbering of the quadrature index map, so
that averaging is one sparse matrix-vector product per field and step.

In parallel a neighbourhood reaches far beyond the one layer of ghost cells, so every rank sends to
every other rank the owned points that lie within R of that rank's bounding box (coordinates,
global indices, volumes); each rank then finds the neighbours of its owned points among its own
and the received points with a k-d tree. The mirror images are made from those (a point's image
is never nearer to a point of the body than the point itself), and the free-surface triangles of
the distance likewise exchanged by bounding box.
"""

import itertools

import basix
import numpy as np
import ufl
from dolfinx import fem, la
from dolfinx import mesh as dmesh
from mpi4py import MPI
from petsc4py import PETSc
from scipy import special
from scipy.sparse import coo_matrix
from scipy.spatial import cKDTree

from cartilage_fem.errors import InputError
from cartilage_fem.profiling import stage

# neighbour pairs per k-d tree query (24 bytes each in scipy's result): bounds the build's memory
PAIRS_PER_CHUNK = 500_000
NORMALISATIONS = ("per_point", "full_space")
# "full_space": a cell resolves l if its longest edge is at most this many l; its points then
# take the kernel's share inside the body from the discrete sum (module docstring). A
# conservative bound: hexahedra of edge l give the share within 1e-3 of the closed form
# (tests/test_full_space_normalisation.py), and cubes of side 2 l split into tetrahedra (longest
# edge 3.5 l) the interior normaliser within 0.4 % (tests/test_nonlocal_averaging.py).
RESOLVED_EDGE = 2.0


class NonlocalAverage:
    """The Eq. 10 averaging operator on the points of the scalar quadrature space Q.

    Fields to average live in Q or in a quadrature space of the same degree on the same mesh
    with a value shape (e.g. (9,) for the fibre strains): see apply and average.

    Args:
        Q: the scalar quadrature space whose points are averaged over.
        length: the non-local length l (mesh units).
        cutoff: the truncation radius in units of l.
        normalisation: [choice] "per_point" or "full_space" (module docstring).
        symmetry_facets: with "full_space", the symmetry planes of a reduced model: one array of
            this rank's local facet indices per plane (empty on ranks without its facets). Each
            plane's facets must be flat, the planes mutually perpendicular.

    Attributes:
        matrix: the weights w_ij, a PETSc AIJ matrix (owned rows, global columns).
        volumes: V_j of this rank's owned points.
        normaliser: Σ_k α0 V_k of every owned point, the row's sum before normalisation (with
            "full_space", over the points and their mirror images).
        share: every owned row's sum: 1 with "per_point"; with "full_space" the share of the
            kernel inside the body (the body and its mirror images).
        resolved: with "full_space", the owned points whose share is the discrete sum (their
            cell resolves l); the others' is the analytic half-space share. None otherwise.
        planes: the symmetry planes, (point, unit normal) pairs.
        radius: the truncation radius R = cutoff l (mesh units).
        halo_size: points received from other ranks (this rank).

    Raises:
        InputError: a length or cutoff that is not positive and finite, a Q that is not a
            scalar quadrature space, an unknown normalisation, or symmetry facets that are not
            flat, mutually perpendicular planes (or given with "per_point").
    """

    def __init__(self, Q: fem.FunctionSpace, length: float, cutoff: float = 3.0, normalisation: str = "per_point",
                 symmetry_facets=()):
        check_inputs(Q, length, cutoff)
        if normalisation not in NORMALISATIONS:
            raise InputError(f"normalisation must be one of {NORMALISATIONS}, got {normalisation!r}")
        if normalisation == "per_point" and len(symmetry_facets):
            raise InputError("symmetry planes are mirrored by the 'full_space' normalisation only")
        self.space = Q
        self.length = float(length)
        self.radius = float(cutoff) * self.length
        comm = Q.mesh.comm
        index_map = Q.dofmap.index_map
        owned = index_map.size_local
        points = Q.tabulate_dof_coordinates()[:owned]
        global_indices = index_map.local_to_global(np.arange(owned, dtype=np.int32)).astype(np.int64)
        self.volumes = point_volumes(Q)

        self.normalisation = normalisation
        self.planes = [symmetry_plane(Q.mesh, facets) for facets in symmetry_facets]
        check_perpendicular(self.planes)

        halo_points, halo_indices, halo_volumes = exchange_halo(
            comm, points, global_indices, self.volumes, self.radius)
        self.halo_size = len(halo_indices)  # points received from other ranks (this rank)
        candidates, indices, volumes = mirrored(
            self.planes, self.radius, np.vstack([points, halo_points]),
            np.concatenate([global_indices, halo_indices]), np.concatenate([self.volumes, halo_volumes]))
        share, self.resolved = None, None
        if normalisation == "full_space":
            self.resolved = resolves_length(Q, self.length)
            analytic = np.ones(owned)
            unresolved = np.flatnonzero(~self.resolved)
            distance = distance_to_free_surface(Q.mesh, list(symmetry_facets), points[unresolved],
                                                self.radius)
            analytic[unresolved] = half_space_share(distance / self.length, cutoff)
            share = FullSpaceShare(self.resolved, analytic, truncated_kernel_mass(self.length, cutoff))
        blocks = list(weight_blocks(points, candidates, indices, volumes, index_map.size_global, self.length,
                                    self.radius, share=share, duplicates=len(candidates) > owned + self.halo_size))
        # Σ_k α0 V_k of every owned point, the row's sum before normalisation
        self.normaliser = np.concatenate([normaliser for _, _, normaliser, _ in blocks] or [np.zeros(0)])
        self.share = np.concatenate([row_sum for _, _, _, row_sum in blocks] or [np.zeros(0)])
        self.matrix = averaging_matrix(comm, index_map, blocks)
        self._x, self._y = self.matrix.createVecs()
        self._dense = {}  # components -> (X, Y) dense work matrices for average()

    # -- sizes --------------------------------------------------------------------------------
    @property
    def points(self) -> int:
        """Quadrature points in the whole body (rows of the matrix)."""
        return self.matrix.getSize()[0]

    @property
    def nonzeros(self) -> int:
        """Stored weights in the whole body."""
        return int(self.matrix.getInfo(PETSc.Mat.InfoType.GLOBAL_SUM)["nz_used"])

    @property
    def mean_nonzeros_per_row(self) -> float:
        """Neighbours per point (incl. itself), the cost of one average per point."""
        return self.nonzeros / max(self.points, 1)

    @property
    def bytes_per_point(self) -> float:
        """Memory of the weights per quadrature point. CSR storage: a scalar and a column index per
        weight plus a row pointer per row (PETSc's own accounting, getInfo()['memory'], is not
        kept by every PETSc build)."""
        scalar, index = np.dtype(PETSc.ScalarType).itemsize, np.dtype(PETSc.IntType).itemsize
        return (self.nonzeros * (scalar + index) + self.points * index) / max(self.points, 1)

    # -- averaging ----------------------------------------------------------------------------
    def apply(self, source: fem.Function, target: fem.Function) -> None:
        """target <- the non-local average of source, ghosts updated.

        Scalar functions in Q (or a space with Q's points) are averaged by one matrix-vector
        product on PETSc vectors wrapping the owned parts of their arrays; functions with a value
        shape (block size b) by one product of the matrix with the (points x b) block, every
        component averaged on its own. source and target may be the same Function.

        Args:
            source: the Function to average.
            target: the Function that receives the average.

        Raises:
            InputError: a function not on the operator's points, or source and target of different
                value shapes.
        """
        with stage("non-local average"):
            self._apply(source, target)

    def _apply(self, source: fem.Function, target: fem.Function) -> None:
        components = self.check_function(source)
        if self.check_function(target) != components:
            raise InputError("apply: source and target must have the same value shape")
        owned = self.space.dofmap.index_map.size_local
        if components == 1:
            values = source.x.array[:owned].copy() if source is target else source.x.array[:owned]
            self._x.placeArray(values)
            self._y.placeArray(target.x.array[:owned])
            try:
                self.matrix.mult(self._x, self._y)
            finally:
                self._x.resetArray()
                self._y.resetArray()
        else:
            block = source.x.array[:owned * components].reshape(owned, components)
            target.x.array[:owned * components] = self.average(block).ravel()
        target.x.scatter_forward()

    def average(self, values: np.ndarray) -> np.ndarray:
        """The average of owned-point values, shape (owned points,) or (owned points, k).

        Each column is one field. k fields cost one pass over the matrix, not k, so the damage
        driver can average all its strains at once.

        Args:
            values: the values at this rank's owned points, shape (owned points,) or
                (owned points, k).

        Returns:
            The averages, a new array of the same shape.

        Raises:
            InputError: values of another shape.
        """
        values = np.asarray(values, dtype=PETSc.ScalarType)
        owned = self.space.dofmap.index_map.size_local
        if values.shape[:1] != (owned,) or values.ndim > 2:
            raise InputError(f"average: expected values of shape ({owned},) or ({owned}, k), got {values.shape}")
        if values.ndim == 1:
            self._x.array[:] = values
            self.matrix.mult(self._x, self._y)
            return self._y.array.copy()
        X, Y = self._dense_work(values.shape[1])
        X.getDenseArray(readonly=False)[:] = values
        self.matrix.matMult(X, Y)
        return Y.getDenseArray().copy()

    def _dense_work(self, components: int):
        """Dense (points x components) matrices for the product, made on first use and kept: the
        symbolic product is then set up once."""
        if components not in self._dense:
            rows = self.matrix.getSizes()[0]
            X = PETSc.Mat().createDense((rows, (PETSc.DECIDE, components)), comm=self.matrix.comm)
            X.setUp()
            X.assemble()
            self._dense[components] = (X, self.matrix.matMult(X))
        return self._dense[components]

    def check_function(self, f: fem.Function) -> int:
        """The block size of f, after checking that its points are Q's.

        The same mesh, element points and owned-point count (quadrature dofmaps are cell-major, so
        the numbering is then the same).

        Args:
            f: a Function on a quadrature space.

        Returns:
            Its block size (components per point).

        Raises:
            InputError: f does not live on the operator's quadrature points.
        """
        V, Q = f.function_space, self.space
        same_points = (V.mesh is Q.mesh and V.ufl_element().is_quadrature
                       and V.dofmap.index_map.size_local == Q.dofmap.index_map.size_local
                       and np.array_equal(V.element.interpolation_points, Q.element.interpolation_points))
        if not same_points:
            raise InputError("non-local averaging: the function does not live on the operator's quadrature points")
        return V.dofmap.index_map_bs


def check_inputs(Q, length, cutoff) -> None:
    """Fail before any work on a length or cutoff that cannot define a neighbourhood, or a space
    whose degrees of freedom are not single quadrature points."""
    for name, value in (("non-local length", length), ("cutoff", cutoff)):
        if not np.isfinite(value) or value <= 0:
            raise InputError(f"the {name} must be positive and finite, got {value}")
    if not Q.ufl_element().is_quadrature or Q.dofmap.index_map_bs != 1:
        raise InputError("non-local averaging is built on a scalar quadrature space")


def point_volumes(Q) -> np.ndarray:
    """V_j = quadrature weight × ``|det J|`` of every owned point: the assembled ∫ v_j dx of Q's test
    functions (a quadrature test function imposes its own points on the integral). Each point
    belongs to one cell, so owned entries are complete; the reverse scatter makes sure anyway."""
    b = fem.assemble_vector(fem.form(ufl.TestFunction(Q) * ufl.dx))
    b.scatter_reverse(la.InsertMode.add)
    return b.array[:Q.dofmap.index_map.size_local].copy()


def exchange_halo(comm, points, global_indices, volumes, radius):
    """The points of other ranks that can be within radius of this rank's owned points: each rank
    sends every other rank its owned points inside that rank's bounding box inflated by radius.
    Returns (coordinates (n, 3), global indices, volumes) of the received points."""
    boxes = comm.allgather(bounding_box(points))
    send = [np.zeros(0, dtype=np.int64) if rank == comm.rank or box is None
            else np.flatnonzero(np.all((points >= box[0] - radius) & (points <= box[1] + radius), axis=1))
            for rank, box in enumerate(boxes)]
    order = np.concatenate(send)
    send_counts = np.array([len(s) for s in send], dtype=np.int64)
    recv_counts = np.array(comm.alltoall(send_counts.tolist()), dtype=np.int64)

    def exchange(data, width, mpi_type):
        received = np.empty((recv_counts.sum(), width), dtype=data.dtype)
        comm.Alltoallv([np.ascontiguousarray(data[order]), send_counts * width, mpi_type],
                       [received, recv_counts * width, mpi_type])
        return received

    coordinates = exchange(points.astype(np.float64), 3, MPI.DOUBLE)
    indices = exchange(global_indices.reshape(-1, 1), 1, MPI.INT64_T)[:, 0]
    halo_volumes = exchange(volumes.reshape(-1, 1), 1, MPI.DOUBLE)[:, 0]
    return coordinates, indices, halo_volumes


def bounding_box(points):
    """(lower corner, upper corner) of the points, None if there are none."""
    return (points.min(axis=0), points.max(axis=0)) if len(points) else None


def weight_blocks(rows, candidates, candidate_indices, candidate_volumes, size_global, length, radius,
                  share=None, duplicates=False):
    """The normalised weights of the row points, a block of consecutive rows at a time:
    (first row, CSR matrix of the rows' weights with global column indices sorted per row, the
    rows' normalisers Σ_k α0 V_k, the rows' sums).

    share: None (every row sums to 1), or a function (first row, stop, normalisers) -> the rows'
    sums (FullSpaceShare). duplicates: candidates can share a global index (mirror images), whose
    weights are then summed.

    Blocks bound scipy's list of neighbour pairs (24 bytes a pair); each is sized from the pairs
    per row of the previous one."""
    tree = cKDTree(candidates)
    candidate_indices = candidate_indices.astype(PETSc.IntType)
    start, chunk = 0, 1024
    while start < len(rows):
        stop = min(start + chunk, len(rows))
        pairs = cKDTree(rows[start:stop]).sparse_distance_matrix(tree, radius, output_type="ndarray")
        neighbour, distance = np.ascontiguousarray(pairs["j"]), np.ascontiguousarray(pairs["v"])
        kernel = np.exp(distance * distance * (-0.5 / length**2)) * candidate_volumes[neighbour]
        block = coo_matrix((kernel, (pairs["i"].astype(np.int32), candidate_indices[neighbour])),
                           shape=(stop - start, size_global))
        del pairs, neighbour, distance, kernel
        block.has_canonical_format = not duplicates  # each pair comes once: skip summing duplicates
        block = block.tocsr()
        block.has_sorted_indices = False  # and sort the columns of every row, whatever the flags say
        block.sort_indices()
        # > 0 in every row, since a point is its own neighbour
        normaliser = np.add.reduceat(block.data, block.indptr[:-1])
        row_sum = np.ones_like(normaliser) if share is None else share(start, stop, normaliser)
        block.data *= np.repeat(row_sum / normaliser, np.diff(block.indptr))
        yield start, block, normaliser, row_sum
        chunk = max(64, int(PAIRS_PER_CHUNK * (stop - start) / max(block.nnz, 1)))
        start = stop


def averaging_matrix(comm, index_map, blocks) -> PETSc.Mat:
    """The AIJ matrix of the weights: owned rows, columns laid out like the quadrature vectors.

    Preallocated exactly, row by row, with the nonzeros in the diagonal block (columns owned by
    this rank) and in the off-diagonal block, then filled a block of rows at a time, each block
    released once PETSc has copied it. PETSc's arrays are resident from the preallocation on, so
    the build's peak memory is about twice the matrix (measured in benchmarks/)."""
    lo, hi = index_map.local_range
    diagonal, off_diagonal = [], []
    for _, block, _, _ in blocks:
        owned_column = np.concatenate([[0], np.cumsum((block.indices >= lo) & (block.indices < hi))])
        diagonal.append(np.diff(owned_column[block.indptr]))
        off_diagonal.append(np.diff(block.indptr) - diagonal[-1])
    diagonal = np.concatenate(diagonal or [np.zeros(0)]).astype(PETSc.IntType)
    off_diagonal = np.concatenate(off_diagonal or [np.zeros(0)]).astype(PETSc.IntType)

    owned, size_global = hi - lo, index_map.size_global
    # a rank without points passes scalars: petsc4py's empty per-row arrays hang the assembly
    A = PETSc.Mat().createAIJ(((owned, size_global), (owned, size_global)),
                              nnz=(diagonal, off_diagonal) if owned else (0, 0), comm=comm)
    while blocks:
        start, block, _, _ = blocks.pop()
        rows = np.arange(lo + start, lo + start + block.shape[0], dtype=PETSc.IntType)
        A.setValuesIJV(block.indptr.astype(PETSc.IntType, copy=False),
                       block.indices.astype(PETSc.IntType, copy=False), block.data, rowmap=rows)
        del block
    A.assemble()
    return A


# -- the "full_space" normalisation ---------------------------------------------------------------
def truncated_kernel_mass(length: float, cutoff: float) -> float:
    """∫ α0 over the ball of radius cutoff l: (2π)^{3/2} l³ P(χ₃ < cutoff), the "full_space" constant.

    Args:
        length: l.
        cutoff: the truncation radius in units of l.

    Returns:
        The mass (length³).
    """
    rho = float(cutoff)
    chi3 = special.erf(rho / np.sqrt(2)) - np.sqrt(2 / np.pi) * rho * np.exp(-0.5 * rho * rho)
    return (2 * np.pi) ** 1.5 * length**3 * chi3


def half_space_share(depth, cutoff: float):
    """The share of the kernel truncated at cutoff l that lies inside a half space, at a depth below its face.

    The part beyond the face is a cap of the ball; integrating the Gaussian over its discs,
    cap(t) = Φ(ρ) - Φ(t) - (ρ - t) exp(-ρ²/2)/√(2π) for t < ρ (0 beyond), ρ = cutoff, and the
    ball holds P(χ₃ < ρ) = erf(ρ/√2) - √(2/π) ρ exp(-ρ²/2). The untruncated limit is Φ(t).

    Args:
        depth: the distances to the face in units of l (>= 0, inf allowed), an array.
        cutoff: ρ, the truncation radius in units of l.

    Returns:
        The share 1 - cap(t) / P(χ₃ < ρ), an array (1/2 at the face, 1 from t = ρ on).
    """
    rho = float(cutoff)
    t = np.minimum(np.asarray(depth, dtype=float), rho)
    tail = np.exp(-0.5 * rho * rho) / np.sqrt(2 * np.pi)
    cap = special.ndtr(rho) - special.ndtr(t) - (rho - t) * tail
    ball = special.erf(rho / np.sqrt(2)) - 2 * rho * tail
    return 1.0 - cap / ball


class FullSpaceShare:
    """The row sums of "full_space" (weight_blocks' share): the discrete Σ α0 V / mass where the
    point's cell resolves l, else the analytic half-space share."""

    def __init__(self, resolved: np.ndarray, analytic: np.ndarray, mass: float):
        self.resolved, self.analytic, self.mass = resolved, analytic, mass

    def __call__(self, start: int, stop: int, normaliser: np.ndarray) -> np.ndarray:
        share = self.analytic[start:stop].copy()
        resolved = self.resolved[start:stop]
        share[resolved] = normaliser[resolved] / self.mass
        return share


def resolves_length(Q, length: float) -> np.ndarray:
    """Which owned points of Q lie in cells whose longest edge is at most RESOLVED_EDGE l."""
    msh = Q.mesh
    cells = msh.topology.index_map(msh.topology.dim).size_local
    corners = np.asarray(basix.geometry(msh.basix_cell()).shape[0])
    edges = np.array(basix.topology(msh.basix_cell())[1])
    x = msh.geometry.x[msh.geometry.dofmaps[0][:cells, :corners]]  # vertices come first in the dofmap
    longest = np.linalg.norm(x[:, edges[:, 0]] - x[:, edges[:, 1]], axis=2).max(axis=1, initial=0.0)
    per_cell = Q.element.interpolation_points.shape[0]
    return np.repeat(longest <= RESOLVED_EDGE * length, per_cell)[: Q.dofmap.index_map.size_local]


def symmetry_plane(msh, facets) -> tuple:
    """(a point, the unit normal) of the plane through the given facets of every rank (collective).

    Raises:
        InputError: no facets on any rank, or facets that are not flat.
    """
    fdim = msh.topology.dim - 1
    msh.topology.create_connectivity(fdim, msh.topology.dim)
    nodes = np.unique(dmesh.entities_to_geometry(msh, fdim, np.asarray(facets, dtype=np.int32)))
    x = msh.geometry.x[nodes]
    comm = msh.comm
    count = comm.allreduce(len(x))
    if count == 0:
        raise InputError("a symmetry plane without facets")
    centre = comm.allreduce(x.sum(axis=0)) / count
    covariance = comm.allreduce((x - centre).T @ (x - centre)) / count
    eigenvalues, vectors = np.linalg.eigh(covariance)
    normal = vectors[:, 0]
    deviation = comm.allreduce(np.abs((x - centre) @ normal).max(initial=0.0), op=MPI.MAX)
    if deviation > 1e-8 * np.sqrt(eigenvalues.sum()):
        raise InputError(f"symmetry facets must lie in a plane: they leave it by up to {deviation:.3g}")
    return centre, normal


def check_perpendicular(planes) -> None:
    """Mirror images for every set of planes reproduce the unfolded body only for perpendicular planes."""
    for a in range(len(planes)):
        for b in range(a + 1, len(planes)):
            if abs(planes[a][1] @ planes[b][1]) > 1e-8:
                raise InputError("symmetry planes must be mutually perpendicular")


def mirrored(planes, radius, points, indices, volumes):
    """The points followed by their mirror images within radius of the planes: one image of every
    point for every set of planes it is within radius of (reflected across each), with the
    point's global index and volume."""
    parts = [(points, indices, volumes)]
    for size in range(1, len(planes) + 1):
        for subset in itertools.combinations(planes, size):
            near = np.all([np.abs((points - c) @ n) < radius for c, n in subset], axis=0)
            image = points[near]
            for c, n in subset:
                image = image - 2 * np.outer((image - c) @ n, n)
            parts.append((image, indices[near], volumes[near]))
    return (np.vstack([p for p, _, _ in parts]), np.concatenate([i for _, i, _ in parts]),
            np.concatenate([v for _, _, v in parts]))


def distance_to_free_surface(msh, symmetry_facets, points, radius) -> np.ndarray:
    """The distance of each point to the nearest boundary facet that is on no symmetry plane, inf
    beyond radius (collective).

    The facets are split into triangles (a quadrilateral into the four of its corners, which cover
    it whatever the corners' order); each rank receives the other ranks' triangles near its
    points (bounding boxes inflated by radius and the largest triangle).

    Args:
        msh: the mesh.
        symmetry_facets: this rank's local facet indices of each symmetry plane.
        points: the points (n, 3).
        radius: the largest distance of interest.

    Returns:
        The distances (n,).
    """
    tdim, comm = msh.topology.dim, msh.comm
    msh.topology.create_connectivity(tdim - 1, tdim)
    free = dmesh.exterior_facet_indices(msh.topology)
    if len(symmetry_facets):
        free = np.setdiff1d(free, np.concatenate([np.asarray(f) for f in symmetry_facets]))
    corners = 4 if msh.topology.cell_type == dmesh.CellType.hexahedron else 3
    nodes = dmesh.entities_to_geometry(msh, tdim - 1, free.astype(np.int32)).reshape(len(free), -1)[:, :corners]
    splits = [(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)] if corners == 4 else [(0, 1, 2)]
    triangles = msh.geometry.x[nodes][:, splits].reshape(-1, 9)  # rows: A, B, C
    centroids = (triangles[:, :3] + triangles[:, 3:6] + triangles[:, 6:]) / 3
    size = np.max([np.linalg.norm(triangles[:, 3 * k:3 * k + 3] - centroids, axis=1) for k in range(3)],
                  axis=0, initial=0.0) if len(triangles) else np.zeros(0)
    reach = radius + comm.allreduce(size.max(initial=0.0), op=MPI.MAX)
    received = send_to_boxes(comm, centroids, triangles, bounding_box(points), reach)
    triangles = np.vstack([triangles, received])
    distance = np.full(len(points), np.inf)
    if len(points) == 0 or len(triangles) == 0:
        return distance
    centroids = (triangles[:, :3] + triangles[:, 3:6] + triangles[:, 6:]) / 3
    pairs = cKDTree(points).sparse_distance_matrix(cKDTree(centroids), reach, output_type="ndarray")
    i, j = pairs["i"], pairs["j"]
    d = point_triangle_distance(points[i], triangles[j, :3], triangles[j, 3:6], triangles[j, 6:])
    np.minimum.at(distance, i, d)
    distance[distance > radius] = np.inf
    return distance


def point_triangle_distance(P, A, B, C) -> np.ndarray:
    """The distance from P to the nearest point of triangle ABC, row by row: to the plane where
    the foot lies inside, else to the nearest edge."""
    def segment(P, a, b):
        ab = b - a
        t = np.clip(np.einsum("ij,ij->i", P - a, ab) / np.maximum(np.einsum("ij,ij->i", ab, ab), 1e-300), 0, 1)
        return np.linalg.norm(P - (a + t[:, None] * ab), axis=1)

    edges = np.min([segment(P, A, B), segment(P, B, C), segment(P, C, A)], axis=0)
    n = np.cross(B - A, C - A)
    area2 = np.linalg.norm(n, axis=1)
    n = n / np.maximum(area2, 1e-300)[:, None]
    height = np.einsum("ij,ij->i", P - A, n)
    foot = P - height[:, None] * n
    # the foot is inside if it is on the inner side of every edge
    inside = area2 > 0
    for a, b in ((A, B), (B, C), (C, A)):
        inside &= np.einsum("ij,ij->i", np.cross(b - a, foot - a), n) >= 0
    return np.where(inside, np.abs(height), edges)


def send_to_boxes(comm, positions, payload, box, reach) -> np.ndarray:
    """Every rank's rows of payload whose positions lie in another rank's box inflated by reach,
    received by that rank (payload: float rows). box: this rank's (lower, upper) or None."""
    boxes = comm.allgather(box)
    width = payload.shape[1]
    send = [np.zeros(0, dtype=np.int64) if rank == comm.rank or b is None
            else np.flatnonzero(np.all((positions >= b[0] - reach) & (positions <= b[1] + reach), axis=1))
            for rank, b in enumerate(boxes)]
    order = np.concatenate(send).astype(np.int64)
    send_counts = np.array([len(s) for s in send], dtype=np.int64)
    recv_counts = np.array(comm.alltoall(send_counts.tolist()), dtype=np.int64)
    received = np.empty((recv_counts.sum(), width), dtype=np.float64)
    comm.Alltoallv([np.ascontiguousarray(payload[order], dtype=np.float64), send_counts * width, MPI.DOUBLE],
                   [received, recv_counts * width, MPI.DOUBLE])
    return received
