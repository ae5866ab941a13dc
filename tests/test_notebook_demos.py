"""The notebook demos (demos/notebooks/, jupytext percent format) run as scripts.

References: the confined compression ends at the drained equilibrium of Eq. 2 (a closed form);
the localisation demo shows the Fig. 5 contrast of test_localisation (Pijaudier-Cabot & Bažant
1987): local damage fails the bar in a zone about one element wide, the non-local bar keeps most
of its force. Each script runs in a subprocess, as a user would run it, with its figure written.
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


def run_notebook(name: str, out: Path) -> dict:
    env = {**os.environ, "CARTILAGE_DEMO_OUT": str(out), "MPLBACKEND": "Agg",
           "PYTHONPATH": os.pathsep.join([str(ROOT), *filter(None, [os.environ.get("PYTHONPATH")])])}
    done = subprocess.run([sys.executable, str(NOTEBOOKS / f"{name}.py")], cwd=out.parent, env=env,
                          capture_output=True, text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads((out / "summary.json").read_text())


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
