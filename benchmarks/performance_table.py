"""One table of what indentation runs cost: mesh, DOFs, ranks, steps, Newton work, time per phase,
total time and peak memory per rank, one row per run (a rate of a study output directory).

    .venv/bin/python benchmarks/performance_table.py "10k, before=benchmarks/measured/indentation_10k" ...

A LABEL=DIR argument names a run directory (summary.json) or a study's (rate_<r>/summary.json).
Runs before the performance issue's work lack the phases, the Jacobian and factorisation
counts, the DOFs and the memory: "-".

The phases are the study's own (cartilage_fem.profiling, in summary.json since the performance
issue's work; older runs show "-"): swelling, Jacobian assembly, residual assembly, the linear
solves with the rest of Newton, the damage update, and recording (history, XDMF, checkpoints).
The swelling's Newton solves are in the Newton columns too (runs since the drainage work; before,
a run that swelled counted the swelling's assemblies but not its solves in them).
For a resumed run the phases and the memory are those of its last part, the total its whole
wall time. With --cpu the phases and the total are the process's CPU times (the slowest rank's),
which on a machine shared with other jobs vary less with their load than wall times do.
"""

import argparse
import json
import sys
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
from cartilage_fem.studies.indentation_report import find_rate_dirs

# column -> (heading, width)
COLUMNS = {"run": ("run", 30), "rate": ("mm/min", 6), "level": ("mesh", 6), "dofs": ("DOFs", 7),
           "ranks": ("ranks", 5), "steps": ("steps", 5), "newton": ("Newton its", 10),
           "solves": ("Newton solves", 13), "per_step": ("its/accepted step", 8), "jacobians": ("Jacobians", 9),
           "factorisations": ("LU", 4), "rejected": ("rejected %", 10),
           "swelling": ("swelling s", 10), "jacobian": ("Jacobian s", 10), "residual": ("residual s", 10),
           "solve": ("solves+rest s", 13), "damage": ("damage s", 8), "record": ("record s", 8),
           "total": ("total s", 7), "memory": ("peak MB/rank", 12), "force": ("force N", 7),
           "collagen": ("max D_c", 7), "matrix": ("max D_m", 7)}
PHASES = {"swelling": "free swelling", "jacobian": "Jacobian assembly", "residual": "residual assembly",
          "damage": "step check (damage update)", "record": "record (history, output, checkpoint)"}


def row(label: str, summary: dict, cpu: bool = False) -> dict:
    study = summary["study"]
    accepted = summary["total_newton_iterations"]  # of the accepted steps
    rejected = summary.get("rejected_newton_iterations")
    newton = accepted + (rejected or 0)
    phases = summary.get("phase_cpu_seconds" if cpu else "phase_seconds")
    values = {"run": label, "rate": f"{study['rate']:g}", "level": study.get("level", "?"),
              "dofs": summary.get("dofs"), "ranks": summary.get("ranks"), "steps": summary["steps"],
              "newton": newton, "solves": summary.get("newton_solves"),
              "per_step": f"{accepted / summary['steps']:.2f}",
              "jacobians": summary.get("jacobians"),
              # LU factorisations: one per Jacobian without a reused factorisation
              "factorisations": summary.get("factorisations") or summary.get("jacobians"),
              "rejected": None if rejected is None else f"{100 * rejected / newton:.1f}",
              "total": None if cpu and "cpu_time_s" not in summary else
              f"{summary['cpu_time_s' if cpu else 'wall_time_s']:.0f}",
              "memory": None if "peak_memory_mb" not in summary else f"{summary['peak_memory_mb']:.0f}",
              "force": f"{summary['force_N']:.4f}", "collagen": f"{summary['collagen_max_damage']:.4f}",
              "matrix": f"{summary['matrix_max_damage']:.4f}"}
    if phases:
        values.update({key: f"{phases.get(name, 0.0):.0f}" for key, name in PHASES.items()})
        newton_rest = phases.get("Newton", 0.0) - phases.get("Jacobian assembly", 0.0) - phases.get(
            "residual assembly", 0.0)
        values["solve"] = f"{newton_rest:.0f}"
    return values


def summaries(directory: Path) -> list[dict]:
    """The finished runs' summaries in a run directory or in a study's rate_<r> directories."""
    runs = [directory] if (directory / "summary.json").exists() else find_rate_dirs(directory)
    found = [json.loads((run / "summary.json").read_text()) for run in runs]
    return [summary for summary in found if "steps" in summary]  # not the stopped ones


def table(runs: dict[str, list[dict]], cpu: bool = False) -> str:
    lines = [" | ".join(heading for heading, _ in COLUMNS.values()), "|".join("---" for _ in COLUMNS)]
    for label, found in runs.items():
        for summary in found:
            values = row(label, summary, cpu)
            lines.append(" | ".join("-" if values.get(key) is None else str(values[key]) for key in COLUMNS))
    return "\n".join(f"| {line} |" for line in lines) + "\n"


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", metavar="LABEL=DIR",
                        help="a run directory (summary.json) or a study's (rate_<r>/summary.json), and its label")
    parser.add_argument("--cpu", action="store_true", help="CPU instead of wall times")
    args = parser.parse_args(argv)
    runs = {}
    for item in args.runs:
        label, sep, path = item.rpartition("=")
        found = summaries(Path(path)) if sep else []
        if not found:
            parser.error(f"{item!r}: expected LABEL=DIR with a finished run's summary.json in DIR or DIR/rate_<r>")
        runs[label] = found
    sys.stdout.write(table(runs, args.cpu))


if __name__ == "__main__":
    main()
