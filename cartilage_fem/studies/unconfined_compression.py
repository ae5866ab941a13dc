"""Unconfined compression of a cylindrical plug between smooth, impermeable platens.

Quarter model (geometry.quarter_cylinder): symmetry planes x = 0 and y = 0, the bottom platen
holds u_z = 0, the top platen prescribes u_z; both platens are frictionless and sealed, and the
lateral surface is free and free-draining.

`ArmstrongTest`, `armstrong_problem` and `platen_forces` build and run the peer benchmark of
Armstrong, Lai & Mow (1984) (benchmarks/unconfined_compression.py, tests/test_unconfined_compression.py):
a linear biphasic cylinder ramped to a small strain and held.
"""

from dataclasses import dataclass

import numpy as np

from cartilage_fem import boundary_conditions as bc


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
