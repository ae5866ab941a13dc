"""An error on one rank ends every rank of an MPI job with a non-zero status, promptly.

Reference: the job's own exit. Without collective error handling the rank that did not fail
waits in its next collective call forever, so each job here runs under `mpiexec -n 2` in a
subprocess with a time bound of its own: the job must end within BOUND_S (the issue's 30 s; the
failed rank waits collective.AGREEMENT_SECONDS = 10 s for the others before it aborts) with a
status other than 0, and say which rank failed. The short confined-compression study (~3 s on
2 ranks) is the run that fails.
"""

import os
import subprocess
import sys
import time
from pathlib import Path

import pytest

BOUND_S = 30.0
MPIEXEC = Path(sys.executable).parent / "mpiexec"

pytestmark = pytest.mark.skipif(os.environ.get("OMPI_COMM_WORLD_SIZE") or os.environ.get("PMI_SIZE")
                                or not MPIEXEC.exists(), reason="starts its own mpiexec -n 2 jobs")

CONFIG = """\
[study]
kind = "confined_compression"
strain = 0.05
ramp_time = 10.0
hold_time = 10.0
cells_xy = 1
cells_z = 4
[output]
directory = "{directory}"
log_level = "WARNING"
"""

# cartilage-fem run, with the Newton solve of the third step raising on rank 1 only
FAIL_ON_RANK_1 = """\
import sys
import cartilage_fem
from mpi4py import MPI
from cartilage_fem.problem import BiphasicProblem
from cartilage_fem.cli import main

solve, calls = BiphasicProblem.solve, []

def solve_then_fail_on_rank_1(self):
    calls.append(1)
    if MPI.COMM_WORLD.rank == 1 and len(calls) == 3:
        raise RuntimeError("a failure on rank 1 only")
    return solve(self)

BiphasicProblem.solve = solve_then_fail_on_rank_1
sys.exit(main(sys.argv[1:]))
"""


def run_job(tmp_path, *command):
    started = time.monotonic()
    try:
        job = subprocess.run([str(MPIEXEC), "-n", "2", *command], cwd=tmp_path, capture_output=True, text=True,
                             timeout=3 * BOUND_S)
    except subprocess.TimeoutExpired:
        pytest.fail(f"the job hung: still running after {3 * BOUND_S:g} s")
    return job, time.monotonic() - started


def test_an_unwritable_output_directory_ends_both_ranks_with_one_line(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text(CONFIG.format(directory="/proc/forbidden/x"))
    job, seconds = run_job(tmp_path, sys.executable, "-m", "cartilage_fem.cli", "run", str(config))
    assert seconds < BOUND_S
    assert job.returncode == 2
    assert job.stderr.strip().splitlines() == [
        "cartilage-fem: error: output.directory /proc/forbidden/x: cannot write there (No such file or directory)"]


def test_an_exception_on_rank_1_inside_a_step_ends_the_job(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text(CONFIG.format(directory="out"))
    driver = tmp_path / "fail_on_rank_1.py"
    driver.write_text(FAIL_ON_RANK_1)
    job, seconds = run_job(tmp_path, sys.executable, str(driver), "run", str(config))
    assert seconds < BOUND_S, job.stderr
    assert job.returncode != 0
    assert "[rank 1]" in job.stderr and "a failure on rank 1 only" in job.stderr
