"""The fixed-width tables and CSV files the benchmark scripts print and append to."""

import argparse
import csv
import subprocess
import sys
import tempfile
from pathlib import Path


class Table:
    """columns: CSV field -> (table heading, format string)."""

    def __init__(self, columns: dict):
        self.columns = columns

    def header(self) -> str:
        return "  ".join(f"{heading:>{len(fmt.format(0))}}" for heading, fmt in self.columns.values())

    def line(self, row: dict) -> str:
        return "  ".join(fmt.format(row[key]) for key, (_, fmt) in self.columns.items())

    def append_csv(self, path: Path, rows) -> None:
        new = not path.exists()
        with path.open("a", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(self.columns))
            if new:
                writer.writeheader()
            writer.writerows(rows)

    @staticmethod
    def read_csv(path: Path) -> list[dict]:
        """Rows as written by append_csv, with the numbers as numbers again."""
        def parse(text: str):
            for kind in (int, float):
                try:
                    return kind(text)
                except ValueError:
                    pass
            return text

        with path.open(newline="") as f:
            return [{key: parse(value) for key, value in row.items()} for row in csv.DictReader(f)]


def add_rank_sweep_arguments(parser: argparse.ArgumentParser) -> None:
    """--all, --ranks, --mpiexec: the script starts itself under mpiexec once per rank count."""
    parser.add_argument("--all", action="store_true", help="run on 1 and 2 ranks and print one table")
    parser.add_argument("--ranks", nargs="+", type=int, default=[1, 2], help="rank counts for --all")
    parser.add_argument("--mpiexec", default=str(Path(sys.executable).parent / "mpiexec"),
                        help="MPI launcher for --all (default: the one beside this Python)")


def run_sweep(table: Table, mpiexec: str, script: str, runs, before=None, after=None) -> list[dict]:
    """Run script under `mpiexec -n N` with extra arguments, for each (N, arguments) of runs, each
    appending its rows to one CSV (--csv); before(N) and after(rows so far) are called around each
    run. Returns all the rows."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "rows.csv"
        for n, arguments in runs:
            if before:
                before(n)
            subprocess.run([mpiexec, "-n", str(n), sys.executable, script, *arguments, "--csv", str(path)],
                           check=True)
            if after:
                after(table.read_csv(path))
        return table.read_csv(path)


def report_rank_sweep(table: Table, rows: list[dict], csv_path: Path | None) -> None:
    """After --all: append the rows of every rank count to csv_path (if given), print one table."""
    if csv_path:
        table.append_csv(csv_path, rows)
    print("\n-- all runs")
    print("\n".join([table.header(), *map(table.line, rows)]))
