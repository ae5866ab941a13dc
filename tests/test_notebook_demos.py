"""The notebook demos (demos/notebooks/, jupytext percent format) run as scripts.

References: the confined compression ends at the drained equilibrium of Eq. 2 (a closed form);
the localisation demo shows the Fig. 5 contrast of test_localisation (Pijaudier-Cabot & Bažant
1987): local damage fails the bar in a zone about one element wide, the non-local bar keeps most
of its force; the indentation notebook's run (its short setting) writes the history run_study
writes with the same settings (a second way to the same run, 1e-9 relative). Each script runs in
a subprocess, as a user would run it, with its figures written.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from mpi4py import MPI

ROOT = Path(__file__).resolve().parents[1]
NOTEBOOKS = ROOT / "demos" / "notebooks"

pytestmark = pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="each demo runs in its own process")


def run_notebook(name: str, out: Path, **settings) -> dict | None:
    env = {**os.environ, **settings, "CARTILAGE_DEMO_OUT": str(out), "MPLBACKEND": "Agg",
           "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
    done = subprocess.run([sys.executable, str(NOTEBOOKS / f"{name}.py")], cwd=out.parent, env=env,
                          capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    summary = out / "summary.json"
    return json.loads(summary.read_text()) if summary.exists() else None


def test_the_confined_compression_notebook_reaches_the_drained_closed_form(tmp_path):
    summary = run_notebook("confined_compression", tmp_path / "cc")
    drained = summary["drained_equilibrium_stress_MPa (Eq. 2)"]
    # 1500 s of hold are many consolidation times: the pressure has drained (measured: the final
    # stress equals Eq. 2 to 4e-12); 1e-6 leaves room for another machine's roundoff and steps
    assert summary["final_stress_MPa"] == pytest.approx(drained, rel=1e-6)
    assert abs(summary["peak_stress_MPa"]) > 5 * abs(drained)  # the fluid carried the ramp's load
    assert (tmp_path / "cc" / "platen_stress.png").stat().st_size > 0


def test_the_localisation_notebook_contrasts_local_and_nonlocal_damage(tmp_path):
    summary = run_notebook("damage_localisation", tmp_path / "loc")
    for cells in (10, 20):
        h = 1.0 / cells
        local, nonlocal_ = summary[f"local_{cells}"], summary[f"non-local_{cells}"]
        assert h < local["length_with_Dc_over_0.6_mm"] < 2 * h  # one row of elements
        assert local["final_force_N"] < 0.2 * local["peak_force_N"]  # failed
        assert nonlocal_["final_force_N"] > 0.9 * nonlocal_["peak_force_N"]  # regularised
    assert (tmp_path / "loc" / "localisation.png").stat().st_size > 0


def test_the_indentation_notebook_runs_the_study_and_its_report(tmp_path):
    import numpy as np
    from setups import SMALL_PLUG

    from cartilage_fem import DamageParameters, IndentationStudy, read_gmsh, run_study, write_quarter_plug
    from cartilage_fem.studies.indentation_report import history_columns

    mesh = tmp_path / "plug.msh"
    write_quarter_plug(mesh, None, comm=MPI.COMM_SELF, **SMALL_PLUG)
    run_notebook("indentation_study", tmp_path / "nb", CARTILAGE_DEMO_SHORT=str(mesh))
    study = IndentationStudy(rate=120.0, indentation_depth=0.04, min_steps=8,
                             damage=DamageParameters(strain_reference="reference"))
    run_study(study, tmp_path / "direct", MPI.COMM_SELF, domain=read_gmsh(mesh, MPI.COMM_SELF))
    a, b = history_columns(tmp_path / "direct"), history_columns(tmp_path / "nb" / "rate_120")
    assert a["collagen_max_damage"][-1] > 0  # the short setting damages
    for key in ("t_s", "force_N", "collagen_max_damage", "matrix_max_damage"):
        np.testing.assert_allclose(b[key], a[key], rtol=1e-9, atol=1e-12, err_msg=key)
    assert "| 120 |" in (tmp_path / "nb" / "table.md").read_text()  # the report's row of the rate
    for figure in ("force_indentation.png", "force_and_damage.png", "collagen_damage_section.png"):
        assert (tmp_path / "nb" / figure).stat().st_size > 0
