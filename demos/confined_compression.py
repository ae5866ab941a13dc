"""# Confined compression of a cartilage column: ramp, then stress relaxation

This is the package's small default study (the README's main job). It exercises everything the
later studies build on: the finite-strain mixed u–p weak form, the Eq. 2 matrix, the Eq. 8
deformation-dependent permeability, facet-tag boundary conditions, adaptive time stepping and
output to ParaView.

## Method
A column of cartilage, 1 mm tall (z up), sits in a confining chamber: the walls are frictionless
and impermeable (rollers, sealed), the base is fixed and impermeable. A porous, free-draining
platen compresses the top by `--strain` (default 10 %) in `--ramp` seconds and then holds it while
the tissue relaxes. The solid is the compressible neo-Hookean matrix of Eq. 2
(Gm = 0.7722 MPa, n_s0 = 0.2) and the permeability follows Eq. 8 (alpha = 1.767e-4 mm^4/(N s),
M = 1.339), so the tissue stiffens and becomes less permeable as fluid is squeezed out.

At the end the fluid pressure has decayed and the platen stress is the drained equilibrium of
Eq. 2 at stretch 1 - strain, which has a closed form: the demo prints both. With `--control
traction` the platen instead presses with that stress (a ramp, then held: creep), and the top
creeps towards the strain.

Run: `python demos/confined_compression.py [--strain 0.1 --ramp 10 --hold 1500 --out results/...]`,
with `mpiexec -n N` in front for N ranks, or from its configuration:
`cartilage-fem run demos/confined_compression.toml` (the same options as keys). The study is
`cartilage_fem.studies.confined_compression`. Output: `solution.xdmf` (displacement, fluid
pressure; open in ParaView), `history.csv` (per step), `summary.json`.
"""

import argparse
import json
import logging
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
from mpi4py import MPI

from cartilage_fem.errors import InputError
from cartilage_fem.log import configure_logging
from cartilage_fem.studies.confined_compression import ConfinedCompressionStudy, run_confined_compression


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0].lstrip("# "))
    parser.add_argument("--strain", type=float, default=0.10, help="platen compression (fraction)")
    parser.add_argument("--ramp", type=float, default=10.0, help="ramp time, s")
    parser.add_argument("--hold", type=float, default=1500.0, help="hold time after the ramp, s")
    parser.add_argument("--cells", type=int, nargs=2, default=(2, 16), metavar=("XY", "Z"),
                        help="cells across and along the column")
    parser.add_argument("--cell-type", choices=["tetrahedron", "hexahedron"], default="tetrahedron")
    parser.add_argument("--control", choices=["displacement", "traction"], default="displacement",
                        help="ramp the platen's displacement (stress relaxation) or its traction (creep)")
    parser.add_argument("--out", type=Path, default=Path("results/confined_compression"))
    args = parser.parse_args(argv)
    try:
        args.study = ConfinedCompressionStudy(strain=args.strain, ramp_time=args.ramp, hold_time=args.hold,
                                              cells_xy=args.cells[0], cells_z=args.cells[1],
                                              cell_type=args.cell_type, control=args.control)
    except InputError as error:
        parser.error(str(error))
    return args


def main(argv=None):
    args = parse_args(argv)
    configure_logging()
    summary = run_confined_compression(args.study, args.out, MPI.COMM_WORLD)
    logging.getLogger("cartilage_fem.demos").info(json.dumps(summary, indent=2))
    return summary


if __name__ == "__main__":
    main()
