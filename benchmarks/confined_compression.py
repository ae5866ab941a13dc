"""Solver cost of confined-compression stress relaxation: Newton, assembly vs linear solve, MPI.

The problem is the Table-1 matrix (neo-Hookean, G = 0.7722 MPa, n_s0 = 0.2, strain-dependent
permeability) in a 1 mm x 0.2 mm x 0.2 mm column of P2/P1 tetrahedra, ramped to 10 % compression
over 10 s and held to 50 s, in fixed steps of 2 s on the ramp and 10 s in the hold.
Three meshes (see MESHES) are run; for each the table gives

  cells, DOFs          global counts of the mesh and of the mixed u-p space
  steps, Newton/step   time steps and Newton iterations per step (mean); total Newton iterations
  s/Newton             Newton (SNESSolve) time per iteration
  assembly %, solve %  share of the run's wall time in residual + Jacobian assembly
                       (PETSc events SNESFunctionEval + SNESJacobianEval) and in the linear solve
                       (PCSetUp + KSPSolve: the MUMPS factorisation and triangular solves); the
                       rest is vector work and the time-stepping driver
  wall (s)             wall time of the time stepping (mesh, spaces and form compilation excluded)

Times are the maximum over the ranks. Run from the repository root:

  python benchmarks/confined_compression.py                          # all meshes, 1 rank
  mpiexec -n 2 python benchmarks/confined_compression.py --sizes large
  python benchmarks/confined_compression.py --all                    # 1 and 2 ranks, one table

--csv PATH appends the rows to a CSV file (with a header if it is new).
"""

import argparse
import time
from pathlib import Path

import numpy as np

# cartilage_fem first: it loads the wheel's MPI and PETSc before mpi4py and petsc4py are imported.
from cartilage_fem.boundary_conditions import ramp
from cartilage_fem.studies.confined_compression import confined_column, stress_relaxation
from cartilage_fem.materials import NeoHookeanMatrix, StrainDependentPermeability
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.time_stepping import TimeStepping, run
from mpi4py import MPI
from petsc4py import PETSc
# benchmarks/table.py (the script's folder is on sys.path)
from table import Table, add_rank_sweep_arguments, report_rank_sweep, run_sweep

MESHES = {"small": (3, 15), "medium": (5, 25), "large": (7, 35)}  # (cells_xy, cells_z)
RAMP_TIME, T_END, COMPRESSION = 10.0, 50.0, -0.1  # s, s, mm
# growth = inf: every step is as long as dt_max allows, 2 s on the ramp and 10 s in the hold.
STEPPING = TimeStepping(dt_initial=2.0, dt_max=lambda t: 2.0 if t < RAMP_TIME else 10.0, growth=np.inf)

ASSEMBLY_EVENTS = ("SNESFunctionEval", "SNESJacobianEval")
# SNES sets the preconditioner up (the LU factorisation) before KSPSolve, not inside it.
SOLVE_EVENTS = ("PCSetUp", "KSPSolve")

COLUMNS = {  # CSV field: (table heading, format)
    "ranks": ("ranks", "{:>5}"),
    "mesh": ("mesh", "{:>6}"),
    "cells": ("cells", "{:>7}"),
    "dofs": ("DOFs", "{:>7}"),
    "steps": ("steps", "{:>5}"),
    "newton_per_step": ("Newton/step", "{:>11.2f}"),
    "newton": ("Newton", "{:>6}"),
    "s_per_newton": ("s/Newton", "{:>8.3f}"),
    "assembly_pct": ("assembly %", "{:>10.1f}"),
    "solve_pct": ("solve %", "{:>7.1f}"),
    "wall_s": ("wall (s)", "{:>8.1f}"),
}


def event_time(names, stage, comm) -> float:
    """Seconds in the given PETSc events during the stage, summed, maximum over the ranks."""
    local = sum(PETSc.Log.Event(name).getPerfInfo(stage)["time"] for name in names)
    return comm.allreduce(local, op=MPI.MAX)


def measure(comm: MPI.Comm, mesh: str) -> dict:
    """Run the benchmark on one mesh; the row of the table."""
    cells_xy, cells_z = MESHES[mesh]
    domain = confined_column(comm, height=1.0, width=0.2, cells_z=cells_z, cells_xy=cells_xy,
                             cell_type="tetrahedron")
    problem = BiphasicProblem(domain, NeoHookeanMatrix(0.7722, 0.2), StrainDependentPermeability(),
                              stress_relaxation(ramp(COMPRESSION, RAMP_TIME)))
    stage = PETSc.Log.Stage(f"confined compression {mesh}")
    comm.barrier()
    stage.push()
    start = time.perf_counter()
    history = run(problem, T_END, STEPPING, output_times=[RAMP_TIME])
    wall = comm.allreduce(time.perf_counter() - start, op=MPI.MAX)
    stage.pop()

    newton = sum(step.newton_iterations for step in history)
    return {
        "ranks": comm.size,
        "mesh": mesh,
        "cells": domain.mesh.topology.index_map(3).size_global,
        "dofs": problem.w.x.petsc_vec.getSize(),
        "steps": len(history),
        "newton_per_step": newton / len(history),
        "newton": newton,
        "s_per_newton": event_time(["SNESSolve"], stage, comm) / newton,
        "assembly_pct": 100 * event_time(ASSEMBLY_EVENTS, stage, comm) / wall,
        "solve_pct": 100 * event_time(SOLVE_EVENTS, stage, comm) / wall,
        "wall_s": wall,
    }


TABLE = Table(COLUMNS)


def run_all(sizes, ranks, mpiexec: str) -> list[dict]:
    """This script under `mpiexec -n N` for each N in turn (their own tables pass through); the rows."""
    return run_sweep(TABLE, mpiexec, __file__, [(n, ["--sizes", *sizes]) for n in ranks],
                     before=lambda n: print(f"\n-- {n} rank(s)", flush=True))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", nargs="+", choices=list(MESHES), default=list(MESHES))
    parser.add_argument("--csv", type=Path, help="append the rows to this CSV file")
    add_rank_sweep_arguments(parser)
    args = parser.parse_args()
    comm = MPI.COMM_WORLD

    if args.all:
        if comm.size > 1:
            parser.error("--all launches mpiexec itself: start it on one process")
        report_rank_sweep(TABLE, run_all(args.sizes, args.ranks, args.mpiexec), args.csv)
        return

    PETSc.Log.begin()
    if comm.rank == 0:
        print(TABLE.header(), flush=True)
    rows = []
    for mesh in args.sizes:
        rows.append(measure(comm, mesh))
        if comm.rank == 0:
            print(TABLE.line(rows[-1]), flush=True)
    if comm.rank == 0 and args.csv:
        TABLE.append_csv(args.csv, rows)


if __name__ == "__main__":
    main()
