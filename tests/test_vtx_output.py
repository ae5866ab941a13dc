"""VTX output writes the state at its own degrees: the P2 displacement's every value, not the
vertex interpolation of the XDMF file.

Reference: the run's own state. ADIOS2's BP4 format stores each written array's raw bytes in
data.0 and one 64-byte record per time step, numbered from 1, in md.idx after a 64-byte header
(the format's specification); the package has no ADIOS2 reader, so the test reads those two
facts directly.
"""

from pathlib import Path

import numpy as np

from cartilage_fem.io import VTXSeries
from cartilage_fem.studies.indentation import IndentationStudy, build, run_study


def bp4_steps(directory: Path) -> list[int]:
    index = (directory / "md.idx").read_bytes()[64:]
    return [int(np.frombuffer(index[i:i + 8], dtype=np.uint64)[0]) for i in range(0, len(index), 64)]


def test_the_study_writes_its_output_times_to_vtx(comm, tmp_path):
    study = IndentationStudy(rate=120.0, indentation_depth=0.01, min_steps=2)
    run_study(study, tmp_path, comm, vtx=True)
    for name in ("solution_displacement.bp", "solution_pressure.bp"):
        assert bp4_steps(tmp_path / name) == list(range(1, len(study.output_times) + 2)), name  # and t = 0


def test_vtx_holds_every_value_of_the_p2_displacement(comm, tmp_path):
    problem = build(IndentationStudy(), comm).problem
    rng = np.random.default_rng(3)
    problem.w.x.array[:] = rng.random(problem.w.x.array.size)
    series = VTXSeries(tmp_path / "state", problem)
    series.write(0.5)
    series.close()
    u = series.u.x.array[: series.u.function_space.dofmap.index_map.size_local * 3]
    assert series.u.function_space.ufl_element().basix_element.degree == 2
    np.testing.assert_array_equal(u, problem.w.sub(0).collapse().x.array[: u.size])  # the state's own values
    data = (tmp_path / "state_displacement.bp" / "data.0").read_bytes()
    assert u.astype(np.float64).tobytes() in data
    assert bp4_steps(tmp_path / "state_displacement.bp") == [1]
