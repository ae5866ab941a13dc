"""Where a step's first Newton solve drains the top: out of contact at Newton's initial guess
(the predicted state and the indenter's new position) or at the end of the last step (the default).

Either way a step is solved again until its drained set fits its solution; the variants differ
in how many solves that takes (the table's "Newton solves") and in where they end where two sets
both fit (contact.DrainedOutsideContact). Every variant starts from one free-swollen state and
prints a row of benchmarks/performance_table.py.

    .venv/bin/python benchmarks/drainage_prediction.py --level coarse --rate 5 --out /tmp/drainage
"""

import argparse
import tempfile
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
from mpi4py import MPI

from cartilage_fem.materials import DamageParameters
from cartilage_fem.studies.indentation import IndentationStudy
from runs import add_study_arguments, compare

VARIANTS = {"predicted": {"drainage_prediction": True}, "previous": {"drainage_prediction": False}}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_study_arguments(parser)
    parser.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    parser.add_argument("--out", type=Path, help="keep the runs here (default: a temporary directory)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        base = IndentationStudy(rate=args.rate, level=args.level, quadrature_degree=args.quadrature_degree,
                                damage=DamageParameters(max_increment=args.max_damage_increment))
        compare(base, {name: VARIANTS[name] for name in args.variants}, args.out or Path(tmp), MPI.COMM_WORLD)


if __name__ == "__main__":
    main()
