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
# # The indentation study on the coarse plug, with its report
#
# The paper's experiment (Párraga Quiroga et al. 2017): a quarter of a cartilage plug on bone,
# swollen freely in saline, indented by a rigid sphere (1 mm radius) at 120 mm/min to 0.3 mm
# (30 % of the thickness). The full model (FRPVES solid with the depth-dependent composition,
# arcade fibres and non-local damage) runs on the coarse plug; the report compares what the
# paper reports (damage maxima and damaged volumes at 30 %, onsets, depths) with the paper's
# values, and the figures show the damage on the section y = 0.
#
# Open it in Jupyter with jupytext (`jupytext --to notebook`), or run it as a script:
# `python demos/notebooks/indentation_study.py` (about 10 minutes on 2 cores; under
# `mpiexec -n 2` too). `CARTILAGE_DEMO_OUT` sets the output directory (default
# `results/notebooks/indentation`). `CARTILAGE_DEMO_SHORT=<plug.msh>` is the tests' short
# setting: that mesh, to 4 % compression, damage strains from the stress-free mesh (so that a
# short run damages).

# %%
import os
import sys
from pathlib import Path

import cartilage_fem as cf
import matplotlib

if "ipykernel" not in sys.modules:
    matplotlib.use("Agg")  # a script: figures to files
import matplotlib.pyplot as plt
import pyvista as pv
from mpi4py import MPI

from cartilage_fem.studies.indentation_report import history_columns, markdown_table

comm = MPI.COMM_WORLD
out = Path(os.environ.get("CARTILAGE_DEMO_OUT", "results/notebooks/indentation"))
short = os.environ.get("CARTILAGE_DEMO_SHORT")
if "ipykernel" in sys.modules:
    pv.set_jupyter_backend("static")  # or "trame" for an interactive view
else:
    pv.OFF_SCREEN = True

# %% [markdown]
# ## The run: 120 mm/min to 30 % compression

# %%
if short:
    study = cf.IndentationStudy(rate=120.0, indentation_depth=0.04, min_steps=8,
                                damage=cf.DamageParameters(strain_reference="reference"))
    domain = cf.read_gmsh(short, comm)
else:
    study, domain = cf.IndentationStudy(rate=120.0), None  # the coarse plug
run = out / "rate_120"
summary = cf.run_study(study, run, comm, domain=domain)
history = history_columns(run)
print(f"{summary['steps']} steps; at the end: force {history['force_N'][-1]:.3g} N, "
      f"largest collagen damage {history['collagen_max_damage'][-1]:.3f}")

# %% [markdown]
# ## The report: the paper's quantities next to the paper's values

# %%
if comm.rank == 0:
    rows = cf.write_report(out)
    print(markdown_table(rows), end="")
comm.barrier()

# %% [markdown]
# ## Force and damage against the indentation

# %%
figure, (force, damage) = plt.subplots(1, 2, figsize=(10, 3.5))
force.plot(history["indentation_mm"], history["force_N"])
force.set_xlabel("indentation (mm)")
force.set_ylabel("force (N)")
damage.plot(history["indentation_mm"], history["collagen_max_damage"], label="collagen, max")
damage.plot(history["indentation_mm"], history["matrix_max_damage"], label="matrix, max")
damage.set_xlabel("indentation (mm)")
damage.legend()
figure.tight_layout()
if comm.rank == 0:
    figure.savefig(out / "force_and_damage.png", dpi=120)
plt.show()

# %% [markdown]
# ## The collagen damage on the section y = 0 at the end (pyvista, from solution.vtkhdf)

# %%
if comm.rank == 0:
    reader = pv.get_reader(run / "solution.vtkhdf")
    reader.reader.SetStep(reader.reader.GetNumberOfSteps() - 1)  # the last output time
    section = reader.read().slice(normal="y", origin=(0.0, 1e-6, 0.0))  # just inside the plane
    plotter = pv.Plotter(window_size=(900, 450))
    plotter.add_mesh(section, scalars="collagen_damage", cmap="viridis", clim=(0.0, 1.0))
    plotter.camera_position = "xz"
    plotter.show(screenshot=out / "collagen_damage_section.png")
