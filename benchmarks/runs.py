"""What the benchmarks that compare variants of one indentation run share: the run's options and
a free-swelling done once, outside the timings, for every variant to start from."""

import dataclasses
from pathlib import Path

from cartilage_fem.studies.indentation import IndentationStudy, run_study
from performance_table import table


def add_study_arguments(parser) -> None:
    """--level, --rate (mm/min), --max-damage-increment and --quadrature-degree of the run."""
    parser.add_argument("--level", default="coarse")
    parser.add_argument("--rate", type=float, default=120.0, help="mm/min")
    parser.add_argument("--max-damage-increment", type=float, default=0.1)
    parser.add_argument("--quadrature-degree", type=int, default=4)


def swell_once(study: IndentationStudy, directory: Path, comm, cache: Path) -> None:
    """Put study's free-swollen state into cache (a run of a negligible depth into directory):
    every variant that differs from it in loading or step settings then starts from that state."""
    run_study(dataclasses.replace(study, indentation_depth=1e-3, min_steps=1), directory, comm, swollen_cache=cache)


def compare(base: IndentationStudy, variants: dict[str, dict], out: Path, comm) -> dict[str, list[dict]]:
    """Run base with each variant's settings (dataclasses.replace), all from one free swelling,
    printing the performance table (wall and CPU times) after each run.

    Args:
        base: the study the variants change.
        variants: label -> IndentationStudy fields to change.
        out: a directory for the runs (out/<label>), the swelling and its cache.
        comm: the communicator.

    Returns:
        label -> [the run's summary].
    """
    cache = out / "swollen"
    swell_once(base, out / "swell", comm, cache)
    runs = {}
    for label, changes in variants.items():
        runs[label] = [run_study(dataclasses.replace(base, **changes), out / label, comm, swollen_cache=cache)]
        if comm.rank == 0:
            print(table(runs), table(runs, cpu=True), sep="\n", flush=True)
    return runs
