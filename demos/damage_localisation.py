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

Run: `python demos/damage_localisation.py [--cells 10 20 40 --length 0.05]`.
"""

import argparse
import dataclasses
import json
import logging
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.materials.composition import Composition
from cartilage_fem.materials.damage import Damage, DamageParameters
from cartilage_fem.materials.fibres import FibreNetwork
from cartilage_fem.geometry import create_box
from cartilage_fem.io import ScalarHistory, XDMFSeries, write_json
from cartilage_fem.log import configure_logging
from cartilage_fem.materials.frpves import FRPVESMaterial
from cartilage_fem.materials.parameters import TABLE_1
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.time_stepping import TimeStepping, run

LENGTH, WIDTH, ELONGATION, RATE = 1.0, 0.05, 0.15, 0.01  # mm, mm, mm, mm/s


def weakened_bar(comm, cells: int, nonlocal_length: float | None):
    """The bar problem and its material; nonlocal_length None means local damage."""
    domain = create_box(comm, (LENGTH, WIDTH, WIDTH), (cells, 1, 1), "hexahedron")
    x = ufl.SpatialCoordinate(domain.mesh)
    weakening = 1.0 - 0.1 * ufl.exp(-(((x[0] - 0.5 * LENGTH) / 0.02) ** 2))
    constant = lambda value: fem.Constant(domain.mesh, value)  # noqa: E731
    composition = Composition.from_expressions(domain.mesh, 4, constant(0.8), 0.6 * weakening, constant(0.0))
    depth = fem.Function(fem.functionspace(domain.mesh, ("Lagrange", 1)))  # z = 0: superficial zone
    fibres = FibreNetwork.arcade(depth, split_line=ufl.as_vector([1.0, 0.0, 0.0]))
    parameters = dataclasses.replace(TABLE_1, viscous_fibrils=False, permeability_alpha=1.0)
    damage = Damage(DamageParameters(length=nonlocal_length))
    material = FRPVESMaterial(composition, fibres, parameters, damage)
    conditions = [bc.Displacement("x0", component=0), bc.Displacement("y0", component=1),
                  bc.Displacement("bottom", component=2),
                  bc.Displacement("x1", bc.ramp(ELONGATION, ELONGATION / RATE), component=0),
                  bc.Drained("y1"), bc.Drained("top")]
    return BiphasicProblem(domain, material, material.permeability(), conditions), material


def damaged_length(damage: Damage, threshold: float) -> float:
    """Length of bar (damaged volume / cross-section) where collagen damage exceeds threshold."""
    owned = damage.Q.dofmap.index_map.size_local
    D, volumes = damage.collagen_damage()[:owned], damage.point_volumes[:owned]
    return damage.Q.mesh.comm.allreduce(float(volumes[D > threshold].sum()), op=MPI.SUM) / WIDTH**2


def zone_width(damage: Damage) -> float:
    """Width of the zone where D_c exceeds its minimum over the bar by half its range."""
    comm = damage.Q.mesh.comm
    owned = damage.Q.dofmap.index_map.size_local
    D = damage.collagen_damage()[:owned]
    low = comm.allreduce(float(D.min(initial=np.inf)), op=MPI.MIN)
    high = comm.allreduce(float(D.max(initial=-np.inf)), op=MPI.MAX)
    return damaged_length(damage, low + 0.5 * (high - low))


def pull(comm, cells, nonlocal_length, out: Path | None = None):
    """Pull the bar to ELONGATION; the force at 15 equally spaced elongations, and the damage."""
    problem, material = weakened_bar(comm, cells, nonlocal_length)
    t_end = ELONGATION / RATE
    xdmf = XDMFSeries(out / "solution.xdmf", problem) if out else None
    columns = ["elongation_mm", "force_N", "collagen_damaged_volume_fraction", "collagen_max_damage",
               "matrix_damaged_volume_fraction", "matrix_max_damage"]
    history = ScalarHistory(out / "history.csv", columns, comm) if out else None
    forces = []

    def record(info):
        if info.is_output_time:
            forces.append(problem.boundary_force("x1", 0))
            if out:
                xdmf.write(info.t)
                history.append(elongation_mm=RATE * info.t, force_N=forces[-1], **material.damage.summary())

    run(problem, t_end, TimeStepping(dt_initial=1.0, dt_max=1.0, dt_min=1e-5),
        output_times=np.linspace(0.0, t_end, 16)[1:], on_step=record)
    if out:
        xdmf.close()
        history.close()
    return np.array(forces), material.damage


def main(argv=None):
    parser = argparse.ArgumentParser(description="local vs non-local damage in a bar in tension")
    parser.add_argument("--cells", type=int, nargs="+", default=[10, 20])
    parser.add_argument("--length", type=float, default=0.05, help="non-local length l, mm")
    parser.add_argument("--out", type=Path, default=Path("results/damage_localisation"))
    args = parser.parse_args(argv)
    comm = MPI.COMM_WORLD
    configure_logging()
    log = logging.getLogger("cartilage_fem.demos").info
    summary = []
    for label, length in (("local", None), ("nonlocal", args.length)):
        for cells in args.cells:
            log(f"{label} damage, {cells} cells")
            forces, damage = pull(comm, cells, length, args.out / f"{label}_{cells}")
            summary.append({"damage": label, "cells": cells, "element_size_mm": LENGTH / cells,
                            "zone_width_mm": zone_width(damage), "length_with_Dc_over_0.6_mm": damaged_length(damage, 0.6),
                            "peak_force_N": float(forces.max()), "final_force_N": float(forces[-1]),
                            **damage.summary()})
    write_json(args.out / "summary.json", summary, comm)
    log(json.dumps(summary, indent=2))
    return summary


if __name__ == "__main__":
    main()
