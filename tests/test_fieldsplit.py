"""The fieldsplit (Schur complement, GAMG) linear solver against MUMPS: the same Newton solutions.

On the indentation study's coarse plug (full FRPVES model, 8.5k DOFs): the study's first
indentation step (0.01 mm at 5 mm/min) with the penalty contact on the stress-free surface, the
top drained outside the contact: the whole Jacobian of the study, contact block included, over
Newton's ~15 iterations while the contact set grows.

Why the tolerance: both runs stop Newton at ||F|| <= 1e-10 ||F_0|| (or 1e-11); the fieldsplit
one solves every Newton system to 1e-8 relative, so its iterates differ from MUMPS' by ~1e-8 of a
Newton step, which the following (quadratically converging) iterations remove down to the
residual tolerance. Both are solutions of F = 0 to that tolerance, so they agree to about the
Jacobian's condition times 1e-10 relative. Measured: 3e-14 of the state's largest entry (3e-12
after a swelling step and a shorter contact step). 1e-9 leaves two orders of margin over the
worse; a wrong solve (a wrong split, GMRES stopping early, a preconditioner that is not the
same each iteration) breaks Newton's convergence or moves the state by far more.
"""

import numpy as np
import pytest
from mpi4py import MPI
from petsc4py import PETSc

from cartilage_fem.errors import InputError
from cartilage_fem.linear_solvers import block_preconditioner_options, linear_solver_options
from cartilage_fem.studies.indentation import IndentationStudy, build


def one_contact_step(comm, linear_solver: str):
    study = IndentationStudy(level="coarse", linear_solver=linear_solver)
    problem = build(study, comm).problem
    problem.contacts[0].set_origin(np.array([0.0, 0.0, study.thickness]))  # touching the stress-free top
    problem.contacts[0].engage(True)
    problem.set_time(0.12, 0.12)  # the study's first step: 0.01 mm
    return problem, [problem.solve()]


def test_fieldsplit_gives_the_newton_solution_of_mumps(comm):
    direct, direct_results = one_contact_step(comm, "lu")
    iterative, iterative_results = one_contact_step(comm, "fieldsplit")
    pc = iterative.newton.snes.getKSP().getPC()
    assert pc.getType() == PETSc.PC.Type.FIELDSPLIT
    assert direct.newton.snes.getKSP().getPC().getType() == PETSc.PC.Type.LU  # the default is unchanged
    u_block = pc.getFieldSplitSubKSP()[0].getOperators()[0]
    assert u_block.getNearNullSpace() is not None and len(u_block.getNearNullSpace().getVecs()) == 6
    assert all(r.converged for r in direct_results + iterative_results)
    assert iterative.contacts[0].force() < 0.0  # the step has contact
    for d, i in zip(direct_results, iterative_results, strict=True):
        assert abs(d.iterations - i.iterations) <= 1  # the Newton iterations of exact solves
    a, b = direct.w.x.array, iterative.w.x.array
    scale = comm.allreduce(float(np.abs(a).max()), op=MPI.MAX)
    difference = comm.allreduce(float(np.abs(a - b).max()), op=MPI.MAX)
    assert difference <= 1e-9 * scale


def test_linear_solver_names_are_checked():
    assert linear_solver_options("lu") == {}
    assert linear_solver_options("fieldsplit")["pc_type"] == "fieldsplit"
    with pytest.raises(InputError):
        linear_solver_options("cg")
    with pytest.raises(InputError):
        block_preconditioner_options(schur_fact_type="triangular")
    with pytest.raises(InputError):
        IndentationStudy(linear_solver="fieldsplit", factorisation_lag=2)
