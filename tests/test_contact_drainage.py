"""The top surface drains where it is out of contact and is sealed where the indenter touches.

Reference: the sets themselves. After every converged step, the pressure dofs of the top are
drained (p = 0) exactly where the gap to the sphere is positive (criterion "gap"; test_drainage checks
the default, "contact_force", the same way); the sealed set grows with the
indentation; and under the indenter the fluid is pressurised (p > 0), which a drained-everywhere
top would forbid.
"""

import numpy as np
from mpi4py import MPI

from cartilage_fem import boundary_conditions as bc
from cartilage_fem.contact import DrainedOutsideContact, RigidSphereContact
from cartilage_fem.geometry.quarter_cylinder import quarter_cylinder
from cartilage_fem.materials import NeoHookeanMatrix, StrainDependentPermeability
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.time_stepping import TimeStepping, run

RADIUS, HEIGHT, INDENTER, DEPTH, RAMP = 1.0, 0.5, 1.0, 0.08, 1.0


def test_drained_set_follows_the_contact(comm):
    domain = quarter_cylinder(comm, RADIUS, HEIGHT, 0.1)
    contact = RigidSphereContact("top", INDENTER, lambda t: (0.0, 0.0, HEIGHT + INDENTER - DEPTH * min(t / RAMP, 1.0)),
                                 penalty=200.0)
    conditions = [bc.Displacement("bottom"), bc.Displacement("symmetry_x", component=0),
                  bc.Displacement("symmetry_y", component=1), bc.Drained("lateral"),
                  contact, DrainedOutsideContact(contact, criterion="gap")]
    problem = BiphasicProblem(domain, NeoHookeanMatrix(0.7722, 0.2), StrainDependentPermeability(), conditions)
    drainage = problem.contact_drainage[0]
    sealed_counts, pressures_under = [], []

    def check(info):
        gap = drainage.gap()
        owned = drainage.owned
        assert np.array_equal(drainage.drained, gap > 0.0)  # the set matches the converged state
        p = drainage.pressure(problem.w)
        assert np.all(p[drainage.drained] == 0.0)
        sealed_counts.append(comm.allreduce(int(np.count_nonzero(~drainage.drained & owned)), op=MPI.SUM))
        pressures_under.append(comm.allreduce(float(p[~drainage.drained].max(initial=0.0)), op=MPI.MAX))

    run(problem, RAMP, TimeStepping(dt_initial=RAMP / 4, dt_max=RAMP / 4, growth=1.0), on_step=check)
    print("sealed top pressure dofs per step:", sealed_counts, "max p under the indenter:", pressures_under)
    assert sealed_counts[0] >= 1 and sealed_counts[-1] > 2 * sealed_counts[0]
    assert np.all(np.diff(sealed_counts) >= 0)
    assert pressures_under[-1] > 0.01  # MPa: pressurised fluid under the indenter

