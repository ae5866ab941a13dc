"""Sphinx configuration of the cartilage_fem documentation.

Build (the same command runs in tests/test_docs.py, so a broken docstring fails the tests):

    PYTHONPATH=. python -m sphinx -W --keep-going -b html docs docs/_build/html
"""

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(Path(__file__).resolve().parent / "_ext"))  # toplevel_api
# The build reads the package; it writes nothing beside it (only into its output directory).
sys.dont_write_bytecode = True

# First: cartilage_fem loads the DOLFINx wheel's MPI/PETSc libraries before dolfinx is imported.
import cartilage_fem  # noqa: E402

project = "cartilage_fem"
author = "cartilage_fem developers"
copyright = "cartilage_fem developers"  # noqa: A001 - the name Sphinx reads
version = release = cartilage_fem.__version__

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.viewcode",
    "toplevel_api",  # docs/_ext: the table of cartilage_fem.__all__ in api.rst
    "percent_notebooks",  # docs/_ext: demos/notebooks/*.py (linked as docs/demos) as pages
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
# .py files are notebooks (percent_notebooks) only under demos/
exclude_patterns = ["_build", "conf.py", "_ext"]

# The docstrings quote names in single backticks (`TABLE_1`, `materials.fibril`): read them as
# Python cross-references, which render as code and link when the name is documented.
default_role = "py:obj"

# MyST: anchors for headings (model.md links to "#14-modelling-choices").
myst_heading_anchors = 3

# autodoc / napoleon: Google-style docstrings (Args/Returns/Raises), members in source order.
autodoc_member_order = "bysource"
autodoc_default_options = {"show-inheritance": True}
# Annotations name dolfinx/ufl/petsc4py types that are not documented here: keep them out of
# the signatures and show them in the parameter descriptions as text.
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented"
autodoc_preserve_defaults = True
napoleon_google_docstring = True
napoleon_numpy_docstring = False
napoleon_include_init_with_doc = False

html_theme = "alabaster"
html_title = f"cartilage_fem {release}"
html_static_path = []
