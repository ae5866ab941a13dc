"""Redraw the committed line charts of the indentation reports from the runs' history.csv.

Every force_indentation.png and fig8_damage_depth.png under benchmarks/measured whose run
directories hold history.csv and summary.json (the section figures, Figs. 6-8, need the runs'
solution.xdmf, which is not kept). From the repository's root:

    PYTHONPATH=$PWD python benchmarks/redraw_report_figures.py

The meshes_*.png comparisons come from validation_at_compression.py (commands in
benchmarks/measured/validation/meshes_*.md).
"""

import subprocess
from pathlib import Path

from cartilage_fem.studies.indentation_report import (find_rate_dirs, plot_damage_depth, plot_force_indentation,
                                                     read_rate)

DRAW = {"force_indentation.png": plot_force_indentation, "fig8_damage_depth.png": plot_damage_depth}


def main() -> None:
    files = subprocess.run(["git", "ls-files", "benchmarks/measured"], capture_output=True, text=True,
                           check=True).stdout.split()
    for name in files:
        path = Path(name)
        if path.name not in DRAW:
            continue
        try:
            runs = [read_rate(d) for d in find_rate_dirs(path.parent)]
        except FileNotFoundError as error:  # a run from before summary.json
            print(f"kept {path}: {error}")
            continue
        DRAW[path.name](runs, path)
        print(f"drew {path} ({len(runs)} rates)")


if __name__ == "__main__":
    main()
