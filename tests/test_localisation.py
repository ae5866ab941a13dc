"""Localisation of damage in a bar in tension (the Fig. 5 analogue; studies.damage_localisation).

Reference (Pijaudier-Cabot & Bažant 1987; Jirásek 1998): with local damage, softening localises
into one row of elements, so the damaged zone is a fixed number of elements wide and shrinks with
h; the non-local average (Eq. 10) gives the zone a width set by l, which converges under mesh
refinement, and so does the force-elongation curve.
"""

import numpy as np

from cartilage_fem.studies import damage_localisation as demo


def test_local_damage_localises_into_one_row_of_elements(comm):
    # Measured: the bar fails (force 1.6e-4 and 2.6e-5 N after a peak of 1.07e-3 N) in a zone with
    # D_c > 0.6 of 0.127 mm at h = 0.1 and 0.072 mm at h = 0.05: about 1.3 h, i.e. one row of
    # elements. (At h = 0.025 Newton fails at the localisation, where one row of elements loses
    # all its stiffness at once: the same pathology, so that mesh is not run.)
    lengths = []
    for cells in (10, 20):
        force, damage = demo.pull(comm, cells, None)
        assert force[-1] < 0.2 * force.max()  # failed (the non-local bar keeps > 98 %)
        lengths.append(demo.damaged_length(damage, 0.6))
    h = demo.LENGTH / np.array([10, 20])
    assert np.all((h < lengths) & (lengths < 2 * h))  # one row of elements, whatever its size
    assert lengths[1] < 0.7 * lengths[0]


def test_nonlocal_damage_zone_and_force_converge(comm):
    # Measured (l = 0.05 mm): zone where D_c exceeds its bar minimum by half its range, 0.272,
    # 0.264, 0.268 mm at h = 0.05, 0.025, 0.0125 (finer pair within 1.6 %); forces at the 15
    # output times agree to 3e-5 between the finer meshes.
    runs = [demo.pull(comm, cells, 0.05) for cells in (20, 40, 80)]
    widths = [demo.zone_width(damage) for _, damage in runs]
    forces = [force for force, _ in runs]
    assert abs(widths[2] / widths[1] - 1) < 0.05
    assert np.max(np.abs(forces[2] / forces[1] - 1)) < 0.05
    assert widths[1] > 3 * 0.05  # a zone of several l, not of one element
    assert forces[2][-1] > 0.5 * forces[2].max()  # the regularised bar has not failed


def test_the_demo_runs_from_its_configuration(comm, tmp_path):
    # demos/damage_localisation.toml on the 10-cell bar, through `cartilage-fem run`: the local
    # run localises into one row of elements and fails, the non-local one keeps its force (the
    # references of the tests above), each with its output directory.
    import json
    from pathlib import Path

    from setups import run_edited_config

    run_edited_config(comm, Path(__file__).parents[1] / "demos" / "damage_localisation.toml", (
        ("cells = [10, 20]", "cells = [10]"), ('directory = "../results/damage_localisation"', 'directory = "out"')),
        tmp_path / "bar.toml")
    local, nonlocal_ = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert (local["damage"], nonlocal_["damage"], nonlocal_["length_mm"]) == ("local", "nonlocal", 0.05)
    assert 0.1 < local["length_with_Dc_over_0.6_mm"] < 0.2 and local["final_force_N"] < 0.2 * local["peak_force_N"]
    assert nonlocal_["final_force_N"] > 0.5 * nonlocal_["peak_force_N"]
    assert (tmp_path / "out" / "local_10" / "solution.xdmf").exists()
    assert (tmp_path / "out" / "nonlocal_10" / "history.csv").exists()
