"""Restart files: the state of a run after an accepted step, so that a stopped run can resume.

Each rank saves its local arrays (the mixed state and its previous value, the material's
internal variables: fibre dashpot state, damage history and damage; contact multipliers; the
drained set of a moving drainage boundary) to `rank<r>.npz`; rank 0 then writes `meta.json`
(time, next step size, counters). `meta.json` is removed before and written after the rank files
(each under a temporary name, then renamed), so a run killed while saving never leaves a
half-written checkpoint that looks complete (it then resumes from the start).

Resuming needs the same mesh on the same number of ranks (the arrays are in each rank's local
numbering); the number of ranks and the array sizes are checked. Quantities rebuilt
deterministically from the input (the swollen reference composition, the indenter's touch
height) are recomputed by the caller, not stored.
"""

import json
import os
from pathlib import Path

import numpy as np
from cartilage_fem.errors import InputError
from cartilage_fem.parallel import any_rank


def refuse_unresumable(directory: str | Path, comm, outputs=()) -> None:
    """Before any set-up, refuse a checkpoint in directory that exists but cannot be resumed here.

    Args:
        directory: the checkpoint's directory (nothing happens if it holds no meta.json).
        comm: the run's communicator (collective).
        outputs: the paths of the output files whose rows and frames the resumed run continues.

    Raises:
        InputError: on every rank, a checkpoint written on another number of ranks, or one whose
            output files are missing.
    """
    problem = None
    meta_file = Path(directory) / "meta.json"
    if comm.rank == 0 and meta_file.exists():
        ranks = json.loads(meta_file.read_text())["ranks"]
        missing = [str(path) for path in outputs if not Path(path).exists()]
        if ranks != comm.size:
            problem = (f"checkpoint {directory} was written on {ranks} rank(s); "
                       f"resume it on as many (this run has {comm.size})")
        elif missing:
            problem = (f"cannot resume from checkpoint {directory}: the outputs it continues are missing "
                       f"({', '.join(missing)}); remove the checkpoint to start the run again")
    problem = comm.bcast(problem)
    if problem:
        raise InputError(problem)


class Checkpoint:
    """The restart files of one run in a directory: save after an accepted step, load to resume.

    Args:
        directory: where the files go (created on the first save).
        problem: the BiphasicProblem whose state is saved and loaded.
        extra: named Functions saved and restored besides the problem's state (e.g. a
            back-computed composition, which the state does not hold).
    """

    def __init__(self, directory: str | Path, problem, extra: dict | None = None):
        self.directory = Path(directory)
        self.problem = problem
        self.extra = dict(extra or {})  # name -> Function saved and restored besides the state
        self._comm = problem.domain.mesh.comm

    def _arrays(self) -> dict:
        return {**self.problem.state(), **{f"extra_{name}": f.x.array for name, f in self.extra.items()}}

    @property
    def _rank_file(self) -> Path:
        return self.directory / f"rank{self._comm.rank}.npz"

    @property
    def _meta_file(self) -> Path:
        return self.directory / "meta.json"

    def exists(self) -> bool:
        """A complete checkpoint is there (collective)."""
        return self._comm.bcast(self._meta_file.exists() if self._comm.rank == 0 else None)

    def save(self, t: float, dt: float, **counters) -> None:
        """Write the problem's state at time t (s), the next step size dt and counters (collective).

        Args:
            t: the time of the accepted step (s).
            dt: the step size to continue with (s).
            **counters: JSON-writable numbers kept in meta.json (e.g. steps, newton_iterations).
        """
        if self._comm.rank == 0:
            self.directory.mkdir(parents=True, exist_ok=True)
            if self._meta_file.exists():
                self._meta_file.unlink()  # the rank files are about to change
        self._comm.barrier()
        partial = self._rank_file.with_suffix(".partial.npz")
        np.savez(partial, **self._arrays())
        os.replace(partial, self._rank_file)
        self._comm.barrier()
        if self._comm.rank == 0:
            meta = {"t": t, "dt": dt, "ranks": self._comm.size, **counters}
            partial = self._meta_file.with_suffix(".partial")
            partial.write_text(json.dumps(meta, indent=2))
            os.replace(partial, self._meta_file)
        self._comm.barrier()

    def load(self) -> dict:
        """Put the saved state into the problem; returns the saved time, step size and counters.

        Returns:
            The contents of meta.json, t (s), dt (s), ranks and the counters of save.

        Raises:
            InputError: a checkpoint written on another number of ranks, or arrays that do not
                fit this problem (another mesh, discretisation or material).
        """
        refuse_unresumable(self.directory, self._comm)
        meta = self._comm.bcast(json.loads(self._meta_file.read_text()) if self._comm.rank == 0 else None)
        with np.load(self._rank_file) as saved:
            arrays = {key: saved[key] for key in saved.files}
        extra_fits = all(arrays.get(f"extra_{name}", np.zeros(0)).shape == f.x.array.shape
                         for name, f in self.extra.items())
        if any_rank(self._comm, not (self.problem.state_fits(arrays) and extra_fits)):
            raise InputError(f"checkpoint {self.directory} does not fit this problem (another mesh, "
                             "discretisation or material?)")
        self.problem.load_state(arrays)
        for name, f in self.extra.items():
            f.x.array[:] = arrays[f"extra_{name}"]
        return meta
