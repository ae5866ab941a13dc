"""The confined-compression demo (demos/confined_compression.py) writes results ParaView can open.

The XDMF is read back with independent readers, meshio (mesh and the pressure series) and h5py
(the displacement: meshio's time-series reader keeps only the last of DOLFINx's per-field
collections), and checked against what was imposed: the platen displacement at the top nodes,
zero pressure on the drained top, and the closed-form drained equilibrium stress (Eq. 2) at the
end of a long hold.
"""

import importlib.util
import json
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import meshio
import numpy as np
import pytest

DEMO = Path(__file__).parents[1] / "demos" / "confined_compression.py"


def load_demo():
    spec = importlib.util.spec_from_file_location("confined_compression_demo", DEMO)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def xdmf_dataset(path, name, t):
    """The HDF5 dataset path that the XDMF file gives for field `name` at time t."""
    for grid in ET.parse(path).iter("Grid"):
        time = grid.find("Time")
        if grid.get("Name") == name and time is not None and float(time.get("Value")) == t:
            return grid.find("Attribute/DataItem").text.split(":", 1)[1]
    raise KeyError(f"{name} at t = {t} not in {path}")


def test_confined_demo_writes_readable_xdmf_csv_and_summary(comm, tmp_path):
    out = tmp_path / "run"
    strain, ramp = 0.05, 5.0
    summary = load_demo().main(["--strain", str(strain), "--ramp", str(ramp), "--hold", "3000",
                                "--cells", "1", "6", "--out", str(out)])
    comm.barrier()
    assert summary["final_stress_MPa"] == pytest.approx(
        summary["drained_equilibrium_stress_MPa (Eq. 2)"], rel=1e-6)
    assert json.loads((out / "summary.json").read_text())["steps"] == summary["steps"]
    assert (out / "history.csv").read_text().count("\n") == summary["steps"] + 1

    with meshio.xdmf.TimeSeriesReader(str(out / "solution.xdmf")) as reader:
        points, _ = reader.read_points_cells()
        series = [reader.read_data(k) for k in range(reader.num_steps)]
    times = np.array([t for t, _, _ in series])
    assert times[0] == 0.0 and times[-1] == pytest.approx(ramp + 3000.0)
    k = int(np.argmin(np.abs(times - ramp / 2)))  # an output time during the ramp
    pressure = series[k][1]["fluid_pressure"]
    with h5py.File(out / "solution.h5", "r") as h5:
        displacement = h5[xdmf_dataset(out / "solution.xdmf", "displacement", times[k])][...]
        assert np.allclose(h5["/Mesh/mesh/geometry"][...], points)
    top = np.isclose(points[:, 2], 1.0)
    assert displacement[top, 2] == pytest.approx(-strain * times[k] / ramp, abs=1e-12)
    assert np.abs(pressure[top]).max() < 1e-12
    assert pressure.max() > 0.01  # pressurised inside during the ramp


def test_the_demo_runs_from_its_configuration(comm, tmp_path):
    # demos/confined_compression.toml with a small column, through `cartilage-fem run`: the end of
    # a long hold is the closed-form drained equilibrium of Eq. 2 (as above), and the resolved
    # configuration is written beside the results.
    from setups import run_edited_config

    run_edited_config(comm, DEMO.with_suffix(".toml"), (
        ("strain = 0.10 ", "strain = 0.05 "), ("hold_time = 1500.0", "hold_time = 3000.0"),
        ("cells_xy = 2 ", "cells_xy = 1 "), ("cells_z = 16", "cells_z = 6"),
        ('directory = "../results/confined_compression"', 'directory = "out"')), tmp_path / "confined.toml")
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["final_stress_MPa"] == pytest.approx(summary["drained_equilibrium_stress_MPa (Eq. 2)"], rel=1e-6)
    assert summary["drained_equilibrium_stress_MPa (Eq. 2)"] == pytest.approx(-0.0912, abs=1e-4)  # 5 %, not 10 %
    resolved = json.loads((tmp_path / "out" / "config.json").read_text())
    assert resolved["study"] == {"kind": "confined_compression", "strain": 0.05, "ramp_time": 10.0,
                                 "hold_time": 3000.0, "cells_xy": 1, "cells_z": 6, "cell_type": "tetrahedron",
                                 "control": "displacement"}


def test_creep_under_the_drained_stress_ends_at_its_strain(comm, tmp_path):
    # control = "traction": the platen presses with Eq. 2's stress at 5 % strain. At the end of
    # the ramp the fluid still carries most of it (measured: 0.7 % compression of 5 %); after a
    # hold of 3000 s the column has crept to the strain of that stress, the closed form inverted.
    from cartilage_fem.cli import main as cli

    config = tmp_path / "creep.toml"
    if comm.rank == 0:
        config.write_text('[study]\nkind = "confined_compression"\nstrain = 0.05\nhold_time = 3000.0\ncells_xy = 1\n'
                          'cells_z = 6\ncontrol = "traction"\n[output]\ndirectory = "out"\n')
    comm.barrier()
    assert cli(["run", str(config)]) == 0
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    assert summary["final_platen_displacement_mm"] == pytest.approx(-0.05, rel=1e-5)
    assert summary["final_stress_MPa"] == pytest.approx(summary["drained_equilibrium_stress_MPa (Eq. 2)"], rel=1e-12)
    with open(tmp_path / "out" / "history.csv") as fh:
        rows = [dict(zip(header, map(float, line.split(",")))) for header in [fh.readline().strip().split(",")]
                for line in fh]
    end_of_ramp = next(row for row in rows if row["t_s"] >= 10.0 - 1e-9)
    assert -0.2 * 0.05 < end_of_ramp["platen_displacement_mm"] < 0  # creep: the fluid carries the load first
