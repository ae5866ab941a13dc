"""Restart files: the state of a run after an accepted step, so that a stopped run can resume.

Each rank saves its local arrays (the mixed state and its previous value, the material's
internal variables: fibre dashpot state, damage history and damage; contact multipliers; the
drained set of a moving drainage boundary) to `rank<r>.<g>.npz`, where g counts the saves; rank 0
then writes `meta.json` (time, next step size, counters, and g). Every file is written under a
temporary name and renamed, and the rank files of save g - 1 are removed only after meta.json
names g. So at every moment meta.json names a complete set of rank files: a run killed at any
point, even with SIGKILL while saving, resumes from the last complete checkpoint.

Resuming needs the same mesh on the same number of ranks (the arrays are in each rank's local
numbering); the number of ranks and the array sizes are checked. Quantities rebuilt
deterministically from the input (the swollen reference composition, the indenter's touch
height) are recomputed by the caller, not stored.
"""

import json
import os
from pathlib import Path

import numpy as np
from cartilage_fem.errors import InputError, OutputError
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

    def _rank_file(self, generation: int | None) -> Path:
        if generation is None:  # written before checkpoints had generations
            return self.directory / f"rank{self._comm.rank}.npz"
        return self.directory / f"rank{self._comm.rank}.{generation}.npz"

    def _saved_generation(self) -> int | None:
        """The generation meta.json names (collective; None without a checkpoint)."""
        meta = json.loads(self._meta_file.read_text()) if self._comm.rank == 0 and self._meta_file.exists() else None
        return self._comm.bcast(None if meta is None else meta.get("generation", -1))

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

        Raises:
            OutputError: on every rank, when a file could not be written (a full disk); the
                last complete checkpoint stays loadable.
        """
        if self._comm.rank == 0:
            self.directory.mkdir(parents=True, exist_ok=True)
        previous = self._saved_generation()
        generation = 0 if previous is None else previous + 1
        rank_file = self._rank_file(generation)
        self._write_collectively(rank_file, lambda partial: np.savez(partial, **self._arrays()), previous)
        # every rank file of this generation is complete
        meta = {"t": t, "dt": dt, "ranks": self._comm.size, "generation": generation, **counters}
        self._write_collectively(self._meta_file if self._comm.rank == 0 else None,
                                 lambda partial: partial.write_text(json.dumps(meta, indent=2)), previous)
        # meta.json names this generation: the older files can go
        for old in self.directory.glob(f"rank{self._comm.rank}.*npz"):
            if old != rank_file:
                old.unlink(missing_ok=True)

    def _write_collectively(self, path: Path | None, write, previous: int | None) -> None:
        """write(partial) then rename it to path (None: this rank writes nothing); collective.

        Raises:
            OutputError: on every rank, if the write failed on any (naming the file and the
                system's reason); the partial file is removed and the last checkpoint stays.
        """
        failure = None
        if path is not None:
            partial = path.with_name(path.stem + ".partial" + path.suffix)
            try:
                write(partial)
                os.replace(partial, path)
            except OSError as error:
                partial.unlink(missing_ok=True)
                failure = f"{path}: {error.strerror or error}"
        failures = [f for f in self._comm.allgather(failure) if f is not None]
        if failures:
            kept = "none was complete before" if previous is None else f"the previous one (save {previous}) is intact"
            raise OutputError(f"could not write the checkpoint ({'; '.join(failures)}); {kept} and resumes the run")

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
        with np.load(self._rank_file(meta.get("generation"))) as saved:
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
