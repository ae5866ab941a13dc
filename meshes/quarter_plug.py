"""Write the quarter-plug mesh of the indentation study to .msh files and print their statistics.

A quarter (x, y >= 0) of a cartilage plug, radius 2.75 mm, thickness 1 mm, refined under the
spherical indenter (cartilage_fem.geometry.plug). Each file is read back with
cartilage_fem.geometry.read_gmsh (which checks its cells and tags) and its cell count and element
sizes under the indenter are printed.

    python meshes/quarter_plug.py --level 10k --out meshes/quarter_plug_10k.msh
    python meshes/quarter_plug.py --all --cell-type hexahedron --out /tmp/plug_{level}_hex.msh
    python meshes/quarter_plug.py --fine-size 0.05 --coarse-size 0.3 --out /tmp/plug.msh
    python meshes/quarter_plug.py --layered l3 --out /tmp/plug_layered_l3.msh

Without --out the files go beside this script, as quarter_plug_<level>[_hex].msh (layered:
quarter_plug_layered_<level>.msh). --layered writes the structured, layered hexahedral plug of
cartilage_fem.geometry.layered_plug instead (its levels l1-l3; the sizes of the graded plug do
not apply to it, --radius and --thickness do).
"""

import argparse
import json
import sys
import time
from pathlib import Path

import cartilage_fem  # noqa: F401, I001  (before dolfinx: loads the wheel's libraries)
from mpi4py import MPI

from cartilage_fem.errors import InputError
from cartilage_fem.geometry import read_gmsh
from cartilage_fem.geometry import layered_plug
from cartilage_fem.geometry.plug import (CELL_TYPES, LEVELS, PLUG_RADIUS, PLUG_THICKNESS, REFINE_DEPTH,
                                         REFINE_RADIUS, SIZE_GRADIENT, plug_statistics,
                                         write_quarter_plug)
from cartilage_fem.materials.damage import DamageParameters


def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    which = parser.add_mutually_exclusive_group()
    which.add_argument("--level", choices=sorted(LEVELS), default=None,
                       help="named refinement level (default: coarse, unless sizes are given)")
    which.add_argument("--all", action="store_true", help="write every level")
    which.add_argument("--layered", choices=sorted(layered_plug.LEVELS), default=None,
                       help="write the layered hexahedral plug of this level instead")
    parser.add_argument("--out", default=None,
                        help="output .msh path; '{level}' in it is replaced by the level name "
                             "(required with --all and --out)")
    parser.add_argument("--cell-type", choices=CELL_TYPES, default="tetrahedron")
    parser.add_argument("--fine-size", type=float, default=None,
                        help="mean edge length under the indenter, mm (overrides the level's)")
    parser.add_argument("--coarse-size", type=float, default=None,
                        help="mean edge length far from the indenter, mm (overrides the level's)")
    parser.add_argument("--radius", type=float, default=PLUG_RADIUS)
    parser.add_argument("--thickness", type=float, default=PLUG_THICKNESS)
    parser.add_argument("--refine-radius", type=float, default=REFINE_RADIUS)
    parser.add_argument("--refine-depth", type=float, default=REFINE_DEPTH)
    parser.add_argument("--size-gradient", type=float, default=SIZE_GRADIENT)
    parser.add_argument("--json", action="store_true", help="print the statistics as JSON lines")
    args = parser.parse_args(argv)
    if args.all and args.out and "{level}" not in args.out:
        parser.error("with --all, --out must contain '{level}'")
    if args.layered and (args.fine_size, args.coarse_size) != (None, None):
        parser.error("--fine-size and --coarse-size do not apply to --layered")
    if args.level is None and not args.all and None in (args.fine_size, args.coarse_size):
        args.level = "coarse"  # a size not given is the coarse level's
    return args


def default_path(level, cell_type):
    suffix = "_hex" if cell_type == "hexahedron" else ""
    return Path(__file__).resolve().parent / f"quarter_plug_{level or 'custom'}{suffix}.msh"


def write_layered(args, comm):
    """--layered: write, read back and describe the layered plug; the exit status."""
    level = args.layered
    path = Path(args.out.replace("{level}", level)) if args.out else \
        Path(__file__).resolve().parent / f"quarter_plug_layered_{level}.msh"
    start = time.perf_counter()
    try:
        p = layered_plug.layered_plug_parameters(level, radius=args.radius, thickness=args.thickness)
        layered_plug.write_layered_plug(path, level, comm=comm, radius=p.radius, thickness=p.thickness)
    except InputError as error:
        if comm.rank == 0:
            print(f"error: {error}", file=sys.stderr)
        return 2
    written = time.perf_counter() - start
    stats = layered_plug.layered_plug_statistics(read_gmsh(path, comm), p.fine_radius, p.fine_depth)
    counts = layered_plug.layered_plug_counts(p)
    if comm.rank == 0:
        if args.json:
            print(json.dumps({"level": level, "layered": True, "path": str(path),
                              "seconds": round(written, 3), **stats.as_dict(), **counts.as_dict()}))
        else:
            print(f"{path} (layered level {level}, {written:.2f} s): "
                  f"{stats.summary(DamageParameters().length)}; "
                  f"{counts.taylor_hood_dofs} Q2-Q1 DOFs")
    return 0


def main(argv=None):
    args = parse_args(argv)
    comm = MPI.COMM_WORLD
    if args.layered:
        return write_layered(args, comm)
    levels = list(LEVELS) if args.all else [args.level]
    options = dict(radius=args.radius, thickness=args.thickness, cell_type=args.cell_type,
                   refine_radius=args.refine_radius, refine_depth=args.refine_depth,
                   fine_size=args.fine_size, coarse_size=args.coarse_size,
                   size_gradient=args.size_gradient)
    for level in levels:
        if args.out:
            path = Path(args.out.replace("{level}", level or "custom"))
        else:
            path = default_path(level, args.cell_type)
        start = time.perf_counter()
        try:
            write_quarter_plug(path, level, comm=comm, **options)
        except InputError as error:
            if comm.rank == 0:
                print(f"error: {error}", file=sys.stderr)
            return 2
        written = time.perf_counter() - start
        domain = read_gmsh(path, comm)
        stats = plug_statistics(domain, args.refine_radius, args.refine_depth)
        if comm.rank == 0:
            if args.json:
                print(json.dumps({"level": level, "path": str(path), "seconds": round(written, 3),
                                  **stats.as_dict()}))
            else:
                summary = stats.summary(DamageParameters().length)
                print(f"{path} (level {level or 'custom'}, {written:.2f} s): {summary}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
