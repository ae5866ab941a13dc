"""`--groups`: the rates side by side on sub-communicators give the sequential run's histories.

Reference: the same configuration run sequentially on one rank, in a subprocess like the grouped
run (`mpiexec -n 2 ... --groups 2`: two groups of one rank, one rate each). Each group runs the
same serial arithmetic from the same swollen state as the sequential run, so the histories agree
to roundoff; 1e-9 relative (as tests/test_resume.py) is far below the Newton tolerance and far
above roundoff (1e-12 measured). The swelling must happen once: both rates of the grouped run
load the one state group 0 put in the cache.
"""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from setups import SMALL_PLUG, SMALL_STUDY_TOML

from cartilage_fem.cli import main as cli
from cartilage_fem.geometry import write_quarter_plug
from cartilage_fem.studies.indentation_report import history_columns

# The small damaging study of tests/setups.py at two rates.
CONFIG = SMALL_STUDY_TOML.replace("rates = [120.0]", "rates = [120.0, 60.0]") + """\
[output]
directory = "{directory}"
log_level = "INFO"
"""
MPIEXEC = shutil.which("mpiexec", path=str(Path(sys.executable).parent)) or shutil.which("mpiexec")
UNDER_MPIEXEC = bool(os.environ.get("OMPI_COMM_WORLD_SIZE") or os.environ.get("PMI_SIZE"))


def write_config(tmp_path, name):
    config = tmp_path / f"{name}.toml"
    config.write_text(CONFIG.format(directory=name))
    return config


@pytest.mark.skipif(UNDER_MPIEXEC or MPIEXEC is None, reason="starts its own serial and 2-rank runs")
def test_two_groups_give_each_rate_the_sequential_history(tmp_path):
    assert "rates = [120.0, 60.0]" in CONFIG  # the shared study still has the rates line this test edits
    write_quarter_plug(tmp_path / "plug.msh", None, **SMALL_PLUG)
    command = [sys.executable, "-m", "cartilage_fem.cli", "run"]
    sequential = subprocess.run([*command, str(write_config(tmp_path, "sequential"))], cwd=tmp_path)
    assert sequential.returncode == 0
    grouped = subprocess.run([MPIEXEC, "-n", "2", *command, str(write_config(tmp_path, "grouped")), "--groups", "2"],
                             cwd=tmp_path, timeout=600)
    assert grouped.returncode == 0
    for rate in ("120", "60"):
        a = history_columns(tmp_path / "sequential" / f"rate_{rate}")
        b = history_columns(tmp_path / "grouped" / f"rate_{rate}")
        np.testing.assert_allclose(b["t_s"], a["t_s"], rtol=1e-12, err_msg=rate)
        assert a["collagen_max_damage"][-1] > 0  # a run that damages
        for key in ("force_N", "contact_radius_mm", "collagen_max_damage", "matrix_max_damage",
                    "newton_iterations"):
            np.testing.assert_allclose(b[key], a[key], rtol=1e-9, atol=1e-12, err_msg=f"{key} at {rate} mm/min")
        log = (tmp_path / "grouped" / f"rate_{rate}" / "run.log").read_text()  # each rate its own log
        assert f"indentation at {rate} mm/min" in log and "free-swollen state from" in log
        assert "free swelling" not in log
    assert len(list((tmp_path / "grouped" / "swollen").iterdir())) == 1


@pytest.mark.parametrize("groups, message", [
    ("0", "--groups 0: expected at least 1 group of ranks"),
    ("2", "--groups 2 on 1 rank(s): the groups must be of one size"),
])
def test_groups_that_do_not_fit_the_ranks_are_refused_before_any_mesh(tmp_path, capsys, groups, message):
    if UNDER_MPIEXEC:
        pytest.skip("the message names one rank")
    (tmp_path / "plug.msh").write_text("")  # not a mesh: reading it before the check would fail otherwise
    config = tmp_path / "study.toml"
    config.write_text(CONFIG.format(directory="out"))
    assert cli(["run", str(config), "--groups", groups]) == 2
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()  # not even config.json


# Two rates on two groups of one rank, each run replaced by `work` (no mesh, no solve): the
# exit status of the world when the group of 60 mm/min fails.
FAILING = """\
import sys, time
from cartilage_fem.cli import main
from cartilage_fem.errors import ConvergenceError
from cartilage_fem.studies import groups

def work(study, out, comm, **kwargs):
    if study.rate == 60.0:
        raise {error}("the group of 60 mm/min fails")
    time.sleep(5.0)  # the other group is still running when it does
    (out / "done").parent.mkdir(parents=True, exist_ok=True)
    (out / "done").write_text("")

groups.build = lambda study, comm, domain: None
groups.swell = lambda study, setup, cache: None
groups.run_study = work
sys.exit(main(["run", "study.toml", "--groups", "2"]))
"""


@pytest.mark.skipif(UNDER_MPIEXEC or MPIEXEC is None, reason="starts its own 2-rank runs")
@pytest.mark.parametrize("error, status", [("ConvergenceError", 1), ("RuntimeError", None)])
def test_a_failing_group_ends_the_world_with_a_nonzero_status(tmp_path, error, status):
    # ConvergenceError is raised on all of its group's ranks: logged, the other group finishes
    # its run, status 1. Any other error may be on some ranks only: every group ends at once
    # (COMM_WORLD.Abort, a status that is not 0), not waiting forever for the failed one.
    (tmp_path / "study.toml").write_text('[study]\nrates = [120.0, 60.0]\n[output]\ndirectory = "out"\n')
    ended = subprocess.run([MPIEXEC, "-n", "2", sys.executable, "-c", FAILING.format(error=error)], cwd=tmp_path,
                           timeout=120, capture_output=True, text=True)
    assert "the group of 60 mm/min fails" in ended.stdout + ended.stderr
    if status is None:
        assert ended.returncode != 0
        assert not (tmp_path / "out" / "rate_120" / "done").exists()  # ended before the 5 s of the other run
    else:
        assert ended.returncode == status
        assert (tmp_path / "out" / "rate_120" / "done").exists()
