"""The phases of a run: wall and CPU time per phase, and PETSc log stages so that `-log_view`
says where time goes inside them. The CPU time (of this process, its threads included) is the
measure to compare on a machine that other jobs share, where wall times vary with their load.

Phases: free swelling, Newton (every Newton solve, the swelling's too, with the Jacobian and
residual assemblies as phases of their own, the rest being the linear solves), the damage update (with the non-local average), the commit of
internal variables and what is recorded after each step (history, output, checkpoints). With
`-log_view` (e.g. `PETSC_OPTIONS="-log_view :profile.txt"` in the environment of a demo) PETSc
prints its events (assembly, factorisation, solves, ...) per stage. Without it a phase costs a
push, a pop and four clock readings.
"""

import resource
import time
from collections import defaultdict
from contextlib import contextmanager

from mpi4py import MPI
from petsc4py import PETSc

_stages: dict[str, PETSc.Log.Stage] = {}
_seconds: dict[str, float] = defaultdict(float)
_cpu_seconds: dict[str, float] = defaultdict(float)


@contextmanager
def stage(name: str):
    """Run the body as the phase and PETSc log stage `name` (created on first use; phases may
    nest, and a phase's time includes those nested in it)."""
    if name not in _stages:
        _stages[name] = PETSc.Log.Stage(name)
    start, cpu_start = time.perf_counter(), time.process_time()
    _stages[name].push()
    try:
        yield
    finally:
        _stages[name].pop()
        _seconds[name] += time.perf_counter() - start
        _cpu_seconds[name] += time.process_time() - cpu_start


def phase_seconds(cpu: bool = False) -> dict[str, float]:
    """The wall (or, with cpu, this process's CPU) time spent in each phase so far (s), by name."""
    return dict(_cpu_seconds if cpu else _seconds)


def peak_memory_mb(comm) -> float:
    """The largest peak resident memory of the ranks' processes so far (MB; collective)."""
    return comm.allreduce(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0, op=MPI.MAX)
