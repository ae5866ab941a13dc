"""Non-local averaging of quadrature-point fields (Eq. 10), the regularisation of the damage model.

Párraga Quiroga et al. (2017), after Pijaudier-Cabot & Bažant (1987): the strain that drives damage
at a point x_i is the weighted average of the local strain over a neighbourhood of size l,

  ``f̄_i = Σ_j w_ij f_j,   w_ij = α0(|x_i - x_j|) V_j / Σ_k α0(|x_i - x_k|) V_k,   α0(r) = exp(-r²/(2 l²))``,

summed over the quadrature points of the body within the truncation radius R = cutoff * l (the
Gaussian is 1.1 % of its peak at 3 l). V_j is the volume a point stands for (quadrature weight ×
``|det J|``), so the sum is a quadrature of the continuous average. Dividing each row by its own sum
makes a constant field come back exactly, also near the boundary, where the neighbourhood is cut
by the surface [choice: normalised weights, the usual treatment of boundaries].

The weights are computed once, in the reference configuration, and kept as a PETSc AIJ matrix: one
row per owned quadrature point, columns in the global numbering of the quadrature index map, so
that averaging is one sparse matrix-vector product per field and step.

In parallel a neighbourhood reaches far beyond the one layer of ghost cells, so every rank sends to
every other rank the owned points that lie within R of that rank's bounding box (coordinates,
global indices, volumes); each rank then finds the neighbours of its owned points among its own
and the received points with a k-d tree.
"""

import numpy as np
import ufl
from dolfinx import fem, la
from mpi4py import MPI
from petsc4py import PETSc
from scipy.sparse import coo_matrix
from scipy.spatial import cKDTree

from cartilage_fem.errors import InputError
from cartilage_fem.profiling import stage

# neighbour pairs per k-d tree query (24 bytes each in scipy's result): bounds the build's memory
PAIRS_PER_CHUNK = 500_000


class NonlocalAverage:
    """The Eq. 10 averaging operator on the points of the scalar quadrature space Q.

    Fields to average live in Q or in a quadrature space of the same degree on the same mesh
    with a value shape (e.g. (9,) for the fibre strains): see apply and average.

    Args:
        Q: the scalar quadrature space whose points are averaged over.
        length: the non-local length l (mesh units).
        cutoff: the truncation radius in units of l.

    Attributes:
        matrix: the weights w_ij, a PETSc AIJ matrix (owned rows, global columns).
        volumes: V_j of this rank's owned points.
        normaliser: Σ_k α0 V_k of every owned point, the row's sum before normalisation.
        radius: the truncation radius R = cutoff l (mesh units).
        halo_size: points received from other ranks (this rank).

    Raises:
        InputError: a length or cutoff that is not positive and finite, or a Q that is not a
            scalar quadrature space.
    """

    def __init__(self, Q: fem.FunctionSpace, length: float, cutoff: float = 3.0):
        check_inputs(Q, length, cutoff)
        self.space = Q
        self.length = float(length)
        self.radius = float(cutoff) * self.length
        comm = Q.mesh.comm
        index_map = Q.dofmap.index_map
        owned = index_map.size_local
        points = Q.tabulate_dof_coordinates()[:owned]
        global_indices = index_map.local_to_global(np.arange(owned, dtype=np.int32)).astype(np.int64)
        self.volumes = point_volumes(Q)

        halo_points, halo_indices, halo_volumes = exchange_halo(
            comm, points, global_indices, self.volumes, self.radius)
        self.halo_size = len(halo_indices)  # points received from other ranks (this rank)
        blocks = list(weight_blocks(
            points, np.vstack([points, halo_points]), np.concatenate([global_indices, halo_indices]),
            np.concatenate([self.volumes, halo_volumes]), index_map.size_global, self.length, self.radius))
        # Σ_k α0 V_k of every owned point, the row's sum before normalisation
        self.normaliser = np.concatenate([normaliser for _, _, normaliser in blocks] or [np.zeros(0)])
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


def weight_blocks(rows, candidates, candidate_indices, candidate_volumes, size_global, length, radius):
    """The normalised weights of the row points, a block of consecutive rows at a time:
    (first row, CSR matrix of the rows' weights with global column indices sorted per row, the
    rows' normalisers Σ_k α0 V_k).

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
        block.has_canonical_format = True  # each pair comes once: skip summing duplicates
        block = block.tocsr()
        block.has_sorted_indices = False  # and sort the columns of every row, whatever the flags say
        block.sort_indices()
        # > 0 in every row, since a point is its own neighbour
        normaliser = np.add.reduceat(block.data, block.indptr[:-1])
        block.data /= np.repeat(normaliser, np.diff(block.indptr))
        yield start, block, normaliser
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
    for _, block, _ in blocks:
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
        start, block, _ = blocks.pop()
        rows = np.arange(lo + start, lo + start + block.shape[0], dtype=PETSc.IntType)
        A.setValuesIJV(block.indptr.astype(PETSc.IntType, copy=False),
                       block.indices.astype(PETSc.IntType, copy=False), block.data, rowmap=rows)
        del block
    A.assemble()
    return A
