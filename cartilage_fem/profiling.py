"""PETSc log stages around the phases of a run, so that PETSc's `-log_view` says where time goes.

With `-log_view` (e.g. `PETSC_OPTIONS="-log_view :profile.txt"` in the environment of a demo)
PETSc prints its events (assembly, factorisation, solves, ...) per stage: free swelling, Newton
(residual and Jacobian assembly, the linear solves), the damage update (with the non-local average
as a stage of its own), the commit of internal variables and what is recorded after each step
(history, output, checkpoints). Without it the stages cost a push and a pop.
"""

from contextlib import contextmanager

from petsc4py import PETSc

_stages: dict[str, PETSc.Log.Stage] = {}


@contextmanager
def stage(name: str):
    """Run the body as the PETSc log stage `name` (created on first use; stages may nest)."""
    if name not in _stages:
        _stages[name] = PETSc.Log.Stage(name)
    _stages[name].push()
    try:
        yield
    finally:
        _stages[name].pop()
