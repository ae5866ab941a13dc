"""VTX output writes the state at its own degrees: the P2 displacement's every value, not the
vertex interpolation of the XDMF file, and the material's quadrature fields projected onto DG
polynomials of half the quadrature degree.

Reference: the run's own state. ADIOS2's BP4 format stores each written array's raw bytes in
data.0 and one 64-byte record per time step, numbered from 1, in md.idx after a 64-byte header
(the format's specification); the package has no ADIOS2 reader, so the test reads those two
facts directly.
"""

from pathlib import Path

import numpy as np

import ufl
from dolfinx import fem, mesh
from mpi4py import MPI

from cartilage_fem.io import CellAverage, LocalProjection, VTXSeries
from cartilage_fem.studies.indentation import IndentationStudy, build, run_study


def bp4_steps(directory: Path) -> list[int]:
    index = (directory / "md.idx").read_bytes()[64:]
    return [int(np.frombuffer(index[i:i + 8], dtype=np.uint64)[0]) for i in range(0, len(index), 64)]


def test_the_study_writes_its_output_times_to_vtx(comm, tmp_path):
    study = IndentationStudy(rate=120.0, indentation_depth=0.01, min_steps=2)
    run_study(study, tmp_path, comm, vtx=True)
    for name in ("solution_displacement.bp", "solution_pressure.bp", "solution_fields.bp"):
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


def test_the_local_projection_is_exact_for_its_degree_and_keeps_cell_means(comm):
    # References: a quadratic is its own DG2 projection (to roundoff); and constants lie in every
    # DG space, so the projection of anything keeps its cell means, which CellAverage computes
    # on its own.
    msh = mesh.create_unit_cube(comm, 3, 3, 2)
    x = ufl.SpatialCoordinate(msh)
    quadratic = x[0] ** 2 - 2 * x[1] * x[2] + x[2]
    projected = LocalProjection(quadratic, msh, "q", 2, 4).update()
    error = fem.assemble_scalar(fem.form((projected - quadratic) ** 2 * ufl.dx(metadata={"quadrature_degree": 4})))
    assert comm.allreduce(error, op=MPI.SUM) < 1e-26
    rough = ufl.exp(3 * x[0]) * ufl.sin(5 * x[1])
    means = CellAverage(LocalProjection(rough, msh, "r", 2, 6).update(), msh, "a", 6).update()
    direct = CellAverage(rough, msh, "b", 6).update()
    np.testing.assert_allclose(means.x.array, direct.x.array, rtol=1e-12, atol=1e-14)


def test_vtx_writes_the_damage_fields_the_study_integrates(comm, tmp_path):
    # The fields file holds each material output field's DG2 projection, whose bytes are in
    # data.0, and whose cell means are the XDMF file's cell averages (the property above).
    problem = build(IndentationStudy(), comm).problem
    damage = problem.solid.damage
    damage.D.x.array[:] = np.random.default_rng(5).random(damage.D.x.array.size) * 0.5
    series = VTXSeries(tmp_path / "state", problem)
    series.write(0.5)
    series.close()
    fields = {f.function.name: f.function for f in series._fields}
    assert {"collagen_damage", "matrix_damage", "kappa_matrix"} <= set(fields)
    D_c = fields["collagen_damage"]
    assert D_c.function_space.ufl_element().basix_element.degree == 2
    owned = D_c.x.array[: D_c.function_space.dofmap.index_map.size_local]
    assert owned.astype(np.float64).tobytes() in (tmp_path / "state_fields.bp" / "data.0").read_bytes()
    degree = problem.discretisation.quadrature_degree
    expr = problem.solid.output_fields(problem.deformation_gradient)["collagen_damage"]
    np.testing.assert_allclose(CellAverage(D_c, D_c.function_space.mesh, "a", degree).update().x.array,
                               CellAverage(expr, D_c.function_space.mesh, "b", degree).update().x.array,
                               rtol=1e-10, atol=1e-12)
