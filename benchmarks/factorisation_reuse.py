"""When to factorise: plain LU at every Newton iteration, against GMRES on a reused LU
(factorisation_lag k, or factorisation_reuse m), on one indentation run per variant.

Every variant starts from one free-swollen state (swelling done once, outside the timings) and
prints a row of benchmarks/performance_table.py: steps, Newton iterations, Jacobians,
factorisations, the time per phase and the results at the end (which the rule must not move
beyond the GMRES tolerance).

    .venv/bin/python benchmarks/factorisation_reuse.py --level coarse --rate 120 --variants lu lag3 reuse25
"""

import argparse
import re
import tempfile
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
from mpi4py import MPI

from cartilage_fem.materials import DamageParameters
from cartilage_fem.studies.indentation import IndentationStudy
from runs import add_study_arguments, compare

VARIANT = re.compile(r"lu|lag([1-9]\d*)|reuse([1-9]\d*)")


def settings(variant: str) -> dict:
    """"lu" -> lag 1; "lag3" -> factorisation_lag 3; "reuse25" -> factorisation_reuse 25."""
    match = VARIANT.fullmatch(variant)
    if match is None:
        raise argparse.ArgumentTypeError(f"{variant!r}: expected lu, lag<k> or reuse<m> (k, m >= 1)")
    lag, reuse = match.groups()
    if reuse is not None:
        return {"factorisation_lag": 1, "factorisation_reuse": int(reuse)}
    return {"factorisation_lag": int(lag) if lag else 1}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add_study_arguments(parser)
    parser.add_argument("--variants", nargs="+", default=["lu", "lag3", "reuse25"], type=str)
    parser.add_argument("--out", type=Path, help="keep the runs here (default: a temporary directory)")
    args = parser.parse_args()
    for variant in args.variants:
        try:
            settings(variant)  # refuse a bad name before any work
        except argparse.ArgumentTypeError as error:
            parser.error(str(error))
    with tempfile.TemporaryDirectory() as tmp:
        damage = DamageParameters(max_increment=args.max_damage_increment)
        base = IndentationStudy(rate=args.rate, level=args.level, damage=damage,
                                quadrature_degree=args.quadrature_degree)
        compare(base, {variant: settings(variant) for variant in args.variants}, args.out or Path(tmp), MPI.COMM_WORLD)


if __name__ == "__main__":
    main()
