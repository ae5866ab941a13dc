"""How the top's drained set follows the contact: where a step's first Newton solve starts (the
last step's set, the default, or the set of Newton's initial guess: "predicted") and what counts
as in contact at a pressure node (its own gap: "previous" and "predicted", or its share of the
contact force, the default: "contact_force"); contact.DrainedOutsideContact.

Every variant solves each step until its drained set fits its solution; they differ in how many
solves that takes (the table's "Newton solves") and in where they end where more than one set
fits. Every variant starts from one free-swollen state and prints a row of
benchmarks/performance_table.py.

    .venv/bin/python benchmarks/drainage.py --level coarse --rate 5 --variants previous contact_force
"""

import argparse
import tempfile
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
from mpi4py import MPI

from cartilage_fem.materials import DamageParameters
from cartilage_fem.studies.indentation import IndentationStudy
from runs import add_study_arguments, compare

VARIANTS = {"previous": {"drainage_criterion": "gap"},
            "predicted": {"drainage_criterion": "gap", "drainage_prediction": True},
            "contact_force": {"drainage_criterion": "contact_force"}}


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
