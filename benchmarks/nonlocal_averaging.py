"""Cost of the non-local averaging operator (Eq. 10): build time, apply time and memory vs points.

A 1 mm x 1 mm x 0.5 mm box of tetrahedra, l = 0.025 mm, truncation at 3 l; the cases (see CASES)
are three mesh sizes at quadrature degree 2 (4 points a tetrahedron) and degree 4 (14 points) at
the middle size. For each the table gives

  points            quadrature points in the body (rows of the operator)
  nnz/row           neighbours within R per point, self included
  B/point           bytes of weights per point: CSR estimate, 8 + 4 bytes a weight + 4 a row
  matrix MB         the same for the whole body (PETSc's getInfo()['memory'] is 0 in this build)
  PETSc MB          the matrix's storage as PETSc holds it, measured: the growth of resident
                    memory while a copy of the matrix is made (MatDuplicate with values), summed
                    over the ranks
  peak MB           peak resident memory of a rank, maximum over the ranks (whole process:
                    Python, DOLFINx, mesh and the build's temporaries)
  halo              points received from other ranks by the bounding-box exchange, per rank (mean)
  mallocs           mallocs PETSc needed while the values were set (0: exact preallocation)
  build s           NonlocalAverage(Q, l): volumes, exchange, k-d tree, weights, matrix
  apply ms          one scalar average, apply(f, f_bar) (mean of 20)
  10 fields ms      average() of a (points x 10) block, the damage step's 9 fibre strains + 1
                    matrix strain in one product (mean of 10)

Times are the maximum over the ranks. Every case runs in its own process, so that the peak memory
is that case's. Run from the repository root:

  python benchmarks/nonlocal_averaging.py                        # all cases, 1 rank, one process
  mpiexec -n 2 python benchmarks/nonlocal_averaging.py --cases h0.05-q2
  python benchmarks/nonlocal_averaging.py --all                  # 1 and 2 ranks, one table

--csv PATH appends the rows to a CSV file (with a header if it is new).
"""

import argparse
import ctypes
import resource
import time
from pathlib import Path

import numpy as np

# cartilage_fem first: it loads the wheel's MPI and PETSc before mpi4py and petsc4py are imported.
from cartilage_fem.materials.damage import DamageParameters
from cartilage_fem.nonlocal_averaging import NonlocalAverage
from cartilage_fem.quadrature import quadrature_space
from dolfinx import fem, mesh
from mpi4py import MPI
from petsc4py import PETSc
# benchmarks/table.py (the script's folder is on sys.path)
from table import Table, add_rank_sweep_arguments, report_rank_sweep, run_sweep

BOX = (1.0, 1.0, 0.5)  # mm
LENGTH = DamageParameters().length  # mm, the paper's l
CASES = {"h0.1-q2": (0.1, 2), "h0.07-q2": (0.07, 2), "h0.05-q2": (0.05, 2), "h0.07-q4": (0.07, 4)}
APPLY_REPEATS, BLOCK_REPEATS, BLOCK_FIELDS = 20, 10, 10

COLUMNS = {  # CSV field: (table heading, format)
    "ranks": ("ranks", "{:>5}"),
    "case": ("case", "{:>8}"),
    "points": ("points", "{:>7}"),
    "nnz_per_row": ("nnz/row", "{:>7.0f}"),
    "bytes_per_point": ("B/point", "{:>7.0f}"),
    "matrix_mb": ("matrix MB", "{:>9.1f}"),
    "petsc_mb": ("PETSc MB", "{:>8.1f}"),
    "peak_mb": ("peak MB", "{:>7.0f}"),
    "halo": ("halo", "{:>6.0f}"),
    "mallocs": ("mallocs", "{:>7.0f}"),
    "build_s": ("build s", "{:>7.2f}"),
    "apply_ms": ("apply ms", "{:>8.2f}"),
    "block_ms": ("10 fields ms", "{:>12.2f}"),
}


def return_freed_memory_to_the_system() -> None:
    """glibc keeps freed blocks up to 32 MB for reuse, so resident memory would not show what a
    step allocates; from now on every block of 64 kB or more is mapped and unmapped on its own."""
    M_MMAP_THRESHOLD = -3
    ctypes.CDLL("libc.so.6").mallopt(M_MMAP_THRESHOLD, 1 << 16)


def resident_mb() -> float:
    """Current resident memory of this process (Linux /proc)."""
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 1e6


def peak_resident_mb() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3  # kB on Linux


def copy_mb(matrix) -> float:
    """Resident memory taken by a copy of matrix on this rank: what PETSc stores for it."""
    before = resident_mb()
    copy = matrix.duplicate(copy=True)
    grown = resident_mb() - before
    copy.destroy()
    return grown


def timed(comm, action, repeats=1) -> float:
    """Seconds per call of action, maximum over the ranks."""
    comm.barrier()
    start = time.perf_counter()
    for _ in range(repeats):
        action()
    return comm.allreduce((time.perf_counter() - start) / repeats, op=MPI.MAX)


def warm_up(comm, degree) -> None:
    """Build and apply a tiny operator first, so that the form compilation and the libraries'
    first allocations count neither in the build time nor in the memory the operator keeps."""
    tiny = mesh.create_box(comm, [[0.0] * 3, [0.1] * 3], [2, 2, 2], mesh.CellType.tetrahedron)
    operator = NonlocalAverage(quadrature_space(tiny, degree), LENGTH)
    operator.average(np.zeros((operator.space.dofmap.index_map.size_local, BLOCK_FIELDS)))


def measure(comm: MPI.Comm, case: str) -> dict:
    """Build and apply the operator for one case; the row of the table."""
    h, degree = CASES[case]
    cells = [max(1, round(side / h)) for side in BOX]
    msh = mesh.create_box(comm, [[0.0] * 3, list(BOX)], cells, mesh.CellType.tetrahedron)
    Q = quadrature_space(msh, degree)
    x = Q.tabulate_dof_coordinates()
    f, f_bar = fem.Function(Q), fem.Function(Q)
    f.x.array[:] = np.sin(10 * x[:, 0]) * np.cos(7 * x[:, 1]) + x[:, 2]
    owned = Q.dofmap.index_map.size_local
    block = np.random.default_rng(comm.rank).random((owned, BLOCK_FIELDS))

    warm_up(comm, degree)
    operator = None

    def build():
        nonlocal operator
        operator = NonlocalAverage(Q, LENGTH)

    build_s = timed(comm, build)
    operator.average(block)  # the dense product's symbolic set-up, once, as in a time loop
    apply_s = timed(comm, lambda: operator.apply(f, f_bar), APPLY_REPEATS)
    block_s = timed(comm, lambda: operator.average(block), BLOCK_REPEATS)
    info = operator.matrix.getInfo(PETSc.Mat.InfoType.GLOBAL_SUM)
    return {
        "ranks": comm.size,
        "case": case,
        "points": operator.points,
        "nnz_per_row": operator.mean_nonzeros_per_row,
        "bytes_per_point": operator.bytes_per_point,
        "matrix_mb": operator.bytes_per_point * operator.points / 1e6,
        "petsc_mb": comm.allreduce(copy_mb(operator.matrix), op=MPI.SUM),
        "peak_mb": comm.allreduce(peak_resident_mb(), op=MPI.MAX),
        "halo": comm.allreduce(operator.halo_size, op=MPI.SUM) / comm.size,
        "mallocs": info["mallocs"],
        "build_s": build_s,
        "apply_ms": 1e3 * apply_s,
        "block_ms": 1e3 * block_s,
    }


TABLE = Table(COLUMNS)


def run_all(cases, ranks, mpiexec: str) -> list[dict]:
    """This script under `mpiexec -n N`, one process group per case and N (so that the peak
    memory is the case's own); their rows."""
    print(TABLE.header(), flush=True)
    return run_sweep(TABLE, mpiexec, __file__, [(n, ["--cases", case, "--quiet"]) for n in ranks for case in cases],
                     after=lambda rows: print(TABLE.line(rows[-1]), flush=True))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cases", nargs="+", choices=list(CASES), default=list(CASES))
    parser.add_argument("--csv", type=Path, help="append the rows to this CSV file")
    add_rank_sweep_arguments(parser)
    parser.add_argument("--quiet", action="store_true", help="print no table (for --all's runs)")
    args = parser.parse_args()
    comm = MPI.COMM_WORLD

    if args.all:
        if comm.size > 1:
            parser.error("--all launches mpiexec itself: start it on one process")
        report_rank_sweep(TABLE, run_all(args.cases, args.ranks, args.mpiexec), args.csv)
        return

    return_freed_memory_to_the_system()
    show = comm.rank == 0 and not args.quiet
    if show:
        print(TABLE.header(), flush=True)
    rows = []
    for case in args.cases:
        rows.append(measure(comm, case))
        if show:
            print(TABLE.line(rows[-1]), flush=True)
    if comm.rank == 0 and args.csv:
        TABLE.append_csv(args.csv, rows)


if __name__ == "__main__":
    main()
