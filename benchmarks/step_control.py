"""What the step control costs: accepted and rejected Newton iterations of one indentation run.

Runs the indentation study (default: the README's main job, the coarse plug at 120 mm/min with
damage increments up to 0.1) with Newton's extrapolated initial guess on and off and with the
damage-rate step prediction on and off, from one free-swollen state (swelling is done once and
reused), and prints, per variant: accepted steps, Newton iterations of accepted and rejected
attempts, iterations per accepted step, the share of rejected work, the wall time of the
indentation, and the force and maximum damages at the end (what the step control must not move
by more than its own tolerance).

    .venv/bin/python benchmarks/step_control.py --level coarse --rate 120 --csv rows.csv
"""

import argparse
import tempfile
import time
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
from mpi4py import MPI

from cartilage_fem.materials import DamageParameters
from cartilage_fem.studies.indentation import IndentationStudy, run_study
from runs import add_study_arguments, swell_once
from table import Table

TABLE = Table({
    "variant": ("variant", "{:<24}"),
    "steps": ("steps", "{:>5}"),
    "newton": ("Newton", "{:>6}"),
    "rejected": ("rejected", "{:>8}"),
    "per_step": ("Newton/step", "{:>11.2f}"),
    "rejected_share": ("rejected %", "{:>10.1f}"),
    "wall_s": ("wall (s)", "{:>8.0f}"),
    "force_N": ("force (N)", "{:>9.5f}"),
    "collagen_max": ("max D_c", "{:>7.4f}"),
    "matrix_max": ("max D_m", "{:>7.4f}"),
})

# (name, extrapolate, target_increment)
VARIANTS = {
    "none": (False, None),
    "extrapolate": (True, None),
    "predict": (False, 0.5),
    "both": (True, 0.5),
    "both_0.7": (True, 0.7),
    "both_0.85": (True, 0.85),
    "both_1.0": (True, 1.0),
}


def measure(study: IndentationStudy, out: Path, cache: Path, comm) -> dict:
    start = time.perf_counter()
    summary = run_study(study, out, comm, swollen_cache=cache)
    wall = time.perf_counter() - start
    total = summary["total_newton_iterations"] + summary["rejected_newton_iterations"]
    return {"steps": summary["steps"], "newton": summary["total_newton_iterations"],
            "rejected": summary["rejected_newton_iterations"],
            "per_step": summary["total_newton_iterations"] / summary["steps"],
            "rejected_share": 100.0 * summary["rejected_newton_iterations"] / total, "wall_s": wall,
            "force_N": summary["force_N"], "collagen_max": summary["collagen_max_damage"],
            "matrix_max": summary["matrix_max_damage"]}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_study_arguments(parser)
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    parser.add_argument("--cache", type=Path, help="free-swollen states (default: a temporary directory)")
    parser.add_argument("--csv", type=Path, help="append the rows to this CSV")
    args = parser.parse_args()
    comm = MPI.COMM_WORLD
    with tempfile.TemporaryDirectory() as tmp:
        cache = args.cache or Path(tmp) / "swollen"
        swell_once(IndentationStudy(rate=args.rate, level=args.level, quadrature_degree=args.quadrature_degree),
                   Path(tmp) / "swell", comm, cache)
        rows = []
        if comm.rank == 0:
            print(f"{args.level} plug, {args.rate:g} mm/min, damage increments <= {args.max_damage_increment}, "
                  f"quadrature degree {args.quadrature_degree}, {comm.size} rank(s)\n{TABLE.header()}", flush=True)
        for name in args.variants:
            extrapolate, target = VARIANTS[name]
            damage = DamageParameters(max_increment=args.max_damage_increment, target_increment=target)
            study = IndentationStudy(rate=args.rate, level=args.level, extrapolate=extrapolate, damage=damage,
                                     quadrature_degree=args.quadrature_degree)
            row = {"variant": name, **measure(study, Path(tmp) / name, cache, comm)}
            rows.append(row)
            if comm.rank == 0:
                print(TABLE.line(row), flush=True)
        if args.csv and comm.rank == 0:
            TABLE.append_csv(args.csv, rows)


if __name__ == "__main__":
    main()
