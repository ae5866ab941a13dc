"""# The indentation study against the paper: table and figures (Párraga Quiroga et al. 2017)

## Method
Reads the per-rate outputs of `demos/indentation_study.py` (`<out>/rate_<r>/`: history.csv,
summary.json, solution.xdmf/.h5) and reduces them to the quantities the paper reports, next to the
paper's values: the largest collagen damage and the damaged matrix volume under the indenter at
30 % compression, the compression at which collagen and matrix damage first appear and the depth
of the collagen damage then, the depth of the largest collagen damage on the axis at 30 %, force,
contact radius and the cost of the run (definitions: `cartilage_fem.studies.indentation_report.comparison_table`).
A rate whose run stopped early (or is still going) is reported with what it has, marked incomplete.

Output (into `<out>`): `table.md`, `table.csv`, and, with `--figures` (the default, pyvista off
screen): `force_indentation.png` (force against indentation, all rates), `fig6_damage_at_30.png`
(collagen and matrix damage at 30 % on the section y = 0, per rate; the paper's Fig. 6) and
`fig8_collagen_progression.png` (collagen damage at 5 ... 27.5 % compression per rate; Fig. 8).

    python demos/indentation_report.py results/indentation
    python demos/indentation_report.py results/indentation --no-figures
"""

import argparse
from pathlib import Path

# (importing cartilage_fem first loads the wheel's libraries, before pyvista/h5py)
from cartilage_fem.studies.indentation_report import find_rate_dirs, markdown_table, write_report


def main(argv=None):
    parser = argparse.ArgumentParser(description="table and figures of an indentation study")
    parser.add_argument("out", type=Path, help="the study's output directory (holds rate_<r>/)")
    parser.add_argument("--figures", action=argparse.BooleanOptionalAction, default=True,
                        help="draw the PNGs (pyvista, off screen)")
    args = parser.parse_args(argv)
    if not find_rate_dirs(args.out):
        parser.error(f"no rate_<r> directories in {args.out}")
    rows = write_report(args.out, figures=args.figures)
    print(markdown_table(rows), end="")
    return rows


if __name__ == "__main__":
    main()
