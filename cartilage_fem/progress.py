"""Progress of a long run, on rank 0: a progress bar on a terminal, one log line per output time
otherwise (a batch job's log), and every step at DEBUG."""

import logging
import sys

logger = logging.getLogger(__name__)


class RunProgress:
    """Progress of a run from t_start to t_end (s).

    Args:
        label: what runs (e.g. "120 mm/min").
        t_start, t_end: the run's time span (s).
        comm: the communicator; only its rank 0 shows anything.
        interactive: show a bar (rich); default: when standard error is a terminal.
    """

    def __init__(self, label: str, t_start: float, t_end: float, comm, interactive: bool | None = None):
        self.interactive = comm.rank == 0 and (sys.stderr.isatty() if interactive is None else interactive)
        self._bar = None
        if self.interactive:
            from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn, TimeRemainingColumn

            self._bar = Progress(TextColumn("{task.description}"), BarColumn(), TimeElapsedColumn(),
                                 TimeRemainingColumn(), TextColumn("{task.fields[status]}"))
            self._task = self._bar.add_task(label, total=t_end, completed=t_start, status="")
            self._bar.start()

    def update(self, t: float, status: str, is_output_time: bool) -> None:
        """After an accepted step at time t (s): status is its one-line summary."""
        if self._bar is not None:
            self._bar.update(self._task, completed=t, status=status)
        logger.log(logging.INFO if is_output_time and not self.interactive else logging.DEBUG, status)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.stop()
            self._bar = None
