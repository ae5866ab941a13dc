"""Unconfined compression of a cylindrical plug between smooth, impermeable platens.

Quarter model (geometry.quarter_cylinder): symmetry planes x = 0 and y = 0, the bottom platen
holds u_z = 0, the top platen prescribes u_z; both platens are frictionless and sealed, and the
lateral surface is free and free-draining.

`UnconfinedCompressionStudy` and `run_unconfined_compression` are the full model's study
(demos/unconfined_compression_rates.py, `[study] kind = "unconfined_compression"` in a
configuration). `ArmstrongTest`, `armstrong_problem` and `platen_forces` build and run the peer benchmark of
Armstrong, Lai & Mow (1984) (benchmarks/unconfined_compression.py, tests/test_unconfined_compression.py):
a linear biphasic cylinder ramped to a small strain and held.
"""

import logging
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.errors import InputError
from cartilage_fem.geometry.quarter_cylinder import quarter_cylinder
from cartilage_fem.io import ScalarHistory, XDMFSeries, write_json
from cartilage_fem.materials.composition import Composition, depth_from_coordinate
from cartilage_fem.materials.fibres import FibreNetwork
from cartilage_fem.materials.frpves import FRPVESMaterial
from cartilage_fem.materials.parameters import TABLE_1, FRPVESParameters
from cartilage_fem.problem import BiphasicProblem, Discretisation
from cartilage_fem.swelling import swell_to_equilibrium
from cartilage_fem.time_stepping import TimeStepping, run

logger = logging.getLogger(__name__)


def supports() -> list:
    """Symmetry planes and the bottom platen.

    Returns:
        The boundary conditions (faces of geometry.QUARTER_CYLINDER_FACES).
    """
    return [
        bc.Displacement("bottom", component=2),
        bc.Displacement("symmetry_x", component=0),
        bc.Displacement("symmetry_y", component=1),
    ]


def free_swelling() -> list:
    """Before the top platen touches: in the bath, top and lateral surfaces free-draining.

    Returns:
        The supports, the drained top and lateral surfaces and the sealed bottom.
    """
    return supports() + [bc.Drained("lateral"), bc.Drained("top"), bc.Sealed("bottom")]


def unconfined_compression(top_displacement) -> list:
    """Boundary conditions of unconfined compression between smooth, impermeable platens.

    Args:
        top_displacement: u_z of the top in mm (negative = compression), a number or a function
            of t (s), measured from the state the loading starts in (e.g. free-swollen).

    Returns:
        The supports, the top's displacement, the drained lateral surface and the sealed platens.
    """
    return supports() + [
        bc.Displacement("top", top_displacement, component=2),
        bc.Drained("lateral"),
        bc.Sealed("top"), bc.Sealed("bottom"),
    ]


@dataclass(frozen=True)
class ArmstrongTest:
    """The peer benchmark's cylinder and loading (mm, MPa, mm^4/(N s), s).

    A cylinder of radius 1 mm, E = 1 MPa, nu = 0.15 (the standard compressible neo-Hookean solid,
    linear at this strain), constant permeability 1e-3, compressed to 1e-4 axial strain over 100 s
    and held to 2000 s.
    """

    radius: float = 1.0
    youngs_modulus: float = 1.0
    poisson_ratio: float = 0.15
    permeability: float = 1.0e-3
    strain: float = 1.0e-4
    ramp_time: float = 100.0
    end_time: float = 2000.0

    def step_times(self, steps: int = 290, ramp_steps: int = 100) -> np.ndarray:
        """The end times of the steps: ramp_steps equal steps over the ramp, then the rest growing
        geometrically from the ramp's step to end_time (the ratio found by bisection).

        Args:
            steps: all steps.
            ramp_steps: steps on the ramp.

        Returns:
            The times (s), the last end_time.
        """
        dt0 = self.ramp_time / ramp_steps
        n, hold = steps - ramp_steps, self.end_time - self.ramp_time
        lo, hi = 1.0, 2.0
        for _ in range(200):  # sum_{i<n} dt0 q^i = hold
            q = 0.5 * (lo + hi)
            lo, hi = (q, hi) if dt0 * (q**n - 1) / (q - 1) < hold else (lo, q)
        hold_times = self.ramp_time + dt0 * np.cumsum(q ** np.arange(n))
        hold_times[-1] = self.end_time
        return np.concatenate([dt0 * np.arange(1, ramp_steps + 1), hold_times])


def armstrong_problem(comm, cells: int, ring_cells: int | None = None, cell_type: str = "hexahedron",
                      order: int = 2, rim_ratio: float = 1.0, petsc_options: dict | None = None,
                      test: ArmstrongTest = ArmstrongTest()):
    """The quarter cylinder of the peer benchmark, one layer of cells over a height of
    radius / (2 cells) (the linear solution does not vary along the axis), on the structured
    O-grid of geometry.quarter_cylinder.structured_quarter_cylinder.

    Args:
        comm: the communicator.
        cells, ring_cells, cell_type, order, rim_ratio: the O-grid (structured_quarter_cylinder).
        petsc_options: the Newton solver's options.
        test: the cylinder and its loading.

    Returns:
        The BiphasicProblem, its top platen ramped to test.strain over test.ramp_time.
    """
    from cartilage_fem.geometry.quarter_cylinder import structured_quarter_cylinder
    from cartilage_fem.materials import CompressibleNeoHookean, ConstantPermeability
    from cartilage_fem.problem import BiphasicProblem

    height = test.radius / (2 * cells)
    domain = structured_quarter_cylinder(comm, test.radius, height, cells, 1, cell_type, order,
                                         ring_cells=ring_cells, rim_ratio=rim_ratio)
    solid = CompressibleNeoHookean.from_young_poisson(test.youngs_modulus, test.poisson_ratio)
    return BiphasicProblem(domain, solid, ConstantPermeability(test.permeability),
                           unconfined_compression(bc.ramp(-test.strain * height, test.ramp_time)),
                           petsc_options=petsc_options)


def platen_forces(problem, times: np.ndarray) -> tuple[np.ndarray, list]:
    """Step the problem through times (one backward-Euler step to each) and record the platen force.

    Args:
        problem: an armstrong_problem.
        times: the step end times (s), increasing.

    Returns:
        The compressive platen force of the whole cylinder at each time (N), and the StepInfos.
    """
    from cartilage_fem.time_stepping import TimeStepping, run

    forces = []
    stepping = TimeStepping(dt_initial=10 * times[-1])  # every step lands on the next output time
    history = run(problem, times[-1], stepping, output_times=times,
                  on_step=lambda info: forces.append(-4.0 * problem.boundary_force("top", 2)))
    return np.array(forces), history


@dataclass(frozen=True)
class UnconfinedCompressionStudy:
    """One rate of unconfined compression of a FRPVES plug (demos/unconfined_compression_rates).

    The full model without damage: the quarter cylinder swells freely in 0.15 M saline, then the
    top platen, touching the swollen top, moves down by `strain` of the height at `rate` and holds.

    Attributes:
        rate: the platen's strain rate (1/s).
        radius, height: the plug (mm).
        element_size: of the tetrahedra (mm).
        strain: the platen's travel, a fraction of the height, in (0, 0.5).
        hold_time: after the ramp (s).
        steps: time steps on the ramp (at most; the hold takes steps of 10 x the ramp's).
        parameters: Table 1.

    Raises:
        InputError: a rate, size or step count not > 0, a strain outside (0, 0.5), a hold < 0.
    """

    rate: float = 0.001
    radius: float = 0.75
    height: float = 1.0
    element_size: float = 0.2
    strain: float = 0.1
    hold_time: float = 0.0
    steps: int = 10
    parameters: FRPVESParameters = TABLE_1

    def __post_init__(self):
        if not (self.rate > 0 and self.radius > 0 and self.height > 0 and self.element_size > 0):
            raise InputError("unconfined compression needs rate, radius, height and element_size > 0, got "
                             f"{self.rate}, {self.radius}, {self.height}, {self.element_size}")
        if not 0 < self.strain < 0.5 or self.steps < 1 or not self.hold_time >= 0:
            raise InputError(f"unconfined compression needs 0 < strain < 0.5, steps >= 1 and hold_time >= 0, got "
                             f"{self.strain}, {self.steps}, {self.hold_time}")

    @property
    def ramp_time(self) -> float:
        """s, the platen's travel."""
        return self.strain / self.rate


def run_unconfined_compression(study: UnconfinedCompressionStudy, out: Path, comm) -> dict:
    """Swell, compress and write solution.xdmf (with the fibre directions), history.csv (the
    platen force per step, from the swollen state's) and summary.json into out.

    Returns:
        The summary: steps, Newton iterations per step, wall time, and the peak and final platen
        forces of the quarter plug (N, negative: compression).
    """
    domain = quarter_cylinder(comm, study.radius, study.height, study.element_size)
    depth = depth_from_coordinate(domain.mesh, surface=study.height, bone=0.0)
    material = FRPVESMaterial(Composition.from_depth(depth, Discretisation().quadrature_degree),
                              FibreNetwork.arcade(depth), study.parameters)
    problem = BiphasicProblem(domain, material, material.permeability(),
                              unconfined_compression(bc.ramp(-study.strain * study.height, study.ramp_time)))
    logger.info("unconfined compression at %g/s: %d cells; free swelling", study.rate,
                domain.mesh.topology.index_map(3).size_global)
    swelling = swell_to_equilibrium(problem, free_swelling(), tolerance=1e-6)
    logger.info("  swollen: J in [%.4f, %.4f]", *swelling.volume_ratio_range)

    out = Path(out)
    xdmf = XDMFSeries(out / "solution.xdmf", problem, static_fields=material.fibres.directions)
    xdmf.write(0.0)
    history = ScalarHistory(out / "history.csv", ["t_s", "strain", "force_N", "newton_iterations"], comm)
    swollen_force = problem.boundary_force("top", 2)

    def record(info):
        history.append(t_s=info.t, strain=study.strain * min(info.t / study.ramp_time, 1.0),
                       force_N=problem.boundary_force("top", 2) - swollen_force,
                       newton_iterations=info.newton_iterations)
        if info.is_output_time:
            xdmf.write(info.t)

    dt = study.ramp_time / study.steps
    t_end = study.ramp_time + study.hold_time
    outputs = [study.ramp_time * k / 5 for k in range(1, 6)] + ([t_end] if study.hold_time else [])
    start = time.perf_counter()
    steps = run(problem, t_end, TimeStepping(dt_initial=dt, dt_max=lambda t: dt if t < study.ramp_time else 10 * dt),
                output_times=outputs, on_step=record)
    xdmf.close()
    history.close()
    forces = [row["force_N"] for row in history.rows]
    summary = {"study": asdict(study), "rate_per_s": study.rate, "ramp_time_s": study.ramp_time, "steps": len(steps),
               "newton_iterations_per_step": sum(s.newton_iterations for s in steps) / len(steps),
               "wall_time_s": time.perf_counter() - start,
               "peak_force_N (quarter plug)": float(min(forces)),  # compression is negative
               "final_force_N": float(forces[-1]), "complete": True}
    write_json(out / "summary.json", summary, comm)
    return summary
