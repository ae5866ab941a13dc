"""Meshes compared at equal compression: the damage of several study variants at chosen compressions.

The validation table (benchmarks/validation_table.py) compares runs at their end, 30 % compression.
A run on a fine mesh that stopped early (the resolving meshes of geometry.layered_plug take hours
per rate) can still be compared with the others up to where it got: this table gives, per variant
and rate, at each chosen compression, the last accepted step at or below it (no interpolation
between steps) and its history values: max D_c and D_m under the indenter, the collagen-damaged
volume there, and the depth of the largest D_c near the axis; and the onset of D_c > 0.01 and
> 0.1 (as in the validation table).

    python benchmarks/validation_at_compression.py "coarse=benchmarks/measured/validation/coarse_swollen" \
        "r1=benchmarks/measured/validation/r1_swollen" --compressions 5 10 15 --figure meshes.png > table.md

--figure draws max D_c and the depth of the largest D_c on the axis against compression, a line
per variant and rate (the paper's Fig. 4 compares meshes the same way).
"""

import argparse
import sys
from pathlib import Path

import numpy as np

from cartilage_fem.studies.indentation_report import damage_depth_curve, find_rate_dirs, line_chart, rate_row, read_rate
from validation_table import variants_from

# (history column, heading, scale to %)
COLUMNS = (
    ("collagen_max_damage", "max D_c (%)"),
    ("collagen_damaged_volume_fraction", "D_c > 0.01 volume under indenter (%)"),
    ("depth_of_max_collagen_damage_on_axis", "depth of max D_c on axis (% height)"),
    ("matrix_max_damage", "max D_m (%)"),
)


def onset(row: dict, suffix: str) -> str:
    """"compression (depth)" of the report's onset (rate_row: collagen_onset<suffix>_*), in %."""
    compression = row[f"collagen_onset{suffix}_compression_pct"]
    if compression is None:
        return f"not by {row['compression_reached_pct']:.1f}"
    depth = row[f"collagen_onset{suffix}_depth_pct"]
    return f"{compression:.1f} ({'' if depth is None or np.isnan(depth) else f'{depth:.0f}'})"


def table(variants: dict[str, Path], compressions: list[float]) -> str:
    head = ["variant", "rate (mm/min)", "compression (%)", *(h for _, h in COLUMNS)]
    lines = ["| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
    onsets = ["| variant | rate (mm/min) | reached (% compr.) | D_c > 0.01 onset: % compr. (depth, % height) "
              "| D_c > 0.1 onset |", "| --- | --- | --- | --- | --- |"]
    for label, out in variants.items():
        for directory in find_rate_dirs(out):
            run = read_rate(directory)
            row = rate_row(run)
            c = 100 * run.compression
            onsets.append(f"| {label} | {run.rate:g} | {c[-1]:.1f} | {onset(row, '')} | {onset(row, '_10')} |")
            for target in compressions:
                at = np.flatnonzero(c <= target * (1 + 1e-9))
                if not at.size or c[-1] < target * (1 - 1e-9):
                    continue  # not reached
                i = at[-1]
                values = [run.column(key)[i] for key, _ in COLUMNS]
                cells = ["" if np.isnan(v) else f"{100 * v:.1f}" for v in values]
                lines.append("| " + " | ".join([label, f"{run.rate:g}", f"{c[i]:.1f}", *cells]) + " |")
    return "\n".join(onsets) + "\n\n" + "\n".join(lines) + "\n"


def figures(variants: dict[str, Path], path: Path) -> None:
    """max D_c (path) and the depth of the largest D_c on the axis (path with _depth) against compression."""
    runs = [(label, read_rate(d)) for label, out in variants.items() for d in find_rate_dirs(out)]
    curves = [(f"{label}, {run.rate:g} mm/min", 100 * run.compression, 100 * run.column("collagen_max_damage"))
              for label, run in runs]
    line_chart(curves, "compression (%)", "max D_c under the indenter (%)", "Collagen damage by mesh", path)
    curves = [(f"{label}, {run.rate:g} mm/min", *damage_depth_curve(run)) for label, run in runs]
    line_chart(curves, "compression (%)", "depth of max D_c on the axis (% height)", "Where collagen damage is largest",
               path.with_name(path.stem + "_depth" + path.suffix))


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variants", nargs="+", metavar="LABEL=DIR", help="a study output directory and its label")
    parser.add_argument("--compressions", nargs="+", type=float, default=[5.0, 10.0, 15.0, 20.0, 30.0],
                        help="% of the thickness")
    parser.add_argument("--figure", type=Path, help="a PNG of max D_c against compression (and *_depth.png)")
    args = parser.parse_args(argv)
    variants = variants_from(parser, args.variants)
    sys.stdout.write(table(variants, args.compressions))
    if args.figure:
        figures(variants, args.figure)


if __name__ == "__main__":
    main()
