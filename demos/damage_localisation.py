"""# Local versus non-local damage in a bar in tension (Fig. 5 analogue)

Why the damage model is non-local. Strain-softening damage computed from the local strain
localises into the smallest zone the mesh allows, so results depend on the mesh; averaging the
strain over a length l (Eq. 10) gives the damaged zone a physical width.

## Method
A bar 1 mm long with a 0.05 mm square cross-section is pulled along x to 15 % elongation at
0.01 mm/s, drained and quasi-static (elastic fibrils, high permeability, no fixed charges). The
collagen fraction (0.6) dips by up to 10 % in a Gaussian of half-width 0.02 mm at mid-length, so
that damage has a place to start. The primary fibres lie along the bar (superficial-zone
architecture with split lines along x). Fibre damage follows Eq. 11 (k0 = 0.06, kc = 0.22) and
the matrix likewise (0.3, 0.6), driven either by the local strains or by their Gaussian average
with l = `--length` (Eq. 10). The bar is meshed with `--cells` hexahedra along its length.

Output (`--out`/<local|nonlocal>_<cells>/): `solution.xdmf` (displacement, pressure, collagen and
matrix damage, history variables, as cell averages) and `history.csv` (force, damaged volume
fractions and maxima per output step); `--out`/summary.json has the damaged-zone width and the
forces of every run.

Run: `python demos/damage_localisation.py [--cells 10 20 40 --length 0.05]`, or from its
configuration: `cartilage-fem run demos/damage_localisation.toml` (the same options as keys).
The study is `cartilage_fem.studies.damage_localisation`.
"""

import argparse
import json
import logging
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
from mpi4py import MPI

from cartilage_fem.errors import InputError
from cartilage_fem.log import configure_logging
from cartilage_fem.studies.damage_localisation import DamageLocalisationStudy, run_damage_localisation


def main(argv=None):
    parser = argparse.ArgumentParser(description="local vs non-local damage in a bar in tension")
    parser.add_argument("--cells", type=int, nargs="+", default=[10, 20])
    parser.add_argument("--length", type=float, default=0.05, help="non-local length l, mm")
    parser.add_argument("--out", type=Path, default=Path("results/damage_localisation"))
    args = parser.parse_args(argv)
    try:
        study = DamageLocalisationStudy(cells=args.cells, length=args.length)
    except InputError as error:
        parser.error(str(error))
    configure_logging()
    summary = run_damage_localisation(study, args.out, MPI.COMM_WORLD)
    logging.getLogger("cartilage_fem.demos").info(json.dumps(summary, indent=2))
    return summary


if __name__ == "__main__":
    main()
