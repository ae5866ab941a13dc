"""# Unconfined compression of a cartilage plug at two loading rates (full FRPVES model)

The full model of Párraga Quiroga et al. (2017), without damage: a depth-dependent, swelling,
fibril-reinforced poro-viscoelastic plug compressed between smooth, impermeable platens at a slow
and a fast rate. It shows where the rate dependence of cartilage comes from: fluid pressurisation
and the viscous fibrils both stiffen the fast response.

## Method
*Geometry.* A quarter of a cylindrical plug (radius `--radius`, height `--height`, mm), symmetry
planes x = 0 and y = 0, tetrahedra of about `--element-size`.

*Composition and structure.* Normalised depth z is 0 at the articular surface (top) and 1 at the
bone (bottom). Fluid fraction, collagen fraction and fixed charge density follow Eq. 9. Each
point carries 9 fibres (Fig. 1): two primary fibres in arcades, perpendicular to the bone in the
deep zone (h < 0.7) and turning to parallel to the surface at h = 0.975, in the axial-radial
plane; and seven secondary fibres.

*Material.* Eqs. 1-8 with Table 1 parameters (override any with `--param NAME=VALUE`).

*Loading.* First free swelling in 0.15 M saline to equilibrium (top and lateral surfaces in the
bath), with the reference composition back-computed so that the swollen tissue has the Eq. 9
composition. Then the top platen, touching the swollen top, moves down by `--strain` of the
height (measured from the swollen state) in a ramp at each `--rates` strain rate (1/s), and holds
for `--hold` s. Lateral surface free-draining; platens frictionless and sealed.

*Output* (`--out`/rate_<r>/): `solution.xdmf` with displacement, fluid pressure, osmotic
pressure, fibre strains (cell averages) and the 9 fibre directions (at t = 0), and
`history.csv` with the platen force per step; `summary.json` compares the rates.

Run: `python demos/unconfined_compression_rates.py` (add `mpiexec -n N` in front for N ranks).
"""

import argparse
import json
import logging
import time
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
from mpi4py import MPI

from cartilage_fem.boundary_conditions import ramp
from cartilage_fem.materials.composition import Composition, depth_from_coordinate
from cartilage_fem.materials.fibres import FibreNetwork
from cartilage_fem.io import ScalarHistory, XDMFSeries, write_json
from cartilage_fem.log import configure_logging
from cartilage_fem.materials.frpves import FRPVESMaterial
from cartilage_fem.geometry.quarter_cylinder import quarter_cylinder
from cartilage_fem.materials.parameters import TABLE_1, parse_overrides
from cartilage_fem.problem import BiphasicProblem, Discretisation
from cartilage_fem.swelling import swell_to_equilibrium
from cartilage_fem.time_stepping import TimeStepping, run
from cartilage_fem.studies.unconfined_compression import free_swelling, unconfined_compression


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description="Unconfined compression of a FRPVES plug at several rates")
    parser.add_argument("--radius", type=float, default=0.75)
    parser.add_argument("--height", type=float, default=1.0)
    parser.add_argument("--element-size", type=float, default=0.2)
    parser.add_argument("--strain", type=float, default=0.1, help="platen compression, fraction of the height")
    parser.add_argument("--rates", type=float, nargs="+", default=[0.001, 0.1], help="strain rates, 1/s")
    parser.add_argument("--hold", type=float, default=0.0, help="hold after the ramp, s")
    parser.add_argument("--steps", type=int, default=10, help="time steps per ramp (at most)")
    parser.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                        help="override a Table 1 parameter, e.g. --param viscous_fibrils=false")
    parser.add_argument("--out", type=Path, default=Path("results/unconfined_compression_rates"))
    args = parser.parse_args(argv)
    if not 0 < args.strain < 0.5 or min(args.rates) <= 0 or args.steps < 1 or args.hold < 0:
        parser.error("need 0 < strain < 0.5, rates > 0, steps >= 1, hold >= 0")
    try:
        args.parameters = TABLE_1.with_overrides(parse_overrides(args.param))
    except ValueError as error:
        parser.error(str(error))
    return args


def compress(args, rate, log):
    comm = MPI.COMM_WORLD
    domain = quarter_cylinder(comm, args.radius, args.height, args.element_size)
    depth = depth_from_coordinate(domain.mesh, surface=args.height, bone=0.0)
    degree = Discretisation().quadrature_degree
    material = FRPVESMaterial(Composition.from_depth(depth, degree), FibreNetwork.arcade(depth), args.parameters)
    ramp_time = args.strain / rate
    problem = BiphasicProblem(domain, material, material.permeability(),
                              unconfined_compression(ramp(-args.strain * args.height, ramp_time)))
    log(f"rate {rate:g}/s: {domain.mesh.topology.index_map(3).size_global} cells; free swelling")
    swelling = swell_to_equilibrium(problem, free_swelling(), tolerance=1e-6)
    log(f"  swollen: J in [{swelling.volume_ratio_range[0]:.4f}, {swelling.volume_ratio_range[1]:.4f}]")

    out = args.out / f"rate_{rate:g}"
    xdmf = XDMFSeries(out / "solution.xdmf", problem, static_fields=material.fibres.directions)
    xdmf.write(0.0)
    history = ScalarHistory(out / "history.csv", ["t_s", "strain", "force_N", "newton_iterations"], comm)
    swollen_force = problem.boundary_force("top", 2)

    def record(info):
        history.append(t_s=info.t, strain=args.strain * min(info.t / ramp_time, 1.0),
                       force_N=problem.boundary_force("top", 2) - swollen_force,
                       newton_iterations=info.newton_iterations)
        if info.is_output_time:
            xdmf.write(info.t)

    dt = ramp_time / args.steps
    t_end = ramp_time + args.hold
    outputs = [ramp_time * k / 5 for k in range(1, 6)] + ([t_end] if args.hold else [])
    start = time.perf_counter()
    steps = run(problem, t_end, TimeStepping(dt_initial=dt, dt_max=lambda t: dt if t < ramp_time else 10 * dt),
                output_times=outputs, on_step=record)
    xdmf.close()
    history.close()
    forces = [row["force_N"] for row in history.rows]
    return {"rate_per_s": rate, "ramp_time_s": ramp_time, "steps": len(steps),
            "newton_iterations_per_step": sum(s.newton_iterations for s in steps) / len(steps),
            "wall_time_s": time.perf_counter() - start,
            "peak_force_N (quarter plug)": float(min(forces)),  # compression is negative
            "final_force_N": float(forces[-1])}


def main(argv=None):
    args = parse_args(argv)
    configure_logging()
    log = logging.getLogger("cartilage_fem.demos").info
    results = [compress(args, rate, log) for rate in sorted(args.rates)]
    slow, fast = results[0], results[-1]
    summary = {"runs": results, "fast_over_slow_peak_force": fast["peak_force_N (quarter plug)"]
               / slow["peak_force_N (quarter plug)"]}
    write_json(args.out / "summary.json", summary, MPI.COMM_WORLD)
    log(json.dumps(summary, indent=2))
    return summary


if __name__ == "__main__":
    main()
