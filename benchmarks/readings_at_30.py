"""The paper's findings at the end of each run (30 % compression), a row per variant and rate.

For comparing readings of the damage text (issue 24: DamageParameters normalisation,
averaged_quantity, fibre_strain) on one mesh: from each run's history.csv, its last accepted step,
max D_c and the D_c > 0.01 volume under the indenter, max D_m and the D_m > 0.01 share of the
contact zone (the paper's matrix finding, 72 -> 34 %), the depth of the largest D_c on the axis,
the collagen onset (first step with max D_c > 0.01: compression, depth) and the force.

    PYTHONPATH=$PWD python benchmarks/readings_at_30.py \\
        "per_point=benchmarks/measured/validation/r1_q1q1_swollen" \\
        "full_space=benchmarks/measured/validation/r1_q1q1_swollen_full_space" > table.md
"""

import argparse
import sys

import numpy as np

from cartilage_fem.studies.indentation_report import find_rate_dirs, rate_row, read_rate
from validation_at_compression import onset
from validation_table import variants_from

HEAD = ["variant", "rate (mm/min)", "reached (% compr.)", "max D_c (%)", "D_c > 0.01 under indenter (%)",
        "max D_m (%)", "D_m > 0.01 in contact zone (%)", "depth of max D_c on axis (% height)",
        "D_c onset: % compr. (depth, % height)", "force (N)"]


def rows(variants) -> list[str]:
    lines = ["| " + " | ".join(HEAD) + " |", "|" + " --- |" * len(HEAD)]
    for label, out in variants.items():
        for directory in find_rate_dirs(out):
            run = read_rate(directory)
            last = {key: run.column(key)[-1] for key in (
                "collagen_max_damage", "collagen_damaged_volume_fraction", "matrix_max_damage",
                "matrix_damaged_volume_fraction_contact", "depth_of_max_collagen_damage_on_axis", "force_N")}
            pct = ["" if np.isnan(v) else f"{100 * v:.1f}" for k, v in last.items() if k != "force_N"]
            lines.append("| " + " | ".join([label, f"{run.rate:g}", f"{100 * run.compression[-1]:.1f}", *pct,
                                            onset(rate_row(run), ""), f"{last['force_N']:.2f}"]) + " |")
    return lines


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variants", nargs="+", metavar="LABEL=DIR", help="a study output directory and its label")
    args = parser.parse_args(argv)
    sys.stdout.write("\n".join(rows(variants_from(parser, args.variants))) + "\n")


if __name__ == "__main__":
    main()
