"""Peer-comparison benchmark: unconfined compression of a biphasic cylinder (Armstrong et al. 1984).

The problem of the performance issue: a cylinder of radius 1 mm (E = 1 MPa, nu = 0.15, constant
k = 1e-3 mm^4/(N s); the standard compressible neo-Hookean solid, linear at this strain) between
frictionless, sealed platens, free-draining on its side, compressed to 1e-4 axial strain over
100 s and held to 2000 s, in 290 backward-Euler steps: 100 steps of 1 s on the ramp, then 190
steps growing geometrically from 1 s to the end (dt_{i+1} = q dt_i, q = 1.0159; the last is
~20 s). The reference is the linear solution (tests/reference_solutions.armstrong_ramp_force).

The model is the quarter (symmetry planes), one layer of cells over a height of h = R / (2 cells)
(the linear solution does not vary along the axis), on a structured O-grid
(geometry.quarter_cylinder.structured_quarter_cylinder) of 3 cells^2 hexahedra, or of six times
as many tetrahedra, P2/P1 (Q2/Q1) Taylor-Hood, with curved (quadratic) geometry by default.

Columns: element, cells (3-D cells of the quarter), DOFs (of the mixed space), steps, Newton
iterations (total), setup (s: mesh, spaces, forms, solver; JIT compilation excluded: kernels are
compiled, or loaded from the cache, by a warm-up problem per element first), run (s: the time
stepping's wall time), CPU s (its process time: less sensitive to a shared machine), ms/step (wall),
and the max over all step times of |F - F_ref| / max F_ref.

  python benchmarks/unconfined_compression.py                       # hex and tet, levels 1 2 3 4
  python benchmarks/unconfined_compression.py --cells hex --levels 2 --steps 290
  python benchmarks/unconfined_compression.py --cells hex --levels 2 --history force.csv

--history PATH writes the force history of the last run (t, F, F_ref) with 17 digits (for the
bit-for-bit comparison of code changes that should not change results).
"""

import argparse
import sys
import time
from pathlib import Path

import numpy as np

# cartilage_fem first: it loads the wheel's MPI and PETSc before mpi4py and petsc4py are imported.
from cartilage_fem.studies.unconfined_compression import ArmstrongTest, armstrong_problem, platen_forces
from mpi4py import MPI

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from reference_solutions import armstrong_ramp_force  # noqa: E402

TEST = ArmstrongTest()
CELL_TYPES = {"hex": "hexahedron", "tet": "tetrahedron"}


def parse_level(level: str) -> tuple[int, int]:
    """"C" or "CxR": C cells along the core's sides and the arc's halves, R across the ring."""
    cells, _, ring = level.partition("x")
    return int(cells), int(ring or cells)


def build(comm, cell_type: str, level: str, order: int, rim_ratio: float = 1.0, petsc_options: dict | None = None):
    """The quarter-cylinder problem on the O-grid of `level` (parse_level)."""
    cells, ring = parse_level(level)
    return armstrong_problem(comm, cells, ring, cell_type, order, rim_ratio, petsc_options, TEST)


def measure(comm, cell: str, level: str, order: int, times: np.ndarray, rim_ratio: float = 1.0,
            petsc_options: dict | None = None) -> tuple[dict, np.ndarray]:
    """One row of the table and the force history (N, compressive positive, whole cylinder)."""
    start = time.perf_counter()
    problem = build(comm, CELL_TYPES[cell], level, order, rim_ratio, petsc_options)
    setup = time.perf_counter() - start
    start, start_cpu = time.perf_counter(), time.process_time()
    forces, history = platen_forces(problem, times)
    wall, cpu = time.perf_counter() - start, time.process_time() - start_cpu
    reference = armstrong_ramp_force(times, TEST.radius, TEST.youngs_modulus, TEST.poisson_ratio,
                                     TEST.permeability, TEST.strain, TEST.ramp_time)
    error = np.max(np.abs(forces - reference)) / np.max(reference)
    cells = comm.allreduce(problem.domain.mesh.topology.index_map(3).size_local, op=MPI.SUM)
    dofs = problem.W.dofmap.index_map.size_global * problem.W.dofmap.index_map_bs
    element = ("Q" if cell == "hex" else "P") + "2/" + ("Q" if cell == "hex" else "P") + "1"
    row = {"element": f"{element}{' curved' if order == 2 else ''}", "level": level,
           "cells": cells, "dofs": dofs,
           "steps": len(history), "newton": sum(h.newton_iterations for h in history),
           "setup": setup, "run": wall, "cpu": cpu, "ms_step": 1e3 * wall / len(history), "error": error}
    return row, np.column_stack([times, forces, reference])


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cells", nargs="+", choices=sorted(CELL_TYPES), default=["hex", "tet"])
    parser.add_argument("--levels", nargs="+", default=["1", "2", "3", "4"],
                        help="O-grid levels, C or CxR: C cells along the core's sides and the "
                             "arc's halves, R (default C) across the ring")
    parser.add_argument("--rim-ratio", type=float, default=1.0,
                        help="radial size of the ring's outermost cells over its innermost")
    parser.add_argument("--lu", default="mumps", help="the LU factorisation package")
    parser.add_argument("--steps", type=int, default=290)
    parser.add_argument("--ramp-steps", type=int, default=100)
    parser.add_argument("--order", type=int, choices=(1, 2), default=2, help="geometry degree")
    parser.add_argument("--repeat", type=int, default=1, help="runs per level; the one of least CPU time is shown")
    parser.add_argument("--history", type=Path, help="CSV of the last run's force history")
    args, _ = parser.parse_known_args()  # the rest: PETSc's (e.g. -log_view)
    comm = MPI.COMM_WORLD
    times = TEST.step_times(args.steps, args.ramp_steps)
    petsc_options = {"pc_factor_mat_solver_type": args.lu}
    header = (f"{'element':>14} {'level':>5} {'cells':>6} {'DOFs':>6} {'steps':>5} {'Newton':>6} {'setup s':>7} "
              f"{'run s':>7} {'CPU s':>7} {'ms/step':>7} {'max err':>8}")
    rows = []
    for cell in args.cells:
        build(comm, CELL_TYPES[cell], "1", args.order)  # warm-up: JIT compilation or cache load
        for level in args.levels:
            best, history = None, None
            for _ in range(args.repeat):
                row, history = measure(comm, cell, level, args.order, times, args.rim_ratio,
                                       petsc_options)
                best = row if best is None or row["cpu"] < best["cpu"] else best
            rows.append(best)
            if comm.rank == 0:
                if len(rows) == 1:
                    print(header, flush=True)
                r = best
                print(f"{r['element']:>14} {r['level']:>5} {r['cells']:>6} {r['dofs']:>6} {r['steps']:>5} {r['newton']:>6} "
                      f"{r['setup']:>7.2f} {r['run']:>7.2f} {r['cpu']:>7.2f} {r['ms_step']:>7.2f} {r['error']:>8.2e}",
                      flush=True)
    if args.history and comm.rank == 0:
        np.savetxt(args.history, history, delimiter=",", fmt="%.17e", header="t,F,F_ref")


if __name__ == "__main__":
    main()
