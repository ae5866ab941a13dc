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
# # Confined compression: the model against its drained closed form
#
# A cartilage column 1 mm tall sits in a confining chamber (frictionless, sealed walls, a fixed
# sealed base). A porous platen compresses its top by 10 % in 10 s and holds it. The solid is
# Eq. 2's compressible neo-Hookean matrix (Gm = 0.7722 MPa, n_s0 = 0.2), the permeability
# Eq. 8's. While the platen moves, the fluid carries the load; during the hold it drains out
# through the platen and the stress relaxes to the drained equilibrium of Eq. 2 at stretch 0.9,
# a closed form (`equilibrium_stress`). This notebook runs the study, plots the platen stress
# against that limit and prints how close the end comes.
#
# Open it in Jupyter with jupytext (`jupytext --to notebook`), or run it as a script:
# `python demos/notebooks/confined_compression.py`. `CARTILAGE_DEMO_OUT` sets the output
# directory (default `results/notebooks/confined_compression`).

# %%
import os
import sys
from pathlib import Path

import cartilage_fem  # noqa: F401  (before dolfinx: loads the wheel's libraries)
import matplotlib

if "ipykernel" not in sys.modules:
    matplotlib.use("Agg")  # a script: figures to files
import matplotlib.pyplot as plt
from mpi4py import MPI

from cartilage_fem.studies.confined_compression import ConfinedCompressionStudy, run_confined_compression
from cartilage_fem.studies.indentation_report import history_columns

out = Path(os.environ.get("CARTILAGE_DEMO_OUT", "results/notebooks/confined_compression"))

# %% [markdown]
# ## The run
# 10 % in 10 s, then 1500 s of hold; 2 x 2 x 16 tetrahedral cells (~15 s on one core).

# %%
study = ConfinedCompressionStudy(strain=0.10, ramp_time=10.0, hold_time=1500.0, cells_xy=2, cells_z=16)
summary = run_confined_compression(study, out, MPI.COMM_WORLD)
history = history_columns(out)

# %% [markdown]
# ## The platen stress relaxes to Eq. 2's drained stress

# %%
drained = summary["drained_equilibrium_stress_MPa (Eq. 2)"]
figure, axes = plt.subplots(figsize=(6, 3.5))
axes.semilogx(history["t_s"][1:], history["stress_MPa"][1:], label="platen stress (FE)")
axes.axhline(drained, color="k", linestyle="--", label="drained equilibrium, Eq. 2")
axes.set_xlabel("t (s)")
axes.set_ylabel("axial stress (MPa)")
axes.legend()
figure.tight_layout()
if MPI.COMM_WORLD.rank == 0:
    figure.savefig(out / "platen_stress.png", dpi=120)
plt.show()

# %%
final = summary["final_stress_MPa"]
print(f"peak {summary['peak_stress_MPa']:.4f} MPa, end of the hold {final:.4f} MPa, "
      f"drained equilibrium (Eq. 2) {drained:.4f} MPa: {100 * abs(final / drained - 1):.2f} % apart")
