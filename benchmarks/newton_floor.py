"""Newton's absolute floor on the study's plug: the reference force it is scaled from, and what
the scaled floor changes against the fixed snes_atol = 1e-11 N it replaced.

Runs a short indentation (the small plug of the tests, fine 0.4 / coarse 1.0 mm, 120 mm/min to
4 % compression, damage strains from the stress-free mesh) twice from one free-swollen state:
with the scaled floor (the default) and with `-cartilage_snes_atol 1e-11`; prints the reference
forces, the floors, the Newton iterations and the largest differences of the histories.

    .venv/bin/python benchmarks/newton_floor.py --out /tmp/newton_floor
"""

import argparse
import sys
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

import cartilage_fem.solver as solver
from cartilage_fem.cli import main as cli
from cartilage_fem.geometry import write_quarter_plug
from cartilage_fem.studies.indentation_report import history_columns

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from setups import SMALL_PLUG, SMALL_STUDY_TOML  # noqa: E402  (the tests' small study)

CONFIG = SMALL_STUDY_TOML + """\
[output]
directory = "{directory}"
log_level = "WARNING"
"""


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    comm = MPI.COMM_WORLD
    args.out.mkdir(parents=True, exist_ok=True)
    write_quarter_plug(args.out / "plug.msh", None, comm=comm, **SMALL_PLUG)
    forces, iterations = [], {}
    measure = solver.NewtonSolver._set_absolute_floor

    def recorded(self, J):
        measure(self, J)
        forces.append(self.reference_force)

    solver.NewtonSolver._set_absolute_floor = recorded
    for variant in ("scaled", "fixed"):
        if variant == "fixed":
            PETSc.Options()["cartilage_snes_atol"] = 1.0e-11
        config = args.out / f"{variant}.toml"
        if comm.rank == 0:
            config.write_text(CONFIG.format(directory=variant))
        comm.barrier()
        assert cli(["run", str(config)]) == 0
        iterations[variant] = history_columns(args.out / variant / "rate_120")
    PETSc.Options().delValue("cartilage_snes_atol")
    if comm.rank == 0:
        print(f"reference force: {min(forces):.4g} .. {max(forces):.4g} N over {len(forces)} solves; "
              f"floor {solver.ABSOLUTE_FLOOR * min(forces):.3g} .. {solver.ABSOLUTE_FLOOR * max(forces):.3g} N")
        a, b = iterations["fixed"], iterations["scaled"]
        print(f"Newton iterations (indentation): fixed {int(np.sum(a['newton_iterations']))}, "
              f"scaled {int(np.sum(b['newton_iterations']))}")
        for key in ("force_N", "collagen_max_damage", "matrix_max_damage", "penetration_mm"):
            x, y = np.asarray(a[key]), np.asarray(b[key])
            scale = max(np.abs(x).max(), 1e-300)
            print(f"{key}: max |scaled - fixed| / max |fixed| = {np.abs(y - x).max() / scale:.2e}")


if __name__ == "__main__":
    main()
