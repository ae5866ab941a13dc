"""The fieldsplit (Schur complement, GAMG) solver against MUMPS on the indentation study's Newton systems.

Two kinds of Newton solve, each case (level x solver) in a process of its own (its peak RSS):

* swell: the first load step of free swelling (fixed charges at 25 %, one backward-Euler step of
  1e7 s, the top in the bath) from the stress-free mesh, to convergence;
* indent: --steps indentation steps of dt = ramp time / min_steps (5 mm/min) from the
  free-swollen state (swollen once per level with MUMPS and kept in --cache).

Per Newton iteration: wall time, of which Jacobian assembly and the linear solve (PCSetUp +
KSPSolve: MUMPS' factorisation and solve, or fieldsplit's set-up and FGMRES iterations, with
GAMG's set-up of the blocks, also shown alone), and KSP iterations. Times on one rank are the
process's.

    .venv/bin/python benchmarks/iterative_solver.py --levels coarse 5k 10k l1 --mode swell
    .venv/bin/python benchmarks/iterative_solver.py --levels coarse 5k --mode indent --steps 3
"""

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
import numpy as np
from mpi4py import MPI
from petsc4py import PETSc

from cartilage_fem.studies.indentation import IndentationStudy, build, swell

# PCSetUp: the outer set-up (MUMPS: the factorisation; fieldsplit: the blocks and selfp);
# KSPSolve: the iterations, with GAMG's set-up of the blocks (PCSetUp_GAMG+) inside
EVENTS = {"jacobian": "SNESJacobianEval", "pc_setup": "PCSetUp", "ksp_solve": "KSPSolve",
          "gamg_setup": "PCSetUp_GAMG+"}


def _event_times() -> dict:
    return {key: PETSc.Log.Event(name).getPerfInfo().get("time", 0.0) for key, name in EVENTS.items()}


class NewtonLog:
    """Wall time and KSP iterations of every Newton iteration (a SNES monitor)."""

    def __init__(self, snes):
        self.snes, self.ksp_iterations, self.stamps = snes, [], []
        snes.setMonitor(self)

    def __call__(self, snes, it, norm):
        if it > 0:
            self.ksp_iterations.append(snes.getKSP().getIterationNumber())
        self.stamps.append(time.perf_counter())


def run_case(level: str, solver: str, mode: str, steps: int, cache: Path) -> dict:
    comm = MPI.COMM_WORLD
    PETSc.Log.begin()
    cell_type = "hexahedron" if level.startswith("l") else "tetrahedron"
    study = IndentationStudy(level=level, cell_type=cell_type, linear_solver=solver, factorisation_lag=1)  # plain LU
    start = time.perf_counter()
    setup = build(study, comm)
    problem = setup.problem
    dofs = problem.W.dofmap.index_map.size_global * problem.W.dofmap.index_map_bs
    set_up_s = time.perf_counter() - start
    log = NewtonLog(problem.newton.snes)
    results = []
    before = _event_times()
    t0 = time.perf_counter()
    if mode == "swell":
        problem.use_conditions(setup.swelling_conditions)
        problem.solid.set_osmotic_loading(0.25)
        problem.set_time(0.0, 1.0e7)
        results.append(problem.solve())
    else:
        swelling = swell(study, setup, cache)
        problem.contacts[0].set_origin(np.array([0.0, 0.0, swelling["touch_z_mm"]]))
        problem.contacts[0].engage(True)
        log.ksp_iterations.clear()
        log.stamps.clear()
        before = _event_times()
        t0 = time.perf_counter()
        dt = study.ramp_time / study.min_steps
        for step in range(1, steps + 1):
            problem.set_time(step * dt, dt)
            result = problem.solve()
            results.append(result)
            if not result.converged:
                break
            problem.commit()
    wall = time.perf_counter() - t0
    after = _event_times()
    newton = sum(r.iterations for r in results)
    per_newton = {k: (after[k] - before[k]) / max(newton, 1) for k in EVENTS}
    return {
        "level": level, "solver": solver, "mode": mode, "dofs": dofs, "set_up_s": set_up_s,
        "newton_iterations": [r.iterations for r in results], "converged": all(r.converged for r in results),
        "reasons": [r.reason for r in results], "final_residual": [float(r.residuals[-1]) for r in results],
        "ksp_iterations": log.ksp_iterations, "wall_per_newton_s": wall / max(newton, 1),
        **{f"{k}_per_newton_s": v for k, v in per_newton.items()},
        "peak_rss_gb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6,
        "u_norm": float(problem.w.x.petsc_vec.norm()), "ranks": comm.size,
    }


def table(rows: list[dict]) -> str:
    lines = ["| level | DOFs | solver | options | mode | Newton its (per solve) | converged | KSP its per Newton "
             "(min/mean/max) | s per Newton (wall) | Jacobian s | linear solve s | of which GAMG set-up s "
             "| peak RSS GB |",
             "| --- | ---: | --- | --- | --- | --- | --- | --- | ---: | ---: | ---: | ---: | ---: |"]
    for r in rows:
        ksp = r["ksp_iterations"]
        its = f"{min(ksp)}/{np.mean(ksp):.1f}/{max(ksp)}" if ksp else "-"
        linear = r["pc_setup_per_newton_s"] + r["ksp_solve_per_newton_s"]
        lines.append(f"| {r['level']} | {r['dofs']} | {r['solver']} | {r.get('options', '')} | {r['mode']} | "
                     f"{' '.join(map(str, r['newton_iterations']))} | {r['converged']} | {its} | "
                     f"{r['wall_per_newton_s']:.2f} | {r['jacobian_per_newton_s']:.2f} | {linear:.2f} | "
                     f"{r.get('gamg_setup_per_newton_s', 0.0):.2f} | {r['peak_rss_gb']:.2f} |")
    return "\n".join(lines)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--levels", nargs="+", default=["coarse", "5k"])
    parser.add_argument("--solvers", nargs="+", default=["lu", "fieldsplit"])
    parser.add_argument("--mode", choices=["swell", "indent"], default="swell")
    parser.add_argument("--steps", type=int, default=3, help="indentation steps (--mode indent)")
    parser.add_argument("--cache", type=Path, default=Path("results/swollen_cache"),
                        help="the free-swollen states (--mode indent)")
    parser.add_argument("--options", default="",
                        help="PETSc options of every case (PETSC_OPTIONS), e.g. "
                             "--options='-cartilage_ksp_rtol 1e-6'; they win over the solver's")
    parser.add_argument("--json", type=Path, help="append every case's record here (one JSON a line)")
    parser.add_argument("--case", nargs=2, metavar=("LEVEL", "SOLVER"), help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.case:  # one case, in this process
        print("RESULT " + json.dumps(run_case(*args.case, args.mode, args.steps, args.cache)), flush=True)
        return
    rows = []
    for level in args.levels:
        for solver in args.solvers:
            command = [sys.executable, __file__, "--case", level, solver, "--mode", args.mode,
                       "--steps", str(args.steps), "--cache", str(args.cache)]
            env = {**os.environ, "PETSC_OPTIONS": f"{os.environ.get('PETSC_OPTIONS', '')} {args.options}"}
            done = subprocess.run(command, capture_output=True, text=True, env=env)
            lines = [line for line in done.stdout.splitlines() if line.startswith("RESULT ")]
            if not lines:
                print(f"{level} {solver}: failed (exit {done.returncode})\n{done.stderr[-2000:]}", file=sys.stderr)
                continue
            rows.append({**json.loads(lines[-1][7:]), "options": args.options})
            print(json.dumps(rows[-1]), flush=True)
            if args.json:
                with args.json.open("a") as f:
                    f.write(json.dumps(rows[-1]) + "\n")
    print(table(rows))


if __name__ == "__main__":
    main()
