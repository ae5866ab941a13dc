"""Solver options: defaults, per-problem overrides, and command-line (options database) overrides."""

from petsc4py import PETSc

from cartilage_fem.materials import ConstantPermeability, NeoHookeanMatrix
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.solver import DEFAULT_PETSC_OPTIONS
from cartilage_fem.studies.confined_compression import confined_column, stress_relaxation


def make(comm, **kwargs):
    return BiphasicProblem(confined_column(comm, cells_z=1), NeoHookeanMatrix(), ConstantPermeability(),
                           stress_relaxation(-0.01), **kwargs)


def tolerances(problem):
    rtol, atol, stol, max_it = problem.newton.snes.getTolerances()
    return {"snes_rtol": rtol, "snes_atol": atol, "snes_max_it": max_it}


def test_options_of_one_problem_do_not_leak_into_the_next(comm):
    tight = make(comm, petsc_options={"snes_atol": 1e-15, "snes_max_it": 7})
    default = make(comm)
    assert tolerances(tight)["snes_atol"] == 1e-15 and tolerances(tight)["snes_max_it"] == 7
    assert tight.newton.fixed_atol and not default.newton.fixed_atol  # the default: the scaled floor
    assert tolerances(default)["snes_max_it"] == DEFAULT_PETSC_OPTIONS["snes_max_it"]
    assert default.newton.snes.getKSP().getPC().getFactorSolverType() == "mumps"


def test_command_line_options_win(comm):
    db = PETSc.Options()
    db["mine_snes_max_it"] = 3  # as `-mine_snes_max_it 3` on the command line
    try:
        problem = make(comm, prefix="mine_", petsc_options={"snes_max_it": 9})
        assert tolerances(problem)["snes_max_it"] == 3
    finally:
        db.delValue("mine_snes_max_it")


def test_mumps_options_reach_the_factorisation(comm):
    # MUMPS reads its ICNTL options when the factor matrix is created, at the first solve, after
    # the problem's options have left the database: the default ICNTL(14) = 100 (MUMPS's own is
    # 20) and a per-problem value must be the ones the factorisation uses.
    problems = {100: make(comm), 50: make(comm, petsc_options={"mat_mumps_icntl_14": 50})}
    for expected, problem in problems.items():
        problem.set_time(1.0, 1.0)
        assert problem.solve().converged
        factor = problem.newton.snes.getKSP().getPC().getFactorMatrix()
        assert factor.getMumpsIcntl(14) == expected
    assert not PETSc.Options().hasName(f"{problems[50].newton.prefix}mat_mumps_icntl_14")  # gone again
