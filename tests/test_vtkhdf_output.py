"""The study's VTKHDF time series, read back through pyvista (VTK's vtkHDFReader), and the
README's pyvista lines on it.

Reference: the dolfinx Functions the series was given at each write (the values XDMFSeries
writes too), recorded during a short study: every output time is in the file with its time
value, and every point field (at the nodes, matched by coordinates) and cell field (per cell,
matched by its centre) equals them exactly (a copy of float64 values). pyvista runs in a
subprocess: VTK 9.7's XDMF reader has crashed the interpreter on this package's XDMF, and a
crash must fail the test, not end the run.
"""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree
from setups import SMALL_PLUG, SMALL_STUDY_TOML

from cartilage_fem import io as cf_io
from cartilage_fem.cli import main as cli
from cartilage_fem.geometry import write_quarter_plug

pytest.importorskip("pyvista")
README = Path(__file__).resolve().parents[1] / "README.md"

READ_EVERY_STEP = """
import sys, numpy as np, pyvista as pv
reader = pv.get_reader(sys.argv[1])
hdf = reader.reader  # vtkHDFReader: one step at a time
out = {"times": []}
for step in range(hdf.GetNumberOfSteps()):
    hdf.SetStep(step)
    grid = reader.read()
    assert isinstance(grid, pv.UnstructuredGrid), type(grid)
    out["times"].append(hdf.GetTimeValue())
    out["points"] = np.asarray(grid.points)
    out["centres"] = np.asarray(grid.cell_centers().points)
    for name in grid.point_data.keys():
        out[f"point/{step}/{name}"] = np.asarray(grid.point_data[name])
    for name in grid.cell_data.keys():
        out[f"cell/{step}/{name}"] = np.asarray(grid.cell_data[name])
np.savez(sys.argv[2], **out)
"""


def pyvista_lines() -> str:
    """The README's pyvista example (the python block that reads solution.vtkhdf)."""
    import re

    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)
    (block,) = [b for b in blocks if "solution.vtkhdf" in b]
    return block


def python(code: str, *args, cwd) -> None:
    env = {**os.environ, "PYVISTA_OFF_SCREEN": "true"}
    done = subprocess.run([sys.executable, "-c", code, *map(str, args)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300, check=False)
    assert done.returncode == 0, f"pyvista failed ({done.returncode}):\n{done.stderr[-3000:]}"


class Recorded:
    """The fields of every VTKHDFSeries.write, gathered to rank 0: coordinates and values."""

    def __init__(self):
        self.times, self.points, self.cells = [], [], []

    def record(self, series, t):
        comm = series._comm
        points, cells = {}, {}
        for f in series._functions:
            V = f.function_space
            bs = V.dofmap.index_map_bs
            cell_field = V.ufl_element().basix_element.degree == 0
            owned = V.dofmap.index_map.size_local
            where = V.tabulate_dof_coordinates()[:owned]
            values = f.x.array.reshape(-1, bs)[:owned].copy()
            gathered = comm.gather((where, values), root=0)
            if comm.rank == 0:
                target = cells if cell_field else points
                target[f.name] = tuple(np.concatenate(parts) for parts in zip(*gathered))
        self.times.append(t)
        self.points.append(points)
        self.cells.append(cells)


def matched(reference_xyz, file_xyz, tol):
    """Index into file_xyz of each reference point (the nearest, which must be within tol)."""
    distance, index = cKDTree(file_xyz).query(reference_xyz)
    assert distance.max() < tol, distance.max()
    return index


def test_the_study_series_reads_back_in_pyvista_and_the_readme_plots_it(comm, tmp_path, monkeypatch):
    recorded = Recorded()
    write = cf_io.VTKHDFSeries.write

    def write_and_record(self, t):
        write(self, t)
        recorded.record(self, t)

    monkeypatch.setattr(cf_io.VTKHDFSeries, "write", write_and_record)
    tmp_path = Path(comm.bcast(str(tmp_path)))  # one directory for all ranks (rank 0's)
    write_quarter_plug(tmp_path / "plug.msh", None, comm=comm, **SMALL_PLUG)
    config = tmp_path / "study.toml"
    if comm.rank == 0:
        config.write_text(SMALL_STUDY_TOML + '[output]\ndirectory = "results"\nlog_level = "WARNING"\n')
    comm.barrier()
    assert cli(["run", str(config)]) == 0
    series = tmp_path / "results" / "rate_120" / "solution.vtkhdf"
    if comm.rank != 0:
        comm.barrier()
        return
    try:
        python(READ_EVERY_STEP, series, tmp_path / "read.npz", cwd=tmp_path)
        read = np.load(tmp_path / "read.npz")
        # every write is a step, at its time (the time values are stored as float64)
        np.testing.assert_array_equal(read["times"], recorded.times)
        assert len(recorded.times) >= 3 and {"collagen_damage", "displacement"} <= {
            *recorded.cells[-1], *recorded.points[-1]}
        size = np.ptp(read["points"], axis=0).max()
        for step in range(len(recorded.times)):
            for kind, fields, where in (("point", recorded.points[step], read["points"]),
                                        ("cell", recorded.cells[step], read["centres"])):
                for name, (xyz, values) in fields.items():
                    # nodes are written at these coordinates (roundoff of the mesh size); a DG0 dof
                    # sits at its cell's mapped centre, VTK's cell centre on these straight-sided
                    # tetrahedra (to roundoff)
                    index = matched(xyz, where, 1e-9 * size)
                    stored = read[f"{kind}/{step}/{name}"].reshape(len(where), -1)
                    np.testing.assert_array_equal(stored[index], values,
                                                  err_msg=f"{name} at t = {recorded.times[step]}")

        # the README's lines, on this run: an image, and the section's damage is the written one
        lines = pyvista_lines().replace("results/indentation/rate_120/solution.vtkhdf", str(series))
        lines += "\nimport numpy as np\nnp.save('section.npy', section.cell_data['collagen_damage'])\n"
        python(lines, cwd=tmp_path)
        from matplotlib.image import imread

        image = imread(tmp_path / "D_c.png")
        pixels = image.reshape(-1, image.shape[-1])
        assert np.unique(pixels, axis=0).shape[0] > 10  # a coloured section, not a blank image
        section = np.load(tmp_path / "section.npy")
        written = recorded.cells[-1]["collagen_damage"][1][:, 0]
        assert section.size > 10 and section.max() > 0  # the section crosses the damaged zone
        assert np.isin(section, written).all()  # cell data: each section cell has its cell's value
    finally:
        comm.barrier()


def relaxing_column(comm, cells_z, cells_xy):
    """A small confined column in stress relaxation: states for the series to write."""
    from cartilage_fem.materials import ConstantPermeability, NeoHookeanMatrix
    from cartilage_fem.problem import BiphasicProblem
    from cartilage_fem.studies.confined_compression import confined_column, stress_relaxation

    return BiphasicProblem(confined_column(comm, width=0.5, cells_z=cells_z, cells_xy=cells_xy),
                           NeoHookeanMatrix(0.3, 0.2), ConstantPermeability(1e-3), stress_relaxation(-0.05))


def test_a_resumed_series_drops_the_steps_after_its_restart(comm, tmp_path):
    # a run writes t = 1, 2, 3, stops, and resumes from t = 2 (its checkpoint): the file must
    # hold 1, 2 and the resumed run's 3, whose values are what that run wrote
    tmp_path = Path(comm.bcast(str(tmp_path)))
    problem = relaxing_column(comm, cells_z=4, cells_xy=2)
    xdmf = cf_io.XDMFSeries(tmp_path / "solution.xdmf", problem)
    first = cf_io.VTKHDFSeries(tmp_path / "solution.vtkhdf", xdmf)
    recorded = Recorded()
    for t in (1.0, 2.0, 3.0):
        problem.set_time(t, 1.0)
        assert problem.solve().converged
        problem.commit()
        xdmf.write(t)
        first.write(t)
        recorded.record(first, t)
    xdmf.close()
    problem.w.x.array[:] *= 0.5  # another state for the resumed run's t = 3
    xdmf = cf_io.XDMFSeries(tmp_path / "solution.xdmf", problem, append=True)
    resumed = cf_io.VTKHDFSeries(tmp_path / "solution.vtkhdf", xdmf, resumed_from=2.0)
    xdmf.u.interpolate(problem.displacement)
    xdmf.p.interpolate(problem.pressure)
    resumed.write(3.0)
    recorded.record(resumed, 3.0)
    xdmf.close()
    try:
        if comm.rank == 0:
            python(READ_EVERY_STEP, tmp_path / "solution.vtkhdf", tmp_path / "read.npz", cwd=tmp_path)
            read = np.load(tmp_path / "read.npz")
            np.testing.assert_array_equal(read["times"], [1.0, 2.0, 3.0])
            for step, written in zip((0, 1, 2), (recorded.points[0], recorded.points[1], recorded.points[3])):
                xyz, values = written["fluid_pressure"]
                index = matched(xyz, read["points"], 1e-9)
                np.testing.assert_array_equal(read[f"point/{step}/fluid_pressure"][index], values[:, 0])
            before, after = (recorded.points[k]["fluid_pressure"][1] for k in (2, 3))
            assert not np.array_equal(before, after)  # the resumed t = 3 is another state
    finally:
        comm.barrier()


def test_a_resumed_series_whose_file_is_broken_starts_again(comm, tmp_path):
    # a run killed while h5py wrote its file leaves one HDF5 cannot open: the resumed run must
    # go on with a new series (its own steps), not fail
    tmp_path = Path(comm.bcast(str(tmp_path)))
    problem = relaxing_column(comm, cells_z=2, cells_xy=1)
    if comm.rank == 0:
        (tmp_path / "solution.vtkhdf").write_bytes(b"\x89HDF\r\n\x1a\n" + b"\0" * 100)  # a torn file
    comm.barrier()
    xdmf = cf_io.XDMFSeries(tmp_path / "solution.xdmf", problem)
    series = cf_io.VTKHDFSeries(tmp_path / "solution.vtkhdf", xdmf, resumed_from=2.0)
    for t in (3.0, 4.0):  # two steps: VTK gives a file of one step no time value
        series.write(t)
    xdmf.close()
    try:
        if comm.rank == 0:
            python(READ_EVERY_STEP, tmp_path / "solution.vtkhdf", tmp_path / "read.npz", cwd=tmp_path)
            np.testing.assert_array_equal(np.load(tmp_path / "read.npz")["times"], [3.0, 4.0])
    finally:
        comm.barrier()
