"""A hold after the indentation ramp (IndentationStudy.hold_time): stress relaxation at full depth.

Reference: the equilibrium at the held depth is unique when nothing damages (drained, the
fibrils' dashpots at rest), so a fast ramp and a very slow one, each followed by a hold long
against every relaxation time (consolidation ~1e3 s, the fibrils' eta / E1 ~ 4e4 s; held 1e7 s),
must end at the same force. Measured: 6.5e-12 relative, asserted to 1e-8. The fast ramp's force
relaxes five-fold during its hold (0.0113 -> 0.00227 N), so the test compares two different
paths, not two equal ones. 2 % indentation of the small plug of test_resume: no damage with the
default (swollen) strain reference, checked.
"""

import dataclasses

import numpy as np
import pytest

from cartilage_fem.errors import InputError
from cartilage_fem.geometry.plug import quarter_plug
from cartilage_fem.studies.indentation import HOLD_OUTPUT_FRACTIONS, IndentationStudy, run_study
from cartilage_fem.studies.indentation_report import history_columns

STUDY = IndentationStudy(rate=120.0, indentation_depth=0.02, min_steps=8, hold_time=1.0e7)


def test_a_fast_and_a_slow_ramp_relax_to_the_same_equilibrium_in_the_hold(comm, tmp_path):
    ends = {}
    for name, rate in (("fast", 120.0), ("slow", 1.2e-4)):  # ramps of 0.01 s and 1e4 s
        study = dataclasses.replace(STUDY, rate=rate)
        summary = run_study(study, tmp_path / name, comm,
                            domain=quarter_plug(comm, None, fine_size=0.4, coarse_size=1.0))
        history = history_columns(tmp_path / name)
        assert history["t_s"][-1] == pytest.approx(study.end_time, rel=1e-12)
        assert np.all(history["indentation_mm"][history["t_s"] >= study.ramp_time] == study.indentation_depth)
        assert np.max(history["collagen_max_damage"]) == 0 and np.max(history["matrix_max_damage"]) == 0
        assert summary["output_times_s"][-len(HOLD_OUTPUT_FRACTIONS):] == pytest.approx(
            [study.ramp_time + f * study.hold_time for f in HOLD_OUTPUT_FRACTIONS])
        ramp_end = np.flatnonzero(np.isclose(history["t_s"], study.ramp_time, rtol=1e-12))[0]
        ends[name] = (history["force_N"][ramp_end], history["force_N"][-1])
    assert ends["fast"][1] == pytest.approx(ends["slow"][1], rel=1e-8)
    assert ends["fast"][0] > 4 * ends["fast"][1]  # the fast ramp's force relaxed (measured 5.0x)


@pytest.mark.parametrize("hold", [-1.0, float("inf"), float("nan")])
def test_a_bad_hold_is_refused(hold):
    with pytest.raises(InputError, match="hold_time must be >= 0 s"):
        IndentationStudy(hold_time=hold)
