"""The indentation report (cartilage_fem.studies.indentation_report) against numbers worked out here.

Synthetic rate directories (a history.csv and summary.json written by the test, and a unit-cube
XDMF written with DOLFINx) stand in for run_study's output: the table's onsets, end values and
run bookkeeping are recomputed row by row in the test, an unfinished run must be flagged, and the
field reader must return, at the output time of a compression, cell values in the order of the
cells it returns (checked through the cell centroids they encode).
"""

import csv
import dataclasses
import json
import math

import numpy as np
import pytest
from dolfinx import fem, io, mesh
from mpi4py import MPI

from cartilage_fem.studies import indentation_report as sr
from cartilage_fem.studies.indentation import HISTORY_COLUMNS, IndentationStudy


def write_history(directory, rows):
    directory.mkdir(parents=True, exist_ok=True)
    with open(directory / "history.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=HISTORY_COLUMNS)
        writer.writeheader()
        writer.writerows(rows)


def write_summary(directory, rate, depth=0.3, complete=True, **results):
    """summary.json as run_study writes it: the settings (and output times) of the study, and
    the results once complete. The swollen surface touches the indenter at z = 1 mm."""
    directory.mkdir(parents=True, exist_ok=True)
    study = IndentationStudy(rate=rate, indentation_depth=depth)
    summary = {"study": dataclasses.asdict(study), "output_times_s": study.output_times,
               "indenter_touch_z_mm": 1.0, "damaged_threshold": 0.01, "complete": complete,
               "swelling": {"collagen_max_damage": 0.02, "matrix_max_damage": 0.0}, **results}
    (directory / "summary.json").write_text(json.dumps(summary))


def synthetic_rows(rate, depth, n, thickness=1.0):
    """n equal steps to depth; collagen damage grows from step 4 (0.01 exactly at step 3: not
    damaged), matrix from step 8; the on-axis depth is NaN until collagen damage reaches the axis."""
    rows = []
    for k in range(1, n + 1):
        d = depth * k / n
        collagen = 0.0 if k < 3 else 0.01 * (k - 2) ** 1.5
        matrix = max(0.0, 0.004 * (k - 7))
        rows.append(dict(t_s=d / (rate / 60), indentation_mm=d, force_N=30 * d ** 2,
                         contact_radius_mm=math.sqrt(d), penetration_mm=0.02 * d,
                         newton_iterations=3 + k % 2, collagen_damaged_volume_fraction=collagen / 3,
                         collagen_max_damage=collagen, matrix_damaged_volume_fraction=matrix / 2,
                         matrix_max_damage=matrix,
                         depth_of_max_collagen_damage_on_axis=math.nan if k < 5 else 0.3 - 0.02 * k,
                         surface_z_on_axis_mm=1.0 - 0.98 * d,
                         collagen_damaged_volume_fraction_contact=collagen / 2, collagen_max_damage_contact=collagen,
                         matrix_damaged_volume_fraction_contact=matrix / 4, matrix_max_damage_contact=matrix))
    return rows


def test_table_of_a_complete_run(tmp_path):
    rate, depth, n = 60.0, 0.3, 12
    rows = synthetic_rows(rate, depth, n)
    directory = tmp_path / "rate_60"
    write_history(directory, rows)
    write_summary(directory, rate, depth, steps=n, wall_time_s=12.5,
                  **{k: v for k, v in rows[-1].items() if k != "newton_iterations"})
    (row,) = sr.comparison_table([directory])

    onset = next(r for r in rows if r["collagen_max_damage"] > 0.01)  # step 4 (step 3 is exactly 0.01)
    matrix_onset = next(r for r in rows if r["matrix_max_damage"] > 0.01)  # 0.004 (k - 7) > 0.01: step 10
    assert onset is rows[3] and matrix_onset is rows[9]
    assert row["complete"] and row["status"] == "complete"
    assert row["compression_reached_pct"] == pytest.approx(30.0)
    assert row["collagen_onset_compression_pct"] == pytest.approx(100 * 4 * depth / n)
    assert row["collagen_onset_depth_pct"] is None  # step 4: nothing damaged near the axis yet
    assert row["matrix_onset_compression_pct"] == pytest.approx(100 * 10 * depth / n)
    assert row["collagen_max_damage_pct"] == pytest.approx(100 * 0.01 * 10 ** 1.5)
    assert row["matrix_damaged_volume_pct"] == pytest.approx(100 * 0.004 * 5 / 2)
    assert row["matrix_max_damage_pct"] == pytest.approx(100 * 0.004 * 5)
    assert row["matrix_damaged_volume_contact_pct"] == pytest.approx(100 * 0.004 * 5 / 4)
    assert row["depth_of_max_collagen_damage_pct"] == pytest.approx(100 * (0.3 - 0.02 * n))
    assert row["force_N"] == pytest.approx(30 * depth ** 2)
    assert row["contact_radius_mm"] == pytest.approx(math.sqrt(depth))
    assert row["steps"] == n and row["newton_iterations"] == sum(3 + k % 2 for k in range(1, n + 1))
    assert row["wall_time_s"] == 12.5
    assert row["surface_travel_on_axis_mm"] == pytest.approx(0.98 * depth)  # touch z - last surface z
    assert row["paper_collagen_max_damage_pct"] == ""  # the paper gives no number at 60 mm/min
    assert row["swelling_collagen_max_damage_pct"] == pytest.approx(2.0)

    sr.write_csv([row], tmp_path / "table.csv")
    (written,) = list(csv.DictReader(open(tmp_path / "table.csv")))
    assert float(written["collagen_onset_compression_pct"]) == pytest.approx(10.0)
    assert written["collagen_onset_depth_pct"] == ""
    markdown = sr.markdown_table([row]).splitlines()
    assert len(markdown) == 3 and markdown[2].startswith("| 60 | complete | 2.0 | 31.6 |")


def test_onset_depth_when_damage_starts_on_the_axis(tmp_path):
    rows = synthetic_rows(5.0, 0.3, 12)
    for r in rows:
        if r["collagen_max_damage"] > 0:
            r["depth_of_max_collagen_damage_on_axis"] = 0.2
    write_history(tmp_path / "rate_5", rows)
    write_summary(tmp_path / "rate_5", 5.0)
    (row,) = sr.comparison_table([tmp_path / "rate_5"])
    assert row["collagen_onset_depth_pct"] == pytest.approx(20.0)
    assert (row["paper_collagen_max_damage_pct"], row["paper_matrix_damaged_volume_pct"]) == ("21", "72")


def test_an_unfinished_run_is_reported_and_flagged(tmp_path):
    rows = synthetic_rows(15.0, 0.3, 12)[:6]  # stopped at 0.15 mm: summary.json not complete
    write_history(tmp_path / "rate_15", rows)
    write_summary(tmp_path / "rate_15", 15.0, complete=False)
    with open(tmp_path / "rate_15" / "history.csv", "a") as fh:
        fh.write("0.7,0.17")  # a line cut short while the run writes
    write_history(tmp_path / "rate_5", synthetic_rows(5.0, 0.3, 12))
    write_summary(tmp_path / "rate_5", 5.0, wall_time_s=1.0)

    assert [p.name for p in sr.find_rate_dirs(tmp_path)] == ["rate_5", "rate_15"]
    slow, fast = sr.comparison_table(sr.find_rate_dirs(tmp_path))
    assert slow["complete"] and not fast["complete"]
    assert fast["rate_mm_min"] == 15.0 and fast["status"] == "incomplete (15 %)"
    assert fast["compression_reached_pct"] == pytest.approx(15.0) and fast["steps"] == 6
    assert fast["collagen_max_damage_pct"] == pytest.approx(100 * rows[-1]["collagen_max_damage"])
    assert fast["wall_time_s"] is None
    assert "incomplete (15 %)" in sr.markdown_table([slow, fast])


def write_tiny_xdmf(directory, times, cell_type=mesh.CellType.tetrahedron):
    """A unit cube (the 'plug'), collagen_damage = 10 t + x of the cell centroid, displacement
    (0, 0, -t z): the cube shortens by t."""
    msh = mesh.create_unit_cube(MPI.COMM_SELF, 2, 2, 2, cell_type=cell_type)
    D = fem.Function(fem.functionspace(msh, ("DG", 0)), name="collagen_damage")
    u = fem.Function(fem.functionspace(msh, ("Lagrange", 1, (3,))), name="displacement")
    with io.XDMFFile(msh.comm, str(directory / "solution.xdmf"), "w") as xdmf:
        xdmf.write_mesh(msh)
        for t in times:
            D.interpolate(lambda x: 10 * t + x[0])  # DG0: evaluated at the cell midpoint
            u.interpolate(lambda x: np.vstack([0 * x[0], 0 * x[0], -t * x[2]]))
            xdmf.write_function(D, t)
            xdmf.write_function(u, t)


@pytest.mark.parametrize("cell_type, faces", [(mesh.CellType.tetrahedron, 8), (mesh.CellType.hexahedron, 4)])
def test_fields_at_a_compression(tmp_path, cell_type, faces):
    directory = tmp_path / "rate_60"  # 1 mm/s: compression c of the 1 mm plug is at t = c
    write_summary(directory, 60.0, complete=False)
    write_tiny_xdmf(directory, [0.0, 0.1 / 3, 0.1], cell_type)
    run = sr.read_rate(directory)
    fields = sr.read_fields(run, 0.1)
    assert fields["time"] == pytest.approx(0.1)
    centroids = fields["points"][fields["cells"]].mean(axis=1)
    assert fields["collagen_damage"] == pytest.approx(1.0 + centroids[:, 0])
    assert fields["displacement"][:, 2] == pytest.approx(-0.1 * fields["points"][:, 2])
    assert sr.read_fields(run, 1 / 30)["collagen_damage"] == pytest.approx(1 / 3 + centroids[:, 0])
    assert sr.read_fields(run, 0.2) is None  # not reached
    assert "matrix_damage" not in fields  # absent from the file: left out

    plane = sr.section(fields)  # y = 0: 4 squares (of 2 triangles each), the cube shortened by 10 %
    assert plane.n_cells == faces and np.allclose(plane.points[np.unique(plane.irregular_faces), 1], 0)
    assert plane.compute_cell_sizes()["Area"].sum() == pytest.approx(0.9)
    # each face carries its tetrahedron's value: a centroid x within (0, 1/2) or (1/2, 1)
    face_x = plane.cell_centers().points[:, 0]
    assert np.all(np.abs(plane.cell_data["collagen_damage"] - 1.0 - face_x) < 0.25)


def test_report_of_a_running_study_writes_its_table_and_figures(tmp_path):
    directory = tmp_path / "rate_60"
    write_history(directory, synthetic_rows(60.0, 0.3, 12))
    write_summary(directory, 60.0, complete=False)  # still running
    write_tiny_xdmf(directory, [0.0, 0.05, 0.3])
    rows = sr.write_report(tmp_path, figures=True)
    assert len(rows) == 1 and not rows[0]["complete"]
    assert rows[0]["surface_travel_on_axis_mm"] == pytest.approx(0.98 * 0.3)
    for name in ("table.md", "table.csv", "force_indentation.png", "fig6_damage_at_30.png",
                 "fig7_strains_at_30.png", "fig8_collagen_progression.png", "fig8_damage_depth.png"):
        assert (tmp_path / name).stat().st_size > 0
