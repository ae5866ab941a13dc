"""Two readings of the largest damage: at a quadrature point (the study's history) and as the largest
cell average (what a contour plot of element values shows: the XDMF fields are exact cell means).

The paper reports "maximum" collagen damage from contour plots (its Figs. 6-8) without saying
which values they show; Abaqus plots element or nodal-averaged values by default, not the
largest integration-point value. This prints, per run and compression, both readings of max D_c
(Eq. 14) and max D_m, from each run's history.csv and solution.h5 (the fields at the output
times; the XDMF/HDF5 files are not kept in benchmarks/measured, so run it on the runs themselves).

    .venv/bin/python benchmarks/damage_readings.py "coarse=results/coarse_swollen" "r1=results/r1" --compressions 20 30
"""

import argparse
import sys

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
from cartilage_fem.studies.indentation_report import find_rate_dirs, read_fields, read_rate


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", metavar="LABEL=DIR", help="a study's output directory (rate_<r>/ in it)")
    parser.add_argument("--compressions", nargs="+", type=float, default=[20.0, 30.0], help="%% of the thickness")
    args = parser.parse_args(argv)
    lines = ["| run | rate (mm/min) | compression (%) | max D_c: quadrature point / cell average (%) | "
             "max D_m: quadrature point / cell average (%) | cells |", "| --- | --- | --- | --- | --- | --- |"]
    for item in args.runs:
        label, sep, directory = item.rpartition("=")
        if not sep or not find_rate_dirs(directory):
            parser.error(f"{item!r}: expected LABEL=DIR with rate_<r> directories in DIR")
        for rate_dir in find_rate_dirs(directory):
            run = read_rate(rate_dir)
            for compression in args.compressions:
                fields = read_fields(run, compression / 100.0, names=("collagen_damage", "matrix_damage"))
                rows = [r for r in run.rows if r["indentation_mm"] <= compression / 100.0 * run.thickness * (1 + 1e-9)]
                if fields is None or not rows:
                    continue
                last = rows[-1]
                lines.append(f"| {label} | {run.rate:g} | {compression:g} | {100 * last['collagen_max_damage']:.1f} / "
                             f"{100 * fields['collagen_damage'].max():.1f} | {100 * last['matrix_max_damage']:.1f} / "
                             f"{100 * fields['matrix_damage'].max():.1f} | {fields['collagen_damage'].size} |")
    sys.stdout.write("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
