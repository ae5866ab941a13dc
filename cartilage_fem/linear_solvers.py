"""The linear solves inside Newton: plain LU (MUMPS, the default), GMRES on an LU reused over
several Newton iterations (KRYLOV_ON_A_FACTORISATION), or FGMRES with a Schur-complement block
preconditioner for the u-p saddle point (PCFIELDSPLIT; GAMG on the displacement block with its
rigid-body modes). Each is a set of
PETSc options that solver.NewtonSolver merges with its defaults; MixedSplits gives the block
preconditioner its index sets.
"""

import numpy as np
from dolfinx import fem
from petsc4py import PETSc

from cartilage_fem.errors import InputError
from cartilage_fem.parallel import global_sum


# GMRES on the current Jacobian, preconditioned by an earlier LU factorisation (NewtonSolver's
# factorisation_lag and factorisation_reuse), to 1e-10: within a step the Jacobian changes
# little, so a few Krylov iterations replace a new LU, and the Newton iterates are those of exact
# solves to that tolerance. A solve that fails is repeated with new factorisations (NewtonSolver),
# which costs a whole Newton solve: so GMRES may take up to 200 iterations first. (With 50 the
# shallow coarse-plug run repeated solves that 200 had finished; where the Jacobian jumps between
# Newton iterates, as on r1 at 5 mm/min with the contact engaging over large steps, both fail.)
KRYLOV_ON_A_FACTORISATION = {"ksp_type": "gmres", "ksp_gmres_restart": 100, "ksp_max_it": 200, "ksp_rtol": 1.0e-10}


def check_factorisation_rule(lag: int, reuse: int | None) -> None:
    """Refuse a rule for when Newton factorises (NewtonSolver's factorisation_lag and
    factorisation_reuse) that cannot be.

    Args:
        lag: Newton iterations per factorisation (1: every one).
        reuse: the most GMRES iterations a kept factorisation may take, or None.

    Raises:
        InputError: lag < 1, reuse < 1, or both a lag > 1 and a reuse.
    """
    if lag < 1:
        raise InputError(f"the factorisation lag must be >= 1 Newton iteration, got {lag}")
    if reuse is not None and reuse < 1:
        raise InputError(f"factorisation_reuse must be >= 1 Krylov iteration, got {reuse}")
    if lag > 1 and reuse is not None:
        raise InputError("factorisation_lag and factorisation_reuse are two rules for when to factorise: choose one")


LINEAR_SOLVERS = ("lu", "fieldsplit")
SCHUR_FACTORISATIONS = ("diag", "lower", "upper", "full")
PRESSURE_PRECONDITIONERS = ("ilu", "gamg", "jacobi")


def block_preconditioner_options(*, rtol: float = 1.0e-8, schur_fact_type: str = "upper",
                                 pressure_pc: str = "ilu", max_it: int = 500) -> dict:
    """PETSc options of an iterative solve with a Schur-complement block preconditioner.

    FGMRES on the whole u-p Jacobian, preconditioned by PCFIELDSPLIT's Schur factorisation of
    [[A, B^T], [B, C]] with the splits "u" and "p" (NewtonSolver sets their index sets, and the
    displacement's rigid-body modes as GAMG's near-null space, when the PC is a fieldsplit):
    the solid block A by one V-cycle of smoothed-aggregation GAMG with two SOR sweeps per level
    (on the 5k plug 15 FGMRES iterations against 25 with Chebyshev/Jacobi, and cheaper), the
    Schur complement S = C - B A^-1 B^T by ILU(0) (block Jacobi over the ranks) or one V-cycle
    of GAMG (SOR smoothing: S is negative definite, which Chebyshev's eigenvalue estimate does
    not take) on its "selfp" approximation C - B diag(A)^-1 B^T. Up to the l1 plug (194k DOFs)
    ILU took as many FGMRES iterations as GAMG (30 against 29) at less cost (27 against 35 s per
    Newton iteration), hence the default. Inner solves are single sweeps, so the preconditioner is
    a fixed linear operator per Newton iteration; FGMRES tests the true residual. The "upper"
    factorisation needs one A-cycle per iteration; "full" (two) took as many iterations,
    "diag" twice as many (benchmarks/measured/iterative_solver). rtol 1e-8 relative to the
    Newton residual keeps the Newton iterations those of an exact solve down to snes_rtol 1e-10.

    Args:
        rtol: the outer KSP's relative tolerance.
        schur_fact_type: PCFIELDSPLIT's Schur factorisation ("diag", "lower", "upper", "full").
        pressure_pc: the Schur complement's preconditioner on selfp: "ilu" (ILU(0) per rank),
            "gamg" or "jacobi".
        max_it: the outer KSP's iteration limit (SNES reports a linear-solve failure beyond).

    Returns:
        The options to add to petsc_options (names without the prefix).

    Raises:
        InputError: an unknown Schur factorisation or pressure preconditioner, or rtol outside (0, 1).
    """
    if schur_fact_type not in SCHUR_FACTORISATIONS:
        raise InputError(f"schur_fact_type must be one of {SCHUR_FACTORISATIONS}, got {schur_fact_type!r}")
    if pressure_pc not in PRESSURE_PRECONDITIONERS:
        raise InputError(f"pressure_pc must be one of {PRESSURE_PRECONDITIONERS}, got {pressure_pc!r}")
    if not 0.0 < rtol < 1.0:
        raise InputError(f"the linear solver's relative tolerance must lie in (0, 1), got {rtol}")
    options = {
        "ksp_type": "fgmres", "ksp_gmres_restart": 200, "ksp_rtol": rtol, "ksp_atol": 1.0e-50,
        "ksp_max_it": max_it,
        "pc_type": "fieldsplit", "pc_fieldsplit_type": "schur",
        "pc_fieldsplit_schur_fact_type": schur_fact_type,
        "pc_fieldsplit_schur_precondition": "selfp",
        "fieldsplit_u_ksp_type": "preonly", "fieldsplit_u_pc_type": "gamg",
        "fieldsplit_u_pc_gamg_type": "agg", "fieldsplit_u_pc_gamg_threshold": 0.01,
        "fieldsplit_u_pc_gamg_coarse_eq_limit": 1000,
        "fieldsplit_u_mg_levels_ksp_type": "richardson", "fieldsplit_u_mg_levels_pc_type": "sor",
        "fieldsplit_u_mg_levels_ksp_max_it": 2,
        "fieldsplit_p_ksp_type": "preonly",
        # PETSc's ILU is sequential: per rank under block Jacobi (the same on one rank)
        "fieldsplit_p_pc_type": "bjacobi" if pressure_pc == "ilu" else pressure_pc,
    }
    if pressure_pc == "gamg":
        options.update({"fieldsplit_p_pc_gamg_type": "agg", "fieldsplit_p_mg_levels_ksp_type": "richardson",
                        "fieldsplit_p_mg_levels_pc_type": "sor", "fieldsplit_p_mg_levels_ksp_max_it": 2})
    return options


def linear_solver_options(name: str) -> dict:
    """The petsc_options of a named linear solver.

    Args:
        name: "lu" (MUMPS, the default: no options) or "fieldsplit" (block_preconditioner_options).

    Returns:
        The options to add to petsc_options.

    Raises:
        InputError: an unknown name.
    """
    if name not in LINEAR_SOLVERS:
        raise InputError(f"linear_solver must be one of {LINEAR_SOLVERS}, got {name!r}")
    return {} if name == "lu" else block_preconditioner_options()


def _orthonormal_columns(columns: np.ndarray, comm) -> np.ndarray:
    """Modified Gram–Schmidt on the rows this rank owns of distributed column vectors."""
    q = columns.copy()
    for j in range(q.shape[1]):
        for i in range(j):
            q[:, j] -= global_sum(comm, q[:, i] * q[:, j]) * q[:, i]
        q[:, j] /= np.sqrt(global_sum(comm, q[:, j] ** 2))
    return q


class MixedSplits:
    """The PCFIELDSPLIT index sets of a displacement-pressure space and the rigid-body modes.

    The index sets hold the global PETSc indices of the owned dofs of W.sub(0) ("u") and
    W.sub(1) ("p"), the displacement ones node by node (x, y, z), with block size 3. The six
    rigid-body modes of the displacement (three translations, three rotations about the
    centroid of the owned nodes, orthonormalised) are composed on the "u" index set as
    "nearnullspace": PCFIELDSPLIT gives them to the block it extracts, where GAMG uses them
    for its aggregates' prolongation.

    Args:
        W: the mixed space [vector u, scalar p] (e.g. BiphasicProblem.W).
        names: the splits' names (their option prefixes fieldsplit_<name>_).
    """

    def __init__(self, W: fem.FunctionSpace, names: tuple[str, str] = ("u", "p")):
        self.names = names
        comm = W.mesh.comm
        w_map, w_bs = W.dofmap.index_map, W.dofmap.index_map_bs
        w_owned = w_map.size_local * w_bs
        self.index_sets = []
        for i, name in enumerate(names):
            sub, dofs = W.sub(i).collapse()
            owned = sub.dofmap.index_map.size_local * sub.dofmap.index_map_bs
            dofs = dofs[0] if isinstance(dofs, list) and len(dofs) == 1 else dofs  # dolfinx 0.11: [map]
            local = np.asarray(dofs, dtype=np.int64)[:owned]
            if np.any(local >= w_owned):
                raise RuntimeError(f"an owned dof of the {name} split is not owned in the mixed space")
            nodes, components = np.divmod(local, w_bs)
            nodes = w_map.local_to_global(np.ascontiguousarray(nodes, dtype=np.int32))
            global_dofs = (nodes * w_bs + components).astype(PETSc.IntType)
            index_set = PETSc.IS().createGeneral(global_dofs, comm=comm)
            index_set.setBlockSize(sub.dofmap.index_map_bs)
            self.index_sets.append(index_set)
            if i == 0:
                self.displacement_space = sub
        total = comm.allreduce(sum(s.getLocalSize() for s in self.index_sets))
        if total != w_map.size_global * w_bs:
            raise RuntimeError(f"the splits hold {total} dofs, the mixed space {w_map.size_global * w_bs}")
        self.near_null_space = self._rigid_body_modes(self.displacement_space)
        self.index_sets[0].compose("nearnullspace", self.near_null_space)

    @staticmethod
    def _rigid_body_modes(V) -> PETSc.NullSpace:
        comm = V.mesh.comm
        bs = V.dofmap.index_map_bs
        if bs != 3:
            raise InputError(f"rigid-body modes need a 3-component displacement, got block size {bs}")
        n = V.dofmap.index_map.size_local
        x = V.tabulate_dof_coordinates()[:n]
        centre = np.array([global_sum(comm, x[:, k]) for k in range(3)]) / comm.allreduce(n)
        x = x - centre
        modes = np.zeros((n, 3, 6))
        for k in range(3):
            modes[:, k, k] = 1.0  # translations
        modes[:, 0, 3], modes[:, 1, 3] = -x[:, 1], x[:, 0]  # rotation about z
        modes[:, 1, 4], modes[:, 2, 4] = -x[:, 2], x[:, 1]  # about x
        modes[:, 2, 5], modes[:, 0, 5] = -x[:, 0], x[:, 2]  # about y
        columns = _orthonormal_columns(modes.reshape(3 * n, 6), comm)
        vectors = []
        for j in range(6):
            v = PETSc.Vec().createMPI((3 * n, PETSc.DETERMINE), bsize=3, comm=comm)
            v.setArray(columns[:, j].copy())
            vectors.append(v)
        return PETSc.NullSpace().create(vectors=vectors, comm=comm)

    def attach(self, pc: PETSc.PC) -> None:
        """Give a PCFIELDSPLIT its splits (before its first set-up).

        Args:
            pc: the preconditioner, of type fieldsplit.
        """
        pc.setFieldSplitIS(*zip(self.names, self.index_sets))
