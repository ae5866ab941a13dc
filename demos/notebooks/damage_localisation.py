# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # Local versus non-local damage in a bar in tension
#
# Strain-softening damage computed from the local strain localises into the smallest zone the
# mesh allows: one row of elements, whatever their size, so the result depends on the mesh.
# Averaging the strain over a length l (Eq. 10) gives the damaged zone a physical width.
#
# A bar 1 mm long (0.05 mm square section) is pulled to 15 % elongation, drained; its collagen
# fraction dips at mid-length so that damage has a place to start (the study
# `cartilage_fem.studies.damage_localisation`). Each damage model runs on two meshes, 10 and 20
# hexahedra along the bar; the plots show the collagen damage D_c along the bar at the end and
# the force against the elongation.
#
# Open it in Jupyter with jupytext (`jupytext --to notebook`), or run it as a script:
# `python demos/notebooks/damage_localisation.py`. `CARTILAGE_DEMO_OUT` sets the output
# directory (default `results/notebooks/damage_localisation`).

# %%
import os
import sys
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
import matplotlib

if "ipykernel" not in sys.modules:
    matplotlib.use("Agg")  # a script: figures to files
import matplotlib.pyplot as plt
import numpy as np
from mpi4py import MPI

from cartilage_fem.io import write_json
from cartilage_fem.studies import damage_localisation as study

comm = MPI.COMM_WORLD
out = Path(os.environ.get("CARTILAGE_DEMO_OUT", "results/notebooks/damage_localisation"))
LENGTH_NONLOCAL = 0.05  # l of Eq. 10, mm

# %% [markdown]
# ## Four pulls: local and non-local damage, on 10 and 20 elements

# %%
runs = {}
for label, length in (("local", None), ("non-local", LENGTH_NONLOCAL)):
    for cells in (10, 20):
        forces, damage = study.pull(comm, cells, length)
        points = np.concatenate(comm.allgather(damage.points[:, 0]))  # small: a bar's points
        D_c = np.concatenate(comm.allgather(damage.collagen_damage()[: damage.points.shape[0]]))
        order = np.argsort(points)
        runs[label, cells] = {"x": points[order], "D_c": D_c[order], "forces": forces,
                              "width": study.damaged_length(damage, 0.6)}

# %% [markdown]
# ## Where the bar damages

# %%
figure, (left, right) = plt.subplots(1, 2, figsize=(10, 3.5))
elongations = np.linspace(study.ELONGATION / 15, study.ELONGATION, 15)
for (label, cells), run in runs.items():
    style = "-" if label == "local" else "--"
    left.plot(run["x"], run["D_c"], style, label=f"{label}, {cells} elements")
    right.plot(elongations, run["forces"] * 1e3, style, label=f"{label}, {cells} elements")
left.set_xlabel("x (mm)")
left.set_ylabel("collagen damage D_c")
right.set_xlabel("elongation (mm)")
right.set_ylabel("force (mN)")
left.legend(fontsize=8)
figure.tight_layout()
if comm.rank == 0:
    out.mkdir(parents=True, exist_ok=True)
    figure.savefig(out / "localisation.png", dpi=120)
plt.show()

# %% [markdown]
# The local bar fails in a zone with D_c > 0.6 about one element wide, on either mesh: it
# shrinks with the elements. The non-local bar spreads a milder damage over several l, the same
# on both meshes, and keeps most of its force.

# %%
summary = {f"{label}_{cells}": {"length_with_Dc_over_0.6_mm": run["width"],
                                "peak_force_N": float(run["forces"].max()),
                                "final_force_N": float(run["forces"][-1])}
           for (label, cells), run in runs.items()}
write_json(out / "summary.json", summary, comm)
for name, row in summary.items():
    print(f"{name:14s} D_c > 0.6 over {row['length_with_Dc_over_0.6_mm']:.3f} mm, "
          f"force at the end {100 * row['final_force_N'] / row['peak_force_N']:.0f} % of its peak")
