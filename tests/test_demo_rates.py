"""The full-model demo (demos/unconfined_compression_rates.py) runs and writes what it promises.

Checked against independent numbers: the swollen tissue's osmotic pressure (cell averages) lies
within Eq. 7 evaluated by hand at the Eq. 9 fixed charge densities of the surface and the bone
(the back-computed composition makes the swollen c_F equal Eq. 9); the fibre directions read
back are unit vectors; the fast ramp's peak force over the slow one's against its measured value (mesh effect bounded).
"""

import importlib.util
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import numpy as np
import pytest

from cartilage_fem.materials.parameters import TABLE_1

DEMO = Path(__file__).parents[1] / "demos" / "unconfined_compression_rates.py"


def dataset(xdmf, name, t):
    for grid in ET.parse(xdmf).iter("Grid"):
        time = grid.find("Time")
        if grid.get("Name") == name and time is not None and float(time.get("Value")) == t:
            return grid.find("Attribute/DataItem").text.split(":", 1)[1]
    raise KeyError(name)


def test_demo_writes_swelling_fibres_and_rate_effect(comm, tmp_path):
    spec = importlib.util.spec_from_file_location("rates_demo", DEMO)
    demo = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(demo)
    summary = demo.main(["--radius", "0.5", "--height", "0.5", "--element-size", "0.25", "--steps", "2",
                         "--rates", "0.001", "0.1", "--out", str(tmp_path)])
    # Fluid pressurisation and viscous fibrils: the 1 s ramp needs 10x the force of the 100 s one.
    # Measured: 10.051 with this mesh (element size 0.25 mm), 10.082 with 0.2 mm; 1 % covers
    # the mesh's effect (another gmsh version meshes the same size differently).
    assert summary["fast_over_slow_peak_force"] == pytest.approx(10.05, rel=0.01)

    comm.barrier()
    xdmf = tmp_path / "rate_0.1" / "solution.xdmf"
    with h5py.File(xdmf.with_suffix(".h5"), "r") as h5:
        osmotic = h5[dataset(xdmf, "osmotic_pressure", 0.0)][...]
        fibre = h5[dataset(xdmf, "fibre_1", 0.0)][...]
        axial = h5[dataset(xdmf, "fibre_strain_5", 0.1 / 0.1)][...]  # secondary fibre e_z, end of ramp
        lateral = h5[dataset(xdmf, "fibre_strain_3", 0.1 / 0.1)][...]  # secondary fibre e_x
    p = TABLE_1
    phi, RT, c = p.internal_osmotic_coefficient, p.RT, p.external_concentration
    c_F_surface, c_F_bone = 0.035, -0.1 + 0.24 + 0.035  # Eq. 9 at z = 0 and z = 1
    bounds = [phi * RT * (np.sqrt(cF**2 + 4 * c**2) - 2 * c) for cF in (c_F_surface, c_F_bone)]
    assert bounds[0] * (1 - 1e-9) <= osmotic.min() and osmotic.max() <= bounds[1] * (1 + 1e-9)
    assert osmotic.max() > 0.5 * bounds[1]  # the deep tissue is nearly at the bone's value
    assert np.allclose(np.linalg.norm(fibre, axis=1), 1.0)
    assert axial.max() < 0 < lateral.min()  # 10 % platen compression: shorter along z, longer across


def test_the_demo_runs_from_its_configuration(comm, tmp_path):
    # demos/unconfined_compression_rates.toml with the small settings of the test above, through
    # `cartilage-fem run`: the same fast-over-slow force ratio (measured 10.051 with this mesh)
    # and the resolved configuration beside the results.
    import json

    from setups import run_edited_config

    run_edited_config(comm, DEMO.with_suffix(".toml"), (
        ("radius = 0.75", "radius = 0.5"), ("height = 1.0 ", "height = 0.5 "),
        ("element_size = 0.2 ", "element_size = 0.25"), ("steps = 10", "steps = 2"),
        ('directory = "../results/unconfined_compression_rates"', 'directory = "out"')), tmp_path / "unconfined.toml")
    peaks = [json.loads((tmp_path / "out" / f"rate_{r}" / "summary.json").read_text())["peak_force_N (quarter plug)"]
             for r in ("0.001", "0.1")]
    assert peaks[1] / peaks[0] == pytest.approx(10.05, rel=0.01)
    resolved = json.loads((tmp_path / "out" / "config.json").read_text())
    assert resolved["study"]["kind"] == "unconfined_compression" and resolved["study"]["element_size"] == 0.25
