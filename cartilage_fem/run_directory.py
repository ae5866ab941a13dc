"""A run's output directory: checked writable before any work, and held by one run at a time.

Two runs writing into one directory would interleave their histories and overwrite each other's
checkpoints, so a run holds a lock file there (`run.lock`: the holder's host, process id and its
start time) while it writes. The lock is released when the run ends, by an error too. A run
killed outright (SIGKILL, a node lost) leaves the file behind: it is stale, and taken over, when
its process is gone from this host (or the process id now belongs to a later process). A lock
held from another host cannot be checked from here: it is refused, and the message says how to
clear it.

Rank 0 does the file work; every rank gets the same answer (collective calls).
"""

import contextlib
import datetime
import json
import logging
import os
import socket
import sys
import tempfile
from pathlib import Path

from mpi4py import MPI

from cartilage_fem.errors import InputError

logger = logging.getLogger(__name__)

LOCK_NAME = "run.lock"


def _on_rank_0(comm: MPI.Comm, check) -> None:
    """Run check() on rank 0 and raise its InputError on every rank."""
    problem = None
    if comm.rank == 0:
        try:
            check()
        except InputError as error:
            problem = str(error)
    problem = comm.bcast(problem)
    if problem is not None:
        raise InputError(problem)


def check_writable_directory(directory: str | Path, comm: MPI.Comm = MPI.COMM_WORLD,
                             what: str = "output directory") -> None:
    """Create directory if needed and write (and remove) a probe file in it (collective).

    Raises:
        InputError: on every rank, naming the directory and the system's reason.
    """
    directory = Path(directory)

    def check():
        try:
            directory.mkdir(parents=True, exist_ok=True)
            with tempfile.NamedTemporaryFile(dir=directory, prefix=".write-probe-"):
                pass
        except (OSError, ValueError) as error:  # ValueError: a NUL byte in the path
            raise InputError(f"{what} {directory!s}: cannot write there ({getattr(error, 'strerror', None) or error})"
                             ) from None

    _on_rank_0(comm, check)


def check_readable_file(path: str | Path, comm: MPI.Comm = MPI.COMM_WORLD, what: str = "file") -> None:
    """Open path and read its first byte (collective).

    Raises:
        InputError: on every rank, naming the file and the system's reason.
    """
    path = Path(path)

    def check():
        try:
            with path.open("rb") as file:
                file.read(1)
        except (OSError, ValueError) as error:
            raise InputError(f"{what} {path!s}: cannot read it ({getattr(error, 'strerror', None) or error})") from None

    _on_rank_0(comm, check)


def _process_start(pid: int) -> str | None:
    """The start time of process pid in clock ticks since boot (Linux), or None if unknown."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return None
    return stat.rpartition(")")[2].split()[19]  # field 22 of proc(5), counted after the name


def _holder_is_gone(holder: dict) -> bool:
    """A lock's process is known to have ended: same host, and its pid is gone or reused."""
    if holder.get("host") != socket.gethostname():
        return False
    pid = holder.get("pid")
    if not isinstance(pid, int):
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except PermissionError:
        pass  # alive, another user's
    start = _process_start(pid)
    return start is not None and holder.get("pid_start") not in (None, start)


def _age_seconds(path: Path) -> float:
    try:
        return datetime.datetime.now().timestamp() - path.stat().st_mtime
    except OSError:
        return float("inf")


class RunLock:
    """The lock file of one run in an output directory (a context manager; collective).

    Args:
        directory: the run's output directory (created if needed).
        comm: the run's communicator; rank 0 holds the file.

    Raises:
        InputError: on entering, on every rank, when another live run holds the directory.
    """

    def __init__(self, directory: str | Path, comm: MPI.Comm = MPI.COMM_WORLD):
        self.path = Path(directory) / LOCK_NAME
        self.comm = comm
        self._token = None

    def __enter__(self):
        _on_rank_0(self.comm, self._acquire)
        return self

    def __exit__(self, *exc):
        if self.comm.rank == 0 and self._token is not None:
            with contextlib.suppress(OSError, ValueError):
                if json.loads(self.path.read_text()).get("token") == self._token:
                    self.path.unlink()
            self._token = None
        return False

    def _acquire(self) -> None:
        self.path.parent.mkdir(parents=True, exist_ok=True)
        pid = os.getpid()
        token = f"{socket.gethostname()}:{pid}:{id(self)}"
        record = {"host": socket.gethostname(), "pid": pid, "pid_start": _process_start(pid), "token": token,
                  "started": datetime.datetime.now().isoformat(timespec="seconds"), "command": sys.argv}
        for _ in range(2):  # once more after removing a stale lock
            try:
                descriptor = os.open(self.path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
            except FileExistsError:
                holder = self._holder()
                if holder is None and _age_seconds(self.path) < 10.0:  # its holder is writing it
                    holder = {"pid": "?", "host": "?", "started": "just now"}
                if holder is not None and not _holder_is_gone(holder):
                    raise InputError(
                        f"{self.path.parent} is in use by another run (process {holder.get('pid')} on "
                        f"{holder.get('host')}, started {holder.get('started')}); wait for it, choose another "
                        f"output directory, or delete {self.path} if that run is gone") from None
                logger.warning("removing the stale lock %s of a run that is gone (%s)", self.path, holder)
                self.path.unlink(missing_ok=True)
                continue
            with os.fdopen(descriptor, "w") as file:
                json.dump(record, file)
            self._token = token
            return
        raise InputError(f"{self.path}: could not take the lock (another run took it first?)")

    def _holder(self) -> dict | None:
        """The lock file's record; None for an unreadable or empty one (a holder killed while
        writing it)."""
        try:
            holder = json.loads(self.path.read_text())
        except (OSError, ValueError):
            return None
        return holder if isinstance(holder, dict) else None
