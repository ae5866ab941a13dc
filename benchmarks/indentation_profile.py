"""Where the indentation study's time goes: a profiled run, reduced to a per-step table.

Runs one indentation (default: 0.03 mm at 120 mm/min on the coarse plug) under cProfile and
splits the wall time into free swelling, Jacobian assembly, residual assembly, the linear solves
(SNES's own time: MUMPS factorisation and solve), the damage update (strains, non-local average,
Eq. 11), the moving drainage boundary, output (XDMF, CSV, restart files) and the rest, with
counts and means per call and per time step.

    .venv/bin/python benchmarks/indentation_profile.py --level 5k --depth 0.03
"""

import argparse
import cProfile
import pstats
import tempfile
import time
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
from mpi4py import MPI

from cartilage_fem.studies.indentation import IndentationStudy, run_study

# (label, file suffix, function name, use own time instead of cumulative)
PARTS = (
    ("free swelling (its assembly and solves also below)", "swelling.py", "swell_to_equilibrium", False),
    ("Jacobian assembly", "dolfinx/fem/petsc.py", "assemble_jacobian", False),
    ("residual assembly", "cartilage_fem/solver.py", "_assemble_residual", False),
    ("linear solves (SNES own time)", "dolfinx/fem/petsc.py", "solve", True),
    ("damage update", "cartilage_fem/materials/damage.py", "step_error", False),
    ("  of which non-local average", "cartilage_fem/nonlocal_averaging.py", "apply", False),
    ("drainage re-selection", "cartilage_fem/contact.py", "update", False),
    ("XDMF output", "cartilage_fem/io.py", "write", False),
    ("restart files", "cartilage_fem/checkpoint.py", "save", False),
)


def profile(study: IndentationStudy, comm) -> tuple[dict, float, pstats.Stats]:
    with tempfile.TemporaryDirectory() as out:
        profiler = cProfile.Profile()
        start = time.perf_counter()
        profiler.enable()
        summary = run_study(study, Path(out), comm)
        profiler.disable()
        wall = time.perf_counter() - start
    return summary, wall, pstats.Stats(profiler)


def table(stats: pstats.Stats, wall: float, steps: int) -> str:
    rows = [f"{'part':50s} {'calls':>7s} {'total s':>9s} {'% wall':>7s} {'ms/call':>9s} {'ms/step':>9s}"]
    for label, suffix, name, own in PARTS:
        calls = total = 0.0
        for (path, _, function), (_, ncalls, tottime, cumtime, _) in stats.stats.items():
            if function == name and path.endswith(suffix):
                calls, total = calls + ncalls, total + (tottime if own else cumtime)
        if calls:
            rows.append(f"{label:50s} {int(calls):7d} {total:9.2f} {100 * total / wall:7.1f} "
                        f"{1e3 * total / calls:9.2f} {1e3 * total / steps:9.1f}")
    rows.append(f"{'wall time':50s} {'':7s} {wall:9.2f} {100.0:7.1f}")
    return "\n".join(rows)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", default="coarse")
    parser.add_argument("--rate", type=float, default=120.0, help="mm/min")
    parser.add_argument("--depth", type=float, default=0.03, help="mm")
    parser.add_argument("--min-steps", type=int, default=3)
    parser.add_argument("--factorisation-lag", type=int, default=1, help="Newton iterations per LU")
    args = parser.parse_args(argv)
    comm = MPI.COMM_WORLD
    study = IndentationStudy(rate=args.rate, indentation_depth=args.depth, level=args.level, min_steps=args.min_steps,
                             factorisation_lag=args.factorisation_lag)
    summary, wall, stats = profile(study, comm)
    if comm.rank == 0:
        print(f"{args.level} plug, {args.depth} mm at {args.rate:g} mm/min on {comm.size} rank(s), "
              f"factorisation lag {args.factorisation_lag}: "
              f"{summary['steps']} steps, {summary['total_newton_iterations']} Newton iterations")
        print(table(stats, wall, summary["steps"]))


if __name__ == "__main__":
    main()
