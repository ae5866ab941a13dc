"""Local versus non-local damage in a weakened bar in tension: the paper's Fig. 5 analogue.

A bar 1 mm long with a 0.05 mm square cross-section is pulled along x to 15 % elongation at
0.01 mm/s, drained and quasi-static (elastic fibrils, high permeability, no fixed charges). The
collagen fraction (0.6) dips by up to 10 % in a Gaussian of half-width 0.02 mm at mid-length, so
that damage has a place to start; the primary fibres lie along the bar. Fibre and matrix damage
(Eqs. 11-14) are driven by the local strains or by their average over l (Eq. 10).

`DamageLocalisationStudy` and `run_damage_localisation` run both kinds on several meshes
(demos/damage_localisation.py, `[study] kind = "damage_localisation"` in a configuration);
`pull`, `damaged_length` and `zone_width` are the pieces tests/test_localisation.py checks.
"""

import dataclasses
import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import ufl
from dolfinx import fem
from mpi4py import MPI

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.errors import InputError
from cartilage_fem.geometry import create_box
from cartilage_fem.io import ScalarHistory, XDMFSeries, write_json
from cartilage_fem.materials.composition import Composition
from cartilage_fem.materials.damage import Damage, DamageParameters
from cartilage_fem.materials.fibres import FibreNetwork
from cartilage_fem.materials.frpves import FRPVESMaterial
from cartilage_fem.materials.parameters import TABLE_1
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.time_stepping import TimeStepping, run

logger = logging.getLogger(__name__)

LENGTH, WIDTH, ELONGATION, RATE = 1.0, 0.05, 0.15, 0.01  # mm, mm, mm, mm/s


@dataclass(frozen=True)
class DamageLocalisationStudy:
    """The bar pulled with local and with non-local damage, on meshes of `cells` hexahedra along it.

    Attributes:
        cells: the meshes, hexahedra along the bar (one across).
        length: the non-local length l of Eq. 10 (mm).

    Raises:
        InputError: no mesh, a cell count < 1, or l not > 0.
    """

    cells: tuple[int, ...] = (10, 20)
    length: float = 0.05

    def __post_init__(self):
        object.__setattr__(self, "cells", tuple(self.cells))
        if not self.cells or min(self.cells) < 1:
            raise InputError(f"cells = {list(self.cells)!r}: need at least one mesh of at least one cell")
        if not self.length > 0:
            raise InputError(f"length = {self.length!r}: the non-local length must be > 0 (mm)")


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


def pull(comm, cells: int, nonlocal_length: float | None, out: Path | None = None):
    """Pull the bar to ELONGATION; the force (N) at 15 equally spaced elongations, and the damage.

    With out, also solution.xdmf and history.csv (force, damaged volume fractions and maxima per
    output time) there.
    """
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


def run_damage_localisation(study: DamageLocalisationStudy, out: Path, comm=MPI.COMM_WORLD) -> list[dict]:
    """Pull the bar with local and non-local damage on each mesh; each run's output in
    out/<local|nonlocal>_<cells>/, and out/summary.json with every run's damaged-zone width,
    forces and damage.

    Returns:
        The summary, one dict per run.
    """
    summary = []
    for label, length in (("local", None), ("nonlocal", study.length)):
        for cells in study.cells:
            logger.info("%s damage, %d cells", label, cells)
            forces, damage = pull(comm, cells, length, out / f"{label}_{cells}")
            summary.append({"damage": label, "cells": cells, "element_size_mm": LENGTH / cells,
                            "length_mm": length, "zone_width_mm": zone_width(damage),
                            "length_with_Dc_over_0.6_mm": damaged_length(damage, 0.6),
                            "peak_force_N": float(forces.max()), "final_force_N": float(forces[-1]),
                            **damage.summary()})
    write_json(out / "summary.json", summary, comm)
    return summary
