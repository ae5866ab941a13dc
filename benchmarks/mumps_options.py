"""MUMPS options against the cost of one Newton iteration of the indentation study.

Runs benchmarks/newton_iteration_cost.py once per option set (a process each, so that every
factorisation starts from scratch), with the options in PETSC_OPTIONS under the study's prefix,
and prints one table: ordering (ICNTL(7)) and block low-rank factorisation (ICNTL(35), CNTL(7)).

    .venv/bin/python benchmarks/mumps_options.py --level 10k
"""

import argparse
import os
import re
import subprocess
import sys
from pathlib import Path

PREFIX = "-cartilage_mat_mumps_"
CASES = {
    "default (ICNTL(7) = 7, automatic)": "",
    "AMD (0)": f"{PREFIX}icntl_7 0",
    "AMF (2)": f"{PREFIX}icntl_7 2",
    "SCOTCH (3)": f"{PREFIX}icntl_7 3",
    "PORD (4)": f"{PREFIX}icntl_7 4",
    "METIS (5)": f"{PREFIX}icntl_7 5",
    "BLR, CNTL(7) = 1e-8": f"{PREFIX}icntl_35 1 {PREFIX}cntl_7 1e-8",
    "BLR, CNTL(7) = 1e-6": f"{PREFIX}icntl_35 1 {PREFIX}cntl_7 1e-6",
}
SCRIPT = Path(__file__).with_name("newton_iteration_cost.py")
LINE = re.compile(r"Jacobian assembly ([\d.]+) s, factorisation \+ solve ([\d.]+) s, solve ([\d.]+) s")


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", default="10k")
    parser.add_argument("--cases", nargs="+", choices=list(CASES), default=list(CASES), metavar="CASE",
                        help=f"option sets to run (default all): {list(CASES)}")
    args = parser.parse_args(argv)
    print(f"{'MUMPS option':36s} {'Jacobian (s)':>12s} {'factorise + solve (s)':>22s} {'solve (s)':>10s}")
    for label in args.cases:
        options = CASES[label]
        env = {**os.environ, "PETSC_OPTIONS": f"{os.environ.get('PETSC_OPTIONS', '')} {options}".strip()}
        out = subprocess.run([sys.executable, str(SCRIPT), "--level", args.level], env=env, capture_output=True,
                             text=True, check=True).stdout
        match = LINE.search(out)
        print(f"{label:36s} {match.group(1):>12s} {match.group(2):>22s} {match.group(3):>10s}", flush=True)


if __name__ == "__main__":
    main()
