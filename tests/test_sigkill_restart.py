"""A run killed with SIGKILL at a random moment resumes and ends with the unbroken run's history.

Reference: the same configuration run without interruption, in a subprocess like the killed one.
SIGKILL gives the run no chance to save or close anything, so the kill may land while a
checkpoint, a history row or an XDMF frame is being written. The checkpoint's generations
(checkpoint.py) and the history's rewrite-and-rename (io.ScalarHistory) must still leave a
complete checkpoint and the rows up to it; the resumed run then repeats the unbroken one to
roundoff, asserted to 1e-9 relative, as tests/test_resume.py does for a clean stop. The moment
is drawn uniformly over the unbroken run's indentation phase and printed on failure.
"""

import os
import random
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from setups import SMALL_PLUG, SMALL_STUDY_TOML

from cartilage_fem.geometry import write_quarter_plug
from cartilage_fem.studies.indentation_report import history_columns

# The small damaging study of tests/setups.py, so that the killed state includes damage.
CONFIG = SMALL_STUDY_TOML + """\
[output]
directory = "{directory}"
swollen_cache = "swollen"
log_level = "WARNING"
"""


def command(config, *extra):
    return [sys.executable, "-m", "cartilage_fem.cli", "run", str(config), *extra]


def write_config(tmp_path, name):
    config = tmp_path / f"{name}.toml"
    config.write_text(CONFIG.format(directory=name))
    return config


def wait_for(path, process, timeout=300.0):
    """Wait until path exists (the run has swollen and started to indent); False if it ended first."""
    end = time.monotonic() + timeout
    while not path.exists():
        if process.poll() is not None or time.monotonic() > end:
            return False
        time.sleep(0.01)
    return True


@pytest.mark.skipif(os.environ.get("OMPI_COMM_WORLD_SIZE") or os.environ.get("PMI_SIZE"),
                    reason="starts its own serial runs")
def test_a_run_killed_at_a_random_moment_resumes_to_the_unbroken_history(tmp_path):
    write_quarter_plug(tmp_path / "plug.msh", None, **SMALL_PLUG)
    unbroken, killed = write_config(tmp_path, "unbroken"), write_config(tmp_path, "killed")
    # The unbroken run swells and fills the cache both runs share, so that their indentation
    # phases start from the same saved state; its indentation phase sets the window of the kill.
    process = subprocess.Popen(command(unbroken), cwd=tmp_path)
    assert wait_for(tmp_path / "unbroken" / "rate_120" / "history.csv", process)
    started = time.monotonic()
    assert process.wait() == 0
    indentation_time = time.monotonic() - started

    delay = random.uniform(0.0, 0.9) * indentation_time
    process = subprocess.Popen(command(killed), cwd=tmp_path)
    assert wait_for(tmp_path / "killed" / "rate_120" / "history.csv", process)
    time.sleep(delay)
    process.send_signal(signal.SIGKILL)
    note = f"killed {delay:.2f} s into an indentation phase of {indentation_time:.2f} s"
    assert process.wait() == -signal.SIGKILL, f"the run ended before the kill ({note})"

    resumed = subprocess.run(command(killed, "--resume"), cwd=tmp_path)
    assert resumed.returncode == 0, note
    a = history_columns(tmp_path / "unbroken" / "rate_120")
    b = history_columns(tmp_path / "killed" / "rate_120")
    np.testing.assert_allclose(b["t_s"], a["t_s"], rtol=1e-12, err_msg=note)
    assert a["collagen_max_damage"][-1] > 0  # the state carried over includes damage
    for key in ("force_N", "contact_radius_mm", "collagen_max_damage", "matrix_max_damage",
                "newton_iterations"):
        np.testing.assert_allclose(b[key], a[key], rtol=1e-9, atol=1e-12, err_msg=f"{key}: {note}")
