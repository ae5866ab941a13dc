"""What the VTKHDF series costs beside the XDMF: the wall time of each writer's writes and the
files' sizes, over one indentation run.

    .venv/bin/python benchmarks/vtkhdf_output.py --level coarse --depth 0.02 --out /tmp/vtkhdf
    .venv/bin/mpiexec -n 2 .venv/bin/python benchmarks/vtkhdf_output.py --level coarse --depth 0.02 --out /tmp/vtkhdf2
"""

import argparse
import time
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
from mpi4py import MPI

from cartilage_fem import io
from cartilage_fem.studies.indentation import IndentationStudy, run_study


def timed(cls, totals, key):
    write = cls.write

    def wrapper(self, t):
        start = time.perf_counter()
        write(self, t)
        totals[key] = totals.get(key, 0.0) + time.perf_counter() - start
        totals[f"{key} writes"] = totals.get(f"{key} writes", 0) + 1

    cls.write = wrapper


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", default="coarse")
    parser.add_argument("--depth", type=float, default=0.02, help="indentation depth (mm)")
    parser.add_argument("--out", type=Path, required=True)
    args = parser.parse_args()
    comm = MPI.COMM_WORLD
    totals = {}
    timed(io.XDMFSeries, totals, "xdmf")
    timed(io.VTKHDFSeries, totals, "vtkhdf")
    start = time.perf_counter()
    run_study(IndentationStudy(rate=120.0, level=args.level, indentation_depth=args.depth), args.out, comm)
    wall = time.perf_counter() - start
    if comm.rank == 0:
        sizes = {name: (args.out / name).stat().st_size / 1e6 for name in ("solution.h5", "solution.vtkhdf")}
        print(f"{comm.size} rank(s), level {args.level}, to {args.depth} mm: run {wall:.1f} s; "
              f"XDMF {totals['xdmf writes']} writes {totals['xdmf']:.2f} s ({sizes['solution.h5']:.1f} MB); "
              f"VTKHDF {totals['vtkhdf writes']} writes {totals['vtkhdf']:.2f} s ({sizes['solution.vtkhdf']:.1f} MB)")


if __name__ == "__main__":
    main()
