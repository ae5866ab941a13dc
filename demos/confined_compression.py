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
Eq. 2 at stretch 1 - strain, which has a closed form: the demo prints both.

Run: `python demos/confined_compression.py [--strain 0.1 --ramp 10 --hold 1500 --out results/...]`,
with `mpiexec -n N` in front for N ranks. Output: `solution.xdmf` (displacement, fluid pressure;
open in ParaView), `history.csv` (per step), `summary.json`.
"""

import argparse
import json
import logging
import time
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
import numpy as np
import ufl
from mpi4py import MPI

from cartilage_fem.boundary_conditions import ramp
from cartilage_fem.studies.confined_compression import confined_column, stress_relaxation
from cartilage_fem.io import ScalarHistory, XDMFSeries, write_json
from cartilage_fem.log import configure_logging
from cartilage_fem.materials import NeoHookeanMatrix, StrainDependentPermeability
from cartilage_fem.materials.neo_hookean import compressible_neo_hookean_stress
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.time_stepping import TimeStepping, run

SHEAR_MODULUS, N_S0 = 0.7722, 0.2  # Table 1, non-fibrillar matrix; n_f0 = 0.8


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0].lstrip("# "))
    parser.add_argument("--strain", type=float, default=0.10, help="platen compression (fraction)")
    parser.add_argument("--ramp", type=float, default=10.0, help="ramp time, s")
    parser.add_argument("--hold", type=float, default=1500.0, help="hold time after the ramp, s")
    parser.add_argument("--cells", type=int, nargs=2, default=(2, 16), metavar=("XY", "Z"),
                        help="cells across and along the column")
    parser.add_argument("--cell-type", choices=["tetrahedron", "hexahedron"], default="tetrahedron")
    parser.add_argument("--out", type=Path, default=Path("results/confined_compression"))
    args = parser.parse_args(argv)
    if not 0.0 < args.strain < 1.0 - N_S0:
        parser.error(f"--strain must lie in (0, {1 - N_S0:g}): the solid cannot be compressed below n_s0")
    if args.ramp <= 0 or args.hold < 0:
        parser.error("--ramp must be > 0 and --hold >= 0")
    return args


def equilibrium_stress(stretch: float) -> float:
    """Axial Cauchy stress of Eq. 2 for the homogeneous F = diag(1, 1, stretch)."""
    F = ufl.as_matrix([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, stretch]])
    return float(compressible_neo_hookean_stress(F, SHEAR_MODULUS, N_S0)[2, 2])  # UFL evaluates constants


def main(argv=None):
    args = parse_args(argv)
    comm = MPI.COMM_WORLD
    configure_logging()
    log = logging.getLogger("cartilage_fem.demos").info
    width, (n_xy, n_z) = 0.5, args.cells
    domain = confined_column(comm, height=1.0, width=width, cells_z=n_z, cells_xy=n_xy,
                             cell_type=args.cell_type)
    problem = BiphasicProblem(
        domain,
        NeoHookeanMatrix(SHEAR_MODULUS, N_S0),
        StrainDependentPermeability(n_f0=1.0 - N_S0),
        stress_relaxation(ramp(-args.strain, args.ramp)),
    )
    t_end = args.ramp + args.hold
    # Steps resolve the ramp and grow during relaxation, whose time scale after the ramp is t - t_ramp.
    stepping = TimeStepping(dt_initial=args.ramp / 20,
                            dt_max=lambda t: max(args.ramp / 10, 0.1 * (t - args.ramp)))
    output_times = np.unique(np.r_[np.linspace(0, args.ramp, 6)[1:], args.ramp + np.geomspace(1, args.hold, 12)]
                             if args.hold > 1 else np.linspace(0, args.ramp, 6)[1:])

    args.out.mkdir(parents=True, exist_ok=True) if comm.rank == 0 else None
    xdmf = XDMFSeries(args.out / "solution.xdmf", problem)
    xdmf.write(0.0)
    history = ScalarHistory(args.out / "history.csv",
                            ["t_s", "platen_displacement_mm", "force_N", "stress_MPa", "newton_iterations"], comm)
    area = width**2  # the chamber does not let the top face change area

    def record(info):
        force = problem.boundary_force("top", 2)
        history.append(t_s=info.t, platen_displacement_mm=-args.strain * min(info.t / args.ramp, 1.0),
                       force_N=force, stress_MPa=force / area, newton_iterations=info.newton_iterations)
        if info.is_output_time:
            xdmf.write(info.t)

    log(f"confined compression: {args.strain:.0%} in {args.ramp:g} s, hold {args.hold:g} s, "
        f"{domain.mesh.topology.index_map(3).size_global} {args.cell_type} cells on {comm.size} rank(s)")
    start = time.perf_counter()
    steps = run(problem, t_end, stepping, output_times=output_times, on_step=record)
    xdmf.close()
    history.close()

    stresses = [row["stress_MPa"] for row in history.rows]
    summary = {
        "steps": len(steps),
        "newton_iterations": int(sum(s.newton_iterations for s in steps)),
        "wall_time_s": time.perf_counter() - start,
        "peak_stress_MPa": float(min(stresses)),
        "final_stress_MPa": float(stresses[-1]),
        "drained_equilibrium_stress_MPa (Eq. 2)": equilibrium_stress(1.0 - args.strain),
    }
    write_json(args.out / "summary.json", summary, comm)
    log(json.dumps(summary, indent=2))
    return summary


if __name__ == "__main__":
    main()
