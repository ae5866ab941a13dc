"""The README's Python examples run as written, from the top-level API.

Reference: the examples' own physics, checked on what they leave behind: the unconfined
compression force (a ramp of the platen compresses the plug, so the reaction is compressive and
relaxes during the hold) and the full model's damage summary (fractions in [0, 1]).
"""

import re
from pathlib import Path

import numpy as np

README = Path(__file__).resolve().parents[1] / "README.md"


def examples() -> list[str]:
    return re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.S)


def test_the_readme_has_its_three_examples():
    # the third, the pyvista lines on a result, runs in test_vtkhdf_output
    assert len(examples()) == 3


def test_the_unconfined_compression_example_runs():
    namespace = {}
    exec(compile(examples()[0], "README.md example 1", "exec"), namespace)
    forces = np.array(namespace["forces"])
    peak = int(np.argmin(forces))  # compressive: the body pushes back on the platen
    assert forces[peak] < 0
    assert forces[-1] > forces[peak]  # fluid pressure relaxes during the hold


def test_the_full_model_example_runs():
    namespace = {}
    exec(compile(examples()[1], "README.md example 2", "exec"), namespace)
    summary = namespace["material"].damage.summary()
    assert set(summary) == {"collagen_damaged_volume_fraction", "collagen_max_damage",
                            "matrix_damaged_volume_fraction", "matrix_max_damage"}
    assert all(0.0 <= value <= 1.0 for value in summary.values())
