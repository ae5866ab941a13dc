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

Run: `python demos/unconfined_compression_rates.py` (add `mpiexec -n N` in front for N ranks),
or from its configuration: `cartilage-fem run demos/unconfined_compression_rates.toml`.
"""

import argparse
import json
import logging
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
from mpi4py import MPI

from cartilage_fem.io import write_json
from cartilage_fem.log import configure_logging
from cartilage_fem.materials.parameters import TABLE_1, parse_overrides
from cartilage_fem.studies.unconfined_compression import UnconfinedCompressionStudy, run_unconfined_compression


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


def main(argv=None):
    args = parse_args(argv)
    configure_logging()
    log = logging.getLogger("cartilage_fem.demos").info
    results = []
    for rate in sorted(args.rates):
        study = UnconfinedCompressionStudy(rate=rate, radius=args.radius, height=args.height,
                                           element_size=args.element_size, strain=args.strain, hold_time=args.hold,
                                           steps=args.steps, parameters=args.parameters)
        summary = run_unconfined_compression(study, args.out / f"rate_{rate:g}", MPI.COMM_WORLD)
        results.append({k: v for k, v in summary.items() if k not in ("study", "complete")})
    slow, fast = results[0], results[-1]
    summary = {"runs": results, "fast_over_slow_peak_force": fast["peak_force_N (quarter plug)"]
               / slow["peak_force_N (quarter plug)"]}
    write_json(args.out / "summary.json", summary, MPI.COMM_WORLD)
    log(json.dumps(summary, indent=2))
    return summary


if __name__ == "__main__":
    main()
