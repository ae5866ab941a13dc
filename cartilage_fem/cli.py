"""The `cartilage-fem` command: run a study from its configuration file, report on its results,
write a mesh::

    cartilage-fem run study.toml                  (also under mpiexec -n N)
    cartilage-fem sweep sweep.toml                the rates times other keys over a grid
    cartilage-fem report results/indentation      table.md/.csv and the figures
    cartilage-fem mesh --level 10k --out plug.msh (or --layered l3, or --dome)
    mpiexec -n 4 cartilage-fem run study.toml --groups 2   the rates side by side, 2 ranks each
                                                  (also `sweep`; [parallel] groups; studies.groups)

A bad input (configuration key, value, file, an output directory that cannot be written, a
directory another run holds, a resume with other settings) prints one line naming it and exits
with status 2, before any mesh is built. A run that fails on the way (Newton at the smallest step,
NaN in the state, a full disk) prints one line and exits with status 1, keeping what it wrote and
its last checkpoint. Under MPI an error on one rank ends every rank (collective.collective_errors).
"""

import argparse
import logging
import sys
from pathlib import Path

from mpi4py import MPI

from cartilage_fem.collective import collective_errors, exit_status
from cartilage_fem.errors import ConvergenceError, InputError, OutputError
from cartilage_fem.geometry import read_gmsh, write_dome, write_layered_plug, write_quarter_plug
from cartilage_fem.io import write_json
from cartilage_fem.log import configure_logging
from cartilage_fem.run_directory import RunLock, check_readable_file, check_writable_directory
from cartilage_fem.studies.config import SINGLE_STUDIES, load_config, resolved, single_study_kind
from cartilage_fem.studies.groups import number_of_groups, run_config, run_sweep_in_groups
from cartilage_fem.studies.indentation import run_study
from cartilage_fem.studies.indentation_report import find_rate_dirs, markdown_table, write_report
from cartilage_fem.studies.sweep import load_sweep, run_sweep
from cartilage_fem.studies.unconfined_compression import UnconfinedCompressionStudy, run_unconfined_compression

logger = logging.getLogger(__name__)


def run(args) -> int:
    """Every rate of the configuration, one after the other; the resolved configuration first."""
    config = load_config(args.config)
    comm = MPI.COMM_WORLD
    configure_logging(config.log_level)
    groups = number_of_groups(args.groups, config)  # refused before anything is written
    check_paths(config, comm)
    with RunLock(config.directory, comm):
        if groups > 1:  # the rates side by side
            return run_config(config, groups, resume=config.resume or args.resume)
        domain = None if config.mesh is None else read_gmsh(config.mesh, comm)
        write_json(config.directory / "config.json", resolved(config), comm)
        run_studies(config, domain, comm, resume=args.resume)
    return 0


def check_paths(config, comm) -> None:
    """The mesh is readable and the output directories writable (InputError on every rank)."""
    if config.mesh is not None:
        check_readable_file(config.mesh, comm, "study.mesh")
    check_writable_directory(config.directory, comm, "output.directory")
    if config.swollen_cache is not None:
        check_writable_directory(config.swollen_cache, comm, "output.swollen_cache")


def run_studies(config, domain, comm, resume: bool) -> None:
    """Every study of a checked configuration, one after the other."""
    for study in config.studies:
        kind = single_study_kind(study)
        if kind is not None:  # one run, into the configuration's output directory
            SINGLE_STUDIES[kind][1](study, config.directory, comm)
            continue
        if isinstance(study, UnconfinedCompressionStudy):
            run_unconfined_compression(study, config.directory / f"rate_{study.rate:g}", comm)
        else:
            run_study(study, config.directory / study.run_name, comm, domain=domain, resume=config.resume or resume,
                      swollen_cache=config.swollen_cache, vtx=config.vtx)


def sweep(args) -> int:
    """Every case of the sweep (all checked first); status 1 if a run failed."""
    swept = load_sweep(args.config)
    comm = MPI.COMM_WORLD
    configure_logging(swept.cases[0].config.log_level)
    runs = sum(len(case.config.studies) for case in swept.cases)
    groups = number_of_groups(args.groups, swept.cases[0].config, runs=runs)
    for case in swept.cases:
        check_paths(case.config, comm)
    check_writable_directory(swept.directory, comm, "the sweep's output.directory")
    with RunLock(swept.directory, comm):
        if groups > 1:  # the runs side by side
            rows = run_sweep_in_groups(swept, groups, resume=args.resume)
        else:
            rows = run_sweep(swept, comm, resume=args.resume)
    if comm.rank == 0:
        print(swept.directory / "sweep.md")
    return 0 if all(row["complete"] for row in rows) else 1


def report(args) -> int:
    if not find_rate_dirs(args.results):
        raise InputError(f"{args.results}: no rate_<r> directories of a study")
    rows = write_report(args.results, figures=args.figures)
    print(markdown_table(rows), end="")
    return 0


def mesh(args) -> int:
    if args.layered and args.order != 1:
        raise InputError("--order 2 curves the graded plug and the dome; the layered plugs are straight-sided")
    if args.dome:
        path = write_dome(args.out, surface_radius=args.surface_radius, rim_angle=args.rim_angle, order=args.order)
    elif args.layered:
        path = write_layered_plug(args.out, args.layered)
    else:
        path = write_quarter_plug(args.out, args.level, cell_type=args.cell_type, order=args.order)
    print(path)
    return 0


def parser() -> argparse.ArgumentParser:
    main_parser = argparse.ArgumentParser(prog="cartilage-fem", description=__doc__.splitlines()[0])
    commands = main_parser.add_subparsers(dest="command", required=True)
    run_parser = commands.add_parser("run", help="run the study of a configuration file")
    run_parser.add_argument("config", type=Path, help="the study's TOML file")
    run_parser.add_argument("--resume", action="store_true", help="skip finished rates, continue a stopped one")
    run_parser.add_argument("--groups", type=int, help="run the rates side by side on this many groups of ranks")
    run_parser.set_defaults(action=run)
    sweep_parser = commands.add_parser("sweep", help="run the study's rates times other keys over a grid")
    sweep_parser.add_argument("config", type=Path, help="a study's TOML file with a [sweep] table")
    sweep_parser.add_argument("--resume", action="store_true", help="skip finished runs, continue stopped ones")
    sweep_parser.add_argument("--groups", type=int, help="run the cases' rates side by side on this many groups "
                                                         "of ranks")
    sweep_parser.set_defaults(action=sweep)
    report_parser = commands.add_parser("report", help="table and figures of a study's results")
    report_parser.add_argument("results", type=Path, help="the study's output directory (holds rate_<r>/)")
    report_parser.add_argument("--figures", action=argparse.BooleanOptionalAction, default=True)
    report_parser.set_defaults(action=report)
    mesh_parser = commands.add_parser("mesh", help="write a quarter-plug mesh to a .msh file")
    mesh_parser.add_argument("--level", default="coarse", help="graded tetrahedra: coarse, 5k, 10k, 20k")
    mesh_parser.add_argument("--cell-type", default="tetrahedron", choices=["tetrahedron", "hexahedron"])
    mesh_parser.add_argument("--order", type=int, default=1, choices=[1, 2],
                             help="the geometry of the graded plug or the dome: 1 straight-sided cells, 2 curved "
                                  "(nodes on the curved faces)")
    mesh_parser.add_argument("--layered", choices=["l1", "l2", "l3", "r1", "r2", "r3"],
                             help="layered hexahedra instead")
    mesh_parser.add_argument("--dome", action="store_true",
                             help="a dome-shaped cap on a rigid bone instead (geometry.dome; study.depth_from "
                                  "= 'mesh')")
    mesh_parser.add_argument("--surface-radius", type=float, default=6.0, help="the dome's surface radius, mm")
    mesh_parser.add_argument("--rim-angle", type=float, default=30.0, help="the dome's rim, degrees from the axis")
    mesh_parser.add_argument("--out", type=Path, required=True, help="the .msh file")
    mesh_parser.set_defaults(action=mesh)
    return main_parser


def main(argv=None) -> int:
    """The command line; returns the exit status: 2 for bad input, 1 for a run that failed on the
    way (each with one line on stderr, from rank 0). An error on some ranks only ends the job."""
    args = parser().parse_args(argv)
    comm = MPI.COMM_WORLD
    try:
        with collective_errors(comm):
            return args.action(args)
    except (InputError, ConvergenceError, OutputError) as error:
        if comm.rank == 0:
            print(f"cartilage-fem: error: {error}", file=sys.stderr)
        return exit_status(error)


if __name__ == "__main__":
    sys.exit(main())
