"""Confined compression of a column: the textbook biphasic test (Mow et al. 1980).

The column sits in an impermeable, frictionless confining chamber (lateral rollers, sealed),
on an impermeable base, and is loaded through a free-draining porous platen on top: by a
prescribed displacement (stress relaxation) or a traction (creep, Terzaghi consolidation).

`ConfinedCompressionStudy` and `run_confined_compression` are the README's small default study
(demos/confined_compression.py, `[study] kind = "confined_compression"` in a configuration):
the Eq. 2 matrix with the Eq. 8 permeability, a displacement- or load-controlled ramp and a hold
(stress relaxation or creep), and the closed-form drained equilibrium to compare the end with.
"""

import logging
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import ufl
from mpi4py import MPI

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.errors import InputError
from cartilage_fem.geometry import Domain, create_box
from cartilage_fem.geometry.plug import CELL_TYPES
from cartilage_fem.io import ScalarHistory, XDMFSeries, write_json
from cartilage_fem.materials.neo_hookean import NeoHookeanMatrix, compressible_neo_hookean_stress
from cartilage_fem.materials.permeability import StrainDependentPermeability
from cartilage_fem.parallel import evaluate_at_points
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.time_stepping import TimeStepping, run

logger = logging.getLogger(__name__)

SHEAR_MODULUS, N_S0 = 0.7722, 0.2  # Table 1, non-fibrillar matrix; n_f0 = 0.8
CONTROLS = ("displacement", "traction")  # ConfinedCompressionStudy.control


def confined_column(
    comm: MPI.Comm = MPI.COMM_WORLD,
    height: float = 1.0,
    width: float = 0.2,
    cells_z: int = 10,
    cells_xy: int = 1,
    cell_type: str = "hexahedron",
) -> Domain:
    """Square column width x width x height (mm), z up, faces tagged as in geometry.BOX_FACES.

    Args:
        comm: the communicator to distribute the mesh over.
        height: mm.
        width: mm.
        cells_z: cells along the height.
        cells_xy: cells along each side.
        cell_type: "tetrahedron" or "hexahedron".

    Returns:
        The Domain (create_box).
    """
    return create_box(comm, (width, width, height), (cells_xy, cells_xy, cells_z), cell_type)


def confinement() -> list:
    """Lateral rollers on the chamber walls and a fixed, sealed base.

    Returns:
        The boundary conditions (faces of geometry.BOX_FACES).
    """
    return [
        bc.Displacement("bottom"),
        bc.Displacement("x0", component=0),
        bc.Displacement("x1", component=0),
        bc.Displacement("y0", component=1),
        bc.Displacement("y1", component=1),
        bc.Sealed("x0"), bc.Sealed("x1"), bc.Sealed("y0"), bc.Sealed("y1"), bc.Sealed("bottom"),
    ]


def stress_relaxation(top_displacement) -> list:
    """Prescribed axial platen displacement (mm, negative = compression; number or f(t)).

    Args:
        top_displacement: u_z of the top (mm), a number or a function of t (s).

    Returns:
        The confinement, the top's displacement and the drained top.
    """
    return confinement() + [bc.Displacement("top", top_displacement, component=2), bc.Drained("top")]


def creep(top_stress) -> list:
    """Prescribed axial platen stress (MPa, negative = compression; number or f(t)).

    Args:
        top_stress: the axial nominal traction on the top (MPa), a number or a function of t (s).

    Returns:
        The confinement, the top's traction and the drained top.
    """
    value = (lambda t: (0.0, 0.0, top_stress(t))) if callable(top_stress) else (0.0, 0.0, top_stress)
    return confinement() + [bc.Traction("top", value), bc.Drained("top")]


@dataclass(frozen=True)
class ConfinedCompressionStudy:
    """The Eq. 2 matrix (Table 1: Gm = 0.7722 MPa, n_s0 = 0.2) with the Eq. 8 permeability in the
    confining chamber, loaded through the platen in a ramp of `ramp_time` and held for `hold_time`.

    With control "displacement" (stress relaxation) the platen compresses the top by `strain`;
    with "traction" (creep) it presses with the nominal stress whose drained equilibrium is that
    strain (Eq. 2 at stretch 1 - strain; the chamber keeps the top's area, so nominal = Cauchy),
    and the top creeps towards it.

    Attributes:
        strain: the platen's travel (at drained equilibrium, for "traction"), a fraction of the
            height, in (0, 1 - n_s0).
        ramp_time, hold_time: s.
        cells_xy, cells_z: cells across and along the column (width 0.5 mm, height 1 mm).
        cell_type: "tetrahedron" or "hexahedron".
        control: "displacement" or "traction".

    Raises:
        InputError: a strain outside (0, 1 - n_s0), a ramp not > 0, a hold < 0, a cell count < 1,
            an unknown cell type or control.
    """

    strain: float = 0.10
    ramp_time: float = 10.0
    hold_time: float = 1500.0
    cells_xy: int = 2
    cells_z: int = 16
    cell_type: str = "tetrahedron"
    control: str = "displacement"

    def __post_init__(self):
        if not 0.0 < self.strain < 1.0 - N_S0:
            raise InputError(f"strain = {self.strain!r}: must lie in (0, {1 - N_S0:g}); the solid cannot be "
                             "compressed below n_s0")
        if not (self.ramp_time > 0 and self.hold_time >= 0):
            raise InputError(f"ramp_time = {self.ramp_time!r}, hold_time = {self.hold_time!r}: need ramp_time > 0 "
                             "and hold_time >= 0")
        if self.cells_xy < 1 or self.cells_z < 1:
            raise InputError(f"cells_xy = {self.cells_xy!r}, cells_z = {self.cells_z!r}: need at least one cell")
        if self.cell_type not in CELL_TYPES:
            raise InputError(f"cell_type = {self.cell_type!r}; allowed: {list(CELL_TYPES)}")
        if self.control not in CONTROLS:
            raise InputError(f"control = {self.control!r}; allowed: {list(CONTROLS)}")

    @property
    def width(self) -> float:
        """mm, the column's side."""
        return 0.5


def equilibrium_stress(stretch: float) -> float:
    """Axial Cauchy stress (MPa) of Eq. 2 for the homogeneous F = diag(1, 1, stretch)."""
    F = ufl.as_matrix([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, stretch]])
    return float(compressible_neo_hookean_stress(F, SHEAR_MODULUS, N_S0)[2, 2])  # UFL evaluates constants


def run_confined_compression(study: ConfinedCompressionStudy, out: Path, comm=MPI.COMM_WORLD) -> dict:
    """Ramp and hold; write solution.xdmf (displacement, fluid pressure), history.csv (platen
    displacement, force and stress per step) and summary.json into out.

    Returns:
        The summary: steps, Newton iterations, wall time, the peak and final platen stress and
        displacement, and the drained equilibrium of Eq. 2 that the end approaches (MPa and mm,
        negative: compression).
    """
    domain = confined_column(comm, height=1.0, width=study.width, cells_z=study.cells_z, cells_xy=study.cells_xy,
                             cell_type=study.cell_type)
    drained_stress = equilibrium_stress(1.0 - study.strain)
    traction = bc.ramp(drained_stress, study.ramp_time)  # of "traction" control
    if study.control == "displacement":
        loading = stress_relaxation(bc.ramp(-study.strain, study.ramp_time))
    else:
        loading = creep(traction)
    problem = BiphasicProblem(domain, NeoHookeanMatrix(SHEAR_MODULUS, N_S0),
                              StrainDependentPermeability(n_f0=1.0 - N_S0), loading)
    ramp, hold = study.ramp_time, study.hold_time
    # Steps resolve the ramp and grow during relaxation, whose time scale after the ramp is t - t_ramp.
    stepping = TimeStepping(dt_initial=ramp / 20, dt_max=lambda t: max(ramp / 10, 0.1 * (t - ramp)))
    output_times = np.linspace(0, ramp, 6)[1:]
    if hold > 1:
        output_times = np.unique(np.r_[output_times, ramp + np.geomspace(1, hold, 12)])
    if comm.rank == 0:
        out.mkdir(parents=True, exist_ok=True)
    xdmf = XDMFSeries(out / "solution.xdmf", problem)
    xdmf.write(0.0)
    history = ScalarHistory(out / "history.csv",
                            ["t_s", "platen_displacement_mm", "force_N", "stress_MPa", "newton_iterations"], comm)
    area = study.width**2  # the chamber does not let the top face change area
    top_centre = [[study.width / 2, study.width / 2, 1.0]]

    def record(info):
        # the platen's force: the reaction of the prescribed displacement, or the applied traction's
        force = problem.boundary_force("top", 2) if study.control == "displacement" else traction(info.t) * area
        platen = float(evaluate_at_points(problem.displacement, top_centre)[0, 2])
        history.append(t_s=info.t, platen_displacement_mm=platen, force_N=force, stress_MPa=force / area,
                       newton_iterations=info.newton_iterations)
        if info.is_output_time:
            xdmf.write(info.t)

    logger.info("confined compression (%s control): %.0f%% in %g s, hold %g s, %d %s cells on %d rank(s)",
                study.control, 100 * study.strain, ramp, hold, domain.mesh.topology.index_map(3).size_global,
                study.cell_type, comm.size)
    start = time.perf_counter()
    steps = run(problem, ramp + hold, stepping, output_times=output_times, on_step=record)
    xdmf.close()
    history.close()
    stresses = [row["stress_MPa"] for row in history.rows]
    displacements = [row["platen_displacement_mm"] for row in history.rows]
    summary = {"study": asdict(study), "steps": len(steps),
               "newton_iterations": int(sum(s.newton_iterations for s in steps)),
               "wall_time_s": time.perf_counter() - start,
               "peak_stress_MPa": float(min(stresses)), "final_stress_MPa": float(stresses[-1]),
               "drained_equilibrium_stress_MPa (Eq. 2)": drained_stress,
               "peak_platen_displacement_mm": float(min(displacements)),
               "final_platen_displacement_mm": float(displacements[-1]),
               "drained_equilibrium_displacement_mm": -study.strain}
    write_json(out / "summary.json", summary, comm)
    return summary
