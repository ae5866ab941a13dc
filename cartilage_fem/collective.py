"""Errors under MPI: an exception on one rank ends every rank instead of leaving the others waiting.

An error raised on every rank (an input checked collectively, a Newton failure agreed by a
reduction) is an ordinary exception: each rank raises it and the caller handles it. An error
raised on some ranks only (a file rank 0 alone writes, a bug on one partition) leaves the other
ranks waiting in their next collective call forever: on a cluster, until the job's wall-time
limit. `collective_errors` tells the two apart: a rank that raises waits a few seconds on a
communicator of its own for the other ranks to raise too, and if they do not, it reports its
error and ends the whole job with MPI_Abort.
"""

import contextlib
import logging
import sys
import time
import traceback

from mpi4py import MPI

from cartilage_fem.errors import InputError

logger = logging.getLogger(__name__)

# How long a failed rank waits for the others to fail too before it aborts the job (s). The
# errors raised collectively reach every rank within the same collective call, milliseconds apart.
AGREEMENT_SECONDS = 10.0


def exit_status(error: BaseException) -> int:
    """The command's exit status for an error: 2 for bad input, 1 for anything else."""
    return 2 if isinstance(error, InputError) else 1


@contextlib.contextmanager
def collective_errors(comm: MPI.Comm = MPI.COMM_WORLD, seconds: float = AGREEMENT_SECONDS):
    """Any exception inside, on any rank, ends every rank.

    If every rank raises within `seconds` of each other, the exception propagates on each (the
    collective case: the caller handles it as in a serial run). If some rank does not, the ranks
    that raised print their error (one line for an InputError, else the traceback, tagged with
    the rank) and call MPI_Abort with exit_status(error), which ends every process of the job.
    On one rank nothing changes.

    Usage, in a script run with mpiexec::

        with collective_errors(MPI.COMM_WORLD):
            run_study(study, out, MPI.COMM_WORLD)

    Args:
        comm: the communicator whose ranks run the block (collective on entry).
        seconds: how long a rank that raised waits for the others.
    """
    if comm.size == 1:
        yield
        return
    agreement = comm.Dup()  # its own communicator: never matched with the block's collectives
    try:
        yield
    except Exception as error:
        if not _every_rank_arrives(agreement, seconds):
            _abort(comm, error)
        raise
    finally:
        with contextlib.suppress(MPI.Exception):
            agreement.Free()


def _every_rank_arrives(agreement: MPI.Comm, seconds: float) -> bool:
    request = agreement.Ibarrier()
    end = time.monotonic() + seconds
    while not request.Test():
        if time.monotonic() > end:
            return False
        time.sleep(0.01)
    return True


def _abort(comm: MPI.Comm, error: Exception) -> None:
    if isinstance(error, InputError):
        report = f"cartilage-fem: error: {error}\n"
    else:
        report = "".join(traceback.format_exception(error))
    sys.stderr.write(f"[rank {comm.rank}] {report}"
                     f"[rank {comm.rank}] the other ranks did not fail with it: ending the job (MPI_Abort)\n")
    sys.stderr.flush()
    comm.Abort(exit_status(error))
