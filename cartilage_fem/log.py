"""Messages of long runs through the standard `logging` module.

Every module logs to a child of the "cartilage_fem" logger (`logging.getLogger(__name__)`): step
lines at DEBUG, progress and cut-backs at INFO, problems at WARNING. The library installs no
handler of its own; `configure_logging` gives the package one that prints on rank 0 only (under
MPI every rank runs the same code and would print the same line), or on every rank, prefixed.
"""

import logging
import sys

from mpi4py import MPI

LOGGER_NAME = "cartilage_fem"
LOG_LEVELS = ("DEBUG", "INFO", "WARNING", "ERROR")
logging.getLogger(LOGGER_NAME).addHandler(logging.NullHandler())


class RankFilter(logging.Filter):
    """Passes records on rank 0 of comm only (all_ranks=False), or on every rank.

    Args:
        comm: the communicator whose rank decides.
        all_ranks: pass records on every rank.
    """

    def __init__(self, comm: MPI.Comm = MPI.COMM_WORLD, all_ranks: bool = False):
        super().__init__()
        self.rank, self.all_ranks = comm.rank, all_ranks

    def filter(self, record: logging.LogRecord) -> bool:
        """Tag the record with its rank (record.rank, for the format); True to pass it."""
        record.rank = self.rank
        return self.all_ranks or self.rank == 0


def configure_logging(level: int | str = "INFO", *, comm: MPI.Comm = MPI.COMM_WORLD, all_ranks: bool = False,
                      stream=None) -> logging.Handler:
    """Print the package's messages of at least `level` (e.g. "DEBUG" for every time step).

    Args:
        level: a logging level or its name.
        comm: the communicator whose rank 0 prints.
        all_ranks: print on every rank, each line prefixed with its rank.
        stream: where to print (default: standard output, flushed per line).

    Returns:
        The handler installed (replacing one installed by an earlier call).
    """
    logger = logging.getLogger(LOGGER_NAME)
    for handler in [h for h in logger.handlers if getattr(h, "_cartilage_fem", False)]:
        logger.removeHandler(handler)
    handler = logging.StreamHandler(stream or sys.stdout)
    handler._cartilage_fem = True
    handler.addFilter(RankFilter(comm, all_ranks))
    handler.setFormatter(logging.Formatter("[rank %(rank)d] %(message)s" if all_ranks else "%(message)s"))
    logger.addHandler(handler)
    logger.setLevel(level.upper() if isinstance(level, str) else level)
    return handler
