"""Cyclic indentation (IndentationStudy.cycles): ramps down and back up at the study's speed.

References: (1) the single ramp: up to the end of the first ramp a two-cycle run is the same
computation as the paper's one-ramp run (same steps, the same output times on that ramp), so
their histories must agree to well within the Newton tolerance (snes_rtol 1e-10). Not bitwise:
repeated runs in one process differ by ~1e-12 (measured: 2.4e-12 in the force at full depth,
once in CI), roundoff that GMRES on a reused factorisation (to 1e-10) does not remove. (2) Creep recovery: on the way up the indenter returns
to the touch point in one ramp time (0.01 s), while the tissue recovers its swollen shape only
by drawing fluid back in, over its consolidation time (~1e3 s on this plug, test_hold); so
before the indenter is back, the surface lags below it and the contact force is exactly zero.
(3) The path: down, up, down, with the depth of the indenter's prescribed travel at every step.
2 % indentation of the small plug of test_resume: no damage with the default strain reference.
"""

import dataclasses

import numpy as np
import pytest

from cartilage_fem.errors import InputError
from cartilage_fem.geometry.plug import quarter_plug
from cartilage_fem.studies.indentation import Indenter, IndentationStudy, run_study
from cartilage_fem.studies.indentation_report import history_columns

STUDY = IndentationStudy(rate=120.0, indentation_depth=0.02, min_steps=8)


def test_two_cycles_repeat_the_single_ramp_then_lose_contact_on_the_way_up(comm, tmp_path):
    runs = {}
    for cycles in (1, 2):
        study = dataclasses.replace(STUDY, cycles=cycles)
        run_study(study, tmp_path / str(cycles), comm, domain=quarter_plug(comm, None, fine_size=0.4, coarse_size=1.0))
        runs[cycles] = history_columns(tmp_path / str(cycles))
    one, two = runs[1], runs[2]
    study = dataclasses.replace(STUDY, cycles=2)
    first = two["t_s"] <= STUDY.ramp_time * (1 + 1e-12)
    assert first.sum() == one["t_s"].size
    for key in ("t_s", "force_N", "contact_radius_mm", "surface_z_on_axis_mm"):
        np.testing.assert_allclose(two[key][first], one[key], rtol=1e-9, atol=1e-12 * np.abs(one[key]).max(),
                                   err_msg=key)
    indenter = Indenter(study)
    np.testing.assert_allclose(two["indentation_mm"], [indenter.indentation(t) for t in two["t_s"]], rtol=1e-12)
    assert two["t_s"][-1] == pytest.approx(3 * STUDY.ramp_time, rel=1e-12)
    assert two["indentation_mm"][-1] == pytest.approx(STUDY.indentation_depth)
    # back at the touch point after the way up: no contact
    top = np.flatnonzero(np.isclose(two["t_s"], 2 * STUDY.ramp_time, rtol=1e-12))[0]
    assert two["indentation_mm"][top] == pytest.approx(0.0, abs=1e-15)
    assert two["force_N"][top] == 0.0 and two["contact_radius_mm"][top] == 0.0
    assert two["force_N"][first][-1] > 0.0
    print(f"force at the first and the second full depth: {one['force_N'][-1]:.4g}, {two['force_N'][-1]:.4g} N")
    assert np.max(two["collagen_max_damage"]) == 0


@pytest.mark.parametrize("cycles", [0, 1.5, -1])
def test_cycles_must_be_a_whole_number_of_ramps(cycles):
    with pytest.raises(InputError, match="cycles"):
        IndentationStudy(cycles=cycles)
