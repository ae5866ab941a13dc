"""The indentation study with its default settings against a stored history of the same run.

Reference: benchmarks/measured/regression_coarse_120/history.csv, the complete coarse-plug run at
120 mm/min with the defaults (`demos/indentation_study.py --rates 120 --level coarse`; the code
and the machine it ran on are in that directory's README). The default selection repeats its
start, to 10 % compression (past the collagen-damage onset at 6.5 %; ~2-3 min), the slow one the
whole run (~10 min); each compares every step: the step times to 1e-12 (the same step
sequence), and force, contact radius, penetration, damage maxima and damaged volumes to 1e-6 of
each column's largest value.

Why 1e-6: the run is deterministic; what can differ between machines is roundoff (BLAS, the
vector instructions the kernels are compiled for, MUMPS' pivoting), which Newton's tolerance
(1e-10 relative) keeps below ~1e-9 in the states. Measured: 1 against 2 ranks agree to 4e-13 in
force over the 10k run, and an iterative solve between factorisations (1e-10) agrees with a
direct one to 1e-7 (test_indentation). A change of the model, the mesh or the step control moves
these columns by 1e-3 or more (e.g. damage increments 0.1 instead of 0.05: 3.6 % in force).
"""

import csv
from pathlib import Path

import numpy as np
import pytest

from cartilage_fem.studies import indentation
from cartilage_fem.studies.indentation import IndentationStudy, run_study
from cartilage_fem.studies.indentation_report import history_columns

STORED = Path(__file__).resolve().parents[1] / "benchmarks" / "measured" / "regression_coarse_120"
COMPARED = ("force_N", "contact_radius_mm", "penetration_mm", "collagen_max_damage",
            "collagen_damaged_volume_fraction", "matrix_max_damage", "matrix_damaged_volume_fraction",
            "surface_z_on_axis_mm")


class Stop(Exception):
    pass


def stored_rows(until_t: float) -> dict:
    with open(STORED / "history.csv", newline="") as fh:
        rows = [row for row in csv.DictReader(fh) if float(row["t_s"]) <= until_t * (1 + 1e-12)]
    return {key: np.array([float(row[key]) for row in rows]) for key in rows[0]}


@pytest.mark.parametrize("stop_at", [0.1, pytest.param(None, marks=pytest.mark.slow)])
def test_the_default_study_repeats_its_stored_history(comm, tmp_path, monkeypatch, stop_at):
    study = IndentationStudy(rate=120.0)
    if stop_at is not None:  # end the run after the step that reaches stop_at compression
        record = indentation.StepRecorder.__call__

        def record_then_stop(self, info):
            record(self, info)
            if self.indenter.indentation(info.t) >= stop_at * study.thickness * (1 - 1e-12):
                raise Stop

        monkeypatch.setattr(indentation.StepRecorder, "__call__", record_then_stop)
    try:
        run_study(study, tmp_path, comm)
    except Stop:
        pass
    run = history_columns(tmp_path)
    stored = stored_rows(run["t_s"][-1])

    assert run["t_s"].size == stored["t_s"].size > 10
    assert stored["collagen_max_damage"][-1] > 0.05  # the comparison covers damage
    np.testing.assert_allclose(run["t_s"], stored["t_s"], rtol=1e-12)
    for key in COMPARED:
        scale = np.abs(stored[key]).max()
        np.testing.assert_allclose(run[key], stored[key], rtol=0, atol=1e-6 * scale, err_msg=key)
